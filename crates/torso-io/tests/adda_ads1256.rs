//! ADS1256 driver against scripted bus, pin and delay transactions. The expected bytes are
//! written from the datasheet (command table, register map, DRATE table), not from the
//! driver's constants.

use embedded_hal_mock::eh1::delay::{CheckedDelay, NoopDelay, Transaction as D};
use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as P};
use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as S};
use proptest::prelude::*;
use torso_io::adda::ads1256::{Ads1256, Config, DataRate, Error, Gain, InitStage, sign_extend_24};

/// One command transaction: the bytes, then the given in-transaction delay.
fn cmd(bytes: &[u8], delay_ns: u32) -> Vec<S<u8>> {
    vec![
        S::transaction_start(),
        S::write_vec(bytes.to_vec()),
        S::delay(delay_ns),
        S::transaction_end(),
    ]
}

/// RREG/RDATA: command, t6 (≥ 6.5 µs), data, t11.
fn read(bytes: &[u8], answer: &[u8]) -> Vec<S<u8>> {
    vec![
        S::transaction_start(),
        S::write_vec(bytes.to_vec()),
        S::delay(7_000),
        S::read_vec(answer.to_vec()),
        S::delay(1_000),
        S::transaction_end(),
    ]
}

/// WREG MUX (AIN`ch` against AINCOM = 1000b), then SYNC, t11 (≥ 24 τ), WAKEUP.
fn select(mux: u8) -> Vec<S<u8>> {
    let mut t = cmd(&[0x51, 0x00, mux], 1_000);
    t.extend([
        S::transaction_start(),
        S::write_vec(vec![0xFC]),
        S::delay(4_000),
        S::write_vec(vec![0x00]),
        S::transaction_end(),
    ]);
    t
}

fn init_script(status: u8, adcon: u8, drate: u8, readback: [u8; 4]) -> Vec<S<u8>> {
    let mut t = cmd(&[0x0F], 1_000); // SDATAC
    t.extend(read(&[0x10, 0x00], &[0x30])); // RREG STATUS, 1 register: id 3
    t.extend(cmd(&[0x50, 0x03, status, 0x08, adcon, drate], 1_000)); // WREG 4 from STATUS
    t.extend(read(&[0x10, 0x03], &readback));
    t.extend([
        S::transaction_start(),
        S::write_vec(vec![0xF0]), // SELFCAL
        S::transaction_end(),
    ]);
    t
}

type Driver = Ads1256<SpiMock<u8>, PinMock, PinMock, CheckedDelay>;

fn driver(spi: &[S<u8>], drdy: &[P], rst: &[P], delay: &[D], config: Config) -> Driver {
    Ads1256::new(
        SpiMock::new(spi),
        PinMock::new(drdy),
        PinMock::new(rst),
        CheckedDelay::new(delay),
        config,
    )
    .expect("valid config")
}

fn done(d: Driver) {
    let (mut spi, mut drdy, mut rst, mut delay) = d.release();
    spi.done();
    drdy.done();
    rst.done();
    delay.done();
}

fn config() -> Config {
    Config {
        drdy_timeout_us: 100,
        init_timeout_us: 100,
        drdy_poll_us: 10,
        ..Config::default()
    }
}

#[test]
fn init_resets_checks_id_configures_and_calibrates() {
    // Defaults: buffer off (STATUS 0x00), PGA 1 (ADCON 0x00), 2000 SPS (DRATE 0xB0).
    // Readback STATUS 0x31: id 3, DRDY bit high; only bits 3:1 are compared.
    let spi = init_script(0x00, 0x00, 0xB0, [0x31, 0x08, 0x00, 0xB0]);
    let drdy = [P::get(State::High), P::get(State::Low), P::get(State::Low)];
    let rst = [P::set(State::Low), P::set(State::High)];
    // RESET low for 10 µs, then one 10 µs poll step while DRDY is high.
    let delay = [D::delay_us(10), D::delay_us(10)];
    let mut d = driver(&spi, &drdy, &rst, &delay, config());
    d.init().expect("init");
    done(d);
}

