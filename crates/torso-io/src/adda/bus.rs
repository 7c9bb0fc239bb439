//! Both chips on one SPI bus with two GPIO chip selects, as wired on the Waveshare board.
//!
//! The board drives the ADS1256 and DAC8532 chip selects from GPIO, so the bus is one
//! [`SpiBus`] (on Linux a `SpidevBus` with the kernel chip select off) behind a [`Mutex`], and
//! each chip gets an embedded-hal-bus [`MutexDevice`] with its own CS pin. The mutex keeps
//! a transaction whole when the ADC is read on the control thread while the watchdog
//! thread writes the DAC.
//!
//! For a `'static` board (needed to hand the DAC to the [`Watchdog`](crate::adda::Watchdog)
//! thread) put the bus in [`leak_bus`].

use std::sync::Mutex;
use std::time::Duration;

use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::spi::SpiBus;
use embedded_hal_bus::spi::MutexDevice;

use crate::adda::{Ads1256, ConfigError, Dac8532, ads1256};

/// The two drivers of one board, each on its own [`MutexDevice`] of the shared bus.
pub struct Board<'a, BUS, CS, DRDY, RST, D> {
    /// The ADS1256.
    pub adc: Ads1256<MutexDevice<'a, BUS, CS, D>, DRDY, RST, D>,
    /// The DAC8532.
    pub dac: Dac8532<MutexDevice<'a, BUS, CS, D>>,
}

/// What [`board`] returns.
pub type BoardResult<'a, BUS, CS, DRDY, RST, D> = Result<
    Board<'a, BUS, CS, DRDY, RST, D>,
    BoardError<<CS as embedded_hal::digital::ErrorType>::Error>,
>;

/// Why [`board`] failed.
#[derive(Debug, thiserror::Error)]
pub enum BoardError<CE> {
    /// A chip select could not be driven high (deselected) at start.
    #[error("cannot deselect the {chip} chip select: {source:?}")]
    ChipSelect {
        /// "ADS1256" or "DAC8532".
        chip: &'static str,
        /// The pin's error.
        source: CE,
    },
    /// A driver configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// Builds both drivers on `bus`: the ADS1256 on `ads_cs` with `drdy` and `rst`, the DAC8532
/// on `dac_cs` with reference `dac_vref_volts`. Both chip selects are driven high first.
///
/// ```
/// use std::sync::Mutex;
/// use torso_io::adda::{ads1256, board, emu};
///
/// // Any SpiBus and OutputPins; here the emulated board.
/// let hw = emu::Emulator::new(emu::EmuConfig::default());
/// let bus = Mutex::new(hw.bus);
/// let mut b = board(&bus, hw.ads_cs, hw.dac_cs, hw.drdy, hw.reset, emu::InstantDelay,
///                   ads1256::Config::default(), 5.0)?;
/// b.adc.init()?;
/// hw.inputs.set_volts(0, 1.25);
/// let code = b.adc.read_channel(0)?;
/// assert!((b.adc.code_to_volts(code) - 1.25).abs() < 1e-5);
/// b.dac.set_volts(torso_io::adda::Channel::A, 2.5)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
#[allow(clippy::too_many_arguments)] // one argument per board line
pub fn board<'a, BUS, CS, DRDY, RST, D>(
    bus: &'a Mutex<BUS>,
    ads_cs: CS,
    dac_cs: CS,
    drdy: DRDY,
    rst: RST,
    delay: D,
    adc_config: ads1256::Config,
    dac_vref_volts: f64,
) -> BoardResult<'a, BUS, CS, DRDY, RST, D>
where
    BUS: SpiBus,
    CS: OutputPin,
    DRDY: InputPin,
    RST: OutputPin<Error = DRDY::Error>,
    D: DelayNs + Clone,
{
    let ads_dev =
        MutexDevice::new(bus, ads_cs, delay.clone()).map_err(|source| BoardError::ChipSelect {
            chip: "ADS1256",
            source,
        })?;
    let dac_dev =
        MutexDevice::new(bus, dac_cs, delay.clone()).map_err(|source| BoardError::ChipSelect {
            chip: "DAC8532",
            source,
        })?;
    Ok(Board {
        adc: Ads1256::new(ads_dev, drdy, rst, delay, adc_config)?,
        dac: Dac8532::new(dac_dev, dac_vref_volts)?,
    })
}

/// Puts `bus` in a `Mutex` that lives for the rest of the process, for a `'static`
/// [`Board`]. Meant for the one board a process opens: each call leaks one mutex.
pub fn leak_bus<BUS>(bus: BUS) -> &'static Mutex<BUS> {
    Box::leak(Box::new(Mutex::new(bus)))
}

/// A [`DelayNs`] that sleeps the thread. It waits at least the time asked for (on Linux
/// usually 50 to 100 µs more), which is what the chips' minimum timings need.
#[derive(Clone, Copy, Debug, Default)]
pub struct SleepDelay;

impl DelayNs for SleepDelay {
    fn delay_ns(&mut self, ns: u32) {
        std::thread::sleep(Duration::from_nanos(u64::from(ns)));
    }
}
