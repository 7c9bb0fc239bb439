//! GET_SENSOR_DATA payloads: hand-built `f32` and low-precision payloads decode to the values
//! they were built from, in the documented field order; wrong lengths are errors; encoding is
//! the inverse.

use proptest::prelude::*;
use torso_io::lpbus::data::payload_len;
use torso_io::lpbus::{DataError, Outputs, SensorData, decode_sensor_data, encode_sensor_data};

fn f32le(v: f32) -> [u8; 4] {
    v.to_le_bytes()
}

#[test]
fn f32_quaternion_and_gyro_payload() {
    let o = Outputs::QUATERNION_GYRO;
    // Timestamp 0x01020304, then raw gyro 1.0, -2.0, 0.5, then quaternion w x y z
    // 0.5, -0.5, 0.25, 1.0, spelled out as IEEE-754 bytes.
    let payload = [
        0x04, 0x03, 0x02, 0x01, // timestamp
        0x00, 0x00, 0x80, 0x3F, // 1.0
        0x00, 0x00, 0x00, 0xC0, // -2.0
        0x00, 0x00, 0x00, 0x3F, // 0.5
        0x00, 0x00, 0x00, 0x3F, // 0.5
        0x00, 0x00, 0x00, 0xBF, // -0.5
        0x00, 0x00, 0x80, 0x3E, // 0.25
        0x00, 0x00, 0x80, 0x3F, // 1.0
    ];
    let d = decode_sensor_data(&payload, o).unwrap();
    assert_eq!(
        d,
        SensorData {
            timestamp: 0x0102_0304,
            gyro_raw: Some([1.0, -2.0, 0.5]),
            quaternion: Some([0.5, -0.5, 0.25, 1.0]),
            ..SensorData::default()
        }
    );
    assert_eq!(encode_sensor_data(&d, o).unwrap(), payload);
}

#[test]
fn f32_fields_come_in_the_fixed_order() {
    // Enabled out of order in the struct: heave, temperature, euler, angular velocity, raw acc.
    // Wire order: raw acc, angular velocity, euler, temperature, heave.
    let o = Outputs {
        heave: true,
        temperature: true,
        euler: true,
        angular_velocity: true,
        raw_acc: true,
        ..Outputs::default()
    };
    let mut payload = vec![7, 0, 0, 0];
    for v in [1.0f32, 2.0, 3.0] {
        payload.extend(f32le(v)); // raw acc
    }
    for v in [4.0f32, 5.0, 6.0] {
        payload.extend(f32le(v)); // angular velocity
    }
    for v in [7.0f32, 8.0, 9.0] {
        payload.extend(f32le(v)); // euler
    }
    payload.extend(f32le(25.5)); // temperature
    payload.extend(f32le(-0.25)); // heave
    assert_eq!(payload.len(), 4 + 11 * 4);
    let d = decode_sensor_data(&payload, o).unwrap();
    assert_eq!(d.timestamp, 7);
    assert_eq!(d.acc_raw, Some([1.0, 2.0, 3.0]));
    assert_eq!(d.angular_velocity, Some([4.0, 5.0, 6.0]));
    assert_eq!(d.euler, Some([7.0, 8.0, 9.0]));
    assert_eq!(d.temperature, Some(25.5));
    assert_eq!(d.heave, Some(-0.25));
    assert_eq!(d.gyro_raw, None);
    assert_eq!(d.quaternion, None);
    assert_eq!(d.pressure, None);
}

