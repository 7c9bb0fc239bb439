//! Opening the real board and GPIO lines on Linux: spidev for the bus, the GPIO character
//! device (gpio-cdev v1 uAPI, as on L4T kernels) for the lines.
//!
//! Lines are named by gpiochip path and **line offset on that chip**. On a Jetson these are
//! not the 40-pin header's pin numbers and not the Raspberry Pi BCM numbers in Waveshare's
//! code; find them with `gpioinfo` (DRDY is header pin 11, RESET pin 12, ADS1256 CS pin 15,
//! DAC8532 CS pin 16). Enable SPI on the header first (Jetson-IO on the AGX Xavier).
//!
//! Nothing here can be tested without the hardware beyond compiling; the logic lives in the
//! generic drivers.

use std::io;
use std::path::{Path, PathBuf};

use embedded_hal::digital::PinState;
use linux_embedded_hal::gpio_cdev::{self, Chip, LineRequestFlags};
use linux_embedded_hal::spidev::{SpiModeFlags, Spidev, SpidevOptions};
use linux_embedded_hal::{CdevPin, SpidevBus};

use crate::adda::{
    Board, BoardError, Button, ConfigError, Led, SleepDelay, ads1256, board, leak_bus,
};

/// Where the board is wired.
#[derive(Clone, Debug, PartialEq)]
pub struct BoardLines {
    /// The spidev device, e.g. `/dev/spidev0.0`.
    pub spidev: PathBuf,
    /// SCLK in Hz (at most [`ads1256::MAX_SCLK_HZ`]).
    pub speed_hz: u32,
    /// Configure the spidev with `SPI_NO_CS` (the chip selects are GPIO lines). Turn it off
    /// only if the controller refuses the flag and its own CS line is not wired to the board.
    pub no_kernel_cs: bool,
    /// The GPIO chip, e.g. `/dev/gpiochip0`.
    pub gpiochip: PathBuf,
    /// DRDY line offset.
    pub drdy: u32,
    /// RESET line offset.
    pub reset: u32,
    /// ADS1256 chip select line offset.
    pub ads_cs: u32,
    /// DAC8532 chip select line offset.
    pub dac_cs: u32,
}

/// The drivers of the real board.
pub type LinuxBoard = Board<'static, SpidevBus, CdevPin, CdevPin, CdevPin, SleepDelay>;

