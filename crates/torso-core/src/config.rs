//! The device configuration (`torso.toml`, SPEC §6): the file's types (degrees, as clinicians
//! write them) and [`DeviceConfig::validate`], which checks every value and yields the SI
//! parameters the controller runs on ([`Device`]). A [`Device`] is valid by construction.

use crate::bend::{Axis, BendGeometry};
use crate::fsr::Divider;
use crate::joystick::{Gate, Joystick};
use crate::magnitude::Thresholds;
use crate::smoothing::{OneEuroParams, SmoothingMode};
use crate::{Channels, MAX_FSRS, rad_from_deg};
use core::fmt;

/// What is wrong with one value of a configuration or profile.
///
/// Array elements are named 0-based with brackets (`alpha[2]`), with the sensor (numbered from 1,
/// like the `fsrN` columns of a recording) or the posture they belong to, e.g. `alpha[2] (FSR 3)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The value is outside its allowed range.
    Range {
        /// What was expected, e.g. "a finite number > 0".
        expected: &'static str,
        /// The value found.
        found: f64,
    },
    /// One element of an array is outside its allowed range.
    Element {
        /// The element's index (0-based).
        index: usize,
        /// What was expected of every element.
        expected: &'static str,
        /// The value found.
        found: f64,
    },
    /// An array has the wrong number of elements.
    Length {
        /// What was expected.
        expected: &'static str,
        /// The number found.
        found: usize,
    },
    /// A threshold has the wrong sign: backward thresholds lie below 0, forward ones above.
    Sign {
        /// The threshold's symbol, e.g. `θ_BT`.
        symbol: &'static str,
        /// Whether it must be negative (a backward threshold).
        negative: bool,
        /// The value found.
        found: f64,
    },
    /// Two thresholds are out of order: this key's value must lie below (or above) another's.
    Order {
        /// Whether this key must be below the other (`true`) or above it (`false`).
        below: bool,
        /// The other key.
        other: &'static str,
        /// The other key's value.
        bound: f64,
        /// This key's value.
        found: f64,
    },
    /// Element `index` of an array that must strictly increase does not exceed its predecessor
    /// by at least `min_step`.
    NotIncreasing {
        /// Index (0-based) of the first element that does not exceed its predecessor enough.
        index: usize,
        /// Smallest allowed step between neighbours.
        min_step: f64,
        /// The predecessor's value (element `index - 1`).
        previous: f64,
        /// This element's value.
        value: f64,
    },
    /// The array strictly decreases: the sensors are wired or listed in mirrored order.
    Mirrored,
    /// A drive profile's name is blank, or the same as an earlier profile's.
    ProfileName {
        /// The profile's index (0-based, in file order).
        index: usize,
        /// The name (trimmed).
        name: heapless::String<MAX_PROFILE_NAME>,
        /// The earlier profile with the same name, `None` for a blank name.
        same_as: Option<usize>,
    },
    /// A posture boundary `beta[index]` does not lie between the two postures it separates.
    Between {
        /// The boundary's index (0-based).
        index: usize,
        /// `delta_postures[index]`.
        lower: f64,
        /// `delta_postures[index + 1]`.
        upper: f64,
        /// The boundary found.
        found: f64,
    },
    /// The calibration points do not determine the quadratic `k_FM(δ)`.
    Singular,
    /// One value of a drive profile (`[[mapping.drive_profiles]]`) is out of range.
    DriveProfile {
        /// The profile's index (0-based, in file order).
        index: usize,
        /// The profile's key, e.g. `v_max_mps`.
        field: &'static str,
        /// What was expected.
        expected: &'static str,
        /// The value found (for `name`, its length in characters).
        found: f64,
    },
}

/// The highest loop rate (Hz) a configuration may ask for.
pub const MAX_RATE_HZ: f64 = 400.0;

/// The lowest loop rate (Hz) these limits allow: the period at most half the shortest input
/// timeout and at most half of `max_dt_s`.
pub fn min_rate_hz(s: &SafetySection) -> f64 {
    (2.0 / s.fsr_timeout_s.min(s.imu_timeout_s)).max(2.0 / s.max_dt_s)
}

/// The order the thresholds must keep, as printed in messages.
const THRESHOLD_ORDER: &str =
    "theta_bst < theta_bm < theta_bt < 0 < theta_ft < theta_fm_default < theta_fst";

/// The five calibration postures in profile order.
const POSTURES: [&str; 5] = ["SC", "TR", "BF", "TL", "SCC"];

/// Element `index` of the array at `key`, in the user's words: `alpha[2] (FSR 3)`,
/// `k_fm[4] (SCC)`, or `element [i]` without a key.
struct ElementName<'a> {
    key: &'a str,
    index: usize,
}

impl fmt::Display for ElementName<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let short = self.key.rsplit('.').next().unwrap_or(self.key);
        let i = self.index;
        if short.is_empty() {
            return write!(f, "element [{i}]");
        }
        write!(f, "{short}[{i}]")?;
        match short {
            "alpha" | "fsr_offsets_us" | "locations" => write!(f, " (FSR {})", i + 1),
            "delta_postures" | "k_fm" => match POSTURES.get(i) {
                Some(p) => write!(f, " ({p})"),
                None => Ok(()),
            },
            _ => Ok(()),
        }
    }
}

/// A [`Problem`] worded for the key it belongs to (see [`Problem::for_key`]).
pub struct KeyedProblem<'a> {
    problem: &'a Problem,
    key: &'a str,
}

impl Problem {
    /// The problem worded for `key` (array elements named `alpha[2] (FSR 3)`); the plain
    /// [`Display`](fmt::Display) says `element [2]` instead.
    pub fn for_key<'a>(&'a self, key: &'a str) -> KeyedProblem<'a> {
        KeyedProblem { problem: self, key }
    }
}

impl fmt::Display for KeyedProblem<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let key = self.key;
        let at = |index| ElementName { key, index };
        match self.problem {
            Problem::Range { expected, found } => write!(f, "expected {expected}, found {found}"),
            Problem::Element {
                index,
                expected,
                found,
            } => write!(f, "{} = {found}: expected {expected}", at(*index)),
            Problem::Length { expected, found } => {
                write!(f, "expected {expected}, found {found} elements")
            }
            Problem::Sign {
                symbol,
                negative: true,
                found,
            } => write!(
                f,
                "expected a negative angle ({symbol} is a backward threshold and lies below 0), found {found}"
            ),
            Problem::Sign {
                symbol,
                negative: false,
                found,
            } => write!(
                f,
                "expected a positive angle ({symbol} is a forward threshold and lies above 0), found {found}"
            ),
            Problem::Order {
                below,
                other,
                bound,
                found,
            } => write!(
                f,
                "expected an angle {} `{other}` ({bound}), found {found} \
                 (order: {THRESHOLD_ORDER}; change this key or `{other}`)",
                if *below { "below" } else { "above" },
            ),
            Problem::NotIncreasing {
                index,
                min_step,
                previous,
                value,
            } => {
                let (this, prev) = (at(*index), at(index.saturating_sub(1)));
                if value > previous {
                    write!(
                        f,
                        "{this} = {value} must exceed {prev} = {previous} by at least {min_step}"
                    )
                } else {
                    write!(
                        f,
                        "{this} = {value} must be greater than {prev} = {previous} (values increase)"
                    )
                }
            }
            Problem::Between {
                index,
                lower,
                upper,
                found,
            } => write!(
                f,
                "{} = {found}: expected a boundary between delta_postures[{index}] ({}) = {lower} \
                 and delta_postures[{}] ({}) = {upper}, the postures it separates",
                at(*index),
                POSTURES.get(*index).copied().unwrap_or("?"),
                index + 1,
                POSTURES.get(index + 1).copied().unwrap_or("?"),
            ),
            Problem::Mirrored => write!(
                f,
                "expected increasing values, found them decreasing: the sensor order is \
                 mirrored (reverse `fsr.locations` or the wiring, then calibrate again)"
            ),
            Problem::Singular => write!(
                f,
                "expected postures that determine the quadratic k_FM(delta) (at least 3 distinct deltas)"
            ),
            Problem::ProfileName {
                index,
                same_as: None,
                ..
            } => write!(
                f,
                "drive_profiles[{index}].name: expected a name that is not blank, found a blank one"
            ),
            Problem::ProfileName {
                index,
                name,
                same_as: Some(first),
            } => write!(
                f,
                "drive_profiles[{index}].name = \"{name}\": expected a name no earlier profile has \
                 (drive_profiles[{first}] is also called \"{name}\")"
            ),
            Problem::DriveProfile {
                index,
                field,
                expected,
                found,
            } => write!(
                f,
                "drive_profiles[{index}].{field}: expected {expected}, found {found}"
            ),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.for_key("").fmt(f)
    }
}

