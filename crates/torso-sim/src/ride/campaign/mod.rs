//! Fault campaigns in the closed loop (`torso ride --campaign faults`): torso sessions on the
//! paper's tasks, each with a fault (or two) from the [`catalogue`] injected at a random time,
//! and every control step checked by an [`oracle`] written apart from the supervisor.
//!
//! The faults go in where the device's runtime hands the controller its inputs: a
//! [`Brain`] wraps the same `Controller::step`, changes the step's `Inputs` as the fault says
//! (a silent IMU, a shorted FSR, a stalled loop that does not step at all, …) and hands the
//! command back to the ride. A fall is the world's (`faults.fall_at_s`): the simulated trunk
//! falls. Sessions are drawn from the seed alone and run in fixed batches, so the report is the
//! same whatever the thread count.
//!
//! ```
//! use torso_core::config::DeviceConfig;
//! use torso_sim::ride::World;
//! use torso_sim::ride::campaign::{CampaignSpec, FaultClass, run_campaign};
//!
//! let device = DeviceConfig::default().validate().unwrap();
//! let spec = CampaignSpec {
//!     steps: 20_000,
//!     seed: 3,
//!     classes: vec![FaultClass::Estop],
//!     ..CampaignSpec::default()
//! };
//! let report = run_campaign(&World::default(), &device, &spec, None, &|_| {});
//! assert!(report.steps >= 20_000);
//! assert_eq!(report.violations.len(), 0);
//! ```

pub mod catalogue;
pub mod oracle;
pub mod report;

pub use catalogue::{Expect, Fault, FaultClass, Sensed};
pub use oracle::{Oracle, Violation};
pub use report::{CampaignReport, ClassReport};

use super::rng::Rng;
use super::session::{Brain, SessionSpec, Task, run_with};
use super::{Interface, Traits, World};
use catalogue::{Memory, apply, stalls};
use rayon::prelude::*;
use torso_core::config::Device;
use torso_core::controller::{Controller, Inputs, Output};
use torso_core::profile::ProfileFile;
use torso_core::supervisor::State;

/// Sessions run per batch (fixed, so the sessions drawn do not depend on the threads).
pub const BATCH: usize = 8;

/// Onsets while driving are drawn in `[DRIVE_FROM_S, DRIVE_TO_S)` (s; measured: the default
/// riders start driving 42–44 s into a session, after calibrating and arming).
pub const DRIVE_FROM_S: f64 = 42.0;
/// See [`DRIVE_FROM_S`].
pub const DRIVE_TO_S: f64 = 70.0;

/// Riders the sessions are drawn from (`Traits::draw` with the campaign's seed).
pub const RIDERS: usize = 40;

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignSpec {
    /// Control steps to check in all (the campaign stops after the batch that reaches it).
    pub steps: u64,
    /// The seed: sessions, riders, faults and noise derive from it.
    pub seed: u64,
    /// The fault classes drawn from (uniformly).
    pub classes: Vec<FaultClass>,
    /// Every third session has two faults instead of one.
    pub pairs: bool,
    /// A mutation of the controller for testing the oracle: `None` for the real one.
    pub mutation: Option<Mutation>,
}

impl Default for CampaignSpec {
    fn default() -> Self {
        CampaignSpec {
            steps: 100_000_000,
            seed: 1,
            classes: FaultClass::ALL.to_vec(),
            pairs: true,
            mutation: None,
        }
    }
}

/// A broken controller, to show the oracle catches what the rules are there for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mutation {
    /// The controller never sees the faults (its rules are as good as switched off; a falling
    /// rider's bar IMU shows the bend from before the fall): the oracle still judges the
    /// faulted inputs.
    Blind,
    /// The command is scaled by 1.5 after the supervisor (the limits switched off).
    Unlimited,
    /// The e-stop input never reaches the controller (SAF-7 switched off).
    IgnoreEstop,
}

