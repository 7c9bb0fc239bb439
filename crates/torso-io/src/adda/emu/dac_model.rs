//! A model of the DAC8532 as the SPI bus sees it.
//!
//! A frame is 24 bits after chip select falls: a control byte and a 16-bit code. Control bits
//! 5 and 4 (LDB, LDA) load outputs B and A from their buffers, bit 2 selects the buffer
//! written, bits 1:0 power the selected output down. A frame cut short by chip select rising
//! is dropped, bytes after the 24th are ignored, and a frame with the reserved bits 7:6 set is
//! counted and dropped. Outputs start at 0 V; `Vout = Vref · code / 65536`.

/// The chip's state.
#[derive(Debug)]
pub(crate) struct DacModel {
    frame: [u8; 3],
    len: usize,
    buffers: [u16; 2],
    pub(crate) outputs: [u16; 2],
    pub(crate) powered_down: [bool; 2],
    pub(crate) frames: [u64; 2],
    pub(crate) bad_frames: u64,
    pub(crate) vref_volts: f64,
}

impl DacModel {
    pub(crate) fn new(vref_volts: f64) -> Self {
        Self {
            frame: [0; 3],
            len: 0,
            buffers: [0; 2],
            outputs: [0; 2],
            powered_down: [false; 2],
            frames: [0; 2],
            bad_frames: 0,
            vref_volts,
        }
    }

    /// Chip select went high.
    pub(crate) fn deselect(&mut self) {
        self.len = 0;
    }

    /// A byte on MOSI.
    pub(crate) fn write_byte(&mut self, b: u8) {
        let Some(slot) = self.frame.get_mut(self.len) else {
            return;
        };
        *slot = b;
        self.len += 1;
        if self.len == 3 {
            self.execute();
        }
    }

    fn execute(&mut self) {
        let [ctrl, hi, lo] = self.frame;
        if ctrl & 0xC0 != 0 {
            self.bad_frames += 1;
            return;
        }
        let sel = usize::from((ctrl >> 2) & 1);
        self.buffers[sel] = u16::from_be_bytes([hi, lo]);
        self.frames[sel] += 1;
        self.powered_down[sel] = ctrl & 0x03 != 0;
        if ctrl & 0x10 != 0 {
            self.outputs[0] = self.buffers[0];
        }
        if ctrl & 0x20 != 0 {
            self.outputs[1] = self.buffers[1];
        }
    }

    /// Output `ch` in volts (0 when powered down).
    pub(crate) fn volts(&self, ch: usize) -> f64 {
        match (self.outputs.get(ch), self.powered_down.get(ch)) {
            (Some(&code), Some(false)) => self.vref_volts * f64::from(code) / 65_536.0,
            _ => 0.0,
        }
    }
}
