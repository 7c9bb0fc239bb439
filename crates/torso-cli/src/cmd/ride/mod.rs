//! `torso ride`: the closed loop. Simulated riders drive the simulated device through the real
//! controller (torso) or the joystick mapping, on the paper's tasks; the metrics come from
//! `torso-eval`, compared per rider with the Wilcoxon signed-rank test. The model and the
//! experiments (sessions in parallel, summaries, comparisons) are in `torso_sim::ride`; this
//! module parses the arguments, shows the progress, writes the recordings, the runs file for
//! `torso eval runs`, the metrics table and the figures, and prints the results.

mod campaign;
mod figures;
mod files;
mod replicates;
mod table;

use crate::inputs::Format;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use torso_core::profile::ProfileFile;
use torso_runtime::{load_config, read_profile_file};
use torso_sim::ride::course::Course;
use torso_sim::ride::experiment::variants::{self, Comparison, Toggle};
use torso_sim::ride::experiment::{self, Progress, Report, course as course_cmp};
use torso_sim::ride::{Interface, Session, SessionSpec, Task, World};

/// Which interfaces to ride.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum InterfaceArg {
    /// The torso control interface.
    Torso,
    /// The joystick baseline.
    Joystick,
    /// Both, with the same riders (paired).
    Both,
}

/// Which tasks.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskArg {
    /// The figure-8: two slow laps, then two fast ones.
    Path,
    /// Carrying objects between two tables.
    Transfer,
    /// Driving at speed and stopping at a line.
    Stop,
    /// All three.
    All,
}

/// What `--compare` varies.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompareArg {
    /// The command smoothing: `none`, `fir`, `ema`.
    Smoothing,
    /// The stop assist (`[mapping.stop_assist]`): `off`, `on`.
    StopAssist,
    /// The One Euro filter on the inputs (`smoothing = "one_euro"`): `off` (the configured
    /// smoothing, `ema` if that is `one_euro`), `on`.
    OneEuro,
    /// Offset tracking (`[fsr.offset_tracking]`): `off`, `on`; also a long session per rider
    /// with FSR creep on, reporting the direction error at its end.
    Drift,
    /// The course's size: figure-8s with half-circles of 1 to 2.5 m, the straights of each
    /// sized so the joystick riders' `CT` is the paper's 115.3 s (path task only).
    Course,
}

impl CompareArg {
    /// The option it turns off and on, if it is one.
    fn toggle(self) -> Option<Toggle> {
        match self {
            CompareArg::StopAssist => Some(Toggle::StopAssist),
            CompareArg::OneEuro => Some(Toggle::OneEuro),
            CompareArg::Drift => Some(Toggle::Drift),
            CompareArg::Smoothing | CompareArg::Course => None,
        }
    }
}