/// A configuration or profile value that failed validation, with its dotted key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: {}", .problem.for_key(.key))]
pub struct ConfigError {
    /// The dotted key, e.g. `mapping.theta_ft_deg`.
    pub key: &'static str,
    /// What is wrong with it.
    pub problem: Problem,
}

pub(crate) fn range(key: &'static str, expected: &'static str, found: f64) -> ConfigError {
    ConfigError {
        key,
        problem: Problem::Range { expected, found },
    }
}

pub(crate) fn check(
    ok: bool,
    key: &'static str,
    expected: &'static str,
    found: f64,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(range(key, expected, found))
    }
}

/// [`check`] for element `index` of the array at `key`.
pub(crate) fn check_element(
    ok: bool,
    key: &'static str,
    index: usize,
    expected: &'static str,
    found: f64,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError {
            key,
            problem: Problem::Element {
                index,
                expected,
                found,
            },
        })
    }
}

pub(crate) fn positive(key: &'static str, v: f64) -> Result<(), ConfigError> {
    check(v.is_finite() && v > 0.0, key, "a finite number > 0", v)
}

/// Checks that `values` strictly increase by at least `min_step`; a strictly decreasing array is
/// reported as [`Problem::Mirrored`].
pub(crate) fn increasing(
    key: &'static str,
    values: &[f64],
    min_step: f64,
) -> Result<(), ConfigError> {
    for (i, v) in values.iter().enumerate() {
        check_element(v.is_finite(), key, i, "a finite number", *v)?;
    }
    if values.len() >= 2 && values.windows(2).all(|w| w[1] < w[0]) {
        return Err(ConfigError {
            key,
            problem: Problem::Mirrored,
        });
    }
    for i in 1..values.len() {
        let (previous, value) = (values[i - 1], values[i]);
        if !(value - previous >= min_step && value > previous) {
            return Err(ConfigError {
                key,
                problem: Problem::NotIncreasing {
                    index: i,
                    min_step,
                    previous,
                    value,
                },
            });
        }
    }
    Ok(())
}

/// `[fsr]`: the pressure array.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct FsrSection {
    /// Normalised sensor locations `s_i`, strictly increasing (2 to 16 sensors).
    pub locations: Channels,
    /// Divider supply voltage `V_s` (V).
    pub supply_voltage: f64,
    /// Divider measuring resistor `R_m` (Ω).
    pub divider_resistor_ohm: f64,
    /// Contact threshold on `Σ λ_i` (µS).
    pub contact_threshold_us: f64,
    /// Readings at or above this fraction of `supply_voltage` count as saturated (SAF-5).
    pub saturation_fraction: f64,
    /// `[fsr.offset_tracking]`: drift-free offsets (off by default).
    pub offset_tracking: OffsetTrackingSection,
}

impl Default for FsrSection {
    fn default() -> Self {
        FsrSection {
            locations: Channels::from_slice(&[-1.0, -0.5, 0.0, 0.5, 1.0]).unwrap_or_default(),
            supply_voltage: 5.0,
            divider_resistor_ohm: 10_000.0,
            contact_threshold_us: 5.0,
            saturation_fraction: 0.995,
            offset_tracking: OffsetTrackingSection::default(),
        }
    }
}

/// `[fsr.offset_tracking]`: the FSR offsets follow slow drift (creep) while the rider rests.
///
/// While the device is `armed` and at rest, with `θ_b` in the dead zone and every channel's
/// reading steady (standard deviation at most `max_sd_us`) for `quiet_s`, the offsets move
/// `gain` of the way toward the mean reading of that time, never further than the bound
/// `max(max_shift_us, max_shift_fraction · G0_i)` from the calibrated offset `G0_i`. A reading
/// beyond its bound is not followed: after three such resting stretches in a row the controller
/// asks for a new neutral calibration instead.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct OffsetTrackingSection {
    /// Whether the offsets follow drift.
    pub enabled: bool,
    /// How long the rider must rest, steady, before one adjustment (s).
    pub quiet_s: f64,
    /// The largest standard deviation of a channel over that time that counts as steady (µS).
    pub max_sd_us: f64,
    /// Fraction of the way toward the resting reading that one adjustment moves, in `(0, 1]`.
    pub gain: f64,
    /// Bound on an offset's distance from its calibrated value, as a fraction of that value.
    pub max_shift_fraction: f64,
    /// Smallest bound (µS), for channels whose calibrated offset is near zero.
    pub max_shift_us: f64,
}

impl Default for OffsetTrackingSection {
    fn default() -> Self {
        OffsetTrackingSection {
            enabled: false,
            quiet_s: 5.0,
            max_sd_us: 1.0,
            gain: 0.5,
            max_shift_fraction: 0.4,
            max_shift_us: 1.0,
        }
    }
}

/// `[imu]`: how the bending angle is read.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct ImuSection {
    /// Lateral axis of the bar IMU.
    pub bend_axis: Axis,
    /// `1.0` or `−1.0`, so forward bending reads positive.
    pub bend_sign: f64,
}

impl Default for ImuSection {
    fn default() -> Self {
        ImuSection {
            bend_axis: Axis::Y,
            bend_sign: 1.0,
        }
    }
}

/// `[mapping]`: `P(θ_b)`, weights and the command.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
#[allow(missing_docs)]
pub struct MappingSection {
    pub theta_ft_deg: f64,
    pub theta_fm_default_deg: f64,
    pub theta_fst_deg: f64,
    pub theta_bt_deg: f64,
    pub theta_bm_deg: f64,
    pub theta_bst_deg: f64,
    /// Parabola ratio `κ` (the paper's `k_s`), in `(0, 1]`.
    pub parabola_ratio: f64,
    /// `W_v^b`, the backward weight, in `[−1, 0)`.
    pub backward_weight: f64,
    pub v_max_mps: f64,
    pub w_max_radps: f64,
    pub smoothing: SmoothingMode,
    pub smoothing_tau_s: f64,
    /// A small angular command while reversing (off by default, as in the paper).
    pub backward_turning: bool,
    /// The largest angular speed while reversing (rad/s), at most `w_max_radps`.
    pub backward_turn_max_radps: f64,
    /// How long the button must be held to select the next drive profile (s).
    pub drive_profile_hold_s: f64,
    /// `[mapping.one_euro]`: the One Euro filter of `smoothing = "one_euro"`.
    pub one_euro: OneEuroSection,
    /// `[mapping.stop_assist]`: faster falling edge and an exact zero in the dead zone.
    pub stop_assist: StopAssistSection,
    /// `[[mapping.drive_profiles]]`: named speed and acceleration sets; none by default.
    pub drive_profiles: heapless::Vec<DriveProfileSection, MAX_DRIVE_PROFILES>,
}

