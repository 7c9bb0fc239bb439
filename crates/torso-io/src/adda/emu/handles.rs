//! Handles on the emulated chips from outside the bus: the ADC's input voltages and fault
//! injection, the DAC's outputs.

use super::ads_model::AINCOM_INDEX;
use super::bus::SharedHardware;
use crate::adda::Channel;
use crate::adda::lock::lock;

/// The voltages on the emulated ADS1256 inputs; clones share them.
#[derive(Clone, Debug)]
pub struct AdcInputs {
    pub(crate) hw: SharedHardware,
}

impl AdcInputs {
    /// Sets AIN`ch` (0 to 7) to `volts`; `ch` 8 is AINCOM (0 V unless set). Other indices
    /// are ignored and return `false`.
    pub fn set_volts(&self, ch: usize, volts: f64) -> bool {
        match lock(&self.hw).inputs.get_mut(ch) {
            Some(slot) => {
                *slot = volts;
                true
            }
            None => false,
        }
    }

    /// The voltage on AIN`ch` (8: AINCOM), `None` for other indices.
    pub fn volts(&self, ch: usize) -> Option<f64> {
        lock(&self.hw).inputs.get(ch).copied()
    }

    /// Sets AINCOM, the negative input of single-ended reads.
    pub fn set_common_volts(&self, volts: f64) {
        self.set_volts(AINCOM_INDEX, volts);
    }

    /// Fault injection: while `stalled`, DRDY never falls (no conversion completes).
    pub fn stall(&self, stalled: bool) {
        lock(&self.hw).stalled = stalled;
    }

    /// Fault injection: the id the chip reports in STATUS bits 7:4 (3 for an ADS1256).
    pub fn set_chip_id(&self, id: u8) {
        lock(&self.hw).ads.chip_id = id & 0x0F;
    }

    /// Command bytes the model did not know.
    pub fn unknown_commands(&self) -> u64 {
        lock(&self.hw).ads.unknown_commands
    }

    /// Transfers seen with both chip selects low.
    pub fn bus_conflicts(&self) -> u64 {
        lock(&self.hw).bus_conflicts
    }
}

/// The emulated DAC8532 outputs; clones share them.
#[derive(Clone, Debug)]
pub struct DacOutputs {
    pub(crate) hw: SharedHardware,
}

impl DacOutputs {
    /// The output voltage of `channel`: `Vref · code / 65536`, 0 at power-up or powered down.
    pub fn volts(&self, channel: Channel) -> f64 {
        lock(&self.hw).dac.volts(index(channel))
    }

    /// The code loaded into `channel`'s output.
    pub fn code(&self, channel: Channel) -> u16 {
        lock(&self.hw).dac.outputs[index(channel)]
    }

    /// Complete frames that wrote `channel`'s buffer.
    pub fn writes(&self, channel: Channel) -> u64 {
        lock(&self.hw).dac.frames[index(channel)]
    }

    /// Frames dropped for reserved control bits.
    pub fn bad_frames(&self) -> u64 {
        lock(&self.hw).dac.bad_frames
    }
}

fn index(channel: Channel) -> usize {
    match channel {
        Channel::A => 0,
        Channel::B => 1,
    }
}