#[test]
fn low_precision_payload_uses_the_divisors() {
    let o = Outputs {
        low_precision: true,
        temperature: true,
        ..Outputs::QUATERNION_GYRO
    };
    let payload = [
        0x05, 0x00, 0x00, 0x00, // timestamp 5 (still a u32)
        0xE8, 0x03, // gyro 1000 / 1000
        0x0C, 0xFE, // gyro -500 / 1000
        0x01, 0x00, // gyro 1 / 1000
        0x10, 0x27, // q.w 10000 / 10000
        0x00, 0x00, // q.x 0
        0x78, 0xEC, // q.y -5000 / 10000
        0xFF, 0x7F, // q.z 32767 / 10000
        0xF6, 0x09, // temperature 2550 / 100
    ];
    let d = decode_sensor_data(&payload, o).unwrap();
    assert_eq!(d.timestamp, 5);
    assert_eq!(d.gyro_raw, Some([1.0, -0.5, 0.001]));
    assert_eq!(d.quaternion, Some([1.0, 0.0, -0.5, 3.2767]));
    assert_eq!(d.temperature, Some(25.5));
    assert_eq!(encode_sensor_data(&d, o).unwrap(), payload);
}

#[test]
fn low_precision_divisors_per_field() {
    // One value per field, raw i16 = 100 each: the decoded value is 100 / divisor.
    let all = Outputs::from_bits(torso_io::lpbus::outputs::bits::ALL);
    let mut payload = vec![0, 0, 0, 0];
    for _ in 0..26 {
        payload.extend(100i16.to_le_bytes());
    }
    let d = decode_sensor_data(&payload, all).unwrap();
    assert_eq!(d.gyro_raw, Some([0.1; 3]));
    assert_eq!(d.acc_raw, Some([0.1; 3]));
    assert_eq!(d.mag_raw, Some([1.0; 3]));
    assert_eq!(d.angular_velocity, Some([0.1; 3]));
    assert_eq!(d.quaternion, Some([0.01; 4]));
    assert_eq!(d.euler, Some([0.01; 3]));
    assert_eq!(d.linear_acc, Some([0.1; 3]));
    assert_eq!(d.pressure, Some(1.0));
    assert_eq!(d.altitude, Some(10.0));
    assert_eq!(d.temperature, Some(1.0));
    assert_eq!(d.heave, Some(0.1));
}

#[test]
fn wrong_length_is_an_error() {
    let o = Outputs::QUATERNION_GYRO;
    assert_eq!(payload_len(o), 32);
    for len in [0, 3, 4, 31, 33, 64] {
        assert_eq!(
            decode_sensor_data(&vec![0; len], o),
            Err(DataError::Length {
                expected: 32,
                actual: len
            })
        );
    }
    let lp = Outputs {
        low_precision: true,
        ..o
    };
    assert_eq!(payload_len(lp), 18);
    assert!(decode_sensor_data(&[0; 32], lp).is_err());
    assert!(decode_sensor_data(&[0; 18], lp).is_ok());
    // Only the timestamp when nothing is enabled.
    assert_eq!(
        decode_sensor_data(&[9, 0, 0, 0], Outputs::default())
            .unwrap()
            .timestamp,
        9
    );
}

#[test]
fn encoding_needs_every_enabled_field_and_range() {
    let o = Outputs::QUATERNION_GYRO;
    let d = SensorData {
        quaternion: Some([1.0, 0.0, 0.0, 0.0]),
        ..SensorData::default()
    };
    assert_eq!(
        encode_sensor_data(&d, o),
        Err(DataError::MissingField { field: "raw gyro" })
    );
    let lp = Outputs {
        low_precision: true,
        raw_gyro: false,
        ..o
    };
    // 3.2767 is the largest low-precision quaternion component; 3.28 is not.
    let big = SensorData {
        quaternion: Some([3.28, 0.0, 0.0, 0.0]),
        ..d
    };
    assert!(matches!(
        encode_sensor_data(&big, lp),
        Err(DataError::OutOfRange {
            field: "quaternion",
            ..
        })
    ));
    let nan = SensorData {
        quaternion: Some([f64::NAN, 0.0, 0.0, 0.0]),
        ..d
    };
    assert!(encode_sensor_data(&nan, lp).is_err());
}