/// Most drive profiles a configuration may list.
pub const MAX_DRIVE_PROFILES: usize = 8;

/// Longest drive profile name (characters).
pub const MAX_PROFILE_NAME: usize = 24;

/// Shortest hold (s) that may select a drive profile: well clear of a long press (0.5 s).
pub const MIN_DRIVE_PROFILE_HOLD_S: f64 = 1.5;

/// `[mapping.one_euro]`: the One Euro filter (Casiez et al., CHI 2012) on `θ_b` and `δ`.
///
/// The cutoff is `min_cutoff_hz + beta · |rate|`, the rate low-passed at `d_cutoff_hz`; `θ_b`
/// enters in units of `theta_fm_default_deg` and `δ` in sensor-location units, so one `beta`
/// serves both. Tune with the rider still first: lower `min_cutoff_hz` until the jitter at rest
/// is acceptable; then raise `beta` until quick leans no longer lag.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct OneEuroSection {
    /// Cutoff at rest (Hz): lower removes more jitter and adds delay to slow movements.
    pub min_cutoff_hz: f64,
    /// Cutoff increase per unit of rate (Hz per unit/s): higher follows quick movements sooner.
    pub beta: f64,
    /// Cutoff of the rate estimate (Hz).
    pub d_cutoff_hz: f64,
}

impl Default for OneEuroSection {
    fn default() -> Self {
        OneEuroSection {
            min_cutoff_hz: 1.0,
            beta: 5.0,
            d_cutoff_hz: 1.0,
        }
    }
}

/// `[mapping.stop_assist]`: when the demanded magnitude falls below `fall_threshold` of the
/// command, the EMA follows with `fall_tau_s` instead of `smoothing_tau_s`; once `θ_b` has
/// stayed in the dead zone for `zero_after_s`, the smoothed command is exactly zero. The
/// supervisor's deceleration limits still act last.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct StopAssistSection {
    /// Whether the stop assist acts.
    pub enabled: bool,
    /// Time constant of a falling magnitude (s), at most `smoothing_tau_s`.
    pub fall_tau_s: f64,
    /// Time in the dead zone after which the smoothed command is zero (s).
    pub zero_after_s: f64,
    /// The fast fall acts when the demanded magnitude is below this fraction of the command's,
    /// in `(0, 1]`; smaller decreases are corrections and keep `smoothing_tau_s`. At 1 every
    /// decrease is followed fast, which biases a fluctuating demand low (slower spins).
    pub fall_threshold: f64,
}

impl Default for StopAssistSection {
    fn default() -> Self {
        StopAssistSection {
            enabled: false,
            fall_tau_s: 0.015,
            zero_after_s: 0.05,
            fall_threshold: 1.0,
        }
    }
}

/// One `[[mapping.drive_profiles]]` entry: a named speed and acceleration set, never above the
/// device's own `mapping.v_max_mps`, `mapping.w_max_radps` and `safety.max_accel_mps2`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct DriveProfileSection {
    /// The name the cue and the log show, e.g. `"indoor"`.
    pub name: heapless::String<MAX_PROFILE_NAME>,
    /// Top linear speed (m/s).
    pub v_max_mps: f64,
    /// Top angular speed (rad/s).
    pub w_max_radps: f64,
    /// Linear acceleration limit (m/s²).
    pub max_accel_mps2: f64,
}

impl Default for MappingSection {
    fn default() -> Self {
        MappingSection {
            theta_ft_deg: 3.0,
            theta_fm_default_deg: 25.0,
            theta_fst_deg: 40.0,
            theta_bt_deg: -3.0,
            theta_bm_deg: -12.0,
            theta_bst_deg: -20.0,
            parabola_ratio: 0.75,
            backward_weight: -0.8,
            v_max_mps: 1.0,
            w_max_radps: 1.0,
            smoothing: SmoothingMode::Ema,
            smoothing_tau_s: 0.0949,
            backward_turning: false,
            backward_turn_max_radps: 0.3,
            drive_profile_hold_s: 3.0,
            one_euro: OneEuroSection::default(),
            stop_assist: StopAssistSection::default(),
            drive_profiles: heapless::Vec::new(),
        }
    }
}

/// `[safety]`: the supervisor's limits (SPEC §3).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
#[allow(missing_docs)]
pub struct SafetySection {
    pub arm_time_s: f64,
    pub fsr_timeout_s: f64,
    pub imu_timeout_s: f64,
    pub fall_angle_deg: f64,
    pub fall_rate_deg_s: f64,
    /// SAF-3: the bending rate is measured over at least this much arrival time (s).
    pub fall_rate_window_s: f64,
    pub max_accel_mps2: f64,
    pub max_decel_mps2: f64,
    pub stop_decel_mps2: f64,
    pub max_angular_accel_radps2: f64,
    pub max_dt_s: f64,
    /// SAF-10: this many overruns in a row trigger SAF-4.
    pub max_consecutive_overruns: u32,
}

impl Default for SafetySection {
    fn default() -> Self {
        SafetySection {
            arm_time_s: 1.0,
            fsr_timeout_s: 0.05,
            imu_timeout_s: 0.10,
            fall_angle_deg: 60.0,
            fall_rate_deg_s: 200.0,
            fall_rate_window_s: crate::rate::RATE_WINDOW_S,
            max_accel_mps2: 1.0,
            max_decel_mps2: 2.0,
            stop_decel_mps2: 1.5,
            max_angular_accel_radps2: 2.0,
            max_dt_s: 0.05,
            max_consecutive_overruns: 3,
        }
    }
}

/// `[loop]`: the control rate.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct LoopSection {
    /// Control loop rate (Hz).
    pub rate_hz: f64,
}

impl Default for LoopSection {
    fn default() -> Self {
        LoopSection { rate_hz: 100.0 }
    }
}

/// `[joystick]`: the baseline interface used in comparisons.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct JoystickSection {
    /// Deadzone as a fraction of full deflection, in `[0, 0.5]`.
    pub deadzone: f64,
    /// Gate shape, `"circle"` or `"square"`.
    pub gate: Gate,
}

impl Default for JoystickSection {
    fn default() -> Self {
        JoystickSection {
            deadzone: 0.05,
            gate: Gate::Circle,
        }
    }
}

/// `[shared_control]`: the obstacle-aware correction of the rider's command (issue 20; see
/// [`crate::shared_control`]). Off by default; any other mode needs a range scan on every
/// step's inputs no older than `scan_timeout_s`, or the device stops (SAF-12).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SharedControlSection {
    /// `"off"`, `"limit"` or `"redirect"`.
    pub mode: crate::shared_control::Mode,
    /// Horizon `τ` (s); 1.5 as RDS's Qolo configuration (`rds_tau`).
    pub horizon_s: f64,
    /// Margin kept around the outline (m); 0.05 as RDS's `rds_delta`.
    pub margin_m: f64,
    /// A scan older than this, or none yet, is a controlled stop (SAF-12) (s).
    pub scan_timeout_s: f64,
    /// Front edge of the outline, ahead of the axle (m).
    pub front_m: f64,
    /// Rear edge of the outline, behind the axle (m, negative).
    pub rear_m: f64,
    /// Half the outline's width (m).
    pub half_width_m: f64,
    /// Time for the allowed fraction of the rider's speed to rise from 0 back to 1 (s).
    pub release_s: f64,
    /// `redirect`: how far `ω` may leave the rider's range per unit of speed (rad/m).
    pub turn_change_rad_per_m: f64,
}

impl Default for SharedControlSection {
    fn default() -> Self {
        let c = crate::shared_control::SharedControlConfig::default();
        SharedControlSection {
            mode: c.mode,
            horizon_s: c.horizon_s,
            margin_m: c.footprint.margin_m,
            scan_timeout_s: c.scan_timeout_s,
            front_m: c.footprint.front_m,
            rear_m: c.footprint.rear_m,
            half_width_m: c.footprint.half_width_m,
            release_s: c.release_s,
            turn_change_rad_per_m: c.turn_change_rad_per_m,
        }
    }
}

