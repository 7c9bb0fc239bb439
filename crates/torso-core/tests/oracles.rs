//! Cross-checks of the core's hand-written maths against nalgebra (an independent
//! implementation): quaternion products and twist angles, and the least-squares quadratic.

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use torso_core::bend::{Axis, BendGeometry, Quat};
use torso_core::posture::Quadratic;

fn unit() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -3.1f64..3.1).prop_filter_map(
        "axis",
        |(x, y, z, a)| {
            let v = Vector3::new(x, y, z);
            (v.norm() > 0.1)
                .then(|| UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(v), a))
        },
    )
}

fn ours(q: &UnitQuaternion<f64>) -> Quat {
    Quat::new(q.w, q.i, q.j, q.k)
}

proptest! {
    #[test]
    fn hamilton_product_matches_nalgebra(a in unit(), b in unit()) {
        let n = a * b;
        let o = ours(&a) * ours(&b);
        prop_assert!((n.w - o.w).abs() < 1e-12 && (n.i - o.x).abs() < 1e-12);
        prop_assert!((n.j - o.y).abs() < 1e-12 && (n.k - o.z).abs() < 1e-12);
    }

    #[test]
    fn relative_twist_matches_nalgebra_swing_twist(base in unit(), bar in unit()) {
        // nalgebra: relative rotation, then project its axis-angle onto y via the twist quaternion.
        let rel = base.inverse() * bar;
        let q = rel.quaternion();
        let twist = Quaternion::new(q.w, 0.0, q.j, 0.0);
        prop_assume!(twist.norm() > 1e-6);
        let twist = UnitQuaternion::from_quaternion(twist);
        let expected = twist.axis().map(|ax| ax.y.signum() * twist.angle()).unwrap_or(0.0);
        let g = BendGeometry { axis: Axis::Y, sign: 1.0 };
        let got = g.bend_rad(ours(&base), ours(&bar), 0.0);
        prop_assert!((got - expected).abs() < 1e-9, "got {got}, nalgebra {expected}");
    }

    #[test]
    fn quadratic_fit_matches_nalgebra_svd(
        xs in prop::array::uniform5(-1.0f64..1.0),
        ys in prop::array::uniform5(0.3f64..1.5),
    ) {
        let mut sorted = xs;
        sorted.sort_by(f64::total_cmp);
        prop_assume!(sorted.windows(2).all(|w| w[1] - w[0] > 0.05));
        let a = DMatrix::from_fn(5, 3, |i, j| sorted[i].powi(j as i32));
        let b = DVector::from_column_slice(&ys);
        let c = a.svd(true, true).solve(&b, 1e-14).unwrap();
        let q = Quadratic::fit(&sorted, &ys).unwrap();
        for x in [-1.0, -0.3, 0.0, 0.6, 1.0] {
            let want = c[0] + c[1] * x + c[2] * x * x;
            prop_assert!((q.eval(x) - want).abs() < 1e-8, "x={x}: {} vs {want}", q.eval(x));
        }
    }
}
