//! The streaming LPBUS decoder: bytes in any split, frames out.
//!
//! Push bytes with [`Decoder::push`] (or [`Decoder::feed`]) and take results with
//! [`Iterator::next`] until it returns `None` (it needs more bytes). Garbage before a start byte
//! is skipped and counted. A frame whose length field exceeds the decoder's maximum, whose LRC
//! does not match or whose terminator is wrong is reported as an error, and decoding resumes at
//! the next start byte *after* the rejected one, so a real frame that a false start byte
//! overlapped is still found.
//!
//! Memory is bounded: the decoder buffers at most [`Decoder::capacity`] bytes (two frames of
//! the maximum length); `push` accepts only what fits and says how much it took.

use super::frame::{END, Frame, HEADER_LEN, MIN_FRAME_LEN, START, TRAILER_LEN, lrc};

/// The default maximum payload length; longer length fields are treated as garbage.
pub const DEFAULT_MAX_DATA_LEN: u16 = 1024;

/// Why the bytes at a start byte are not a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// The length field is larger than the decoder accepts.
    #[error("LPBUS length field {len} exceeds the maximum {max}")]
    Oversize {
        /// The length field.
        len: u16,
        /// The decoder's maximum payload length.
        max: u16,
    },
    /// The LRC field does not match the sum over the frame.
    #[error("LPBUS checksum mismatch: computed {computed:#06x}, received {received:#06x}")]
    BadChecksum {
        /// The LRC computed over the received bytes.
        computed: u16,
        /// The LRC field received.
        received: u16,
    },
    /// The two bytes after the LRC are not `0x0D 0x0A`.
    #[error("LPBUS terminator is {found:02x?}, expected [0d, 0a]")]
    BadTerminator {
        /// The two bytes found.
        found: [u8; 2],
    },
}

/// What the decoder has seen so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Good frames returned.
    pub frames: u64,
    /// Frames rejected for their LRC.
    pub bad_checksum: u64,
    /// Frames rejected for their terminator.
    pub bad_terminator: u64,
    /// Start bytes rejected for an oversize length field.
    pub oversize: u64,
    /// Bytes discarded: skipped while looking for a start byte, plus the start byte of every
    /// rejected frame.
    pub garbage_bytes: u64,
}

/// A streaming LPBUS frame decoder (see the module documentation).
#[derive(Debug, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    pos: usize,
    max_data_len: u16,
    stats: DecoderStats,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// A decoder accepting payloads up to [`DEFAULT_MAX_DATA_LEN`] bytes.
    pub fn new() -> Self {
        Self::with_max_data_len(DEFAULT_MAX_DATA_LEN)
    }

    /// A decoder accepting payloads up to `max_data_len` bytes. A smaller maximum bounds how
    /// long a false start byte followed by a plausible length can hold back the frames after
    /// it (until enough bytes arrive to check its LRC).
    pub fn with_max_data_len(max_data_len: u16) -> Self {
        let mut d = Self {
            buf: Vec::new(),
            pos: 0,
            max_data_len,
            stats: DecoderStats::default(),
        };
        d.buf.reserve_exact(d.capacity());
        d
    }

    /// The largest payload length this decoder accepts.
    pub fn max_data_len(&self) -> u16 {
        self.max_data_len
    }

    /// The most bytes the decoder buffers.
    pub fn capacity(&self) -> usize {
        2 * (MIN_FRAME_LEN + usize::from(self.max_data_len))
    }

    /// Bytes buffered and not yet consumed.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// The counters so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Buffers as much of `bytes` as fits and returns how many it took. Every byte is taken when
    /// the results of the previous pushes have been drained with [`next`](Iterator::next) and
    /// `bytes.len()` is at most half the [`capacity`](Decoder::capacity).
    #[must_use = "bytes beyond the returned count were not taken"]
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        if self.pos > 0 {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
        let room = self.capacity().saturating_sub(self.buf.len());
        let n = room.min(bytes.len());
        self.buf.extend_from_slice(&bytes[..n]);
        n
    }

    /// Pushes all of `bytes`, handing every result to `on_result` as it is decoded. Results
    /// left over from earlier pushes come first.
    pub fn feed(&mut self, mut bytes: &[u8], mut on_result: impl FnMut(Result<Frame, FrameError>)) {
        loop {
            for r in self.by_ref() {
                on_result(r);
            }
            if bytes.is_empty() {
                return;
            }
            let n = self.push(bytes);
            bytes = &bytes[n..];
        }
    }

    /// Discards the byte at the current start position after a rejected frame.
    fn reject(&mut self, err: FrameError) -> Option<Result<Frame, FrameError>> {
        self.pos += 1;
        self.stats.garbage_bytes += 1;
        match err {
            FrameError::Oversize { .. } => self.stats.oversize += 1,
            FrameError::BadChecksum { .. } => self.stats.bad_checksum += 1,
            FrameError::BadTerminator { .. } => self.stats.bad_terminator += 1,
        }
        Some(Err(err))
    }

    /// The next frame or rejection from the buffered bytes; `None` when more bytes are needed.
    fn decode_next(&mut self) -> Option<Result<Frame, FrameError>> {
        let avail = &self.buf[self.pos..];
        let Some(skip) = avail.iter().position(|&b| b == START) else {
            self.stats.garbage_bytes += avail.len() as u64;
            self.buf.clear();
            self.pos = 0;
            return None;
        };
        self.stats.garbage_bytes += skip as u64;
        self.pos += skip;
        let f = &self.buf[self.pos..];
        if f.len() < HEADER_LEN {
            return None;
        }
        let sensor_id = u16::from_le_bytes([f[1], f[2]]);
        let command = u16::from_le_bytes([f[3], f[4]]);
        let len = u16::from_le_bytes([f[5], f[6]]);
        if len > self.max_data_len {
            return self.reject(FrameError::Oversize {
                len,
                max: self.max_data_len,
            });
        }
        let n = usize::from(len);
        if f.len() < HEADER_LEN + n + TRAILER_LEN {
            return None;
        }
        let data = &f[HEADER_LEN..HEADER_LEN + n];
        let t = &f[HEADER_LEN + n..HEADER_LEN + n + TRAILER_LEN];
        let computed = lrc(sensor_id, command, len, data);
        let received = u16::from_le_bytes([t[0], t[1]]);
        if computed != received {
            return self.reject(FrameError::BadChecksum { computed, received });
        }
        if [t[2], t[3]] != END {
            return self.reject(FrameError::BadTerminator {
                found: [t[2], t[3]],
            });
        }
        let frame = Frame::new(sensor_id, command, data.to_vec());
        self.pos += HEADER_LEN + n + TRAILER_LEN;
        self.stats.frames += 1;
        Some(Ok(frame))
    }
}

/// Yields the frames and rejections in the buffered bytes; `None` means "push more bytes". The
/// iterator is not fused: it yields again after the next push.
impl Iterator for Decoder {
    type Item = Result<Frame, FrameError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.decode_next()
    }
}
