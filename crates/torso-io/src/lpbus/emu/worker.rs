//! The emulator thread: polls the pty master for commands, answers them, and paces the stream
//! by absolute deadlines. Writes are non-blocking through a bounded output buffer, so a driver
//! that stops reading cannot stall the thread.

use std::io;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, Sender, TryRecvError};
use std::time::{Duration, Instant};

use rustix::event::{PollFd, PollFlags, Timespec, poll};
use rustix::io::Errno;

use super::super::decoder::Decoder;
use super::super::frame::{START, encode};
use super::device::Device;
use super::pty::Pty;
use super::{Counters, ImuFeed};

/// The longest the thread waits before looking at its control channel again.
const MAX_WAIT: Duration = Duration::from_millis(20);
/// Bytes queued for the driver beyond which new frames are dropped.
const MAX_QUEUED: usize = 64 * 1024;

/// Requests from the [`LpmsEmulator`](super::LpmsEmulator) handle.
pub(super) enum Control {
    /// Queue `n` junk bytes, then signal `done`.
    Garbage { n: usize, done: Sender<()> },
    /// Close the master side and end.
    Close,
}

/// The thread's state.
pub(super) struct Worker {
    pty: Pty,
    device: Device,
    feed: ImuFeed,
    ctl: Receiver<Control>,
    counters: Arc<Counters>,
    decoder: Decoder,
    out: Vec<u8>,
    next_due: Option<Instant>,
    junk_state: u64,
}

impl Worker {
    pub fn new(
        pty: Pty,
        device: Device,
        feed: ImuFeed,
        ctl: Receiver<Control>,
        counters: Arc<Counters>,
    ) -> Self {
        Self {
            pty,
            device,
            feed,
            ctl,
            counters,
            decoder: Decoder::new(),
            out: Vec::new(),
            next_due: None,
            junk_state: 0x9E37_79B9_7F4A_7C15,
        }
    }

    /// Runs until closed (or the handle is dropped); the pty closes when this returns.
    pub fn run(mut self) -> io::Result<()> {
        loop {
            loop {
                match self.ctl.try_recv() {
                    Ok(Control::Garbage { n, done }) => {
                        self.queue_junk(n);
                        let _ = done.send(());
                    }
                    Ok(Control::Close) | Err(TryRecvError::Disconnected) => return Ok(()),
                    Err(TryRecvError::Empty) => break,
                }
            }
            self.stream_due(Instant::now());
            self.flush()?;
            let wait = match self.next_due {
                Some(due) => due.saturating_duration_since(Instant::now()).min(MAX_WAIT),
                None => MAX_WAIT,
            };
            if self.wait_readable(wait)? {
                self.read_commands()?;
            }
        }
    }

    /// Queues a sample if stream mode is on and its deadline has come.
    fn stream_due(&mut self, now: Instant) {
        if !self.device.streaming() {
            self.next_due = None;
            return;
        }
        let due = *self.next_due.get_or_insert(now);
        if now < due {
            return;
        }
        let (q, g) = self.feed.get();
        match self.device.sample(q, g) {
            Ok(frame) => self.queue(&frame),
            Err(_) => {
                self.counters.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
        let period = self.device.freq().period();
        let mut next = due + period;
        if next <= now {
            next = now + period;
        }
        self.next_due = Some(next);
    }

    fn queue(&mut self, frame: &super::super::frame::Frame) {
        let Ok(bytes) = encode(frame) else { return };
        if self.out.len() + bytes.len() > MAX_QUEUED {
            self.counters.dropped.fetch_add(1, Ordering::Relaxed);
            return;
        }
        self.out.extend_from_slice(&bytes);
        if frame.command == super::super::commands::cmd::GET_SENSOR_DATA {
            self.counters.samples.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Deterministic junk with a start byte every seventh byte, so resynchronisation is
    /// exercised and not just skipping.
    fn queue_junk(&mut self, n: usize) {
        for i in 0..n {
            let mut x = self.junk_state;
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            self.junk_state = x;
            let byte = if i % 7 == 0 { START } else { (x >> 24) as u8 };
            self.out.push(byte);
        }
    }

    /// Writes what the pty takes now.
    fn flush(&mut self) -> io::Result<()> {
        while !self.out.is_empty() {
            match rustix::io::write(&self.pty.master, &self.out) {
                Ok(n) => {
                    self.out.drain(..n);
                }
                Err(Errno::AGAIN) => return Ok(()),
                Err(Errno::INTR) => {}
                Err(e) => return Err(e.into()),
            }
        }
        Ok(())
    }

    /// Waits up to `wait` for command bytes (or room to write, if output is queued).
    fn wait_readable(&mut self, wait: Duration) -> io::Result<bool> {
        let mut events = PollFlags::IN;
        if !self.out.is_empty() {
            events |= PollFlags::OUT;
        }
        let mut fds = [PollFd::new(&self.pty.master, events)];
        let timeout = Timespec::try_from(wait).unwrap_or(Timespec {
            tv_sec: 0,
            tv_nsec: 20_000_000,
        });
        match poll(&mut fds, Some(&timeout)) {
            Ok(_) | Err(Errno::INTR) => {}
            Err(e) => return Err(e.into()),
        }
        let revents = fds[0].revents();
        if !revents.contains(PollFlags::IN)
            && revents.intersects(PollFlags::ERR | PollFlags::HUP | PollFlags::NVAL)
        {
            // Cannot happen while the worker holds its own slave descriptor; end rather than
            // spin on a poll that returns at once.
            return Err(io::Error::other("pty master reports a hang-up"));
        }
        Ok(revents.contains(PollFlags::IN))
    }

    /// Reads the available command bytes and queues the answers.
    fn read_commands(&mut self) -> io::Result<()> {
        let mut buf = [0u8; 512];
        let n = match rustix::io::read(&self.pty.master, &mut buf) {
            Ok(n) => n,
            Err(Errno::AGAIN | Errno::INTR) => return Ok(()),
            Err(e) => return Err(e.into()),
        };
        let mut requests = Vec::new();
        self.decoder.feed(&buf[..n], |r| {
            if let Ok(frame) = r {
                requests.push(frame);
            }
        });
        for req in requests {
            self.counters.commands.fetch_add(1, Ordering::Relaxed);
            if let Some(reply) = self.device.handle(&req, self.feed.get()) {
                self.queue(&reply);
            }
        }
        Ok(())
    }
}
