//! The LPMS-B2 over a serial device (`/dev/rfcommN` bound with `rfcomm bind`, or a pty in
//! tests): open, configure with acknowledged commands, then hand over to an
//! [`LpmsReader`](super::LpmsReader).

use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use serialport::{ClearBuffer, SerialPort};

use super::commands::{self, CommandError, Reply, StreamFreq, command_name};
use super::decoder::Decoder;
use super::frame::{EncodeError, Frame, encode};
use super::outputs::Outputs;

/// The longest payload the driver accepts from the sensor. The largest legacy payload is a
/// GET_SENSOR_DATA with every output on in `f32` (108 bytes); a smaller limit bounds how long a
/// corrupt length field can delay the frames behind it.
pub const MAX_SENSOR_PAYLOAD: u16 = 256;

/// How the driver sets the sensor up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LpmsConfig {
    /// The sensor's bus id (1 unless it was changed; confirm on the real sensor).
    pub sensor_id: u16,
    /// The stream frequency.
    pub stream_freq: StreamFreq,
    /// The outputs to stream; must include the quaternion for [`LpmsReader`](super::LpmsReader).
    pub outputs: Outputs,
    /// How long to wait for each command's reply.
    pub reply_timeout: Duration,
    /// Read back GET_CONFIG after SET_TRANSMIT_DATA and require the output bits to match.
    pub verify_config: bool,
}

impl Default for LpmsConfig {
    fn default() -> Self {
        Self {
            sensor_id: 1,
            stream_freq: StreamFreq::Hz100,
            outputs: Outputs::QUATERNION_GYRO,
            reply_timeout: Duration::from_secs(2),
            verify_config: true,
        }
    }
}

/// A failure of the serial transport; every variant names the port.
#[derive(Debug, thiserror::Error)]
pub enum PortError {
    /// The device could not be opened or set up.
    #[error("{port}: cannot open: {source}")]
    Open {
        /// The device path.
        port: String,
        /// The cause.
        #[source]
        source: serialport::Error,
    },
    /// Writing a command failed.
    #[error("{port}: {command}: write failed: {source}")]
    Write {
        /// The device path.
        port: String,
        /// The command being sent.
        command: &'static str,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// Reading the reply failed.
    #[error("{port}: {command}: read failed: {source}")]
    Read {
        /// The device path.
        port: String,
        /// The command whose reply was awaited.
        command: &'static str,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// The port reached end of stream while a reply was awaited.
    #[error("{port}: {command}: the port closed before the reply")]
    Closed {
        /// The device path.
        port: String,
        /// The command whose reply was awaited.
        command: &'static str,
    },
    /// No reply within the timeout.
    #[error("{port}: {command}: no reply within {timeout:?}")]
    Timeout {
        /// The device path.
        port: String,
        /// The command whose reply was awaited.
        command: &'static str,
        /// The timeout.
        timeout: Duration,
    },
    /// The sensor refused the command.
    #[error("{port}: {command}: the sensor answered NACK")]
    Nack {
        /// The device path.
        port: String,
        /// The command refused.
        command: &'static str,
    },
    /// A reply was not what the command expects.
    #[error("{port}: {command}: bad reply: {source}")]
    BadReply {
        /// The device path.
        port: String,
        /// The command.
        command: &'static str,
        /// What was wrong.
        #[source]
        source: CommandError,
    },
    /// A command frame could not be encoded.
    #[error("{port}: {command}: {source}")]
    Encode {
        /// The device path.
        port: String,
        /// The command.
        command: &'static str,
        /// The cause.
        #[source]
        source: EncodeError,
    },
    /// The sensor reports other outputs than were set.
    #[error("{port}: GET_CONFIG reports outputs {reported:#010x}, set {requested:#010x}")]
    ConfigMismatch {
        /// The device path.
        port: String,
        /// The output bits set.
        requested: u32,
        /// The output bits reported.
        reported: u32,
    },
    /// The configuration cannot give what the reader needs.
    #[error("{port}: {reason}")]
    BadConfig {
        /// The device path.
        port: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// The reader thread could not be started.
    #[error("{port}: cannot start the reader thread: {source}")]
    Spawn {
        /// The device path.
        port: String,
        /// The cause.
        #[source]
        source: io::Error,
    },
}

/// An open LPMS-B2 serial port (see the module documentation).
pub struct LpmsPort {
    pub(super) port: Box<dyn SerialPort>,
    pub(super) path: String,
    pub(super) decoder: Decoder,
    pub(super) timeout: Duration,
    pub(super) configured: Option<LpmsConfig>,
}

impl std::fmt::Debug for LpmsPort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LpmsPort")
            .field("path", &self.path)
            .field("timeout", &self.timeout)
            .field("configured", &self.configured)
            .finish_non_exhaustive()
    }
}

impl LpmsPort {
    /// Opens `path` at `baud`; `timeout` bounds each blocking read (the reader checks for a
    /// stop request that often). Stale input is discarded.
    pub fn open(path: &str, baud: u32, timeout: Duration) -> Result<Self, PortError> {
        let open_err = |source| PortError::Open {
            port: path.to_owned(),
            source,
        };
        let port = serialport::new(path, baud)
            .timeout(timeout)
            .open()
            .map_err(open_err)?;
        port.clear(ClearBuffer::Input).map_err(open_err)?;
        Ok(Self {
            port,
            path: path.to_owned(),
            decoder: Decoder::with_max_data_len(MAX_SENSOR_PAYLOAD),
            timeout,
            configured: None,
        })
    }

