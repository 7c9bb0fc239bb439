//! The controller: calibration, mapping, smoothing and the supervisor composed into one
//! `step(&inputs, t) -> Output`. This is the one code path the device, the replay tool and the
//! simulators all drive, so faults injected in tests go through exactly what the device runs.
//!
//! Each step takes the newest sample of each source (`None` when a source has nothing new, so
//! staleness is visible) and the button, e-stop and reset levels; time is the caller's
//! timestamp (any origin). The output carries the command and every internal for logging and
//! display.
//!
//! Beyond the paper, each behind a configuration switch that is off by default: the One Euro
//! filter on `θ_b` and `δ` (stage 3), the stop assist (stage 3), drive profiles selected by a
//! button hold at rest (stage 4), backward turning (in the mapping) and drift-free FSR offsets
//! (stage 6, after supervision, so it sees the state the supervisor decided). What they do is
//! reported in [`Output::notice`].
//!
//! Shared control (issue 20, `[shared_control]`, off by default) corrects the smoothed command
//! for obstacles in the newest range scan ([`Inputs::scan`]) before the supervisor limits it
//! (stage 3b, [`crate::shared_control`]); what it did is [`Output::correction`], and a missing
//! or stale scan with the stage on is a controlled stop (SAF-12).

use crate::bend::Quat;
use crate::calibration::{ANNOUNCE_S, Cue, DirectionCalibration, NeutralCalibration, Rejection};
use crate::config::{ConfigError, Device, DriveProfile, MAX_PROFILE_NAME};
use crate::cop::{Contact, centre_of_pressure};
use crate::fsr::{Reading, offset_corrected};
use crate::gesture::{Gesture, GestureDetector};
use crate::mapping::{MapOutput, Mapping};
use crate::profile::{CalibrationSection, ProfileFile};
use crate::rate::BendRate;
use crate::shared_control::{Correction, Mode, Scan, SharedControl};
use crate::smoothing::{OneEuro, Smoother, SmoothingMode};
use crate::supervisor::{Conditions, Decision, Rule, State, Supervisor};
use crate::timing::{StepClock, Tick};
use crate::{Channels, MAX_FSRS, deg_from_rad};

pub use crate::rate::RATE_WINDOW_S;

/// Offset tracking changes smaller than this (µS) on every channel are not made (and not
/// reported): the offsets have already caught up.
pub const MIN_ADJUSTMENT_US: f64 = 1e-3;

/// Offset tracking asks for a neutral calibration only after this many steady resting stretches
/// in a row lay beyond the bounds (a single one is more likely a resting posture off the neutral
/// one than drift).
pub const NEUTRAL_REQUEST_STRETCHES: u32 = 3;

/// A step shorter than this fraction of the loop period is implausible (SAF-10: an overrun).
pub const MIN_STEP_FRACTION: f64 = 0.1;

/// Input ages are compared with their timeouts with this tolerance (s), so that a sample
/// exactly one timeout old, as timestamps in floating point give it, is not stale.
pub const AGE_TOLERANCE_S: f64 = 1e-6;

/// Quaternions whose norm is off by more than this fraction are implausible (SAF-5).
pub const QUATERNION_NORM_TOLERANCE: f64 = 0.1;

/// One step's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs<'a> {
    /// A new FSR sample (divider voltages, one per channel), or `None`.
    pub fsr_volts: Option<&'a [f64]>,
    /// A new bar IMU orientation, or `None`.
    pub bar: Option<Quat>,
    /// A new base IMU orientation, or `None`.
    pub base: Option<Quat>,
    /// The onboard button is pressed.
    pub button: bool,
    /// The e-stop input is active (SAF-7).
    pub estop: bool,
    /// The reset input is active (SAF-8 acts on its rising edge).
    pub reset: bool,
    /// A remote e-stop link the configuration requires (a heartbeat), or
    /// [`RemoteLink::Unused`]. `Waiting` keeps the device from arming (SAF-1); `Silent` is a
    /// stale input (SAF-4: controlled stop, `fault`, latched until the link is back and reset).
    pub remote_link: RemoteLink,
    /// A request from outside the button (the rider's display) to start this calibration,
    /// accepted exactly when the button's gesture for it would be (disarmed or armed, no
    /// calibration running). It commands nothing but the calibration's zero (SAF-11).
    pub calibrate: Option<CalibrationKind>,
    /// A new range scan for shared control (copied into the controller), or `None`. With
    /// `[shared_control] mode` other than off, the newest scan must be younger than
    /// `scan_timeout_s` or the device stops (SAF-12); with the mode off it is ignored.
    pub scan: Option<&'a Scan>,
}

/// The state of a remote e-stop link whose messages double as a heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RemoteLink {
    /// No such link is configured.
    #[default]
    Unused,
    /// Configured, no message yet: the device may not arm.
    Waiting,
    /// Messages arrive within the heartbeat time.
    Alive,
    /// No message for longer than the heartbeat time: a stale input (SAF-4).
    Silent,
}

/// Which calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationKind {
    /// Neutral offsets (long press).
    Neutral,
    /// Directions: `α`, `δ_j`, `β`, `k_FM` (double press).
    Direction,
}

impl CalibrationKind {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            CalibrationKind::Neutral => "neutral",
            CalibrationKind::Direction => "direction",
        }
    }
}

