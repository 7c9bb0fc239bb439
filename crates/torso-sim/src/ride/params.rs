//! Every parameter of the ride simulation, with its default and where that default comes from.
//!
//! A world file (`ride.toml`) has the sections `[vehicle]`, `[course]`, `[fsr]`, `[imu]`,
//! `[rider]`, `[joystick_rider]`, `[torso_rider]`, `[tasks]` and `[faults]`; every key is
//! optional and defaults as documented here. Unknown keys are errors, and [`World::validate`]
//! names the dotted key of the first value out of range. Each field's doc says whether its
//! default is *sourced* (from the paper, the issue that specified the model, or a datasheet) or
//! *assumed* (a modelling choice of this project).

use serde::{Deserialize, Serialize};

/// A parameter out of range: the dotted key and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}`: expected {expected}, found {found}")]
pub struct ParamError {
    /// Dotted key, e.g. `course.radius_m`.
    pub key: String,
    /// What the value must be.
    pub expected: String,
    /// The value found.
    pub found: String,
}

/// The differential-drive device with its low-level velocity loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Low-level velocity loop: first-order lag (s). Sourced (issue 8).
    pub lag_s: f64,
    /// Dead time of the low-level loop (s). Sourced (issue 8).
    pub dead_time_s: f64,
    /// Linear slew limit of the wheels (m/s²). Sourced (Qolo code: 2.01 m/s²).
    pub max_accel_mps2: f64,
    /// Angular slew limit (rad/s²). Sourced (Qolo code: 7.35 rad/s²).
    pub max_angular_accel_radps2: f64,
    /// Distance between the wheels (m). Sourced (Qolo code: half-track 0.274 m).
    pub track_m: f64,
    /// Wheel radius (m). Sourced (Qolo code).
    pub wheel_radius_m: f64,
    /// Hardware top speed of a wheel (m/s). Sourced (1200 rpm / gear 12.64 · 0.152 m ≈ 1.51).
    pub top_speed_mps: f64,
    /// Mass with rider (kg). Sourced (issue 8); used for the tile shake's heave.
    pub mass_kg: f64,
    /// Wheelbase used for the pitch caused by a tile edge (m). Assumed.
    pub wheelbase_m: f64,
    /// Time constant of the tyres smoothing a tile edge (s). Assumed.
    pub tyre_tau_s: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            lag_s: 0.15,
            dead_time_s: 0.02,
            max_accel_mps2: 2.0,
            max_angular_accel_radps2: 7.35,
            track_m: 0.548,
            wheel_radius_m: 0.152,
            top_speed_mps: 1.51,
            mass_kg: 120.0,
            wheelbase_m: 0.5,
            tyre_tau_s: 0.02,
        }
    }
}

/// Which straight of the figure-8 carries the tiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TilesOn {
    /// The first straight (where the lap starts).
    Bottom,
    /// The middle straight (driven twice per lap).
    Middle,
    /// The last straight.
    Top,
    /// No tiles.
    None,
}

/// The figure-8 course: three straight lines and four half-circles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CourseParams {
    /// Length of each straight (m). Assumed: chosen so the joystick riders' fast set takes
    /// about the paper's 115 s (the paper gives no size).
    pub straight_m: f64,
    /// Radius of the half-circles (m); the straights are `2·radius` apart. Assumed.
    pub radius_m: f64,
    /// Laps per set. Sourced (paper: two trials).
    pub laps: u32,
    /// Which straight carries the tiles (`bottom`, `middle`, `top` or `none`). Assumed (the
    /// paper: "along a part of the path").
    pub tiles_on: TilesOn,
    /// Length of the tiled stretch, centred on that straight (m). Assumed.
    pub tiles_length_m: f64,
    /// Tile height (m). Sourced (paper: 0.5 cm).
    pub tile_height_m: f64,
    /// Tile length (m), followed by an equal gap. Sourced (paper: 30 cm; the gap is assumed).
    pub tile_length_m: f64,
    /// Spacing of the reference path's points (m). Assumed.
    pub point_spacing_m: f64,
}

impl Default for CourseParams {
    fn default() -> Self {
        CourseParams {
            straight_m: 7.82,
            radius_m: 1.5,
            laps: 2,
            tiles_on: TilesOn::Top,
            tiles_length_m: 4.0,
            tile_height_m: 0.005,
            tile_length_m: 0.3,
            point_spacing_m: 0.05,
        }
    }
}

