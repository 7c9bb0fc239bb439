//! `torso ride --campaign faults`: torso sessions with faults injected at random, every control
//! step checked by the oracle (`torso_sim::ride::campaign`). Shows a progress bar (steps,
//! faults injected, violations), prints the table per fault class (or the JSON), writes
//! `campaign.json` into `--out`, and exits with an error when the oracle found a violation.

use super::{RideArgs, files, provenance};
use crate::inputs::Format;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use torso_core::config::Device;
use torso_sim::ride::World;
use torso_sim::ride::campaign::{CampaignSpec, FaultClass, run_campaign};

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
