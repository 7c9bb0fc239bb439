//! `torso replay`: runs the real controller over a recorded frame stream (CSV) with the
//! stream's own timestamps and writes every step's command and internals as CSV. Deterministic:
//! the same input gives byte-identical output.

use anyhow::{Result, anyhow, bail};
use clap::Args;
use std::path::PathBuf;
use torso_core::controller::CalibrationEvent;
use torso_runtime::replay::{ReplayError, run};
use torso_runtime::{load_config, read_profile_file, save_profile, write_atomically};

/// Arguments of `torso replay`.
#[derive(Args)]
pub struct ReplayArgs {
    /// Device configuration (torso.toml); the built-in defaults when omitted.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Rider profile to start with; without it the device starts uncalibrated (no motion until
    /// a calibration in the stream succeeds).
    #[arg(long, value_name = "FILE")]
    profile: Option<PathBuf>,
    /// Recorded frames (CSV: t, fsr1..fsrN, bar_q*, base_q*, button, estop, reset).
    #[arg(long, value_name = "FRAMES.csv")]
    input: PathBuf,
    /// Where to write the outputs (CSV: t,state,v,w,v_raw,w_raw,theta_b_deg,delta,p,fault).
    #[arg(long, value_name = "OUT.csv")]
    output: PathBuf,
    /// Save the profile a calibration in the stream produced.
    #[arg(long, value_name = "FILE")]
    save_profile: Option<PathBuf>,
}

/// Runs `torso replay`.
pub fn run_replay(a: ReplayArgs) -> Result<()> {
    let cfg = load_config(a.config.as_deref())?;
    let profile = a.profile.as_deref().map(read_profile_file).transpose()?;
    // The controller validates the profile; name the file when it does not fit the device.
    let summary =
        run(&cfg.device, profile.as_ref(), &a.input).map_err(|e| match (e, &a.profile) {
            (ReplayError::Profile(c), Some(path)) => anyhow!("{}: {c}", path.display()),
            (e, _) => e.into(),
        })?;
    for e in &summary.events {
        match &e.event {
            CalibrationEvent::Started(k) => {
                eprintln!("t={}: {} calibration started", e.t, k.name())
            }
            CalibrationEvent::Accepted(k) => {
                eprintln!("t={}: {} calibration accepted", e.t, k.name())
            }
            CalibrationEvent::Rejected(k, why) => {
                eprintln!("t={}: {} calibration rejected: {why}", e.t, k.name())
            }
        }
    }
    // Check everything before writing anything.
    let to_save = match &a.save_profile {
        Some(path) => match &summary.calibrated_profile {
            Some(p) => Some((path, p.clone())),
            None => bail!(
                "--save-profile {}: no calibration in {} produced a complete profile (see the events above); nothing written",
                path.display(),
                a.input.display()
            ),
        },
        None => None,
    };
    write_atomically(&a.output, summary.csv.as_bytes())?;
    eprintln!("replayed {} rows into {}", summary.rows, a.output.display());
    if let Some((path, mut p)) = to_save {
        let now = humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string();
        p.calibration.created = heapless::String::try_from(now.as_str()).ok();
        save_profile(path, &p)?;
        eprintln!("saved profile {}", path.display());
    }
    Ok(())
}
