//! ADS1256 24-bit ADC driver over an embedded-hal `SpiDevice`, a DRDY input and a RESET
//! output.
//!
//! The bus runs in SPI [`MODE`] 1 at up to [`MAX_SCLK_HZ`]. Each command is one `SpiDevice`
//! transaction, so chip select stays low across a command, its t6 delay and its data, and
//! each ends with the t11 delay the next command needs:
//!
//! | step | transaction |
//! |---|---|
//! | `init` | RESET low for 10 µs, high; wait DRDY; `[0x0F]` SDATAC; `[0x10, 0x00]` t6 read STATUS (id 3 in bits 7:4); `[0x50, 0x03, STATUS, MUX, ADCON, DRATE]`; read the 4 back and compare; `[0xF0]` SELFCAL; wait DRDY |
//! | `read_channel(ch)` | `[0x51, 0x00, (ch << 4) \| 0x08]` (MUX: AINch against AINCOM); `[0xFC]` SYNC, t11, `[0x00]` WAKEUP; wait DRDY; `[0x01]` RDATA, t6 (7 µs), read 3 bytes |
//!
//! The 24-bit result is two's complement, MSB first; volts = code · 2·Vref / (PGA · 2²³).
//! DRDY is polled every `drdy_poll_us`: at 0, one step, two steps, …, and once more when the
//! budget is spent, then the wait fails with [`Error::DrdyTimeout`]. It never waits forever.
//!
//! The PDWN line is not driven (the board pulls it up).

mod config;
mod error;
pub mod regs;

pub use config::{Config, DataRate, Gain};
pub use error::{Error, InitStage};
pub use regs::sign_extend_24;

use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{InputPin, OutputPin};
use embedded_hal::spi::{Mode, Operation, SpiDevice};

use crate::adda::ConfigError;
use regs::{cmd, reg};

/// SPI mode 1 (CPOL 0, CPHA 1).
pub const MODE: Mode = embedded_hal::spi::MODE_1;
/// Highest SCLK: f_CLKIN / 4 with the board's 7.68 MHz crystal.
pub const MAX_SCLK_HZ: u32 = 1_920_000;

type Result<T, SPI, DRDY> = core::result::Result<
    T,
    Error<
        <SPI as embedded_hal::spi::ErrorType>::Error,
        <DRDY as embedded_hal::digital::ErrorType>::Error,
    >,
>;

/// The ADS1256 on an `SpiDevice`, with its DRDY input, RESET output and a delay.
///
/// DRDY and RESET share one error type (they come from the same GPIO implementation).
pub struct Ads1256<SPI, DRDY, RST, D> {
    spi: SPI,
    drdy: DRDY,
    rst: RST,
    delay: D,
    config: Config,
}

