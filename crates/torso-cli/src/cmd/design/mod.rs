//! `torso design`: tools for the compliant torso support. `kinematics` tabulates the torso
//! angle against the bending angle for a bar geometry; `support` checks a printed segment
//! against force-gauge measurements.

mod figures;

use crate::cmd::sim::quiet_broken_pipe;
use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};
use torso_sim::kinematics::{KinematicsTable, Mechanism};
use torso_sim::support::{Rider, SupportReport, analyse, read_measurements};

/// `torso design` subcommands.
#[derive(Subcommand)]
pub enum DesignCmd {
    /// Torso angle theta and hip-to-contact distance r3 against the bending angle theta_b
    /// (SPEC §4 kinematics), with the worst deviation from linear.
    Kinematics(KinematicsArgs),
    /// Regression, hysteresis and supported share of the upper-body weight from force-gauge
    /// measurements (CSV: angle_deg,force_n,phase with phase load/unload).
    Support(SupportArgs),
}

/// Output format.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A human-readable table.
    Table,
    /// One JSON document.
    Json,
}

/// The bar geometry.
#[derive(Args, Debug, Clone)]
pub struct GeometryArgs {
    /// Upper support bar length BC = r1, m.
    #[arg(long, value_name = "M")]
    r1: Option<f64>,
    /// Lower support bar length AB = r2, m.
    #[arg(long, value_name = "M")]
    r2: Option<f64>,
    /// Rest angle ABC = alpha, degrees.
    #[arg(long, value_name = "DEG")]
    alpha_deg: Option<f64>,
}

impl GeometryArgs {
    fn mechanism(&self) -> Result<Option<Mechanism>> {
        match (self.r1, self.r2, self.alpha_deg) {
            (Some(r1), Some(r2), Some(a)) => Ok(Some(Mechanism::new(r1, r2, a.to_radians())?)),
            (None, None, None) => Ok(None),
            _ => bail!("give all of --r1, --r2 and --alpha-deg, or none"),
        }
    }
}