/// The values per field in wire order, with the low-precision divisors, written out again
/// here from the format description.
const FIELDS: [(usize, f64); 11] = [
    (3, 1000.0),  // raw gyro
    (3, 1000.0),  // raw acc
    (3, 100.0),   // raw mag
    (3, 1000.0),  // angular velocity
    (4, 10000.0), // quaternion
    (3, 10000.0), // euler
    (3, 1000.0),  // linear acc
    (1, 100.0),   // pressure
    (1, 10.0),    // altitude
    (1, 100.0),   // temperature
    (1, 1000.0),  // heave
];

fn enabled(o: Outputs) -> [bool; 11] {
    [
        o.raw_gyro,
        o.raw_acc,
        o.raw_mag,
        o.angular_velocity,
        o.quaternion,
        o.euler,
        o.linear_acc,
        o.pressure,
        o.altitude,
        o.temperature,
        o.heave,
    ]
}

/// Builds a payload by hand from raw i16 codes (low precision) or f32 values.
fn build(ts: u32, o: Outputs, codes: &[i16]) -> (Vec<u8>, Vec<f64>) {
    let mut p = ts.to_le_bytes().to_vec();
    let mut values = Vec::new();
    let mut i = 0;
    for (on, (n, div)) in enabled(o).into_iter().zip(FIELDS) {
        if !on {
            continue;
        }
        for _ in 0..n {
            let c = codes[i % codes.len()];
            i += 1;
            if o.low_precision {
                p.extend(c.to_le_bytes());
                values.push(f64::from(c) / div);
            } else {
                let v = f32::from(c) / 7.0;
                p.extend(v.to_le_bytes());
                values.push(f64::from(v));
            }
        }
    }
    (p, values)
}

fn flatten(d: &SensorData) -> Vec<f64> {
    let mut v = Vec::new();
    let mut add = |s: Option<&[f64]>| v.extend(s.into_iter().flatten().copied());
    add(d.gyro_raw.as_ref().map(|a| &a[..]));
    add(d.acc_raw.as_ref().map(|a| &a[..]));
    add(d.mag_raw.as_ref().map(|a| &a[..]));
    add(d.angular_velocity.as_ref().map(|a| &a[..]));
    add(d.quaternion.as_ref().map(|a| &a[..]));
    add(d.euler.as_ref().map(|a| &a[..]));
    add(d.linear_acc.as_ref().map(|a| &a[..]));
    add(d.pressure.as_ref().map(std::slice::from_ref));
    add(d.altitude.as_ref().map(std::slice::from_ref));
    add(d.temperature.as_ref().map(std::slice::from_ref));
    add(d.heave.as_ref().map(std::slice::from_ref));
    v
}

proptest! {
    /// For any output bitset, a payload built by hand decodes to its values in order, and
    /// encodes back to the same bytes.
    #[test]
    fn any_bitset_decodes_hand_built_payloads(
        word in any::<u32>(),
        ts in any::<u32>(),
        codes in prop::collection::vec(any::<i16>(), 1..30),
    ) {
        let o = Outputs::from_bits(word);
        let (payload, values) = build(ts, o, &codes);
        prop_assert_eq!(payload.len(), payload_len(o));
        let d = decode_sensor_data(&payload, o).unwrap();
        prop_assert_eq!(d.timestamp, ts);
        prop_assert_eq!(flatten(&d), values);
        for (on, present) in enabled(o).into_iter().zip([
            d.gyro_raw.is_some(), d.acc_raw.is_some(), d.mag_raw.is_some(),
            d.angular_velocity.is_some(), d.quaternion.is_some(), d.euler.is_some(),
            d.linear_acc.is_some(), d.pressure.is_some(), d.altitude.is_some(),
            d.temperature.is_some(), d.heave.is_some(),
        ]) {
            prop_assert_eq!(on, present);
        }
        prop_assert_eq!(encode_sensor_data(&d, o).unwrap(), payload);
    }

    /// Any payload of the wrong length is an error, never a panic.
    #[test]
    fn any_length_is_checked(word in any::<u32>(), bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let o = Outputs::from_bits(word);
        let r = decode_sensor_data(&bytes, o);
        prop_assert_eq!(r.is_ok(), bytes.len() == payload_len(o));
    }
}
