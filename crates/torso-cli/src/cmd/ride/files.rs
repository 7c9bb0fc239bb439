//! What `torso ride` writes: per session its recordings (controller, odometry, track, legs and
//! the calibrated profile), the reference path, `runs.csv` in the format of `torso eval runs`,
//! the metrics table `metrics.csv` (from `torso eval runs` plus the task metrics) and
//! `summary.json`. Every file is written whole through a temporary file; nothing is written
//! before the arguments and inputs were checked.

use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use torso_core::config::Device;
use torso_eval::study::MetricRow;
use torso_runtime::{save_profile, write_atomically};
use torso_sim::ride::experiment::SessionMetrics;
use torso_sim::ride::{Session, Task, World};

/// The default world as commented TOML.
pub fn default_world_toml() -> String {
    format!(
        "# torso ride: the simulated world. Every key is optional; these are the defaults.\n\
         # Which values are sourced and which assumed: see the README (torso ride).\n{}",
        World::default_toml()
    )
}

/// Writes text atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomically(path, text.as_bytes())?;
    Ok(())
}

/// Writes `x,y` points.
pub fn write_xy(path: &Path, points: &[(f64, f64)]) -> Result<()> {
    let mut s = String::from("x,y\n");
    for (x, y) in points {
        let _ = writeln!(s, "{x},{y}");
    }
    write_text(path, &s)
}

/// The file that marks a directory as written by `torso ride`.
pub const MARKER: &str = ".torso-ride";

/// Creates the output directory and clears the sessions an earlier ride wrote there. A
/// `sessions` folder that `torso ride` did not write (no marker file) is left alone and is an
/// error: nothing of the user's is ever deleted.
pub fn prepare_out(dir: &Path) -> Result<()> {
    let sessions = dir.join("sessions");
    let marker = dir.join(MARKER);
    if sessions.exists() && !marker.exists() {
        anyhow::bail!(
            "{}: exists and was not written by torso ride; choose another --out",
            sessions.display()
        );
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create the output directory", dir.display()))?;
    if sessions.is_dir() {
        std::fs::remove_dir_all(&sessions)
            .with_context(|| format!("{}: cannot clear", sessions.display()))?;
    }
    write_text(
        &marker,
        "written by torso ride: its sessions/ folder is replaced on every ride\n",
    )
}

/// The directory of one session, relative to the output directory.
pub fn session_dir(rider: &str, interface: &str, task: &str) -> PathBuf {
    PathBuf::from("sessions").join(format!("{rider}-{interface}-{task}"))
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// Removes `path` if it exists (a file `torso ride` wrote into its own folder before).
pub fn remove_if_present(path: &Path) -> Result<()> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("{}: cannot remove", path.display())),
    }
}

/// How much of each session `torso ride` writes (`--record`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Record {
    /// Every session's controller.csv, legs.csv, track and odometry files and profile.
    Full,
    /// What `torso eval runs` needs: runs.csv with the path sessions' track and odometry files.
    Eval,
    /// No session files: metrics.csv (from the sessions in memory) and summary.json.
    None,
}

/// Writes one session's files at `level`.
pub fn write_session(out: &Path, s: &Session, device: &Device, level: Record) -> Result<()> {
    match level {
        Record::None => Ok(()),
        Record::Eval if s.spec.task != Task::Path => Ok(()),
        Record::Eval => write_session_files(out, s, device, false),
        Record::Full => write_session_files(out, s, device, true),
    }
}

/// Writes one session's files: its track and odometry, and with `all` its controller.csv,
/// legs.csv and profile.
fn write_session_files(out: &Path, s: &Session, device: &Device, all: bool) -> Result<()> {
    let rel = session_dir(
        &s.spec.traits.id,
        s.spec.interface.name(),
        s.spec.task.name(),
    );
    let dir = out.join(&rel);
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    if all {
        write_controller_and_legs(&dir, s, device)?;
    }
    write_track_and_odometry(&dir, s)?;
    if all
        && s.spec.interface == torso_sim::ride::Interface::Torso
        && let Some(p) = &s.profile
    {
        save_profile(&dir.join("profile.toml"), p)?;
    }
    Ok(())
}

/// controller.csv (every step) and legs.csv.
fn write_controller_and_legs(dir: &Path, s: &Session, device: &Device) -> Result<()> {
    let n = device.fsr_count();
    let mut c = String::from(
        "t,leg,state,rule,v_cmd,w_cmd,v,w,x,y,heading,theta_b_deg,theta_true_deg,delta,p,tiles",
    );
    let torso = s.spec.interface == torso_sim::ride::Interface::Torso;
    if torso {
        for i in 1..=n {
            let _ = write!(c, ",fsr{i}");
        }
    }
    c.push('\n');
    for (k, r) in s.rows.iter().enumerate() {
        let leg = s.legs.get(r.leg as usize).map_or("", |l| l.label.as_str());
        let _ = write!(
            c,
            "{},{leg},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t,
            r.state.map_or("", |x| x.name()),
            r.rule.unwrap_or(""),
            r.v_cmd,
            r.w_cmd,
            r.v,
            r.w,
            r.x,
            r.y,
            r.heading,
            num(r.theta_b_deg),
            num(r.theta_true_deg),
            num(r.delta),
            r.p,
            u8::from(r.tiles)
        );
        if torso {
            for v in s.fsr_volts.get(k * n..(k + 1) * n).unwrap_or(&[]) {
                let _ = write!(c, ",{v}");
            }
        }
        c.push('\n');
    }
    write_text(&dir.join("controller.csv"), &c)?;

    let mut legs = String::from("label,start,end,finish,stop_error_m,moved_m,still\n");
    for l in &s.legs {
        let _ = writeln!(
            legs,
            "{},{},{},{},{},{},{}",
            l.label,
            l.start,
            l.end,
            l.finish.map_or(String::new(), num),
            l.stop_error.map_or(String::new(), num),
            l.moved_m,
            u8::from(l.still)
        );
    }
    write_text(&dir.join("legs.csv"), &legs)
}

