//! The closed-loop ride simulation: simulated riders drive a simulated device through the
//! real controller, on the paper's tasks.
//!
//! - [`params`]: every parameter with its default and whether it is sourced or assumed.
//! - [`course`]: the figure-8 and the straight paths of the other tasks.
//! - [`vehicle`]: the differential drive behind its low-level velocity loop.
//! - [`sensors`]: FSR voltages and IMU orientations over a Bluetooth-like link.
//! - [`rider`]: who the riders are ([`Traits`]) and the interfaces' velocity spaces.
//! - [`law`]: the rider law, the same for both interfaces: crossover-model gains from each
//!   chain's effective delay, two-point steering with a curvature feed-forward, speed from the
//!   lateral acceleration, the velocity space and the rider's own error.
//! - [`chain`]: each interface's linear steering chain and its effective delay; [`stability`]:
//!   the linearised steering loop and its phase margin.
//! - [`remnant`], [`hand`], [`trunk`]: the remnant, the joystick hand, the torso rider's
//!   intent, internal model and trunk; [`delay`]: the riders' delay lines.
//! - [`record`]: what a session is and records; the tasks as legs live in a private `plan`.
//! - [`session`]: one rider, interface and task, step by step through `Controller::step`.
//! - [`steering`]: the steering metrics of a ride (`ω` on the straights).
//! - [`experiment`]: many sessions in parallel, their metrics and summary, and the
//!   comparisons of `torso ride --compare`.
//!
//! Kept apart from the coupling study (`crate::model` and friends), which it does not use
//! beyond the Appendix's upper-body mass and height.

pub mod campaign;
pub mod chain;
pub mod course;
pub mod delay;
pub mod experiment;
pub mod hand;
pub mod law;
pub mod params;
mod plan;
pub mod probe;
pub mod record;
pub mod remnant;
pub mod rider;
pub mod rng;
pub mod sensors;
pub mod session;
pub mod stability;
pub mod steering;
pub mod trunk;
pub mod vehicle;

pub use params::World;
pub use rider::{Interface, Traits};
pub use session::{Brain, Session, SessionSpec, Task, run, run_with};