#[test]
fn init_writes_buffer_gain_and_rate() {
    // BUFEN is STATUS bit 1; PGA 4 is ADCON 010b; 100 SPS is DRATE 0x82.
    let c = Config {
        gain: Gain::X4,
        data_rate: DataRate::Sps100,
        input_buffer: true,
        ..config()
    };
    let spi = init_script(0x02, 0x02, 0x82, [0x32, 0x08, 0x02, 0x82]);
    let drdy = [P::get(State::Low), P::get(State::Low)];
    let rst = [P::set(State::Low), P::set(State::High)];
    let mut d = driver(&spi, &drdy, &rst, &[D::delay_us(10)], c);
    d.init().expect("init");
    done(d);
}

#[test]
fn init_rejects_a_wrong_chip_id() {
    for (status, found) in [(0x10u8, 1u8), (0xFF, 15), (0x00, 0)] {
        let mut spi = cmd(&[0x0F], 1_000);
        spi.extend(read(&[0x10, 0x00], &[status]));
        let rst = [P::set(State::Low), P::set(State::High)];
        let mut d = driver(
            &spi,
            &[P::get(State::Low)],
            &rst,
            &[D::delay_us(10)],
            config(),
        );
        match d.init() {
            Err(Error::ChipId {
                found: f,
                status: s,
            }) => {
                assert_eq!((f, s), (found, status));
            }
            other => panic!("expected ChipId, got {other:?}"),
        }
        done(d);
    }
}

#[test]
fn init_reports_a_register_that_reads_back_wrong() {
    let mut spi = init_script(0x00, 0x00, 0xB0, [0x30, 0x08, 0x20, 0xB0]);
    spi.truncate(spi.len() - 3); // no SELFCAL after the mismatch
    let rst = [P::set(State::Low), P::set(State::High)];
    let mut d = driver(
        &spi,
        &[P::get(State::Low)],
        &rst,
        &[D::delay_us(10)],
        config(),
    );
    match d.init() {
        Err(Error::ConfigMismatch {
            register,
            wrote,
            read,
        }) => assert_eq!((register, wrote, read), (2, 0x00, 0x20)),
        other => panic!("expected ConfigMismatch, got {other:?}"),
    }
    done(d);
}

#[test]
fn init_times_out_when_drdy_never_falls_after_reset() {
    let c = Config {
        init_timeout_us: 20,
        ..config()
    };
    // Polls at 0, 10 and 20 µs.
    let drdy = [
        P::get(State::High),
        P::get(State::High),
        P::get(State::High),
    ];
    let rst = [P::set(State::Low), P::set(State::High)];
    let delay = [D::delay_us(10), D::delay_us(10), D::delay_us(10)];
    let mut d = driver(&[], &drdy, &rst, &delay, c);
    match d.init() {
        Err(Error::InitTimeout { stage, budget_us }) => {
            assert_eq!((stage, budget_us), (InitStage::Reset, 20));
        }
        other => panic!("expected InitTimeout, got {other:?}"),
    }
    done(d);
}

/// read_channel(ch) answering `raw` after two polls with DRDY high.
fn read_one(ch: u8, raw: [u8; 3]) -> i32 {
    let mut spi = select((ch << 4) | 0x08);
    spi.extend(read(&[0x01], &raw));
    let drdy = [P::get(State::High), P::get(State::High), P::get(State::Low)];
    let delay = [D::delay_us(10), D::delay_us(10)];
    let mut d = driver(&spi, &drdy, &[], &delay, config());
    let code = d.read_channel(ch).expect("read");
    done(d);
    code
}

#[test]
fn read_channel_runs_the_mux_sync_wakeup_rdata_cycle() {
    assert_eq!(read_one(0, [0x00, 0x00, 0x01]), 1);
    assert_eq!(read_one(5, [0x12, 0x34, 0x56]), 0x12_3456);
    assert_eq!(read_one(7, [0x7F, 0xFF, 0xFF]), 8_388_607);
}

#[test]
fn read_channel_sign_extends_negative_codes() {
    assert_eq!(read_one(1, [0xFF, 0xFF, 0xFE]), -2);
    assert_eq!(read_one(2, [0xFF, 0xFF, 0xFF]), -1);
    assert_eq!(read_one(3, [0x80, 0x00, 0x00]), -8_388_608);
    assert_eq!(read_one(4, [0xC0, 0x00, 0x00]), -4_194_304);
}

