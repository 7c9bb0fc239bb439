//! The closed-loop ride simulation: simulated riders drive a simulated device through the
//! real controller, on the paper's tasks.
//!
//! - [`params`]: every parameter with its default and whether it is sourced or assumed.
//! - [`course`]: the figure-8 and the straight paths of the other tasks.
//! - [`vehicle`]: the differential drive behind its low-level velocity loop.
//! - [`sensors`]: FSR voltages and IMU orientations over a Bluetooth-like link.
//! - [`rider`]: the two-level human model (guidance, then joystick hand or torso trunk).
//! - [`record`]: what a session is and records; the tasks as legs live in a private `plan`.
//! - [`session`]: one rider, interface and task, step by step through `Controller::step`.
//!
//! Kept apart from the coupling study (`crate::model` and friends), which it does not use
//! beyond the Appendix's upper-body mass and height.

pub mod course;
pub mod params;
mod plan;
pub mod probe;
pub mod record;
pub mod rider;
pub mod rng;
pub mod sensors;
pub mod session;
pub mod vehicle;

pub use params::World;
pub use rider::{Interface, Traits};
pub use session::{Brain, Session, SessionSpec, Task, run, run_with};
