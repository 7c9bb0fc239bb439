//! The MCAP log writer: a logger thread that turns each control step into messages and writes
//! them, fed through a bounded queue the control loop never waits on. A step that finds the
//! queue full is counted (and the count is reported at the end and written into the log), never
//! dropped silently.

use super::json::{
    CalibrationMsg, ConfigMsg, CourseMsg, EventMsg, FsrMsg, InputsMsg, JSON_TOPICS, LoopMsg,
    SimMsg, StateMsg, schema,
};
use super::ros::{Imu, Twist, imu_schema, to_cdr, twist_schema};
use crate::frames::Frame;
use mcap::records::MessageHeader;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use torso_core::controller::{CalibrationEvent, Output};
use torso_core::supervisor::State;

/// Steps the queue holds (10 s at 100 Hz) before the logger counts a drop.
pub const QUEUE_STEPS: usize = 1000;

/// Log time between chunk flushes (ns): a crash loses at most this much of the log.
const FLUSH_EVERY_NS: u64 = 500_000_000;

/// A log that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be created or written.
    #[error("{path}: {message}")]
    Io {
        /// The log file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// What the loop hands the logger. A step travels by value (no allocation on the loop's
/// path), hence the size difference between the variants.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Record {
    /// One control step.
    Step {
        /// Step number.
        step: u64,
        /// Exactly what the controller was given.
        frame: Frame,
        /// What it returned.
        output: Output,
        /// Where the simulated device was (simulation only).
        pose: Option<crate::rt::source::Pose>,
    },
    /// The simulated task's reference path `(x, y)` (m), once.
    Course(Vec<(f64, f64)>),
    /// The profile in force after an accepted direction calibration.
    Profile {
        /// Step time (s).
        t: f64,
        /// The profile (written as TOML by the logger thread).
        profile: torso_core::profile::ProfileFile,
    },
    /// A loop or runtime event in words.
    Event {
        /// Step time (s).
        t: f64,
        /// `loop`, `fault`, ...
        kind: &'static str,
        /// What happened.
        text: String,
    },
    /// The loop statistics, written last.
    Loop(LoopMsg),
}

/// The loop's end of the logger.
pub struct Logger {
    tx: Option<SyncSender<Record>>,
    dropped: Arc<AtomicU64>,
    thread: Option<JoinHandle<Result<u64, LogError>>>,
    path: PathBuf,
}

impl Logger {
    /// Creates `path` and starts the logger thread; `start_unix_ns` is the wall-clock time of
    /// step time 0 (message log times are that plus the step time).
    pub fn create(path: &Path, config: &ConfigMsg, start_unix_ns: u64) -> Result<Logger, LogError> {
        let io = |e: &dyn std::fmt::Display| LogError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let file = File::create(path).map_err(|e| io(&e))?;
        let mut w = Channels::open(BufWriter::new(file), start_unix_ns).map_err(|e| io(&e))?;
        w.config(config).map_err(|e| io(&e))?;
        let (tx, rx) = sync_channel(QUEUE_STEPS);
        let dropped = Arc::new(AtomicU64::new(0));
        let p = path.to_path_buf();
        let thread = std::thread::Builder::new()
            .name("torso-log".into())
            .spawn(move || {
                drain(w, rx).map_err(|e| LogError::Io {
                    path: p,
                    message: e.to_string(),
                })
            })
            .map_err(|e| io(&e))?;
        Ok(Logger {
            tx: Some(tx),
            dropped,
            thread: Some(thread),
            path: path.to_path_buf(),
        })
    }