impl SharedControlSection {
    /// The stage's configuration, checked (errors name the key).
    pub fn validate(&self) -> Result<crate::shared_control::SharedControlConfig, ConfigError> {
        let c = crate::shared_control::SharedControlConfig {
            mode: self.mode,
            horizon_s: self.horizon_s,
            footprint: crate::shared_control::Footprint {
                front_m: self.front_m,
                rear_m: self.rear_m,
                half_width_m: self.half_width_m,
                margin_m: self.margin_m,
            },
            scan_timeout_s: self.scan_timeout_s,
            release_s: self.release_s,
            turn_change_rad_per_m: self.turn_change_rad_per_m,
        };
        c.validate()?;
        Ok(c)
    }
}

/// The whole `torso.toml`. Every section and key is optional and defaults to SPEC §6.
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
#[allow(missing_docs)]
pub struct DeviceConfig {
    pub fsr: FsrSection,
    pub imu: ImuSection,
    pub mapping: MappingSection,
    pub safety: SafetySection,
    #[cfg_attr(feature = "serde", serde(rename = "loop"))]
    pub control_loop: LoopSection,
    pub joystick: JoystickSection,
    pub shared_control: SharedControlSection,
}

/// The supervisor's limits in SI units (angles in radians).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct SafetyLimits {
    pub arm_time_s: f64,
    pub fsr_timeout_s: f64,
    pub imu_timeout_s: f64,
    pub fall_angle_rad: f64,
    pub fall_rate_radps: f64,
    /// The bending rate's shortest window (s).
    pub fall_rate_window_s: f64,
    pub max_accel_mps2: f64,
    pub max_decel_mps2: f64,
    pub stop_decel_mps2: f64,
    pub max_angular_accel_radps2: f64,
    pub max_dt_s: f64,
    pub max_consecutive_overruns: u32,
}

/// The stop assist in force (see [`StopAssistSection`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopAssist {
    /// Time constant of a falling magnitude (s).
    pub fall_tau_s: f64,
    /// Time in the dead zone after which the smoothed command is zero (s).
    pub zero_after_s: f64,
    /// Fraction of the command below which a falling demand is a stop.
    pub fall_threshold: f64,
}

/// A drive profile in force (see [`DriveProfileSection`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DriveProfile {
    /// Its name.
    pub name: heapless::String<MAX_PROFILE_NAME>,
    /// Top linear speed (m/s).
    pub v_max: f64,
    /// Top angular speed (rad/s).
    pub w_max: f64,
    /// Linear acceleration limit (m/s²).
    pub max_accel_mps2: f64,
}

/// Offset tracking in force (see [`OffsetTrackingSection`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)]
pub struct OffsetTracking {
    pub quiet_s: f64,
    pub max_sd_us: f64,
    pub gain: f64,
    pub max_shift_fraction: f64,
    pub max_shift_us: f64,
}

impl OffsetTracking {
    /// How far (µS) an offset may move from its calibrated value `g0`.
    pub fn bound_us(&self, g0: f64) -> f64 {
        self.max_shift_us
            .max(self.max_shift_fraction * libm::fabs(g0))
    }
}

/// A validated device configuration in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Device {
    /// Sensor locations `s_i`.
    pub locations: Channels,
    /// The FSR divider.
    pub divider: Divider,
    /// Contact threshold on `Σ λ_i` (µS).
    pub contact_threshold_us: f64,
    /// How `θ_b` is read from the IMUs.
    pub bend: BendGeometry,
    /// The fixed thresholds of `P(θ_b)` (radians).
    pub thresholds: Thresholds,
    /// `θ_FM_d` (radians).
    pub theta_fm_default: f64,
    /// Parabola ratio `κ`.
    pub kappa: f64,
    /// `W_v^b`.
    pub backward_weight: f64,
    /// `v_m` (m/s).
    pub v_max: f64,
    /// `w_m` (rad/s).
    pub w_max: f64,
    /// Smoothing filter.
    pub smoothing: SmoothingMode,
    /// Smoothing time constant (s).
    pub smoothing_tau_s: f64,
    /// The One Euro filter's parameters (used with [`SmoothingMode::OneEuro`]).
    pub one_euro: OneEuroParams,
    /// The stop assist, when enabled.
    pub stop_assist: Option<StopAssist>,
    /// The largest angular speed while reversing (rad/s), when backward turning is enabled.
    pub backward_turn_max_radps: Option<f64>,
    /// The drive profiles (empty: the device's own limits, as in the paper).
    pub drive_profiles: heapless::Vec<DriveProfile, MAX_DRIVE_PROFILES>,
    /// Button hold that selects the next drive profile (s).
    pub drive_profile_hold_s: f64,
    /// Offset tracking, when enabled.
    pub offset_tracking: Option<OffsetTracking>,
    /// Supervisor limits.
    pub safety: SafetyLimits,
    /// Loop rate (Hz).
    pub rate_hz: f64,
    /// The joystick baseline with the same speed limits.
    pub joystick: Joystick,
    /// The obstacle-aware correction (`[shared_control]`; mode off by default).
    pub shared_control: crate::shared_control::SharedControlConfig,
}

impl Device {
    /// The number of FSR channels.
    pub fn fsr_count(&self) -> usize {
        self.locations.len()
    }
}

/// One threshold of `P(θ_b)`: its key, symbol, value and default.
#[derive(Clone, Copy)]
struct Threshold {
    key: &'static str,
    symbol: &'static str,
    value: f64,
    default: f64,
}

/// Checks the thresholds' range, sign (backward ones below 0, forward ones above) and order
/// `θ_BST < θ_BM < θ_BT < 0 < θ_FT < θ_FM_d < θ_FST`.
///
/// When two neighbours are out of order, the key blamed is the one whose value differs from its
/// default (`defaults`): that is the one the user changed. If both (or neither) differ, the upper
/// key is blamed. The message always names both keys.
fn check_thresholds(m: &MappingSection, defaults: &MappingSection) -> Result<(), ConfigError> {
    let t = |key, symbol, value, default| Threshold {
        key,
        symbol,
        value,
        default,
    };
    let d = defaults;
    let backward = [
        t(
            "mapping.theta_bst_deg",
            "θ_BST",
            m.theta_bst_deg,
            d.theta_bst_deg,
        ),
        t(
            "mapping.theta_bm_deg",
            "θ_BM",
            m.theta_bm_deg,
            d.theta_bm_deg,
        ),
        t(
            "mapping.theta_bt_deg",
            "θ_BT",
            m.theta_bt_deg,
            d.theta_bt_deg,
        ),
    ];
    let forward = [
        t(
            "mapping.theta_ft_deg",
            "θ_FT",
            m.theta_ft_deg,
            d.theta_ft_deg,
        ),
        t(
            "mapping.theta_fm_default_deg",
            "θ_FM_d",
            m.theta_fm_default_deg,
            d.theta_fm_default_deg,
        ),
        t(
            "mapping.theta_fst_deg",
            "θ_FST",
            m.theta_fst_deg,
            d.theta_fst_deg,
        ),
    ];
    for (side, negative) in [(&backward, true), (&forward, false)] {
        for th in side {
            check(
                th.value.is_finite() && th.value.abs() < 90.0,
                th.key,
                "a finite angle in (-90, 90) degrees",
                th.value,
            )?;
            let ok = if negative {
                th.value < 0.0
            } else {
                th.value > 0.0
            };
            if !ok {
                return Err(ConfigError {
                    key: th.key,
                    problem: Problem::Sign {
                        symbol: th.symbol,
                        negative,
                        found: th.value,
                    },
                });
            }
        }
    }
    for side in [&backward[..], &forward[..]] {
        for w in side.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            if hi.value > lo.value {
                continue;
            }
            let lo_changed = lo.value != lo.default;
            let hi_changed = hi.value != hi.default;
            let problem = if lo_changed && !hi_changed {
                ConfigError {
                    key: lo.key,
                    problem: Problem::Order {
                        below: true,
                        other: hi.key,
                        bound: hi.value,
                        found: lo.value,
                    },
                }
            } else {
                ConfigError {
                    key: hi.key,
                    problem: Problem::Order {
                        below: false,
                        other: lo.key,
                        bound: lo.value,
                        found: hi.value,
                    },
                }
            };
            return Err(problem);
        }
    }
    Ok(())
}