/// The FSR array under the rider's trunk and its read-out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FsrParams {
    /// Conductance per newton on a sensor (µS/N). Assumed (order of the FSR 408 datasheet's
    /// conductance–force line).
    pub us_per_n: f64,
    /// Part-to-part sensitivity spread (fraction, uniform ±). Sourced (issue 8: ±6 %).
    pub sensitivity_spread: f64,
    /// Sample-to-sample repeatability (fraction, uniform ±). Sourced (issue 8: ±2 %).
    pub repeatability: f64,
    /// Hysteresis: the reading on unloading stays up to this fraction above loading. Sourced
    /// (issue 8: 10 %).
    pub hysteresis: f64,
    /// Creep per decade of time under load (fraction). Sourced (FSR datasheets: ~5 %/decade).
    pub creep_per_decade: f64,
    /// Whether creep is modelled.
    pub creep: bool,
    /// Width (standard deviation) of the trunk's pressure footprint, in sensor-span units (the
    /// span is `[-1, 1]`). Assumed.
    pub footprint_sigma: f64,
    /// Force on the support while relaxed and upright (N). Assumed.
    pub rest_force_n: f64,
    /// Extra force per degree of forward bending (N/°). Assumed.
    pub force_per_deg_n: f64,
    /// ADC noise on each divider voltage (V, standard deviation). Assumed (ADS1256: µV).
    pub adc_noise_v: f64,
}

impl Default for FsrParams {
    fn default() -> Self {
        FsrParams {
            us_per_n: 4.0,
            sensitivity_spread: 0.06,
            repeatability: 0.02,
            hysteresis: 0.10,
            creep_per_decade: 0.05,
            creep: true,
            footprint_sigma: 0.3,
            rest_force_n: 8.0,
            force_per_deg_n: 1.5,
            adc_noise_v: 1e-4,
        }
    }
}

/// The two IMUs and their Bluetooth link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuParams {
    /// Sample rate of each IMU (Hz). Assumed (LPMS-B2 streams up to 400 Hz).
    pub rate_hz: f64,
    /// Orientation white noise per axis (°, standard deviation). Assumed.
    pub noise_deg: f64,
    /// Random walk of the tilt bias (°/√s). Assumed.
    pub bias_walk_deg_per_sqrt_s: f64,
    /// Tilt error of the base IMU per m/s² of forward acceleration (°/(m/s²)), low-passed by
    /// the filter below. Assumed (an AHRS mistaking acceleration for tilt).
    pub tilt_error_deg_per_mps2: f64,
    /// Time constant of that tilt error (s). Assumed.
    pub tilt_error_tau_s: f64,
    /// Roll of the bar per unit of lateral COP (°), seen by the bar IMU. Assumed.
    pub roll_per_delta_deg: f64,
    /// Bluetooth latency (s). Sourced (issue 8: 20 ms).
    pub latency_s: f64,
    /// Extra latency, uniform in `[0, jitter]` (s); samples stay in order. Sourced (15 ms).
    pub jitter_s: f64,
    /// Probability that a sample is lost. Sourced (issue 8: 0.5 %).
    pub loss: f64,
    /// Mean time between link gaps (s); 0 turns gaps off. Assumed (issue 8: "occasional").
    pub gap_every_s: f64,
    /// Shortest gap (s). Sourced (issue 8: 50 ms).
    pub gap_min_s: f64,
    /// Longest gap (s). Sourced (issue 8: 100 ms).
    pub gap_max_s: f64,
}

impl Default for ImuParams {
    fn default() -> Self {
        ImuParams {
            rate_hz: 100.0,
            noise_deg: 0.1,
            bias_walk_deg_per_sqrt_s: 0.01,
            tilt_error_deg_per_mps2: 0.5,
            tilt_error_tau_s: 1.0,
            roll_per_delta_deg: 10.0,
            latency_s: 0.02,
            jitter_s: 0.015,
            loss: 0.005,
            gap_every_s: 120.0,
            gap_min_s: 0.05,
            gap_max_s: 0.10,
        }
    }
}

