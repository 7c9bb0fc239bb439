//! The streaming reader: a thread that turns a configured port's GET_SENSOR_DATA frames into
//! [`ImuSample`]s for a callback, and reports how it ended.
//!
//! The thread blocks in the port's read (bounded by the port timeout, so it notices a stop
//! request within one timeout and never spins). It ends on a stop request, on end of stream or
//! on a read error (the device vanished, the pty master closed), returning a [`ReaderExit`]
//! from [`LpmsReader::join`]; the shared [`alive`](LpmsReader::alive) flag turns false when the
//! thread ends for any reason, including a panicking callback.

use std::io::{self, Read};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Instant;

use super::commands::cmd;
use super::data::decode_sensor_data;
use super::decoder::Decoder;
use super::outputs::Outputs;
use super::port::{LpmsPort, PortError};

/// A sample is rejected when its quaternion norm differs from 1 by more than this (the LRC is
/// a weak check; a corrupted orientation must not reach the controller).
pub const QUATERNION_NORM_TOLERANCE: f64 = 0.05;

/// One orientation sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// The sensor's timestamp.
    pub sensor_ts: u32,
    /// The orientation quaternion, w x y z, as sent.
    pub quaternion: [f64; 4],
    /// The raw gyro if streamed, else the angular velocity if streamed.
    pub gyro: Option<[f64; 3]>,
    /// When the read that completed the frame returned.
    pub received: Instant,
}

/// Why the reader thread ended.
#[derive(Debug)]
pub enum ReaderExit {
    /// [`LpmsReader::stop`] (or drop) asked it to.
    Stopped,
    /// The port reported end of stream.
    EndOfStream,
    /// A read failed (port closed, device vanished).
    Io(io::Error),
    /// The sample callback panicked.
    CallbackPanicked,
}

/// Counts kept by the reader thread.
#[derive(Debug, Default)]
struct Counters {
    samples: AtomicU64,
    bad_frames: AtomicU64,
    bad_data: AtomicU64,
    rejected: AtomicU64,
}

/// A snapshot of the reader's counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReaderStats {
    /// Samples handed to the callback.
    pub samples: u64,
    /// Frames rejected by the decoder (checksum, terminator, oversize).
    pub bad_frames: u64,
    /// GET_SENSOR_DATA payloads that do not match the output bitset.
    pub bad_data: u64,
    /// Samples dropped for a non-finite value or a quaternion norm outside tolerance.
    pub rejected: u64,
}

/// Sets the alive flag false when the thread ends, even by unwinding.
struct AliveGuard(Arc<AtomicBool>);

impl Drop for AliveGuard {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

/// A running reader thread (see the module documentation). Dropping it stops and joins the
/// thread.
#[derive(Debug)]
pub struct LpmsReader {
    handle: Option<JoinHandle<ReaderExit>>,
    alive: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    path: String,
}

impl LpmsPort {
    /// Starts the reader thread on this configured port, handing every valid sample to
    /// `on_sample` on that thread (keep it short: store the newest sample and return).
    pub fn into_reader<F>(self, on_sample: F) -> Result<LpmsReader, PortError>
    where
        F: FnMut(ImuSample) + Send + 'static,
    {
        let Some(cfg) = self.configured else {
            return Err(PortError::BadConfig {
                port: self.path,
                reason: "configure the sensor before starting the reader",
            });
        };
        let mut port = self.port;
        port.set_timeout(self.timeout)
            .map_err(|e| PortError::Read {
                port: self.path.clone(),
                command: "GET_SENSOR_DATA",
                source: io::Error::from(e),
            })?;
        let alive = Arc::new(AtomicBool::new(true));
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(Counters::default());
        let path = self.path.clone();
        let mut job = Job {
            port,
            decoder: self.decoder,
            outputs: cfg.outputs,
            on_sample,
            counters: Arc::clone(&counters),
        };
        let guard = AliveGuard(Arc::clone(&alive));
        let stop_flag = Arc::clone(&stop);
        let handle = std::thread::Builder::new()
            .name(format!("lpms {path}"))
            .spawn(move || {
                let _guard = guard;
                job.run(&stop_flag)
            })
            .map_err(|source| PortError::Spawn {
                port: path.clone(),
                source,
            })?;
        Ok(LpmsReader {
            handle: Some(handle),
            alive,
            stop,
            counters,
            path,
        })
    }
}

impl LpmsReader {
    /// The device path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// A flag that is true while the thread runs; share it with a watchdog.
    pub fn alive(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.alive)
    }

