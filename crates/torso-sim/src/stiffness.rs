//! The stiffness study of the paper (§ Selection of suitable stiffness): for each spring
//! stiffness, simulate the staged human force and report `A_aa`, peak angle, delay, final
//! velocity, stability and the closed-loop eigenvalues. Sweeps run in parallel.

use crate::SimError;
use crate::error::check;
use crate::fixed::{effective_rate, euler_amplification, rk4_amplification, stability_limit};
use crate::linear::{eigenvalues, is_stable, oscillatory_mode};
use crate::metrics::Metrics;
use crate::model::Params;
use crate::profile::ForceProfile;
use crate::run::{Integrator, RunOptions, Sample, simulate};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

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
    /// `A_aa` in [`StiffnessResult::units`]; `None` if the run stopped early (the upper body
    /// fell, or the integrator diverged) or the step is beyond the integrator's stability
    /// limit.
    pub a_aa: Option<f64>,
    /// `rad/s^2` or `deg/s^2`.
    pub units: &'static str,
    /// Delay after the first force step, s (`None` without a step, if the upper body fell
    /// before the stepped stage ended, or if the step is beyond the stability limit).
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
    /// Time at which `|theta|` reached the fall angle and the run stopped, s: the upper body
    /// fell. `None` when the run stopped because the integrator diverged (see
    /// `diverged_at_s`).
    pub fell_at_s: Option<f64>,
    /// The largest fixed step for which the integrator keeps every decaying mode of the
    /// linearised loop decaying, s (`None` for the adaptive integrator, which controls its
    /// own step, and when no mode sets a limit).
    pub step_limit_s: Option<f64>,
    /// Whether the integrator's step is within `step_limit_s` (always true for `dopri`).
    /// When false the numbers come from a diverging integration, not from the model.
    pub integrator_stable: bool,
    /// Time at which `|theta|` reached the fall angle in a loop that is stable at rest,
    /// integrated with a step beyond `step_limit_s`: the integrator diverged; the model did
    /// not fall.
    pub diverged_at_s: Option<f64>,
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
        let stable = is_stable(&ev);
        let step_limit_s = match self.integrator {
            Integrator::Dopri { .. } => None,
            Integrator::Rk4 { .. } => stability_limit(&ev, rk4_amplification),
            Integrator::Euler { .. } => stability_limit(&ev, euler_amplification),
        };
        let integrator_stable = match (self.integrator, step_limit_s) {
            (Integrator::Rk4 { dt } | Integrator::Euler { dt }, Some(limit)) => dt <= limit,
            _ => true,
        };
        // A loop that is stable at rest, stepped beyond the step limit, that "falls" has been
        // blown up by the integrator.
        let diverged = stable && !integrator_stable;
        let (fell, diverged_at_s) = match outcome.fell_at_s {
            Some(t) if diverged => (None, Some(t)),
            other => (other, None),
        };
        let stopped = outcome.fell_at_s.is_some();
        // Numbers from a diverging integration describe the integrator, not the model.
        if !integrator_stable {
            summary.delay_s = None;
            summary.step_velocity_mps = None;
        }
        Ok((
            StiffnessResult {
                k_s,
                a_aa: if !stopped && integrator_stable {
                    Some(summary.a_aa_rad_s2 * self.units.per_rad())
                } else {
                    None
                },
                units: self.units.label(),
                delay_s: summary.delay_s,
                peak_theta_deg: summary.peak_theta_rad.to_degrees(),
                final_velocity_mps: outcome.end[1],
                step_velocity_mps: summary.step_velocity_mps,
                stable,
                eigenvalues: ev.iter().map(|e| [e.re, e.im]).collect(),
                oscillatory_mode: mode,
                fell_at_s: fell,
                step_limit_s,
                integrator_stable,
                diverged_at_s,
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
        self.sweep_until(stiffnesses, tick, &AtomicBool::new(false))
    }

    /// [`Study::sweep`] that stops early when `stop` is set (e.g. by a Ctrl-C handler): runs
    /// already started finish, no new one starts, and the result is
    /// [`SimError::Interrupted`] with the number of runs that finished.
    pub fn sweep_until(
        &self,
        stiffnesses: &[f64],
        tick: &(dyn Fn() + Sync),
        stop: &AtomicBool,
    ) -> Result<Vec<StiffnessResult>, SimError> {
        let done = AtomicUsize::new(0);
        let results: Vec<Option<Result<StiffnessResult, SimError>>> = stiffnesses
            .par_iter()
            .map(|&k| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let r = self.evaluate(k);
                done.fetch_add(1, Ordering::Relaxed);
                tick();
                Some(r)
            })
            .collect();
        if results.iter().any(Option::is_none) {
            return Err(SimError::Interrupted {
                done: done.load(Ordering::Relaxed),
                total: stiffnesses.len(),
            });
        }
        results.into_iter().flatten().collect()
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
    fn a_set_stop_flag_ends_the_sweep_early_and_says_how_far_it_got() {
        let study = Study {
            profile: ForceProfile::new(vec![0.0, 0.5], 1.0, 33.65).unwrap(),
            integrator: Integrator::Euler { dt: 0.01 },
            ..Study::paper().unwrap()
        };
        let ks: Vec<f64> = (0..200).map(|i| 2000.0 + i as f64).collect();
        let stop = AtomicBool::new(false);
        let ticks = AtomicUsize::new(0);
        // The third finished run pulls the brake, as a Ctrl-C handler would.
        let tick = || {
            if ticks.fetch_add(1, Ordering::SeqCst) + 1 == 3 {
                stop.store(true, Ordering::SeqCst);
            }
        };
        match study.sweep_until(&ks, &tick, &stop) {
            Err(SimError::Interrupted { done, total }) => {
                assert_eq!(total, 200);
                // Runs already started on other threads may finish; no new one starts.
                assert!(
                    (3..3 + rayon::current_num_threads()).contains(&done),
                    "{done}"
                );
                assert_eq!(done, ticks.load(Ordering::SeqCst));
            }
            other => panic!("expected an interruption, got {other:?}"),
        }
        // Without the flag, every run comes back in order.
        let r = study.sweep(&ks[..5], &|| {}).unwrap();
        assert_eq!(
            r.iter().map(|r| r.k_s).collect::<Vec<_>>(),
            ks[..5].to_vec()
        );
    }

    #[test]
    fn a_step_beyond_the_stability_limit_is_divergence_not_a_fall() {
        let euler = |dt: f64| Study {
            integrator: Integrator::Euler { dt },
            ..Study::paper().unwrap()
        };
        // 50 ms is beyond explicit Euler's 27.6 ms limit for the 2000 N/m oscillatory mode.
        let r = euler(0.05).evaluate(2000.0).unwrap();
        let limit = r.step_limit_s.unwrap();
        assert!((limit - 0.0276).abs() < 0.0005, "{limit}");
        assert!(r.stable && !r.integrator_stable);
        assert_eq!(r.fell_at_s, None);
        let t = r.diverged_at_s.unwrap();
        assert!(t > 10.0 && t < 110.0, "{t}");
        assert!(r.a_aa.is_none());
        // 20 ms is beyond the 3000 N/m limit (14.3 ms): even where the run does not blow up
        // to 90 degrees, its numbers are withheld.
        let r = euler(0.02).evaluate(3400.0).unwrap();
        assert!(!r.integrator_stable && r.a_aa.is_none() && r.delay_s.is_none());
        // At the paper's 9 ms it is within the limit and nothing stops.
        let r = euler(0.009).evaluate(2000.0).unwrap();
        assert!(r.integrator_stable && r.diverged_at_s.is_none() && r.fell_at_s.is_none());
        // A real fall (the printed sign's unstable loop) stays a fall, whatever the step.
        let printed = Study {
            params: Params {
                sign: crate::model::ControlSign::Printed,
                ..Params::default()
            },
            ..euler(0.05)
        };
        let r = printed.evaluate(2000.0).unwrap();
        assert!(!r.stable && r.fell_at_s.is_some() && r.diverged_at_s.is_none());
        // The adaptive integrator has no step limit.
        let r = Study::paper().unwrap().evaluate(2000.0).unwrap();
        assert!(r.step_limit_s.is_none() && r.integrator_stable);
    }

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
