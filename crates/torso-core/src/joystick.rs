//! The joystick baseline the paper compares against: deadzone, gate shape, `v = v_max·y`,
//! `w = w_max·x`, with the same speed limits as the torso mapping.
//!
//! Stick axes are in `[−1, 1]`: `y > 0` pushes forward, `x > 0` turns left (counter-clockwise,
//! REP 103), so `w` has the sign of `x`.

/// The mechanical gate that bounds the stick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Gate {
    /// A round gate: the stick reaches the unit disc; the deadzone is radial.
    #[default]
    Circle,
    /// A square gate: each axis reaches `[−1, 1]` on its own; the deadzone is per axis.
    Square,
}

/// The joystick mapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joystick {
    /// Deadzone as a fraction of full deflection, in `[0, 1)`.
    pub deadzone: f64,
    /// Gate shape.
    pub gate: Gate,
    /// Maximum linear speed (m/s).
    pub v_max: f64,
    /// Maximum angular speed (rad/s).
    pub w_max: f64,
}

/// Rescales `r` in `[dz, 1]` to `[0, 1]` (0 inside the deadzone), keeping it continuous.
fn rescale(r: f64, dz: f64) -> f64 {
    if r <= dz {
        0.0
    } else {
        ((r - dz) / (1.0 - dz)).min(1.0)
    }
}

impl Joystick {
    /// Maps a stick deflection `(x, y)` to `(v, w)`. Non-finite input gives `(0, 0)`.
    pub fn command(&self, x: f64, y: f64) -> (f64, f64) {
        if !(x.is_finite() && y.is_finite()) {
            return (0.0, 0.0);
        }
        let dz = self.deadzone.clamp(0.0, 0.999);
        let (sx, sy) = match self.gate {
            Gate::Square => {
                let fx = rescale(x.abs().min(1.0), dz);
                let fy = rescale(y.abs().min(1.0), dz);
                (fx.copysign(x), fy.copysign(y))
            }
            Gate::Circle => {
                let r = libm::hypot(x, y);
                if r == 0.0 {
                    (0.0, 0.0)
                } else {
                    let k = rescale(r.min(1.0), dz) / r;
                    (x * k, y * k)
                }
            }
        };
        (self.v_max * sy, self.w_max * sx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn js(gate: Gate) -> Joystick {
        Joystick {
            deadzone: 0.1,
            gate,
            v_max: 1.0,
            w_max: 2.0,
        }
    }

    #[test]
    fn deadzone_gives_zero_and_edges_give_limits() {
        for g in [Gate::Circle, Gate::Square] {
            assert_eq!(js(g).command(0.05, 0.05), (0.0, 0.0));
            assert_eq!(js(g).command(0.0, 1.0), (1.0, 0.0));
            assert_eq!(js(g).command(-1.0, 0.0), (0.0, -2.0));
        }
    }

    #[test]
    fn deadzone_edge_is_continuous() {
        let (v, _) = js(Gate::Square).command(0.0, 0.1 + 1e-9);
        assert!(v > 0.0 && v < 1e-8);
        let (v, _) = js(Gate::Circle).command(0.0, 0.55);
        assert!((v - 0.5).abs() < 1e-12);
    }

    #[test]
    fn circle_gate_bounds_the_diagonal_square_gate_does_not() {
        let (v, w) = js(Gate::Circle).command(1.0, 1.0);
        assert!(((v / 1.0).powi(2) + (w / 2.0).powi(2) - 1.0).abs() < 1e-12);
        assert_eq!(js(Gate::Square).command(1.0, 1.0), (1.0, 2.0));
        assert_eq!(js(Gate::Square).command(3.0, -3.0), (-1.0, 2.0));
    }

    #[test]
    fn non_finite_is_still() {
        assert_eq!(js(Gate::Circle).command(f64::NAN, 1.0), (0.0, 0.0));
        assert_eq!(js(Gate::Square).command(1.0, f64::INFINITY), (0.0, 0.0));
    }
}
