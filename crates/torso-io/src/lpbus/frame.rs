//! One LPBUS frame and its byte encoding.
//!
//! ```text
//! 0x3A | sensor id u16 LE | command u16 LE | length n u16 LE | n data bytes | LRC u16 LE | 0x0D 0x0A
//! ```
//!
//! The LRC is the wrapping `u16` sum of every byte of the id, command, length and data fields
//! (a byte sum, not an XOR and not a sum of 16-bit words).

/// The start byte of every frame (`':'`).
pub const START: u8 = 0x3A;
/// The two terminator bytes of every frame (`"\r\n"`).
pub const END: [u8; 2] = [0x0D, 0x0A];
/// Bytes before the data: start, id, command, length.
pub const HEADER_LEN: usize = 7;
/// Bytes after the data: LRC and terminator.
pub const TRAILER_LEN: usize = 4;
/// Bytes of a frame that carries no data.
pub const MIN_FRAME_LEN: usize = HEADER_LEN + TRAILER_LEN;

/// One LPBUS frame: an addressed command (to the sensor) or reply / data (from it).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Frame {
    /// The sensor's bus id (the LPMS-B2 answers with its own id).
    pub sensor_id: u16,
    /// The command id (see [`cmd`](super::cmd)).
    pub command: u16,
    /// The payload, at most `u16::MAX` bytes to be encodable.
    pub data: Vec<u8>,
}

impl Frame {
    /// A frame with a payload.
    pub fn new(sensor_id: u16, command: u16, data: Vec<u8>) -> Self {
        Self {
            sensor_id,
            command,
            data,
        }
    }

    /// A frame without payload (most requests, ACK and NACK).
    pub fn empty(sensor_id: u16, command: u16) -> Self {
        Self::new(sensor_id, command, Vec::new())
    }

    /// The number of bytes [`encode`] produces for this frame.
    pub fn encoded_len(&self) -> usize {
        MIN_FRAME_LEN + self.data.len()
    }
}

/// Why a frame cannot be encoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The payload does not fit the 16-bit length field.
    #[error("LPBUS payload of {len} bytes exceeds the 65535-byte length field")]
    DataTooLong {
        /// The payload length.
        len: usize,
    },
}

/// The LRC of a frame with these header fields and payload; `len` is the value of the length
/// field (the payload length for a well-formed frame).
pub fn lrc(sensor_id: u16, command: u16, len: u16, data: &[u8]) -> u16 {
    let header = sensor_id
        .to_le_bytes()
        .into_iter()
        .chain(command.to_le_bytes())
        .chain(len.to_le_bytes());
    header
        .chain(data.iter().copied())
        .fold(0u16, |sum, b| sum.wrapping_add(u16::from(b)))
}

/// The bytes of `frame` on the wire.
pub fn encode(frame: &Frame) -> Result<Vec<u8>, EncodeError> {
    let len = u16::try_from(frame.data.len()).map_err(|_| EncodeError::DataTooLong {
        len: frame.data.len(),
    })?;
    let mut out = Vec::with_capacity(frame.encoded_len());
    out.push(START);
    out.extend_from_slice(&frame.sensor_id.to_le_bytes());
    out.extend_from_slice(&frame.command.to_le_bytes());
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&frame.data);
    out.extend_from_slice(&lrc(frame.sensor_id, frame.command, len, &frame.data).to_le_bytes());
    out.extend_from_slice(&END);
    Ok(out)
}
