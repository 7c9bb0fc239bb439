//! MCAP logs (SPEC §7): ROS 2 types (`/cmd_vel`, `/imu/bar`, `/imu/base`) as CDR with `ros2msg`
//! schemas, and JSON with JSON Schemas for the controller's exact inputs, internals, events,
//! calibrations, configuration and loop statistics, so that a log opens in Foxglove and the
//! standard readers and replays with nothing else.

pub mod encode;
pub mod json;
pub mod reader;
pub mod ros;
pub mod writer;

pub use reader::{LoggedRun, LoggedStep, ReadError, is_mcap, read_log, read_topic};
pub use writer::{LogError, Logger, Record};
