//! The unsmoothed mapping from sensor space to robot motion space (SPEC §1 steps 3 and 5–8):
//! `(θ_b, λ) → δ → (P, θ_FM) → (W_v, W_w) → (v, w)`.

use crate::config::Device;
use crate::cop::{Contact, centre_of_pressure};
use crate::magnitude::magnitude;
use crate::profile::Profile;
use crate::weights::{Posture, weights};

/// Everything one mapping step computes, for the command and for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapOutput {
    /// Centre of pressure, `None` without contact.
    pub delta: Option<f64>,
    /// Velocity magnitude `P` in `[0, 1]`.
    pub p: f64,
    /// The forward maximum `θ_FM` in force (radians).
    pub theta_fm: f64,
    /// The linear weight in force: `W_v(δ)` forward, `W_v^b` backward, 0 without contact.
    pub w_v: f64,
    /// The angular weight in force: `W_w(δ)` forward, 0 backward or without contact.
    pub w_w: f64,
    /// Linear velocity command (m/s).
    pub v: f64,
    /// Angular velocity command (rad/s), positive counter-clockwise.
    pub w: f64,
    /// `θ_b` at or beyond a safety threshold (or not finite).
    pub over_bend: bool,
    /// `Σ λ_i >= contact_threshold_us`.
    pub contact: bool,
    /// The posture region, when driving forward with contact.
    pub posture: Option<Posture>,
}

/// The mapping for one device and rider.
#[derive(Debug, Clone, PartialEq)]
pub struct Mapping {
    device: Device,
    profile: Profile,
}

impl Mapping {
    /// Combines a validated device configuration and rider profile.
    pub fn new(device: Device, profile: Profile) -> Self {
        Mapping { device, profile }
    }

    /// The device configuration.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The rider profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Maps a bending angle `theta_b` (radians, offset already removed) and offset-corrected
    /// conductances `lambda_us` (before `α`) to a command.
    ///
    /// Without contact, with a wrong number of channels, on over-bend or on non-finite input the
    /// command is zero.
    pub fn map(&self, theta_b: f64, lambda_us: &[f64]) -> MapOutput {
        let d = &self.device;
        self.command(theta_b, self.contact(lambda_us), (d.v_max, d.w_max))
    }

    /// The centre of pressure of offset-corrected conductances `lambda_us` (SPEC §1 step 3).
    pub fn contact(&self, lambda_us: &[f64]) -> Contact {
        centre_of_pressure(
            lambda_us,
            &self.profile.alpha,
            &self.device.locations,
            self.device.contact_threshold_us,
        )
    }