/// Something that happened to a calibration this step.
#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationEvent {
    /// A gesture started a calibration.
    Started(CalibrationKind),
    /// The calibration succeeded and is in force.
    Accepted(CalibrationKind),
    /// The calibration failed; the previous profile stays in force.
    Rejected(CalibrationKind, Rejection),
}

impl core::fmt::Display for CalibrationEvent {
    /// The event in the words of the log and the status line, e.g. `neutral calibration
    /// started`, `direction calibration rejected: …`, `neutral calibration not started: …`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CalibrationEvent::Started(k) => write!(f, "{} calibration started", k.name()),
            CalibrationEvent::Accepted(k) => write!(f, "{} calibration accepted", k.name()),
            CalibrationEvent::Rejected(k, why) if why.before_start() => {
                write!(f, "{} calibration not started: {why}", k.name())
            }
            CalibrationEvent::Rejected(k, why) => {
                write!(f, "{} calibration rejected: {why}", k.name())
            }
        }
    }
}

/// Something beyond calibration that happened this step, for the log and the display.
#[derive(Debug, Clone, PartialEq)]
pub enum Notice {
    /// A hold at rest selected this drive profile.
    DriveProfile {
        /// Its index (0-based, in configuration order).
        index: u8,
        /// Its name.
        name: heapless::String<MAX_PROFILE_NAME>,
    },
    /// A hold asked for the next drive profile while the device was not at rest: refused,
    /// the profile in force stays.
    DriveProfileRefused {
        /// The state the device was in.
        state: State,
    },
    /// Offset tracking moved the FSR offsets toward the resting reading.
    OffsetsAdjusted {
        /// The channel (0-based) that moved most.
        channel: u8,
        /// How far it moved in this adjustment (µS).
        change_us: f64,
        /// Its offset's distance from the calibrated value after the adjustment (µS).
        shift_us: f64,
    },
    /// A steady resting reading lies beyond the tracking bound: the offsets were left alone,
    /// and a new neutral calibration is needed (if the rider rests in their neutral posture).
    NeedsNeutral {
        /// The channel (0-based) furthest beyond its bound.
        channel: u8,
        /// Its resting reading minus its calibrated offset (µS).
        off_by_us: f64,
        /// Its bound (µS).
        bound_us: f64,
    },
}

impl core::fmt::Display for Notice {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Notice::DriveProfile { index, name } => {
                write!(f, "drive profile {} ({name}) selected", index + 1)
            }
            Notice::DriveProfileRefused { state } => write!(
                f,
                "drive profile not changed: the device is {} (change it at rest)",
                state.name()
            ),
            Notice::OffsetsAdjusted {
                channel,
                change_us,
                shift_us,
            } => write!(
                f,
                "FSR offsets followed drift: FSR {} by {change_us:+.3} uS ({shift_us:+.3} uS from its calibrated offset)",
                channel + 1
            ),
            Notice::NeedsNeutral {
                channel,
                off_by_us,
                bound_us,
            } => write!(
                f,
                "FSR {} rests {off_by_us:+.3} uS from its calibrated offset, beyond the {bound_us:.3} uS tracking bound: \
                 offsets left alone; calibrate neutral again (long press)",
                channel + 1
            ),
        }
    }
}

/// One step's output: the command and every internal.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Linear command to send (m/s), after the supervisor.
    pub v: f64,
    /// Angular command to send (rad/s), after the supervisor.
    pub w: f64,
    /// Unsmoothed mapping command (m/s).
    pub v_raw: f64,
    /// Unsmoothed mapping command (rad/s).
    pub w_raw: f64,
    /// Smoothed command before the supervisor (m/s).
    pub v_smooth: f64,
    /// Smoothed command before the supervisor (rad/s).
    pub w_smooth: f64,
    /// Bending angle with the neutral offset removed (rad); `None` until both IMUs reported.
    pub theta_b: Option<f64>,
    /// Bending rate (rad/s) from the last two IMU updates.
    pub theta_rate: f64,
    /// Centre of pressure, `None` without contact.
    pub delta: Option<f64>,
    /// Velocity magnitude `P`.
    pub p: f64,
    /// Linear weight in force.
    pub w_v: f64,
    /// Angular weight in force.
    pub w_w: f64,
    /// The rider presses the support.
    pub contact: bool,
    /// Offset-corrected conductances `λ_i` (µS) the mapping used: the offsets in force,
    /// including what offset tracking added (one per FSR in use).
    pub lambda: Channels,
    /// The forward maximum `θ_FM` the mapping used (rad); `None` without a mapping this step
    /// (no complete profile or no bending angle).
    pub theta_fm: Option<f64>,
    /// `θ_b` beyond a safety threshold.
    pub over_bend: bool,
    /// Supervisor state after this step.
    pub state: State,
    /// The rule acting this step.
    pub rule: Option<Rule>,
    /// What a display or LED should show.
    pub cue: Cue,
    /// A calibration event this step.
    pub event: Option<CalibrationEvent>,
    /// A drive-profile or offset-tracking event this step.
    pub notice: Option<Notice>,
    /// The drive profile in force (0-based index), `None` when none are configured.
    pub drive_profile: Option<u8>,
    /// What shared control did to the smoothed command before the supervisor (mode, ratio,
    /// nearest point, whether the scan is stale); the command it handed on is `correction.v`,
    /// `correction.w`. With the mode off, the smoothed command unchanged.
    pub correction: Correction,
}

