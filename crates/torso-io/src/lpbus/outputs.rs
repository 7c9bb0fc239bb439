//! The SET_TRANSMIT_DATA output bitset of the legacy (V0) LPMS-B2 commands.
//!
//! Bits: 9 pressure, 10 raw mag, 11 raw acc, 12 raw gyro, 13 temperature, 14 heave,
//! 16 angular velocity, 17 Euler, 18 quaternion, 19 altitude, 21 linear acc, 22 16-bit
//! low-precision mode. (IG1 sensors use another table; this is not it.)

/// Bit positions in the output word.
pub mod bits {
    /// Barometric pressure.
    pub const PRESSURE: u32 = 1 << 9;
    /// Raw magnetometer (3 values).
    pub const RAW_MAG: u32 = 1 << 10;
    /// Raw accelerometer (3 values).
    pub const RAW_ACC: u32 = 1 << 11;
    /// Raw gyroscope (3 values).
    pub const RAW_GYRO: u32 = 1 << 12;
    /// Temperature.
    pub const TEMPERATURE: u32 = 1 << 13;
    /// Heave motion.
    pub const HEAVE: u32 = 1 << 14;
    /// Angular velocity (3 values).
    pub const ANGULAR_VELOCITY: u32 = 1 << 16;
    /// Euler angles (3 values).
    pub const EULER: u32 = 1 << 17;
    /// Orientation quaternion (4 values, w x y z).
    pub const QUATERNION: u32 = 1 << 18;
    /// Altitude.
    pub const ALTITUDE: u32 = 1 << 19;
    /// Linear acceleration (3 values).
    pub const LINEAR_ACC: u32 = 1 << 21;
    /// Every value as an `i16` with a fixed divisor instead of an `f32`.
    pub const LOW_PRECISION: u32 = 1 << 22;
    /// Every bit this module knows.
    pub const ALL: u32 = PRESSURE
        | RAW_MAG
        | RAW_ACC
        | RAW_GYRO
        | TEMPERATURE
        | HEAVE
        | ANGULAR_VELOCITY
        | EULER
        | QUATERNION
        | ALTITUDE
        | LINEAR_ACC
        | LOW_PRECISION;
}

/// Which values the sensor transmits, and in which precision.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Outputs {
    /// Raw gyroscope, rad/s (3 values).
    pub raw_gyro: bool,
    /// Raw accelerometer, g (3 values).
    pub raw_acc: bool,
    /// Raw magnetometer, µT (3 values).
    pub raw_mag: bool,
    /// Angular velocity (3 values).
    pub angular_velocity: bool,
    /// Orientation quaternion w, x, y, z.
    pub quaternion: bool,
    /// Euler angles, rad (3 values).
    pub euler: bool,
    /// Linear acceleration (3 values).
    pub linear_acc: bool,
    /// Pressure.
    pub pressure: bool,
    /// Altitude.
    pub altitude: bool,
    /// Temperature.
    pub temperature: bool,
    /// Heave motion.
    pub heave: bool,
    /// 16-bit low-precision mode.
    pub low_precision: bool,
}

impl Outputs {
    /// Quaternion and raw gyro in `f32`: what the torso driver streams.
    pub const QUATERNION_GYRO: Outputs = Outputs {
        raw_gyro: true,
        raw_acc: false,
        raw_mag: false,
        angular_velocity: false,
        quaternion: true,
        euler: false,
        linear_acc: false,
        pressure: false,
        altitude: false,
        temperature: false,
        heave: false,
        low_precision: false,
    };

    /// The output word for SET_TRANSMIT_DATA.
    pub const fn bits(self) -> u32 {
        flag(self.pressure, bits::PRESSURE)
            | flag(self.raw_mag, bits::RAW_MAG)
            | flag(self.raw_acc, bits::RAW_ACC)
            | flag(self.raw_gyro, bits::RAW_GYRO)
            | flag(self.temperature, bits::TEMPERATURE)
            | flag(self.heave, bits::HEAVE)
            | flag(self.angular_velocity, bits::ANGULAR_VELOCITY)
            | flag(self.euler, bits::EULER)
            | flag(self.quaternion, bits::QUATERNION)
            | flag(self.altitude, bits::ALTITUDE)
            | flag(self.linear_acc, bits::LINEAR_ACC)
            | flag(self.low_precision, bits::LOW_PRECISION)
    }

    /// The outputs set in `word`; bits outside [`bits::ALL`] are ignored.
    pub const fn from_bits(word: u32) -> Self {
        Outputs {
            raw_gyro: word & bits::RAW_GYRO != 0,
            raw_acc: word & bits::RAW_ACC != 0,
            raw_mag: word & bits::RAW_MAG != 0,
            angular_velocity: word & bits::ANGULAR_VELOCITY != 0,
            quaternion: word & bits::QUATERNION != 0,
            euler: word & bits::EULER != 0,
            linear_acc: word & bits::LINEAR_ACC != 0,
            pressure: word & bits::PRESSURE != 0,
            altitude: word & bits::ALTITUDE != 0,
            temperature: word & bits::TEMPERATURE != 0,
            heave: word & bits::HEAVE != 0,
            low_precision: word & bits::LOW_PRECISION != 0,
        }
    }
}

const fn flag(on: bool, bit: u32) -> u32 {
    if on { bit } else { 0 }
}
