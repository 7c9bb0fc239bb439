//! The torso runtime: everything around the pure controller that touches files (and, in later
//! work, clocks, threads and the network). For now: reading and checking `torso.toml` and rider
//! profiles with errors that name the file, the key and what was expected, the commented
//! default configuration, and atomic profile saving.

pub mod files;
pub mod templates;

pub use files::{FileError, LoadedConfig, load_config, load_profile, save_profile};
