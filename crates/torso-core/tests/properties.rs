//! Property tests of the mapping's invariants (SPEC §1), over random configurations' inputs.

use proptest::prelude::*;
use torso_core::config::DeviceConfig;
use torso_core::cop::{Contact, centre_of_pressure};
use torso_core::magnitude::{Parabola, Thresholds, magnitude};
use torso_core::mapping::Mapping;
use torso_core::profile::ProfileFile;
use torso_core::rad_from_deg as r;
use torso_core::weights::weights;

/// The default thresholds (SPEC §6), as the validated device config carries them.
fn thresholds() -> Thresholds {
    DeviceConfig::default().validate().unwrap().thresholds
}

fn mapping() -> Mapping {
    let d = DeviceConfig::default().validate().unwrap();
    let p = ProfileFile::neutral(5).validate(&d).unwrap();
    Mapping::new(d, p)
}

/// Four strictly increasing classification points inside [-1, 1].
fn betas() -> impl Strategy<Value = [f64; 4]> {
    prop::array::uniform4(0.02f64..0.5).prop_map(|gaps| {
        let mut b = [-1.0 + gaps[0]; 4];
        for k in 1..4 {
            b[k] = b[k - 1] + gaps[k];
        }
        b
    })
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
    ]
}

proptest! {
    #[test]
    fn p_is_in_unit_interval(theta in -90.0f64..90.0, fm in 3.5f64..39.5, kappa in 0.05f64..=1.0) {
        let m = magnitude(r(theta), r(fm), &thresholds(), kappa);
        prop_assert!((0.0..=1.0).contains(&m.p));
    }

    #[test]
    fn p_non_decreasing_in_bend_on_each_branch(a in 0.0f64..39.99, b in 0.0f64..39.99, fm in 3.5f64..39.5, kappa in 0.05f64..=1.0) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let t = thresholds();
        // Forward branch: θ_b from 0 up to (not including) θ_FST.
        prop_assert!(magnitude(r(lo), r(fm), &t, kappa).p <= magnitude(r(hi), r(fm), &t, kappa).p + 1e-12);
        // Backward branch: |θ_b| from 0 up to (not including) |θ_BST| = 20°.
        let (lo, hi) = (lo / 2.0, hi / 2.0);
        prop_assert!(magnitude(-r(lo), r(fm), &t, kappa).p <= magnitude(-r(hi), r(fm), &t, kappa).p + 1e-12);
    }

    #[test]
    fn parabola_ends_are_exact(th_t in -30.0f64..30.0, span in prop_oneof![-30.0f64..-0.1, 0.1f64..30.0], kappa in 0.05f64..=1.0) {
        let f = Parabola { threshold: r(th_t), maximum: r(th_t + span), kappa };
        prop_assert!(f.eval(r(th_t)).abs() < 1e-9);
        prop_assert!((f.eval(r(th_t + span)) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn weights_sum_to_one_everywhere(delta in -1.5f64..1.5, beta in betas()) {
        let w = weights(delta, &beta);
        prop_assert!((w.w_v + w.w_w.abs() - 1.0).abs() < 1e-12);
        prop_assert!((0.0..=1.0).contains(&w.w_v) && (-1.0..=1.0).contains(&w.w_w));
    }

    #[test]
    fn weights_continuous_at_every_beta(beta in betas(), k in 0usize..4) {
        let eps = 1e-9;
        let below = weights(beta[k] - eps, &beta);
        let above = weights(beta[k] + eps, &beta);
        prop_assert!((below.w_v - above.w_v).abs() < 1e-6, "W_v jumps at beta_{}", k + 1);
        prop_assert!((below.w_w - above.w_w).abs() < 1e-6, "W_w jumps at beta_{}", k + 1);
    }

    #[test]
    fn cop_inside_span_and_scale_invariant(
        lambda in prop::array::uniform5(0.0f64..100.0),
        alpha in prop::array::uniform5(0.1f64..10.0),
        scale in 0.01f64..100.0,
    ) {
        let s = [-1.0, -0.5, 0.0, 0.5, 1.0];
        if let Contact::At { delta } = centre_of_pressure(&lambda, &alpha, &s, 1e-9) {
            prop_assert!((-1.0..=1.0).contains(&delta));
            let scaled = lambda.map(|l| l * scale);
            match centre_of_pressure(&scaled, &alpha, &s, 1e-9) {
                Contact::At { delta: d2 } => prop_assert!((delta - d2).abs() < 1e-12),
                Contact::None => prop_assert!(false, "scaling removed contact"),
            }
        }
    }

    #[test]
    fn command_within_limits(theta in -90.0f64..90.0, lambda in prop::array::uniform5(0.0f64..200.0)) {
        let m = mapping();
        let o = m.map(r(theta), &lambda);
        prop_assert!(o.v.abs() <= m.device().v_max && o.w.abs() <= m.device().w_max);
        prop_assert!(o.v.is_finite() && o.w.is_finite());
    }

    #[test]
    fn non_finite_input_never_moves(theta in any_f64(), lambda in prop::array::uniform5(any_f64())) {
        let bad = !theta.is_finite() || lambda.iter().any(|l| !l.is_finite());
        let o = mapping().map(theta, &lambda);
        prop_assert!(o.v.is_finite() && o.w.is_finite());
        if bad {
            prop_assert_eq!((o.v, o.w), (0.0, 0.0));
        }
    }
}
