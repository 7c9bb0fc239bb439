//! From a velocity command `(v m/s, w rad/s)` to the voltages on the JWX1's analog input.
//!
//! Two wirings are supported:
//!
//! - [`JoystickMapping`]: the DAC stands in for the chair's joystick. Channel A carries the
//!   forward axis, `v_centre + v_span · clamp(v / v_max, −1, 1)`, channel B the turn axis,
//!   `w_centre + w_span · clamp(w / w_max, −1, 1)`; an invert flag flips an axis's sign.
//!   Positive `w` turns counter-clockwise (left), as in ROS; set `invert_w` if the chair's
//!   joystick raises the voltage for a right turn.
//! - [`WheelMapping`]: the DAC carries wheel speeds. Differential drive gives
//!   `v_left = v − w · track/2` and `v_right = v + w · track/2`, then
//!   `rpm = v_wheel · 60 / (2π · radius)`. If either wheel exceeds `max_rpm`, both are scaled
//!   by the same factor, so the chair keeps its curvature and only slows. Channel A carries
//!   `|rpm_left| · mv_per_rpm / 1000` volts, channel B the right wheel; the signs go to the
//!   two direction lines.
//!
//! A non-finite `v` or `w` gives the neutral output, as does anything the arithmetic turns
//! into a non-finite voltage.

use core::f64::consts::PI;

use crate::adda::ConfigError;

/// The output for one command: DAC channel volts and the direction lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveVolts {
    /// DAC channel A, in volts.
    pub a: f64,
    /// DAC channel B, in volts.
    pub b: f64,
    /// The left wheel runs backwards (wheel mapping only; `false` for the joystick).
    pub left_reverse: bool,
    /// The right wheel runs backwards (wheel mapping only; `false` for the joystick).
    pub right_reverse: bool,
}

/// The DAC as a joystick: centre voltages plus a span per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JoystickMapping {
    /// Channel A at `v = 0`.
    pub v_centre_volts: f64,
    /// Channel A moves this far from the centre at `|v| = v_max_mps`.
    pub v_span_volts: f64,
    /// Channel B at `w = 0`.
    pub w_centre_volts: f64,
    /// Channel B moves this far from the centre at `|w| = w_max_radps`.
    pub w_span_volts: f64,
    /// The speed of full deflection.
    pub v_max_mps: f64,
    /// The turn rate of full deflection.
    pub w_max_radps: f64,
    /// Forward lowers channel A.
    pub invert_v: bool,
    /// Counter-clockwise lowers channel B.
    pub invert_w: bool,
}

impl Default for JoystickMapping {
    /// 2.5 V centres, ±1 V spans, 1 m/s and 1 rad/s at full deflection (SPEC §6 limits).
    fn default() -> Self {
        Self {
            v_centre_volts: 2.5,
            v_span_volts: 1.0,
            w_centre_volts: 2.5,
            w_span_volts: 1.0,
            v_max_mps: 1.0,
            w_max_radps: 1.0,
            invert_v: false,
            invert_w: false,
        }
    }
}

/// The DAC as two wheel-speed inputs with direction lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelMapping {
    /// Distance between the wheels' contact points.
    pub track_width_m: f64,
    /// Wheel radius.
    pub wheel_radius_m: f64,
    /// Millivolts per rpm on the speed inputs (5000 mV for 1200 rpm by default).
    pub mv_per_rpm: f64,
    /// Highest wheel speed commanded; faster commands are scaled down.
    pub max_rpm: f64,
}

impl Default for WheelMapping {
    /// 5000 mV for 1200 rpm, capped at 1200 rpm; the geometry is a placeholder for the
    /// chair's own (0.55 m track, 0.3 m wheels).
    fn default() -> Self {
        Self {
            track_width_m: 0.55,
            wheel_radius_m: 0.3,
            mv_per_rpm: 5000.0 / 1200.0,
            max_rpm: 1200.0,
        }
    }
}

/// How a command becomes [`DriveVolts`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriveMapping {
    /// The DAC stands in for the joystick.
    Joystick(JoystickMapping),
    /// The DAC carries the two wheel speeds, the direction lines their signs.
    WheelSpeeds(WheelMapping),
}

impl Default for DriveMapping {
    fn default() -> Self {
        Self::Joystick(JoystickMapping::default())
    }
}

