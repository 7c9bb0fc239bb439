//! The GET_SENSOR_DATA payload: decode and encode for a given output bitset.
//!
//! A u32 LE timestamp, then the enabled fields in this fixed order: raw gyro (3), raw acc (3),
//! raw mag (3), angular velocity (3), quaternion (4, w x y z), Euler (3), linear acc (3),
//! pressure, altitude, temperature, heave. Each value is an `f32` LE, or in low-precision mode
//! an `i16` LE to divide by: gyro, angular velocity, acc, linear acc, heave 1000; mag 100;
//! quaternion, Euler 10000; pressure 100; altitude 10; temperature 100. Values are returned as
//! sent (no unit conversion).

use super::outputs::Outputs;

/// The values of one GET_SENSOR_DATA frame; a field is `Some` exactly when its output is on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorData {
    /// The sensor's timestamp (a sample counter, to be confirmed on the real sensor).
    pub timestamp: u32,
    /// Raw gyroscope, rad/s.
    pub gyro_raw: Option<[f64; 3]>,
    /// Raw accelerometer, g.
    pub acc_raw: Option<[f64; 3]>,
    /// Raw magnetometer, µT.
    pub mag_raw: Option<[f64; 3]>,
    /// Angular velocity.
    pub angular_velocity: Option<[f64; 3]>,
    /// Orientation quaternion, w x y z.
    pub quaternion: Option<[f64; 4]>,
    /// Euler angles, rad.
    pub euler: Option<[f64; 3]>,
    /// Linear acceleration.
    pub linear_acc: Option<[f64; 3]>,
    /// Pressure.
    pub pressure: Option<f64>,
    /// Altitude.
    pub altitude: Option<f64>,
    /// Temperature.
    pub temperature: Option<f64>,
    /// Heave motion.
    pub heave: Option<f64>,
}

/// Why a payload cannot be decoded or encoded.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DataError {
    /// The payload length does not match the output bitset.
    #[error("sensor data payload is {actual} bytes, the output bitset needs {expected}")]
    Length {
        /// Bytes the bitset implies.
        expected: usize,
        /// Bytes received.
        actual: usize,
    },
    /// An output is enabled but the value to encode is missing.
    #[error("output {field} is enabled but has no value")]
    MissingField {
        /// The field.
        field: &'static str,
    },
    /// A value does not fit the low-precision `i16` encoding (or is not finite).
    #[error("{field} value {value} does not fit the 16-bit low-precision encoding")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
    },
}

/// The payload fields, in wire order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Field {
    GyroRaw,
    AccRaw,
    MagRaw,
    AngularVelocity,
    Quaternion,
    Euler,
    LinearAcc,
    Pressure,
    Altitude,
    Temperature,
    Heave,
}

const ORDER: [Field; 11] = [
    Field::GyroRaw,
    Field::AccRaw,
    Field::MagRaw,
    Field::AngularVelocity,
    Field::Quaternion,
    Field::Euler,
    Field::LinearAcc,
    Field::Pressure,
    Field::Altitude,
    Field::Temperature,
    Field::Heave,
];