/// Arguments of `torso design kinematics`.
#[derive(Args, Debug)]
pub struct KinematicsArgs {
    #[command(flatten)]
    geometry: GeometryArgs,
    /// Largest bending angle, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 25.0)]
    max_deg: f64,
    /// Table step, degrees.
    #[arg(long, value_name = "DEG", default_value_t = 1.0)]
    step_deg: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write theta(theta_b) and r3(theta_b) (SVG and PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// Arguments of `torso design support`.
#[derive(Args, Debug)]
pub struct SupportArgs {
    /// Force-gauge CSV with the columns angle_deg,force_n,phase (load or unload); angles
    /// positive forward, negative backward, and force_n with the sign of the bend.
    #[arg(long, value_name = "FILE.csv")]
    measurements: PathBuf,
    /// The rider's body mass, kg.
    #[arg(long, value_name = "KG")]
    body_mass_kg: f64,
    /// Share of the body mass in the upper body.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.545)]
    upper_body_fraction: f64,
    /// Gravity, m/s².
    #[arg(long, value_name = "MPS2", default_value_t = 9.81)]
    g: f64,
    /// With --r1/--r2/--alpha-deg, the measured bending angle is converted to the torso angle
    /// before m g sin(theta); without, they are taken as equal.
    #[command(flatten)]
    geometry: GeometryArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Write the force–angle figure (SVG and PNG) into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// Runs a `torso design` subcommand.
pub fn run(cmd: DesignCmd) -> Result<()> {
    match cmd {
        DesignCmd::Kinematics(a) => kinematics(a),
        DesignCmd::Support(a) => support(a),
    }
}

fn save_both<F: torso_plot::Figure>(fig: &F, dir: &Path, stem: &str) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    for ext in ["svg", "png"] {
        let p = dir.join(format!("{stem}.{ext}"));
        torso_plot::save(fig, &p)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn kinematics(a: KinematicsArgs) -> Result<()> {
    let Some(m) = a.geometry.mechanism()? else {
        bail!("`torso design kinematics` needs --r1, --r2 and --alpha-deg");
    };
    let table = m.table(a.max_deg, a.step_deg)?;
    if let Some(dir) = &a.plot {
        save_both(
            &figures::KinematicsFigure { table: &table },
            dir,
            "kinematics",
        )?;
    }
    let mut out = std::io::stdout().lock();
    quiet_broken_pipe(match a.format {
        Format::Json => {
            writeln!(out, "{}", serde_json::to_string_pretty(&table)?).map_err(Into::into)
        }
        Format::Table => kinematics_table(&mut out, &table),
    })
}

fn kinematics_table(out: &mut impl Write, t: &KinematicsTable) -> Result<()> {
    writeln!(
        out,
        "{:>11} {:>10} {:>10} {:>14}",
        "theta_b deg", "theta deg", "r3 m", "vs linear deg"
    )?;
    for r in &t.rows {
        writeln!(
            out,
            "{:>11.3} {:>10.4} {:>10.5} {:>14.5}",
            r.theta_b_deg, r.theta_deg, r.r3_m, r.deviation_deg
        )?;
    }
    writeln!(
        out,
        "linear fit theta = {:.5} * theta_b (through the origin); worst deviation {:.4} deg at theta_b = {:.2} deg ({:.2} % of the largest theta); r3 changes by {:.2} mm",
        t.slope,
        t.worst_deviation_deg,
        t.worst_at_theta_b_deg,
        100.0 * t.worst_deviation_relative,
        1000.0 * t.r3_change_m
    )?;
    Ok(())
}

fn support(a: SupportArgs) -> Result<()> {
    let rider = Rider {
        body_mass_kg: a.body_mass_kg,
        upper_body_fraction: a.upper_body_fraction,
        g_mps2: a.g,
    };
    rider.validate()?;
    let mechanism = a.geometry.mechanism()?;
    let ms = read_measurements(&a.measurements)?;
    let report = analyse(&ms, &rider, mechanism.as_ref(), &a.measurements)?;
    for w in &report.warnings {
        eprintln!("warning: {}: {w}", a.measurements.display());
    }
    if let Some(dir) = &a.plot {
        let fig = figures::SupportFigure {
            measurements: &ms,
            report: &report,
        };
        save_both(&fig, dir, "support-force-angle")?;
    }
    let mut out = std::io::stdout().lock();
    quiet_broken_pipe(match a.format {
        Format::Json => {
            writeln!(out, "{}", serde_json::to_string_pretty(&report)?).map_err(Into::into)
        }
        Format::Table => support_table(&mut out, &a.measurements, &report),
    })
}

fn support_table(out: &mut impl Write, path: &Path, r: &SupportReport) -> Result<()> {
    writeln!(
        out,
        "{}: {} readings; upper body {:.2} kg",
        path.display(),
        r.measurements,
        r.upper_body_mass_kg
    )?;
    let g = &r.regression;
    writeln!(
        out,
        "regression: F = {:.4} N/deg * angle {:+.4} N (R² = {:.4})",
        g.slope_n_per_deg, g.intercept_n, g.r_squared
    )?;
    match &r.hysteresis {
        Some(h) => writeln!(
            out,
            "hysteresis over {:.2}..{:.2} deg: area {:.3} N·deg ({:.4} N·rad), mean gap {:.3} N ({:.1} % of the loading force)",
            h.range_deg[0],
            h.range_deg[1],
            h.area_n_deg,
            h.area_n_rad,
            h.mean_gap_n,
            100.0 * h.relative
        )?,
        None => writeln!(
            out,
            "hysteresis: not available (needs load and unload readings over a common angle range)"
        )?,
    }
    writeln!(
        out,
        "supported share of the upper-body weight: {:.1} % (least-squares factor of m g sin(theta))",
        100.0 * r.overall_share
    )?;
    writeln!(
        out,
        "{:>9} {:>10} {:>11} {:>12} {:>8}",
        "angle deg", "torso deg", "fitted N", "required N", "share"
    )?;
    for s in &r.shares {
        writeln!(
            out,
            "{:>9.1} {:>10.3} {:>11.3} {:>12.3} {:>7.1}%",
            s.angle_deg,
            s.torso_angle_deg,
            s.fitted_force_n,
            s.required_force_n,
            100.0 * s.share
        )?;
    }
    Ok(())
}
