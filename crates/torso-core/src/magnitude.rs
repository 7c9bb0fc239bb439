//! Velocity magnitude `P(θ_b)` (SPEC §1 step 5, errata E4 and E5).
//!
//! Between a threshold `θ_T` and a maximum `θ_M` the magnitude follows the rising half of a
//! parabola whose share of the branch is the ratio `κ` (the paper's `k_s = 0.75`):
//! `p = (θ_M − θ_T)/κ`, `θ_O = θ_T + p`, `k_n = 1/p²`, `k_amp = 1/(κ(2 − κ))`,
//! `F(θ) = k_amp·(1 − k_n(θ − θ_O)²)`, so that `F(θ_T) = 0` and `F(θ_M) = 1`.
//! The same formulas serve the backward branch with negative angles.

/// One branch of the magnitude curve (forward or backward), angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parabola {
    /// Threshold `θ_T` where the branch leaves the dead zone (`F = 0`).
    pub threshold: f64,
    /// Maximum `θ_M` where the branch reaches full speed (`F = 1`).
    pub maximum: f64,
    /// Ratio `κ` in `(0, 1]`.
    pub kappa: f64,
}

impl Parabola {
    /// `F(θ)` for `θ` between the threshold and the maximum (values outside are not clamped).
    pub fn eval(&self, theta: f64) -> f64 {
        let p = (self.maximum - self.threshold) / self.kappa;
        let centre = self.threshold + p;
        let k_n = 1.0 / (p * p);
        let k_amp = 1.0 / (self.kappa * (2.0 - self.kappa));
        let d = theta - centre;
        k_amp * (1.0 - k_n * d * d)
    }
}

/// The six angles of the paper's Table II, in radians, with
/// `θ_BST < θ_BM < θ_BT < 0 < θ_FT < θ_FM < θ_FST`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// Forward threshold `θ_FT`.
    pub ft: f64,
    /// Forward safety threshold `θ_FST`.
    pub fst: f64,
    /// Backward threshold `θ_BT`.
    pub bt: f64,
    /// Backward maximum `θ_BM`.
    pub bm: f64,
    /// Backward safety threshold `θ_BST`.
    pub bst: f64,
}

/// The magnitude and whether the rider bent past a safety threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Magnitude {
    /// `P` in `[0, 1]`.
    pub p: f64,
    /// `θ_b >= θ_FST` or `θ_b <= θ_BST` (SAF-2: the supervisor stops).
    pub over_bend: bool,
}

/// `P(θ_b)` with the posture-dependent forward maximum `theta_fm` (radians).
///
/// Regions (E4): dead zone `[θ_BT, θ_FT]` → 0; `(θ_FT, θ_FM)` → `F_F`; `(θ_BM, θ_BT)` → `F_B`;
/// `[θ_FM, θ_FST)` and `(θ_BST, θ_BM]` → 1; at or beyond a safety threshold → 0 with
/// `over_bend`. A non-finite `θ_b` gives `P = 0`, flagged as over-bend so that it stops.
pub fn magnitude(theta_b: f64, theta_fm: f64, t: &Thresholds, kappa: f64) -> Magnitude {
    let ok = |p: f64| Magnitude {
        p: p.clamp(0.0, 1.0),
        over_bend: false,
    };
    if !theta_b.is_finite() || theta_b >= t.fst || theta_b <= t.bst {
        return Magnitude {
            p: 0.0,
            over_bend: true,
        };
    }
    if theta_b >= t.bt && theta_b <= t.ft {
        ok(0.0)
    } else if theta_b > t.ft {
        if theta_b < theta_fm {
            let f = Parabola {
                threshold: t.ft,
                maximum: theta_fm,
                kappa,
            };
            ok(f.eval(theta_b))
        } else {
            ok(1.0)
        }
    } else if theta_b > t.bm {
        let f = Parabola {
            threshold: t.bt,
            maximum: t.bm,
            kappa,
        };
        ok(f.eval(theta_b))
    } else {
        ok(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rad_from_deg as r;

    fn t() -> Thresholds {
        Thresholds {
            ft: r(3.0),
            fst: r(40.0),
            bt: r(-3.0),
            bm: r(-12.0),
            bst: r(-20.0),
        }
    }
    const K: f64 = 0.75;

    #[test]
    fn parabola_hits_zero_and_one_exactly_at_its_ends() {
        for (lo, hi) in [(3.0, 25.0), (-3.0, -12.0), (1.0, 2.0)] {
            let f = Parabola {
                threshold: r(lo),
                maximum: r(hi),
                kappa: K,
            };
            assert!(f.eval(r(lo)).abs() < 1e-12);
            assert!((f.eval(r(hi)) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn parabola_midpoint_value_from_closed_form() {
        // With u = (θ−θT)/(θM−θT), F = (1 − (1 − κu)²)/(κ(2−κ)); at u = 1/2, κ = 0.75:
        // (1 − 0.625²)/(0.9375) = 0.6093750 / 0.9375 = 0.65.
        let f = Parabola {
            threshold: r(3.0),
            maximum: r(25.0),
            kappa: K,
        };
        assert!((f.eval(r(14.0)) - 0.65).abs() < 1e-12);
    }

    #[test]
    fn dead_zone_including_its_edges_is_zero() {
        for deg in [-3.0, -1.0, 0.0, 2.999, 3.0] {
            let m = magnitude(r(deg), r(25.0), &t(), K);
            assert_eq!(m.p, 0.0, "{deg}");
            assert!(!m.over_bend);
        }
    }

    #[test]
    fn forward_and_backward_branches() {
        let f = magnitude(r(14.0), r(25.0), &t(), K);
        assert!((f.p - 0.65).abs() < 1e-12);
        // Backward mid-branch: u = 1/2 of (−3 → −12).
        let b = magnitude(r(-7.5), r(25.0), &t(), K);
        assert!((b.p - 0.65).abs() < 1e-12);
        assert!(!b.over_bend);
    }

    #[test]
    fn saturation_up_to_the_safety_thresholds() {
        for deg in [25.0, 30.0, 39.999] {
            assert_eq!(magnitude(r(deg), r(25.0), &t(), K).p, 1.0, "{deg}");
        }
        for deg in [-12.0, -15.0, -19.999] {
            assert_eq!(magnitude(r(deg), r(25.0), &t(), K).p, 1.0, "{deg}");
        }
    }

    #[test]
    fn over_bend_at_and_beyond_safety_thresholds() {
        for deg in [40.0, 41.0, 90.0, -20.0, -21.0] {
            let m = magnitude(r(deg), r(25.0), &t(), K);
            assert_eq!(m.p, 0.0, "{deg}");
            assert!(m.over_bend, "{deg}");
        }
        let m = magnitude(f64::NAN, r(25.0), &t(), K);
        assert!(m.over_bend && m.p == 0.0);
    }

    #[test]
    fn posture_dependent_maximum_moves_the_saturation_point() {
        // θ_FM = 15°: at 15° full speed already, while with 25° it is not.
        assert_eq!(magnitude(r(15.0), r(15.0), &t(), K).p, 1.0);
        assert!(magnitude(r(15.0), r(25.0), &t(), K).p < 1.0);
    }
}