    /// Whether the thread still runs.
    pub fn is_alive(&self) -> bool {
        self.alive.load(Ordering::Acquire)
    }

    /// The counts so far.
    pub fn stats(&self) -> ReaderStats {
        let c = &self.counters;
        ReaderStats {
            samples: c.samples.load(Ordering::Relaxed),
            bad_frames: c.bad_frames.load(Ordering::Relaxed),
            bad_data: c.bad_data.load(Ordering::Relaxed),
            rejected: c.rejected.load(Ordering::Relaxed),
        }
    }

    /// Asks the thread to stop and waits for it (at most about one port timeout unless it had
    /// already ended on its own, whose exit is then returned).
    pub fn stop(mut self) -> ReaderExit {
        self.stop.store(true, Ordering::Release);
        self.wait()
    }

    /// Waits for the thread to end on its own (end of stream or error).
    pub fn join(mut self) -> ReaderExit {
        self.wait()
    }

    fn wait(&mut self) -> ReaderExit {
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(exit)) => exit,
            Some(Err(_)) => ReaderExit::CallbackPanicked,
            None => ReaderExit::Stopped,
        }
    }
}

impl Drop for LpmsReader {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        let _ = self.wait();
    }
}

/// What the reader thread owns.
struct Job<F> {
    port: Box<dyn serialport::SerialPort>,
    decoder: Decoder,
    outputs: Outputs,
    on_sample: F,
    counters: Arc<Counters>,
}

impl<F: FnMut(ImuSample)> Job<F> {
    fn run(&mut self, stop: &AtomicBool) -> ReaderExit {
        let mut buf = [0u8; 256];
        // Bytes that arrived with the last reply of the set-up are already in the decoder.
        self.drain(Instant::now());
        loop {
            if stop.load(Ordering::Acquire) {
                return ReaderExit::Stopped;
            }
            // After a drain the decoder holds less than one frame, so this many bytes fit.
            let room = self.decoder.capacity() - self.decoder.pending();
            let len = buf.len().min(room);
            match self.port.read(&mut buf[..len]) {
                Ok(0) => return ReaderExit::EndOfStream,
                Ok(n) => {
                    let _taken = self.decoder.push(&buf[..n]);
                    self.drain(Instant::now());
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return ReaderExit::Io(e),
            }
        }
    }

    fn drain(&mut self, received: Instant) {
        for r in self.decoder.by_ref() {
            let frame = match r {
                Ok(f) => f,
                Err(_) => {
                    self.counters.bad_frames.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
            };
            if frame.command != cmd::GET_SENSOR_DATA {
                continue;
            }
            let Ok(d) = decode_sensor_data(&frame.data, self.outputs) else {
                self.counters.bad_data.fetch_add(1, Ordering::Relaxed);
                continue;
            };
            let Some(quaternion) = d.quaternion else {
                self.counters.bad_data.fetch_add(1, Ordering::Relaxed);
                continue;
            };
            let gyro = d.gyro_raw.or(d.angular_velocity);
            if !plausible(&quaternion, gyro.as_ref()) {
                self.counters.rejected.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            self.counters.samples.fetch_add(1, Ordering::Relaxed);
            (self.on_sample)(ImuSample {
                sensor_ts: d.timestamp,
                quaternion,
                gyro,
                received,
            });
        }
    }
}

/// Finite values and a unit quaternion within [`QUATERNION_NORM_TOLERANCE`].
fn plausible(q: &[f64; 4], gyro: Option<&[f64; 3]>) -> bool {
    let finite = q
        .iter()
        .chain(gyro.into_iter().flatten())
        .all(|v| v.is_finite());
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    finite && (norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE
}
