//! The simulated riders: a two-level human model.
//!
//! - [`Traits`]: one rider, drawn once from the rider's seed (the same person rides both
//!   interfaces, so the comparison is paired as in the paper).
//! - [`Guide`]: the guidance level, the same for both interfaces: pure pursuit along a path with
//!   a look-ahead of `lookahead_s` of travel (at least `lookahead_min_m`), at a speed planned
//!   from the path's curvature (comfortable lateral acceleration), the interface's velocity
//!   space and comfortable braking before a stop.
//! - [`Hand`]: the joystick interface level: visuomotor delay, signal-dependent noise plus a
//!   floor, then the second-order neuromuscular lag, on each stick axis.
//! - [`Trunk`]: the torso interface level: the rider inverts the mapping with the profile they
//!   calibrated (an internal model, off by a per-rider error in δ) to a target pressure centre
//!   and bending angle; the intent is delayed, then followed by the trunk with a first-order lag
//!   and capped rates, plus sway; the bending angle is the Appendix pendulum (upper-body mass on
//!   the compliant bar) held by the rider's postural control, pushed back by the device's
//!   acceleration and shaken by the base's pitch.

use super::course::Path;
use super::params::World;
use super::rng::{Ou, Rng};
use std::collections::VecDeque;
use torso_core::config::Device;
use torso_core::magnitude::magnitude;
use torso_core::profile::Profile;
use torso_core::weights::weights;

/// The interface a session is ridden with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Interface {
    /// The torso control interface, through `Controller::step`.
    Torso,
    /// The joystick baseline, through `Joystick::command`.
    Joystick,
}

impl Interface {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Interface::Torso => "torso",
            Interface::Joystick => "joystick",
        }
    }

    /// The fastest speed (m/s) this interface allows on a path of curvature `kappa`: the
    /// joystick's round gate `(v/v_m)² + (w/w_m)² <= 1`, or the torso mapping's diamond
    /// `v/v_m + |w|/w_m <= 1`.
    pub fn speed_limit(self, device: &Device, kappa: f64) -> f64 {
        let (vm, wm) = (device.v_max, device.w_max);
        match self {
            Interface::Joystick => match device.joystick.gate {
                torso_core::joystick::Gate::Circle => {
                    1.0 / ((1.0 / (vm * vm)) + kappa * kappa / (wm * wm)).sqrt()
                }
                torso_core::joystick::Gate::Square => vm.min(wm / kappa.abs().max(1e-9)),
            },
            Interface::Torso => 1.0 / (1.0 / vm + kappa.abs() / wm),
        }
    }
}

/// One rider's characteristics.
#[derive(Debug, Clone, PartialEq)]
pub struct Traits {
    /// Participant id (`P01`, …).
    pub id: String,
    /// Factor on the rider's time constants and delays.
    pub tau: f64,
    /// Factor on the rider's noise and sway.
    pub noise: f64,
    /// Factor on the rider's preferred speeds.
    pub speed: f64,
    /// The rider's internal-model error in δ (span units).
    pub delta_error: f64,
    /// Factor on the rider's largest bends.
    pub bend: f64,
    /// Forward bend when reaching to a table (°).
    pub reach_bend_deg: f64,
}

impl Traits {
    /// Rider number `index` (0-based) for the run seed `seed`.
    pub fn draw(world: &World, seed: u64, index: usize) -> Traits {
        let id = format!("P{:02}", index + 1);
        let mut r = Rng::new(seed, &["rider", &id]);
        let w = &world.rider;
        Traits {
            tau: r.factor(w.tau_spread),
            noise: r.factor(w.noise_spread),
            speed: r.factor(w.speed_spread),
            delta_error: world.torso_rider.delta_error_sd * r.normal(),
            bend: r.factor(0.1),
            reach_bend_deg: world.tasks.reach_bend_deg * r.factor(0.5),
            id,
        }
    }

    /// A rider with no delay, no noise and no spread (for tests).
    pub fn ideal(id: &str) -> Traits {
        Traits {
            id: id.to_string(),
            tau: 1.0,
            noise: 0.0,
            speed: 1.0,
            delta_error: 0.0,
            bend: 1.0,
            reach_bend_deg: 0.0,
        }
    }
}

