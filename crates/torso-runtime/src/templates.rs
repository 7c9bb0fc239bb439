//! The commented default files that `torso config default` prints. Tests check that they parse
//! to exactly the built-in defaults, so the text and the code cannot drift apart.

/// A complete, commented default `torso.toml` (SPEC §6).
pub const DEFAULT_CONFIG_TOML: &str = r#"# torso.toml: device configuration for torso control.
# Angles are in degrees (keys ending in _deg); everything else is SI.
# Every key is optional; a missing key takes the default shown here. Unknown keys are errors.

[fsr]
# Normalised sensor locations s_i, strictly increasing, 2 to 16 sensors: from the rider's right
# (-, FSR 1) to the rider's left (+), the rider facing forward. Pressing the right side (COP < 0)
# turns and spins right (clockwise, w < 0), the left side left (w > 0).
locations = [-1.0, -0.5, 0.0, 0.5, 1.0]
# Divider supply voltage V_s (V) and measuring resistor R_m (ohm): G = V / (R_m (V_s - V)).
supply_voltage = 5.0
divider_resistor_ohm = 10000.0
# Contact when the sum of offset-corrected conductances reaches this (microsiemens).
contact_threshold_us = 5.0
# Readings at or above this fraction of supply_voltage are saturated (a shorted FSR, or the ADC
# stuck at full scale); saturated for longer than safety.fsr_timeout_s is a fault (SAF-5).
saturation_fraction = 0.995

[fsr.offset_tracking]
# Drift-free offsets (off by default, as in the paper): FSRs creep (about 5 % per decade of load
# time), so offsets taken at the start of a session drift. When enabled, while the device is
# armed and at rest, theta_b in the dead zone and every channel steady for quiet_s, the offsets
# move gain of the way toward the resting reading, never further from the calibrated offset G0
# than max(max_shift_us, max_shift_fraction * G0). A resting reading beyond that bound is not
# followed: after three such rests in a row the controller asks for a new neutral calibration
# instead. Each adjustment (and each request) is an event in the log.
enabled = false
quiet_s = 5.0             # rest this long (s), steady, before one adjustment
max_sd_us = 1.0           # "steady": every channel's standard deviation at most this (uS)
gain = 0.5                # fraction of the way to the resting reading per adjustment, (0, 1]
max_shift_fraction = 0.4  # bound on the change, as a fraction of the calibrated offset
max_shift_us = 1.0        # smallest bound (uS), for offsets near zero

[imu]
# Lateral axis of the bar IMU ("x", "y" or "z") and the sign that makes forward bending positive.
bend_axis = "y"
bend_sign = 1.0

[mapping]
# Must satisfy theta_bst < theta_bm < theta_bt < 0 < theta_ft < theta_fm_default < theta_fst,
# with theta_bt - theta_bm and theta_fm_default - theta_ft at least 5 degrees.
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
                            # | "one_euro" (One Euro filter on theta_b and delta, see below)
smoothing_tau_s = 0.0949    # EMA time constant (s): the paper's a = 0.1 at 100 Hz
backward_turning = false    # a small turn while reversing (off, as in the paper: see README)
backward_turn_max_radps = 0.3 # its largest angular speed (rad/s), at most w_max_radps
drive_profile_hold_s = 3.0  # button hold (s, at least 1.5) that selects the next drive profile

[mapping.one_euro]
# The One Euro filter (Casiez et al., CHI 2012) of smoothing = "one_euro", on the inputs theta_b
# (in units of theta_fm_default) and delta (sensor units); the command is not smoothed, so the
# safety limits still act last. Cutoff = min_cutoff_hz + beta * |rate|. Tune with the rider
# still: lower min_cutoff_hz until the jitter at rest is acceptable; then raise beta until quick
# leans no longer lag.
min_cutoff_hz = 1.0         # cutoff at rest (Hz): lower = less jitter, more lag when slow
beta = 5.0                  # cutoff increase per unit/s of rate: higher = less lag when quick
d_cutoff_hz = 1.0           # cutoff of the rate estimate (Hz)

[mapping.stop_assist]
# Stop assist (off by default): when the demanded magnitude drops below fall_threshold of the
# command, it follows with fall_tau_s instead of smoothing_tau_s (ema), and once theta_b has been
# in the dead zone for zero_after_s the command asked for is exactly zero. The deceleration
# limits below still apply.
enabled = false
fall_tau_s = 0.015          # time constant of a falling magnitude (s), <= smoothing_tau_s
zero_after_s = 0.05         # time in the dead zone before the command is zero (s)
fall_threshold = 1.0        # a demand below this fraction of the command is a stop, in (0, 1]
                            # (1: every decrease; lower keeps small corrections at the EMA's tau)

