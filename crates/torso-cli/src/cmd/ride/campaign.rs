//! `torso ride --campaign faults`: torso sessions with faults injected at random, every control
//! step checked by the oracle (`torso_sim::ride::campaign`). Shows a progress bar (steps,
//! faults injected, violations), prints the table per fault class (or the JSON), writes
//! `campaign.json` into `--out`, and exits with an error when the oracle found a violation.

use super::{RideArgs, files, provenance};
use crate::inputs::Format;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use torso_core::config::Device;
use torso_runtime::frames::{Frame, to_csv};
use torso_sim::ride::World;
use torso_sim::ride::campaign::{
    CampaignSpec, FaultClass, draw_session, record_session, run_campaign, run_session,
};

/// The fault classes of `--faults` (comma-separated names; empty: all).
pub(super) fn classes(list: Option<&str>) -> Result<Vec<FaultClass>> {
    let Some(list) = list else {
        return Ok(FaultClass::ALL.to_vec());
    };
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match FaultClass::parse(name) {
            Some(c) if !out.contains(&c) => out.push(c),
            Some(_) => {}
            None => bail!(
                "--faults: `{name}` is not a fault class; expected some of {}",
                FaultClass::ALL.map(FaultClass::name).join(", ")
            ),
        }
    }
    if out.is_empty() {
        bail!("--faults: expected at least one fault class");
    }
    Ok(out)
}

/// Runs the campaign and reports.
pub(super) fn run(a: &RideArgs, world: &World, device: &Device) -> Result<()> {
    let spec = CampaignSpec {
        steps: a.steps,
        seed: a.seed,
        classes: classes(a.faults.as_deref())?,
        ..CampaignSpec::default()
    };
    if let Some(index) = a.session {
        return one_session(a, world, device, &spec, index);
    }
    files::prepare_out(&a.out)?;
    let bar = if a.steps >= 100_000 {
        ProgressBar::with_draw_target(Some(a.steps), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} steps, {msg}, {eta} left")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix("campaign");
    let report = run_campaign(world, device, &spec, a.threads.map(|n| n as usize), &|t| {
        bar.set_position(t.steps.min(spec.steps));
        bar.set_message(format!(
            "{} faults injected, {} violations",
            t.injected, t.violations
        ));
    });
    bar.finish_and_clear();
    let mut json = serde_json::to_value(&report).context("the campaign report as JSON")?;
    if let Some(o) = json.as_object_mut() {
        // The ride's provenance, without what a campaign does not use (riders, interfaces,
        // tasks: it draws its own), with what it does.
        let mut p = provenance(a);
        if let Some(m) = p.as_object_mut() {
            for key in ["riders", "interfaces", "tasks", "profile"] {
                m.remove(key);
            }
            m.insert("steps".into(), a.steps.into());
            m.insert(
                "faults".into(),
                spec.classes
                    .iter()
                    .map(|c| c.name())
                    .collect::<Vec<_>>()
                    .into(),
            );
        }
        o.insert("provenance".into(), p);
    }
    let path = a.out.join("campaign.json");
    files::write_text(&path, &json.to_string())?;
    match a.format {
        Format::Json => println!("{json}"),
        Format::Table => {
            print!("{}", report.table());
            println!("wrote {}", path.display());
        }
    }
    if report.violation_count > 0 {
        bail!(
            "the oracle found {} violations (the first: session {} at t = {:.2} s: {}); see {}",
            report.violation_count,
            report.violations.first().map_or(0, |f| f.session),
            report.violations.first().map_or(0.0, |f| f.violation.t),
            report
                .violations
                .first()
                .map_or("", |f| f.violation.rule.as_str()),
            path.display()
        );
    }
    Ok(())
}

/// `--session N`: reruns one session (the same draw as in the campaign) and shows it.
fn one_session(
    a: &RideArgs,
    world: &World,
    device: &Device,
    spec: &CampaignSpec,
    index: usize,
) -> Result<()> {
    let (session, _) = draw_session(world, device, spec, index);
    let out = match &a.frames {
        None => run_session(world, device, spec, index),
        Some(path) => {
            let (out, steps) = record_session(world, device, spec, index);
            let frames: Vec<Frame> = steps
                .iter()
                .map(|s| Frame {
                    t: s.t,
                    fsr: s
                        .given
                        .volts
                        .as_deref()
                        .and_then(|v| torso_core::Channels::from_slice(v).ok()),
                    bar: s.given.bar,
                    base: s.given.base,
                    button: s.given.button,
                    estop: s.given.estop,
                    reset: s.given.reset,
                    ..Frame::default()
                })
                .collect();
            files::write_text(path, &to_csv(&frames, device.fsr_count()))?;
            eprintln!(
                "wrote {} ({} steps as the controller had them; `torso replay --input {} --output OUT.csv` runs them again{})",
                path.display(),
                frames.len(),
                path.display(),
                if out
                    .faults
                    .iter()
                    .any(|f| f.fault.class == FaultClass::HeartbeatLost)
                {
                    "; the heartbeat's loss is not a frames column and is not in it"
                } else {
                    ""
                }
            );
            out
        }
    };
    let json = serde_json::json!({
        "session": index,
        "seed": spec.seed,
        "rider": session.traits.id,
        "task": session.task.name(),
        "steps": out.steps,
        "faults": out.faults,
        "violations": out.violations.iter().map(|(_, v)| v).collect::<Vec<_>>(),
    });
    match a.format {
        Format::Json => println!("{json}"),
        Format::Table => {
            println!(
                "session {index} (seed {}): rider {}, {} task, {} control steps checked",
                spec.seed,
                session.traits.id,
                session.task.name(),
                out.steps
            );
            for f in &out.faults {
                let ff = &f.fault;
                let end = if ff.end_s.is_finite() {
                    format!("{:.2} s", ff.end_s)
                } else {
                    "the end".into()
                };
                let name = ff.class.name();
                let what = if name.starts_with("imu-") {
                    format!(" ({:?} IMU)", ff.imu).to_lowercase()
                } else if name.starts_with("fsr-") {
                    format!(" (FSR channel {})", ff.channel + 1)
                } else {
                    String::new()
                };
                println!(
                    "  {name}{what} from {:.2} s to {end}: {}{}",
                    ff.onset_s,
                    if !f.injected {
                        "never reached the controller".to_string()
                    } else if let Some(l) = f.latency_s {
                        format!("stopped {l:.3} s after it showed")
                    } else {
                        "no stop".to_string()
                    },
                    f.stop_distance_m
                        .map_or(String::new(), |d| format!(", {d:.3} m to standstill"))
                );
            }
            for (_, v) in &out.violations {
                println!(
                    "  violation at t = {:.2} s (step {}): {}",
                    v.t, v.step, v.rule
                );
            }
            if out.violations.is_empty() {
                println!("  no violation");
            }
        }
    }
    if !out.violations.is_empty() {
        bail!("session {index}: {} violations", out.violations.len());
    }
    Ok(())
}
