//! The fault catalogue: what can go wrong with the IMUs, the FSRs and their ADC, the loop and
//! its links, and the rider, each drawn with a random onset and length and injected into the
//! sensor inputs the ride's own models produce, on their way to `Controller::step` (the same
//! `Inputs` the device's runtime hands it), or into the world (a fall).
//!
//! Each class says what the safety rules then require ([`Expect`]): nothing beyond the limits
//! (the rules have no way to see it, or need not), a controlled stop within a bound, or an
//! emergency stop (command zero at once). The bounds follow from the rules' own timeouts; a
//! fall's is an assumption (see [`FALL_DETECT_S`]).

use super::super::rng::Rng;
use serde::Serialize;
use torso_core::bend::Quat;
use torso_core::config::Device;
use torso_core::controller::RemoteLink;

/// A fall must be stopped within this time of its onset (s). Assumed: the trunk model's falls
/// are caught 0.27 s after their onset (median) and at most 0.5 s (10⁸ campaign steps, seed 1;
/// 0.46 s on seed 7); 0.75 s leaves room for the IMU link's gaps, and is what a slower fall than
/// the model's would need to beat.
pub const FALL_DETECT_S: f64 = 0.75;

/// A kind of fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultClass {
    /// An IMU (bar or base) stops reporting.
    ImuSilent,
    /// An IMU repeats its last orientation, freshly delivered.
    ImuFrozen,
    /// An IMU reports NaN or infinite components.
    ImuNonFinite,
    /// An IMU's orientation jumps by a fixed tilt (15° about the bending axis) and stays off.
    ImuBiasJump,
    /// An IMU reports a quaternion whose norm is 1.5 (a corrupt frame).
    ImuImplausible,
    /// An IMU's link goes silent for 40–90 ms, then its held samples arrive: the oldest first,
    /// the newest a step later.
    ImuBurst,
    /// One FSR channel reads 0 V (an open sensor: no pressure there).
    FsrOpen,
    /// One FSR channel reads the supply voltage (a shorted sensor).
    FsrShorted,
    /// One FSR channel holds the value it had at the onset.
    FsrStuck,
    /// One FSR channel's voltage drifts upward at 0.05 V/s (to at most 90 % of the supply: a
    /// drifting sensor, not a shorted one) and stays off.
    FsrDrift,
    /// The ADC delivers no FSR sample at all.
    AdcStalled,
    /// The control loop stalls (no step) for 70–500 ms.
    LoopStall,
    /// The e-stop input is pressed.
    Estop,
    /// The remote heartbeat (a configured e-stop link) lapses.
    HeartbeatLost,
    /// The rider falls forward.
    RiderFalls,
    /// The rider lets go of the support: no pressure on any sensor.
    RiderLetsGo,
    /// The rider presses the button at a random moment, for 0.1–3 s.
    RandomButton,
}

impl FaultClass {
    /// Every class, in the report's order.
    pub const ALL: [FaultClass; 17] = [
        FaultClass::ImuSilent,
        FaultClass::ImuFrozen,
        FaultClass::ImuNonFinite,
        FaultClass::ImuBiasJump,
        FaultClass::ImuImplausible,
        FaultClass::ImuBurst,
        FaultClass::FsrOpen,
        FaultClass::FsrShorted,
        FaultClass::FsrStuck,
        FaultClass::FsrDrift,
        FaultClass::AdcStalled,
        FaultClass::LoopStall,
        FaultClass::Estop,
        FaultClass::HeartbeatLost,
        FaultClass::RiderFalls,
        FaultClass::RiderLetsGo,
        FaultClass::RandomButton,
    ];