# Drive profiles (none by default: the limits above, as in the paper). Each is a named speed and
# acceleration set at or below v_max_mps, w_max_radps and safety.max_accel_mps2; the first is in
# force at start-up, and holding the button for drive_profile_hold_s at rest selects the next
# (a change while moving is refused). Decelerations never change. For example:
# [[mapping.drive_profiles]]
# name = "indoor"
# v_max_mps = 0.4
# w_max_radps = 0.6
# max_accel_mps2 = 0.5
# [[mapping.drive_profiles]]
# name = "outdoor"
# v_max_mps = 1.0
# w_max_radps = 1.0
# max_accel_mps2 = 1.0

[safety]
arm_time_s = 1.0                 # SAF-1: hold the dead zone this long before driving (0.2-10)
fsr_timeout_s = 0.05             # SAF-4: no fresh FSR sample for this long -> stop (< 1 s)
imu_timeout_s = 0.10             # SAF-4: no fresh sample from either IMU for this long -> stop (< 1 s)
fall_angle_deg = 60.0            # SAF-3: |theta_b| beyond this -> emergency stop
fall_rate_deg_s = 200.0          # SAF-3: bending rate beyond this -> emergency stop
fall_rate_window_s = 0.02        # SAF-3: the rate is measured over one to two windows of
                                 # arrival time (0.01-0.05 s; after a link gap back to before
                                 # it): longer reads the link's jitter less, a fall later
max_accel_mps2 = 1.0             # SAF-9: linear acceleration limit (at most 3)
max_decel_mps2 = 2.0             # SAF-9: linear deceleration limit (at most 5)
stop_decel_mps2 = 1.5            # SAF-9: deceleration of a controlled stop (<= max_decel)
max_angular_accel_radps2 = 2.0   # SAF-9: angular acceleration limit (at most 20)
max_dt_s = 0.05                  # SAF-10: a step longer than this is an overrun; at least two
                                 # loop periods, at most the shortest timeout above
max_consecutive_overruns = 3     # SAF-10: this many overruns in a row (or overruns on more than
                                 # one step in three, for long enough) -> SAF-4 (stale)

[loop]
rate_hz = 100.0                  # control rate (Hz)

[joystick]
# The joystick baseline used in comparisons (same v_max and w_max as above).
deadzone = 0.05                  # fraction of full deflection, in [0, 0.5]
gate = "circle"                  # "circle" | "square"

[shared_control]
# Obstacle-aware correction of the rider's command from a range scan (issue 20). Any mode but
# "off" needs a scan no older than scan_timeout_s, or the device stops (SAF-12).
mode = "off"                     # "off" | "limit" | "redirect"
horizon_s = 1.5                  # time horizon (RDS rds_tau)
margin_m = 0.05                  # kept around the outline (RDS rds_delta)
scan_timeout_s = 0.2             # older scan (or none yet): controlled stop, SAF-12
front_m = 0.35                   # outline, device frame (x forward); assumed: measure the device
rear_m = -0.55
half_width_m = 0.32              # 2 * (half_width_m + margin_m) must stay below 0.815 (a door)
release_s = 0.5                  # after a correction, the allowed speed rises back over this time
turn_change_rad_per_m = 1.0      # redirect: turn-rate change allowed per m/s of speed
"#;

