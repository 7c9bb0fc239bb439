//! The emulated SPI bus and the board's GPIO lines: [`EmulatedBus`] routes bytes to the chip
//! whose chip select is low.

use core::convert::Infallible;
use std::sync::{Arc, Mutex};

use embedded_hal::digital::{self, InputPin, OutputPin};
use embedded_hal::spi::{self, SpiBus};

use super::ads_model::AdsModel;
use super::dac_model::DacModel;
use crate::adda::lock::lock;

/// Everything behind the bus, pins and handles.
#[derive(Debug)]
pub(crate) struct Hardware {
    pub(crate) ads: AdsModel,
    pub(crate) dac: DacModel,
    pub(crate) ads_selected: bool,
    pub(crate) dac_selected: bool,
    /// AIN0..AIN7 and AINCOM, in volts.
    pub(crate) inputs: [f64; 9],
    pub(crate) stalled: bool,
    pub(crate) bus_conflicts: u64,
}

pub(crate) type SharedHardware = Arc<Mutex<Hardware>>;

/// An emulated bus error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EmuBusError {
    /// Both chip selects were low during a transfer.
    #[error("emulated SPI bus: both chip selects are low")]
    BothSelected,
}

impl spi::Error for EmuBusError {
    fn kind(&self) -> spi::ErrorKind {
        spi::ErrorKind::ChipSelectFault
    }
}

#[derive(Clone, Copy)]
enum Target {
    None,
    Ads,
    Dac,
}

/// The emulated SPI bus (mode 1, any speed). Bytes go to the chip whose chip select is low;
/// with none selected they are lost and MISO reads 0xFF.
#[derive(Debug)]
pub struct EmulatedBus {
    pub(crate) hw: SharedHardware,
}

impl EmulatedBus {
    fn target(hw: &mut Hardware) -> Result<Target, EmuBusError> {
        match (hw.ads_selected, hw.dac_selected) {
            (true, true) => {
                hw.bus_conflicts += 1;
                Err(EmuBusError::BothSelected)
            }
            (true, false) => Ok(Target::Ads),
            (false, true) => Ok(Target::Dac),
            (false, false) => Ok(Target::None),
        }
    }

    /// One byte each way: `mosi` is `None` for a read (the chip ignores MOSI then).
    fn exchange(hw: &mut Hardware, target: Target, mosi: Option<u8>) -> u8 {
        match target {
            Target::None => 0xFF,
            Target::Ads => {
                let miso = hw.ads.read_byte();
                if let Some(b) = mosi {
                    hw.ads.write_byte(b);
                }
                miso
            }
            Target::Dac => {
                if let Some(b) = mosi {
                    hw.dac.write_byte(b);
                }
                // The DAC8532 has no data output.
                0xFF
            }
        }
    }
}

impl spi::ErrorType for EmulatedBus {
    type Error = EmuBusError;
}

impl SpiBus for EmulatedBus {
    fn read(&mut self, words: &mut [u8]) -> Result<(), EmuBusError> {
        let mut hw = lock(&self.hw);
        let target = Self::target(&mut hw)?;
        for w in words {
            *w = Self::exchange(&mut hw, target, None);
        }
        Ok(())
    }

    fn write(&mut self, words: &[u8]) -> Result<(), EmuBusError> {
        let mut hw = lock(&self.hw);
        let target = Self::target(&mut hw)?;
        for &w in words {
            Self::exchange(&mut hw, target, Some(w));
        }
        Ok(())
    }

    fn transfer(&mut self, read: &mut [u8], write: &[u8]) -> Result<(), EmuBusError> {
        let mut hw = lock(&self.hw);
        let target = Self::target(&mut hw)?;
        for i in 0..read.len().max(write.len()) {
            // Past the end of `write` the bus clocks out zeros.
            let mosi = write.get(i).copied().unwrap_or(0);
            let miso = Self::exchange(&mut hw, target, Some(mosi));
            if let Some(slot) = read.get_mut(i) {
                *slot = miso;
            }
        }
        Ok(())
    }

    fn transfer_in_place(&mut self, words: &mut [u8]) -> Result<(), EmuBusError> {
        let mut hw = lock(&self.hw);
        let target = Self::target(&mut hw)?;
        for w in words {
            *w = Self::exchange(&mut hw, target, Some(*w));
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), EmuBusError> {
        Ok(())
    }
}

/// Which chip a chip select belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chip {
    /// The ADS1256.
    Ads1256,
    /// The DAC8532.
    Dac8532,
}

/// An emulated chip select (active low).
#[derive(Debug)]
pub struct EmuCs {
    pub(crate) hw: SharedHardware,
    pub(crate) chip: Chip,
}

impl digital::ErrorType for EmuCs {
    type Error = Infallible;
}

impl OutputPin for EmuCs {
    fn set_low(&mut self) -> Result<(), Infallible> {
        let mut hw = lock(&self.hw);
        match self.chip {
            Chip::Ads1256 => hw.ads_selected = true,
            Chip::Dac8532 => hw.dac_selected = true,
        }
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        let mut hw = lock(&self.hw);
        match self.chip {
            Chip::Ads1256 => {
                hw.ads_selected = false;
                hw.ads.deselect();
            }
            Chip::Dac8532 => {
                hw.dac_selected = false;
                hw.dac.deselect();
            }
        }
        Ok(())
    }
}

/// The emulated ADS1256 DRDY output (low when a conversion is ready). Each read is one step
/// of the chip's time.
#[derive(Debug)]
pub struct EmuDrdy {
    pub(crate) hw: SharedHardware,
}

impl digital::ErrorType for EmuDrdy {
    type Error = Infallible;
}

impl InputPin for EmuDrdy {
    fn is_high(&mut self) -> Result<bool, Infallible> {
        self.is_low().map(|low| !low)
    }

    fn is_low(&mut self) -> Result<bool, Infallible> {
        let mut hw = lock(&self.hw);
        let Hardware {
            ads,
            inputs,
            stalled,
            ..
        } = &mut *hw;
        Ok(ads.poll_drdy(inputs, *stalled))
    }
}

/// The emulated ADS1256 RESET input (active low).
#[derive(Debug)]
pub struct EmuReset {
    pub(crate) hw: SharedHardware,
}

impl digital::ErrorType for EmuReset {
    type Error = Infallible;
}

impl OutputPin for EmuReset {
    fn set_low(&mut self) -> Result<(), Infallible> {
        lock(&self.hw).ads.set_reset_line(false);
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        lock(&self.hw).ads.set_reset_line(true);
        Ok(())
    }
}

/// Keeps `Arc` and `Mutex` in one place for the handles.
pub(crate) fn shared(hw: Hardware) -> SharedHardware {
    Arc::new(Mutex::new(hw))
}
