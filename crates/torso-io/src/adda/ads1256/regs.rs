//! ADS1256 command bytes, register addresses and interface timings (datasheet values).

/// Command bytes (datasheet "Command Definitions").
pub mod cmd {
    /// Complete synchronisation and exit standby.
    pub const WAKEUP: u8 = 0x00;
    /// Read one conversion result.
    pub const RDATA: u8 = 0x01;
    /// Read data continuously.
    pub const RDATAC: u8 = 0x03;
    /// Stop reading data continuously.
    pub const SDATAC: u8 = 0x0F;
    /// Read registers: `RREG | first register`, then `count - 1`.
    pub const RREG: u8 = 0x10;
    /// Write registers: `WREG | first register`, then `count - 1`, then the values.
    pub const WREG: u8 = 0x50;
    /// Offset and gain self-calibration.
    pub const SELFCAL: u8 = 0xF0;
    /// Synchronise the A/D conversion.
    pub const SYNC: u8 = 0xFC;
    /// Enter standby.
    pub const STANDBY: u8 = 0xFD;
    /// Reset the registers to their power-up values.
    pub const RESET: u8 = 0xFE;
}

/// Register addresses.
pub mod reg {
    /// STATUS: chip id (bits 7:4), ORDER, ACAL, BUFEN, DRDY (bit 0).
    pub const STATUS: u8 = 0x00;
    /// MUX: positive input (bits 7:4), negative input (bits 3:0).
    pub const MUX: u8 = 0x01;
    /// ADCON: clock out, sensor detect, PGA (bits 2:0).
    pub const ADCON: u8 = 0x02;
    /// DRATE: data rate code.
    pub const DRATE: u8 = 0x03;
    /// IO: the four digital I/O pins.
    pub const IO: u8 = 0x04;
    /// Number of registers (STATUS up to FSC2).
    pub const COUNT: u8 = 11;
}

/// STATUS bit: analog input buffer enabled.
pub const STATUS_BUFEN: u8 = 0x02;
/// STATUS bits that are written (ORDER, ACAL, BUFEN); the others are read-only.
pub const STATUS_WRITABLE: u8 = 0x0E;
/// The chip id in STATUS bits 7:4.
pub const CHIP_ID: u8 = 3;
/// MUX code of AINCOM as the negative input.
pub const AINCOM: u8 = 0x08;

/// t6: from the last SCLK edge of RDATA or RREG to the first SCLK edge reading data,
/// at least 50 τ_CLKIN = 6.51 µs with the board's 7.68 MHz crystal.
pub const T6_NS: u32 = 7_000;
/// t11 after RREG, WREG, RDATA, SDATAC: at least 4 τ_CLKIN = 0.52 µs.
pub const T11_NS: u32 = 1_000;
/// t11 after SYNC, RESET, RDATAC: at least 24 τ_CLKIN = 3.13 µs.
pub const T11_SYNC_NS: u32 = 4_000;
/// RESET held low (t16 is at least 4 τ_CLKIN = 0.52 µs; this leaves a wide margin).
pub const RESET_LOW_US: u32 = 10;

/// The MUX value for AIN`ch` against AINCOM.
pub const fn single_ended_mux(ch: u8) -> u8 {
    (ch << 4) | AINCOM
}

/// Sign-extends a 24-bit two's-complement conversion result (MSB first) to `i32`.
pub const fn sign_extend_24(bytes: [u8; 3]) -> i32 {
    let raw = ((bytes[0] as u32) << 24) | ((bytes[1] as u32) << 16) | ((bytes[2] as u32) << 8);
    (raw as i32) >> 8
}
