//! Errors of the ADS1256 driver.

use core::fmt;

/// Which wait in [`init`](super::Ads1256::init) ran out of budget.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitStage {
    /// DRDY after the hardware reset.
    Reset,
    /// DRDY after SELFCAL.
    SelfCalibration,
}

impl fmt::Display for InitStage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Reset => "the reset",
            Self::SelfCalibration => "self-calibration",
        })
    }
}

/// An ADS1256 driver error; `SE` is the SPI device's error, `PE` the DRDY/RESET pins' error.
#[derive(Debug, thiserror::Error)]
pub enum Error<SE, PE> {
    /// The SPI transaction failed.
    #[error("ADS1256 SPI transfer failed: {0:?}")]
    Spi(SE),
    /// The DRDY line could not be read.
    #[error("ADS1256 DRDY line could not be read: {0:?}")]
    Drdy(PE),
    /// The RESET line could not be driven.
    #[error("ADS1256 RESET line could not be driven: {0:?}")]
    Reset(PE),
    /// No conversion on `channel` within the budget.
    #[error("ADS1256 DRDY did not fall within {budget_us} µs reading AIN{channel}")]
    DrdyTimeout {
        /// The channel being read.
        channel: u8,
        /// The budget that ran out, in µs.
        budget_us: u32,
    },
    /// DRDY did not fall during `init`.
    #[error("ADS1256 DRDY did not fall within {budget_us} µs after {stage}")]
    InitTimeout {
        /// Which wait.
        stage: InitStage,
        /// The budget that ran out, in µs.
        budget_us: u32,
    },
    /// STATUS does not carry the ADS1256 id: the bus, chip select or MISO is wrong.
    #[error("ADS1256 chip id is {found} (STATUS {status:#04x}), expected 3")]
    ChipId {
        /// STATUS bits 7:4 as read.
        found: u8,
        /// The whole STATUS byte.
        status: u8,
    },
    /// A register read back differently from what `init` wrote.
    #[error("ADS1256 register {register} reads {read:#04x} after writing {wrote:#04x}")]
    ConfigMismatch {
        /// The register address.
        register: u8,
        /// The value written (writable bits only for STATUS).
        wrote: u8,
        /// The value read (writable bits only for STATUS).
        read: u8,
    },
    /// Channels are AIN0 to AIN7.
    #[error("ADS1256 has no input AIN{0} (AIN0 to AIN7)")]
    InvalidChannel(u8),
    /// A register range outside STATUS..=FSC2, or empty.
    #[error("ADS1256 register range of {len} from {start} is outside 0..=10 or empty")]
    InvalidRegister {
        /// The first register.
        start: u8,
        /// The number of registers.
        len: usize,
    },
    /// `read_volts` got a different number of channels and output slots.
    #[error("{channels} channels but {outputs} output slots")]
    LengthMismatch {
        /// Channels asked for.
        channels: usize,
        /// Output slots given.
        outputs: usize,
    },
}