/// Arguments of `torso ride`.
#[derive(Args)]
pub struct RideArgs {
    /// Number of simulated riders (P01, P02, …).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..=1000))]
    riders: u32,
    /// Seed: the same seed gives the same riders and the same bytes out.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Interfaces to ride.
    #[arg(long, value_enum, default_value_t = InterfaceArg::Both)]
    interface: InterfaceArg,
    /// Tasks to ride.
    #[arg(long, value_enum, default_value_t = TaskArg::All)]
    task: TaskArg,
    /// Device configuration (torso.toml); the built-in defaults when omitted.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// A rider profile every torso rider uses instead of calibrating.
    #[arg(long, value_name = "FILE")]
    profile: Option<PathBuf>,
    /// The simulated world (ride.toml, sections vehicle, course, fsr, imu, rider,
    /// joystick_rider, torso_rider, tasks, faults); the documented defaults when omitted.
    #[arg(long, value_name = "FILE")]
    world: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "out/ride")]
    out: PathBuf,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Ride the same riders with each variant of a setting and compare.
    #[arg(long, value_enum)]
    compare: Option<CompareArg>,
    /// Ride with K seeds (from --seed) and report each metric's mean and 95 % interval across
    /// the seeds and each test's share of seeds with p < 0.05 (replicates.json; no session files).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(2..=100),
          conflicts_with = "compare")]
    replicates: Option<u32>,
    /// Write the course's reference path (x,y) to this file and exit.
    #[arg(long, value_name = "FILE.csv")]
    export_course: Option<PathBuf>,
    /// Print the default world (ride.toml) and exit.
    #[arg(long)]
    default_world: bool,
    /// Figure format.
    #[arg(long, value_enum, default_value_t = FigureFormat::Svg)]
    figures: FigureFormat,
    /// How much of each session to write: `full` (every step), `eval` (what `torso eval runs`
    /// needs), `none` (metrics.csv and summary.json only; the same bytes at every level).
    #[arg(long, value_enum, default_value_t = files::Record::Full)]
    record: files::Record,
    /// Run a fault campaign instead of the experiment: torso sessions with faults injected at
    /// random, every control step checked by an oracle apart from the supervisor
    /// (campaign.json; exits with an error on a violation).
    #[arg(long, value_enum,
          conflicts_with_all = ["compare", "replicates", "profile", "riders", "interface", "task",
                                "record"])]
    campaign: Option<CampaignArg>,
    /// Control steps the campaign checks in all.
    #[arg(long, default_value_t = 100_000_000, requires = "campaign",
          value_parser = clap::value_parser!(u64).range(1..))]
    steps: u64,
    /// The campaign's fault classes, comma-separated (all when omitted), of: imu-silent,
    /// imu-frozen, imu-non-finite, imu-bias-jump, imu-implausible, imu-burst, fsr-open,
    /// fsr-shorted, fsr-stuck, fsr-drift, adc-stalled, loop-stall, estop, heartbeat-lost,
    /// rider-falls, rider-lets-go, random-button.
    #[arg(long, value_name = "LIST", requires = "campaign")]
    faults: Option<String>,
    /// Rerun one session of the campaign (its index in campaign.json) and show its faults,
    /// what came of them and any violation.
    #[arg(long, value_name = "N", requires = "campaign")]
    session: Option<usize>,
    /// With --session: write the inputs the controller was given, step by step, as a frames
    /// CSV that `torso replay` runs through the controller again.
    #[arg(long, value_name = "FILE.csv", requires = "session")]
    frames: Option<PathBuf>,
    /// Threads for the campaign (the machine's cores when omitted; the report is the same).
    #[arg(long, requires = "campaign", value_parser = clap::value_parser!(u64).range(1..=256))]
    threads: Option<u64>,
}

/// What `--campaign` runs.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CampaignArg {
    /// Faults from the catalogue, one at a time and in pairs.
    Faults,
}

/// Figure file format.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureFormat {
    /// Scalable vector graphics.
    Svg,
    /// Portable network graphics.
    Png,
    /// No figures.
    None,
}

/// Loads the world file, naming it in errors.
pub(crate) fn load_world(path: Option<&Path>) -> Result<World> {
    let Some(path) = path else {
        return Ok(World::default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the world file", path.display()))?;
    World::from_toml(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: {}",
            path.display(),
            torso_runtime::plain_type_names(&e)
        )
    })
}

/// The sessions to run, in output order.
fn specs(a: &RideArgs, world: &World) -> Vec<SessionSpec> {
    specs_for(a, world, a.seed)
}

/// The same with another seed.
fn specs_for(a: &RideArgs, world: &World, seed: u64) -> Vec<SessionSpec> {
    let interfaces: &[Interface] = match a.interface {
        InterfaceArg::Torso => &[Interface::Torso],
        InterfaceArg::Joystick => &[Interface::Joystick],
        InterfaceArg::Both => &[Interface::Torso, Interface::Joystick],
    };
    let tasks: &[Task] = match a.task {
        TaskArg::Path => &[Task::Path],
        TaskArg::Transfer => &[Task::Transfer],
        TaskArg::Stop => &[Task::Stop],
        TaskArg::All => &[Task::Path, Task::Transfer, Task::Stop],
    };
    experiment::specs(world, seed, a.riders as usize, interfaces, tasks)
}

