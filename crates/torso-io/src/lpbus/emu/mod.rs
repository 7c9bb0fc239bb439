//! A fake LPMS-B2 on a pseudo-terminal, so the whole IMU stack runs without Bluetooth.
//!
//! [`LpmsEmulator::start`] opens a raw pty pair and runs the sensor on a thread: the driver
//! opens [`slave_path`](LpmsEmulator::slave_path); the emulator ACKs the set-up commands,
//! answers GET_CONFIG and, in stream mode, writes GET_SENSOR_DATA frames at the set rate
//! (absolute deadlines, a missed deadline is skipped rather than bursted) with the orientation
//! from an [`ImuFeed`] and a sample counter as timestamp. Faults: [`close`](LpmsEmulator::close)
//! closes the master side mid-run, so the driver sees the port die;
//! [`garbage`](LpmsEmulator::garbage) injects junk bytes into the stream. Dropping the emulator
//! stops it.

mod device;
mod pty;
mod worker;

use std::io;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;

use device::Device;
use worker::{Control, Worker};

/// Why the emulator cannot start or act.
#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    /// A pseudo-terminal call failed.
    #[error("pseudo-terminal {step}: {source}")]
    Pty {
        /// The call.
        step: &'static str,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// The emulator thread could not be started.
    #[error("cannot start the emulator thread: {0}")]
    Spawn(#[source] io::Error),
    /// The emulator has been closed or has failed.
    #[error("the emulator is not running")]
    NotRunning,
}

/// The orientation and gyro the emulated sensor reports; clones share one value.
#[derive(Debug, Clone)]
pub struct ImuFeed {
    inner: Arc<Mutex<([f64; 4], [f64; 3])>>,
}

impl Default for ImuFeed {
    fn default() -> Self {
        Self::new([1.0, 0.0, 0.0, 0.0], [0.0; 3])
    }
}

impl ImuFeed {
    /// A feed starting at `quaternion` (w x y z) and `gyro`.
    pub fn new(quaternion: [f64; 4], gyro: [f64; 3]) -> Self {
        Self {
            inner: Arc::new(Mutex::new((quaternion, gyro))),
        }
    }

    /// Sets the values every later sample reports.
    pub fn set(&self, quaternion: [f64; 4], gyro: [f64; 3]) {
        *self.inner.lock().unwrap_or_else(PoisonError::into_inner) = (quaternion, gyro);
    }

    /// The current values.
    pub fn get(&self) -> ([f64; 4], [f64; 3]) {
        *self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Counts kept by the emulator thread.
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub samples: AtomicU64,
    pub commands: AtomicU64,
    pub dropped: AtomicU64,
}

/// A snapshot of the emulator's counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EmulatorStats {
    /// GET_SENSOR_DATA frames queued for the driver.
    pub samples: u64,
    /// Command frames received.
    pub commands: u64,
    /// Frames not queued because the driver is not reading.
    pub dropped: u64,
}

/// A running fake LPMS-B2 (see the module documentation).
#[derive(Debug)]
pub struct LpmsEmulator {
    path: String,
    feed: ImuFeed,
    ctl: Option<Sender<Control>>,
    handle: Option<JoinHandle<io::Result<()>>>,
    counters: Arc<Counters>,
}

impl LpmsEmulator {
    /// Opens a pty and starts a sensor with bus id `sensor_id` reporting from `feed`.
    pub fn start(sensor_id: u16, feed: ImuFeed) -> Result<Self, EmulatorError> {
        let pty = pty::open_raw_pty()?;
        let path = pty.path.clone();
        let (ctl, rx) = mpsc::channel();
        let counters = Arc::new(Counters::default());
        let worker = Worker::new(
            pty,
            Device::new(sensor_id),
            feed.clone(),
            rx,
            Arc::clone(&counters),
        );
        let handle = std::thread::Builder::new()
            .name("lpms emulator".into())
            .spawn(move || worker.run())
            .map_err(EmulatorError::Spawn)?;
        Ok(Self {
            path,
            feed,
            ctl: Some(ctl),
            handle: Some(handle),
            counters,
        })
    }

    /// The pty slave for the driver to open.
    pub fn slave_path(&self) -> &str {
        &self.path
    }

    /// The feed the samples come from.
    pub fn feed(&self) -> ImuFeed {
        self.feed.clone()
    }

    /// The counts so far.
    pub fn stats(&self) -> EmulatorStats {
        let c = &self.counters;
        EmulatorStats {
            samples: c.samples.load(Ordering::Relaxed),
            commands: c.commands.load(Ordering::Relaxed),
            dropped: c.dropped.load(Ordering::Relaxed),
        }
    }

    /// Queues `n` junk bytes (with start bytes among them) into the output stream and returns
    /// once they are queued: every frame sampled after this returns follows the junk.
    pub fn garbage(&self, n: usize) -> Result<(), EmulatorError> {
        let ctl = self.ctl.as_ref().ok_or(EmulatorError::NotRunning)?;
        let (done, queued) = mpsc::channel();
        ctl.send(Control::Garbage { n, done })
            .map_err(|_| EmulatorError::NotRunning)?;
        queued.recv().map_err(|_| EmulatorError::NotRunning)
    }

    /// Closes the master side and waits for the thread to end; the driver's port then reports
    /// a hang-up. Returns the thread's own I/O error if it had failed before.
    pub fn close(&mut self) -> io::Result<()> {
        if let Some(ctl) = self.ctl.take() {
            let _ = ctl.send(Control::Close);
        }
        match self.handle.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(io::Error::other("the emulator thread panicked")),
            None => Ok(()),
        }
    }
}

impl Drop for LpmsEmulator {
    fn drop(&mut self) {
        let _ = self.close();
    }
}