    /// The device path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The configuration applied by the last successful [`configure`](Self::configure).
    pub fn configured(&self) -> Option<&LpmsConfig> {
        self.configured.as_ref()
    }

    /// Writes one frame.
    pub fn send(&mut self, frame: &Frame) -> Result<(), PortError> {
        let command = command_name(frame.command);
        let bytes = encode(frame).map_err(|source| PortError::Encode {
            port: self.path.clone(),
            command,
            source,
        })?;
        self.port
            .write_all(&bytes)
            .and_then(|()| self.port.flush())
            .map_err(|source| PortError::Write {
                port: self.path.clone(),
                command,
                source,
            })
    }

    /// Sends `frame` and returns the first reply that is an ACK, a NACK or a frame with the
    /// same command id (a GET reply); streamed data in between is skipped. A NACK is an error.
    pub fn request(&mut self, frame: &Frame, timeout: Duration) -> Result<Frame, PortError> {
        let command = command_name(frame.command);
        self.send(frame)?;
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 256];
        loop {
            for r in self.decoder.by_ref() {
                let Ok(reply) = r else { continue };
                match Reply::of(&reply) {
                    Reply::Ack => return Ok(reply),
                    Reply::Nack => {
                        return Err(PortError::Nack {
                            port: self.path.clone(),
                            command,
                        });
                    }
                    Reply::Other if reply.command == frame.command => return Ok(reply),
                    Reply::Other => {}
                }
            }
            let remaining = deadline.saturating_duration_since(Instant::now());
            if remaining.is_zero() {
                return Err(PortError::Timeout {
                    port: self.path.clone(),
                    command,
                    timeout,
                });
            }
            self.read_some(&mut buf, remaining, command)?;
        }
    }

    /// One blocking read of at most `wait` into the decoder.
    fn read_some(
        &mut self,
        buf: &mut [u8],
        wait: Duration,
        command: &'static str,
    ) -> Result<(), PortError> {
        let read_err = |path: &str, source| PortError::Read {
            port: path.to_owned(),
            command,
            source,
        };
        self.port
            .set_timeout(wait)
            .map_err(|e| read_err(&self.path, io::Error::from(e)))?;
        // After the decoder is drained it holds less than one frame, so this leaves room for
        // at least one more; reading no more than fits means `push` takes every byte.
        let room = self.decoder.capacity() - self.decoder.pending();
        let len = buf.len().min(room);
        let n = match self.port.read(&mut buf[..len]) {
            Ok(0) => {
                return Err(PortError::Closed {
                    port: self.path.clone(),
                    command,
                });
            }
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                return Ok(());
            }
            Err(e) => return Err(read_err(&self.path, e)),
        };
        let _taken = self.decoder.push(&buf[..n]);
        Ok(())
    }

    /// Sends a set-up command and requires an ACK.
    fn command_acked(&mut self, frame: &Frame, timeout: Duration) -> Result<(), PortError> {
        let reply = self.request(frame, timeout)?;
        if Reply::of(&reply) == Reply::Ack {
            Ok(())
        } else {
            Err(PortError::BadReply {
                port: self.path.clone(),
                command: command_name(frame.command),
                source: CommandError::UnexpectedReply {
                    expected: "ACK",
                    got: reply.command,
                },
            })
        }
    }

    /// Sets the sensor up: command mode, transmit data, (optionally) GET_CONFIG check, stream
    /// frequency, stream mode; each step waits for its ACK. After this the sensor streams.
    pub fn configure(&mut self, cfg: &LpmsConfig) -> Result<(), PortError> {
        if !cfg.outputs.quaternion {
            return Err(PortError::BadConfig {
                port: self.path.clone(),
                reason: "the outputs must include the quaternion",
            });
        }
        let id = cfg.sensor_id;
        let t = cfg.reply_timeout;
        self.configured = None;
        self.command_acked(&commands::goto_command_mode(id), t)?;
        self.command_acked(&commands::set_transmit_data(id, cfg.outputs), t)?;
        if cfg.verify_config {
            let reply = self.request(&commands::get_config(id), t)?;
            let word = commands::parse_config(&reply).map_err(|source| PortError::BadReply {
                port: self.path.clone(),
                command: "GET_CONFIG",
                source,
            })?;
            if Outputs::from_bits(word) != cfg.outputs {
                return Err(PortError::ConfigMismatch {
                    port: self.path.clone(),
                    requested: cfg.outputs.bits(),
                    reported: word,
                });
            }
        }
        self.command_acked(&cfg.stream_freq.command(id), t)?;
        self.command_acked(&commands::goto_stream_mode(id), t)?;
        self.configured = Some(*cfg);
        Ok(())
    }
}