/// What the main ride does with each session as it finishes.
type EachSession<'a> = dyn Fn(&Session) -> Result<()> + Sync + 'a;

/// A progress bar on stderr per batch of sessions, and (for the main ride) each session
/// handed to `each` as it finishes; the first error `each` returns is kept.
struct Bar<'a> {
    bar: Mutex<ProgressBar>,
    each: Option<&'a EachSession<'a>>,
    error: Mutex<Option<anyhow::Error>>,
}

impl<'a> Bar<'a> {
    fn new(each: Option<&'a EachSession<'a>>) -> Self {
        Bar {
            bar: Mutex::new(ProgressBar::hidden()),
            each,
            error: Mutex::new(None),
        }
    }

    /// The first error of `each`, if any.
    fn check(&self) -> Result<()> {
        match self.error.lock().ok().and_then(|mut e| e.take()) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl Progress for Bar<'_> {
    fn start(&self, label: &str, sessions: usize) {
        let bar = if sessions < 2 {
            ProgressBar::hidden()
        } else {
            let bar =
                ProgressBar::with_draw_target(Some(sessions as u64), ProgressDrawTarget::stderr());
            if let Ok(style) =
                ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} sessions, {eta} left")
            {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(label.to_string());
            bar
        };
        if let Ok(mut b) = self.bar.lock() {
            *b = bar;
        }
    }

    fn session(&self, s: &Session) {
        if let Some(each) = self.each
            && let Err(e) = each(s)
            && let Ok(mut slot) = self.error.lock()
        {
            slot.get_or_insert(e);
        }
        if let Ok(b) = self.bar.lock() {
            b.inc(1);
        }
    }

    fn finish(&self) {
        if let Ok(b) = self.bar.lock() {
            b.finish_and_clear();
        }
    }
}

/// The command line as given, `torso` for the program's path and without `--out DIR` and
/// `--record LEVEL` (where the files go and how many are kept are not part of the result: the
/// same ride into two folders, or at two recording levels, gives the same summary bytes).
fn command_without_out() -> Vec<String> {
    let mut out = vec!["torso".to_string()];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--out" || a == "--record" {
            args.next();
        } else if !a.starts_with("--out=") && !a.starts_with("--record=") {
            out.push(a);
        }
    }
    out
}

/// Where a ride's numbers come from, for `summary.json`: the seed, riders, interfaces and tasks,
/// the files it read (the effective configuration and world are written beside it, `config.toml`
/// and `world.toml`), torso's version and the command line (see [`command_without_out`]).
pub(crate) fn provenance(a: &RideArgs) -> serde_json::Value {
    let source = |p: Option<&Path>| {
        p.map_or(serde_json::Value::Null, |p| {
            serde_json::Value::String(p.display().to_string())
        })
    };
    serde_json::json!({
        "torso_version": env!("CARGO_PKG_VERSION"),
        "command": command_without_out(),
        "seed": a.seed,
        "riders": a.riders,
        "interfaces": format!("{:?}", a.interface).to_lowercase(),
        "tasks": format!("{:?}", a.task).to_lowercase(),
        "config": source(a.config.as_deref()),
        "world": source(a.world.as_deref()),
        "profile": source(a.profile.as_deref()),
        "effective": {"config": "config.toml", "world": "world.toml"},
    })
}