/// The controller for one device and rider.
#[derive(Clone)]
pub struct Controller {
    device: Device,
    offsets: Option<(Channels, f64)>,
    directions: Option<CalibrationSection>,
    mapping: Option<Mapping>,
    clock: StepClock,
    supervisor: Supervisor,
    smoother: Smoother,
    gestures: GestureDetector,
    neutral: Option<NeutralCalibration>,
    direction: DirectionCalibration,
    direction_active: bool,
    g_us: [f64; MAX_FSRS],
    saturated_since: [Option<f64>; MAX_FSRS],
    fsr_at: Option<f64>,
    bar: Quat,
    bar_at: Option<f64>,
    base: Quat,
    base_at: Option<f64>,
    last_bad: LastBad,
    rate: BendRate,
    reset_prev: bool,
    euro_theta: OneEuro,
    euro_delta: OneEuro,
    dead_zone_since: Option<f64>,
    drive_profile: usize,
    announce_until: f64,
    offset_shift: [f64; MAX_FSRS],
    quiet: Quiet,
    asked_neutral: bool,
    beyond_bounds: u32,
    shared: SharedControl,
}

/// Whether each source's last sample was implausible (SAF-5): the cause stays present until
/// that source sends a plausible one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct LastBad {
    fsr: bool,
    bar: bool,
    base: bool,
}

/// Offset tracking's record of the current resting stretch: when it began and each channel's
/// running mean and sum of squared deviations (Welford).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Quiet {
    since: Option<f64>,
    n: u32,
    mean: [f64; MAX_FSRS],
    m2: [f64; MAX_FSRS],
}

impl Quiet {
    const NONE: Quiet = Quiet {
        since: None,
        n: 0,
        mean: [0.0; MAX_FSRS],
        m2: [0.0; MAX_FSRS],
    };
}

impl core::fmt::Debug for Controller {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Controller")
            .field("state", &self.supervisor.state())
            .field("profile_ready", &self.mapping.is_some())
            .finish_non_exhaustive()
    }
}

/// What stage 1 found in this step's samples.
struct Intake {
    /// SAF-5: a source's last sample was implausible, or a channel saturated too long.
    implausible: bool,
    /// A new FSR sample arrived.
    fresh_g: bool,
    /// A new sample from either IMU arrived.
    fresh_imu: bool,
    /// A new bar IMU sample arrived.
    fresh_bar: bool,
    /// SAF-4: a source that has reported was older than its timeout before this step's
    /// samples (or the remote link is silent).
    stale: bool,
    /// Every source has reported at least once.
    sources_seen: bool,
}

/// Stage 2: the bending angle.
struct Bending {
    /// The bend before the neutral offset (rad), once both IMUs reported.
    raw: Option<f64>,
    /// The bend with the neutral offset removed (rad).
    theta_b: Option<f64>,
    /// SAF-3: fall angle or rate exceeded.
    fall: bool,
}

/// Stage 3: the mapping and the smoothed command.
struct Mapped {
    /// Offset-corrected conductances (µS), the first `fsr_count` in use.
    lambda: [f64; MAX_FSRS],
    /// The mapping's output, with a complete profile and a bending angle.
    map: Option<MapOutput>,
    /// The rider presses the support.
    contact: bool,
    /// `θ_b` inside the dead zone.
    in_dead_zone: bool,
    /// `θ_b` at or beyond a safety threshold.
    over_bend: bool,
    /// The unsmoothed command `(v, w)`.
    raw: (f64, f64),
    /// The smoothed command `(v, w)`, before the supervisor.
    smooth: (f64, f64),
}

/// Stage 4: what gestures and calibrations say this step.
struct Calib {
    /// A calibration event.
    event: Option<CalibrationEvent>,
    /// The cue to show.
    cue: Cue,
    /// A drive-profile event.
    notice: Option<Notice>,
}

fn plausible_quat(q: Quat) -> bool {
    q.is_finite() && libm::fabs(q.norm() - 1.0) <= QUATERNION_NORM_TOLERANCE
}

impl Controller {
    /// A controller at start-up (`disarmed`). Without a profile nothing moves until
    /// calibrations in the stream produce a complete one.
    pub fn new(device: Device, profile: Option<&ProfileFile>) -> Result<Self, ConfigError> {
        let n = device.fsr_count();
        let mut supervisor = Supervisor::new(
            device.safety,
            device.v_max,
            device.w_max,
            device.rate_hz,
            device.safety.max_consecutive_overruns,
        );
        let mut smoother = Smoother::new(device.smoothing, device.smoothing_tau_s);
        if let Some(a) = device.stop_assist {
            smoother = smoother.with_fall_tau(a.fall_tau_s, a.fall_threshold);
        }
        let gestures = match device.drive_profiles.first() {
            None => GestureDetector::new(),
            Some(p) => {
                supervisor.set_drive_limits(p.v_max, p.w_max, p.max_accel_mps2);
                GestureDetector::with_hold(device.drive_profile_hold_s)
            }
        };
        let device_shared = device.shared_control;
        let rate = BendRate::new(
            device.safety.fall_rate_window_s,
            device.safety.imu_timeout_s,
        );
        let mut c = Controller {
            supervisor,
            smoother,
            clock: StepClock::new(device.safety.max_dt_s)
                .with_min_dt(MIN_STEP_FRACTION / device.rate_hz),
            direction: DirectionCalibration::start(0.0, n),
            euro_theta: OneEuro::new(device.one_euro),
            euro_delta: OneEuro::new(device.one_euro),
            device,
            offsets: None,
            directions: None,
            mapping: None,
            gestures,
            neutral: None,
            direction_active: false,
            g_us: [0.0; MAX_FSRS],
            saturated_since: [None; MAX_FSRS],
            fsr_at: None,
            bar: Quat::IDENTITY,
            bar_at: None,
            base: Quat::IDENTITY,
            base_at: None,
            last_bad: LastBad::default(),
            rate,
            reset_prev: false,
            dead_zone_since: None,
            drive_profile: 0,
            announce_until: f64::NEG_INFINITY,
            offset_shift: [0.0; MAX_FSRS],
            quiet: Quiet::NONE,
            asked_neutral: false,
            beyond_bounds: 0,
            shared: SharedControl::new(device_shared),
        };
        if let Some(p) = profile {
            let mapping = Mapping::new(c.device.clone(), p.validate(&c.device)?);
            let s = &p.calibration;
            c.offsets = Some((s.fsr_offsets_us.clone(), s.theta_b_offset_deg));
            c.directions = Some(s.clone());
            c.mapping = Some(mapping);
        }
        Ok(c)
    }

