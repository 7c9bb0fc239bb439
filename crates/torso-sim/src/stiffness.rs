//! The stiffness study of the paper (§ Selection of suitable stiffness): for each spring
//! stiffness, simulate the staged human force and report `A_aa`, peak angle, delay, final
//! velocity, stability and the closed-loop eigenvalues. Sweeps run in parallel.

use crate::SimError;
use crate::error::check;
use crate::fixed::{effective_rate, euler_amplification, rk4_amplification};
use crate::linear::{eigenvalues, is_stable, oscillatory_mode};
use crate::metrics::Metrics;
use crate::model::Params;
use crate::profile::ForceProfile;
use crate::run::{Integrator, RunOptions, Sample, simulate};
use rayon::prelude::*;
use serde::Serialize;

/// Units of the reported angular acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnits {
    /// rad/s² (SI, the default).
    #[default]
    Rad,
    /// deg/s² (what the paper's 4.9644 / 9.3132 are in).
    Deg,
}

impl AngleUnits {
    /// The factor from rad to these units.
    pub fn per_rad(self) -> f64 {
        match self {
            AngleUnits::Rad => 1.0,
            AngleUnits::Deg => 180.0 / std::f64::consts::PI,
        }
    }

    /// The acceleration unit's label, `rad/s^2` or `deg/s^2`.
    pub fn label(self) -> &'static str {
        match self {
            AngleUnits::Rad => "rad/s^2",
            AngleUnits::Deg => "deg/s^2",
        }
    }
}

/// Everything a stiffness study needs except the stiffness.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// Model parameters (`k_s` is replaced per run).
    pub params: Params,
    /// Human force profile.
    pub profile: ForceProfile,
    /// Integrator.
    pub integrator: Integrator,
    /// Units of `A_aa`.
    pub units: AngleUnits,
    /// Initial state and fall angle.
    pub options: RunOptions,
}

/// The decay rate of the least-damped oscillatory mode, exactly and as the integrator's
/// fixed step reproduces it (1/s, negative = decaying).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeDecay {
    /// Frequency of the mode, rad/s.
    pub omega_rad_s: f64,
    /// `Re(lambda)`.
    pub exact_per_s: f64,
    /// `ln|R(lambda dt)| / dt` of the fixed-step method (equal to `exact_per_s` for the
    /// adaptive one).
    pub integrator_per_s: f64,
}

/// The result for one stiffness (the JSON of `torso sim stiffness`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StiffnessResult {
    /// Spring stiffness, N/m.
    pub k_s: f64,
    /// `A_aa` in [`StiffnessResult::units`]; `None` if the upper body fell.
    pub a_aa: Option<f64>,
    /// `rad/s^2` or `deg/s^2`.
    pub units: &'static str,
    /// Delay after the first force step, s (`None` without a step, or if the upper body
    /// fell before the stepped stage ended).
    pub delay_s: Option<f64>,
    /// Peak `|theta|`, degrees.
    pub peak_theta_deg: f64,
    /// Velocity at the end of the run (or at the fall), m/s (negative: the robot follows a
    /// positive lean towards `-x`, see the model's docs).
    pub final_velocity_mps: f64,
    /// Velocity at the end of the first force stage (the delay's final value), m/s.
    pub step_velocity_mps: Option<f64>,
    /// Whether the closed loop linearised at upright rest is stable (a linearly stable
    /// segment can still fail to hold large forces: see `fell_at_s`).
    pub stable: bool,
    /// Eigenvalues `[re, im]` of the linearisation over `[xdot, theta, thetadot]`, 1/s.
    pub eigenvalues: Vec<[f64; 2]>,
    /// The least-damped oscillatory mode's decay, exact and with the integrator.
    pub oscillatory_mode: Option<ModeDecay>,
    /// Time at which `|theta|` reached the fall angle and the run stopped, s.
    pub fell_at_s: Option<f64>,
    /// Integrator name.
    pub integrator: &'static str,
    /// Samples averaged for `A_aa`.
    pub samples: u64,
}

/// A decimated time series for plots: `(t, theta_deg, xdot)`.
pub type Trace = Vec<(f64, f64, f64)>;

impl Study {
    /// The paper's study: default parameters and profile, the accurate integrator, rad units.
    pub fn paper() -> Result<Self, SimError> {
        Ok(Study {
            params: Params::default(),
            profile: ForceProfile::paper(crate::model::PAPER_H_MAX_N)?,
            integrator: Integrator::accurate(),
            units: AngleUnits::Rad,
            options: RunOptions::default(),
        })
    }

    /// Runs one stiffness.
    pub fn evaluate(&self, k_s: f64) -> Result<StiffnessResult, SimError> {
        self.run(k_s, None).map(|(r, _)| r)
    }

    /// Runs one stiffness and keeps a trace sampled every `trace_dt` seconds.
    pub fn evaluate_with_trace(
        &self,
        k_s: f64,
        trace_dt: f64,
    ) -> Result<(StiffnessResult, Trace), SimError> {
        check("trace_dt", trace_dt, "an interval > 0 s", |v| v > 0.0)?;
        self.run(k_s, Some(trace_dt))
    }

