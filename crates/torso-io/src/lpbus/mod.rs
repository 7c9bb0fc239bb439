//! LPBUS for the LPMS-B2 IMUs: codec, serial transport, emulator.
//!
//! - [`frame`]: the frame layout, [`encode`] and the LRC.
//! - [`decoder`]: the streaming [`Decoder`] (garbage, split reads, bad LRC, resync).
//! - [`commands`]: the legacy (V0) command ids and request constructors; [`outputs`]: the
//!   SET_TRANSMIT_DATA bitset.
//! - [`data`]: the GET_SENSOR_DATA payload for a given bitset, both ways.
//! - [`port`]: [`LpmsPort`], a serial device (an `rfcomm` TTY or a pty) configured with
//!   acknowledged commands; [`reader`]: the [`LpmsReader`] thread yielding [`ImuSample`]s.
//! - [`emu`]: [`LpmsEmulator`], a fake sensor on a pseudo-terminal.
//!
//! This is the legacy command table of the LPMS-CU2 / LPMS-B2; IG1 sensors use another.

pub mod commands;
pub mod data;
pub mod decoder;
pub mod emu;
pub mod frame;
pub mod outputs;
pub mod port;
pub mod reader;

pub use commands::{CommandError, Reply, StreamFreq, cmd, command_name};
pub use data::{DataError, SensorData, decode_sensor_data, encode_sensor_data};
pub use decoder::{Decoder, DecoderStats, FrameError};
pub use emu::{EmulatorError, EmulatorStats, ImuFeed, LpmsEmulator};
pub use frame::{EncodeError, Frame, encode, lrc};
pub use outputs::Outputs;
pub use port::{LpmsConfig, LpmsPort, PortError};
pub use reader::{ImuSample, LpmsReader, ReaderExit, ReaderStats};