    /// The device configuration.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The complete profile in force, if any (offsets and directions).
    pub fn profile(&self) -> Option<ProfileFile> {
        let (offsets, theta_deg) = self.offsets.as_ref()?;
        let mut s = self.directions.clone()?;
        s.fsr_offsets_us = offsets.clone();
        s.theta_b_offset_deg = *theta_deg;
        Some(ProfileFile { calibration: s })
    }

    /// Whether a calibration is running.
    pub fn calibrating(&self) -> bool {
        self.neutral.is_some() || self.direction_active
    }

    /// The drive profile in force, `None` when none are configured.
    pub fn drive_profile(&self) -> Option<&DriveProfile> {
        self.device.drive_profiles.get(self.drive_profile)
    }

    /// The calibrated FSR offsets `G0_i` (µS), as the neutral calibration or the profile gave
    /// them.
    pub fn calibrated_fsr_offsets(&self) -> Option<&Channels> {
        self.offsets.as_ref().map(|(o, _)| o)
    }

    /// The FSR offsets in force (µS): the calibrated ones plus what offset tracking added.
    pub fn fsr_offsets(&self) -> Option<Channels> {
        let (o, _) = self.offsets.as_ref()?;
        Some(
            o.iter()
                .zip(&self.offset_shift)
                .map(|(g0, s)| g0 + s)
                .collect(),
        )
    }

    /// The top speeds `(v_m, w_m)` of the mapping: the drive profile's, or the device's.
    fn speeds(&self) -> (f64, f64) {
        match self.drive_profile() {
            Some(p) => (p.v_max, p.w_max),
            None => (self.device.v_max, self.device.w_max),
        }
    }

    /// Rebuilds the mapping from the parts in force; `Err` leaves everything unchanged.
    fn install(
        &mut self,
        offsets: Option<(Channels, f64)>,
        directions: Option<CalibrationSection>,
    ) -> Result<(), Rejection> {
        if let (Some((o, th)), Some(d)) = (&offsets, &directions) {
            let mut s = d.clone();
            s.fsr_offsets_us = o.clone();
            s.theta_b_offset_deg = *th;
            let profile = ProfileFile { calibration: s }
                .validate(&self.device)
                .map_err(Rejection::Invalid)?;
            self.mapping = Some(Mapping::new(self.device.clone(), profile));
        }
        self.offsets = offsets;
        self.directions = directions;
        Ok(())
    }

    fn start_calibration(&mut self, g: Gesture, now: f64) -> CalibrationEvent {
        let n = self.device.fsr_count();
        match g {
            // A hold never reaches here (it selects a drive profile); were it to, it would be
            // a neutral calibration, the paper's meaning of a long press.
            Gesture::Long | Gesture::Hold => {
                self.neutral = Some(NeutralCalibration::start(now, n));
                CalibrationEvent::Started(CalibrationKind::Neutral)
            }
            Gesture::Double => {
                if self.offsets.is_none() {
                    return CalibrationEvent::Rejected(
                        CalibrationKind::Direction,
                        Rejection::NeedsNeutral,
                    );
                }
                self.direction.restart(now);
                self.direction_active = true;
                CalibrationEvent::Started(CalibrationKind::Direction)
            }
        }
    }

    /// `Ok` at rest: `disarmed` or `armed`, no calibration running and the command sent zero.
    /// Otherwise the state that keeps the device from being at rest (`Calibrating` while a
    /// calibration runs).
    fn at_rest(&self) -> Result<(), State> {
        let state = self.supervisor.state();
        if self.calibrating() {
            Err(State::Calibrating)
        } else if matches!(state, State::Disarmed | State::Armed)
            && self.supervisor.command() == (0.0, 0.0)
        {
            Ok(())
        } else {
            Err(state)
        }
    }

    /// A hold selects the next drive profile, only at rest (`disarmed` or `armed`, command
    /// zero, not calibrating); otherwise it is refused. At rest the command is zero, and the
    /// supervisor takes it up from there within the new profile's limits.
    fn select_next_profile(&mut self, now: f64) -> Option<Notice> {
        let count = self.device.drive_profiles.len();
        if count == 0 {
            return None;
        }
        if let Err(state) = self.at_rest() {
            return Some(Notice::DriveProfileRefused { state });
        }
        self.drive_profile = (self.drive_profile + 1) % count;
        let p = self.device.drive_profiles.get(self.drive_profile)?;
        self.supervisor
            .set_drive_limits(p.v_max, p.w_max, p.max_accel_mps2);
        self.announce_until = now + ANNOUNCE_S;
        Some(Notice::DriveProfile {
            index: self.drive_profile as u8,
            name: p.name.clone(),
        })
    }