impl Field {
    fn name(self) -> &'static str {
        match self {
            Field::GyroRaw => "raw gyro",
            Field::AccRaw => "raw acc",
            Field::MagRaw => "raw mag",
            Field::AngularVelocity => "angular velocity",
            Field::Quaternion => "quaternion",
            Field::Euler => "euler",
            Field::LinearAcc => "linear acc",
            Field::Pressure => "pressure",
            Field::Altitude => "altitude",
            Field::Temperature => "temperature",
            Field::Heave => "heave",
        }
    }

    fn count(self) -> usize {
        match self {
            Field::Quaternion => 4,
            Field::Pressure | Field::Altitude | Field::Temperature | Field::Heave => 1,
            _ => 3,
        }
    }

    fn divisor(self) -> f64 {
        match self {
            Field::GyroRaw
            | Field::AccRaw
            | Field::AngularVelocity
            | Field::LinearAcc
            | Field::Heave => 1000.0,
            Field::MagRaw | Field::Pressure | Field::Temperature => 100.0,
            Field::Quaternion | Field::Euler => 10000.0,
            Field::Altitude => 10.0,
        }
    }

    fn enabled(self, o: Outputs) -> bool {
        match self {
            Field::GyroRaw => o.raw_gyro,
            Field::AccRaw => o.raw_acc,
            Field::MagRaw => o.raw_mag,
            Field::AngularVelocity => o.angular_velocity,
            Field::Quaternion => o.quaternion,
            Field::Euler => o.euler,
            Field::LinearAcc => o.linear_acc,
            Field::Pressure => o.pressure,
            Field::Altitude => o.altitude,
            Field::Temperature => o.temperature,
            Field::Heave => o.heave,
        }
    }

    fn get(self, d: &SensorData) -> Option<&[f64]> {
        match self {
            Field::GyroRaw => d.gyro_raw.as_ref().map(|a| a.as_slice()),
            Field::AccRaw => d.acc_raw.as_ref().map(|a| a.as_slice()),
            Field::MagRaw => d.mag_raw.as_ref().map(|a| a.as_slice()),
            Field::AngularVelocity => d.angular_velocity.as_ref().map(|a| a.as_slice()),
            Field::Quaternion => d.quaternion.as_ref().map(|a| a.as_slice()),
            Field::Euler => d.euler.as_ref().map(|a| a.as_slice()),
            Field::LinearAcc => d.linear_acc.as_ref().map(|a| a.as_slice()),
            Field::Pressure => d.pressure.as_ref().map(std::slice::from_ref),
            Field::Altitude => d.altitude.as_ref().map(std::slice::from_ref),
            Field::Temperature => d.temperature.as_ref().map(std::slice::from_ref),
            Field::Heave => d.heave.as_ref().map(std::slice::from_ref),
        }
    }

    /// Stores the first `self.count()` of `v` into `d`.
    fn set(self, d: &mut SensorData, v: [f64; 4]) {
        let v3 = [v[0], v[1], v[2]];
        match self {
            Field::GyroRaw => d.gyro_raw = Some(v3),
            Field::AccRaw => d.acc_raw = Some(v3),
            Field::MagRaw => d.mag_raw = Some(v3),
            Field::AngularVelocity => d.angular_velocity = Some(v3),
            Field::Quaternion => d.quaternion = Some(v),
            Field::Euler => d.euler = Some(v3),
            Field::LinearAcc => d.linear_acc = Some(v3),
            Field::Pressure => d.pressure = Some(v[0]),
            Field::Altitude => d.altitude = Some(v[0]),
            Field::Temperature => d.temperature = Some(v[0]),
            Field::Heave => d.heave = Some(v[0]),
        }
    }
}

/// The number of values (not bytes) after the timestamp for `outputs`.
pub fn value_count(outputs: Outputs) -> usize {
    ORDER
        .iter()
        .filter(|f| f.enabled(outputs))
        .map(|f| f.count())
        .sum()
}

/// The payload length in bytes for `outputs`.
pub fn payload_len(outputs: Outputs) -> usize {
    let width = if outputs.low_precision { 2 } else { 4 };
    4 + width * value_count(outputs)
}

/// Decodes a GET_SENSOR_DATA payload sent with `outputs` in force.
pub fn decode_sensor_data(payload: &[u8], outputs: Outputs) -> Result<SensorData, DataError> {
    let expected = payload_len(outputs);
    if payload.len() != expected {
        return Err(DataError::Length {
            expected,
            actual: payload.len(),
        });
    }
    let short = DataError::Length {
        expected,
        actual: payload.len(),
    };
    let (ts, mut rest) = payload.split_first_chunk::<4>().ok_or(short)?;
    let mut d = SensorData {
        timestamp: u32::from_le_bytes(*ts),
        ..SensorData::default()
    };
    for field in ORDER.into_iter().filter(|f| f.enabled(outputs)) {
        let mut values = [0.0f64; 4];
        for v in values.iter_mut().take(field.count()) {
            if outputs.low_precision {
                let (b, r) = rest.split_first_chunk::<2>().ok_or(short)?;
                *v = f64::from(i16::from_le_bytes(*b)) / field.divisor();
                rest = r;
            } else {
                let (b, r) = rest.split_first_chunk::<4>().ok_or(short)?;
                *v = f64::from(f32::from_le_bytes(*b));
                rest = r;
            }
        }
        field.set(&mut d, values);
    }
    Ok(d)
}

/// Encodes `data` as a GET_SENSOR_DATA payload for `outputs`; fields whose output is off are
/// ignored. Values are rounded to `f32`, or in low-precision mode scaled by the divisor and
/// rounded to the nearest `i16`.
pub fn encode_sensor_data(data: &SensorData, outputs: Outputs) -> Result<Vec<u8>, DataError> {
    let mut out = Vec::with_capacity(payload_len(outputs));
    out.extend_from_slice(&data.timestamp.to_le_bytes());
    for field in ORDER.into_iter().filter(|f| f.enabled(outputs)) {
        let vals = field.get(data).ok_or(DataError::MissingField {
            field: field.name(),
        })?;
        for &v in vals {
            if outputs.low_precision {
                let scaled = (v * field.divisor()).round();
                if !(scaled >= f64::from(i16::MIN) && scaled <= f64::from(i16::MAX)) {
                    return Err(DataError::OutOfRange {
                        field: field.name(),
                        value: v,
                    });
                }
                out.extend_from_slice(&(scaled as i16).to_le_bytes());
            } else {
                out.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
    }
    Ok(out)
}