/// What every rider shares: the rider law (the same for both interfaces), the remnant, the
/// speed choice and the spread between riders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RiderParams {
    /// The range each rider's phase margin is drawn from, uniformly (°): the margin the rider
    /// keeps in the whole steering loop, which sets the gain through the crossover model
    /// `ω_c = (π/2 − PM − atan r)/τ_e`. Sourced (McRuer & Jex 1967, McRuer & Krendel 1974, as
    /// summarised in the project's notes: operators keep about 30–60° in the crossover region;
    /// not checked against a primary table). The lower half of that range is used because the
    /// margin here includes the outer loop's share.
    pub phase_margin_deg: [f64; 2],
    /// Crossover of the outer (lateral) loop as a fraction of the heading loop's. Sourced
    /// (successive loop closure at about half the inner crossover: Hess, Moore & Hubbard 2012,
    /// heading 1.0 and lateral 0.5 rad/s).
    pub lateral_crossover_ratio: f64,
    /// Corner of the near-point integral as a fraction of the heading crossover (0: none): the
    /// two-point steering model's integral term `k_I·θ_n` (Salvucci & Gray 2004), which trims a
    /// steady error away (a turn the interface makes tighter or wider than meant). Form
    /// sourced; value assumed.
    pub integral_ratio: f64,
    /// How far ahead the rider sees the path (s of travel): the far point of two-point
    /// steering, which bounds how early the curvature feed-forward acts. Sourced (Salvucci &
    /// Gray 2004 / Neumann & Deml 2011: 0.9 s; HVE driver preview 1 s).
    pub preview_s: f64,
    /// Steepest heading back toward the line the rider asks for (°). Assumed.
    pub heading_correction_max_deg: f64,
    /// The range each rider's decision interval is drawn from, uniformly (s): intermittent
    /// corrections, each decision held until the next; `[0, 0]` decides every control step.
    /// Sourced (the ACT-R driver model's attend-near, attend-far, steer cycle, Salvucci 2006:
    /// about 0.15–0.25 s).
    pub correction_interval_s: [f64; 2],
    /// Near-point angle below which, with the near and far points also steady, the rider makes
    /// no correction and steers by the far point only (rad). Sourced (the ACT-R driver model's
    /// "car stable" test, public code: 0.0625 rad); here the near-point angle is the heading
    /// error toward the correction's aim, `ψ_e − ψ_ref`.
    pub stable_near_rad: f64,
    /// Rate of the near- and far-point angles below which they count as steady (rad/s).
    /// Sourced (the same test: 0.031 rad/s).
    pub stable_rate_radps: f64,
    /// Remnant proportional to the motor output (the stick's deflection, the trunk's bend and
    /// lateral lean; fraction, standard deviation). Sourced (form: Harris & Wolpert 1998,
    /// signal-dependent noise; value: issue 8, 5 %).
    pub remnant_fraction: f64,
    /// Time constant of the remnant's colouring filter (s). Sourced (the TU Delft preview
    /// models' remnant filter `1/(0.23 s + 1)`, read in public code).
    pub remnant_tau_s: f64,
    /// Comfortable lateral acceleration (m/s²). Assumed.
    pub lateral_accel_mps2: f64,
    /// Comfortable braking the rider plans with (m/s²). Assumed.
    pub brake_mps2: f64,
    /// Half-width of the band around the line the rider tolerates (m). Assumed (half the
    /// paper's 0.75 m device size).
    pub tolerance_m: f64,
    /// Shortest time to leave that band the rider accepts while heading away from the line
    /// (s): the speed is lowered to keep it. Form sourced (constant time-to-line-crossing speed
    /// choice, van Winsum & Godthelp 1996); value assumed.
    pub tlc_s: f64,
    /// The rider never slows below this to correct (m/s). Assumed.
    pub min_speed_mps: f64,
    /// Speed of the slow laps (m/s). Assumed (the paper says "constant slow speed").
    pub slow_speed_mps: f64,
    /// "As fast as they can": the share of the interface's top speed riders aim for on the
    /// fast laps (times the rider's speed factor, at most 1). Assumed.
    pub fast_fraction: f64,
    /// Spread of time constants and delays between riders (fraction, uniform ±). Sourced (±20 %).
    pub tau_spread: f64,
    /// Spread of noise levels (fraction, uniform ±). Sourced (±30 %).
    pub noise_spread: f64,
    /// Spread of preferred speeds (fraction, uniform ±). Sourced (±10 %).
    pub speed_spread: f64,
    /// How wrong the rider's sense of where the device is relative to the path can be (m,
    /// standard deviation of a smooth lateral drift, a second-order Gauss–Markov process; the
    /// floor tape is under the device). Fitted to the paper's joystick cross error `A_e`.
    pub perception_sd_m: f64,
    /// Correlation time of that drift (s). Assumed.
    pub perception_tau_s: f64,
    /// Gain of the rider's correction on perceived speed: the rider asks for
    /// `want + gain·(want − actual)`, clamped to the interface. Assumed.
    pub speed_feedback: f64,
    /// Time the rider (or an assistant) takes to press reset after a latched fault (s). Assumed.
    pub reset_after_s: f64,
}