    /// Hands a record to the logger without waiting; counts it as dropped if the queue is full.
    pub fn log(&self, r: Record) {
        if let Some(tx) = &self.tx {
            match tx.try_send(r) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                    self.dropped.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
    }

    /// Records the queue could not take so far.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Hands over the last record (waiting for room: the loop has ended), closes the queue and
    /// waits for the file to be finished. Returns the messages written.
    pub fn finish(mut self, last: Record) -> Result<u64, LogError> {
        if let Some(tx) = self.tx.take() {
            let _ = tx.send(last);
        }
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(LogError::Io {
                path: self.path.clone(),
                message: "the logger thread panicked".into(),
            }),
            None => Ok(0),
        }
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        self.tx.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The open file with its channels.
struct Channels {
    w: mcap::Writer<BufWriter<File>>,
    ids: BTreeMap<&'static str, u16>,
    seq: u32,
    start_ns: u64,
    last_flush: u64,
    messages: u64,
    previous: Option<State>,
}

type McapResult<T> = Result<T, mcap::McapError>;

impl Channels {
    fn open(out: BufWriter<File>, start_ns: u64) -> McapResult<Channels> {
        let mut w = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("torso {}", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .chunk_size(Some(256 * 1024))
            .create(out)?;
        let mut ids = BTreeMap::new();
        let none = BTreeMap::new();
        let twist = w.add_schema(
            "geometry_msgs/msg/Twist",
            "ros2msg",
            twist_schema().as_bytes(),
        )?;
        let imu = w.add_schema("sensor_msgs/msg/Imu", "ros2msg", imu_schema().as_bytes())?;
        ids.insert("/cmd_vel", w.add_channel(twist, "/cmd_vel", "cdr", &none)?);
        ids.insert("/imu/bar", w.add_channel(imu, "/imu/bar", "cdr", &none)?);
        ids.insert("/imu/base", w.add_channel(imu, "/imu/base", "cdr", &none)?);
        for topic in JSON_TOPICS {
            let name = format!("torso{}", topic.replace("/torso/", "/").replace('/', "."));
            let s = w.add_schema(&name, "jsonschema", schema(topic).as_bytes())?;
            ids.insert(topic, w.add_channel(s, topic, "json", &none)?);
        }
        Ok(Channels {
            w,
            ids,
            seq: 0,
            start_ns,
            last_flush: start_ns,
            messages: 0,
            previous: None,
        })
    }

    fn at(&self, t: f64) -> u64 {
        let t = if t.is_finite() && t > 0.0 { t } else { 0.0 };
        self.start_ns.saturating_add((t * 1e9) as u64)
    }

    fn put(&mut self, topic: &'static str, ns: u64, data: &[u8]) -> McapResult<()> {
        let Some(&channel_id) = self.ids.get(topic) else {
            return Ok(());
        };
        self.seq = self.seq.wrapping_add(1);
        self.messages += 1;
        self.w.write_to_known_channel(
            &MessageHeader {
                channel_id,
                sequence: self.seq,
                log_time: ns,
                publish_time: ns,
            },
            data,
        )
    }

    fn json<T: serde::Serialize>(&mut self, topic: &'static str, ns: u64, m: &T) -> McapResult<()> {
        let bytes = serde_json::to_vec(m)
            .map_err(|e| mcap::McapError::Io(std::io::Error::other(format!("{topic}: {e}"))))?;
        self.put(topic, ns, &bytes)
    }

    fn config(&mut self, c: &ConfigMsg) -> McapResult<()> {
        self.json("/torso/config", self.start_ns, c)
    }

    fn event(&mut self, t: f64, kind: &str, text: String) -> McapResult<()> {
        let ns = self.at(t);
        self.json(
            "/torso/events",
            ns,
            &EventMsg {
                t,
                kind: kind.to_string(),
                text,
            },
        )
    }

    fn record(&mut self, r: Record) -> McapResult<()> {
        match r {
            Record::Step {
                step,
                frame,
                output,
                pose,
            } => {
                self.step(step, &frame, &output)?;
                if let Some(p) = pose {
                    let ns = self.at(frame.t);
                    self.json("/torso/sim", ns, &SimMsg::new(frame.t, &p))?;
                }
            }
            Record::Course(points) => {
                let ns = self.at(0.0);
                self.json("/torso/course", ns, &CourseMsg::new(&points))?;
            }
            Record::Profile { t, profile } => {
                let ns = self.at(t);
                self.json(
                    "/torso/calibration",
                    ns,
                    &CalibrationMsg {
                        t,
                        kind: "profile".into(),
                        accepted: true,
                        reason: None,
                        profile_toml: Some(crate::files::profile_toml(&profile)),
                    },
                )?;
            }
            Record::Event { t, kind, text } => self.event(t, kind, text)?,
            Record::Loop(m) => {
                let ns = self.last_flush.max(self.start_ns);
                self.json("/torso/loop", ns, &m)?;
            }
        }
        Ok(())
    }

    fn step(&mut self, step: u64, f: &Frame, o: &Output) -> McapResult<()> {
        let t = f.t;
        let ns = self.at(t);
        self.json("/torso/inputs", ns, &InputsMsg::new(step, f))?;
        self.json("/torso/state", ns, &StateMsg::new(step, t, o))?;
        let cdr =
            |e: cdr_encoding::Error| mcap::McapError::Io(std::io::Error::other(e.to_string()));
        self.put(
            "/cmd_vel",
            ns,
            &to_cdr(&Twist::planar(o.v, o.w)).map_err(cdr)?,
        )?;
        for (topic, frame, q) in [("/imu/bar", "bar", f.bar), ("/imu/base", "base", f.base)] {
            if let Some(q) = q {
                let m = Imu::orientation(ns, frame, [q.w, q.x, q.y, q.z]);
                self.put(topic, ns, &to_cdr(&m).map_err(cdr)?)?;
            }
        }
        if let Some(v) = &f.fsr {
            let m = FsrMsg {
                t,
                volts: v.iter().map(|&x| super::json::Num(x)).collect(),
            };
            self.json("/torso/fsr", ns, &m)?;
        }
        if self.previous != Some(o.state) {
            let why = o.rule.map(|r| format!(" ({})", r.id())).unwrap_or_default();
            let kind = if matches!(o.state, State::Fault | State::Estop) {
                "fault"
            } else {
                "state"
            };
            self.event(t, kind, format!("{}{why}", o.state.name()))?;
            self.previous = Some(o.state);
        }
        if let Some(n) = &o.notice {
            self.event(t, "notice", n.to_string())?;
        }
        if let Some(e) = &o.event {
            let (kind, accepted, reason) = match e {
                CalibrationEvent::Started(k) => (k.name(), false, Some("started".to_string())),
                CalibrationEvent::Accepted(k) => (k.name(), true, None),
                CalibrationEvent::Rejected(k, why) => (k.name(), false, Some(why.to_string())),
            };
            let text = match e {
                CalibrationEvent::Started(k) => format!("{} calibration started", k.name()),
                CalibrationEvent::Accepted(k) => format!("{} calibration accepted", k.name()),
                CalibrationEvent::Rejected(k, why) => {
                    format!("{} calibration rejected: {why}", k.name())
                }
            };
            self.event(t, "calibration", text)?;
            if !matches!(e, CalibrationEvent::Started(_)) {
                self.json(
                    "/torso/calibration",
                    ns,
                    &CalibrationMsg {
                        t,
                        kind: kind.to_string(),
                        accepted,
                        reason,
                        profile_toml: None,
                    },
                )?;
            }
        }
        if ns.saturating_sub(self.last_flush) >= FLUSH_EVERY_NS {
            // Close the chunk and push it to the disk: a crash loses at most this much.
            self.w.flush()?;
            self.last_flush = ns;
        }
        Ok(())
    }
}

fn drain(mut c: Channels, rx: Receiver<Record>) -> McapResult<u64> {
    while let Ok(r) = rx.recv() {
        c.record(r)?;
    }
    c.w.finish()?;
    Ok(c.messages)
}
