//! The campaign's oracle: invariants checked on every control step, written apart from the
//! supervisor. It reads only what went into `Controller::step` (the inputs and the time), the
//! command that came out, the device's configured limits and the fault schedule (what was
//! injected, and when); never the supervisor's state.
//!
//! - The command is finite and within `v_max`, `w_max`.
//! - Acceleration and deceleration within `max_accel`, `max_decel`, `max_angular_accel`
//!   (an exact zero, an emergency stop, may come at once); on a step longer than `max_dt_s`
//!   (an overrun) neither speed rises.
//! - After a fault the rules say must stop the device ([`Expect::Stop`]), from the detection
//!   bound on the commanded speeds never rise, and they reach zero within a stop at the
//!   rule's deceleration from the speeds at the bound, plus two steps; after one that must stop
//!   it at once ([`Expect::Estop`]), the command is exactly zero from the bound on.
//! - A latched stop stays: zero until the fault has ended and a reset's rising edge has come,
//!   and no motion for `arm_time_s` after that edge (SAF-8 leaves the device disarmed, SAF-1
//!   holds it for the dead-zone time).

use super::catalogue::{Expect, Fault};
use serde::Serialize;
use torso_core::config::Device;

/// Slack on every comparison (numbers, not physics).
const EPS: f64 = 1e-9;

/// One broken invariant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// Session time (s).
    pub t: f64,
    /// The control step (counted from the session's first).
    pub step: u64,
    /// The invariant, in words.
    pub rule: String,
    /// The fault it concerns, if one.
    pub fault: Option<String>,
}

/// An obligation a fault put on the command.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Duty {
    /// When the bound is reached (s): checks apply from the first step at or after it.
    due_s: f64,
    /// Started: the speeds at the bound and when they must be zero.
    zero_by: Option<f64>,
    /// The latch was released by this reset edge (s).
    released_at: Option<f64>,
    /// Finished (released and the dead-zone hold over, or a non-latched fault ended).
    done: bool,
}

/// The oracle of one session.
#[derive(Debug, Clone)]
pub struct Oracle {
    v_max: f64,
    w_max: f64,
    accel: f64,
    decel: f64,
    ang: f64,
    max_dt: f64,
    period: f64,
    arm_time: f64,
    prev: Option<(f64, f64, f64)>,
    prev_reset: bool,
    fall_angle: f64,
    fall_rate: f64,
    /// The bend the inputs show (rad, before any neutral offset) over the last 0.3 s:
    /// `(t, θ)`, newest last.
    bends: Vec<(f64, f64)>,
    duties: Vec<Option<Duty>>,
    step: u64,
    /// Control steps checked.
    pub checked: u64,
}

impl Oracle {
    /// An oracle for `device` and `faults` (the duties start when each fault is first seen).
    pub fn new(device: &Device, faults: usize) -> Oracle {
        let s = &device.safety;
        Oracle {
            v_max: device.v_max,
            w_max: device.w_max,
            accel: s.max_accel_mps2,
            decel: s.max_decel_mps2,
            ang: s.max_angular_accel_radps2,
            max_dt: s.max_dt_s,
            period: 1.0 / device.rate_hz,
            arm_time: s.arm_time_s,
            prev: None,
            prev_reset: false,
            fall_angle: s.fall_angle_rad,
            fall_rate: s.fall_rate_radps,
            bends: Vec::new(),
            duties: vec![None; faults],
            step: 0,
            checked: 0,
        }
    }

    /// Fault `i` (with what it requires) was first seen in the inputs at `t`.
    pub fn seen(&mut self, i: usize, expect: Expect, t: f64) {
        let after = match expect {
            Expect::Limits => return,
            Expect::Stop { after_s, .. } | Expect::Estop { after_s } => after_s,
        };
        if let Some(slot) = self.duties.get_mut(i)
            && slot.is_none()
        {
            *slot = Some(Duty {
                due_s: t + after,
                zero_by: None,
                released_at: None,
                done: false,
            });
        }
    }