    /// The command for a bending angle and a contact (steps 5–8) with the top speeds
    /// `(v_m, w_m)` in force (the device's, or a drive profile's below them).
    ///
    /// Backward the angular command is zero, unless backward turning is configured: then it is
    /// `min(backward_turn_max, w_m)·P·W_w(δ)`, the sign as forward (leaning left turns
    /// counter-clockwise, like the joystick pulled back and left).
    pub fn command(&self, theta_b: f64, contact: Contact, speeds: (f64, f64)) -> MapOutput {
        let d = &self.device;
        let t = &d.thresholds;
        let (v_m, w_m) = speeds;
        let delta = contact.delta();
        let theta_fm = match delta {
            Some(x) => self.profile.posture_max.theta_fm(x, t.ft, t.fst),
            None => self
                .profile
                .posture_max
                .theta_fm(self.profile.delta_postures[2], t.ft, t.fst),
        };
        let mag = magnitude(theta_b, theta_fm, t, d.kappa);
        let mut out = MapOutput {
            delta,
            p: mag.p,
            theta_fm,
            w_v: 0.0,
            w_w: 0.0,
            v: 0.0,
            w: 0.0,
            over_bend: mag.over_bend,
            contact: matches!(contact, Contact::At { .. }),
            posture: None,
        };
        let Some(delta) = delta else {
            return out;
        };
        if mag.over_bend {
            return out;
        }
        if theta_b >= 0.0 {
            let wt = weights(delta, &self.profile.beta);
            out.w_v = wt.w_v;
            out.w_w = wt.w_w;
            out.posture = Some(wt.posture);
        } else {
            out.w_v = d.backward_weight;
            out.w_w = match d.backward_turn_max_radps {
                Some(wb) if w_m > 0.0 => {
                    weights(delta, &self.profile.beta).w_w * (wb.min(w_m) / w_m)
                }
                _ => 0.0,
            };
        }
        out.v = (v_m * out.p * out.w_v).clamp(-v_m, v_m);
        out.w = (w_m * out.p * out.w_w).clamp(-w_m, w_m);
        if !(out.v.is_finite() && out.w.is_finite()) {
            out.v = 0.0;
            out.w = 0.0;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DeviceConfig;
    use crate::profile::ProfileFile;
    use crate::rad_from_deg as r;

    fn mapping() -> Mapping {
        let d = DeviceConfig::default().validate().unwrap();
        let p = ProfileFile::neutral(5).validate(&d).unwrap();
        Mapping::new(d, p)
    }

    // Pressure concentrated on one sensor puts δ at that sensor's location.
    fn at(i: usize) -> [f64; 5] {
        let mut l = [0.0; 5];
        l[i] = 50.0;
        l
    }

    #[test]
    fn forward_posture_at_full_bend_drives_at_v_max() {
        let o = mapping().map(r(30.0), &at(2));
        assert_eq!(o.delta, Some(0.0));
        assert_eq!((o.p, o.w_v, o.w_w), (1.0, 1.0, 0.0));
        assert_eq!((o.v, o.w), (1.0, 0.0));
        assert_eq!(o.posture, Some(Posture::Forward));
    }

    #[test]
    fn spin_postures_turn_in_place_with_the_right_sign() {
        // δ = −1 < β_1: clockwise (w < 0); δ = +1: counter-clockwise.
        let m = mapping();
        let o = m.map(r(30.0), &at(0));
        assert_eq!((o.v, o.w), (0.0, -1.0));
        let o = m.map(r(30.0), &at(4));
        assert_eq!((o.v, o.w), (0.0, 1.0));
    }

    #[test]
    fn backward_uses_the_backward_weight_and_no_turn() {
        let o = mapping().map(r(-15.0), &at(4));
        assert_eq!(o.p, 1.0);
        assert!((o.v + 0.8).abs() < 1e-12);
        assert_eq!(o.w, 0.0);
        assert_eq!(o.posture, None);
    }

    fn backward_turning(max: f64) -> Mapping {
        let mut c = DeviceConfig::default();
        c.mapping.backward_turning = true;
        c.mapping.backward_turn_max_radps = max;
        let d = c.validate().unwrap();
        let p = ProfileFile::neutral(5).validate(&d).unwrap();
        Mapping::new(d, p)
    }

    #[test]
    fn backward_turning_is_small_limited_and_turns_like_the_joystick() {
        let m = backward_turning(0.3);
        // Full backward bend in the SCC posture: the whole (small) limit, counter-clockwise.
        let o = m.map(r(-15.0), &at(4));
        assert!((o.v + 0.8).abs() < 1e-12, "{o:?}");
        assert!((o.w - 0.3).abs() < 1e-12, "{o:?}");
        // SC: clockwise; the forward posture: no turn.
        assert!((m.map(r(-15.0), &at(0)).w + 0.3).abs() < 1e-12);
        assert_eq!(m.map(r(-15.0), &at(2)).w, 0.0);
        // Half way into the backward range it scales with P like the speed.
        let o = m.map(r(-7.0), &at(4));
        assert!(o.p > 0.0 && o.p < 1.0);
        assert!((o.w - 0.3 * o.p).abs() < 1e-12, "{o:?}");
        // Never above the limit, whatever the lean; the dead zone is still.
        for th in [-3.5, -5.0, -10.0, -12.0, -19.9] {
            for i in 0..5 {
                let o = m.map(r(th), &at(i));
                assert!(o.w.abs() <= 0.3 + 1e-12, "{th} {i}: {o:?}");
            }
        }
        assert_eq!(m.map(r(-2.0), &at(4)).w, 0.0);
        // A drive profile below the limit caps it too.
        let o = m.command(r(-15.0), m.contact(&at(4)), (0.5, 0.2));
        assert!((o.w - 0.2).abs() < 1e-12, "{o:?}");
        assert!((o.v + 0.4).abs() < 1e-12, "{o:?}");
    }

    #[test]
    fn no_contact_is_zero_whatever_the_bend() {
        let o = mapping().map(r(30.0), &[0.99; 5]); // Σλ = 4.95 < 5 µS
        assert!(!o.contact && o.delta.is_none());
        assert_eq!((o.v, o.w), (0.0, 0.0));
    }

    #[test]
    fn over_bend_is_zero_and_flagged() {
        let o = mapping().map(r(45.0), &at(2));
        assert!(o.over_bend);
        assert_eq!((o.p, o.v, o.w), (0.0, 0.0, 0.0));
    }

    #[test]
    fn posture_dependent_maximum_changes_speed_in_a_turn() {
        // At δ = 0.4 (turn-left midpoint), k_FM(0.4) = 0.8, so θ_FM = 20°: at 20° full speed.
        let m = mapping();
        let mut l = [0.0; 5];
        l[3] = 50.0; // δ = 0.5 → between β_3 and β_4
        let o = m.map(r(21.0), &l);
        assert!(o.theta_fm < r(25.0));
        assert_eq!(o.p, 1.0);
        assert!(o.w > 0.0 && o.v > 0.0);
        assert!((o.w_v + o.w_w.abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn wrong_channel_count_is_still() {
        let o = mapping().map(r(30.0), &[50.0; 4]);
        assert_eq!((o.v, o.w, o.contact), (0.0, 0.0, false));
    }
}