    fn run(&self, k_s: f64, trace_dt: Option<f64>) -> Result<(StiffnessResult, Trace), SimError> {
        check("ks", k_s, "a stiffness >= 0 N/m", |v| v >= 0.0)?;
        let params = self.params.with_stiffness(k_s);
        let mut metrics = Metrics::new(&self.profile);
        let mut trace = Trace::new();
        let mut next_trace = 0.0;
        let outcome = simulate(
            &params,
            &self.profile,
            &self.integrator,
            &self.options,
            |s: &Sample| {
                metrics.push(s);
                if let Some(dt) = trace_dt
                    && s.t >= next_trace - 1e-9
                {
                    trace.push((s.t, s.state[2].to_degrees(), s.state[1]));
                    next_trace += dt;
                }
            },
        )?;
        let mut summary = metrics.summary();
        // A fall before the first stepped stage ended leaves no step response to measure.
        if let (Some(t), Some(k)) = (outcome.fell_at_s, self.profile.first_step())
            && t < self.profile.stage_start_s(k + 1)
        {
            summary.delay_s = None;
            summary.step_velocity_mps = None;
        }
        let ev = eigenvalues(&params);
        let mode = oscillatory_mode(&ev).map(|lambda| ModeDecay {
            omega_rad_s: lambda.im,
            exact_per_s: lambda.re,
            integrator_per_s: match self.integrator {
                Integrator::Dopri { .. } => lambda.re,
                Integrator::Rk4 { dt } => effective_rate(lambda, dt, rk4_amplification),
                Integrator::Euler { dt } => effective_rate(lambda, dt, euler_amplification),
            },
        });
        let fell = outcome.fell_at_s;
        Ok((
            StiffnessResult {
                k_s,
                a_aa: if fell.is_none() {
                    Some(summary.a_aa_rad_s2 * self.units.per_rad())
                } else {
                    None
                },
                units: self.units.label(),
                delay_s: summary.delay_s,
                peak_theta_deg: summary.peak_theta_rad.to_degrees(),
                final_velocity_mps: outcome.end[1],
                step_velocity_mps: summary.step_velocity_mps,
                stable: is_stable(&ev),
                eigenvalues: ev.iter().map(|e| [e.re, e.im]).collect(),
                oscillatory_mode: mode,
                fell_at_s: fell,
                integrator: self.integrator.name(),
                samples: summary.samples,
            },
            trace,
        ))
    }

    /// Runs every stiffness in parallel (rayon), in order; `tick` is called once per finished
    /// stiffness (for a progress bar).
    pub fn sweep(
        &self,
        stiffnesses: &[f64],
        tick: &(dyn Fn() + Sync),
    ) -> Result<Vec<StiffnessResult>, SimError> {
        stiffnesses
            .par_iter()
            .map(|&k| {
                let r = self.evaluate(k);
                tick();
                r
            })
            .collect()
    }
}

/// The whole report of `torso sim stiffness`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// `m g / l`, N/m.
    pub min_support_stiffness_n_per_m: f64,
    /// One entry per stiffness.
    pub results: Vec<StiffnessResult>,
}

/// Parses `FROM:TO:STEP` into the stiffnesses `FROM, FROM + STEP, ...` up to `TO` (included
/// when it lies on the grid, within a millionth of a step).
pub fn parse_sweep(text: &str) -> Result<Vec<f64>, SimError> {
    let bad = |message: String| SimError::Argument {
        name: "sweep".into(),
        message,
    };
    let parts: Vec<&str> = text.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        return Err(bad(format!("expected FROM:TO:STEP, found `{text}`")));
    };
    let num = |s: &str, what: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("{what} `{s}` is not a finite number")))
    };
    let (from, to, step) = (num(from, "FROM")?, num(to, "TO")?, num(step, "STEP")?);
    if from < 0.0 {
        return Err(bad(format!("FROM must be >= 0 N/m, found {from}")));
    }
    if step <= 0.0 {
        return Err(bad(format!("STEP must be > 0, found {step}")));
    }
    if to < from {
        return Err(bad(format!("TO ({to}) must not be below FROM ({from})")));
    }
    let n = ((to - from) / step + 1e-6).floor();
    if n > 1e6 {
        return Err(bad(format!("{} points is too many (at most 1e6)", n + 1.0)));
    }
    Ok((0..=n as u64).map(|i| from + i as f64 * step).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_grid_includes_both_ends() {
        let v = parse_sweep("1000:3000:500").unwrap();
        assert_eq!(v, vec![1000.0, 1500.0, 2000.0, 2500.0, 3000.0]);
        assert_eq!(parse_sweep("0.1:0.3:0.1").unwrap().len(), 3);
        assert_eq!(parse_sweep("5:5:1").unwrap(), vec![5.0]);
        for bad in ["1:2", "a:2:1", "2:1:1", "1:2:0", "-1:2:1", "1:2:-1"] {
            assert!(parse_sweep(bad).is_err(), "{bad}");
        }
    }
}
