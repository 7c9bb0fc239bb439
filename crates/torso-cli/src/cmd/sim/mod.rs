//! `torso sim`: simulations of the human-robot coupling. `stiffness` runs the paper's
//! stiffness study (SPEC §4) for given stiffnesses or a sweep, with the accurate adaptive
//! integrator by default, or RK4 / explicit Euler at a chosen step to see how the paper's
//! vibration figures arise.

pub(crate) mod figures;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use torso_sim::SimError;
use torso_sim::dopri::Dopri5;
use torso_sim::model::{ControlSign, PAPER_H_MAX_N, Params};
use torso_sim::profile::{ForceProfile, PAPER_LEVELS, PAPER_STAGE_S, parse_levels};
use torso_sim::run::{Integrator, RunOptions};
use torso_sim::stiffness::{AngleUnits, Report, StiffnessResult, Study, parse_sweep};

/// `torso sim` subcommands.
#[derive(Subcommand)]
pub enum SimCmd {
    /// The stiffness study: A_aa, delay, peak lean, final velocity, stability and eigenvalues
    /// per spring stiffness (the paper's Selection of suitable stiffness).
    Stiffness(StiffnessArgs),
}

/// Which integrator.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Adaptive Dormand–Prince 5(4) with error control, sampled on a uniform grid (accurate).
    Dopri,
    /// Fixed-step classical Runge–Kutta 4.
    Rk4,
    /// Fixed-step explicit Euler (what reproduces the paper's figures at --dt 0.009).
    Euler,
}

/// Units of A_aa.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// rad/s².
    Rad,
    /// deg/s² (the paper's numbers are in these).
    Deg,
}

/// Output format.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutFormat {
    /// A human-readable table.
    Table,
    /// One JSON document.
    Json,
    /// CSV, one row per stiffness.
    Csv,
}

/// Arguments of `torso sim stiffness`.
#[derive(Args, Debug)]
pub struct StiffnessArgs {
    /// Spring stiffness k_s in N/m (repeatable). Default: 2000 and 3000 unless --sweep is given.
    #[arg(long = "ks", value_name = "N_PER_M")]
    ks: Vec<f64>,
    /// A sweep of stiffnesses FROM:TO:STEP in N/m (TO included), run on all cores; says the
    /// run count and the expected time on stderr, and Ctrl-C stops it (nothing written).
    #[arg(long, value_name = "FROM:TO:STEP")]
    sweep: Option<String>,
    /// Integrator.
    #[arg(long, value_enum, default_value_t = IntegratorKind::Dopri)]
    integrator: IntegratorKind,
    /// Step of rk4/euler, or the sampling interval of dopri's A_aa grid, seconds.
    #[arg(long, value_name = "S", default_value_t = 0.001)]
    dt: f64,
    /// Relative tolerance of dopri.
    #[arg(long, default_value_t = 1e-8)]
    rtol: f64,
    /// Absolute tolerance of dopri.
    #[arg(long, default_value_t = 1e-10)]
    atol: f64,
    /// Units of A_aa.
    #[arg(long, value_enum, default_value_t = Units::Rad)]
    units: Units,
    /// Force levels as fractions of h_m, comma-separated (default 0,0.2,...,1,...,0.2,0).
    #[arg(long, value_name = "L1,L2,...")]
    levels: Option<String>,
    /// Length of each force stage, seconds.
    #[arg(long, value_name = "S", default_value_t = PAPER_STAGE_S)]
    stage_s: f64,
    /// Maximum human force h_m, N.
    #[arg(long, value_name = "N", default_value_t = PAPER_H_MAX_N)]
    hm_n: f64,
    /// Upper-body (pendulum) mass m, kg.
    #[arg(long, value_name = "KG", default_value_t = Params::default().m_kg)]
    m_kg: f64,
    /// Cart (robot and lower body) mass M, kg.
    #[arg(long, value_name = "KG", default_value_t = Params::default().cart_mass_kg)]
    cart_mass_kg: f64,
    /// Pendulum length l, m.
    #[arg(long, value_name = "M", default_value_t = Params::default().l_m)]
    l_m: f64,
    /// Gravity g, m/s² (the paper uses 10).
    #[arg(long, value_name = "MPS2", default_value_t = Params::default().g_mps2)]
    g: f64,
    /// Damper coefficient k_c, N·s/m.
    #[arg(long, default_value_t = Params::default().k_c)]
    kc: f64,
    /// Cart friction k_d, N·s/m.
    #[arg(long, default_value_t = Params::default().k_d)]
    kd: f64,
    /// High-level gain k2, (m/s)/N.
    #[arg(long, default_value_t = Params::default().k2)]
    k2: f64,
    /// Low-level gain k3, N/(m/s).
    #[arg(long, default_value_t = Params::default().k3)]
    k3: f64,
    /// Use the paper's printed controller sign F_c = +k_s l sin(theta) (unstable: the robot
    /// drives away from the lean) instead of SPEC §4's correction.
    #[arg(long)]
    printed_sign: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutFormat::Table)]
    format: OutFormat,
    /// Write figures (SVG and PNG) into this directory: theta(t) and xdot(t) for the --ks
    /// stiffnesses, and A_aa and delay against k_s for a sweep.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// Runs a `torso sim` subcommand.