/// The `[hardware]` section with its defaults, for `torso config default --hardware` (appended to
/// [`DEFAULT_CONFIG_TOML`]). Only `torso run --source hardware` needs it.
pub const HARDWARE_CONFIG_TOML: &str = r#"
[hardware]
# The Waveshare High-Precision AD/DA board (ADS1256 ADC + DAC8532 DAC) on one SPI bus, both chip
# selects driven from GPIO. Line numbers are line offsets on `gpiochip`: the defaults below are
# the board's Raspberry Pi (BCM) numbers. On a Jetson they are different: look them up for the
# header pins (11 DRDY, 12 RESET, 15 ADS CS, 16 DAC CS) with `gpioinfo`, and enable SPI on the
# header with Jetson-IO first.
spi_device = "/dev/spidev0.0"
spi_speed_hz = 1000000          # at most 1920000 (f_CLKIN / 4 of the ADS1256)
gpiochip = "/dev/gpiochip0"
drdy_line = 17                  # ADS1256 DRDY (input, active low)
reset_line = 18                 # ADS1256 RESET
ads_cs_line = 22                # ADS1256 chip select
dac_cs_line = 23                # DAC8532 chip select
button_line = 5                 # the onboard button (calibration gestures, SAF-8 reset)
button_active_low = true
led_line = 6                    # status LED
# reset_input_line = 12         # a reset input (SAF-8, active low); without it, restart to clear
# estop_input_line = 13         # an e-stop (SAF-7): NC switch to ground, pull-up; high = stop
# The heartbeat for the external watchdog circuit (README, "The heartbeat circuit"): the loop
# toggles this line once per step, after the command is written; a retriggerable monostable or
# watchdog timer IC holds the JWX1's enable relay closed only while the edges come, so a killed,
# hung or crashed torso stops the drive within the circuit's timeout. `torso run --source
# hardware` refuses to start without it unless allow_no_hardware_watchdog = true (a warning every
# start). The loop counts the edges as lapsed at half of heartbeat_timeout_s and stops (e-stop).
# heartbeat_output_line = 26    # header pin 37 on the Raspberry Pi numbering; see gpioinfo
heartbeat_timeout_s = 0.2       # the circuit's SHORTEST timeout (s): above drive.watchdog_s, >= 8 loop periods
allow_no_hardware_watchdog = false
# The circuit's relay feedback: a spare relay contact to 3.3 V with a pull-down (high = the drive
# is enabled), read every step. The enable dropping without torso's doing (a loose wire, a
# brown-out of the relay's supply) is an e-stop (SAF-7), so the drive never starts again by
# itself when the circuit re-enables it. Required with a heartbeat line unless
# allow_no_drive_enable_feedback = true (a warning every start).
# drive_enable_feedback_line = 27
allow_no_drive_enable_feedback = false
adc_channels = [0, 1, 2, 3, 4]  # ADC input (AIN0-7, against AINCOM) of each FSR, FSR 1 first (the rider's right)
adc_pga = 1                     # 1, 2, 4, ..., 64
adc_rate_sps = 2000.0           # one of the ADS1256 rates (30000 ... 2.5)
adc_vref = 2.5                  # V; 5 V full scale at gain 1
adc_drdy_timeout_s = 0.02       # DRDY not falling for this long: the ADC is stalled (SAF-4)
imu_bar_port = "/dev/rfcomm0"   # LPMS-B2 on the bar (`rfcomm bind 0 MAC 1`)
imu_base_port = "/dev/rfcomm1"  # LPMS-B2 on the base
imu_baud = 115200               # ignored by Bluetooth SPP
imu_rate_hz = 100               # 5, 10, 25, 50, 100, 200 or 400

[hardware.drive]
# How (v, w) reaches the YAMAHA JWX1: "joystick" emulates its joystick on the two DAC channels
# (A forward, B turn: centre + span x command / max); "wheels" sends wheel speeds (A left,
# B right, magnitude in mV per rpm) with two direction lines.
mode = "joystick"
dac_vref = 5.0
v_centre_volts = 2.5
v_span_volts = 1.0
w_centre_volts = 2.5
w_span_volts = 1.0
invert_v = false
invert_w = false
track_width_m = 0.55            # wheels: distance between the drive wheels
wheel_radius_m = 0.15
mv_per_rpm = 4.166666666666667  # wheels: 5000 mV for 1200 rpm
max_rpm = 1200.0
left_dir_line = 24
right_dir_line = 25
reverse_high = true             # a direction line high means reverse
watchdog_s = 0.1                # the loop silent this long: the drive goes neutral (>= 2 loop periods)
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

/// The `[ros2]` and `[display]` sections with their defaults, for `torso config default --live`
/// (appended to [`DEFAULT_CONFIG_TOML`]). `torso run --ros2` and `--display` read them; both
/// work without them.
pub const LIVE_CONFIG_TOML: &str = r#"
[ros2]
# The ROS 2 node of `torso run --ros2` (pure Rust DDS, no ROS install needed).
# domain_id = 0                 # 0-232; without it ROS_DOMAIN_ID from the environment, else 0
interfaces = ["127.0.0.1"]      # addresses DDS may use: loopback unless you name others
node_name = "torso"
namespace = "/"
# estop_heartbeat_s = 0.5       # remote e-stop heartbeat: no /torso/estop message for this long
                                # is a controlled stop (SAF-4), and no arming before the first

[display]
# The rider's display of `torso run --display ADDR`.
# token = "change-me-please"    # with a token, a request carrying it may stop or calibrate
rate_hz = 25.0                  # page updates per second, 20 to 60
"#;