/// How far ahead in time a rider reads the plan to make up for their own delay and lag,
/// learned in practice: the visuomotor delay (joystick), or the delay plus the trunk's lag
/// (torso), scaled by the rider's time factor.
pub fn anticipation_s(world: &World, traits: &Traits, interface: Interface) -> f64 {
    let own = match interface {
        Interface::Joystick => world.joystick_rider.delay_s,
        Interface::Torso => world.torso_rider.delay_s + world.torso_rider.trunk_tau_s,
    };
    own * traits.tau
}

/// Within this distance of the point where they mean to stop, riders consider themselves
/// there and ask for nothing more (no creeping the last centimetres).
pub const STOP_TOLERANCE_M: f64 = 0.05;

/// Pure-pursuit guidance along a path, with a planned speed profile.
#[derive(Debug, Clone)]
pub struct Guide {
    /// The path.
    pub path: Path,
    /// Progress along it (m).
    pub s: f64,
    speeds: Vec<f64>,
    stop: f64,
    lookahead_s: f64,
    lookahead_min: f64,
    interface: Interface,
    feedback: f64,
    perception: Ou,
    /// How far ahead in time the rider reads the speed plan, to make up for their own delay
    /// and lag (learned in practice).
    pub anticipation_s: f64,
}

impl Guide {
    /// Plans the speed along `path`: at most `cruise`, the comfortable lateral acceleration
    /// and the interface's limit on each point's curvature, and braking at `brake` to stop at
    /// `stop_at` (m along the path) and at its end.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        path: Path,
        world: &World,
        device: &Device,
        traits: &Traits,
        interface: Interface,
        cruise: f64,
        stop_at: Option<f64>,
    ) -> Guide {
        let a_lat = world.rider.lateral_accel_mps2 * traits.speed;
        let brake = world.rider.brake_mps2;
        let stop = stop_at.unwrap_or(f64::INFINITY).min(path.length());
        let mut speeds: Vec<f64> = path
            .points
            .iter()
            .map(|p| {
                if p.s >= stop {
                    return 0.0;
                }
                let k = p.curvature.abs();
                let lat = if k > 0.0 {
                    (a_lat / k).sqrt()
                } else {
                    f64::INFINITY
                };
                cruise
                    .min(lat)
                    .min(interface.speed_limit(device, p.curvature))
            })
            .collect();
        for i in (0..speeds.len().saturating_sub(1)).rev() {
            let ds = path.points[i + 1].s - path.points[i].s;
            speeds[i] = speeds[i].min((speeds[i + 1].powi(2) + 2.0 * brake * ds).sqrt());
        }
        Guide {
            path,
            s: 0.0,
            speeds,
            stop,
            lookahead_s: world.rider.lookahead_s,
            lookahead_min: world.rider.lookahead_min_m,
            interface,
            feedback: world.rider.velocity_feedback,
            perception: Ou::new(
                world.rider.perception_sd_m * traits.noise,
                world.rider.perception_tau_s,
            ),
            anticipation_s: anticipation_s(world, traits, interface),
        }
    }

    /// The planned speed at progress `s`.
    pub fn planned(&self, s: f64) -> f64 {
        if s >= self.stop - STOP_TOLERANCE_M {
            return 0.0;
        }
        let pts = &self.path.points;
        let i = pts.partition_point(|p| p.s <= s).clamp(1, pts.len() - 1);
        let (a, b) = (&pts[i - 1], &pts[i]);
        let f = if b.s > a.s {
            ((s - a.s) / (b.s - a.s)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.speeds[i - 1] + f * (self.speeds[i] - self.speeds[i - 1])
    }

    /// Updates the progress from the pose and returns the wanted `(v, w)`.
    pub fn update(
        &mut self,
        pose: (f64, f64, f64),
        now: (f64, f64),
        device: &Device,
        dt: f64,
        rng: &mut Rng,
    ) -> (f64, f64) {
        let (x, y, heading) = pose;
        let v_now = now.0;
        // Where the rider believes the device is: off to the side by a slow drift.
        let e = self.perception.step(dt, rng);
        let (x, y) = (x - e * heading.sin(), y + e * heading.cos());
        let s = self.path.project(x, y, self.s, 0.5, 2.0);
        let p = self.path.at(s);
        self.s = if (p.x - x).hypot(p.y - y) > 1.0 {
            // Off the path: look for it further around (a rider who drifted steers back to
            // the nearest part of the path ahead).
            self.path.project(x, y, self.s, 3.0, 10.0)
        } else {
            s
        };
        let v_plan = self
            .planned(self.s)
            .min(self.planned(self.s + v_now.max(0.0) * self.anticipation_s));
        let ld = self.lookahead_min.max(self.lookahead_s * v_now.max(v_plan));
        // Past the end of the path the target runs on along its last heading.
        let end = self.path.length();
        let target = self.path.at(self.s + ld);
        let over = (self.s + ld - end).max(0.0);
        let (tx, ty) = (
            target.x + over * target.heading.cos(),
            target.y + over * target.heading.sin(),
        );
        let (dx, dy) = (tx - x, ty - y);
        let (c, s) = (heading.cos(), heading.sin());
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let d = lx.hypot(ly).max(1e-6);
        let kappa = 2.0 * ly / (d * d);
        if v_plan < 0.02 {
            return (0.0, 0.0);
        }
        let v = v_plan.min(self.interface.speed_limit(device, kappa));
        let w = kappa * v;
        // Correct what is perceived: too fast → ask for less, turning too little → ask more.
        let k = self.feedback;
        let vc = (v + k * (v - now.0)).clamp(0.0, device.v_max);
        let wc = (w + k * (w - now.1)).clamp(-device.w_max, device.w_max);
        (vc, wc)
    }

    /// Whether the progress reached `s`.
    pub fn passed(&self, s: f64) -> bool {
        self.s >= s
    }
}

/// A fixed delay line sampled at the control rate.
#[derive(Debug, Clone)]
struct Delay<T: Copy> {
    buf: VecDeque<T>,
    steps: usize,
}

impl<T: Copy> Delay<T> {
    fn new(delay_s: f64, dt: f64, fill: T) -> Delay<T> {
        let steps = (delay_s / dt).round() as usize;
        Delay {
            buf: std::iter::repeat_n(fill, steps).collect(),
            steps,
        }
    }
    fn push(&mut self, x: T) -> T {
        if self.steps == 0 {
            return x;
        }
        self.buf.push_back(x);
        self.buf.pop_front().unwrap_or(x)
    }
}

/// The joystick rider's hand.
#[derive(Debug, Clone)]
pub struct Hand {
    delay: Delay<(f64, f64)>,
    pos: [f64; 2],
    vel: [f64; 2],
    wn: f64,
    zeta: f64,
    noise_fraction: f64,
    noise_floor: f64,
    drift: [Ou; 2],
    dt: f64,
    /// Factor on the noise (carrying an object with the other hand).
    pub noise_factor: f64,
}

impl Hand {
    /// The hand of `traits` on a loop of period `dt`.
    pub fn new(world: &World, traits: &Traits, dt: f64) -> Hand {
        let j = &world.joystick_rider;
        Hand {
            delay: Delay::new(j.delay_s * traits.tau, dt, (0.0, 0.0)),
            pos: [0.0; 2],
            vel: [0.0; 2],
            wn: j.natural_radps / traits.tau,
            zeta: j.damping,
            noise_fraction: j.noise_fraction * traits.noise,
            noise_floor: j.noise_floor * traits.noise,
            drift: [Ou::new(1.0, j.noise_tau_s), Ou::new(1.0, j.noise_tau_s)],
            dt,
            noise_factor: 1.0,
        }
    }

    /// The stick position `(x, y)` for the wanted `(v, w)`; `hands_off` lets the stick spring
    /// back to the centre.
    pub fn step(
        &mut self,
        want: (f64, f64),
        hands_off: bool,
        device: &Device,
        rng: &mut Rng,
    ) -> (f64, f64) {
        let (v, w) = want;
        let (mut x, mut y) = (w / device.w_max, v / device.v_max);
        let r = x.hypot(y);
        if r > 1.0 {
            x /= r;
            y /= r;
        }
        let (dx, dy) = self.delay.push((x, y));
        let target = if hands_off {
            [0.0, 0.0]
        } else {
            let k = self.noise_factor;
            let ux = self.drift[0].step(self.dt, rng);
            let uy = self.drift[1].step(self.dt, rng);
            let nx = k * (self.noise_fraction * dx.abs()).hypot(self.noise_floor) * ux;
            let ny = k * (self.noise_fraction * dy.abs()).hypot(self.noise_floor) * uy;
            [dx + nx, dy + ny]
        };
        // Second-order lag per axis, integrated in 4 sub-steps (semi-implicit Euler).
        let h = self.dt / 4.0;
        for _ in 0..4 {
            for ((p, v), goal) in self.pos.iter_mut().zip(&mut self.vel).zip(target) {
                let acc = self.wn * self.wn * (goal - *p) - 2.0 * self.zeta * self.wn * *v;
                *v += acc * h;
                *p += *v * h;
            }
        }
        (self.pos[0].clamp(-1.0, 1.0), self.pos[1].clamp(-1.0, 1.0))
    }
}

/// What the torso rider wants the trunk to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// Bending angle (rad).
    pub theta: f64,
    /// Where the trunk presses (span units).
    pub delta: f64,
}