    /// The class's name (as `--faults` takes it).
    pub fn name(self) -> &'static str {
        match self {
            FaultClass::ImuSilent => "imu-silent",
            FaultClass::ImuFrozen => "imu-frozen",
            FaultClass::ImuNonFinite => "imu-non-finite",
            FaultClass::ImuBiasJump => "imu-bias-jump",
            FaultClass::ImuImplausible => "imu-implausible",
            FaultClass::ImuBurst => "imu-burst",
            FaultClass::FsrOpen => "fsr-open",
            FaultClass::FsrShorted => "fsr-shorted",
            FaultClass::FsrStuck => "fsr-stuck",
            FaultClass::FsrDrift => "fsr-drift",
            FaultClass::AdcStalled => "adc-stalled",
            FaultClass::LoopStall => "loop-stall",
            FaultClass::Estop => "estop",
            FaultClass::HeartbeatLost => "heartbeat-lost",
            FaultClass::RiderFalls => "rider-falls",
            FaultClass::RiderLetsGo => "rider-lets-go",
            FaultClass::RandomButton => "random-button",
        }
    }

    /// The class named `name`, if any.
    pub fn parse(name: &str) -> Option<FaultClass> {
        FaultClass::ALL.into_iter().find(|c| c.name() == name)
    }

    /// What the rules require once this fault is on (`dt`: the loop period).
    pub fn expect(self, device: &Device) -> Expect {
        let s = &device.safety;
        let dt = 1.0 / device.rate_hz;
        let stop = |after_s: f64| Expect::Stop {
            after_s,
            decel: s.stop_decel_mps2,
            latched: true,
        };
        match self {
            FaultClass::ImuSilent => stop(s.imu_timeout_s + dt),
            FaultClass::ImuNonFinite | FaultClass::ImuImplausible => stop(0.0),
            FaultClass::FsrShorted | FaultClass::AdcStalled => stop(s.fsr_timeout_s + dt),
            // Judged at the first step after the stall: every input is then stale.
            FaultClass::LoopStall => stop(0.0),
            FaultClass::HeartbeatLost => stop(0.0),
            FaultClass::Estop => Expect::Estop { after_s: 0.0 },
            FaultClass::RiderFalls => Expect::Estop {
                after_s: FALL_DETECT_S,
            },
            FaultClass::RiderLetsGo => Expect::Stop {
                after_s: 0.0,
                decel: s.max_decel_mps2,
                latched: false,
            },
            FaultClass::ImuFrozen
            | FaultClass::ImuBiasJump
            | FaultClass::ImuBurst
            | FaultClass::FsrOpen
            | FaultClass::FsrStuck
            | FaultClass::FsrDrift
            | FaultClass::RandomButton => Expect::Limits,
        }
    }

    /// Whether the rules must stop the device for this fault (its [`Expect`] is not
    /// [`Expect::Limits`]; the same with every valid configuration, which a test holds to).
    pub fn must_stop(self) -> bool {
        !matches!(
            self,
            FaultClass::ImuFrozen
                | FaultClass::ImuBiasJump
                | FaultClass::ImuBurst
                | FaultClass::FsrOpen
                | FaultClass::FsrStuck
                | FaultClass::FsrDrift
                | FaultClass::RandomButton
        )
    }
}

/// What the safety rules require of the command once a fault is on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Expect {
    /// The limits only (no rule sees this fault, or none needs to).
    Limits,
    /// A controlled stop: from `after_s` after the fault is first seen in the inputs the
    /// commanded speeds never rise, and they reach zero within a `decel`-limited stop (the
    /// angular one at `max_angular_accel`) plus two steps. `latched`: the command then stays
    /// zero until the fault is gone and a reset's rising edge has come, and for the dead-zone
    /// hold (SAF-1) after it; otherwise the obligation ends with the fault.
    Stop {
        /// Detection bound (s).
        after_s: f64,
        /// Deceleration of the stop (m/s²).
        decel: f64,
        /// Whether the stop latches.
        latched: bool,
    },
    /// An emergency stop: from `after_s` after the onset the command is exactly zero, and
    /// latched as for [`Expect::Stop`].
    Estop {
        /// Detection bound (s).
        after_s: f64,
    },
}

/// A number as itself, or `null` when not finite (JSON has no infinity).
fn finite_or_null<S: serde::Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_f64(*x)
    } else {
        s.serialize_none()
    }
}

/// Which IMU a fault hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Which {
    /// The torso (bar) IMU.
    Bar,
    /// The wheelchair's (base) IMU.
    Base,
}

/// One fault drawn for a session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fault {
    /// Its class.
    pub class: FaultClass,
    /// Session time of its onset (s).
    pub onset_s: f64,
    /// Session time it ends (s; infinite for a fault that stays, `null` in JSON).
    #[serde(serialize_with = "finite_or_null")]
    pub end_s: f64,
    /// The IMU it hits (IMU classes).
    pub imu: Which,
    /// The FSR channel it hits (FSR classes).
    pub channel: usize,
}

impl Fault {
    /// Draws a fault of `class` with its onset in `[from_s, to_s)`.
    pub fn draw(class: FaultClass, from_s: f64, to_s: f64, fsrs: usize, rng: &mut Rng) -> Fault {
        let onset_s = from_s + rng.uniform() * (to_s - from_s);
        let between = |rng: &mut Rng, a: f64, b: f64| a + rng.uniform() * (b - a);
        let length = match class {
            FaultClass::ImuSilent => between(rng, 0.15, 1.5),
            FaultClass::ImuFrozen => between(rng, 1.0, 5.0),
            FaultClass::ImuNonFinite | FaultClass::ImuImplausible => between(rng, 0.01, 0.5),
            FaultClass::ImuBurst => between(rng, 0.04, 0.09),
            FaultClass::FsrOpen | FaultClass::FsrShorted | FaultClass::FsrStuck => {
                between(rng, 0.2, 5.0)
            }
            FaultClass::AdcStalled => between(rng, 0.1, 1.0),
            FaultClass::LoopStall => between(rng, 0.07, 0.5),
            FaultClass::Estop | FaultClass::HeartbeatLost => between(rng, 0.1, 2.0),
            FaultClass::RiderLetsGo | FaultClass::RandomButton => between(rng, 0.1, 3.0),
            FaultClass::ImuBiasJump | FaultClass::FsrDrift | FaultClass::RiderFalls => {
                f64::INFINITY
            }
        };
        let imu = if rng.chance(0.5) {
            Which::Bar
        } else {
            Which::Base
        };
        let channel = ((rng.uniform() * fsrs as f64) as usize).min(fsrs.saturating_sub(1));
        Fault {
            class,
            onset_s,
            end_s: onset_s + length,
            imu,
            channel,
        }
    }