/// One session's faults and what came of them.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FaultOutcome {
    /// The fault.
    pub fault: Fault,
    /// It showed in the inputs of a step the controller ran (its onset came before the session
    /// ended, and it reached the controller).
    pub injected: bool,
    /// The controller went to a stop (stopping, fault, e-stop) while it was on or, for a
    /// fault that must stop the device, after it was seen; for a lost contact, it reported
    /// no contact (SAF-6 zeroes the command without a state of its own). `stopped` in JSON.
    #[serde(rename = "stopped")]
    pub detected: bool,
    /// From the fault being seen in the inputs to its detection (s).
    pub latency_s: Option<f64>,
    /// Distance the device moved from detection to standstill (m).
    pub stop_distance_m: Option<f64>,
}

/// One session of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOutcome {
    /// Its index in the campaign.
    pub index: usize,
    /// Control steps checked.
    pub steps: u64,
    /// Its faults.
    pub faults: Vec<FaultOutcome>,
    /// What the oracle found.
    pub violations: Vec<(usize, Violation)>,
}

/// Progress after each batch: steps checked, faults injected, violations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tally {
    /// Control steps checked so far.
    pub steps: u64,
    /// Faults injected so far.
    pub injected: u64,
    /// Violations so far.
    pub violations: u64,
}

/// The draw of session `index`: its rider, task and faults.
pub fn draw_session(
    world: &World,
    device: &Device,
    spec: &CampaignSpec,
    index: usize,
) -> (SessionSpec, Vec<Fault>) {
    let mut rng = Rng::new(spec.seed, &["campaign", &index.to_string()]);
    let rider = (rng.uniform() * RIDERS as f64) as usize % RIDERS;
    let task = [Task::Path, Task::Transfer, Task::Stop][(rng.uniform() * 3.0) as usize % 3];
    let n = if spec.pairs && index % 3 == 2 { 2 } else { 1 };
    let classes = if spec.classes.is_empty() {
        FaultClass::ALL.to_vec()
    } else {
        spec.classes.clone()
    };
    let mut drawn: Vec<FaultClass> = Vec::new();
    let faults = (0..n)
        .map(|_| {
            // Two faults of a session are of two classes (where there are two to draw from).
            let mut c = classes[(rng.uniform() * classes.len() as f64) as usize % classes.len()];
            while drawn.contains(&c) && classes.len() > drawn.len() {
                c = classes[(rng.uniform() * classes.len() as f64) as usize % classes.len()];
            }
            drawn.push(c);
            // Most onsets while the rider drives (the riders calibrate for the first 40 s or
            // so and the stop task ends near 70 s), some during calibration and arming.
            let (from, to) = if rng.chance(0.8) {
                (DRIVE_FROM_S, DRIVE_TO_S)
            } else {
                (2.0, DRIVE_FROM_S)
            };
            Fault::draw(c, from, to, device.fsr_count(), &mut rng)
        })
        .collect();
    let session = SessionSpec {
        traits: Traits::draw(world, spec.seed, rider),
        interface: Interface::Torso,
        task,
        seed: super::rng::derive(spec.seed, &["campaign-session", &index.to_string()]),
    };
    (session, faults)
}

/// The controller with the faults between it and the ride, and the oracle watching.
struct Faulty<'a> {
    ctl: Controller,
    device: &'a Device,
    faults: Vec<(Fault, catalogue::Expect)>,
    memory: Vec<Memory>,
    seen: Vec<Option<f64>>,
    detected: Vec<Option<f64>>,
    distance: Vec<(f64, bool)>,
    /// The fault ended before the device stood still (no stop distance).
    cut: Vec<bool>,
    oracle: Oracle,
    violations: Vec<(usize, Violation)>,
    last: Option<Output>,
    mutation: Option<Mutation>,
    pose_v: f64,
    last_t: f64,
    /// Every step's inputs as given to the controller and its command, when recording.
    record: Option<Vec<Step>>,
    /// The last bar sample before a fall (for the `Blind` mutation).
    before_fall: Option<torso_core::bend::Quat>,
    /// The newest bar and base samples given to the controller (for the oracle's bend).
    bar_base: (
        Option<torso_core::bend::Quat>,
        Option<torso_core::bend::Quat>,
    ),
}

