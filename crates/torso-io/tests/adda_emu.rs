//! The real drivers on the emulated board: ADC readings against the voltages set, stalls,
//! the DAC round trip, and the drive and watchdog end to end.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use embedded_hal::digital::OutputPin;
use embedded_hal::spi::SpiBus;
use torso_io::adda::ads1256::{Config, Error, Gain};
use torso_io::adda::clock::ManualClock;
use torso_io::adda::emu::{self, EmuBusError, EmuConfig, Emulator, InstantDelay};
use torso_io::adda::watchdog::{CheckOutcome, Options};
use torso_io::adda::{Channel, DacDrive, Drive, JoystickMapping, Watchdog, board};

/// One LSB at PGA 1 with Vref 2.5 V: 5 V / 2^23.
const LSB: f64 = 5.0 / 8_388_608.0;

fn config(gain: Gain) -> Config {
    Config {
        gain,
        ..Config::default()
    }
}

#[test]
fn readings_match_the_set_voltages_within_one_lsb() {
    let hw = Emulator::new(EmuConfig::default());
    let bus = Mutex::new(hw.bus);
    let mut b = board(
        &bus,
        hw.ads_cs,
        hw.dac_cs,
        hw.drdy,
        hw.reset,
        InstantDelay,
        config(Gain::X1),
        5.0,
    )
    .expect("board");
    b.adc.init().expect("init");
    let set = [0.0, 1.0, 2.5, 4.9, -1.0, 0.001, 3.3333, -4.99];
    for (ch, v) in set.iter().enumerate() {
        hw.inputs.set_volts(ch, *v);
    }
    let mut got = [f64::NAN; 8];
    b.adc
        .read_volts(&[0, 1, 2, 3, 4, 5, 6, 7], &mut got)
        .expect("read");
    for (ch, (g, s)) in got.iter().zip(set).enumerate() {
        assert!((g - s).abs() <= LSB, "AIN{ch}: set {s} V, read {g} V");
    }
    // Reading in another order gives the same values: the mux follows the channel.
    let mut again = [f64::NAN; 3];
    b.adc.read_volts(&[6, 0, 3], &mut again).expect("read");
    assert_eq!(again, [got[6], got[0], got[3]]);
}

#[test]
fn negative_inputs_give_sign_extended_codes() {
    let mut b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    b.adc.init().expect("init");
    // −1 V of ±5 V full scale: −2^23 / 5 = −1677721.6.
    b.inputs.set_volts(4, -1.0);
    assert_eq!(b.adc.read_channel(4).expect("read"), -1_677_722);
    b.inputs.set_volts(4, -LSB);
    assert_eq!(b.adc.read_channel(4).expect("read"), -1);
    // Full scale saturates at the 24-bit limits.
    b.inputs.set_volts(4, -7.0);
    assert_eq!(b.adc.read_channel(4).expect("read"), -8_388_608);
    b.inputs.set_volts(4, 7.0);
    assert_eq!(b.adc.read_channel(4).expect("read"), 8_388_607);
}

#[test]
fn gain_narrows_the_range_and_aincom_is_the_reference() {
    let mut b = emu::open(config(Gain::X8), 5.0, EmuConfig::default()).expect("board");
    b.adc.init().expect("init");
    b.inputs.set_common_volts(1.0);
    b.inputs.set_volts(2, 1.3);
    let mut v = [0.0];
    b.adc.read_volts(&[2], &mut v).expect("read");
    assert!((v[0] - 0.3).abs() <= LSB / 8.0, "{}", v[0]);
    // 0.3 V at PGA 8: 0.3 · 8 / 5 · 2^23 = 4026531.84.
    assert_eq!(b.adc.read_channel(2).expect("read"), 4_026_532);
}

#[test]
fn a_stalled_converter_times_out_and_recovers() {
    let mut b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    b.adc.init().expect("init");
    b.inputs.set_volts(6, 2.0);
    b.inputs.stall(true);
    match b.adc.read_channel(6) {
        Err(Error::DrdyTimeout { channel, .. }) => assert_eq!(channel, 6),
        other => panic!("expected DrdyTimeout, got {other:?}"),
    }
    b.inputs.stall(false);
    let code = b.adc.read_channel(6).expect("read");
    assert!((b.adc.code_to_volts(code) - 2.0).abs() <= LSB);
    assert_eq!(b.inputs.unknown_commands(), 0);
}