impl Default for RiderParams {
    fn default() -> Self {
        RiderParams {
            phase_margin_deg: [30.0, 50.0],
            lateral_crossover_ratio: 0.5,
            integral_ratio: 0.0,
            preview_s: 1.0,
            heading_correction_max_deg: 30.0,
            correction_interval_s: [0.15, 0.25],
            stable_near_rad: 0.0625,
            stable_rate_radps: 0.031,
            remnant_fraction: 0.05,
            remnant_tau_s: 0.23,
            lateral_accel_mps2: 0.8,
            brake_mps2: 0.8,
            tolerance_m: 0.375,
            tlc_s: 1.5,
            min_speed_mps: 0.15,
            slow_speed_mps: 0.4,
            fast_fraction: 0.92,
            tau_spread: 0.2,
            noise_spread: 0.3,
            speed_spread: 0.1,
            perception_sd_m: 0.111,
            perception_tau_s: 2.0,
            speed_feedback: 0.5,
            reset_after_s: 2.0,
        }
    }
}

/// The joystick rider's interface layer: the hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JoystickRiderParams {
    /// Visuomotor delay (s). Sourced (issue 8: 0.20 s).
    pub delay_s: f64,
    /// Neuromuscular natural frequency (rad/s). Sourced (issue 8: 10.5 rad/s).
    pub natural_radps: f64,
    /// Neuromuscular damping ratio. Sourced (issue 8: 0.25).
    pub damping: f64,
    /// Floor of the hand's remnant (fraction of full deflection, standard deviation). Assumed.
    pub remnant_floor: f64,
    /// Remnant multiplier while one hand carries an object (transfer task). Assumed.
    pub carrying_noise_factor: f64,
}

impl Default for JoystickRiderParams {
    fn default() -> Self {
        JoystickRiderParams {
            delay_s: 0.20,
            natural_radps: 10.5,
            damping: 0.25,
            remnant_floor: 0.01,
            carrying_noise_factor: 2.0,
        }
    }
}

/// The torso rider's interface layer and body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TorsoRiderParams {
    /// Delay from intent to trunk command (s). Sourced (issue 8: 0.30 s).
    pub delay_s: f64,
    /// Trunk lag (first order, s), on what the lean means (`v`, `w`). Sourced (issue 8: about
    /// 0.3 s).
    pub trunk_tau_s: f64,
    /// Largest bending rate the rider uses (°/s). Sourced (issue 8: near 90 °/s).
    pub max_lean_rate_deg_s: f64,
    /// Largest lateral rate of the pressure centre (span units per second). Assumed.
    pub max_lateral_rate: f64,
    /// Standard deviation of the rider's internal-model error in δ (span units), drawn once
    /// per rider. Assumed.
    pub delta_error_sd: f64,
    /// Sway of the bending angle: the floor of the trunk's remnant (°, standard deviation,
    /// coloured by `rider.remnant_tau_s`). Assumed.
    pub sway_theta_deg: f64,
    /// Sway of the pressure centre: the floor of the lateral lean's remnant (span units).
    /// Assumed.
    pub sway_delta: f64,
    /// Where the rider puts the trunk for the five calibration postures, as a fraction of the
    /// outermost sensor (SC..SCC at `-reach, -reach/2, 0, reach/2, reach`). Assumed.
    pub reach: f64,
    /// The rider's largest bend in the five postures, SC..SCC (°). Assumed (the forward value
    /// is the paper's `θ_FM_d`).
    pub max_bend_deg: [f64; 5],
    /// Bend beyond `θ_FM` the rider uses at full speed (°). Assumed.
    pub full_speed_margin_deg: f64,
    /// Below this turn weight `|W_w|` the rider leans in proportion from the forward band's
    /// centre instead of jumping across the no-turn band to its edge (the trunk moves
    /// continuously; a small turn is then partly lost in the band). Assumed.
    pub soft_turn: f64,
    /// Natural frequency of the trunk on the compliant bar under the rider's muscle tone
    /// (rad/s). Assumed.
    pub trunk_natural_radps: f64,
    /// Damping ratio of that trunk dynamics. Assumed.
    pub trunk_damping: f64,
    /// Upper-body mass (kg). Sourced (paper Appendix: 32.7 kg).
    pub upper_body_kg: f64,
    /// Height of the upper body's centre of mass above the pivot (m). Sourced (Appendix: 0.25).
    pub upper_body_l_m: f64,
}

