//! One simulated run of the coupling model under a force profile, with a chosen integrator.
//! Every run reports its states on a uniform sampling grid: the fixed steps for the fixed-step
//! integrators, a 1 kHz grid (by default) of dense output for the adaptive one.

use crate::SimError;
use crate::dopri::{Dopri5, Stats};
use crate::error::check;
use crate::fixed::{euler_step, rk4_step};
use crate::model::{Params, State};
use crate::profile::ForceProfile;
use std::cell::Cell;

/// How to integrate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Adaptive Dormand–Prince 5(4), sampled at `sample_hz` by dense output. Each force
    /// stage is integrated on its own (the force is discontinuous at stage boundaries).
    Dopri {
        /// Tolerances and limits.
        solver: Dopri5,
        /// Sampling rate of the reported grid, Hz.
        sample_hz: f64,
    },
    /// Fixed-step classical RK4 with step `dt` (s); the force is held over each step.
    Rk4 {
        /// Step, seconds.
        dt: f64,
    },
    /// Fixed-step explicit Euler with step `dt` (s): `y_(n+1) = y_n + dt f(t_n, y_n)`, all
    /// four states updated from the same derivative.
    Euler {
        /// Step, seconds.
        dt: f64,
    },
}

impl Integrator {
    /// The default accurate integrator: DOPRI5 with rtol 1e-8, atol 1e-10, sampled at 1 kHz.
    pub fn accurate() -> Self {
        Integrator::Dopri {
            solver: Dopri5::default(),
            sample_hz: 1000.0,
        }
    }

    /// Short name: `dopri`, `rk4` or `euler`.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Dopri { .. } => "dopri",
            Integrator::Rk4 { .. } => "rk4",
            Integrator::Euler { .. } => "euler",
        }
    }

    /// The sampling interval of the reported grid, seconds.
    pub fn sample_dt(&self) -> f64 {
        match self {
            Integrator::Dopri { sample_hz, .. } => 1.0 / sample_hz,
            Integrator::Rk4 { dt } | Integrator::Euler { dt } => *dt,
        }
    }
}

/// Most samples one run may produce (guards against a step of 1e-12 s by mistake).
pub const MAX_SAMPLES: f64 = 1e9;

/// One sample of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, seconds.
    pub t: f64,
    /// State `[x, xdot, theta, thetadot]`.
    pub state: State,
    /// Angular acceleration `thetaddot` of the model at this sample, rad/s².
    pub theta_ddot: f64,
    /// Human force at this sample, N.
    pub h: f64,
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The state at the end: at the profile's end, or at the sample where the rider fell.
    pub end: State,
    /// Time of the end, seconds.
    pub t_end: f64,
    /// `Some(t)` if `|theta|` reached the fall angle at time `t` and the run was stopped.
    pub fell_at_s: Option<f64>,
    /// Integrator work (adaptive integrator only; zero otherwise).
    pub stats: Stats,
}

/// Options of a run beyond model and profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Initial state.
    pub initial: State,
    /// `|theta|` (rad) at which the upper body is taken to have fallen and the run stops;
    /// `f64::INFINITY` to never stop.
    pub fall_angle_rad: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            initial: [0.0; 4],
            fall_angle_rad: std::f64::consts::FRAC_PI_2,
        }
    }
}

/// Simulates `params` under `profile`, calling `on_sample` for every sample of the grid on
/// `[0, duration)`.
pub fn simulate(
    params: &Params,
    profile: &ForceProfile,
    integrator: &Integrator,
    options: &RunOptions,
    mut on_sample: impl FnMut(&Sample),
) -> Result<Outcome, SimError> {
    params.validate()?;
    let total = profile.duration_s();
    let sample_dt = integrator.sample_dt();
    check("dt", sample_dt, "a step > 0 s", |v| v > 0.0)?;
    if total / sample_dt > MAX_SAMPLES {
        return Err(SimError::Param {
            name: "dt".into(),
            value: sample_dt,
            expected: format!("a step giving at most {MAX_SAMPLES:e} samples over {total} s"),
        });
    }
    let fall = options.fall_angle_rad;
    match integrator {
        Integrator::Dopri { solver, .. } => {
            let n = (total / sample_dt).round() as u64;
            let mut grid = (0..n).map(|i| i as f64 * sample_dt).peekable();
            let mut y = options.initial;
            let mut stats = Stats::default();
            // Once the upper body has fallen (seen on the samples), the right-hand side
            // turns non-finite so the integrator stops at its next step.
            let fell: Cell<Option<f64>> = Cell::new(None);
            let fall_state: Cell<State> = Cell::new(y);
            for k in 0..profile.stages() {
                let h = profile.stage_force_n(k);
                let t0 = profile.stage_start_s(k);
                let t1 = profile.stage_start_s(k + 1);
                let res = solver.solve(
                    |_, y| {
                        if fell.get().is_some() {
                            [f64::NAN; 4]
                        } else {
                            params.derivative(h, y)
                        }
                    },
                    t0,
                    y,
                    t1,
                    &mut grid,
                    |t, s| {
                        if fell.get().is_some() {
                            return;
                        }
                        if s[2].abs() >= fall {
                            fell.set(Some(t));
                            fall_state.set(*s);
                            return;
                        }
                        on_sample(&Sample {
                            t,
                            state: *s,
                            theta_ddot: params.derivative(h, s)[3],
                            h,
                        });
                    },
                );
                if fell.get().is_some() {
                    break;
                }
                let (end, work) = res?;
                y = end;
                stats.accepted += work.accepted;
                stats.rejected += work.rejected;
                stats.evaluations += work.evaluations;
                if y[2].abs() >= fall {
                    fell.set(Some(t1));
                    fall_state.set(y);
                    break;
                }
            }
            let fell = fell.get();
            Ok(Outcome {
                end: if fell.is_some() { fall_state.get() } else { y },
                t_end: fell.unwrap_or(total),
                fell_at_s: fell,
                stats,
            })
        }
        Integrator::Rk4 { dt } | Integrator::Euler { dt } => {
            let dt = *dt;
            let n = (total / dt).round() as u64;
            let mut y = options.initial;
            for i in 0..n {
                let t = i as f64 * dt;
                if y[2].abs() >= fall || y.iter().any(|v| !v.is_finite()) {
                    return Ok(Outcome {
                        end: y,
                        t_end: t,
                        fell_at_s: Some(t),
                        stats: Stats::default(),
                    });
                }
                let h = profile.force_at(t);
                let f = |_: f64, s: &State| params.derivative(h, s);
                let dy = f(t, &y);
                on_sample(&Sample {
                    t,
                    state: y,
                    theta_ddot: dy[3],
                    h,
                });
                y = match integrator {
                    Integrator::Euler { .. } => euler_step(&y, &dy, dt),
                    _ => rk4_step(f, t, &y, &dy, dt),
                };
            }
            let t_end = n as f64 * dt;
            let fell_at_s =
                (y[2].abs() >= fall || y.iter().any(|v| !v.is_finite())).then_some(t_end);
            Ok(Outcome {
                end: y,
                t_end,
                fell_at_s,
                stats: Stats::default(),
            })
        }
    }
}