#[test]
fn a_stall_during_init_times_out() {
    let mut b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    b.inputs.stall(true);
    assert!(matches!(b.adc.init(), Err(Error::InitTimeout { .. })));
}

#[test]
fn a_wrong_chip_id_is_caught() {
    let mut b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    b.inputs.set_chip_id(5);
    assert!(matches!(b.adc.init(), Err(Error::ChipId { found: 5, .. })));
}

#[test]
fn dac_round_trip() {
    let mut b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    let dac_lsb = 5.0 / 65_536.0;
    assert_eq!(b.outputs.volts(Channel::A), 0.0, "power-up");
    for (ch, v) in [
        (Channel::A, 1.234),
        (Channel::B, 5.0),
        (Channel::B, 0.0),
        (Channel::A, 2.5),
    ] {
        b.dac.set_volts(ch, v).expect("write");
        let out = b.outputs.volts(ch);
        assert!((out - v).abs() <= dac_lsb, "{ch}: set {v} V, out {out} V");
    }
    assert_eq!(b.outputs.code(Channel::A), 32768);
    assert_eq!(
        (b.outputs.writes(Channel::A), b.outputs.writes(Channel::B)),
        (2, 2)
    );
    assert!(b.dac.set_volts(Channel::A, 5.5).is_err());
    assert_eq!(
        b.outputs.code(Channel::A),
        32768,
        "refused value not written"
    );
    assert_eq!(b.outputs.bad_frames(), 0);
}

#[test]
fn adc_and_dac_share_the_bus_without_disturbing_each_other() {
    let mut b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    b.adc.init().expect("init");
    b.inputs.set_volts(1, 1.5);
    for i in 0..10u32 {
        b.dac
            .set_volts(Channel::B, f64::from(i) * 0.5)
            .expect("write");
        let code = b.adc.read_channel(1).expect("read");
        assert!((b.adc.code_to_volts(code) - 1.5).abs() <= LSB);
    }
    assert!((b.outputs.volts(Channel::B) - 4.5).abs() <= 5.0 / 65_536.0);
    assert_eq!(b.inputs.bus_conflicts(), 0);
}

#[test]
fn both_chip_selects_low_is_a_bus_fault() {
    let mut hw = Emulator::new(EmuConfig::default());
    hw.ads_cs.set_low().expect("cs");
    hw.dac_cs.set_low().expect("cs");
    assert_eq!(hw.bus.write(&[0x30, 0, 0]), Err(EmuBusError::BothSelected));
    assert_eq!(hw.inputs.bus_conflicts(), 1);
    assert_eq!(hw.outputs.writes(Channel::A), 0);
}

#[test]
fn the_watchdog_returns_the_emulated_dac_to_neutral() {
    let b = emu::open(config(Gain::X1), 5.0, EmuConfig::default()).expect("board");
    let outputs = b.outputs.clone();
    let drive = DacDrive::joystick(b.dac, JoystickMapping::default()).expect("drive");
    // Construction wrote the centres: 2.5 V is code 32768 of 65536.
    assert_eq!(outputs.volts(Channel::A), 2.5);
    assert_eq!(outputs.volts(Channel::B), 2.5);
    let drive = Arc::new(Mutex::new(drive));
    let clock = ManualClock::new();
    let options = Options {
        check_period: Some(Duration::from_secs(3600)),
        events: None,
    };
    let wd = Watchdog::spawn_with(
        Duration::from_millis(50),
        drive.clone(),
        Arc::new(clock.clone()),
        options,
    )
    .expect("spawn");
    drive.lock().expect("lock").send(1.0, -1.0).expect("send");
    assert!((outputs.volts(Channel::A) - 3.5).abs() <= 5.0 / 65_536.0);
    assert!((outputs.volts(Channel::B) - 1.5).abs() <= 5.0 / 65_536.0);
    clock.advance(Duration::from_millis(50));
    assert!(matches!(
        wd.check_now(),
        Some(CheckOutcome::Starved {
            first: true,
            neutral: Ok(())
        })
    ));
    assert_eq!(outputs.volts(Channel::A), 2.5);
    assert_eq!(outputs.volts(Channel::B), 2.5);
}