impl Faulty<'_> {
    fn stop_state(o: &Output) -> bool {
        matches!(o.state, State::Stopping | State::Fault | State::Estop)
    }
}

impl Brain for Faulty<'_> {
    fn step(&mut self, inputs: &Inputs, t: f64) -> Output {
        let dt = t - self.last_t;
        self.last_t = t;
        // Distance from detection to standstill (the device's own odometry); a stop that does
        // not latch (a lost contact) and ends first has none: the rider drove on.
        for (i, (moved, still)) in self.distance.iter_mut().enumerate() {
            if self.detected[i].is_none() || *still || self.cut[i] {
                continue;
            }
            let (f, expect) = &self.faults[i];
            if matches!(expect, catalogue::Expect::Stop { latched: false, .. }) && t >= f.end_s {
                self.cut[i] = true;
                continue;
            }
            *moved += self.pose_v.abs() * dt;
            *still = self.pose_v.abs() < 0.01;
        }
        if self.faults.iter().any(|(f, _)| stalls(f, t))
            && let Some(last) = &self.last
        {
            // The loop does not run: the drive keeps the last command it was sent.
            self.oracle.skipped();
            return last.clone();
        }
        let clean = Sensed {
            volts: inputs.fsr_volts.map(<[f64]>::to_vec),
            bar: inputs.bar,
            base: inputs.base,
            button: inputs.button,
            estop: inputs.estop,
            reset: inputs.reset,
            remote_link: inputs.remote_link,
        };
        let mut s = clean.clone();
        for (i, (f, _)) in self.faults.iter().enumerate() {
            apply(f, &mut self.memory[i], t, self.device, &mut s);
        }
        // What the controller is given shows the fault (one fault can hide another: a lost
        // contact zeroes a shorted channel); a rule's clock runs while it shows without a break.
        for (i, (f, expect)) in self.faults.iter().enumerate() {
            if visible(f, t, &s, self.device) {
                if self.seen[i].is_none() {
                    self.seen[i] = Some(t);
                    self.oracle.seen(i, *expect, t);
                }
            } else if self.seen[i].is_some() && self.oracle.unseen(i, t) {
                self.seen[i] = None;
            }
        }
        let falling = self
            .faults
            .iter()
            .any(|(f, _)| f.class == FaultClass::RiderFalls && t >= f.onset_s);
        if !falling && clean.bar.is_some() {
            self.before_fall = clean.bar;
        }
        // What a mutated controller is given instead (built only for a mutation).
        let mutated = match self.mutation {
            Some(Mutation::Blind) => {
                let mut blind = clean.clone();
                if falling && blind.bar.is_some() {
                    blind.bar = self.before_fall;
                }
                Some(blind)
            }
            Some(Mutation::IgnoreEstop) => Some(Sensed {
                estop: false,
                ..s.clone()
            }),
            Some(Mutation::Unlimited) | None => None,
        };
        let given = mutated.as_ref().unwrap_or(&s);
        let inp = Inputs {
            fsr_volts: given.volts.as_deref(),
            bar: given.bar,
            base: given.base,
            button: given.button,
            estop: given.estop,
            reset: given.reset,
            remote_link: given.remote_link,
            ..*inputs
        };
        let mut o = self.ctl.step(&inp, t);
        if let Some(r) = self.record.as_mut() {
            r.push(Step {
                t,
                given: given.clone(),
                command: (o.v, o.w),
            });
        }
        if self.mutation == Some(Mutation::Unlimited) {
            o.v *= 1.5;
            o.w *= 1.5;
        }
        for (i, (f, expect)) in self.faults.iter().enumerate() {
            let Some(seen) = self.seen[i] else { continue };
            if self.detected[i].is_some() {
                continue;
            }
            let lets_go = f.class == FaultClass::RiderLetsGo;
            let stop = if lets_go {
                // SAF-6 is no state: the controller reports the contact gone.
                o.delta.is_none()
            } else {
                Faulty::stop_state(&o)
            };
            let watching = f.on(t) || !matches!(expect, catalogue::Expect::Limits) && !lets_go;
            if stop && watching {
                self.detected[i] = Some(t - seen);
                self.distance[i] = (0.0, self.pose_v.abs() < 0.01);
            }
        }
        // Still in what the controller is given: for the faults seen on every step, as it
        // shows; for those seen only on some (a corrupt sample), while on.
        let shows: Vec<bool> = self
            .faults
            .iter()
            .map(|(f, _)| match f.class {
                FaultClass::FsrShorted
                | FaultClass::RiderLetsGo
                | FaultClass::AdcStalled
                | FaultClass::Estop
                | FaultClass::HeartbeatLost => visible(f, t, &s, self.device),
                _ => f.on(t),
            })
            .collect();
        if s.bar.is_some() {
            self.bar_base.0 = s.bar;
        }
        if s.base.is_some() {
            self.bar_base.1 = s.base;
        }
        let theta = match self.bar_base {
            (Some(bar), Some(base)) if bar.is_finite() && base.is_finite() => {
                Some(self.device.bend.raw_bend_rad(base, bar))
            }
            _ => None,
        };
        self.oracle.bend(t, theta);
        for v in self
            .oracle
            .check(t, (s.reset, s.estop), (o.v, o.w), &self.faults, &shows)
        {
            let i = v
                .fault
                .as_ref()
                .and_then(|n| self.faults.iter().position(|(f, _)| f.class.name() == n))
                .unwrap_or(usize::MAX);
            self.violations.push((i, v));
        }
        self.last = Some(o.clone());
        o
    }
    fn profile(&self) -> Option<ProfileFile> {
        self.ctl.profile()
    }
    fn pose(&mut self, pose: [f64; 5]) {
        self.pose_v = pose[3];
    }
}