#[test]
fn read_channel_times_out_on_drdy_and_names_the_channel() {
    let c = Config {
        drdy_timeout_us: 25,
        ..config()
    };
    // Polls at 0, 10, 20 and 25 µs: the last step is cut to the 5 µs left.
    let drdy = vec![P::get(State::High); 4];
    let delay = [D::delay_us(10), D::delay_us(10), D::delay_us(5)];
    let mut d = driver(&select(0x28), &drdy, &[], &delay, c);
    match d.read_channel(2) {
        Err(Error::DrdyTimeout { channel, budget_us }) => assert_eq!((channel, budget_us), (2, 25)),
        other => panic!("expected DrdyTimeout, got {other:?}"),
    }
    done(d);
}

#[test]
fn read_channel_rejects_channels_past_ain7_without_bus_traffic() {
    let mut d = driver(&[], &[], &[], &[], config());
    for ch in [8u8, 9, 255] {
        assert!(matches!(d.read_channel(ch), Err(Error::InvalidChannel(c)) if c == ch));
    }
    done(d);
}

#[test]
fn read_volts_scales_by_two_vref_over_gain() {
    let c = Config {
        gain: Gain::X2,
        ..config()
    };
    let mut spi = select(0x08);
    spi.extend(read(&[0x01], &[0x40, 0x00, 0x00]));
    spi.extend(select(0x78));
    spi.extend(read(&[0x01], &[0xC0, 0x00, 0x00]));
    let drdy = [P::get(State::Low), P::get(State::Low)];
    let mut d = driver(&spi, &drdy, &[], &[], c);
    let mut out = [0.0; 2];
    d.read_volts(&[0, 7], &mut out).expect("read");
    // ±2^22 of ±2^23 is half of the ±2·2.5 V / 2 = ±2.5 V range.
    assert_eq!(out, [1.25, -1.25]);
    done(d);
}

#[test]
fn read_volts_needs_one_slot_per_channel() {
    let mut d = driver(&[], &[], &[], &[], config());
    let mut out = [0.0; 1];
    assert!(matches!(
        d.read_volts(&[0, 1], &mut out),
        Err(Error::LengthMismatch {
            channels: 2,
            outputs: 1
        })
    ));
    done(d);
}

#[test]
fn config_rejects_an_unusable_reference() {
    for vref in [0.0, -2.5, f64::NAN, f64::INFINITY] {
        let c = Config {
            vref_volts: vref,
            ..Config::default()
        };
        let (spi, drdy, rst) = (
            SpiMock::<u8>::new(&[]),
            PinMock::new(&[]),
            PinMock::new(&[]),
        );
        let (mut spi2, mut drdy2, mut rst2) = (spi.clone(), drdy.clone(), rst.clone());
        let r = Ads1256::new(spi, drdy, rst, NoopDelay::new(), c);
        assert_eq!(r.err().map(|e| e.field), Some("vref_volts"), "vref {vref}");
        spi2.done();
        drdy2.done();
        rst2.done();
    }
}

#[test]
fn drate_codes_match_the_datasheet_table() {
    let table = [
        (DataRate::Sps30000, 0xF0),
        (DataRate::Sps15000, 0xE0),
        (DataRate::Sps7500, 0xD0),
        (DataRate::Sps3750, 0xC0),
        (DataRate::Sps2000, 0xB0),
        (DataRate::Sps1000, 0xA1),
        (DataRate::Sps500, 0x92),
        (DataRate::Sps100, 0x82),
        (DataRate::Sps60, 0x72),
        (DataRate::Sps50, 0x63),
        (DataRate::Sps30, 0x53),
        (DataRate::Sps25, 0x43),
        (DataRate::Sps15, 0x33),
        (DataRate::Sps10, 0x23),
        (DataRate::Sps5, 0x13),
        (DataRate::Sps2_5, 0x03),
    ];
    for (rate, code) in table {
        assert_eq!(rate.code(), code, "{rate:?}");
    }
}

proptest! {
    #[test]
    fn sign_extension_matches_twos_complement(b0 in any::<u8>(), b1 in any::<u8>(), b2 in any::<u8>()) {
        let raw = i64::from(u32::from_be_bytes([0, b0, b1, b2]));
        let expected = if raw >= 0x80_0000 { raw - 0x100_0000 } else { raw };
        prop_assert_eq!(i64::from(sign_extend_24([b0, b1, b2])), expected);
    }
}