/// Why opening failed; every variant names the device or line.
#[derive(Debug, thiserror::Error)]
pub enum LinuxError {
    /// The spidev device could not be opened.
    #[error("cannot open SPI device {path}: {source}")]
    SpiOpen {
        /// The device.
        path: PathBuf,
        /// The OS error.
        source: io::Error,
    },
    /// The spidev device refused the mode or speed.
    #[error("cannot set SPI device {path} to mode 1 at {speed_hz} Hz: {source}")]
    SpiConfigure {
        /// The device.
        path: PathBuf,
        /// The speed asked for.
        speed_hz: u32,
        /// The OS error.
        source: io::Error,
    },
    /// The GPIO chip could not be opened.
    #[error("cannot open GPIO chip {chip}: {source}")]
    GpioChip {
        /// The chip.
        chip: PathBuf,
        /// The error.
        source: gpio_cdev::Error,
    },
    /// A line could not be requested.
    #[error("cannot request line {line} ({role}) on {chip}: {source}")]
    GpioLine {
        /// The chip.
        chip: PathBuf,
        /// The line offset.
        line: u32,
        /// What the line is for.
        role: &'static str,
        /// The error.
        source: gpio_cdev::Error,
    },
    /// A chip select could not be driven high.
    #[error("{0}")]
    Board(#[from] BoardError<linux_embedded_hal::CdevPinError>),
    /// A configuration value is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// Opens the board: the bus in mode 1 at `lines.speed_hz`, the four lines (chip selects and
/// RESET driven high, DRDY an input), and both drivers on one `'static` bus (see
/// [`leak_bus`]). Call [`Ads1256::init`](ads1256::Ads1256::init) next.
pub fn open_board(
    lines: &BoardLines,
    adc_config: ads1256::Config,
    dac_vref_volts: f64,
) -> Result<LinuxBoard, LinuxError> {
    let bus = open_spi(&lines.spidev, lines.speed_hz, lines.no_kernel_cs)?;
    let mut chip = open_chip(&lines.gpiochip)?;
    let chip_path = lines.gpiochip.as_path();
    let drdy = request(&mut chip, chip_path, lines.drdy, "ADS1256 DRDY", None)?;
    let reset = request(
        &mut chip,
        chip_path,
        lines.reset,
        "ADS1256 RESET",
        Some(PinState::High),
    )?;
    let ads_cs = request(
        &mut chip,
        chip_path,
        lines.ads_cs,
        "ADS1256 CS",
        Some(PinState::High),
    )?;
    let dac_cs = request(
        &mut chip,
        chip_path,
        lines.dac_cs,
        "DAC8532 CS",
        Some(PinState::High),
    )?;
    Ok(board(
        leak_bus(bus),
        ads_cs,
        dac_cs,
        drdy,
        reset,
        SleepDelay,
        adc_config,
        dac_vref_volts,
    )?)
}

/// Opens a button on `line` of `chip`.
pub fn open_button(
    chip: &Path,
    line: u32,
    active_low: bool,
) -> Result<Button<CdevPin>, LinuxError> {
    let pin = request(&mut open_chip(chip)?, chip, line, "button", None)?;
    Ok(Button::new(pin, active_low))
}

/// Opens an LED on `line` of `chip`, off.
pub fn open_led(chip: &Path, line: u32, active_low: bool) -> Result<Led<CdevPin>, LinuxError> {
    let off = if active_low {
        PinState::High
    } else {
        PinState::Low
    };
    let pin = request(&mut open_chip(chip)?, chip, line, "LED", Some(off))?;
    Ok(Led::new(pin, active_low))
}

/// Opens an output line (e.g. a drive direction line) at `initial`.
pub fn open_output(
    chip: &Path,
    line: u32,
    role: &'static str,
    initial: PinState,
) -> Result<CdevPin, LinuxError> {
    request(&mut open_chip(chip)?, chip, line, role, Some(initial))
}

fn open_spi(path: &Path, speed_hz: u32, no_kernel_cs: bool) -> Result<SpidevBus, LinuxError> {
    let mut spi = Spidev::open(path).map_err(|source| LinuxError::SpiOpen {
        path: path.to_path_buf(),
        source,
    })?;
    let mut mode = SpiModeFlags::SPI_MODE_1;
    if no_kernel_cs {
        mode |= SpiModeFlags::SPI_NO_CS;
    }
    let options = SpidevOptions::new()
        .bits_per_word(8)
        .max_speed_hz(speed_hz)
        .mode(mode)
        .build();
    spi.configure(&options)
        .map_err(|source| LinuxError::SpiConfigure {
            path: path.to_path_buf(),
            speed_hz,
            source,
        })?;
    Ok(SpidevBus(spi))
}

fn open_chip(path: &Path) -> Result<Chip, LinuxError> {
    Chip::new(path).map_err(|source| LinuxError::GpioChip {
        chip: path.to_path_buf(),
        source,
    })
}

/// Requests `line` as an input (`initial` `None`) or an output at `initial`.
fn request(
    chip: &mut Chip,
    chip_path: &Path,
    line: u32,
    role: &'static str,
    initial: Option<PinState>,
) -> Result<CdevPin, LinuxError> {
    let err = |source| LinuxError::GpioLine {
        chip: chip_path.to_path_buf(),
        line,
        role,
        source,
    };
    let (flags, value) = match initial {
        None => (LineRequestFlags::INPUT, 0),
        Some(state) => (LineRequestFlags::OUTPUT, u8::from(state == PinState::High)),
    };
    let handle = chip
        .get_line(line)
        .and_then(|l| l.request(flags, value, "torso"))
        .map_err(err)?;
    CdevPin::new(handle).map_err(err)
}