/// Runs `torso ride`.
pub fn run(a: RideArgs) -> Result<()> {
    if a.default_world {
        print!("{}", files::default_world_toml());
        return Ok(());
    }
    let world = load_world(a.world.as_deref())?;
    if let Some(path) = &a.export_course {
        let course = Course::new(&world.course, world.tasks.runout_m);
        files::write_xy(path, &course.reference())?;
        eprintln!(
            "wrote {} (figure-8, {} laps of {:.2} m each)",
            path.display(),
            world.course.laps,
            course.lap_length
        );
        return Ok(());
    }
    let cfg = load_config(a.config.as_deref())?;
    let profile = a.profile.as_deref().map(read_profile_file).transpose()?;
    if let (Some(p), Some(path)) = (&profile, &a.profile) {
        p.validate(&cfg.device)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    if a.campaign.is_some() {
        return campaign::run(&a, &world, &cfg.device);
    }
    if let Some(k) = a.replicates {
        return replicates::run(&a, k, &world, &cfg.device, profile.as_ref());
    }
    let specs = specs(&a, &world);
    match a.compare {
        Some(CompareArg::Course) => {
            return compare_course(&a, &world, &cfg.device, profile.as_ref(), &specs);
        }
        Some(CompareArg::Smoothing) => {
            let bar = Bar::new(None);
            let cmp =
                variants::compare_smoothing(&world, &cfg.device, profile.as_ref(), &specs, &bar)?;
            return report_comparison(&a, &cmp);
        }
        Some(key) => {
            if let Some(toggle) = key.toggle() {
                let bar = Bar::new(None);
                let cmp = variants::compare_option(
                    &world,
                    &cfg.file,
                    profile.as_ref(),
                    &specs,
                    toggle,
                    &bar,
                )?;
                return report_comparison(&a, &cmp);
            }
        }
        None => {}
    }
    // The files the ride writes must not be what it reads (`--config DIR/config.toml --out DIR`).
    let inputs: Vec<(&'static str, &Path)> = [
        ("--config", a.config.as_deref()),
        ("--world", a.world.as_deref()),
        ("--profile", a.profile.as_deref()),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.map(|p| (flag, p)))
    .collect();
    for name in [
        "config.toml",
        "world.toml",
        "summary.json",
        "metrics.csv",
        "runs.csv",
    ] {
        torso_runtime::files::check_not_an_input("--out", &a.out.join(name), &inputs)?;
    }
    files::prepare_out(&a.out)?;
    if a.record == files::Record::None {
        // A runs.csv of an earlier ride into this folder would name deleted track files.
        files::remove_if_present(&a.out.join("runs.csv"))?;
    }
    // What the riders rode with: the device configuration in force (the options beyond the
    // paper among it) and the world, every key filled in.
    files::write_text(
        &a.out.join("config.toml"),
        &torso_runtime::files::config_toml(&cfg),
    )?;
    files::write_text(&a.out.join("world.toml"), &world.to_toml())?;
    if specs.iter().any(|s| s.task == Task::Path) {
        let course = Course::new(&world.course, world.tasks.runout_m);
        files::write_xy(&a.out.join("reference.csv"), &course.reference())?;
    }
    let out = a.out.clone();
    let fig_rider = specs.first().map(|s| s.traits.id.clone());
    let figure_sessions = Mutex::new(Vec::<Session>::new());
    let writer = |s: &Session| -> Result<()> {
        files::write_session(&out, s, &cfg.device, a.record)?;
        if Some(&s.spec.traits.id) == fig_rider.as_ref()
            && let Ok(mut v) = figure_sessions.lock()
        {
            v.push(s.clone());
        }
        Ok(())
    };
    let bar = Bar::new(Some(&writer));
    let metrics = experiment::ride(
        &world,
        &cfg.device,
        profile.as_ref(),
        &specs,
        "riding",
        &bar,
    )?;
    bar.check()?;
    let runs = match a.record {
        files::Record::None => None,
        _ => Some(files::write_runs(&out, &metrics)?),
    };
    files::write_metrics(&out, runs.as_deref(), &metrics)?;
    let summary = Report::build(&metrics).summary();
    let mut json = serde_json::to_value(&summary).context("the summary as JSON")?;
    if let Some(o) = json.as_object_mut() {
        o.insert("provenance".into(), provenance(&a));
    }
    files::write_text(&out.join("summary.json"), &json.to_string())?;
    let mut figs = Vec::new();
    if a.figures != FigureFormat::None {
        let mut sessions = figure_sessions.into_inner().unwrap_or_default();
        // In the order of the specs (sessions finish in any order).
        sessions.sort_by_key(|s| (s.spec.task, s.spec.interface));
        figs = figures::write(&out, &sessions, &cfg.device, &world, extension(a.figures))?;
    }
    match a.format {
        Format::Json => println!("{json}"),
        Format::Table => {
            print!("{}", table::summary(&summary));
            println!(
                "wrote {} ({} sessions{}; {}metrics.csv, summary.json, config.toml, world.toml{})",
                out.display(),
                specs.len(),
                match a.record {
                    files::Record::Full => "",
                    files::Record::Eval => ", their track and odometry",
                    files::Record::None => ", no session files",
                },
                if a.record == files::Record::None {
                    ""
                } else {
                    "runs.csv, "
                },
                if figs.is_empty() {
                    String::new()
                } else {
                    format!(
                        ", {} figure{}",
                        figs.len(),
                        if figs.len() == 1 { "" } else { "s" }
                    )
                }
            );
            println!(
                "report: torso eval study --metrics {} --out {}",
                out.join("metrics.csv").display(),
                out.join("report").display()
            );
        }
    }
    Ok(())
}

fn extension(f: FigureFormat) -> &'static str {
    if f == FigureFormat::Png { "png" } else { "svg" }
}

