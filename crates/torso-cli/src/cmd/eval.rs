//! `torso eval`: metrics of recorded study runs and the study report. `path` gives `CT` and
//! the cross error `A_e` of a motion-capture track, `accel` both forms of `A_a` from odometry,
//! `study` a Markdown report with box plots from a long-format metrics table (SPEC §5).

mod figure;

use crate::cmd::stats::TestArgs;
use crate::inputs::Format;
use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};
use torso_eval::path::Window;
use torso_eval::study::{self, MetricRow};

/// `torso eval` subcommands.
#[derive(Subcommand)]
pub enum EvalCmd {
    /// Completion time and cross error of a track (t,x,y) against a reference path (x,y).
    Path(PathArgs),
    /// Average acceleration A_a (paper form and rate-independent mean) from odometry (t,v,w).
    Accel(AccelArgs),
    /// Metrics table (participant,interface,task,metric,value) from a list of recorded runs.
    Runs(RunsArgs),
    /// Study report: Markdown, box plots (SVG) and summary.json from a metrics table.
    Study(StudyArgs),
}

/// Arguments of `torso eval runs`.
#[derive(Args)]
pub struct RunsArgs {
    /// Runs: `participant,interface,task[,reference,track,odometry,start,end,metrics]`.
    #[arg(long, value_name = "RUNS.csv")]
    runs: PathBuf,
    /// Metrics table to write; printed on stdout when omitted.
    #[arg(long, value_name = "METRICS.csv")]
    out: Option<PathBuf>,
}

/// Arguments of `torso eval path`.
#[derive(Args)]
pub struct PathArgs {
    /// Reference path: columns x,y (m), densely sampled.
    #[arg(long, value_name = "REF.csv")]
    reference: PathBuf,
    /// Motion-capture track: columns t,x,y (s, m, m).
    #[arg(long, value_name = "TRACK.csv")]
    track: PathBuf,
    /// Start of the run (s, track clock); the first sample when omitted.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    start: Option<f64>,
    /// End of the run (s, track clock); the last sample when omitted.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    end: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Arguments of `torso eval accel`.
#[derive(Args)]
pub struct AccelArgs {
    /// Odometry: columns t,v,w (s, m/s, rad/s).
    #[arg(long, value_name = "ODOM.csv")]
    odometry: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Arguments of `torso eval study`.
#[derive(Args)]
pub struct StudyArgs {
    /// Long-format metrics: participant,interface,task,metric,value.
    #[arg(long, value_name = "METRICS.csv")]
    metrics: PathBuf,
    /// SUS questionnaires: participant,interface,task,q1..q10 (become metric SUS).
    #[arg(long, value_name = "SUS.csv")]
    sus: Option<PathBuf>,
    /// Experiment-specific questions: `participant,interface[,task],q1..qK`.
    #[arg(long, value_name = "PREF.csv")]
    preference: Option<PathBuf>,
    /// Output directory (created if missing): report.md, summary.json, one figure per task.
    /// Figures an earlier run listed in summary.json and this run does not draw are removed.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Figure format: svg (default) or png.
    #[arg(long, value_name = "EXT", default_value = "svg", value_parser = ["svg", "png"])]
    figures: String,
    #[command(flatten)]
    test: TestArgs,
    /// What to print on stdout: a table of the tests, or summary.json.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Runs a `torso eval` subcommand.
pub fn run(cmd: EvalCmd) -> Result<()> {
    match cmd {
        EvalCmd::Path(a) => run_path(a),
        EvalCmd::Accel(a) => run_accel(a),
        EvalCmd::Runs(a) => run_runs(a),
        EvalCmd::Study(a) => run_study(a),
    }
}

fn run_path(a: PathArgs) -> Result<()> {
    let reference = torso_eval::path::load_reference(&a.reference)?;
    let track = torso_eval::path::load_track(&a.track)?;
    let window = Window {
        start: a.start,
        end: a.end,
    };
    let m = torso_eval::path::evaluate(&reference, &track, window)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.track.display()))?;
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&m)?),
        Format::Table => {
            println!("CT   completion time     {:.3} s", m.completion_time_s);
            println!("A_e  mean cross error    {:.4} m", m.cross_error_mean_m);
            println!("     max cross error     {:.4} m", m.cross_error_max_m);
            println!("     track samples       {}", m.samples);
        }
    }
    Ok(())
}

fn run_accel(a: AccelArgs) -> Result<()> {
    let s = torso_eval::accel::load_odometry(&a.odometry)?;
    let m = torso_eval::accel::evaluate(&s)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.odometry.display()))?;
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&m)?),
        Format::Table => {
            println!(
                "A_a as printed  1/(2T)(Σ|v̇|+Σ|ẇ|)    {:.4}  (grows with the sampling rate)",
                m.a_a_paper
            );
            println!(
                "A_a mean        (mean|v̇|+mean|ẇ|)/2  {:.4}  (m/s² and rad/s², rate-independent)",
                m.a_a_mean
            );
            println!("T               duration             {:.3} s", m.duration_s);
            println!("                samples              {}", m.samples);
        }
    }
    Ok(())
}

fn run_runs(a: RunsArgs) -> Result<()> {
    if let Some(out) = &a.out {
        torso_runtime::check_output(out)?;
    }
    let rows = torso_eval::runs::evaluate(&a.runs)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["participant", "interface", "task", "metric", "value"])?;
    for r in &rows {
        w.write_record([
            r.participant.as_str(),
            r.interface.as_str(),
            r.task.as_str(),
            r.metric.as_str(),
            &format!("{}", r.value),
        ])?;
    }
    let bytes = w.into_inner().context("writing CSV")?;
    match &a.out {
        Some(out) => {
            write_atomic(out, &bytes)?;
            eprintln!("wrote {} ({} values)", out.display(), rows.len());
        }
        None => std::io::stdout().write_all(&bytes)?,
    }
    Ok(())
}

