//! The `sim` source: the ride simulation's rider, sensors and device, stepped in real time by
//! the loop. The simulation runs on its own thread; at each control step it hands the loop the
//! sensor inputs of that step and waits for the command, which it then applies to the simulated
//! device. The controller is the loop's: the simulation has none of its own.

use super::source::{Ended, Pose, Source};
use crate::frames::Frame;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, OnceLock};
use std::thread::JoinHandle;
use torso_core::config::Device;
use torso_core::controller::{Controller, Inputs, Output};
use torso_core::profile::ProfileFile;
use torso_sim::ride::{Brain, Interface, Session, SessionSpec, Task, Traits, World, run_with};

/// The loop's answer to one simulated step.
struct Reply {
    output: Output,
    profile: Option<ProfileFile>,
}

/// The simulation's side: sends the inputs, waits for the loop's output.
struct Rendezvous {
    inputs: SyncSender<(Frame, Pose)>,
    pose: Pose,
    course: Arc<OnceLock<Vec<(f64, f64)>>>,
    replies: Receiver<Reply>,
    profile: Option<ProfileFile>,
    idle: Output,
    closed: bool,
}

impl Brain for Rendezvous {
    fn step(&mut self, inputs: &Inputs, t: f64) -> Output {
        let frame = Frame {
            t,
            fsr: inputs
                .fsr_volts
                .and_then(|v| torso_core::Channels::from_slice(v).ok()),
            bar: inputs.bar,
            base: inputs.base,
            button: inputs.button,
            estop: inputs.estop,
            reset: inputs.reset,
            ..Default::default()
        };
        if self.closed || self.inputs.send((frame, self.pose)).is_err() {
            self.closed = true;
            return self.idle.clone();
        }
        match self.replies.recv() {
            Ok(r) => {
                if r.profile.is_some() {
                    self.profile = r.profile;
                }
                r.output
            }
            Err(_) => {
                self.closed = true;
                self.idle.clone()
            }
        }
    }

    fn profile(&self) -> Option<ProfileFile> {
        self.profile.clone()
    }

    fn stopped(&self) -> bool {
        self.closed
    }

    fn course(&mut self, reference: &[(f64, f64)]) {
        let _ = self.course.set(reference.to_vec());
    }

    fn pose(&mut self, [x, y, heading, v, w]: [f64; 5]) {
        self.pose = Pose {
            x,
            y,
            heading,
            v,
            w,
        };
    }
}

/// What the simulated rider does.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// The world (device, course, sensors, riders).
    pub world: World,
    /// The task.
    pub task: Task,
    /// Seed of the rider and the noise.
    pub seed: u64,
    /// Which rider of the seed's population (0: the first).
    pub rider: usize,
    /// Calibrate through the button first instead of starting with the rider's own profile.
    pub calibrate: bool,
    /// A profile the rider brings instead (overrides both).
    pub profile: Option<ProfileFile>,
}

/// The simulation thread and the loop's end of the rendezvous with it: the `sim` source uses
/// its inputs directly, the `emulated` source puts them into the emulated chips.
pub struct SimLink {
    inputs: Receiver<(Frame, Pose)>,
    pose: Option<Pose>,
    course: Arc<OnceLock<Vec<(f64, f64)>>>,
    replies: Option<SyncSender<Reply>>,
    thread: Option<JoinHandle<Session>>,
    /// The profile the simulated rider starts with (`None` with `calibrate`).
    pub start_profile: Option<ProfileFile>,
    pending: bool,
    rider: String,
}