    /// Runs one control step at the caller's time `t` (seconds).
    ///
    /// The stages run in this order, each in its own (private) method: take in the samples
    /// (`take_in`), the bending angle and rate (`bending`), the mapping and smoothing
    /// (`map_and_smooth`), shared control (`shared_control`), gestures and calibration
    /// (`gestures_and_calibration`), and
    /// supervision (`supervise`), which has the last word on the command; then offset tracking
    /// (`track_offsets`), which only acts at rest and changes what the next step sees.
    pub fn step(&mut self, inp: &Inputs<'_>, t: f64) -> Output {
        let tick = self.clock.tick(t);
        let intake = self.take_in(inp, tick.now);
        let bending = self.bending(intake.fresh_bar, tick.now);
        let mapped = self.map_and_smooth(bending.theta_b, tick.dt, tick.now);
        let correction = self.shared_control(inp, &mapped, tick, t);
        let calib = self.gestures_and_calibration(inp, tick.now, &intake, &bending, &mapped);
        let (d, mut calib) =
            self.supervise(inp, tick, &intake, &bending, &mapped, &correction, calib);
        if let Some(n) = self.track_offsets(&d, &intake, &mapped, tick.now) {
            calib.notice = Some(n);
        }
        let mut out = self.output(&d, &bending, &mapped, calib, tick.now);
        out.correction = correction;
        out
    }

    /// Stage 1: takes in this step's FSR and IMU samples, checks them (SAF-5) and their age
    /// (SAF-4).
    fn take_in(&mut self, inp: &Inputs<'_>, now: f64) -> Intake {
        let n = self.device.fsr_count();
        let lim = self.device.safety;

        // SAF-4 is judged before this step's samples are taken in: a gap longer than a timeout
        // (a stalled loop, a burst after a silence) was a stale input, even when the samples
        // after it are fresh.
        let age =
            |at: Option<f64>, limit: f64| at.is_some_and(|a| now - a > limit + AGE_TOLERANCE_S);
        let stale = age(self.fsr_at, lim.fsr_timeout_s)
            || age(self.bar_at, lim.imu_timeout_s)
            || age(self.base_at, lim.imu_timeout_s)
            || inp.remote_link == RemoteLink::Silent;

        // FSR sample. Its plausibility is remembered until the next sample (SAF-8 judges a
        // reset on each source's last sample).
        let mut fresh_g = false;
        if let Some(volts) = inp.fsr_volts {
            let mut bad = volts.len() != n;
            if !bad {
                for (i, &v) in volts.iter().enumerate() {
                    match self.device.divider.conductance_us(v) {
                        Reading::Conductance(g) => {
                            self.g_us[i] = g;
                            self.saturated_since[i] = None;
                        }
                        Reading::Saturated => {
                            // Hold the last good value while the timer runs.
                            self.saturated_since[i].get_or_insert(now);
                        }
                        Reading::Implausible => bad = true,
                    }
                }
                self.fsr_at = Some(now);
                fresh_g = true;
            }
            self.last_bad.fsr = bad;
        }
        let saturated_too_long = self.saturated_since[..n]
            .iter()
            .flatten()
            .any(|&since| now - since > lim.fsr_timeout_s);

        // IMU samples.
        let mut fresh_imu = false;
        let mut fresh_bar = false;
        if let Some(q) = inp.bar {
            self.last_bad.bar = !plausible_quat(q);
            if !self.last_bad.bar {
                if let Some(at) = self.bar_at {
                    self.rate.arrived(now - at, now);
                }
                self.bar = q;
                self.bar_at = Some(now);
                fresh_imu = true;
                fresh_bar = true;
            }
        }
        if let Some(q) = inp.base {
            self.last_bad.base = !plausible_quat(q);
            if !self.last_bad.base {
                if let Some(at) = self.base_at {
                    self.rate.arrived(now - at, now);
                }
                self.base = q;
                self.base_at = Some(now);
                fresh_imu = true;
            }
        }
        let implausible =
            self.last_bad.fsr || self.last_bad.bar || self.last_bad.base || saturated_too_long;
        let sources_seen = self.fsr_at.is_some()
            && self.bar_at.is_some()
            && self.base_at.is_some()
            && inp.remote_link != RemoteLink::Waiting;
        Intake {
            implausible,
            fresh_g,
            fresh_imu,
            fresh_bar,
            stale,
            sources_seen,
        }
    }

    /// Stage 2: the bending angle `θ_b` (offset removed) and its rate, and whether they mean a
    /// fall (SAF-3).
    fn bending(&mut self, fresh_bar: bool, now: f64) -> Bending {
        let lim = self.device.safety;
        let raw = (self.bar_at.is_some() && self.base_at.is_some())
            .then(|| self.device.bend.raw_bend_rad(self.base, self.bar));
        let offset_rad = self
            .offsets
            .as_ref()
            .map_or(0.0, |(_, deg)| crate::rad_from_deg(*deg));
        let theta_b = raw.map(|r| r - offset_rad);
        // The bending rate is measured between bar (torso) samples: the base may report in
        // other rows, and counting those as updates would divide a bar step by half its period.
        // It is taken over at least `fall_rate_window_s` of arrival time, from the older sample
        // that reads it nearest zero (one that arrived late cannot inflate it; after a link gap
        // the candidates reach back before the gap): [`crate::rate`].
        if fresh_bar && let Some(th) = raw {
            self.rate.sample(th, now);
        }
        let theta_rate = self.rate.rate();
        let fall = theta_b.is_some_and(|th| libm::fabs(th) > lim.fall_angle_rad)
            || libm::fabs(theta_rate) > lim.fall_rate_radps
            || !theta_rate.is_finite();
        Bending { raw, theta_b, fall }
    }

