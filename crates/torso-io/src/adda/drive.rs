//! The [`Drive`] trait: what the control loop and the watchdog command, whatever the output.

use core::fmt;

use crate::adda::ConfigError;

/// A wheel, naming a direction line in errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wheel {
    /// The left wheel (DAC channel A in the wheel mapping).
    Left,
    /// The right wheel (DAC channel B).
    Right,
}

impl fmt::Display for Wheel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Left => "left",
            Self::Right => "right",
        })
    }
}

/// Why a drive command failed. Plain data (the hardware error is kept as text), so it can
/// cross threads and be compared in tests.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriveError {
    /// A DAC write failed or was refused.
    #[error("drive DAC: {0}")]
    Dac(String),
    /// A direction line could not be set.
    #[error("drive {wheel} direction line: {detail}")]
    Direction {
        /// Which line.
        wheel: Wheel,
        /// The pin's error.
        detail: String,
    },
    /// The mapping or wiring cannot be used.
    #[error("drive configuration: {0}")]
    Config(#[from] ConfigError),
    /// Any other failure (test doubles use it for injected faults).
    #[error("drive: {0}")]
    Other(String),
}

/// A drive output: velocity commands in, and a neutral (no motion) command that must work
/// from any state.
///
/// Implementations send neutral themselves when a command fails part way.
pub trait Drive {
    /// Commands `v` (m/s, forward positive) and `w` (rad/s, counter-clockwise positive).
    /// Non-finite values command neutral.
    fn send(&mut self, v: f64, w: f64) -> Result<(), DriveError>;

    /// Commands no motion.
    fn neutral(&mut self) -> Result<(), DriveError>;
}

impl<D: Drive + ?Sized> Drive for Box<D> {
    fn send(&mut self, v: f64, w: f64) -> Result<(), DriveError> {
        (**self).send(v, w)
    }

    fn neutral(&mut self) -> Result<(), DriveError> {
        (**self).neutral()
    }
}

impl<D: Drive + ?Sized> Drive for &mut D {
    fn send(&mut self, v: f64, w: f64) -> Result<(), DriveError> {
        (**self).send(v, w)
    }

    fn neutral(&mut self) -> Result<(), DriveError> {
        (**self).neutral()
    }
}