impl DeviceConfig {
    /// Checks every value and converts to SI. The first problem found is returned, naming its key.
    pub fn validate(&self) -> Result<Device, ConfigError> {
        let f = &self.fsr;
        let n = f.locations.len();
        if !(2..=MAX_FSRS).contains(&n) {
            return Err(ConfigError {
                key: "fsr.locations",
                problem: Problem::Length {
                    expected: "2 to 16 sensor locations",
                    found: n,
                },
            });
        }
        increasing("fsr.locations", &f.locations, 1e-6)?;
        positive("fsr.supply_voltage", f.supply_voltage)?;
        positive("fsr.divider_resistor_ohm", f.divider_resistor_ohm)?;
        positive("fsr.contact_threshold_us", f.contact_threshold_us)?;
        check(
            f.saturation_fraction.is_finite()
                && f.saturation_fraction >= 0.5
                && f.saturation_fraction <= 1.0,
            "fsr.saturation_fraction",
            "a fraction in [0.5, 1]",
            f.saturation_fraction,
        )?;

        let i = &self.imu;
        check(
            i.bend_sign == 1.0 || i.bend_sign == -1.0,
            "imu.bend_sign",
            "1.0 or -1.0",
            i.bend_sign,
        )?;

        let m = &self.mapping;
        check_thresholds(m, &MappingSection::default())?;
        // The ramps out of the dead zone: at least as wide as a profile's forward ramp may be
        // (crate::profile::MIN_FORWARD_RAMP_DEG), or bending becomes an on/off switch.
        check(
            m.theta_bt_deg - m.theta_bm_deg >= crate::profile::MIN_FORWARD_RAMP_DEG,
            "mapping.theta_bm_deg",
            "an angle at least 5 below `mapping.theta_bt_deg` (a narrower backward ramp makes \
             leaning back an on/off switch for full reverse)",
            m.theta_bm_deg,
        )?;
        check(
            m.theta_fm_default_deg - m.theta_ft_deg >= crate::profile::MIN_FORWARD_RAMP_DEG,
            "mapping.theta_fm_default_deg",
            "an angle at least 5 above `mapping.theta_ft_deg` (the forward ramp)",
            m.theta_fm_default_deg,
        )?;
        check(
            m.parabola_ratio.is_finite() && m.parabola_ratio > 0.0 && m.parabola_ratio <= 1.0,
            "mapping.parabola_ratio",
            "a number in (0, 1]",
            m.parabola_ratio,
        )?;
        check(
            m.backward_weight.is_finite() && m.backward_weight >= -1.0 && m.backward_weight < 0.0,
            "mapping.backward_weight",
            "a number in [-1, 0)",
            m.backward_weight,
        )?;
        check(
            m.v_max_mps.is_finite() && m.v_max_mps > 0.0 && m.v_max_mps <= 4.2,
            "mapping.v_max_mps",
            "a speed in (0, 4.2] m/s (15 km/h, the ISO 7176 wheelchair limit)",
            m.v_max_mps,
        )?;
        check(
            m.w_max_radps.is_finite() && m.w_max_radps > 0.0 && m.w_max_radps <= 10.0,
            "mapping.w_max_radps",
            "a turn rate in (0, 10] rad/s",
            m.w_max_radps,
        )?;
        positive("mapping.smoothing_tau_s", m.smoothing_tau_s)?;
        check(
            m.backward_turn_max_radps.is_finite()
                && m.backward_turn_max_radps > 0.0
                && m.backward_turn_max_radps <= m.w_max_radps,
            "mapping.backward_turn_max_radps",
            "a turn rate in (0, mapping.w_max_radps]",
            m.backward_turn_max_radps,
        )?;
        check(
            m.drive_profile_hold_s.is_finite()
                && m.drive_profile_hold_s >= MIN_DRIVE_PROFILE_HOLD_S
                && m.drive_profile_hold_s <= 10.0,
            "mapping.drive_profile_hold_s",
            "a hold from 1.5 to 10 s (well clear of the 0.5 s long press)",
            m.drive_profile_hold_s,
        )?;
        let e = &m.one_euro;
        check(
            e.min_cutoff_hz.is_finite() && e.min_cutoff_hz > 0.0 && e.min_cutoff_hz <= 50.0,
            "mapping.one_euro.min_cutoff_hz",
            "a cutoff in (0, 50] Hz",
            e.min_cutoff_hz,
        )?;
        check(
            e.beta.is_finite() && e.beta >= 0.0 && e.beta <= 1000.0,
            "mapping.one_euro.beta",
            "a number in [0, 1000]",
            e.beta,
        )?;
        check(
            e.d_cutoff_hz.is_finite() && e.d_cutoff_hz > 0.0 && e.d_cutoff_hz <= 50.0,
            "mapping.one_euro.d_cutoff_hz",
            "a cutoff in (0, 50] Hz",
            e.d_cutoff_hz,
        )?;
        let a = &m.stop_assist;
        check(
            a.fall_tau_s.is_finite() && a.fall_tau_s > 0.0 && a.fall_tau_s <= m.smoothing_tau_s,
            "mapping.stop_assist.fall_tau_s",
            "a time constant in (0, mapping.smoothing_tau_s] (the fall is never slower than the rise)",
            a.fall_tau_s,
        )?;
        check(
            a.zero_after_s.is_finite() && a.zero_after_s >= 0.0 && a.zero_after_s <= 5.0,
            "mapping.stop_assist.zero_after_s",
            "a time from 0 to 5 s",
            a.zero_after_s,
        )?;
        check(
            a.fall_threshold.is_finite() && a.fall_threshold > 0.0 && a.fall_threshold <= 1.0,
            "mapping.stop_assist.fall_threshold",
            "a fraction in (0, 1]",
            a.fall_threshold,
        )?;

        let s = &self.safety;
        check(
            s.arm_time_s.is_finite() && (0.2..=10.0).contains(&s.arm_time_s),
            "safety.arm_time_s",
            "a hold of 0.2 to 10 s (shorter is no hold: SAF-1 and the re-arm after a stop rest on it)",
            s.arm_time_s,
        )?;
        for (key, timeout) in [
            ("safety.fsr_timeout_s", s.fsr_timeout_s),
            ("safety.imu_timeout_s", s.imu_timeout_s),
        ] {
            check(
                timeout.is_finite() && timeout > 0.0 && timeout < crate::timing::MAX_ADVANCE_S,
                key,
                "a time in (0, 1) s (a sensor silent for a second is long gone)",
                timeout,
            )?;
        }
        let bend_limit = m.theta_fst_deg.max(-m.theta_bst_deg);
        // Blame the key that moved: a safety threshold raised past the default fall angle.
        if s.fall_angle_deg == SafetySection::default().fall_angle_deg
            && s.fall_angle_deg <= bend_limit
        {
            return Err(if m.theta_fst_deg >= -m.theta_bst_deg {
                range(
                    "mapping.theta_fst_deg",
                    "an over-bend threshold inside `safety.fall_angle_deg` (60; a fall lies beyond \
                     the over-bend stop: lower this key, or raise safety.fall_angle_deg)",
                    m.theta_fst_deg,
                )
            } else {
                range(
                    "mapping.theta_bst_deg",
                    "an over-bend threshold inside `safety.fall_angle_deg` (-60; a fall lies beyond \
                     the over-bend stop: move this key towards 0, or raise safety.fall_angle_deg)",
                    m.theta_bst_deg,
                )
            });
        }
        check(
            s.fall_angle_deg.is_finite()
                && s.fall_angle_deg > bend_limit
                && s.fall_angle_deg <= 180.0,
            "safety.fall_angle_deg",
            "an angle beyond both safety thresholds (theta_fst_deg and -theta_bst_deg) and <= 180",
            s.fall_angle_deg,
        )?;
        positive("safety.fall_rate_deg_s", s.fall_rate_deg_s)?;
        check(
            s.fall_rate_window_s.is_finite()
                && (0.01..=0.05).contains(&s.fall_rate_window_s)
                && s.fall_rate_window_s <= s.imu_timeout_s,
            "safety.fall_rate_window_s",
            "a time in [0.01, 0.05] s and no longer than safety.imu_timeout_s (one to five IMU \
             samples at 100 Hz; on a steady link a fall's rate is judged within two windows)",
            s.fall_rate_window_s,
        )?;
        // A standing rider: beyond about 0.3 g forward and 0.5 g braking they cannot hold on.
        check(
            s.max_accel_mps2.is_finite() && s.max_accel_mps2 > 0.0 && s.max_accel_mps2 <= 3.0,
            "safety.max_accel_mps2",
            "an acceleration in (0, 3] m/s² (about 0.3 g; a standing rider cannot hold more)",
            s.max_accel_mps2,
        )?;
        check(
            s.max_decel_mps2.is_finite() && s.max_decel_mps2 > 0.0 && s.max_decel_mps2 <= 5.0,
            "safety.max_decel_mps2",
            "a deceleration in (0, 5] m/s² (about 0.5 g)",
            s.max_decel_mps2,
        )?;
        positive("safety.stop_decel_mps2", s.stop_decel_mps2)?;
        check(
            s.stop_decel_mps2 <= s.max_decel_mps2,
            "safety.stop_decel_mps2",
            "a deceleration no greater than safety.max_decel_mps2",
            s.stop_decel_mps2,
        )?;
        check(
            s.max_angular_accel_radps2.is_finite()
                && s.max_angular_accel_radps2 > 0.0
                && s.max_angular_accel_radps2 <= 20.0,
            "safety.max_angular_accel_radps2",
            "an angular acceleration in (0, 20] rad/s²",
            s.max_angular_accel_radps2,
        )?;
        positive("safety.max_dt_s", s.max_dt_s)?;
        check(
            s.max_dt_s <= s.fsr_timeout_s.min(s.imu_timeout_s),
            "safety.max_dt_s",
            "a step no longer than the shortest input timeout (safety.fsr_timeout_s, \
             safety.imu_timeout_s): a longer step is a stale input, and the acceleration limit \
             times it would be a jump",
            s.max_dt_s,
        )?;
        check(
            (1..=1000).contains(&s.max_consecutive_overruns),
            "safety.max_consecutive_overruns",
            "a whole number from 1 to 1000",
            f64::from(s.max_consecutive_overruns),
        )?;

        let l = &self.control_loop;
        check(
            l.rate_hz.is_finite() && l.rate_hz > 0.0 && l.rate_hz <= MAX_RATE_HZ,
            "loop.rate_hz",
            "a rate in (0, 400] Hz (the most torso run's loop keeps)",
            l.rate_hz,
        )?;
        // A sample that arrives just after a step is read at the next: a loop period longer
        // than half an input timeout reads fresh inputs as stale between two steps.
        check(
            2.0 / l.rate_hz <= s.fsr_timeout_s.min(s.imu_timeout_s) + 1e-9,
            "loop.rate_hz",
            "a rate whose period is at most half the shortest input timeout \
             (safety.fsr_timeout_s, safety.imu_timeout_s; 40 Hz with the defaults), or inputs \
             read as stale between two steps: raise loop.rate_hz, or the timeouts",
            l.rate_hz,
        )?;
        check(
            s.max_dt_s >= 2.0 / l.rate_hz - 1e-12,
            "safety.max_dt_s",
            "at least two loop periods (2 / loop.rate_hz): a step a little late is not yet an \
             overrun, or ordinary wake-up jitter would trip SAF-10 and then SAF-4",
            s.max_dt_s,
        )?;

        let mut drive_profiles = heapless::Vec::new();
        for (index, p) in m.drive_profiles.iter().enumerate() {
            let bad = |field, expected, found| ConfigError {
                key: "mapping.drive_profiles",
                problem: Problem::DriveProfile {
                    index,
                    field,
                    expected,
                    found,
                },
            };
            let name = p.name.trim();
            let name_problem = |same_as| ConfigError {
                key: "mapping.drive_profiles",
                problem: Problem::ProfileName {
                    index,
                    name: heapless::String::try_from(name).unwrap_or_default(),
                    same_as,
                },
            };
            if name.is_empty() {
                return Err(name_problem(None));
            }
            if let Some(first) = m.drive_profiles[..index]
                .iter()
                .position(|q| q.name.trim() == name)
            {
                return Err(name_problem(Some(first)));
            }
            if !(p.v_max_mps.is_finite() && p.v_max_mps > 0.0 && p.v_max_mps <= m.v_max_mps) {
                return Err(bad(
                    "v_max_mps",
                    "a speed in (0, mapping.v_max_mps]",
                    p.v_max_mps,
                ));
            }
            if !(p.w_max_radps.is_finite() && p.w_max_radps > 0.0 && p.w_max_radps <= m.w_max_radps)
            {
                return Err(bad(
                    "w_max_radps",
                    "a turn rate in (0, mapping.w_max_radps]",
                    p.w_max_radps,
                ));
            }
            if !(p.max_accel_mps2.is_finite()
                && p.max_accel_mps2 > 0.0
                && p.max_accel_mps2 <= s.max_accel_mps2)
            {
                return Err(bad(
                    "max_accel_mps2",
                    "an acceleration in (0, safety.max_accel_mps2]",
                    p.max_accel_mps2,
                ));
            }
            // Capacity is the same as the section's, so this never fails.
            let _ = drive_profiles.push(DriveProfile {
                name: p.name.clone(),
                v_max: p.v_max_mps,
                w_max: p.w_max_radps,
                max_accel_mps2: p.max_accel_mps2,
            });
        }

        let o = &f.offset_tracking;
        positive("fsr.offset_tracking.quiet_s", o.quiet_s)?;
        positive("fsr.offset_tracking.max_sd_us", o.max_sd_us)?;
        check(
            o.gain.is_finite() && o.gain > 0.0 && o.gain <= 1.0,
            "fsr.offset_tracking.gain",
            "a fraction in (0, 1]",
            o.gain,
        )?;
        check(
            o.max_shift_fraction.is_finite()
                && o.max_shift_fraction >= 0.0
                && o.max_shift_fraction <= 1.0,
            "fsr.offset_tracking.max_shift_fraction",
            "a fraction in [0, 1]",
            o.max_shift_fraction,
        )?;
        check(
            o.max_shift_us.is_finite() && o.max_shift_us >= 0.0 && o.max_shift_us <= 1000.0,
            "fsr.offset_tracking.max_shift_us",
            "a conductance from 0 to 1000 uS",
            o.max_shift_us,
        )?;

        let j = &self.joystick;
        check(
            j.deadzone.is_finite() && (0.0..=0.5).contains(&j.deadzone),
            "joystick.deadzone",
            "a fraction in [0, 0.5]",
            j.deadzone,
        )?;
        let shared_control = self.shared_control.validate()?;

        Ok(Device {
            locations: f.locations.clone(),
            divider: Divider {
                supply_voltage: f.supply_voltage,
                resistor_ohm: f.divider_resistor_ohm,
                saturation_fraction: f.saturation_fraction,
            },
            contact_threshold_us: f.contact_threshold_us,
            bend: BendGeometry {
                axis: i.bend_axis,
                sign: i.bend_sign,
            },
            thresholds: Thresholds {
                ft: rad_from_deg(m.theta_ft_deg),
                fst: rad_from_deg(m.theta_fst_deg),
                bt: rad_from_deg(m.theta_bt_deg),
                bm: rad_from_deg(m.theta_bm_deg),
                bst: rad_from_deg(m.theta_bst_deg),
            },
            theta_fm_default: rad_from_deg(m.theta_fm_default_deg),
            kappa: m.parabola_ratio,
            backward_weight: m.backward_weight,
            v_max: m.v_max_mps,
            w_max: m.w_max_radps,
            smoothing: m.smoothing,
            smoothing_tau_s: m.smoothing_tau_s,
            one_euro: OneEuroParams {
                min_cutoff_hz: m.one_euro.min_cutoff_hz,
                beta: m.one_euro.beta,
                d_cutoff_hz: m.one_euro.d_cutoff_hz,
            },
            stop_assist: m.stop_assist.enabled.then_some(StopAssist {
                fall_tau_s: m.stop_assist.fall_tau_s,
                zero_after_s: m.stop_assist.zero_after_s,
                fall_threshold: m.stop_assist.fall_threshold,
            }),
            backward_turn_max_radps: m.backward_turning.then_some(m.backward_turn_max_radps),
            drive_profiles,
            drive_profile_hold_s: m.drive_profile_hold_s,
            offset_tracking: o.enabled.then_some(OffsetTracking {
                quiet_s: o.quiet_s,
                max_sd_us: o.max_sd_us,
                gain: o.gain,
                max_shift_fraction: o.max_shift_fraction,
                max_shift_us: o.max_shift_us,
            }),
            safety: SafetyLimits {
                arm_time_s: s.arm_time_s,
                fsr_timeout_s: s.fsr_timeout_s,
                imu_timeout_s: s.imu_timeout_s,
                fall_angle_rad: rad_from_deg(s.fall_angle_deg),
                fall_rate_radps: rad_from_deg(s.fall_rate_deg_s),
                fall_rate_window_s: s.fall_rate_window_s,
                max_accel_mps2: s.max_accel_mps2,
                max_decel_mps2: s.max_decel_mps2,
                stop_decel_mps2: s.stop_decel_mps2,
                max_angular_accel_radps2: s.max_angular_accel_radps2,
                max_dt_s: s.max_dt_s,
                max_consecutive_overruns: s.max_consecutive_overruns,
            },
            rate_hz: l.rate_hz,
            joystick: Joystick {
                deadzone: j.deadzone,
                gate: j.gate,
                v_max: m.v_max_mps,
                w_max: m.w_max_radps,
            },
            shared_control,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::string::ToString;

    #[test]
    fn shared_control_values_are_checked_by_key() {
        use crate::shared_control::Mode;
        let d = DeviceConfig::default().validate().unwrap();
        assert_eq!(d.shared_control.mode, Mode::Off);
        assert_eq!(d.shared_control.horizon_s, 1.5);
        // The default footprint passes a 0.815 m door.
        assert!(d.shared_control.footprint.passable_width() < 0.815);
        type Edit = fn(&mut SharedControlSection);
        let cases: [(&str, Edit); 8] = [
            ("shared_control.horizon_s", |c| c.horizon_s = 0.0),
            ("shared_control.margin_m", |c| c.margin_m = -0.01),
            ("shared_control.scan_timeout_s", |c| {
                c.scan_timeout_s = f64::NAN
            }),
            ("shared_control.front_m", |c| c.front_m = -0.1),
            ("shared_control.rear_m", |c| c.rear_m = 0.1),
            ("shared_control.half_width_m", |c| c.half_width_m = 0.05),
            ("shared_control.release_s", |c| c.release_s = 9.0),
            ("shared_control.turn_change_rad_per_m", |c| {
                c.turn_change_rad_per_m = -1.0
            }),
        ];
        for (key, edit) in cases {
            let mut c = DeviceConfig::default();
            edit(&mut c.shared_control);
            let e = err(&c);
            assert_eq!(e.key, key);
            assert!(e.to_string().contains(key), "{e}");
        }
    }

    #[test]
    fn defaults_are_valid() {
        let d = DeviceConfig::default().validate().unwrap();
        assert_eq!(d.fsr_count(), 5);
        assert!((d.thresholds.fst - 40f64.to_radians()).abs() < 1e-15);
    }

    fn err(c: &DeviceConfig) -> ConfigError {
        c.validate().unwrap_err()
    }

    #[test]
    fn out_of_order_thresholds_blame_the_changed_key_and_name_both() {
        // theta_bm moved above the (default) theta_bt: theta_bm is blamed.
        let mut c = DeviceConfig::default();
        c.mapping.theta_bm_deg = -2.0;
        let e = err(&c);
        assert_eq!(e.key, "mapping.theta_bm_deg");
        let msg = e.to_string();
        assert!(
            msg.contains("expected an angle below `mapping.theta_bt_deg` (-3), found -2"),
            "{msg}"
        );
        // theta_bst raised above the (default) theta_bm: theta_bst is blamed, not theta_bm.
        let mut c = DeviceConfig::default();
        c.mapping.theta_bst_deg = -10.0;
        let e = err(&c);
        assert_eq!(e.key, "mapping.theta_bst_deg");
        assert!(
            e.to_string()
                .contains("below `mapping.theta_bm_deg` (-12), found -10"),
            "{e}"
        );
        let mut c = DeviceConfig::default();
        c.mapping.theta_fm_default_deg = 45.0;
        assert_eq!(err(&c).key, "mapping.theta_fm_default_deg");
        let mut c = DeviceConfig::default();
        c.mapping.theta_fst_deg = 10.0;
        let e = err(&c);
        assert_eq!(e.key, "mapping.theta_fst_deg");
        assert!(
            e.to_string()
                .contains("above `mapping.theta_fm_default_deg` (25)"),
            "{e}"
        );
        // Both changed: the upper key is blamed, and the message names the other.
        let mut c = DeviceConfig::default();
        c.mapping.theta_bst_deg = -10.0;
        c.mapping.theta_bm_deg = -11.0;
        let e = err(&c);
        assert_eq!(e.key, "mapping.theta_bm_deg");
        assert!(
            e.to_string().contains("`mapping.theta_bst_deg` (-10)"),
            "{e}"
        );
    }

    #[test]
    fn thresholds_on_the_wrong_side_of_zero_say_which_sign() {
        let mut c = DeviceConfig::default();
        c.mapping.theta_bt_deg = 3.0;
        let e = err(&c);
        assert_eq!(e.key, "mapping.theta_bt_deg");
        let msg = e.to_string();
        assert!(msg.contains("expected a negative angle"), "{msg}");
        assert!(msg.contains("θ_BT") && msg.ends_with("found 3"), "{msg}");
        let mut c = DeviceConfig::default();
        c.mapping.theta_bm_deg = 5.0;
        assert_eq!(err(&c).key, "mapping.theta_bm_deg");
        let mut c = DeviceConfig::default();
        c.mapping.theta_ft_deg = 0.0;
        let e = err(&c);
        assert_eq!(e.key, "mapping.theta_ft_deg");
        assert!(e.to_string().contains("expected a positive angle"), "{e}");
    }

    #[test]
    fn every_threshold_order_violation_is_caught() {
        // Swap each adjacent pair of the chain and expect a rejection.
        let base = DeviceConfig::default();
        for i in 0..5 {
            let mut c = base.clone();
            let mut vals = [
                c.mapping.theta_bst_deg,
                c.mapping.theta_bm_deg,
                c.mapping.theta_bt_deg,
                c.mapping.theta_ft_deg,
                c.mapping.theta_fm_default_deg,
                c.mapping.theta_fst_deg,
            ];
            vals.swap(i, i + 1);
            c.mapping.theta_bst_deg = vals[0];
            c.mapping.theta_bm_deg = vals[1];
            c.mapping.theta_bt_deg = vals[2];
            c.mapping.theta_ft_deg = vals[3];
            c.mapping.theta_fm_default_deg = vals[4];
            c.mapping.theta_fst_deg = vals[5];
            assert!(c.validate().is_err(), "swap {i}");
        }
    }

    #[test]
    fn locations_must_increase_and_mirrored_is_named() {
        let mut c = DeviceConfig::default();
        c.fsr.locations = Channels::from_slice(&[1.0, 0.5, 0.0, -0.5, -1.0]).unwrap();
        assert_eq!(err(&c).problem, Problem::Mirrored);
        c.fsr.locations = Channels::from_slice(&[-1.0, 0.5, 0.5, 1.0]).unwrap();
        let e = err(&c);
        assert!(matches!(e.problem, Problem::NotIncreasing { index: 2, .. }));
        assert!(
            e.to_string().contains(
                "locations[2] (FSR 3) = 0.5 must be greater than locations[1] (FSR 2) = 0.5"
            ),
            "{e}"
        );
        c.fsr.locations = Channels::from_slice(&[0.0]).unwrap();
        assert!(matches!(err(&c).problem, Problem::Length { found: 1, .. }));
    }

    #[test]
    fn range_checks_name_their_keys() {
        type Case = (&'static str, fn(&mut DeviceConfig));
        let cases: [Case; 11] = [
            ("mapping.parabola_ratio", |c| c.mapping.parabola_ratio = 1.5),
            ("safety.fall_rate_window_s", |c| {
                c.safety.fall_rate_window_s = 0.005
            }),
            ("safety.fall_rate_window_s", |c| {
                c.safety.fall_rate_window_s = f64::NAN
            }),
            ("safety.fall_rate_window_s", |c| {
                c.safety.fall_rate_window_s = 0.06
            }),
            ("mapping.backward_weight", |c| {
                c.mapping.backward_weight = 0.2
            }),
            ("mapping.v_max_mps", |c| c.mapping.v_max_mps = f64::NAN),
            ("imu.bend_sign", |c| c.imu.bend_sign = 0.5),
            ("fsr.contact_threshold_us", |c| {
                c.fsr.contact_threshold_us = 0.0
            }),
            ("safety.stop_decel_mps2", |c| c.safety.stop_decel_mps2 = 3.0),
            ("safety.fall_angle_deg", |c| c.safety.fall_angle_deg = 30.0),
            ("safety.max_dt_s", |c| c.safety.max_dt_s = 0.001),
        ];
        for (key, f) in cases {
            let mut c = DeviceConfig::default();
            f(&mut c);
            assert_eq!(err(&c).key, key);
        }
    }

    #[test]
    fn options_beyond_the_paper_are_off_by_default() {
        let d = DeviceConfig::default().validate().unwrap();
        assert_eq!(d.smoothing, SmoothingMode::Ema);
        assert_eq!(d.stop_assist, None);
        assert_eq!(d.backward_turn_max_radps, None);
        assert!(d.drive_profiles.is_empty());
        assert_eq!(d.offset_tracking, None);
    }

    #[test]
    fn new_keys_name_their_dotted_keys() {
        type Case = (&'static str, fn(&mut DeviceConfig));
        let cases: [Case; 13] = [
            ("mapping.backward_turn_max_radps", |c| {
                c.mapping.backward_turn_max_radps = 1.5
            }),
            ("mapping.drive_profile_hold_s", |c| {
                c.mapping.drive_profile_hold_s = 0.8
            }),
            ("mapping.one_euro.min_cutoff_hz", |c| {
                c.mapping.one_euro.min_cutoff_hz = 0.0
            }),
            ("mapping.one_euro.beta", |c| c.mapping.one_euro.beta = -1.0),
            ("mapping.one_euro.d_cutoff_hz", |c| {
                c.mapping.one_euro.d_cutoff_hz = f64::NAN
            }),
            ("mapping.stop_assist.fall_tau_s", |c| {
                c.mapping.stop_assist.fall_tau_s = 0.2
            }),
            ("mapping.stop_assist.zero_after_s", |c| {
                c.mapping.stop_assist.zero_after_s = -0.1
            }),
            ("fsr.offset_tracking.quiet_s", |c| {
                c.fsr.offset_tracking.quiet_s = 0.0
            }),
            ("fsr.offset_tracking.max_sd_us", |c| {
                c.fsr.offset_tracking.max_sd_us = f64::INFINITY
            }),
            ("fsr.offset_tracking.gain", |c| {
                c.fsr.offset_tracking.gain = 1.5
            }),
            ("fsr.offset_tracking.max_shift_fraction", |c| {
                c.fsr.offset_tracking.max_shift_fraction = 2.0
            }),
            ("fsr.offset_tracking.max_shift_us", |c| {
                c.fsr.offset_tracking.max_shift_us = -1.0
            }),
            ("mapping.drive_profiles", |c| {
                c.mapping
                    .drive_profiles
                    .push(DriveProfileSection {
                        name: "fast".try_into().unwrap(),
                        v_max_mps: 1.5,
                        w_max_radps: 1.0,
                        max_accel_mps2: 1.0,
                    })
                    .unwrap();
            }),
        ];
        for (key, f) in cases {
            let mut c = DeviceConfig::default();
            f(&mut c);
            assert_eq!(err(&c).key, key);
        }
    }

    #[test]
    fn drive_profiles_may_not_exceed_the_device_and_say_which_value() {
        let profile = |name: &str, v, w, a| DriveProfileSection {
            name: name.try_into().unwrap(),
            v_max_mps: v,
            w_max_radps: w,
            max_accel_mps2: a,
        };
        let mut c = DeviceConfig::default();
        c.mapping
            .drive_profiles
            .push(profile("indoor", 0.4, 0.5, 0.5))
            .unwrap();
        c.mapping
            .drive_profiles
            .push(profile("outdoor", 1.0, 1.0, 1.0))
            .unwrap();
        let d = c.validate().unwrap();
        assert_eq!(d.drive_profiles.len(), 2);
        assert_eq!(d.drive_profiles[0].v_max, 0.4);
        let cases = [
            (
                profile("x", 0.5, 1.2, 0.5),
                "drive_profiles[2].w_max_radps",
                "found 1.2",
            ),
            (
                profile("x", 0.5, 0.5, 1.5),
                "drive_profiles[2].max_accel_mps2",
                "found 1.5",
            ),
            (
                profile("x", 0.0, 0.5, 0.5),
                "drive_profiles[2].v_max_mps",
                "found 0",
            ),
            (
                profile("  ", 0.5, 0.5, 0.5),
                "drive_profiles[2].name: expected a name that is not blank",
                "found a blank one",
            ),
            (
                profile("indoor", 0.5, 0.5, 0.5),
                "drive_profiles[2].name = \"indoor\": expected a name no earlier profile has",
                "drive_profiles[0] is also called \"indoor\"",
            ),
        ];
        for (p, what, found) in cases {
            let mut c = c.clone();
            c.mapping.drive_profiles.push(p).unwrap();
            let e = err(&c);
            assert_eq!(e.key, "mapping.drive_profiles");
            let msg = e.to_string();
            assert!(msg.contains(what) && msg.contains(found), "{msg}");
        }
    }
}
