//! ADS1256 configuration: PGA gain, data rate, input buffer, reference and DRDY budgets.

use crate::adda::ConfigError;

/// Programmable gain (ADCON bits 2:0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Gain {
    /// ×1: ±2·Vref full scale (±5 V on the board).
    #[default]
    X1,
    /// ×2.
    X2,
    /// ×4.
    X4,
    /// ×8.
    X8,
    /// ×16.
    X16,
    /// ×32.
    X32,
    /// ×64.
    X64,
}

impl Gain {
    /// The ADCON PGA bits.
    pub const fn bits(self) -> u8 {
        match self {
            Self::X1 => 0,
            Self::X2 => 1,
            Self::X4 => 2,
            Self::X8 => 3,
            Self::X16 => 4,
            Self::X32 => 5,
            Self::X64 => 6,
        }
    }

    /// The gain factor (1 to 64).
    pub const fn factor(self) -> u32 {
        1 << self.bits()
    }
}

/// Data rate (the DRATE codes of the datasheet's table).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // each variant is its rate in samples per second
pub enum DataRate {
    Sps30000,
    Sps15000,
    Sps7500,
    Sps3750,
    /// The default: five channels take a few milliseconds, inside a 100 Hz loop.
    #[default]
    Sps2000,
    Sps1000,
    Sps500,
    Sps100,
    Sps60,
    Sps50,
    Sps30,
    Sps25,
    Sps15,
    Sps10,
    Sps5,
    Sps2_5,
}

impl DataRate {
    /// The DRATE register code.
    pub const fn code(self) -> u8 {
        match self {
            Self::Sps30000 => 0xF0,
            Self::Sps15000 => 0xE0,
            Self::Sps7500 => 0xD0,
            Self::Sps3750 => 0xC0,
            Self::Sps2000 => 0xB0,
            Self::Sps1000 => 0xA1,
            Self::Sps500 => 0x92,
            Self::Sps100 => 0x82,
            Self::Sps60 => 0x72,
            Self::Sps50 => 0x63,
            Self::Sps30 => 0x53,
            Self::Sps25 => 0x43,
            Self::Sps15 => 0x33,
            Self::Sps10 => 0x23,
            Self::Sps5 => 0x13,
            Self::Sps2_5 => 0x03,
        }
    }

    /// Samples per second.
    pub const fn samples_per_second(self) -> f64 {
        match self {
            Self::Sps30000 => 30_000.0,
            Self::Sps15000 => 15_000.0,
            Self::Sps7500 => 7_500.0,
            Self::Sps3750 => 3_750.0,
            Self::Sps2000 => 2_000.0,
            Self::Sps1000 => 1_000.0,
            Self::Sps500 => 500.0,
            Self::Sps100 => 100.0,
            Self::Sps60 => 60.0,
            Self::Sps50 => 50.0,
            Self::Sps30 => 30.0,
            Self::Sps25 => 25.0,
            Self::Sps15 => 15.0,
            Self::Sps10 => 10.0,
            Self::Sps5 => 5.0,
            Self::Sps2_5 => 2.5,
        }
    }
}

/// How the ADS1256 is set up by [`init`](super::Ads1256::init) and how long the driver waits
/// for DRDY.
///
/// The DRDY budgets count the delays the driver asks for (`drdy_poll_us` each), so the wall
/// time spent is at least the budget; with `thread::sleep` delays it is somewhat longer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// PGA gain.
    pub gain: Gain,
    /// Data rate.
    pub data_rate: DataRate,
    /// Analog input buffer. Off by default: with it on, the inputs must stay below AVDD − 2 V
    /// (3 V), and the FSR dividers reach 5 V.
    pub input_buffer: bool,
    /// Reference voltage (2.5 V on the board).
    pub vref_volts: f64,
    /// Budget for one conversion after SYNC/WAKEUP, in µs. It must exceed the settling time
    /// of `data_rate` (under 1 ms at 2000 SPS).
    pub drdy_timeout_us: u32,
    /// Budget for the waits in `init` (after the reset and after self-calibration), in µs.
    pub init_timeout_us: u32,
    /// Step between two DRDY polls, in µs.
    pub drdy_poll_us: u32,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            gain: Gain::X1,
            data_rate: DataRate::Sps2000,
            input_buffer: false,
            vref_volts: 2.5,
            drdy_timeout_us: 5_000,
            init_timeout_us: 1_000_000,
            drdy_poll_us: 10,
        }
    }
}

impl Config {
    /// Checks the values a driver cannot work with.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::positive("vref_volts", self.vref_volts)?;
        if self.drdy_poll_us == 0 {
            return Err(ConfigError::new("drdy_poll_us", "must be at least 1 µs"));
        }
        Ok(())
    }

    /// The STATUS value written by `init` (MSB first, no auto-calibration, buffer bit).
    pub const fn status_byte(&self) -> u8 {
        if self.input_buffer {
            super::regs::STATUS_BUFEN
        } else {
            0
        }
    }

    /// The ADCON value written by `init` (clock output off, sensor detect off, PGA bits).
    pub const fn adcon_byte(&self) -> u8 {
        self.gain.bits()
    }
}