    /// Stage 3: offset-corrected conductances, the mapping (with a complete profile and a
    /// bending angle) and the smoothing of its command.
    ///
    /// With `smoothing = "one_euro"` the mapping's inputs `θ_b` and `δ` are filtered and the
    /// command is not; with the stop assist, the command is exactly zero once `θ_b` has stayed
    /// in the dead zone for `zero_after_s`. Safety (dead zone, over-bend) reads the unfiltered
    /// `θ_b`.
    fn map_and_smooth(&mut self, theta_b: Option<f64>, dt: Option<f64>, now: f64) -> Mapped {
        let n = self.device.fsr_count();
        let mut lambda = [0.0f64; MAX_FSRS];
        for i in 0..n {
            let off = self.offsets.as_ref().map_or(0.0, |(o, _)| o[i]) + self.offset_shift[i];
            lambda[i] = offset_corrected(self.g_us[i], off);
        }
        let t_in = &self.device.thresholds;
        let in_dead_zone = theta_b.is_some_and(|th| th >= t_in.bt && th <= t_in.ft);
        let one_euro = self.device.smoothing == SmoothingMode::OneEuro;
        let speeds = self.speeds();
        if theta_b.is_none() {
            self.euro_theta.reset();
        }
        let (map, contact) = match (&self.mapping, theta_b) {
            (Some(m), Some(th)) if one_euro => {
                let c = m.contact(&lambda[..n]);
                let dt = dt.unwrap_or(f64::NAN);
                // θ_b in units of θ_FM_d, δ in sensor-location units: one beta serves both.
                let scale = self.device.theta_fm_default;
                let th = self.euro_theta.step(th / scale, dt) * scale;
                let c = match c {
                    Contact::At { delta } => Contact::At {
                        delta: self.euro_delta.step(delta, dt),
                    },
                    Contact::None => {
                        self.euro_delta.reset();
                        Contact::None
                    }
                };
                let o = m.command(th, c, speeds);
                (Some(o), o.contact)
            }
            (Some(m), Some(th)) => {
                let o = m.command(th, m.contact(&lambda[..n]), speeds);
                (Some(o), o.contact)
            }
            _ => {
                let ones = [1.0; MAX_FSRS];
                let c = centre_of_pressure(
                    &lambda[..n],
                    &ones[..n],
                    &self.device.locations,
                    self.device.contact_threshold_us,
                );
                (None, matches!(c, Contact::At { .. }))
            }
        };
        let over_bend = theta_b.is_some_and(|th| th >= t_in.fst || th <= t_in.bst);
        let raw = map.map_or((0.0, 0.0), |o| (o.v, o.w));
        let mut smooth = self.smoother.step(raw.0, raw.1, dt.unwrap_or(f64::NAN));
        if let Some(assist) = self.device.stop_assist {
            if in_dead_zone {
                let since = *self.dead_zone_since.get_or_insert(now);
                if now - since >= assist.zero_after_s {
                    self.smoother.reset_to(0.0, 0.0);
                    smooth = (0.0, 0.0);
                }
            } else {
                self.dead_zone_since = None;
            }
        }
        Mapped {
            lambda,
            map,
            contact,
            in_dead_zone,
            over_bend,
            raw,
            smooth,
        }
    }

    /// Stage 3b: shared control (off by default) takes in a new scan and corrects the smoothed
    /// command for obstacles; the supervisor limits what it hands on, and stops the device when
    /// the scan is stale (SAF-12).
    ///
    /// A scan's stamp is on the caller's clock (`t`'s); its age at arrival, `t − stamp`, is
    /// carried over to the controller's monotonic time. A stamp more than `scan_timeout_s` in
    /// the future, or a step without a finite `t`, does not take the scan in; a stamp slightly
    /// ahead (clock jitter) counts as age 0.
    fn shared_control(
        &mut self,
        inp: &Inputs<'_>,
        mapped: &Mapped,
        tick: Tick,
        t: f64,
    ) -> Correction {
        let (v, w) = mapped.smooth;
        if self.shared.config().mode == Mode::Off {
            return Correction::pass(Mode::Off, v, w);
        }
        if let Some(scan) = inp.scan {
            let age = t - scan.stamp;
            if age.is_finite() && age >= -self.shared.config().scan_timeout_s {
                self.shared.take_scan_stamped(scan, tick.now - age.max(0.0));
            }
        }
        let limits = self.supervisor.speed_limits();
        self.shared.correct(
            mapped.smooth,
            self.supervisor.command(),
            limits,
            tick.now,
            tick.dt,
        )
    }