impl DriveMapping {
    /// The output for `(v, w)`; see the module doc.
    pub fn volts(&self, v: f64, w: f64) -> DriveVolts {
        if !v.is_finite() || !w.is_finite() {
            return self.neutral();
        }
        let out = match self {
            Self::Joystick(j) => j.volts(v, w),
            Self::WheelSpeeds(m) => m.volts(v, w),
        };
        if out.a.is_finite() && out.b.is_finite() {
            out
        } else {
            self.neutral()
        }
    }

    /// No motion: the centres for the joystick, 0 V and forward for the wheels.
    pub fn neutral(&self) -> DriveVolts {
        match self {
            Self::Joystick(j) => DriveVolts {
                a: j.v_centre_volts,
                b: j.w_centre_volts,
                left_reverse: false,
                right_reverse: false,
            },
            Self::WheelSpeeds(_) => DriveVolts {
                a: 0.0,
                b: 0.0,
                left_reverse: false,
                right_reverse: false,
            },
        }
    }

    /// Whether the mapping uses the direction lines.
    pub fn uses_direction_lines(&self) -> bool {
        matches!(self, Self::WheelSpeeds(_))
    }

    /// Checks that every output stays within `0..=vref_volts` and the limits are positive.
    pub fn validate(&self, vref_volts: f64) -> Result<(), ConfigError> {
        match self {
            Self::Joystick(j) => {
                ConfigError::positive("v_max_mps", j.v_max_mps)?;
                ConfigError::positive("w_max_radps", j.w_max_radps)?;
                axis_in_range("v", j.v_centre_volts, j.v_span_volts, vref_volts)?;
                axis_in_range("w", j.w_centre_volts, j.w_span_volts, vref_volts)
            }
            Self::WheelSpeeds(m) => {
                ConfigError::positive("track_width_m", m.track_width_m)?;
                ConfigError::positive("wheel_radius_m", m.wheel_radius_m)?;
                ConfigError::positive("mv_per_rpm", m.mv_per_rpm)?;
                ConfigError::positive("max_rpm", m.max_rpm)?;
                let full = m.max_rpm * m.mv_per_rpm / 1000.0;
                if full > vref_volts {
                    return Err(ConfigError::new(
                        "max_rpm",
                        format!(
                            "{} rpm at {} mV/rpm is {full} V, above the DAC's {vref_volts} V",
                            m.max_rpm, m.mv_per_rpm
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

fn axis_in_range(axis: &'static str, centre: f64, span: f64, vref: f64) -> Result<(), ConfigError> {
    let field = if axis == "v" {
        "v_span_volts"
    } else {
        "w_span_volts"
    };
    let ok = centre.is_finite()
        && span.is_finite()
        && span >= 0.0
        && centre - span >= 0.0
        && centre + span <= vref;
    if ok {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("{axis} axis {centre} ± {span} V must be finite and within 0..={vref} V"),
        ))
    }
}

/// `x / max` limited to `−1..=1`.
fn unit(x: f64, max: f64) -> f64 {
    (x / max).clamp(-1.0, 1.0)
}

impl JoystickMapping {
    fn volts(&self, v: f64, w: f64) -> DriveVolts {
        let sv = if self.invert_v { -1.0 } else { 1.0 };
        let sw = if self.invert_w { -1.0 } else { 1.0 };
        DriveVolts {
            a: self.v_centre_volts + sv * self.v_span_volts * unit(v, self.v_max_mps),
            b: self.w_centre_volts + sw * self.w_span_volts * unit(w, self.w_max_radps),
            left_reverse: false,
            right_reverse: false,
        }
    }
}

impl WheelMapping {
    /// Left and right wheel rpm for `(v, w)`, scaled to `max_rpm`.
    pub fn wheel_rpm(&self, v: f64, w: f64) -> (f64, f64) {
        let half = w * self.track_width_m / 2.0;
        let per_mps = 60.0 / (2.0 * PI * self.wheel_radius_m);
        let left = (v - half) * per_mps;
        let right = (v + half) * per_mps;
        let peak = left.abs().max(right.abs());
        if peak > self.max_rpm {
            let k = self.max_rpm / peak;
            (left * k, right * k)
        } else {
            (left, right)
        }
    }

    fn volts(&self, v: f64, w: f64) -> DriveVolts {
        let (left, right) = self.wheel_rpm(v, w);
        DriveVolts {
            a: left.abs() * self.mv_per_rpm / 1000.0,
            b: right.abs() * self.mv_per_rpm / 1000.0,
            left_reverse: left < 0.0,
            right_reverse: right < 0.0,
        }
    }
}
