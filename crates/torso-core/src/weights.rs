//! Direction weights `W_v(δ)`, `W_w(δ)` (SPEC §1 step 7, errata E2 and E3).
//!
//! With `β_1 < β_2 < β_3 < β_4` the centre of pressure selects a posture: spin clockwise,
//! turn right, forward, turn left, spin counter-clockwise. The transitions are half-sines
//! `h1(b_i, b_j) = ½ sin(π/(b_i − b_j)·(δ − b_j) + π/2)`,
//! `h2(b_i, b_j) = ½ sin(π/(b_i − b_j)·(δ − b_i) + π/2)`, and `W_v + |W_w| = 1` everywhere.

use core::f64::consts::{FRAC_PI_2, PI};

/// The posture a centre of pressure falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Posture {
    /// `δ < β_1`: spin clockwise (user-SC).
    SpinClockwise,
    /// `β_1 <= δ < β_2`: turn right (user-TR).
    TurnRight,
    /// `β_2 <= δ < β_3`: forward (user-BF).
    Forward,
    /// `β_3 <= δ < β_4`: turn left (user-TL).
    TurnLeft,
    /// `δ >= β_4`: spin counter-clockwise (user-SCC).
    SpinCounterClockwise,
}

/// The linear and angular weights for one `δ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// `W_v` in `[0, 1]`.
    pub w_v: f64,
    /// `W_w` in `[−1, 1]`; positive turns counter-clockwise (left).
    pub w_w: f64,
    /// The posture region `δ` fell in.
    pub posture: Posture,
}

fn h1(bi: f64, bj: f64, delta: f64) -> f64 {
    0.5 * libm::sin(PI / (bi - bj) * (delta - bj) + FRAC_PI_2)
}

fn h2(bi: f64, bj: f64, delta: f64) -> f64 {
    0.5 * libm::sin(PI / (bi - bj) * (delta - bi) + FRAC_PI_2)
}

/// `W_v(δ)` and `W_w(δ)` for strictly increasing `beta`.
///
/// Turn left uses `W_w = 1/2 − h2(β_3, β_4)` (E2: the printed `1/2 + h2` jumps by 1 at both
/// ends); the plateaus outside the transitions follow from continuity (E3).
pub fn weights(delta: f64, beta: &[f64; 4]) -> Weights {
    let [b1, b2, b3, b4] = *beta;
    if delta < b1 {
        Weights {
            w_v: 0.0,
            w_w: -1.0,
            posture: Posture::SpinClockwise,
        }
    } else if delta < b2 {
        Weights {
            w_v: 0.5 + h1(b1, b2, delta),
            w_w: -0.5 - h2(b1, b2, delta),
            posture: Posture::TurnRight,
        }
    } else if delta < b3 {
        Weights {
            w_v: 1.0,
            w_w: 0.0,
            posture: Posture::Forward,
        }
    } else if delta < b4 {
        Weights {
            w_v: 0.5 - h1(b3, b4, delta),
            w_w: 0.5 - h2(b3, b4, delta),
            posture: Posture::TurnLeft,
        }
    } else {
        Weights {
            w_v: 0.0,
            w_w: 1.0,
            posture: Posture::SpinCounterClockwise,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: [f64; 4] = [-0.6, -0.2, 0.2, 0.6];

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn plateaus() {
        let w = weights(-0.9, &B);
        assert_eq!(
            (w.w_v, w.w_w, w.posture),
            (0.0, -1.0, Posture::SpinClockwise)
        );
        let w = weights(0.0, &B);
        assert_eq!((w.w_v, w.w_w, w.posture), (1.0, 0.0, Posture::Forward));
        let w = weights(0.9, &B);
        assert_eq!(
            (w.w_v, w.w_w, w.posture),
            (0.0, 1.0, Posture::SpinCounterClockwise)
        );
    }

    #[test]
    fn region_boundaries_belong_to_the_upper_region_and_match_the_plateaus() {
        let w = weights(-0.6, &B);
        assert_eq!(w.posture, Posture::TurnRight);
        assert!(close(w.w_v, 0.0) && close(w.w_w, -1.0));
        let w = weights(-0.2, &B);
        assert_eq!(w.posture, Posture::Forward);
        let w = weights(0.2, &B);
        assert_eq!(w.posture, Posture::TurnLeft);
        assert!(close(w.w_v, 1.0) && close(w.w_w, 0.0));
        let w = weights(0.6, &B);
        assert_eq!(w.posture, Posture::SpinCounterClockwise);
    }

    #[test]
    fn transition_midpoints_are_half_and_half() {
        let w = weights(-0.4, &B);
        assert!(close(w.w_v, 0.5) && close(w.w_w, -0.5), "{w:?}");
        let w = weights(0.4, &B);
        assert!(close(w.w_v, 0.5) && close(w.w_w, 0.5), "{w:?}");
    }

    #[test]
    fn turn_left_approaches_the_spin_plateau_continuously_e2() {
        // Just below β_4 the printed formula 1/2 + h2 would give ~0 (a jump to +1 at β_4).
        let w = weights(0.6 - 1e-9, &B);
        assert!((w.w_w - 1.0).abs() < 1e-8, "{w:?}");
        let w = weights(0.2 + 1e-9, &B);
        assert!(w.w_w.abs() < 1e-8, "{w:?}");
    }

    #[test]
    fn quarter_point_value_from_closed_form() {
        // In turn-right with u = (δ − β1)/(β2 − β1): W_v = (1 − cos πu)/2.
        let u: f64 = 0.25;
        let w = weights(-0.6 + 0.4 * u, &B);
        assert!(close(w.w_v, (1.0 - (PI * u).cos()) / 2.0));
        assert!(close(w.w_w, -(1.0 + (PI * u).cos()) / 2.0));
    }
}