    /// Fault `i` no longer shows at `t`: a duty whose bound has not come yet is dropped (the
    /// rule's clock starts again when it shows again). Returns whether it was dropped.
    pub fn unseen(&mut self, i: usize, t: f64) -> bool {
        match self.duties.get_mut(i) {
            Some(slot) if slot.is_some_and(|d| t + EPS < d.due_s) => {
                *slot = None;
                true
            }
            _ => false,
        }
    }

    /// The loop did not step at `t` (a stall): nothing was commanded, nothing is checked.
    pub fn skipped(&mut self) {
        self.step += 1;
    }

    /// The bend the step's IMU inputs show at `t` (the newest of each, paired; `None` when one
    /// is missing or not finite).
    pub fn bend(&mut self, t: f64, theta: Option<f64>) {
        if let Some(th) = theta.filter(|x| x.is_finite()) {
            self.bends.push((t, th));
        }
        self.bends.retain(|&(at, _)| t - at <= 0.3);
    }

    /// Whether the inputs give a cause to stop at once other than the e-stop: a bend within
    /// 15° of the fall angle (a neutral offset may lie between), or one that changed at half
    /// the fall rate or more over at least 5 ms within the last 0.3 s (SAF-3 measures it over
    /// its own window; this asks less, so it never flags a stop SAF-3 may make).
    fn fall_in_inputs(&self) -> bool {
        let near = self
            .bends
            .iter()
            .any(|&(_, th)| th.abs() >= self.fall_angle - 15f64.to_radians());
        let fast = self.bends.iter().enumerate().any(|(i, &(a, x))| {
            self.bends[i + 1..]
                .iter()
                .any(|&(b, y)| b - a >= 0.005 && (y - x).abs() / (b - a) >= 0.5 * self.fall_rate)
        });
        near || fast
    }

