//! The commented default files that `torso config default` prints. Tests check that they parse
//! to exactly the built-in defaults, so the text and the code cannot drift apart.

/// A complete, commented default `torso.toml` (SPEC §6).
pub const DEFAULT_CONFIG_TOML: &str = r#"# torso.toml: device configuration for torso control.
# Angles are in degrees (keys ending in _deg); everything else is SI.
# Every key is optional; a missing key takes the default shown here. Unknown keys are errors.

[fsr]
# Normalised sensor locations s_i, left (-) to right (+), strictly increasing; 2 to 16 sensors.
locations = [-1.0, -0.5, 0.0, 0.5, 1.0]
# Divider supply voltage V_s (V) and measuring resistor R_m (ohm): G = V / (R_m (V_s - V)).
supply_voltage = 5.0
divider_resistor_ohm = 10000.0
# Contact when the sum of offset-corrected conductances reaches this (microsiemens).
contact_threshold_us = 5.0
# Readings at or above this fraction of supply_voltage are saturated (a shorted FSR, or the ADC
# stuck at full scale); saturated for longer than safety.fsr_timeout_s is a fault (SAF-5).
saturation_fraction = 0.995

[imu]
# Lateral axis of the bar IMU ("x", "y" or "z") and the sign that makes forward bending positive.
bend_axis = "y"
bend_sign = 1.0

[mapping]
# Must satisfy theta_bst < theta_bm < theta_bt < 0 < theta_ft < theta_fm_default < theta_fst.
theta_ft_deg = 3.0          # forward threshold: leaves the dead zone
theta_fm_default_deg = 25.0 # forward maximum theta_FM_d, scaled per posture by k_FM(delta)
theta_fst_deg = 40.0        # forward safety threshold: controlled stop (over-bend)
theta_bt_deg = -3.0         # backward threshold
theta_bm_deg = -12.0        # backward maximum
theta_bst_deg = -20.0       # backward safety threshold: controlled stop (over-bend)
parabola_ratio = 0.75       # kappa in (0, 1]: share of the parabola in each branch
backward_weight = -0.8      # W_v^b in [-1, 0): backward speed relative to v_max
v_max_mps = 1.0             # maximum linear speed (m/s), at most 4.2
w_max_radps = 1.0           # maximum angular speed (rad/s), at most 10
smoothing = "ema"           # "ema" (rate-independent low-pass) | "fir" (literal 0.1/0.9) | "none"
smoothing_tau_s = 0.0949    # EMA time constant (s): the paper's a = 0.1 at 100 Hz

[safety]
arm_time_s = 1.0                 # SAF-1: hold the dead zone this long before driving
fsr_timeout_s = 0.05             # SAF-4: no fresh FSR sample for this long -> stop
imu_timeout_s = 0.10             # SAF-4: no fresh sample from either IMU for this long -> stop
fall_angle_deg = 60.0            # SAF-3: |theta_b| beyond this -> emergency stop
fall_rate_deg_s = 200.0          # SAF-3: bending rate beyond this -> emergency stop
max_accel_mps2 = 1.0             # SAF-9: linear acceleration limit
max_decel_mps2 = 2.0             # SAF-9: linear deceleration limit
stop_decel_mps2 = 1.5            # SAF-9: deceleration of a controlled stop (<= max_decel)
max_angular_accel_radps2 = 2.0   # SAF-9: angular acceleration limit
max_dt_s = 0.05                  # SAF-10: a step longer than this is an overrun
max_consecutive_overruns = 3     # SAF-10: this many overruns in a row -> SAF-4 (stale)

[loop]
rate_hz = 100.0                  # control rate (Hz)

[joystick]
# The joystick baseline used in comparisons (same v_max and w_max as above).
deadzone = 0.05                  # fraction of full deflection, in [0, 0.5]
gate = "circle"                  # "circle" | "square"
"#;

/// An example rider profile (SPEC §6) for five sensors: zero offsets, unit weights.
pub const EXAMPLE_PROFILE_TOML: &str = r#"# A rider profile, written by calibration (or by hand for tests).
[calibration]
fsr_offsets_us = [0.0, 0.0, 0.0, 0.0, 0.0]   # neutral conductance offsets G0_i (microsiemens)
theta_b_offset_deg = 0.0                     # neutral bending offset
alpha = [1.0, 1.0, 1.0, 1.0, 1.0]            # sensor weights alpha_i (> 0)
delta_postures = [-0.8, -0.4, 0.0, 0.4, 0.8] # mean COP of SC, TR, BF, TL, SCC (increasing)
beta = [-0.6, -0.2, 0.2, 0.6]                # classification points (increasing)
k_fm = [0.6, 0.8, 1.0, 0.8, 0.6]             # theta_FM_j / theta_FM_d per posture
"#;
