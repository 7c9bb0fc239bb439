//! Deterministic replay of a recorded frame stream through the real `Controller`, using the
//! stream's own timestamps (no wall clock), writing the controller's outputs as CSV.
//!
//! The output is written to a temporary file beside the target and renamed only after the whole
//! input has been read and replayed, so a malformed row leaves any existing output untouched.

use crate::files::{FileError, write_atomically};
use crate::frames::{FrameError, FrameReader};
use std::fmt::Write as _;
use std::path::Path;
use torso_core::config::{ConfigError, Device};
use torso_core::controller::{CalibrationEvent, Controller, Output};
use torso_core::deg_from_rad;
use torso_core::profile::ProfileFile;

/// The header of the replay output.
pub const OUTPUT_HEADER: &str = "t,state,v,w,v_raw,w_raw,theta_b_deg,delta,p,fault";

/// A failed replay.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The input is malformed.
    #[error(transparent)]
    Frames(#[from] FrameError),
    /// The starting profile does not fit the device.
    #[error("profile: {0}")]
    Profile(#[from] ConfigError),
    /// Writing the output failed.
    #[error(transparent)]
    File(#[from] FileError),
}

/// A calibration event and when it happened (stream time).
#[derive(Debug, Clone, PartialEq)]
pub struct TimedEvent {
    /// Stream timestamp (s).
    pub t: f64,
    /// What happened.
    pub event: CalibrationEvent,
}

/// What a replay produced besides the output file.
#[derive(Debug, Clone)]
pub struct ReplaySummary {
    /// Rows replayed.
    pub rows: u64,
    /// Calibration events in order.
    pub events: Vec<TimedEvent>,
    /// The profile in force at the end, if a calibration in the stream produced (part of) it.
    pub calibrated_profile: Option<ProfileFile>,
    /// The output text (CSV with [`OUTPUT_HEADER`]).
    pub csv: String,
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Appends one output row.
pub fn write_row(out: &mut String, t: f64, o: &Output) {
    let _ = writeln!(
        out,
        "{t},{},{},{},{},{},{},{},{},{}",
        o.state.name(),
        o.v,
        o.w,
        o.v_raw,
        o.w_raw,
        opt(o.theta_b.map(deg_from_rad)),
        opt(o.delta),
        o.p,
        o.rule.map_or("", |r| r.id())
    );
}

/// Replays `input` through a controller for `device` starting from `profile` (uncalibrated
/// when `None`) and returns the output text and events without writing anything.
pub fn run(
    device: &Device,
    profile: Option<&ProfileFile>,
    input: &Path,
) -> Result<ReplaySummary, ReplayError> {
    let mut c = Controller::new(device.clone(), profile)?;
    let reader = FrameReader::open(input, device.fsr_count())?;
    let mut csv = String::with_capacity(1 << 16);
    csv.push_str(OUTPUT_HEADER);
    csv.push('\n');
    let mut events = Vec::new();
    let mut rows = 0;
    let mut calibrated = false;
    for frame in reader {
        let f = frame?;
        rows += 1;
        let o = c.step(&f.inputs(), f.t);
        if let Some(e) = &o.event {
            calibrated |= matches!(e, CalibrationEvent::Accepted(_));
            events.push(TimedEvent {
                t: f.t,
                event: e.clone(),
            });
        }
        write_row(&mut csv, f.t, &o);
    }
    Ok(ReplaySummary {
        rows,
        events,
        calibrated_profile: if calibrated { c.profile() } else { None },
        csv,
    })
}

/// [`run`], then writes the output atomically to `output`.
pub fn replay_to_file(
    device: &Device,
    profile: Option<&ProfileFile>,
    input: &Path,
    output: &Path,
) -> Result<ReplaySummary, ReplayError> {
    let summary = run(device, profile, input)?;
    write_atomically(output, summary.csv.as_bytes())?;
    Ok(summary)
}