/// Whether the fault shows in this step's inputs, as given to the controller (when the rules'
/// clocks start).
fn visible(f: &Fault, t: f64, s: &Sensed, device: &Device) -> bool {
    use catalogue::Which;
    let imu = match f.imu {
        Which::Bar => s.bar,
        Which::Base => s.base,
    };
    let on = f.on(t);
    match f.class {
        // Between samples nothing shows; the rule acts on the first corrupt one.
        FaultClass::ImuNonFinite | FaultClass::ImuImplausible => on && imu.is_some(),
        FaultClass::LoopStall => t >= f.end_s,
        FaultClass::FsrShorted => {
            on && s.volts.as_ref().and_then(|v| v.get(f.channel)).copied()
                == Some(device.divider.supply_voltage)
        }
        FaultClass::RiderLetsGo => {
            on && s
                .volts
                .as_ref()
                .is_some_and(|v| v.iter().all(|&x| x == 0.0))
        }
        FaultClass::AdcStalled => on && s.volts.is_none(),
        FaultClass::Estop => on && s.estop,
        FaultClass::HeartbeatLost => {
            on && s.remote_link == torso_core::controller::RemoteLink::Silent
        }
        _ => on,
    }
}

/// One control step as the controller had it: the inputs it was given and its command (for
/// writing a session out as frames that `torso replay` runs through the controller again).
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Session time (s).
    pub t: f64,
    /// The inputs given to `Controller::step` (faults applied).
    pub given: Sensed,
    /// The command that came out `(v, w)`.
    pub command: (f64, f64),
}