/// Prints a comparison (table or JSON) and keeps its JSON as `compare-KEY.json` in `--out`.
fn report_comparison(a: &RideArgs, cmp: &Comparison) -> Result<()> {
    let mut lines = String::new();
    // Variants in the order they were ridden.
    let order: &[&str] = if cmp.compare == "smoothing" {
        &["none", "fir", "ema"]
    } else {
        &["off", "on"]
    };
    for name in order {
        let Some(v) = cmp.variants.get(*name) else {
            continue;
        };
        let label = format!("{} {name}", cmp.compare);
        lines.push_str(&format!(
            "{label}: command delay {:.3} s (filter alone {:.3} s), stop delay {}\n{}",
            v.command_delay_s,
            v.smoothing_delay_s,
            v.stop_delay_s
                .map_or("-".to_string(), |s| format!("{s:.3} s")),
            table::summary(&v.summary)
        ));
        if let Some(d) = &v.torso_vs_off {
            lines.push_str(&format!(
                "{label} minus off, torso, paired by rider:\n{}",
                table::paired(d)
            ));
        }
        if let Some(d) = &v.drift {
            let c = &d.drift_session;
            lines.push_str(&format!(
                "{label}: drift session ({} riders, up to {:.0} s, FSR creep on): direction error first lap {}, last lap {}; {}, {}, {}, {} abandoned\n",
                c.riders,
                c.duration_s,
                table::cell(d.direction_error_first.as_ref(), 4),
                table::cell(d.direction_error_end.as_ref(), 4),
                counted(c.offset_adjustments, "offset adjustment"),
                counted(c.neutral_requests, "neutral request"),
                counted(c.safety_stops, "safety stop"),
                c.abandoned_sessions,
            ));
            if let Some(p) = &d.direction_error_end_vs_off {
                lines.push_str(&format!(
                    "{label} minus off: direction error at the end: mean {:+.4}, median {:+.4}, lower for {} of {} riders, p {}\n",
                    p.mean_diff,
                    p.median_diff,
                    p.below_zero,
                    p.n,
                    p.pvalue.map_or("-".to_string(), |p| format!("{p:.4}"))
                ));
            }
        }
    }
    let json = serde_json::to_value(cmp).context("the comparison as JSON")?;
    write_comparison(a, &cmp.compare, &json, &lines)
}

