//! DAC8532 driver against scripted SPI transactions. Frames are written from the datasheet:
//! control byte 0x30 (LDB, LDA, buffer A) or 0x34 (LDB, LDA, buffer B), then the code MSB
//! first; code = round(V / Vref · 65535).

use embedded_hal_mock::eh1::spi::{Mock as SpiMock, Transaction as S};
use torso_io::adda::dac8532::{Channel, Dac8532, Error};

fn frame(bytes: [u8; 3]) -> Vec<S<u8>> {
    vec![
        S::transaction_start(),
        S::write_vec(bytes.to_vec()),
        S::transaction_end(),
    ]
}

#[test]
fn set_volts_writes_three_byte_frames() {
    let mut script = Vec::new();
    for f in [
        [0x30, 0x80, 0x00], // A 2.5 V: 32767.5 rounds to 32768
        [0x34, 0xFF, 0xFF], // B 5.0 V: full scale
        [0x30, 0x00, 0x00], // A 0 V
        [0x34, 0x33, 0x33], // B 1.0 V: 13107
        [0x30, 0x3F, 0x35], // A 1.2345 V: 16180.59 rounds to 16181
    ] {
        script.extend(frame(f));
    }
    let spi = SpiMock::new(&script);
    let mut check = spi.clone();
    let mut dac = Dac8532::new(spi, 5.0).expect("vref");
    assert_eq!(dac.set_volts(Channel::A, 2.5).ok(), Some(32768));
    assert_eq!(dac.set_volts(Channel::B, 5.0).ok(), Some(65535));
    assert_eq!(dac.set_volts(Channel::A, 0.0).ok(), Some(0));
    assert_eq!(dac.set_volts(Channel::B, 1.0).ok(), Some(13107));
    assert_eq!(dac.set_volts(Channel::A, 1.2345).ok(), Some(16181));
    check.done();
}

#[test]
fn out_of_range_volts_are_refused_and_not_written() {
    let spi = SpiMock::new(&[]);
    let mut check = spi.clone();
    let mut dac = Dac8532::new(spi, 5.0).expect("vref");
    for v in [-0.001, 5.0001, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        match dac.set_volts(Channel::B, v) {
            Err(Error::OutOfRange {
                channel,
                vref_volts,
                ..
            }) => assert_eq!((channel, vref_volts), (Channel::B, 5.0)),
            other => panic!("{v} V: expected OutOfRange, got {other:?}"),
        }
    }
    check.done();
}

#[test]
fn the_reference_sets_full_scale() {
    let spi = SpiMock::new(&frame([0x34, 0xFF, 0xFF]));
    let mut check = spi.clone();
    let mut dac = Dac8532::new(spi, 2.5).expect("vref");
    assert_eq!(dac.set_volts(Channel::B, 2.5).ok(), Some(65535));
    assert!(dac.set_volts(Channel::B, 2.6).is_err());
    check.done();
}

#[test]
fn set_code_writes_the_raw_code() {
    let spi = SpiMock::new(&frame([0x34, 0x12, 0x34]));
    let mut check = spi.clone();
    let mut dac = Dac8532::new(spi, 5.0).expect("vref");
    dac.set_code(Channel::B, 0x1234).expect("write");
    check.done();
}

#[test]
fn an_unusable_reference_is_refused() {
    for vref in [0.0, -5.0, f64::NAN] {
        let spi = SpiMock::<u8>::new(&[]);
        let mut check = spi.clone();
        assert!(Dac8532::new(spi, vref).is_err(), "{vref}");
        check.done();
    }
}