impl Default for TorsoRiderParams {
    fn default() -> Self {
        TorsoRiderParams {
            delay_s: 0.30,
            trunk_tau_s: 0.30,
            max_lean_rate_deg_s: 90.0,
            max_lateral_rate: 3.0,
            delta_error_sd: 0.05,
            sway_theta_deg: 0.6,
            sway_delta: 0.03,
            reach: 0.95,
            max_bend_deg: [15.0, 20.0, 25.0, 20.0, 15.0],
            full_speed_margin_deg: 2.0,
            soft_turn: 0.05,
            trunk_natural_radps: 12.0,
            trunk_damping: 0.7,
            upper_body_kg: 32.7,
            upper_body_l_m: 0.25,
        }
    }
}

/// The three tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskParams {
    /// Pause between the slow and the fast set, the device at rest (s). Assumed.
    pub pause_s: f64,
    /// Run-out after the finish line, where the rider brakes (m). Assumed.
    pub runout_m: f64,
    /// Distance between the two tables of the transfer task (m). Assumed.
    pub table_distance_m: f64,
    /// Objects carried (the paper: a 5 kg box, 3 books, a bottle of water).
    pub objects: u32,
    /// Time spent standing at a table to pick up or put down an object (s). Assumed.
    pub handling_s: f64,
    /// Forward bend caused by reaching to a table (°, per rider ±50 %). Assumed.
    pub reach_bend_deg: f64,
    /// Lateral shift of the pressure centre when the head turns (span units). Assumed.
    pub head_turn_delta: f64,
    /// Mass of the heavy box (kg). Sourced (paper: 5 kg).
    pub box_kg: f64,
    /// Extra forward bend while carrying the box (° per kg). Assumed.
    pub box_bend_deg_per_kg: f64,
    /// Distance from the start to the stop line (m). Assumed.
    pub stop_line_m: f64,
    /// Stop trials per rider. Assumed.
    pub stop_trials: u32,
    /// Lateral offset of the stop task's line from where the device starts (m; left
    /// positive): 0, as in the paper; a disturbance the rider must correct (the stability
    /// tests use it).
    pub stop_offset_m: f64,
    /// Time the device must be at rest before a stop trial is scored (s). Assumed.
    pub settle_s: f64,
    /// Longest time a session may take before it is abandoned (s). Assumed.
    pub timeout_s: f64,
    /// Length of the drift task (s): laps until at least this much time is planned. Assumed
    /// (issue 11: 20 minutes).
    pub drift_duration_s: f64,
    /// Rest after each lap of the drift task, at the finish line (s). Assumed.
    pub drift_rest_s: f64,
}

impl Default for TaskParams {
    fn default() -> Self {
        TaskParams {
            pause_s: 5.0,
            runout_m: 2.0,
            table_distance_m: 3.0,
            objects: 3,
            handling_s: 5.0,
            reach_bend_deg: 4.0,
            head_turn_delta: 0.25,
            box_kg: 5.0,
            box_bend_deg_per_kg: 0.4,
            stop_line_m: 6.0,
            stop_trials: 3,
            stop_offset_m: 0.0,
            settle_s: 1.0,
            timeout_s: 900.0,
            drift_duration_s: 1200.0,
            drift_rest_s: 30.0,
        }
    }
}

/// Faults injected on purpose (tests and demonstrations); all off by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultParams {
    /// The rider falls forward at this session time (s).
    pub fall_at_s: Option<f64>,
    /// The bar IMU stops streaming at this session time (s).
    pub bar_imu_dropout_at_s: Option<f64>,
    /// The rider never calibrates (never presses the button).
    pub skip_calibration: bool,
}

/// The whole simulated world.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct World {
    /// The device.
    pub vehicle: VehicleParams,
    /// The course.
    pub course: CourseParams,
    /// The FSR array.
    pub fsr: FsrParams,
    /// The IMUs and their link.
    pub imu: ImuParams,
    /// Riders: guidance and spread.
    pub rider: RiderParams,
    /// Joystick riders.
    pub joystick_rider: JoystickRiderParams,
    /// Torso riders.
    pub torso_rider: TorsoRiderParams,
    /// Tasks.
    pub tasks: TaskParams,
    /// Injected faults.
    pub faults: FaultParams,
}