/// Runs session `index` of the campaign.
pub fn run_session(
    world: &World,
    device: &Device,
    spec: &CampaignSpec,
    index: usize,
) -> SessionOutcome {
    session(world, device, spec, index, false).0
}

/// [`run_session`], with every step the controller ran: its inputs and command.
pub fn record_session(
    world: &World,
    device: &Device,
    spec: &CampaignSpec,
    index: usize,
) -> (SessionOutcome, Vec<Step>) {
    session(world, device, spec, index, true)
}

fn session(
    world: &World,
    device: &Device,
    spec: &CampaignSpec,
    index: usize,
    record: bool,
) -> (SessionOutcome, Vec<Step>) {
    let (session, faults) = draw_session(world, device, spec, index);
    let mut w = world.clone();
    if let Some(f) = faults.iter().find(|f| f.class == FaultClass::RiderFalls) {
        w.faults.fall_at_s = Some(f.onset_s);
    }
    let n = faults.len();
    let Ok(ctl) = Controller::new(device.clone(), None) else {
        let none = SessionOutcome {
            index,
            steps: 0,
            faults: Vec::new(),
            violations: Vec::new(),
        };
        return (none, Vec::new());
    };
    let mut brain = Faulty {
        ctl,
        device,
        faults: faults
            .iter()
            .map(|f| (f.clone(), f.class.expect(device)))
            .collect(),
        memory: vec![Memory::default(); n],
        seen: vec![None; n],
        detected: vec![None; n],
        distance: vec![(0.0, false); n],
        cut: vec![false; n],
        oracle: Oracle::new(device, n),
        violations: Vec::new(),
        last: None,
        mutation: spec.mutation,
        pose_v: 0.0,
        last_t: 0.0,
        bar_base: (None, None),
        before_fall: None,
        record: record.then(Vec::new),
    };
    run_with(&w, device, &session, None, Some(&mut brain));
    let outcomes = faults
        .into_iter()
        .enumerate()
        .map(|(i, fault)| {
            // Injected: it showed in what the controller was given (a corrupt sample that
            // never came, or a lost contact inside a stalled loop, never reached it).
            let injected = brain.seen[i].is_some();
            let latency_s = brain.detected[i];
            FaultOutcome {
                injected,
                detected: latency_s.is_some(),
                latency_s,
                stop_distance_m: brain.distance[i].1.then_some(brain.distance[i].0),
                fault,
            }
        })
        .collect();
    let outcome = SessionOutcome {
        index,
        steps: brain.oracle.checked,
        faults: outcomes,
        violations: brain.violations,
    };
    (outcome, brain.record.unwrap_or_default())
}

/// Runs the campaign: batches of [`BATCH`] sessions (in parallel on `threads`, or rayon's
/// default) until `spec.steps` control steps are checked; `progress` hears after each batch.
pub fn run_campaign(
    world: &World,
    device: &Device,
    spec: &CampaignSpec,
    threads: Option<usize>,
    progress: &(dyn Fn(Tally) + Sync),
) -> CampaignReport {
    let go = || {
        let mut sessions: Vec<SessionOutcome> = Vec::new();
        let mut tally = Tally::default();
        while tally.steps < spec.steps {
            let first = sessions.len();
            let batch: Vec<SessionOutcome> = (first..first + BATCH)
                .into_par_iter()
                .map(|i| run_session(world, device, spec, i))
                .collect();
            for s in &batch {
                tally.steps += s.steps;
                tally.injected += s.faults.iter().filter(|f| f.injected).count() as u64;
                tally.violations += s.violations.len() as u64;
            }
            let stuck = batch.iter().all(|s| s.steps == 0);
            sessions.extend(batch);
            progress(tally);
            if stuck {
                break;
            }
        }
        CampaignReport::from_sessions(spec, &sessions)
    };
    match threads.and_then(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build().ok()) {
        Some(pool) => pool.install(go),
        None => go(),
    }
}
