//! What connects a running loop to the outside while it runs: the bus that hands every step to
//! the live views (ROS 2, Foxglove, the rider's display) without ever waiting on them, and the
//! remote inputs (e-stop requests, the e-stop heartbeat, calibration requests) that reach the
//! controller only as fields of the step's frame.

pub mod bus;
pub mod config;
pub mod display;
pub mod remote;

pub use bus::Bus;
pub use remote::{Remote, RemoteInputs, StopBy};