impl<SPI, DRDY, RST, D> Ads1256<SPI, DRDY, RST, D>
where
    SPI: SpiDevice,
    DRDY: InputPin,
    RST: OutputPin<Error = DRDY::Error>,
    D: DelayNs,
{
    /// A driver with `config` (checked); the chip is untouched until [`init`](Self::init).
    pub fn new(
        spi: SPI,
        drdy: DRDY,
        rst: RST,
        delay: D,
        config: Config,
    ) -> core::result::Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            spi,
            drdy,
            rst,
            delay,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Gives back the bus, pins and delay.
    pub fn release(self) -> (SPI, DRDY, RST, D) {
        (self.spi, self.drdy, self.rst, self.delay)
    }

    /// Resets the chip through RESET, checks its id, writes STATUS, MUX, ADCON and DRATE,
    /// reads them back and self-calibrates.
    pub fn init(&mut self) -> Result<(), SPI, DRDY> {
        self.rst.set_low().map_err(Error::Reset)?;
        self.delay.delay_us(regs::RESET_LOW_US);
        self.rst.set_high().map_err(Error::Reset)?;
        self.wait_init(InitStage::Reset)?;
        self.command(cmd::SDATAC, regs::T11_NS)?;

        let status = self.read_register(reg::STATUS)?;
        let found = status >> 4;
        if found != regs::CHIP_ID {
            return Err(Error::ChipId { found, status });
        }

        let wanted = [
            self.config.status_byte(),
            regs::single_ended_mux(0),
            self.config.adcon_byte(),
            self.config.data_rate.code(),
        ];
        self.write_registers(reg::STATUS, &wanted)?;
        let mut read = [0u8; 4];
        self.read_registers(reg::STATUS, &mut read)?;
        for (register, (&w, &r)) in (0u8..).zip(wanted.iter().zip(read.iter())) {
            let mask = if register == reg::STATUS {
                regs::STATUS_WRITABLE
            } else {
                0xFF
            };
            if w & mask != r & mask {
                return Err(Error::ConfigMismatch {
                    register,
                    wrote: w & mask,
                    read: r & mask,
                });
            }
        }

        self.spi.write(&[cmd::SELFCAL]).map_err(Error::Spi)?;
        self.wait_init(InitStage::SelfCalibration)
    }

    /// Reads one register.
    pub fn read_register(&mut self, register: u8) -> Result<u8, SPI, DRDY> {
        let mut value = [0u8; 1];
        self.read_registers(register, &mut value)?;
        Ok(value[0])
    }

    /// Reads `buf.len()` registers from `start` (RREG, t6, data, t11).
    pub fn read_registers(&mut self, start: u8, buf: &mut [u8]) -> Result<(), SPI, DRDY> {
        let count = register_count(start, buf.len())?;
        self.spi
            .transaction(&mut [
                Operation::Write(&[cmd::RREG | start, count - 1]),
                Operation::DelayNs(regs::T6_NS),
                Operation::Read(buf),
                Operation::DelayNs(regs::T11_NS),
            ])
            .map_err(Error::Spi)
    }

    /// Writes `values` to the registers from `start` (WREG, t11).
    pub fn write_registers(&mut self, start: u8, values: &[u8]) -> Result<(), SPI, DRDY> {
        let count = register_count(start, values.len())?;
        let mut frame = [0u8; 2 + reg::COUNT as usize];
        frame[0] = cmd::WREG | start;
        frame[1] = count - 1;
        let len = 2 + values.len();
        let Some(body) = frame.get_mut(2..len) else {
            return Err(Error::InvalidRegister {
                start,
                len: values.len(),
            });
        };
        body.copy_from_slice(values);
        self.spi
            .transaction(&mut [
                Operation::Write(&frame[..len]),
                Operation::DelayNs(regs::T11_NS),
            ])
            .map_err(Error::Spi)
    }

    /// Converts AIN`ch` against AINCOM and returns the signed 24-bit code.
    pub fn read_channel(&mut self, ch: u8) -> Result<i32, SPI, DRDY> {
        if ch > 7 {
            return Err(Error::InvalidChannel(ch));
        }
        self.write_registers(reg::MUX, &[regs::single_ended_mux(ch)])?;
        self.spi
            .transaction(&mut [
                Operation::Write(&[cmd::SYNC]),
                Operation::DelayNs(regs::T11_SYNC_NS),
                Operation::Write(&[cmd::WAKEUP]),
            ])
            .map_err(Error::Spi)?;
        let budget_us = self.config.drdy_timeout_us;
        if !self.wait_drdy(budget_us)? {
            return Err(Error::DrdyTimeout {
                channel: ch,
                budget_us,
            });
        }
        let mut data = [0u8; 3];
        self.spi
            .transaction(&mut [
                Operation::Write(&[cmd::RDATA]),
                Operation::DelayNs(regs::T6_NS),
                Operation::Read(&mut data),
                Operation::DelayNs(regs::T11_NS),
            ])
            .map_err(Error::Spi)?;
        Ok(sign_extend_24(data))
    }

    /// Reads `channels` in order into `out` (same length), in volts.
    ///
    /// On an error the slots after the failing channel are left as they were.
    pub fn read_volts(&mut self, channels: &[u8], out: &mut [f64]) -> Result<(), SPI, DRDY> {
        if channels.len() != out.len() {
            return Err(Error::LengthMismatch {
                channels: channels.len(),
                outputs: out.len(),
            });
        }
        for (&ch, slot) in channels.iter().zip(out.iter_mut()) {
            let code = self.read_channel(ch)?;
            *slot = self.code_to_volts(code);
        }
        Ok(())
    }

    /// code · 2·Vref / (PGA · 2²³).
    pub fn code_to_volts(&self, code: i32) -> f64 {
        f64::from(code) * 2.0 * self.config.vref_volts
            / (f64::from(self.config.gain.factor()) * 8_388_608.0)
    }

    fn command(&mut self, command: u8, t11_ns: u32) -> Result<(), SPI, DRDY> {
        self.spi
            .transaction(&mut [Operation::Write(&[command]), Operation::DelayNs(t11_ns)])
            .map_err(Error::Spi)
    }

    fn wait_init(&mut self, stage: InitStage) -> Result<(), SPI, DRDY> {
        let budget_us = self.config.init_timeout_us;
        if self.wait_drdy(budget_us)? {
            Ok(())
        } else {
            Err(Error::InitTimeout { stage, budget_us })
        }
    }

    /// Polls DRDY until it is low (`true`) or the budget is spent (`false`).
    fn wait_drdy(&mut self, budget_us: u32) -> Result<bool, SPI, DRDY> {
        let step = self.config.drdy_poll_us.max(1);
        let mut waited: u32 = 0;
        loop {
            if self.drdy.is_low().map_err(Error::Drdy)? {
                return Ok(true);
            }
            if waited >= budget_us {
                return Ok(false);
            }
            let next = step.min(budget_us - waited);
            self.delay.delay_us(next);
            waited += next;
        }
    }
}

/// Checks a register range and returns its length as the chip's count byte plus one.
fn register_count<SE, PE>(start: u8, len: usize) -> core::result::Result<u8, Error<SE, PE>> {
    let fits = len >= 1 && usize::from(start) + len <= usize::from(reg::COUNT);
    match u8::try_from(len) {
        Ok(count) if fits => Ok(count),
        _ => Err(Error::InvalidRegister { start, len }),
    }
}
