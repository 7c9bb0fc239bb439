//! One module per `torso` subcommand.

pub mod bench;
pub mod config;
pub mod design;
pub mod eval;
pub mod map;
pub mod plot;
pub mod replay;
pub mod ride;
pub mod sim;
pub mod stats;