struct Check<'a> {
    section: &'a str,
}

impl Check<'_> {
    fn err(&self, key: &str, expected: &str, found: impl ToString) -> ParamError {
        ParamError {
            key: format!("{}.{key}", self.section),
            expected: expected.to_string(),
            found: found.to_string(),
        }
    }
    fn positive(&self, key: &str, v: f64) -> Result<(), ParamError> {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(self.err(key, "a finite number greater than 0", v))
        }
    }
    fn non_negative(&self, key: &str, v: f64) -> Result<(), ParamError> {
        if v >= 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(self.err(key, "a finite number, 0 or more", v))
        }
    }
    fn fraction(&self, key: &str, v: f64) -> Result<(), ParamError> {
        if (0.0..1.0).contains(&v) {
            Ok(())
        } else {
            Err(self.err(key, "a fraction in [0, 1)", v))
        }
    }
}

impl World {
    /// Reads a world from TOML text; unknown keys and wrong types are errors with the parser's
    /// line and key. The values are then checked with [`World::validate`].
    pub fn from_toml(text: &str) -> Result<World, String> {
        let w: World = toml::from_str(text).map_err(|e| e.to_string())?;
        w.validate().map_err(|e| e.to_string())?;
        Ok(w)
    }

    /// The defaults as TOML.
    pub fn default_toml() -> String {
        World::default().to_toml()
    }

