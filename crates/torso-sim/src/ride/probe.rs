//! Measurements of the controller alone, with an ideal rider: the command delay, the time from
//! a step of intent at the sensors to 63 % of the resulting command, through `Controller::step`
//! with the device's smoothing and limits; and the stop delay, from the start of a return to
//! upright at full speed until the command sent is zero.

use crate::ride::sensors::quat_rpy;
use torso_core::bend::Quat;
use torso_core::config::Device;
use torso_core::controller::{Controller, Inputs, Output};
use torso_core::profile::ProfileFile;

/// How fast the ideal rider of [`command_delay`] leans (rad/s): 90 °/s.
pub const LEAN_RATE_RADPS: f64 = std::f64::consts::FRAC_PI_2;

/// Runs the ideal rider of `device` (the example profile, pressing the centre sensor, base
/// level) bending to `theta(t)` through `Controller::step` at the loop rate from `t = 0` to
/// `end`, handing each step's output to `each` until it returns `Some`. `None` if the device
/// cannot be set up or `each` never answers.
fn ideal_ride<R>(
    device: &Device,
    end: f64,
    theta: impl Fn(f64) -> f64,
    mut each: impl FnMut(f64, &Output) -> Option<R>,
) -> Option<R> {
    let n = device.fsr_count();
    let profile = ProfileFile::neutral(n);
    let mut c = Controller::new(device.clone(), Some(&profile)).ok()?;
    let dt = 1.0 / device.rate_hz;
    let mid = device
        .locations
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(i, _)| i)?;
    let mut volts = vec![0.0; n];
    volts[mid] = device.divider.volts_from_conductance_us(60.0);
    let mut k = 0u64;
    loop {
        let t = k as f64 * dt;
        if t > end {
            return None;
        }
        let out = c.step(
            &Inputs {
                fsr_volts: Some(&volts),
                bar: Some(quat_rpy(0.0, theta(t), 0.0)),
                base: Some(Quat::IDENTITY),
                ..Inputs::default()
            },
            t,
        );
        if let Some(r) = each(t, &out) {
            return Some(r);
        }
        k += 1;
    }
}

/// How far the ideal rider bends: 2° beyond `θ_FM`, full speed.
fn full_bend(device: &Device) -> f64 {
    device.theta_fm_default + 2f64.to_radians()
}

/// The command delay (s) of `device`: an ideal rider with the example profile, pressing the
/// centre sensor, armed in the dead zone, leans from upright to 2° beyond `θ_FM` at
/// [`LEAN_RATE_RADPS`]; the delay is the time from the start of the lean until `v` first
/// reaches 63 % of its value 3 s later. `None` if the device never drives.
pub fn command_delay(device: &Device) -> Option<Delays> {
    let bend = full_bend(device);
    let step_at = 2.0;
    let mut v = Vec::new();
    // As fast as a rider leans (90 °/s; an instant step would read as a fall, SAF-3).
    let lean = |t: f64| ((t - step_at).max(0.0) * LEAN_RATE_RADPS).min(bend);
    ideal_ride(device, step_at + 3.0, lean, |t, out| {
        v.push((t, out.v, out.v_smooth));
        None::<()>
    });
    let last = *v.last()?;
    if last.1 <= 1e-6 {
        return None;
    }
    let rise = |pick: fn(&(f64, f64, f64)) -> f64, goal: f64| {
        v.iter()
            .find(|s| s.0 >= step_at && pick(s) >= 0.63 * goal)
            .map(|s| s.0 - step_at)
    };
    Some(Delays {
        command_s: rise(|s| s.1, last.1)?,
        smoothed_s: rise(|s| s.2, last.2)?,
    })
}

/// The stop delay (s) of `device`: the ideal rider of [`command_delay`], at full speed 3 s after
/// the lean, returns to upright at [`LEAN_RATE_RADPS`]; the delay is the time from the start of
/// the return until the command sent is exactly zero. `None` if the device never drives or
/// never stops within 5 s.
pub fn stop_delay(device: &Device) -> Option<f64> {
    let bend = full_bend(device);
    let (lean_at, back_at, end) = (2.0, 5.0, 10.0);
    let theta = |t: f64| {
        if t < back_at {
            ((t - lean_at).max(0.0) * LEAN_RATE_RADPS).min(bend)
        } else {
            (bend - (t - back_at) * LEAN_RATE_RADPS).max(0.0)
        }
    };
    let mut moving = false;
    ideal_ride(device, end, theta, |t, out| {
        if t < back_at {
            moving = out.v > 1e-3;
            None
        } else if !moving {
            // Never drove: give up at once.
            Some(None)
        } else if out.v == 0.0 {
            Some(Some(t - back_at))
        } else {
            None
        }
    })
    .flatten()
}

/// The two delays [`command_delay`] measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delays {
    /// To 63 % of the command sent (after the supervisor's acceleration limits).
    pub command_s: f64,
    /// To 63 % of the smoothed command, before the supervisor (the filter's own delay).
    pub smoothed_s: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use torso_core::config::DeviceConfig;
    use torso_core::smoothing::SmoothingMode;

    #[test]
    fn smoothing_adds_delay_and_none_is_limited_by_acceleration() {
        let mut cfg = DeviceConfig::default();
        let ema = command_delay(&cfg.validate().unwrap()).unwrap();
        cfg.mapping.smoothing = SmoothingMode::None;
        let none = command_delay(&cfg.validate().unwrap()).unwrap();
        assert!(ema.smoothed_s > none.smoothed_s + 0.05, "{ema:?} {none:?}");
        assert!(ema.command_s >= ema.smoothed_s - 1e-9, "{ema:?}");
        let none = none.command_s;
        // Without smoothing the 1 m/s² acceleration limit sets it once the lean passes the
        // dead zone (3° at 90 °/s): 0.63 m/s takes 0.63 s more.
        let d = cfg.validate().unwrap();
        let expect = d.thresholds.ft / LEAN_RATE_RADPS + 0.63 * d.v_max / d.safety.max_accel_mps2;
        assert!((none - expect).abs() < 0.03, "{none} vs {expect}");
    }

    #[test]
    fn the_stop_delay_is_set_by_the_smoothing_and_the_decel_limit() {
        let cfg = DeviceConfig::default();
        let ema = stop_delay(&cfg.validate().unwrap()).unwrap();
        let mut none = cfg.clone();
        none.mapping.smoothing = SmoothingMode::None;
        let d = none.validate().unwrap();
        let none = stop_delay(&d).unwrap();
        // Without smoothing: the bend falls through P until the dead zone at 90 °/s, and the
        // command follows within the 2 m/s² deceleration limit (1 m/s in 0.5 s at most).
        let to_dead_zone =
            (d.theta_fm_default + 2f64.to_radians() - d.thresholds.ft) / LEAN_RATE_RADPS;
        assert!(
            none <= to_dead_zone + d.v_max / d.safety.max_decel_mps2 + 0.02,
            "{none}"
        );
        assert!(none >= to_dead_zone - 0.02, "{none}");
        // The paper's EMA only approaches zero (to within 1e-6 after ~1.3 s): a longer stop.
        assert!(ema > none + 0.5, "{ema} vs {none}");
        let mut assisted = cfg.clone();
        assisted.mapping.stop_assist.enabled = true;
        let assisted = stop_delay(&assisted.validate().unwrap()).unwrap();
        assert!(assisted < ema - 0.5, "{assisted} vs {ema}");
    }
}