impl SimLink {
    /// Starts the simulation thread for `device`; it waits for the loop's first read.
    pub fn start(device: &Device, o: SimOptions) -> Result<SimLink, String> {
        let traits = Traits::draw(&o.world, o.seed, o.rider);
        let rider = traits.id.clone();
        // The rider's own profile: what a calibration in the simulation gives them.
        let start_profile = if o.profile.is_some() {
            o.profile.clone()
        } else if o.calibrate {
            None
        } else {
            let spec = SessionSpec {
                traits: traits.clone(),
                interface: Interface::Torso,
                task: Task::Stop,
                seed: o.seed,
            };
            // Calibrated on a good day: the world's injected faults are for the run itself.
            let mut calm = o.world.clone();
            calm.faults = Default::default();
            let cal = torso_sim::ride::run(&calm, device, &spec, None);
            match cal.profile {
                Some(p) if cal.calibrated => Some(p),
                _ => {
                    return Err(format!(
                        "rider {rider} (seed {}) could not calibrate in the simulation; try --calibrate or another --seed",
                        o.seed
                    ));
                }
            }
        };
        let idle = Controller::new(device.clone(), None)
            .map_err(|e| e.to_string())?
            .step(&Inputs::default(), 0.0);
        let (in_tx, in_rx) = sync_channel(1);
        let (re_tx, re_rx) = sync_channel(1);
        let spec = SessionSpec {
            traits,
            interface: Interface::Torso,
            task: o.task,
            seed: o.seed,
        };
        let (world, dev, profile) = (o.world, device.clone(), start_profile.clone());
        let course = Arc::new(OnceLock::new());
        let sim_course = course.clone();
        let thread = std::thread::Builder::new()
            .name("torso-sim".into())
            .spawn(move || {
                let mut brain = Rendezvous {
                    inputs: in_tx,
                    pose: Pose::default(),
                    course: sim_course,
                    replies: re_rx,
                    profile: profile.clone(),
                    idle,
                    closed: false,
                };
                run_with(&world, &dev, &spec, profile.as_ref(), Some(&mut brain))
            })
            .map_err(|e| e.to_string())?;
        Ok(SimLink {
            inputs: in_rx,
            pose: None,
            course,
            replies: Some(re_tx),
            thread: Some(thread),
            start_profile,
            pending: false,
            rider,
        })
    }

    /// Ends the simulation and returns what it recorded (rows, legs, safety stops).
    pub fn finish(mut self) -> Option<Session> {
        self.replies.take();
        // Let a simulation blocked on sending its next inputs go.
        while self.inputs.try_recv().is_ok() {}
        let t = self.thread.take()?;
        drop(self.inputs);
        t.join().ok()
    }
}

impl SimLink {
    /// The simulated world's sensor truth for this step (waits for the simulation's step).
    pub fn recv(&mut self) -> Result<Frame, Ended> {
        match self.inputs.recv() {
            Ok((f, pose)) => {
                self.pending = true;
                self.pose = Some(pose);
                Ok(f)
            }
            Err(_) => Err(Ended(format!(
                "the simulated ride of rider {} finished",
                self.rider
            ))),
        }
    }

    /// What the rider perceives and the device does this step (the output's `v`, `w` are what
    /// reaches the simulated device).
    pub fn reply(&mut self, output: &Output, profile: Option<&ProfileFile>) {
        if !self.pending {
            return;
        }
        self.pending = false;
        if let Some(tx) = &self.replies {
            let _ = tx.send(Reply {
                output: output.clone(),
                profile: profile.cloned(),
            });
        }
    }

    /// The simulated device's pose at the last step received.
    pub fn pose(&self) -> Option<Pose> {
        self.pose
    }

    /// The task's reference path, once the simulation has started.
    pub fn course(&self) -> Option<&[(f64, f64)]> {
        self.course.get().map(Vec::as_slice)
    }

    /// The simulated rider's name.
    pub fn rider(&self) -> &str {
        &self.rider
    }
}

/// The `sim` source: the simulated sensors feed the controller directly and its command
/// drives the simulated device.
pub struct SimSource {
    link: SimLink,
}

impl SimSource {
    /// Starts the simulation (see [`SimLink::start`]).
    pub fn start(device: &Device, o: SimOptions) -> Result<SimSource, String> {
        SimLink::start(device, o).map(|link| SimSource { link })
    }

    /// The profile the simulated rider starts with.
    pub fn start_profile(&self) -> Option<ProfileFile> {
        self.link.start_profile.clone()
    }
}

impl Source for SimSource {
    fn name(&self) -> &'static str {
        "sim"
    }

    fn read(&mut self, _t: f64) -> Result<Frame, Ended> {
        self.link.recv()
    }

    fn apply(&mut self, output: &Output, profile: Option<&ProfileFile>) {
        self.link.reply(output, profile);
    }

    fn neutral(&mut self) {
        // The simulated device stops with the simulation (SimLink::finish).
    }

    fn report(&self) -> Vec<String> {
        vec![format!("simulated rider {}", self.link.rider)]
    }

    fn pose(&self) -> Option<Pose> {
        self.link.pose()
    }

    fn course(&self) -> Option<&[(f64, f64)]> {
        self.link.course()
    }
}