/// A file name for `task`: letters, digits, `-` and `_` kept, others become `_`.
fn slug(task: &str) -> String {
    let s: String = task
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "task".into() } else { s }
}

/// Writes `bytes` to `path` through a temporary file in the same directory (a missing folder
/// is named in words).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(torso_runtime::write_atomically(path, bytes)?)
}

fn run_study(a: StudyArgs) -> Result<()> {
    // Read and check everything before writing anything.
    let mut rows: Vec<MetricRow> = study::load_metrics(&a.metrics)?;
    if let Some(sus) = &a.sus {
        let scores = torso_eval::sus::load(sus)?;
        rows.extend(study::sus_rows(sus, &scores)?);
    }
    let preference = a
        .preference
        .as_deref()
        .map(torso_eval::preference::load)
        .transpose()?;
    let opts = a.test.options();
    let s = study::build(&rows, opts)?;

    let mut tasks: Vec<String> = Vec::new();
    for c in &s.comparisons {
        if !tasks.contains(&c.task) {
            tasks.push(c.task.clone());
        }
    }
    let mut figures = Vec::new();
    let mut used_names: Vec<String> = Vec::new();
    for task in &tasks {
        let mut name = format!("{}.{}", slug(task), a.figures);
        while used_names.contains(&name) {
            name = format!("_{name}");
        }
        used_names.push(name.clone());
        figures.push((task.clone(), name));
    }
    let figs: Vec<figure::StudyFigure> = tasks
        .iter()
        .map(|t| figure::StudyFigure::new(t, &s))
        .collect();
    let pref_figure = preference.as_ref().map(|_| {
        let mut name = format!("preference.{}", a.figures);
        while used_names.contains(&name) {
            name = format!("_{name}");
        }
        name
    });
    let written: Vec<&str> = figures
        .iter()
        .map(|(_, n)| n.as_str())
        .chain(pref_figure.as_deref())
        .collect();
    let summary = serde_json::json!({
        "figures": written,
        "settings": a.test.describe(),
        "comparisons": s.comparisons.iter().map(|c| serde_json::json!({
            "task": c.task,
            "metric": c.metric,
            "participants": c.participants,
            "x": c.groups[0],
            "y": c.groups[1],
            "test": c.test.as_ref().map(crate::cmd::stats::result_json),
            "note": c.note,
        })).collect::<Vec<_>>(),
        "preference": preference,
    });
    let report = torso_eval::report::markdown(
        &s,
        preference.as_deref(),
        &figures,
        pref_figure.as_deref(),
        &a.test.describe(),
    );

    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create", a.out.display()))?;
    // The figures an earlier run wrote here, to remove those this run does not write again.
    let earlier = earlier_figures(&a.out.join("summary.json"));
    for (fig, (_, name)) in figs.iter().zip(&figures) {
        torso_plot::save(fig, &a.out.join(name))?;
    }
    if let (Some(p), Some(name)) = (&preference, &pref_figure) {
        torso_plot::save(&figure::PreferenceFigure::new(p), &a.out.join(name))?;
    }
    write_atomic(
        &a.out.join("summary.json"),
        format!("{}\n", serde_json::to_string_pretty(&summary)?).as_bytes(),
    )?;
    write_atomic(&a.out.join("report.md"), report.as_bytes())?;
    let mut removed = Vec::new();
    for name in earlier.iter().filter(|n| !written.contains(&n.as_str())) {
        let p = a.out.join(name);
        if p.is_file() {
            std::fs::remove_file(&p)
                .with_context(|| format!("{}: cannot remove the stale figure", p.display()))?;
            removed.push(name.as_str());
        }
    }
    match a.format {
        Format::Json => println!("{}", serde_json::to_string(&summary)?),
        Format::Table => {
            for c in &s.comparisons {
                let (x, y) = (&c.groups[0], &c.groups[1]);
                let test = match &c.test {
                    Some(t) => format!(
                        "W = {}, p = {} {} ({})",
                        t.statistic,
                        torso_eval::report::fmt_p(t.pvalue),
                        torso_eval::stats::stars(t.pvalue),
                        t.used.distribution()
                    ),
                    None => c.note.clone().unwrap_or_default(),
                };
                println!(
                    "{:<10} {:<10} {} {:.4} vs {} {:.4}: {test}",
                    c.task, c.metric, x.interface, x.mean, y.interface, y.mean
                );
            }
        }
    }
    eprintln!(
        "wrote {} (report.md, summary.json, {})",
        a.out.display(),
        written.join(", ")
    );
    if !removed.is_empty() {
        eprintln!(
            "removed figures of an earlier run that this one does not draw: {}",
            removed.join(", ")
        );
    }
    Ok(())
}

/// The figure files listed under `figures` in an earlier `summary.json`: only plain `.svg` and
/// `.png` file names (no folders), so nothing else in the directory is ever touched. An absent
/// or unreadable summary lists none.
fn earlier_figures(summary: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(summary) else {
        return Vec::new();
    };
    let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Vec::new();
    };
    json["figures"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(serde_json::Value::as_str)
        .filter(|name| {
            let p = Path::new(name);
            p.file_name().and_then(|n| n.to_str()) == Some(*name)
                && !name.starts_with('.')
                && matches!(p.extension().and_then(|e| e.to_str()), Some("svg" | "png"))
        })
        .map(str::to_string)
        .collect()
}