    /// This world as TOML, every key filled in (what a ride records it rode in).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# not representable as TOML: {e}\n"))
    }

    /// Checks every value; the first problem names its dotted key.
    pub fn validate(&self) -> Result<(), ParamError> {
        let c = Check { section: "vehicle" };
        let v = &self.vehicle;
        c.positive("lag_s", v.lag_s)?;
        c.non_negative("dead_time_s", v.dead_time_s)?;
        if v.dead_time_s > 1.0 {
            return Err(c.err("dead_time_s", "at most 1 s", v.dead_time_s));
        }
        c.positive("max_accel_mps2", v.max_accel_mps2)?;
        c.positive("max_angular_accel_radps2", v.max_angular_accel_radps2)?;
        c.positive("track_m", v.track_m)?;
        c.positive("wheel_radius_m", v.wheel_radius_m)?;
        c.positive("top_speed_mps", v.top_speed_mps)?;
        c.positive("mass_kg", v.mass_kg)?;
        c.positive("wheelbase_m", v.wheelbase_m)?;
        c.positive("tyre_tau_s", v.tyre_tau_s)?;

        let c = Check { section: "course" };
        let k = &self.course;
        c.positive("straight_m", k.straight_m)?;
        if !(k.radius_m >= 0.5 && k.radius_m <= 50.0) {
            return Err(c.err("radius_m", "a radius from 0.5 to 50 m", k.radius_m));
        }
        if !(1..=20).contains(&k.laps) {
            return Err(c.err("laps", "1 to 20 laps", k.laps));
        }
        c.non_negative("tiles_length_m", k.tiles_length_m)?;
        if k.tiles_length_m > k.straight_m {
            return Err(c.err(
                "tiles_length_m",
                &format!("at most `course.straight_m` ({} m)", k.straight_m),
                k.tiles_length_m,
            ));
        }
        c.non_negative("tile_height_m", k.tile_height_m)?;
        if k.tile_height_m > 0.05 {
            return Err(c.err("tile_height_m", "at most 0.05 m", k.tile_height_m));
        }
        c.positive("tile_length_m", k.tile_length_m)?;
        if !(k.point_spacing_m >= 0.005 && k.point_spacing_m <= 0.5) {
            return Err(c.err(
                "point_spacing_m",
                "a spacing from 0.005 to 0.5 m",
                k.point_spacing_m,
            ));
        }

        let c = Check { section: "fsr" };
        let f = &self.fsr;
        c.positive("us_per_n", f.us_per_n)?;
        c.fraction("sensitivity_spread", f.sensitivity_spread)?;
        c.fraction("repeatability", f.repeatability)?;
        c.fraction("hysteresis", f.hysteresis)?;
        c.fraction("creep_per_decade", f.creep_per_decade)?;
        c.positive("footprint_sigma", f.footprint_sigma)?;
        c.non_negative("rest_force_n", f.rest_force_n)?;
        c.non_negative("force_per_deg_n", f.force_per_deg_n)?;
        c.non_negative("adc_noise_v", f.adc_noise_v)?;

        let c = Check { section: "imu" };
        let m = &self.imu;
        if !(m.rate_hz >= 10.0 && m.rate_hz <= 1000.0) {
            return Err(c.err("rate_hz", "a rate from 10 to 1000 Hz", m.rate_hz));
        }
        c.non_negative("noise_deg", m.noise_deg)?;
        c.non_negative("bias_walk_deg_per_sqrt_s", m.bias_walk_deg_per_sqrt_s)?;
        c.non_negative("tilt_error_deg_per_mps2", m.tilt_error_deg_per_mps2)?;
        c.positive("tilt_error_tau_s", m.tilt_error_tau_s)?;
        c.non_negative("roll_per_delta_deg", m.roll_per_delta_deg)?;
        c.non_negative("latency_s", m.latency_s)?;
        c.non_negative("jitter_s", m.jitter_s)?;
        c.fraction("loss", m.loss)?;
        c.non_negative("gap_every_s", m.gap_every_s)?;
        c.non_negative("gap_min_s", m.gap_min_s)?;
        if !(m.gap_max_s >= m.gap_min_s && m.gap_max_s.is_finite()) {
            return Err(c.err(
                "gap_max_s",
                &format!("a value at least `imu.gap_min_s` ({})", m.gap_min_s),
                m.gap_max_s,
            ));
        }

        let c = Check { section: "rider" };
        let r = &self.rider;
        let [lo, hi] = r.phase_margin_deg;
        if !(lo >= 5.0 && lo <= hi && hi <= 75.0) {
            return Err(c.err(
                "phase_margin_deg",
                "a range [low, high] with 5 <= low <= high <= 75 (°)",
                format!("[{lo}, {hi}]"),
            ));
        }
        if !(r.lateral_crossover_ratio > 0.0 && r.lateral_crossover_ratio <= 1.0) {
            return Err(c.err(
                "lateral_crossover_ratio",
                "a ratio in (0, 1]",
                r.lateral_crossover_ratio,
            ));
        }
        if !(0.0..=1.0).contains(&r.integral_ratio) {
            return Err(c.err("integral_ratio", "a ratio from 0 to 1", r.integral_ratio));
        }
        let budget = 90.0
            - hi
            - libm::atan(r.lateral_crossover_ratio).to_degrees()
            - libm::atan(r.integral_ratio).to_degrees();
        if budget < 5.0 {
            return Err(c.err(
                "phase_margin_deg",
                &format!(
                    "a high end leaving at least 5° for the delay after the outer loops' {:.1}° (at most {:.1}°)",
                    90.0 - hi - budget,
                    hi + budget - 5.0
                ),
                format!("[{lo}, {hi}]"),
            ));
        }
        c.positive("preview_s", r.preview_s)?;
        if !(r.heading_correction_max_deg > 0.0 && r.heading_correction_max_deg <= 90.0) {
            return Err(c.err(
                "heading_correction_max_deg",
                "an angle in (0, 90] (°)",
                r.heading_correction_max_deg,
            ));
        }
        let [lo, hi] = r.correction_interval_s;
        if !(lo >= 0.0 && lo <= hi && hi <= 1.0) {
            return Err(c.err(
                "correction_interval_s",
                "a range [low, high] with 0 <= low <= high <= 1 (s)",
                format!("[{lo}, {hi}]"),
            ));
        }
        c.non_negative("stable_near_rad", r.stable_near_rad)?;
        c.non_negative("stable_rate_radps", r.stable_rate_radps)?;
        c.non_negative("remnant_fraction", r.remnant_fraction)?;
        c.positive("remnant_tau_s", r.remnant_tau_s)?;
        c.positive("lateral_accel_mps2", r.lateral_accel_mps2)?;
        c.positive("brake_mps2", r.brake_mps2)?;
        c.positive("tolerance_m", r.tolerance_m)?;
        c.positive("tlc_s", r.tlc_s)?;
        c.positive("min_speed_mps", r.min_speed_mps)?;
        c.positive("slow_speed_mps", r.slow_speed_mps)?;
        if !(r.fast_fraction > 0.0 && r.fast_fraction <= 1.0) {
            return Err(c.err("fast_fraction", "a fraction in (0, 1]", r.fast_fraction));
        }
        c.fraction("tau_spread", r.tau_spread)?;
        c.fraction("noise_spread", r.noise_spread)?;
        c.fraction("speed_spread", r.speed_spread)?;
        c.non_negative("reset_after_s", r.reset_after_s)?;
        c.non_negative("perception_sd_m", r.perception_sd_m)?;
        c.positive("perception_tau_s", r.perception_tau_s)?;
        if !(0.0..=3.0).contains(&r.speed_feedback) {
            return Err(c.err("speed_feedback", "a gain from 0 to 3", r.speed_feedback));
        }

        let c = Check {
            section: "joystick_rider",
        };
        let j = &self.joystick_rider;
        c.non_negative("delay_s", j.delay_s)?;
        c.positive("natural_radps", j.natural_radps)?;
        c.positive("damping", j.damping)?;
        c.non_negative("remnant_floor", j.remnant_floor)?;
        c.non_negative("carrying_noise_factor", j.carrying_noise_factor)?;

        let c = Check {
            section: "torso_rider",
        };
        let t = &self.torso_rider;
        c.non_negative("delay_s", t.delay_s)?;
        c.positive("trunk_tau_s", t.trunk_tau_s)?;
        c.positive("max_lean_rate_deg_s", t.max_lean_rate_deg_s)?;
        c.positive("max_lateral_rate", t.max_lateral_rate)?;
        c.non_negative("delta_error_sd", t.delta_error_sd)?;
        c.non_negative("sway_theta_deg", t.sway_theta_deg)?;
        c.non_negative("sway_delta", t.sway_delta)?;
        if !(t.reach > 0.2 && t.reach <= 1.5) {
            return Err(c.err("reach", "a fraction from 0.2 to 1.5", t.reach));
        }
        for (i, b) in t.max_bend_deg.iter().enumerate() {
            if !(*b > 3.0 && *b < 40.0) {
                return Err(c.err(
                    &format!("max_bend_deg[{i}]"),
                    "a bend between 3° and 40° (inside the mapping's thresholds)",
                    b,
                ));
            }
        }
        c.non_negative("full_speed_margin_deg", t.full_speed_margin_deg)?;
        if !(t.soft_turn > 0.0 && t.soft_turn < 1.0) {
            return Err(c.err("soft_turn", "a turn weight in (0, 1)", t.soft_turn));
        }
        c.positive("trunk_natural_radps", t.trunk_natural_radps)?;
        c.positive("trunk_damping", t.trunk_damping)?;
        c.positive("upper_body_kg", t.upper_body_kg)?;
        c.positive("upper_body_l_m", t.upper_body_l_m)?;

        let c = Check { section: "tasks" };
        let k = &self.tasks;
        c.non_negative("pause_s", k.pause_s)?;
        c.positive("runout_m", k.runout_m)?;
        c.positive("table_distance_m", k.table_distance_m)?;
        if !(1..=20).contains(&k.objects) {
            return Err(c.err("objects", "1 to 20 objects", k.objects));
        }
        c.positive("handling_s", k.handling_s)?;
        c.non_negative("reach_bend_deg", k.reach_bend_deg)?;
        c.non_negative("head_turn_delta", k.head_turn_delta)?;
        c.non_negative("box_kg", k.box_kg)?;
        c.non_negative("box_bend_deg_per_kg", k.box_bend_deg_per_kg)?;
        c.positive("stop_line_m", k.stop_line_m)?;
        if !(k.stop_offset_m.is_finite() && k.stop_offset_m.abs() <= 2.0) {
            return Err(c.err("stop_offset_m", "an offset within ±2 m", k.stop_offset_m));
        }
        if !(1..=50).contains(&k.stop_trials) {
            return Err(c.err("stop_trials", "1 to 50 trials", k.stop_trials));
        }
        c.positive("settle_s", k.settle_s)?;
        c.positive("timeout_s", k.timeout_s)?;
        if !(k.drift_duration_s >= 60.0 && k.drift_duration_s <= 14_400.0) {
            return Err(c.err(
                "drift_duration_s",
                "a duration from 60 s to 4 h",
                k.drift_duration_s,
            ));
        }
        c.non_negative("drift_rest_s", k.drift_rest_s)?;

        let c = Check { section: "faults" };
        for (key, v) in [
            ("fall_at_s", self.faults.fall_at_s),
            ("bar_imu_dropout_at_s", self.faults.bar_imu_dropout_at_s),
        ] {
            if let Some(v) = v {
                c.non_negative(key, v)?;
            }
        }
        Ok(())
    }
}