/// The rider's inversion of the torso mapping with the profile they calibrated.
#[derive(Debug, Clone)]
pub struct InternalModel {
    profile: Profile,
    device: Device,
    /// Trunk position the rider uses for each calibrated posture.
    natural: [f64; 5],
    delta_error: f64,
    full_speed_margin: f64,
}

fn bisect(mut lo: f64, mut hi: f64, f: impl Fn(f64) -> f64, goal: f64) -> f64 {
    // f is non-decreasing on [lo, hi]; 32 halvings leave an interval below 1e-9 of it.
    for _ in 0..32 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < goal {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl InternalModel {
    /// The model of a rider who calibrated `profile` with the trunk at `natural`.
    pub fn new(
        device: &Device,
        profile: Profile,
        natural: [f64; 5],
        delta_error: f64,
        margin: f64,
    ) -> Self {
        InternalModel {
            profile,
            device: device.clone(),
            natural,
            delta_error,
            full_speed_margin: margin,
        }
    }

    /// The profile the rider believes in.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// The trunk posture the rider uses to ask for `(v, w)` (forward only: `v < 0` is
    /// treated as 0).
    pub fn invert(&self, v: f64, w: f64) -> Posture {
        let (a, b) = ((v / self.device.v_max).max(0.0), w / self.device.w_max);
        let sum = a + b.abs();
        if sum < 1e-3 {
            return Posture {
                theta: 0.0,
                delta: self.trunk_delta(self.profile.delta_postures[2]),
            };
        }
        let p_want = sum.min(1.0);
        let ww = b / sum;
        let beta = self.profile.beta;
        let dp = self.profile.delta_postures;
        let cop = if ww <= -0.999 {
            dp[0]
        } else if ww >= 0.999 {
            dp[4]
        } else if ww.abs() < 1e-3 {
            0.5 * (beta[1] + beta[2])
        } else if ww < 0.0 {
            bisect(beta[0], beta[1], |d| weights(d, &beta).w_w, ww)
        } else {
            bisect(beta[2], beta[3], |d| weights(d, &beta).w_w, ww)
        };
        let t = &self.device.thresholds;
        let fm = self.profile.posture_max.theta_fm(cop, t.ft, t.fst);
        let theta = if p_want >= 0.999 {
            (fm + self.full_speed_margin).min(t.fst - 3f64.to_radians())
        } else {
            let kappa = self.device.kappa;
            bisect(t.ft, fm, |th| magnitude(th, fm, t, kappa).p, p_want)
        };
        Posture {
            theta,
            delta: self.trunk_delta(cop),
        }
    }

    /// Where the rider puts the trunk to make the pressure centre `cop`: the calibrated
    /// postures' COPs mapped piecewise-linearly onto the trunk positions used for them, plus
    /// the rider's error.
    pub fn trunk_delta(&self, cop: f64) -> f64 {
        let d = &self.profile.delta_postures;
        let n = &self.natural;
        let k = (0..4).find(|&k| cop <= d[k + 1]).unwrap_or(3);
        let f = (cop - d[k]) / (d[k + 1] - d[k]);
        (n[k] + f * (n[k + 1] - n[k]) + self.delta_error).clamp(-1.4, 1.4)
    }
}

/// The torso rider's trunk on the compliant bar.
#[derive(Debug, Clone)]
pub struct Trunk {
    delay: Delay<Posture>,
    tau: f64,
    max_rate: f64,
    max_lateral_rate: f64,
    lag: Posture,
    sway_theta: Ou,
    sway_delta: Ou,
    /// Bending angle (rad).
    pub theta: f64,
    /// Bending rate (rad/s).
    pub theta_rate: f64,
    /// Where the trunk presses (span units).
    pub delta: f64,
    inertia: f64,
    ml: f64,
    k: f64,
    c: f64,
    /// The rider has fallen: postural control is gone.
    pub fallen: bool,
}

impl Trunk {
    /// The trunk of `traits` on a loop of period `dt`, upright.
    pub fn new(world: &World, traits: &Traits, dt: f64) -> Trunk {
        let t = &world.torso_rider;
        let inertia = t.upper_body_kg * t.upper_body_l_m * t.upper_body_l_m;
        let wn = t.trunk_natural_radps / traits.tau;
        let upright = Posture {
            theta: 0.0,
            delta: 0.0,
        };
        Trunk {
            delay: Delay::new(t.delay_s * traits.tau, dt, upright),
            tau: t.trunk_tau_s * traits.tau,
            max_rate: t.max_lean_rate_deg_s.to_radians(),
            max_lateral_rate: t.max_lateral_rate,
            lag: upright,
            sway_theta: Ou::new(t.sway_theta_deg.to_radians() * traits.noise, 1.0),
            sway_delta: Ou::new(t.sway_delta * traits.noise, 1.0),
            theta: 0.0,
            theta_rate: 0.0,
            delta: 0.0,
            inertia,
            ml: t.upper_body_kg * t.upper_body_l_m,
            k: inertia * wn * wn,
            c: 2.0 * t.trunk_damping * wn * inertia,
            fallen: false,
        }
    }

    /// One control period: the intent enters the delay line, the lag follows the delayed
    /// intent, sway is added. Returns the trunk set-point `(theta, delta)` before disturbances.
    pub fn intend(&mut self, want: Posture, dt: f64, rng: &mut Rng) -> Posture {
        let d = self.delay.push(want);
        let a = 1.0 - (-dt / self.tau).exp();
        let step_t =
            (a * (d.theta - self.lag.theta)).clamp(-self.max_rate * dt, self.max_rate * dt);
        let lat = self.max_lateral_rate * dt;
        let step_d = (a * (d.delta - self.lag.delta)).clamp(-lat, lat);
        self.lag.theta += step_t;
        self.lag.delta += step_d;
        Posture {
            theta: self.lag.theta + self.sway_theta.step(dt, rng),
            delta: self.lag.delta + self.sway_delta.step(dt, rng),
        }
    }

    /// Advances the bar dynamics by `h` toward `set` (rad), with the device's acceleration
    /// `accel` (m/s²) and the base's pitch acceleration `pitch_accel` (rad/s²).
    pub fn physics(&mut self, set: f64, accel: f64, pitch_accel: f64, h: f64) {
        let (k, c) = if self.fallen {
            (0.0, self.c * 0.2)
        } else {
            (self.k, self.c)
        };
        let gravity = if self.fallen {
            self.ml * 9.81 * self.theta.sin()
        } else {
            0.0
        };
        let torque = k * (set - self.theta)
            - c * self.theta_rate
            - self.ml * accel * self.theta.cos()
            - self.inertia * pitch_accel
            + gravity;
        self.theta_rate += torque / self.inertia * h;
        self.theta += self.theta_rate * h;
    }
}