    /// Stage 4: button gestures (only while disarmed or armed) and the running calibrations.
    fn gestures_and_calibration(
        &mut self,
        inp: &Inputs<'_>,
        now: f64,
        intake: &Intake,
        bending: &Bending,
        mapped: &Mapped,
    ) -> Calib {
        let n = self.device.fsr_count();
        let mut event = None;
        let mut notice = None;
        // A request from the display stands for the gesture that starts the same calibration.
        let requested = inp.calibrate.map(|k| match k {
            CalibrationKind::Neutral => Gesture::Long,
            CalibrationKind::Direction => Gesture::Double,
        });
        let gesture = self.gestures.update(inp.button, now).or(requested);
        if gesture == Some(Gesture::Hold) {
            notice = self.select_next_profile(now);
        } else if let Some(g) = gesture {
            // A calibration commands zero at once (SAF-11), so it starts only at rest: never
            // while the device still brakes (SAF-9 allows no harder stop).
            event = Some(match self.at_rest() {
                Ok(()) => self.start_calibration(g, now),
                Err(state) => CalibrationEvent::Rejected(
                    match g {
                        Gesture::Double => CalibrationKind::Direction,
                        Gesture::Long | Gesture::Hold => CalibrationKind::Neutral,
                    },
                    Rejection::NotAtRest { state },
                ),
            });
        }

        // Feed running calibrations.
        let mut cue = Cue::IDLE;
        if let Some(cal) = &mut self.neutral {
            let g = intake.fresh_g.then_some(&self.g_us[..n]);
            let th = if intake.fresh_imu { bending.raw } else { None };
            match cal.update(now, g, th) {
                None => cue = cal.cue(now),
                Some(result) => {
                    self.neutral = None;
                    let kind = CalibrationKind::Neutral;
                    let outcome = result.and_then(|r| {
                        let offsets = Some((r.fsr_offsets_us, deg_from_rad(r.theta_b_offset)));
                        self.install(offsets, self.directions.clone())
                    });
                    if outcome.is_ok() {
                        // New calibrated offsets: tracking starts again from them.
                        self.offset_shift = [0.0; MAX_FSRS];
                        self.asked_neutral = false;
                        self.beyond_bounds = 0;
                    }
                    event = Some(match outcome {
                        Ok(()) => CalibrationEvent::Accepted(kind),
                        Err(e) => CalibrationEvent::Rejected(kind, e),
                    });
                }
            }
        } else if self.direction_active {
            let l = intake.fresh_g.then_some(&mapped.lambda[..n]);
            let th = if intake.fresh_imu {
                bending.theta_b
            } else {
                None
            };
            let result = match &self.offsets {
                Some((o, th0)) => self.direction.update(now, l, th, &self.device, (o, *th0)),
                None => Some(Err(Rejection::NeedsNeutral)),
            };
            match result {
                None => cue = self.direction.cue(now),
                Some(result) => {
                    self.direction_active = false;
                    let kind = CalibrationKind::Direction;
                    let outcome = result.and_then(|s| self.install(self.offsets.clone(), Some(s)));
                    event = Some(match outcome {
                        Ok(()) => CalibrationEvent::Accepted(kind),
                        Err(e) => CalibrationEvent::Rejected(kind, e),
                    });
                }
            }
        }
        Calib { event, cue, notice }
    }

    /// Stage 5: the supervisor decides the command (it has the last word); a fault or e-stop
    /// aborts a running calibration, and the smoothing filter is pulled to what the device may
    /// do.
    #[allow(clippy::too_many_arguments)]
    fn supervise(
        &mut self,
        inp: &Inputs<'_>,
        tick: Tick,
        intake: &Intake,
        bending: &Bending,
        mapped: &Mapped,
        correction: &Correction,
        mut calib: Calib,
    ) -> (Decision, Calib) {
        let reset_edge = inp.reset && !self.reset_prev;
        self.reset_prev = inp.reset;
        let cond = Conditions {
            tick,
            profile_ready: self.mapping.is_some(),
            sources_seen: intake.sources_seen,
            stale: intake.stale,
            implausible: intake.implausible,
            fall: bending.fall,
            estop: inp.estop,
            reset_edge,
            over_bend: mapped.over_bend,
            in_dead_zone: mapped.in_dead_zone,
            calibrating: self.calibrating(),
            contact: mapped.contact,
            scan_stale: correction.stale,
        };
        let d = self.supervisor.step(&cond, (correction.v, correction.w));

        // A fault or e-stop aborts a running calibration (the old profile stays).
        if matches!(d.state, State::Fault | State::Estop) && self.calibrating() {
            let kind = if self.neutral.is_some() {
                CalibrationKind::Neutral
            } else {
                CalibrationKind::Direction
            };
            self.neutral = None;
            self.direction_active = false;
            calib.cue = Cue::IDLE;
            calib.event = Some(CalibrationEvent::Rejected(
                kind,
                Rejection::Interrupted {
                    rule: d.rule.map_or("a fault", Rule::id),
                },
            ));
        }
        // The filter never holds a speed the rider is not allowed to drive.
        if !matches!(d.state, State::Driving | State::Armed) {
            self.smoother.reset_to(d.v, d.w);
            self.euro_theta.reset();
            self.euro_delta.reset();
        }
        (d, calib)
    }