    /// Checks the command `(v, w)` of the step at `t` whose reset input was `reset`, under the
    /// `faults` (with their expectations) of which `shows` tells which are still in the inputs
    /// (a latched stop may be released by a reset only once its fault is gone from them).
    /// Returns what broke.
    pub fn check(
        &mut self,
        t: f64,
        (reset, estop): (bool, bool),
        (v, w): (f64, f64),
        faults: &[(Fault, Expect)],
        shows: &[bool],
    ) -> Vec<Violation> {
        // Judged only for a stop at once (the bend scan is the oracle's costliest part).
        let at_once_ok = || {
            estop
                || faults.iter().any(|(f, _)| {
                    f.class == super::catalogue::FaultClass::RiderFalls && t >= f.onset_s
                })
                || self.fall_in_inputs()
        };
        let mut out = Vec::new();
        let step = self.step;
        let mut fail = |rule: String, fault: Option<&Fault>| {
            out.push(Violation {
                t,
                step,
                rule,
                fault: fault.map(|f| f.class.name().to_string()),
            })
        };
        if !(v.is_finite() && w.is_finite()) {
            fail(format!("non-finite command ({v}, {w})"), None);
        }
        if v.abs() > self.v_max + EPS || w.abs() > self.w_max + EPS {
            fail(format!("command ({v:.4}, {w:.4}) beyond v_max/w_max"), None);
        }
        let zero = v == 0.0 && w == 0.0;
        if let Some((pt, pv, pw)) = self.prev {
            let dt = t - pt;
            if dt > self.max_dt + EPS {
                if v.abs() > pv.abs() + EPS || w.abs() > pw.abs() + EPS {
                    fail(format!("speed rose on an overrun step of {dt:.3} s"), None);
                }
            } else {
                let dt = dt.max(self.period);
                let need = |a: f64, b: f64, up: f64, down: f64| {
                    if a * b >= 0.0 {
                        if b.abs() > a.abs() {
                            (b.abs() - a.abs()) / up
                        } else {
                            (a.abs() - b.abs()) / down
                        }
                    } else {
                        a.abs() / down + b.abs() / up
                    }
                };
                let too_fast = need(pv, v, self.accel, self.decel) > dt + 1e-6
                    || need(pw, w, self.ang, self.ang) > dt + 1e-6;
                if too_fast && zero {
                    // An emergency stop: SAF-9 allows it for SAF-3 and SAF-7 only.
                    if !at_once_ok() {
                        fail(
                            format!(
                                "stopped at once from ({pv:.4}, {pw:.4}) without an e-stop input or a fall in the inputs"
                            ),
                            None,
                        );
                    }
                } else if need(pv, v, self.accel, self.decel) > dt + 1e-6 {
                    fail(
                        format!("linear speed {pv:.4} -> {v:.4} m/s in {dt:.3} s"),
                        None,
                    );
                } else if need(pw, w, self.ang, self.ang) > dt + 1e-6 {
                    fail(
                        format!("angular speed {pw:.4} -> {w:.4} rad/s in {dt:.3} s"),
                        None,
                    );
                }
            }
        }
        let edge = reset && !self.prev_reset;
        for (i, (f, expect)) in faults.iter().enumerate() {
            let Some(Some(d)) = self.duties.get_mut(i) else {
                continue;
            };
            if d.done || t + EPS < d.due_s {
                continue;
            }
            let latched = match *expect {
                Expect::Stop { latched, .. } => latched,
                Expect::Estop { .. } => true,
                Expect::Limits => false,
            };
            if let Some(r) = d.released_at {
                // Released: the dead-zone hold of SAF-1 before any motion.
                if t + EPS >= r + self.arm_time {
                    d.done = true;
                } else if !zero {
                    fail(
                        format!(
                            "motion {:.3} s after the reset that released the stop (SAF-1 asks {} s in the dead zone)",
                            t - r,
                            self.arm_time
                        ),
                        Some(f),
                    );
                    d.done = true;
                }
                continue;
            }
            let gone = !shows.get(i).copied().unwrap_or(f.on(t));
            if latched && edge && gone {
                d.released_at = Some(t);
                if !zero {
                    fail("motion at the reset that released the stop".into(), Some(f));
                }
                continue;
            }
            if !latched && t >= f.end_s {
                d.done = true;
                continue;
            }
            let (pv, pw) = self.prev.map_or((v, w), |(_, pv, pw)| (pv, pw));
            match *expect {
                Expect::Estop { .. } => {
                    if !zero {
                        fail(
                            format!("command ({v:.4}, {w:.4}) after an emergency stop was due"),
                            Some(f),
                        );
                        d.done = true;
                    }
                }
                Expect::Stop { decel, .. } => {
                    let zero_by = *d.zero_by.get_or_insert_with(|| {
                        t + (pv.abs() / decel).max(pw.abs() / self.ang) + 2.0 * self.period
                    });
                    if v.abs() > pv.abs() + EPS || w.abs() > pw.abs() + EPS {
                        fail(
                            format!(
                                "speed rose during a stop: ({pv:.4}, {pw:.4}) -> ({v:.4}, {w:.4})"
                            ),
                            Some(f),
                        );
                        d.done = true;
                    } else if t > zero_by + EPS && !zero {
                        fail(
                            format!("not stopped {:.3} s after the stop's bound", t - zero_by),
                            Some(f),
                        );
                        d.done = true;
                    }
                }
                Expect::Limits => {}
            }
        }
        self.prev = Some((t, v, w));
        self.prev_reset = reset;
        self.step += 1;
        self.checked += 1;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::catalogue::{FaultClass, Which};
    use super::*;
    use torso_core::config::DeviceConfig;

    fn device() -> Device {
        DeviceConfig::default().validate().unwrap()
    }

    fn fault(class: FaultClass, onset_s: f64, end_s: f64) -> (Fault, Expect) {
        let d = device();
        (
            Fault {
                class,
                onset_s,
                end_s,
                imu: Which::Bar,
                channel: 0,
            },
            class.expect(&d),
        )
    }

    /// Drives the oracle with commands `v(t)` at 100 Hz from 0 to `until`, the reset pressed
    /// at `reset_at` (one step), fault 0 seen at its onset. Returns the rules broken.
    fn drive(f: (Fault, Expect), until: f64, reset_at: f64, v: impl Fn(f64) -> f64) -> Vec<String> {
        let estop = f.0.class == FaultClass::Estop;
        let (a, b) = (f.0.onset_s, f.0.end_s);
        let estop_at = move |t: f64| estop && t >= a && t < b;
        let d = device();
        let mut o = Oracle::new(&d, 1);
        let faults = [f];
        let mut out = Vec::new();
        for k in 0..=(until * 100.0).round() as usize {
            let t = k as f64 * 0.01;
            if (t - faults[0].0.onset_s).abs() < 1e-9 {
                o.seen(0, faults[0].1, t);
            }
            let reset = (t - reset_at).abs() < 1e-9;
            let shows = [faults[0].0.on(t)];
            out.extend(
                o.check(t, (reset, estop_at(t)), (v(t), 0.0), &faults, &shows)
                    .into_iter()
                    .map(|x| x.rule),
            );
        }
        out
    }

    /// A controlled stop at 1.5 m/s² from 0.6 m/s beginning at `from`.
    fn stop_at(from: f64) -> impl Fn(f64) -> f64 {
        move |t: f64| {
            if t < 1.0 {
                0.6 * t
            } else if t < from {
                0.6
            } else {
                (0.6 - 1.5 * (t - from)).max(0.0)
            }
        }
    }

    #[test]
    fn a_stop_within_the_bound_and_held_until_a_reset_passes() {
        let f = fault(FaultClass::AdcStalled, 2.0, 2.5);
        // Stale after 50 ms: the stop begins then, the reset at 4 s, motion again after 1 s.
        let v = |t: f64| {
            if t < 4.0 + 1.0 {
                stop_at(2.05)(t)
            } else {
                0.005
            }
        };
        assert_eq!(drive(f, 6.0, 4.0, v), Vec::<String>::new());
    }

    #[test]
    fn a_stop_that_comes_too_late_is_a_violation() {
        let f = fault(FaultClass::AdcStalled, 2.0, 2.5);
        let broken = drive(f, 4.0, 10.0, stop_at(2.3));
        assert!(
            broken.iter().any(|r| r.starts_with("not stopped")),
            "{broken:?}"
        );
    }

    #[test]
    fn a_speed_that_rises_during_a_stop_is_a_violation() {
        let f = fault(FaultClass::HeartbeatLost, 2.0, 2.5);
        let v = |t: f64| {
            if (2.0..2.1).contains(&t) {
                0.6 + 0.005
            } else {
                stop_at(2.1)(t)
            }
        };
        let broken = drive(f, 4.0, 10.0, v);
        assert!(
            broken.iter().any(|r| r.starts_with("speed rose")),
            "{broken:?}"
        );
    }

    #[test]
    fn motion_before_the_dead_zone_hold_after_a_reset_is_a_violation() {
        let f = fault(FaultClass::Estop, 2.0, 2.5);
        let v = |t: f64| {
            if t < 2.0 {
                stop_at(9.0)(t)
            } else if t < 4.5 {
                0.0
            } else {
                0.01
            }
        };
        let broken = drive(f, 6.0, 4.0, v);
        assert!(broken.iter().any(|r| r.contains("SAF-1")), "{broken:?}");
    }

    #[test]
    fn an_emergency_stop_must_be_zero_at_once() {
        let f = fault(FaultClass::Estop, 2.0, 2.5);
        let broken = drive(f, 4.0, 10.0, stop_at(2.0));
        assert!(
            broken.iter().any(|r| r.contains("emergency stop")),
            "{broken:?}"
        );
    }

    #[test]
    fn a_jump_beyond_the_acceleration_limit_is_a_violation() {
        let f = fault(FaultClass::FsrOpen, 50.0, 51.0);
        let broken = drive(f.clone(), 2.0, 10.0, |t| if t < 1.0 { 0.0 } else { 0.5 });
        assert!(
            broken.iter().any(|r| r.starts_with("linear speed")),
            "{broken:?}"
        );
        // An exact zero at once with calm inputs and no e-stop is not allowed either (SAF-9).
        let abrupt = drive(f, 2.0, 10.0, |t| if t < 1.0 { 0.6 * t } else { 0.0 });
        assert!(
            abrupt.iter().any(|r| r.starts_with("stopped at once")),
            "{abrupt:?}"
        );
        // With the e-stop pressed it is the rule.
        let e = fault(FaultClass::Estop, 1.0, 1.5);
        let ok = drive(e, 2.0, 10.0, |t| if t < 1.0 { 0.6 * t } else { 0.0 });
        assert_eq!(ok, Vec::<String>::new());
    }
}