pub fn run(cmd: SimCmd) -> Result<()> {
    match cmd {
        SimCmd::Stiffness(a) => stiffness(a),
    }
}

fn study_from(a: &StiffnessArgs) -> Result<Study> {
    let params = Params {
        m_kg: a.m_kg,
        cart_mass_kg: a.cart_mass_kg,
        l_m: a.l_m,
        g_mps2: a.g,
        k_c: a.kc,
        k_d: a.kd,
        k2: a.k2,
        k3: a.k3,
        sign: if a.printed_sign {
            ControlSign::Printed
        } else {
            ControlSign::Corrected
        },
        ..Params::default()
    };
    params.validate()?;
    let levels = match &a.levels {
        Some(t) => parse_levels(t)?,
        None => PAPER_LEVELS.to_vec(),
    };
    let profile = ForceProfile::new(levels, a.stage_s, a.hm_n)?;
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!("`--dt`: expected a step > 0 s, found {}", a.dt);
    }
    let integrator = match a.integrator {
        IntegratorKind::Dopri => {
            let solver = Dopri5 {
                rtol: a.rtol,
                atol: a.atol,
                ..Dopri5::default()
            };
            solver.validate()?;
            Integrator::Dopri {
                solver,
                sample_hz: 1.0 / a.dt,
            }
        }
        IntegratorKind::Rk4 => Integrator::Rk4 { dt: a.dt },
        IntegratorKind::Euler => Integrator::Euler { dt: a.dt },
    };
    Ok(Study {
        params,
        profile,
        integrator,
        units: match a.units {
            Units::Rad => AngleUnits::Rad,
            Units::Deg => AngleUnits::Deg,
        },
        options: RunOptions::default(),
    })
}

fn stiffness(a: StiffnessArgs) -> Result<()> {
    let study = study_from(&a)?;
    let mut ks = a.ks.clone();
    for &k in &ks {
        if !(k.is_finite() && k >= 0.0) {
            bail!("`--ks`: expected a stiffness >= 0 N/m, found {k}");
        }
    }
    let swept = match &a.sweep {
        Some(s) => parse_sweep(s)?,
        None => Vec::new(),
    };
    if ks.is_empty() && swept.is_empty() {
        ks = vec![2000.0, 3000.0];
    }
    let all: Vec<f64> = ks.iter().chain(swept.iter()).copied().collect();
    let results = if a.sweep.is_some() {
        run_sweep(&study, &all)?
    } else {
        let bar = progress(all.len() as u64);
        let r = study.sweep(&all, &|| bar.inc(1))?;
        bar.finish_and_clear();
        r
    };
    let report = Report {
        min_support_stiffness_n_per_m: study.params.min_support_stiffness(),
        results,
    };
    if let Some(dir) = &a.plot {
        write_figures(&study, &ks, &report.results[ks.len()..], dir)?;
    }
    let mut out = std::io::stdout().lock();
    let written = match a.format {
        OutFormat::Json => {
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?).map_err(anyhow::Error::from)
        }
        OutFormat::Csv => write_csv(&mut out, &report.results),
        OutFormat::Table => write_table(&mut out, &study, &report),
    };
    quiet_broken_pipe(written)
}

