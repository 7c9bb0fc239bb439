//! The legacy (V0) LPMS-B2 command set: ids, request constructors, reply recognition.

use std::time::Duration;

use super::frame::Frame;
use super::outputs::Outputs;

/// Legacy (V0) command ids, as sent in a frame's command field.
pub mod cmd {
    /// Acknowledge (reply to a set-up command).
    pub const ACK: u16 = 0;
    /// Negative acknowledge.
    pub const NACK: u16 = 1;
    /// Read the u32 output bitset.
    pub const GET_CONFIG: u16 = 4;
    /// Read the status word.
    pub const GET_STATUS: u16 = 5;
    /// Enter command mode (stop streaming).
    pub const GOTO_COMMAND_MODE: u16 = 6;
    /// Enter stream mode.
    pub const GOTO_STREAM_MODE: u16 = 7;
    /// Sensor data (a reply in command mode, the streamed frame in stream mode).
    pub const GET_SENSOR_DATA: u16 = 9;
    /// Set the u32 output bitset.
    pub const SET_TRANSMIT_DATA: u16 = 10;
    /// Set the stream frequency (u32 Hz).
    pub const SET_STREAM_FREQ: u16 = 11;
    /// Save the registers to flash.
    pub const WRITE_REGISTERS: u16 = 15;
    /// Restore the factory settings.
    pub const RESTORE_FACTORY: u16 = 16;
    /// Set the orientation offset.
    pub const SET_ORIENTATION_OFFSET: u16 = 18;
    /// Start the gyroscope calibration.
    pub const START_GYRO_CALIBRATION: u16 = 22;
    /// Set the gyroscope range.
    pub const SET_GYR_RANGE: u16 = 25;
    /// Set the accelerometer range.
    pub const SET_ACC_RANGE: u16 = 31;
    /// Set the timestamp.
    pub const SET_TIMESTAMP: u16 = 66;
    /// Reset the orientation offset.
    pub const RESET_ORIENTATION_OFFSET: u16 = 82;
    /// Battery level (f32).
    pub const GET_BATTERY_LEVEL: u16 = 87;
    /// Battery voltage.
    pub const GET_BATTERY_VOLTAGE: u16 = 88;
    /// Serial number (char\[24\]).
    pub const GET_SERIAL_NUMBER: u16 = 90;
    /// Device name (char\[16\]).
    pub const GET_DEVICE_NAME: u16 = 91;
    /// Firmware information.
    pub const GET_FIRMWARE_INFO: u16 = 92;
    /// Ping.
    pub const GET_PING: u16 = 98;
}

/// The name of a command id, for messages; `"UNKNOWN"` for ids not in [`cmd`].
pub fn command_name(id: u16) -> &'static str {
    match id {
        cmd::ACK => "ACK",
        cmd::NACK => "NACK",
        cmd::GET_CONFIG => "GET_CONFIG",
        cmd::GET_STATUS => "GET_STATUS",
        cmd::GOTO_COMMAND_MODE => "GOTO_COMMAND_MODE",
        cmd::GOTO_STREAM_MODE => "GOTO_STREAM_MODE",
        cmd::GET_SENSOR_DATA => "GET_SENSOR_DATA",
        cmd::SET_TRANSMIT_DATA => "SET_TRANSMIT_DATA",
        cmd::SET_STREAM_FREQ => "SET_STREAM_FREQ",
        cmd::WRITE_REGISTERS => "WRITE_REGISTERS",
        cmd::RESTORE_FACTORY => "RESTORE_FACTORY",
        cmd::SET_ORIENTATION_OFFSET => "SET_ORIENTATION_OFFSET",
        cmd::START_GYRO_CALIBRATION => "START_GYRO_CALIBRATION",
        cmd::SET_GYR_RANGE => "SET_GYR_RANGE",
        cmd::SET_ACC_RANGE => "SET_ACC_RANGE",
        cmd::SET_TIMESTAMP => "SET_TIMESTAMP",
        cmd::RESET_ORIENTATION_OFFSET => "RESET_ORIENTATION_OFFSET",
        cmd::GET_BATTERY_LEVEL => "GET_BATTERY_LEVEL",
        cmd::GET_BATTERY_VOLTAGE => "GET_BATTERY_VOLTAGE",
        cmd::GET_SERIAL_NUMBER => "GET_SERIAL_NUMBER",
        cmd::GET_DEVICE_NAME => "GET_DEVICE_NAME",
        cmd::GET_FIRMWARE_INFO => "GET_FIRMWARE_INFO",
        cmd::GET_PING => "GET_PING",
        _ => "UNKNOWN",
    }
}

