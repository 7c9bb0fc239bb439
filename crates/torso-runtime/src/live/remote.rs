//! Inputs from outside the rider's posture: e-stop requests (ROS 2 `/torso/estop`, the
//! display's stop button), the remote e-stop heartbeat, and calibration requests from the
//! display. Other threads post them to a [`Remote`]; the loop's [`RemoteInputs`] turns them into
//! fields of the step's frame (`estop`, `remote_link`, `calibrate`) before `Controller::step`, so
//! the log records them and a replay reproduces their effect. None of them can cause motion: an
//! e-stop latches SAF-7, a silent heartbeat is SAF-4, a calibration commands zero (SAF-11).

use crate::frames::Frame;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};
use torso_core::controller::{CalibrationKind, RemoteLink};

/// Who asked for an e-stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopBy {
    /// A `true` on ROS 2 `/torso/estop`.
    Ros2,
    /// The display's stop button (with the token).
    Display,
}

impl StopBy {
    fn code(self) -> u8 {
        match self {
            StopBy::Ros2 => 1,
            StopBy::Display => 2,
        }
    }

    fn words(code: u8) -> &'static str {
        match code {
            1 => "e-stop from ROS 2 /torso/estop",
            _ => "e-stop from the display",
        }
    }
}

/// Where other threads post remote inputs (shared by `Arc`; every call is lock-free).
#[derive(Debug, Default)]
pub struct Remote {
    estop: AtomicU8,
    messages: AtomicU64,
    calibrate: AtomicU8,
}

impl Remote {
    /// A new, quiet remote.
    pub fn new() -> Arc<Remote> {
        Arc::new(Remote::default())
    }

    /// Asks for an e-stop (taken at the next step; SAF-7 latches it).
    pub fn estop(&self, by: StopBy) {
        self.estop.store(by.code(), Ordering::Release);
    }

    /// A message arrived on the e-stop link (`true` or `false`): the heartbeat.
    pub fn heartbeat(&self) {
        self.messages.fetch_add(1, Ordering::AcqRel);
    }

    /// Asks to start a calibration (taken at the next step; the controller accepts it only
    /// when its button gesture would be).
    pub fn request_calibration(&self, kind: CalibrationKind) {
        let code = match kind {
            CalibrationKind::Neutral => 1,
            CalibrationKind::Direction => 2,
        };
        self.calibrate.store(code, Ordering::Release);
    }
}

/// The loop's side of a [`Remote`].
#[derive(Debug)]
pub struct RemoteInputs {
    remote: Arc<Remote>,
    heartbeat_s: Option<f64>,
    seen: u64,
    heard_at: Option<f64>,
    link: RemoteLink,
}

impl RemoteInputs {
    /// Takes `remote`'s requests; with `heartbeat_s`, no e-stop-link message for that long is a
    /// silent link (and none yet keeps the device from arming).
    pub fn new(remote: Arc<Remote>, heartbeat_s: Option<f64>) -> RemoteInputs {
        let link = if heartbeat_s.is_some() {
            RemoteLink::Waiting
        } else {
            RemoteLink::Unused
        };
        RemoteInputs {
            remote,
            heartbeat_s,
            seen: 0,
            heard_at: None,
            link,
        }
    }

    /// The link state given to the last step.
    pub fn link(&self) -> RemoteLink {
        self.link
    }

    /// Puts this step's remote inputs into `frame` (loop time `t`); returns what changed, in
    /// words, for the log's events.
    pub fn apply(&mut self, frame: &mut Frame, t: f64) -> Vec<String> {
        let mut said = Vec::new();
        let by = self.remote.estop.swap(0, Ordering::AcqRel);
        if by != 0 {
            frame.estop = true;
            said.push(StopBy::words(by).to_string());
        }
        frame.calibrate = match self.remote.calibrate.swap(0, Ordering::AcqRel) {
            1 => Some(CalibrationKind::Neutral),
            2 => Some(CalibrationKind::Direction),
            _ => None,
        };
        if let Some(k) = frame.calibrate {
            said.push(format!("the display asked for a {} calibration", k.name()));
        }
        if let Some(limit) = self.heartbeat_s {
            let n = self.remote.messages.load(Ordering::Acquire);
            if n != self.seen {
                self.seen = n;
                self.heard_at = Some(t);
            }
            let link = match self.heard_at {
                None => RemoteLink::Waiting,
                Some(at) if t - at > limit => RemoteLink::Silent,
                Some(_) => RemoteLink::Alive,
            };
            if link != self.link {
                said.push(match link {
                    RemoteLink::Silent => {
                        format!("remote e-stop link silent for more than {limit} s")
                    }
                    RemoteLink::Alive => "remote e-stop link alive".to_string(),
                    _ => "remote e-stop link waiting".to_string(),
                });
            }
            self.link = link;
        }
        frame.remote_link = self.link;
        said
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_estop_request_is_one_step_of_estop_and_names_who_asked() {
        let r = Remote::new();
        let mut ri = RemoteInputs::new(r.clone(), None);
        let mut f = Frame::default();
        assert!(ri.apply(&mut f, 0.0).is_empty());
        assert!(!f.estop);
        r.estop(StopBy::Ros2);
        let said = ri.apply(&mut f, 0.01);
        assert!(f.estop);
        assert_eq!(said, vec!["e-stop from ROS 2 /torso/estop"]);
        let mut g = Frame::default();
        ri.apply(&mut g, 0.02);
        assert!(
            !g.estop,
            "a pulse: the supervisor latches it, a local reset clears it"
        );
        assert_eq!(g.remote_link, RemoteLink::Unused);
    }

    #[test]
    fn the_heartbeat_waits_then_lives_then_falls_silent_then_lives_again() {
        let r = Remote::new();
        let mut ri = RemoteInputs::new(r.clone(), Some(0.5));
        let mut f = Frame::default();
        ri.apply(&mut f, 0.0);
        assert_eq!(f.remote_link, RemoteLink::Waiting);
        r.heartbeat();
        ri.apply(&mut f, 0.1);
        assert_eq!(f.remote_link, RemoteLink::Alive);
        ri.apply(&mut f, 0.6);
        assert_eq!(
            f.remote_link,
            RemoteLink::Alive,
            "0.5 s exactly is still alive"
        );
        let said = ri.apply(&mut f, 0.61);
        assert_eq!(f.remote_link, RemoteLink::Silent);
        assert_eq!(said, vec!["remote e-stop link silent for more than 0.5 s"]);
        r.heartbeat();
        ri.apply(&mut f, 0.7);
        assert_eq!(f.remote_link, RemoteLink::Alive);
    }

    #[test]
    fn a_calibration_request_is_taken_once() {
        let r = Remote::new();
        let mut ri = RemoteInputs::new(r.clone(), None);
        r.request_calibration(CalibrationKind::Direction);
        let mut f = Frame::default();
        ri.apply(&mut f, 0.0);
        assert_eq!(f.calibrate, Some(CalibrationKind::Direction));
        ri.apply(&mut f, 0.01);
        assert_eq!(f.calibrate, None);
    }
}
