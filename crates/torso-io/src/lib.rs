//! Drivers for the paper's hardware and emulations of it. Every driver is generic over
//! embedded-hal 1.0 (or over `Read`/`Write` for serial streams), so it is tested against
//! scripted transactions and emulated chips without the hardware.
//!
//! - [`adda`]: the Waveshare High-Precision AD/DA board (ADS1256 ADC, DAC8532 DAC on one SPI
//!   bus with GPIO chip selects), the drive output for the YAMAHA JWX1 and its watchdog, the
//!   button and LED lines.
//! - [`lpbus`]: the LPMS-B2 IMUs' LPBUS protocol, its serial transport and a pseudo-terminal
//!   emulator.

#![deny(missing_docs)]

pub mod adda;
pub mod lpbus;