/// Set by the Ctrl-C handler: the sweep starts no new run.
static STOP: AtomicBool = AtomicBool::new(false);

/// Lets Ctrl-C stop a sweep cleanly: the first press lets the runs in progress finish and
/// starts no new one; a second press exits at once.
fn stop_on_ctrl_c() -> Result<()> {
    ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .context("cannot install the Ctrl-C handler")
}

/// A duration as a person reads it: "35 ms", "4.2 s", "17 min", "2.4 h".
fn human(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 1.0 {
        format!("{:.0} ms", 1000.0 * s)
    } else if s < 90.0 {
        format!("{s:.1} s")
    } else if s < 90.0 * 60.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Runs a `--sweep`: says how many runs on how many threads, times a first few (spread over
/// the sweep, since runs that fall stop early and are cheaper) and says how long all should
/// take, then runs the rest; Ctrl-C stops cleanly (nothing is written, exit status 130).
fn run_sweep(study: &Study, all: &[f64]) -> Result<Vec<StiffnessResult>> {
    stop_on_ctrl_c()?;
    let threads = rayon::current_num_threads();
    let n = all.len();
    eprintln!(
        "sweep: {n} run{} on {threads} thread{}; Ctrl-C stops it",
        if n == 1 { "" } else { "s" },
        if threads == 1 { "" } else { "s" }
    );
    let bar = progress(n as u64);
    let m = n.min(4 * threads);
    let first: Vec<usize> = (0..m).map(|i| i * n / m).collect();
    let rest: Vec<usize> = (0..n).filter(|i| first.binary_search(i).is_err()).collect();
    let pick = |idx: &[usize]| idx.iter().map(|&i| all[i]).collect::<Vec<f64>>();
    let started = Instant::now();
    let timed = interruptible(
        study.sweep_until(&pick(&first), &|| bar.inc(1), &STOP),
        &bar,
        0,
        n,
    )?;
    let mut slots: Vec<Option<StiffnessResult>> = vec![None; n];
    for (&i, r) in first.iter().zip(timed) {
        slots[i] = Some(r);
    }
    if !rest.is_empty() {
        let took = started.elapsed();
        let expected = took.mul_f64(n as f64 / m as f64);
        bar.suspend(|| {
            eprintln!(
                "sweep: {m} runs spread over the sweep took {}; expect about {} for all {n}",
                human(took),
                human(expected)
            )
        });
        let done = interruptible(
            study.sweep_until(&pick(&rest), &|| bar.inc(1), &STOP),
            &bar,
            m,
            n,
        )?;
        for (&i, r) in rest.iter().zip(done) {
            slots[i] = Some(r);
        }
    }
    bar.finish_and_clear();
    // Every slot was filled: the first and the rest cover 0..n.
    Ok(slots.into_iter().flatten().collect())
}

/// An interrupted sweep ends the program here: say so on stderr, write nothing, exit 130
/// (the shell's status for Ctrl-C).
fn interruptible(
    r: std::result::Result<Vec<StiffnessResult>, SimError>,
    bar: &ProgressBar,
    before: usize,
    total: usize,
) -> Result<Vec<StiffnessResult>> {
    match r {
        Err(SimError::Interrupted { done, .. }) => {
            bar.finish_and_clear();
            let done = before + done;
            eprintln!("interrupted (Ctrl-C) after {done} of {total} runs: nothing was written");
            std::process::exit(130);
        }
        other => Ok(other?),
    }
}

/// A closed stdout (e.g. `| head`) is not an error worth reporting.
pub(crate) fn quiet_broken_pipe(r: Result<()>) -> Result<()> {
    match r {
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            Ok(())
        }
        other => other,
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal, and for a single run).
fn progress(n: u64) -> ProgressBar {
    if n < 2 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(n), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} stiffnesses, {eta} left")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix("simulating");
    bar
}

fn write_figures(study: &Study, ks: &[f64], swept: &[StiffnessResult], dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let mut written = Vec::new();
    if !ks.is_empty() {
        let runs_of = |s: &Study| -> Result<Vec<figures::TimeRun>> {
            ks.iter()
                .map(|&k| {
                    s.evaluate_with_trace(k, 0.01)
                        .map(|(r, trace)| figures::TimeRun {
                            k_s: r.k_s,
                            trace,
                            a_aa: r.a_aa,
                        })
                })
                .collect::<std::result::Result<Vec<_>, _>>()
                .map_err(Into::into)
        };
        // The fixed-step integrators are compared with the accurate one in the zoom.
        let reference = match study.integrator {
            Integrator::Dopri { .. } => Vec::new(),
            _ => runs_of(&Study {
                integrator: Integrator::accurate(),
                ..study.clone()
            })?,
        };
        let p = &study.profile;
        let zoom = p.first_step().map(|k| {
            let step_s = p.stage_start_s(k);
            let len = p.stage_s().min(8.0);
            figures::Zoom {
                from_s: step_s - 0.1 * len,
                to_s: step_s + len,
                step_s,
            }
        });
        let fig = figures::TimeFigure {
            runs: runs_of(study)?,
            reference,
            integrator: integrator_label(&study.integrator),
            units: study.units.label(),
            zoom,
        };
        for ext in ["svg", "png"] {
            let p = dir.join(format!("stiffness-time.{ext}"));
            torso_plot::save(&fig, &p)?;
            written.push(p);
        }
    }
    if swept.len() >= 2 {
        let fig = figures::SweepFigure {
            points: swept
                .iter()
                .map(|r| figures::SweepPoint {
                    k_s: r.k_s,
                    a_aa: r.a_aa,
                    delay_s: r.delay_s,
                    status: if !r.stable {
                        figures::RunStatus::Unstable
                    } else if r.diverged_at_s.is_some() || !r.integrator_stable {
                        figures::RunStatus::Diverged
                    } else if r.fell_at_s.is_some() {
                        figures::RunStatus::Fell
                    } else {
                        figures::RunStatus::Ok
                    },
                })
                .collect(),
            units: study.units.label(),
            min_support: study.params.min_support_stiffness(),
            integrator: integrator_label(&study.integrator),
        };
        for ext in ["svg", "png"] {
            let p = dir.join(format!("stiffness-sweep.{ext}"));
            torso_plot::save(&fig, &p)?;
            written.push(p);
        }
    }
    for p in written {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn integrator_label(i: &Integrator) -> String {
    match i {
        Integrator::Dopri { solver, .. } => format!("DOPRI5, rtol {:e}", solver.rtol),
        Integrator::Rk4 { dt } => format!("RK4, dt = {dt} s"),
        Integrator::Euler { dt } => format!("explicit Euler, dt = {dt} s"),
    }
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.prec$}"))
}

fn write_table(out: &mut impl Write, study: &Study, report: &Report) -> Result<()> {
    writeln!(
        out,
        "minimum stiffness to support the upper body (m g / l): {:.1} N/m",
        report.min_support_stiffness_n_per_m
    )?;
    writeln!(
        out,
        "integrator: {}; A_aa in {}; profile {} stages of {} s (h_m = {} N)",
        integrator_label(&study.integrator),
        study.units.label(),
        study.profile.stages(),
        study.profile.stage_s(),
        study.profile.h_max_n()
    )?;
    writeln!(
        out,
        "{:>9} {:>10} {:>8} {:>9} {:>9} {:>10} {:>7}  eigenvalues (1/s)",
        "k_s N/m", "A_aa", "delay s", "peak deg", "v_step", "v_final", "stable"
    )?;
    for r in &report.results {
        let ev: Vec<String> = r
            .eigenvalues
            .iter()
            .map(|[re, im]| {
                if im.abs() < 1e-9 {
                    format!("{re:.4}")
                } else {
                    format!("{re:.4}{im:+.4}i")
                }
            })
            .collect();
        writeln!(
            out,
            "{:>9.1} {:>10} {:>8} {:>9.3} {:>9} {:>10.4} {:>7}  {}",
            r.k_s,
            opt(r.a_aa, 4),
            opt(r.delay_s, 3),
            r.peak_theta_deg,
            opt(r.step_velocity_mps, 4),
            r.final_velocity_mps,
            if r.stable { "yes" } else { "NO" },
            ev.join(", ")
        )?;
        if let Some(t) = r.fell_at_s {
            writeln!(
                out,
                "{:>9}   the upper body fell (|theta| >= 90 deg) at t = {t:.3} s",
                ""
            )?;
        }
        if !r.integrator_stable {
            let limit = r
                .step_limit_s
                .map_or_else(String::new, |l| format!(" of {:.1} ms", 1000.0 * l));
            let what = match r.diverged_at_s {
                Some(t) => format!(
                    "the integrator diverged (|theta| reached 90 deg at t = {t:.3} s): this is not a fall"
                ),
                None => "the integration is not to be trusted".to_string(),
            };
            writeln!(
                out,
                "{:>9}   {what}; dt = {} s is beyond the stability limit{limit} for this stiffness: use a smaller --dt or --integrator dopri",
                "",
                study.integrator.sample_dt()
            )?;
        }
        if let (Some(m), false) = (
            r.oscillatory_mode,
            matches!(study.integrator, Integrator::Dopri { .. }),
        ) {
            writeln!(
                out,
                "{:>9}   oscillatory mode ({:.2} rad/s) decays at {:.3} 1/s exactly, {:.3} 1/s with this step",
                "", m.omega_rad_s, m.exact_per_s, m.integrator_per_s
            )?;
        }
    }
    writeln!(
        out,
        "delay: time after the first force step until the velocity covers 63 % (1 - 1/e) of its change in that stage; v_step: velocity at the end of that stage; v_final: at the end of the run (m/s, negative = towards -x, following the lean)"
    )?;
    Ok(())
}

fn write_csv(out: &mut impl Write, results: &[StiffnessResult]) -> Result<()> {
    let mut w = csv::Writer::from_writer(out);
    let n_ev = results
        .iter()
        .map(|r| r.eigenvalues.len())
        .max()
        .unwrap_or(0);
    let mut header: Vec<String> = [
        "k_s",
        "a_aa",
        "units",
        "delay_s",
        "peak_theta_deg",
        "final_velocity_mps",
        "step_velocity_mps",
        "stable",
        "fell_at_s",
        "diverged_at_s",
        "step_limit_s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for i in 1..=n_ev {
        header.push(format!("eig{i}_re"));
        header.push(format!("eig{i}_im"));
    }
    w.write_record(&header)?;
    let o = |v: Option<f64>| v.map_or_else(String::new, |x| x.to_string());
    for r in results {
        let mut row = vec![
            r.k_s.to_string(),
            o(r.a_aa),
            r.units.to_string(),
            o(r.delay_s),
            r.peak_theta_deg.to_string(),
            r.final_velocity_mps.to_string(),
            o(r.step_velocity_mps),
            r.stable.to_string(),
            o(r.fell_at_s),
            o(r.diverged_at_s),
            o(r.step_limit_s),
        ];
        for [re, im] in &r.eigenvalues {
            row.push(re.to_string());
            row.push(im.to_string());
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