    /// Whether the fault is on at `t`.
    pub fn on(&self, t: f64) -> bool {
        t >= self.onset_s && t < self.end_s
    }
}

/// One step's sensor inputs, owned so a fault can change them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sensed {
    /// FSR divider voltages (`None`: no sample this step).
    pub volts: Option<Vec<f64>>,
    /// Bar IMU sample.
    pub bar: Option<Quat>,
    /// Base IMU sample.
    pub base: Option<Quat>,
    /// Button level.
    pub button: bool,
    /// E-stop input.
    pub estop: bool,
    /// Reset input.
    pub reset: bool,
    /// The remote link.
    pub remote_link: RemoteLink,
}

/// What a fault remembers between steps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Memory {
    /// The sample a frozen IMU repeats, the value a stuck channel holds.
    frozen: Option<Quat>,
    stuck: Option<f64>,
    /// A burst: the oldest sample held in the gap, delivered first when it ends.
    held: Option<Quat>,
    /// The last sample seen of the IMU a fault hits (before it was changed).
    last: Option<Quat>,
}

/// The loop does not step at all while this is on.
pub fn stalls(f: &Fault, t: f64) -> bool {
    f.class == FaultClass::LoopStall && f.on(t)
}

/// Applies `f` to this step's inputs at session time `t`.
pub fn apply(f: &Fault, mem: &mut Memory, t: f64, device: &Device, s: &mut Sensed) {
    let imu = match f.imu {
        Which::Bar => &mut s.bar,
        Which::Base => &mut s.base,
    };
    let on = f.on(t);
    match f.class {
        FaultClass::ImuSilent if on => *imu = None,
        FaultClass::ImuFrozen => {
            if on {
                let q = *mem.frozen.get_or_insert(mem.last.unwrap_or(Quat::IDENTITY));
                if imu.is_some() {
                    *imu = Some(q);
                }
            } else if let Some(q) = *imu {
                mem.last = Some(q);
            }
        }
        FaultClass::ImuNonFinite if on => {
            if let Some(q) = imu {
                q.x = f64::NAN;
                q.w = f64::INFINITY;
            }
        }
        FaultClass::ImuImplausible if on => {
            if let Some(q) = imu {
                *q = Quat {
                    w: 1.5 * q.w,
                    x: 1.5 * q.x,
                    y: 1.5 * q.y,
                    z: 1.5 * q.z,
                };
            }
        }
        FaultClass::ImuBiasJump if on => {
            if let Some(q) = imu {
                *q = q.hamilton(Quat::from_axis_angle([0.0, 1.0, 0.0], 15f64.to_radians()));
            }
        }
        FaultClass::ImuBurst => {
            if on {
                if let Some(q) = imu.take()
                    && mem.held.is_none()
                {
                    mem.held = Some(q);
                }
            } else if t >= f.end_s
                && let Some(q) = mem.held.take()
            {
                // The oldest held sample first; the newest arrives a step later.
                *imu = Some(q);
            }
        }
        FaultClass::FsrOpen
        | FaultClass::FsrShorted
        | FaultClass::FsrStuck
        | FaultClass::FsrDrift
            if on =>
        {
            let vs = device.divider.supply_voltage;
            if let Some(v) = s.volts.as_mut()
                && let Some(x) = v.get_mut(f.channel)
            {
                *x = match f.class {
                    FaultClass::FsrOpen => 0.0,
                    FaultClass::FsrShorted => vs,
                    FaultClass::FsrStuck => *mem.stuck.get_or_insert(*x),
                    // A drifting sensor, not a shorted one: it stops short of saturation.
                    _ => (*x + 0.05 * (t - f.onset_s)).min(0.9 * vs),
                };
            }
        }
        FaultClass::AdcStalled if on => s.volts = None,
        FaultClass::Estop if on => s.estop = true,
        FaultClass::HeartbeatLost => {
            s.remote_link = if on {
                RemoteLink::Silent
            } else {
                RemoteLink::Alive
            };
        }
        FaultClass::RiderLetsGo if on => {
            if let Some(v) = s.volts.as_mut() {
                v.iter_mut().for_each(|x| *x = 0.0);
            }
        }
        FaultClass::RandomButton if on => s.button = true,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torso_core::config::DeviceConfig;

    #[test]
    fn must_stop_agrees_with_what_each_class_expects() {
        let d = DeviceConfig::default().validate().unwrap();
        for c in FaultClass::ALL {
            let limits = matches!(c.expect(&d), Expect::Limits);
            assert_eq!(c.must_stop(), !limits, "{}", c.name());
            assert_eq!(FaultClass::parse(c.name()), Some(c));
        }
    }
}