    /// Stage 6: offset tracking. Only while the supervisor has decided `armed` (at rest, the
    /// command zero), `θ_b` is in the dead zone and no calibration runs: the FSR samples of
    /// such a stretch are collected, and once it has lasted `quiet_s` with every channel
    /// steady (standard deviation at most `max_sd_us`), the offsets move `gain` of the way to
    /// the stretch's mean, clamped to their bounds around the calibrated values (and never
    /// below zero). A channel whose mean lies beyond its bound stops the adjustment and asks
    /// for a neutral calibration (once, until one is made, and only after
    /// [`NEUTRAL_REQUEST_STRETCHES`] such stretches in a row). Any other step ends the stretch.
    fn track_offsets(
        &mut self,
        d: &Decision,
        intake: &Intake,
        mapped: &Mapped,
        now: f64,
    ) -> Option<Notice> {
        let cfg = self.device.offset_tracking?;
        let resting = d.state == State::Armed
            && (d.v, d.w) == (0.0, 0.0)
            && mapped.in_dead_zone
            && !self.calibrating();
        let Some((cal, _)) = self.offsets.as_ref().filter(|_| resting) else {
            self.quiet = Quiet::NONE;
            return None;
        };
        let n = self.device.fsr_count();
        let q = &mut self.quiet;
        let since = *q.since.get_or_insert(now);
        if intake.fresh_g {
            q.n = q.n.saturating_add(1);
            let k = f64::from(q.n);
            for i in 0..n {
                let x = self.g_us[i];
                let dm = x - q.mean[i];
                q.mean[i] += dm / k;
                q.m2[i] += dm * (x - q.mean[i]);
            }
        }
        if now - since < cfg.quiet_s || q.n < 2 {
            return None;
        }
        let stretch = *q;
        self.quiet = Quiet {
            since: Some(now),
            ..Quiet::NONE
        };
        let var_max = cfg.max_sd_us * cfg.max_sd_us;
        let steady = (0..n).all(|i| stretch.m2[i] / f64::from(stretch.n - 1) <= var_max);
        if !steady {
            return None;
        }
        // Any channel beyond its bound: leave the offsets, ask for a neutral calibration.
        let mut worst: Option<(usize, f64, f64, f64)> = None;
        for i in 0..n {
            let off_by = stretch.mean[i] - cal[i];
            let bound = cfg.bound_us(cal[i]);
            let excess = libm::fabs(off_by) - bound;
            if excess > 0.0 && worst.is_none_or(|w| excess > w.3) {
                worst = Some((i, off_by, bound, excess));
            }
        }
        if let Some((i, off_by_us, bound_us, _)) = worst {
            // One resting posture off the neutral one is not drift: ask only when it persists.
            self.beyond_bounds = self.beyond_bounds.saturating_add(1);
            if self.asked_neutral || self.beyond_bounds < NEUTRAL_REQUEST_STRETCHES {
                return None;
            }
            self.asked_neutral = true;
            return Some(Notice::NeedsNeutral {
                channel: i as u8,
                off_by_us,
                bound_us,
            });
        }
        self.beyond_bounds = 0;
        let mut next = self.offset_shift;
        let mut most: Option<(usize, f64)> = None;
        for i in 0..n {
            let bound = cfg.bound_us(cal[i]);
            // Never below a zero offset either (that would read pressure nobody applies).
            let low = -(bound.min(cal[i].max(0.0)));
            let old = self.offset_shift[i];
            let new = (old + cfg.gain * (stretch.mean[i] - cal[i] - old))
                .min(bound)
                .max(low);
            if !new.is_finite() {
                continue;
            }
            next[i] = new;
            let change = new - old;
            if most.is_none_or(|m| libm::fabs(change) > libm::fabs(m.1)) {
                most = Some((i, change));
            }
        }
        // Changes too small to matter are not made, so every change is reported.
        let (i, change_us) = most.filter(|m| libm::fabs(m.1) >= MIN_ADJUSTMENT_US)?;
        self.offset_shift = next;
        Some(Notice::OffsetsAdjusted {
            channel: i as u8,
            change_us,
            shift_us: next[i],
        })
    }

    /// The step's output: the supervisor's command and every internal.
    fn output(
        &self,
        d: &Decision,
        bending: &Bending,
        mapped: &Mapped,
        calib: Calib,
        now: f64,
    ) -> Output {
        let m = mapped.map.unwrap_or(MapOutput {
            delta: None,
            p: 0.0,
            theta_fm: self.device.theta_fm_default,
            w_v: 0.0,
            w_w: 0.0,
            v: 0.0,
            w: 0.0,
            over_bend: mapped.over_bend,
            contact: mapped.contact,
            posture: None,
        });
        Output {
            v: d.v,
            w: d.w,
            v_raw: mapped.raw.0,
            w_raw: mapped.raw.1,
            v_smooth: mapped.smooth.0,
            w_smooth: mapped.smooth.1,
            theta_b: bending.theta_b,
            theta_rate: self.rate.rate(),
            delta: m.delta,
            p: m.p,
            w_v: m.w_v,
            w_w: m.w_w,
            contact: mapped.contact,
            lambda: mapped.lambda[..self.device.fsr_count()]
                .iter()
                .copied()
                .collect(),
            theta_fm: mapped.map.map(|m| m.theta_fm),
            over_bend: mapped.over_bend,
            state: d.state,
            rule: d.rule,
            cue: Cue {
                drive_profile: (now < self.announce_until).then_some(self.drive_profile as u8 + 1),
                ..calib.cue
            },
            event: calib.event,
            notice: calib.notice,
            drive_profile: (!self.device.drive_profiles.is_empty())
                .then_some(self.drive_profile as u8),
            correction: Correction::pass(Mode::Off, mapped.smooth.0, mapped.smooth.1),
        }
    }
}