/// Writes `compare-KEY.json` into `--out` and prints the table or the JSON.
fn write_comparison(a: &RideArgs, key: &str, json: &serde_json::Value, lines: &str) -> Result<()> {
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create the output directory", a.out.display()))?;
    let path = a.out.join(format!("compare-{key}.json"));
    let text = serde_json::to_string_pretty(json).context("the comparison as JSON")?;
    torso_runtime::write_atomically(&path, format!("{text}\n").as_bytes())?;
    match a.format {
        Format::Json => println!("{json}"),
        Format::Table => print!("{lines}"),
    }
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// `torso ride --compare course`: the family of figure-8s, a table, the JSON and a figure.
fn compare_course(
    a: &RideArgs,
    world: &World,
    device: &torso_core::config::Device,
    profile: Option<&ProfileFile>,
    specs: &[SessionSpec],
) -> Result<()> {
    if a.task != TaskArg::Path && a.task != TaskArg::All {
        bail!("--compare course rides the path task: leave --task out or give --task path");
    }
    if a.interface != InterfaceArg::Both {
        bail!("--compare course compares the interfaces: leave --interface out or give both");
    }
    let bar = Bar::new(None);
    let cmp = course_cmp::compare_course(
        world,
        device,
        profile,
        specs,
        &course_cmp::RADII_M,
        course_cmp::PAPER_JOYSTICK_CT_S,
        1.0,
        &bar,
    )?;
    let p = &cmp.paper_ratios;
    let mut lines = format!(
        "{:<8}{:>8}{:>9}{:>13}{:>20}{:>20}{:>9}{:>9}{:>9}\n",
        "R (m)",
        "L (m)",
        "curves",
        "joystick CT",
        "torso CT (s)",
        "torso A_e (m)",
        "CT",
        "A_e",
        "A_a"
    );
    let mut rows: Vec<&course_cmp::CourseVariant> = cmp.variants.values().collect();
    rows.sort_by(|x, y| x.radius_m.total_cmp(&y.radius_m));
    for v in rows {
        let stat = |iface: &str, key: &str| {
            table::cell(
                v.interfaces
                    .get(iface)
                    .and_then(|s| s.metrics.get(key))
                    .and_then(|s| s.as_ref()),
                if key == "a_e_m" { 3 } else { 1 },
            )
        };
        let joy_ct = v
            .interfaces
            .get("joystick")
            .and_then(|s| s.metrics.get("ct_s"))
            .and_then(|s| s.as_ref())
            .map_or("-".to_string(), |s| format!("{:.1}", s.mean));
        lines.push_str(&format!(
            "{:<8.2}{:>8.2}{:>8.0}%{:>13}{:>20}{:>20}{:>9.3}{:>9.3}{:>9.3}\n",
            v.radius_m,
            v.length_m,
            100.0 * v.curve_share,
            joy_ct,
            stat("torso", "ct_s"),
            stat("torso", "a_e_m"),
            v.ratios.ct,
            v.ratios.a_e,
            v.ratios.a_a
        ));
    }
    lines.push_str(&format!(
        "paper ratios (torso / joystick): CT {:.3}, A_e {:.3}, A_a {:.3}\n",
        p.ct, p.a_e, p.a_a
    ));
    if a.figures != FigureFormat::None {
        std::fs::create_dir_all(&a.out)
            .with_context(|| format!("{}: cannot create the output directory", a.out.display()))?;
        let path = figures::write_course(&a.out, &cmp, extension(a.figures))?;
        eprintln!("wrote {}", path.display());
    }
    let json = serde_json::to_value(&cmp).context("the comparison as JSON")?;
    write_comparison(a, "course", &json, &lines)
}

/// `1 safety stop`, `3 safety stops`.
fn counted(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}
