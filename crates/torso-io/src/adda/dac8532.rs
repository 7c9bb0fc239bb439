//! DAC8532 16-bit two-channel DAC driver over an embedded-hal `SpiDevice`.
//!
//! Each write is one 3-byte transaction `[command, code high, code low]`; command 0x30 writes
//! buffer A and loads both outputs, 0x34 does the same for buffer B. The code is
//! `round(V / Vref · 65535)` with Vref 5.0 V on the board.
//!
//! **Out-of-range volts are rejected, never clamped and never skipped silently:** a value
//! outside `0..=Vref` (or NaN) returns [`Error::OutOfRange`] and nothing is written, so the
//! output keeps its previous value. Clamping is the caller's explicit choice
//! ([`DriveMapping`](crate::adda::DriveMapping) clamps the command before it gets here).

use embedded_hal::spi::{Mode, SpiDevice};

use crate::adda::ConfigError;

/// SPI mode 1 (data latched on the falling SCLK edge), the same as the ADS1256 on this bus.
pub const MODE: Mode = embedded_hal::spi::MODE_1;
/// The board's reference voltage.
pub const DEFAULT_VREF_VOLTS: f64 = 5.0;
/// Highest code.
pub const MAX_CODE: u16 = u16::MAX;

/// A DAC output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Output A.
    A,
    /// Output B.
    B,
}

impl Channel {
    /// The command byte: write this channel's buffer and load both outputs.
    pub const fn command(self) -> u8 {
        match self {
            Self::A => 0x30,
            Self::B => 0x34,
        }
    }
}

impl core::fmt::Display for Channel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::A => "A",
            Self::B => "B",
        })
    }
}

/// A DAC8532 driver error; `SE` is the SPI device's error.
#[derive(Debug, thiserror::Error)]
pub enum Error<SE> {
    /// The SPI transaction failed.
    #[error("DAC8532 SPI transfer failed: {0:?}")]
    Spi(SE),
    /// The voltage is outside `0..=vref_volts` or not a number; nothing was written.
    #[error("DAC8532 channel {channel}: {volts} V is outside 0..={vref_volts} V, not written")]
    OutOfRange {
        /// The channel.
        channel: Channel,
        /// The voltage asked for.
        volts: f64,
        /// The reference (full scale).
        vref_volts: f64,
    },
}

/// The DAC8532 on an `SpiDevice`.
pub struct Dac8532<SPI> {
    spi: SPI,
    vref_volts: f64,
}

impl<SPI: SpiDevice> Dac8532<SPI> {
    /// A driver with reference `vref_volts` (finite and positive).
    pub fn new(spi: SPI, vref_volts: f64) -> Result<Self, ConfigError> {
        let vref_volts = ConfigError::positive("dac vref_volts", vref_volts)?;
        Ok(Self { spi, vref_volts })
    }

    /// The reference voltage (full scale).
    pub fn vref_volts(&self) -> f64 {
        self.vref_volts
    }

    /// Gives back the bus.
    pub fn release(self) -> SPI {
        self.spi
    }

    /// `round(volts / Vref · 65535)`, or `None` outside `0..=Vref` or for NaN.
    pub fn volts_to_code(&self, volts: f64) -> Option<u16> {
        if !(0.0..=self.vref_volts).contains(&volts) {
            return None;
        }
        let code = (volts / self.vref_volts * f64::from(MAX_CODE)).round();
        // In range by the check above; the conversion saturates anyway.
        Some(code as u16)
    }

    /// Writes `code` to `channel`.
    pub fn set_code(&mut self, channel: Channel, code: u16) -> Result<(), Error<SPI::Error>> {
        let [hi, lo] = code.to_be_bytes();
        self.spi
            .write(&[channel.command(), hi, lo])
            .map_err(Error::Spi)
    }

    /// Sets `channel` to `volts` and returns the code written; see the module doc for
    /// out-of-range values.
    pub fn set_volts(&mut self, channel: Channel, volts: f64) -> Result<u16, Error<SPI::Error>> {
        let code = self.volts_to_code(volts).ok_or(Error::OutOfRange {
            channel,
            volts,
            vref_volts: self.vref_volts,
        })?;
        self.set_code(channel, code)?;
        Ok(code)
    }
}