/// Why a command cannot be built or a reply not understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// The LPMS-B2 streams only at 5, 10, 25, 50, 100, 200 or 400 Hz.
    #[error("stream frequency {hz} Hz is not one of 5, 10, 25, 50, 100, 200, 400")]
    BadStreamFreq {
        /// The frequency asked for.
        hz: u32,
    },
    /// A reply has another command id than expected.
    #[error("expected a {expected} reply, got command {got}")]
    UnexpectedReply {
        /// The command expected.
        expected: &'static str,
        /// The command id received.
        got: u16,
    },
    /// A reply's payload has the wrong length.
    #[error("{command} reply carries {len} bytes, expected {expected}")]
    BadReplyLength {
        /// The command.
        command: &'static str,
        /// The payload length received.
        len: usize,
        /// The payload length expected.
        expected: usize,
    },
}

/// A stream frequency the LPMS-B2 accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StreamFreq {
    /// 5 Hz.
    Hz5,
    /// 10 Hz.
    Hz10,
    /// 25 Hz.
    Hz25,
    /// 50 Hz.
    Hz50,
    /// 100 Hz.
    Hz100,
    /// 200 Hz.
    Hz200,
    /// 400 Hz.
    Hz400,
}

impl StreamFreq {
    /// Every accepted frequency, slowest first.
    pub const ALL: [StreamFreq; 7] = [
        StreamFreq::Hz5,
        StreamFreq::Hz10,
        StreamFreq::Hz25,
        StreamFreq::Hz50,
        StreamFreq::Hz100,
        StreamFreq::Hz200,
        StreamFreq::Hz400,
    ];

    /// The frequency for `hz`, if the sensor accepts it.
    pub fn from_hz(hz: u32) -> Result<Self, CommandError> {
        Self::ALL
            .into_iter()
            .find(|f| f.hz() == hz)
            .ok_or(CommandError::BadStreamFreq { hz })
    }

    /// The frequency in Hz.
    pub const fn hz(self) -> u32 {
        match self {
            StreamFreq::Hz5 => 5,
            StreamFreq::Hz10 => 10,
            StreamFreq::Hz25 => 25,
            StreamFreq::Hz50 => 50,
            StreamFreq::Hz100 => 100,
            StreamFreq::Hz200 => 200,
            StreamFreq::Hz400 => 400,
        }
    }

    /// The SET_STREAM_FREQ frame for this frequency.
    pub fn command(self, sensor_id: u16) -> Frame {
        Frame::new(
            sensor_id,
            cmd::SET_STREAM_FREQ,
            self.hz().to_le_bytes().to_vec(),
        )
    }

    /// The sample period.
    pub fn period(self) -> Duration {
        Duration::from_secs(1) / self.hz()
    }
}

/// GOTO_COMMAND_MODE.
pub fn goto_command_mode(sensor_id: u16) -> Frame {
    Frame::empty(sensor_id, cmd::GOTO_COMMAND_MODE)
}

/// GOTO_STREAM_MODE.
pub fn goto_stream_mode(sensor_id: u16) -> Frame {
    Frame::empty(sensor_id, cmd::GOTO_STREAM_MODE)
}

/// GET_CONFIG (the reply carries the u32 output bitset).
pub fn get_config(sensor_id: u16) -> Frame {
    Frame::empty(sensor_id, cmd::GET_CONFIG)
}

/// GET_SENSOR_DATA, the one-shot request in command mode.
pub fn get_sensor_data(sensor_id: u16) -> Frame {
    Frame::empty(sensor_id, cmd::GET_SENSOR_DATA)
}

/// SET_STREAM_FREQ with a u32 Hz argument; only the frequencies of [`StreamFreq`] are accepted.
pub fn set_stream_freq(sensor_id: u16, hz: u32) -> Result<Frame, CommandError> {
    Ok(StreamFreq::from_hz(hz)?.command(sensor_id))
}

/// SET_TRANSMIT_DATA with the output bitset.
pub fn set_transmit_data(sensor_id: u16, outputs: Outputs) -> Frame {
    Frame::new(
        sensor_id,
        cmd::SET_TRANSMIT_DATA,
        outputs.bits().to_le_bytes().to_vec(),
    )
}

/// A frame that is a u32 argument or reply, if its payload is exactly four bytes.
pub fn u32_payload(frame: &Frame) -> Option<u32> {
    let b: [u8; 4] = frame.data.as_slice().try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

/// The output word carried by a GET_CONFIG reply.
pub fn parse_config(frame: &Frame) -> Result<u32, CommandError> {
    if frame.command != cmd::GET_CONFIG {
        return Err(CommandError::UnexpectedReply {
            expected: "GET_CONFIG",
            got: frame.command,
        });
    }
    u32_payload(frame).ok_or(CommandError::BadReplyLength {
        command: "GET_CONFIG",
        len: frame.data.len(),
        expected: 4,
    })
}

/// How a received frame answers a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// ACK.
    Ack,
    /// NACK.
    Nack,
    /// Anything else (data, a GET reply).
    Other,
}

impl Reply {
    /// Classifies `frame`.
    pub fn of(frame: &Frame) -> Self {
        match frame.command {
            cmd::ACK => Reply::Ack,
            cmd::NACK => Reply::Nack,
            _ => Reply::Other,
        }
    }
}