/// The track and odometry files.
fn write_track_and_odometry(dir: &Path, s: &Session) -> Result<()> {
    // Track and odometry: per path set from its start to the finish line (the window of CT,
    // A_e and A_a), for the other tasks the whole session.
    let windows: Vec<(String, f64, f64)> = if s.spec.task == Task::Path {
        s.path_sets()
            .into_iter()
            .map(|(label, a, b)| (format!("{label}-"), a, b))
            .collect()
    } else {
        vec![(String::new(), f64::NEG_INFINITY, f64::INFINITY)]
    };
    for (prefix, a, b) in windows {
        let mut track = String::from("t,x,y\n");
        let mut odom = String::from("t,v,w\n");
        for r in s.rows_between(a, b) {
            let _ = writeln!(track, "{},{},{}", r.t, r.x, r.y);
            let _ = writeln!(odom, "{},{},{}", r.t, r.v, r.w);
        }
        write_text(&dir.join(format!("{prefix}track.csv")), &track)?;
        write_text(&dir.join(format!("{prefix}odometry.csv")), &odom)?;
    }
    Ok(())
}

/// Writes `runs.csv` for the path sessions that finished both sets; returns its path.
pub fn write_runs(out: &Path, sessions: &[SessionMetrics]) -> Result<PathBuf> {
    let mut s =
        String::from("participant,interface,task,reference,track,odometry,start,end,metrics\n");
    for m in sessions.iter().filter(|m| m.task == Task::Path) {
        let rel = session_dir(&m.rider, m.interface.name(), m.task.name());
        let dir = rel.to_string_lossy().replace('\\', "/");
        for (label, _, _) in &m.path_sets {
            let (odometry, metrics) = match label.as_str() {
                "slow" => (
                    format!("{dir}/slow-odometry.csv"),
                    "A_e A_e_max A_a_paper A_a_mean",
                ),
                _ => (String::new(), "CT"),
            };
            let _ = writeln!(
                s,
                "{},{},path,reference.csv,{dir}/{label}-track.csv,{odometry},,,{metrics}",
                m.rider,
                m.interface.name()
            );
        }
    }
    let path = out.join("runs.csv");
    write_text(&path, &s)?;
    Ok(path)
}

/// The path metrics of the sessions in memory, in the rows and order `torso eval runs` gives
/// for `runs.csv` (the same functions on the same numbers: `--record none` writes the same
/// metrics.csv as `full`).
fn path_rows(out: &Path, sessions: &[SessionMetrics]) -> Vec<MetricRow> {
    let mut rows = Vec::new();
    for m in sessions.iter().filter(|m| m.task == Task::Path) {
        for (label, _, _) in &m.path_sets {
            let names: &[&str] = match label.as_str() {
                "slow" => &["A_e", "A_e_max", "A_a_paper", "A_a_mean"],
                _ => &["CT"],
            };
            for name in names {
                if let Some((_, value)) = m.path_values.iter().find(|(n, _)| n == name) {
                    rows.push(MetricRow {
                        participant: m.rider.clone(),
                        interface: m.interface.name().into(),
                        task: "path".into(),
                        metric: (*name).into(),
                        value: *value,
                        file: out.join("metrics.csv"),
                        row: rows.len(),
                        line: rows.len() as u64 + 2,
                    });
                }
            }
        }
    }
    rows
}

/// Evaluates `runs.csv` with `torso eval runs` (or, with `runs` `None`, the sessions in
/// memory), adds the task metrics and writes `metrics.csv`; returns all rows.
pub fn write_metrics(
    out: &Path,
    runs: Option<&Path>,
    sessions: &[SessionMetrics],
) -> Result<Vec<MetricRow>> {
    let has_runs = sessions.iter().any(|m| !m.path_sets.is_empty());
    let mut rows = match runs {
        Some(runs) if has_runs => torso_eval::runs::evaluate(runs)?,
        Some(_) => Vec::new(),
        None => path_rows(out, sessions),
    };
    for m in sessions {
        for (metric, value) in m.task_values() {
            rows.push(MetricRow {
                participant: m.rider.clone(),
                interface: m.interface.name().into(),
                task: m.task.name().into(),
                metric: metric.into(),
                value,
                file: out.join("metrics.csv"),
                row: rows.len(),
                line: rows.len() as u64 + 2,
            });
        }
    }
    let mut s = String::from("participant,interface,task,metric,value\n");
    for r in &rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            r.participant, r.interface, r.task, r.metric, r.value
        );
    }
    write_text(&out.join("metrics.csv"), &s)?;
    Ok(rows)
}
