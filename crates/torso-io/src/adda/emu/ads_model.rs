//! A model of the ADS1256 as the SPI bus and its DRDY pin see it.
//!
//! Time in the model is counted in DRDY polls: a conversion started by WAKEUP (or a
//! calibration, or the reset) completes on the poll after `conversion_polls` (or
//! `calibration_polls`) polls that saw DRDY high. The completed conversion latches the code
//! of the voltage across the multiplexed inputs.

use std::collections::VecDeque;

/// AINCOM's index in the input voltages (after AIN0..AIN7).
pub(crate) const AINCOM_INDEX: usize = 8;

/// Power-up values of STATUS (without id and DRDY), MUX, ADCON, DRATE, IO, OFC0..FSC2.
const RESET_REGS: [u8; 11] = [0x00, 0x01, 0x20, 0xF0, 0xE0, 0, 0, 0, 0, 0, 0x40];

#[derive(Clone, Copy, Debug, PartialEq)]
enum Parse {
    Command,
    RregCount { reg: u8 },
    WregCount { reg: u8 },
    WregData { reg: u8, left: u8 },
}

/// The chip's state.
#[derive(Debug)]
pub(crate) struct AdsModel {
    regs: [u8; 11],
    parse: Parse,
    out: VecDeque<u8>,
    /// Converting (not stopped by SYNC or STANDBY).
    running: bool,
    /// Polls with DRDY high left before the pending result; `None` when nothing is pending.
    pending: Option<u32>,
    drdy_low: bool,
    data: [u8; 3],
    in_reset: bool,
    continuous: bool,
    conversion_polls: u32,
    calibration_polls: u32,
    pub(crate) chip_id: u8,
    pub(crate) vref_volts: f64,
    pub(crate) unknown_commands: u64,
}

impl AdsModel {
    pub(crate) fn new(vref_volts: f64, conversion_polls: u32, calibration_polls: u32) -> Self {
        let mut m = Self {
            regs: RESET_REGS,
            parse: Parse::Command,
            out: VecDeque::new(),
            running: true,
            pending: None,
            drdy_low: false,
            data: [0; 3],
            in_reset: false,
            continuous: false,
            conversion_polls,
            calibration_polls,
            chip_id: 3,
            vref_volts,
            unknown_commands: 0,
        };
        m.reset();
        m
    }

    /// Registers to power-up values; the power-up self-calibration runs.
    fn reset(&mut self) {
        self.regs = RESET_REGS;
        self.parse = Parse::Command;
        self.out.clear();
        self.running = true;
        self.continuous = false;
        self.drdy_low = false;
        self.pending = Some(self.calibration_polls);
    }

    /// The RESET line.
    pub(crate) fn set_reset_line(&mut self, high: bool) {
        if !high {
            self.in_reset = true;
            self.drdy_low = false;
            self.pending = None;
        } else if self.in_reset {
            self.in_reset = false;
            self.reset();
        }
    }

    /// Chip select went high: the serial interface starts over.
    pub(crate) fn deselect(&mut self) {
        self.parse = Parse::Command;
        self.out.clear();
    }

    /// The DRDY level as seen by one poll (`true` = low = data ready).
    pub(crate) fn poll_drdy(&mut self, inputs: &[f64; 9], stalled: bool) -> bool {
        if self.in_reset || stalled {
            return false;
        }
        match self.pending {
            Some(0) => {
                self.pending = None;
                self.data = self.convert(inputs);
                self.drdy_low = true;
            }
            Some(n) => self.pending = Some(n - 1),
            None => {}
        }
        self.drdy_low
    }

    /// A byte from MISO.
    pub(crate) fn read_byte(&mut self) -> u8 {
        self.out.pop_front().unwrap_or(0)
    }

    /// A byte on MOSI.
    pub(crate) fn write_byte(&mut self, b: u8) {
        if self.in_reset {
            return;
        }
        self.parse = match self.parse {
            Parse::Command => self.command(b),
            Parse::RregCount { reg } => {
                for r in reg..=reg.saturating_add(b) {
                    let v = self.register(r);
                    self.out.push_back(v);
                }
                Parse::Command
            }
            Parse::WregCount { reg } => Parse::WregData {
                reg,
                left: b.saturating_add(1),
            },
            Parse::WregData { reg, left } => {
                self.write_register(reg, b);
                if left > 1 {
                    Parse::WregData {
                        reg: reg.saturating_add(1),
                        left: left - 1,
                    }
                } else {
                    Parse::Command
                }
            }
        };
    }

    fn command(&mut self, b: u8) -> Parse {
        if self.continuous && b != 0x0F && b != 0xFE {
            // In RDATAC mode only SDATAC and RESET are heard.
            return Parse::Command;
        }
        match b {
            0x00 | 0xFF => {
                if !self.running {
                    self.running = true;
                    self.start(self.conversion_polls);
                }
            }
            0x01 => {
                self.out.extend(self.data);
                self.drdy_low = false;
                if self.running {
                    self.start(self.conversion_polls);
                }
            }
            0x03 => self.continuous = true,
            0x0F => self.continuous = false,
            0x10..=0x1F => return Parse::RregCount { reg: b & 0x0F },
            0x50..=0x5F => return Parse::WregCount { reg: b & 0x0F },
            0xF0..=0xF4 => self.start(self.calibration_polls),
            0xFC | 0xFD => {
                self.running = false;
                self.drdy_low = false;
                self.pending = None;
            }
            0xFE => self.reset(),
            _ => self.unknown_commands += 1,
        }
        Parse::Command
    }

    fn start(&mut self, polls: u32) {
        self.drdy_low = false;
        self.pending = Some(polls);
    }

    fn register(&self, r: u8) -> u8 {
        match r {
            0 => (self.chip_id << 4) | (self.regs[0] & 0x0E) | u8::from(!self.drdy_low),
            _ => self.regs.get(usize::from(r)).copied().unwrap_or(0),
        }
    }

    fn write_register(&mut self, r: u8, v: u8) {
        let v = if r == 0 { v & 0x0E } else { v };
        if let Some(slot) = self.regs.get_mut(usize::from(r)) {
            *slot = v;
        }
    }

    /// The 24-bit code of the voltage across the multiplexed inputs, saturated at full scale.
    fn convert(&self, inputs: &[f64; 9]) -> [u8; 3] {
        let mux = self.regs[1];
        let volts = |sel: u8| inputs.get(usize::from(sel)).copied().unwrap_or(0.0);
        let diff = volts(mux >> 4) - volts(mux & 0x0F);
        let gain = f64::from(1u32 << (self.regs[2] & 0x07).min(6));
        let code = (diff * gain * 8_388_608.0 / (2.0 * self.vref_volts)).round();
        let code = if code.is_nan() {
            0
        } else {
            code.clamp(-8_388_608.0, 8_388_607.0) as i32
        };
        let [_, b0, b1, b2] = code.to_be_bytes();
        [b0, b1, b2]
    }
}
