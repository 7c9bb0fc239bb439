//! Figures of a ride (written by the figures module once it lands).

use anyhow::Result;
use std::path::{Path, PathBuf};
use torso_core::config::Device;
use torso_sim::ride::{Session, World};

/// Writes the ride figures for the sessions of the first rider; returns the files written.
pub fn write(
    _out: &Path,
    _sessions: &[Session],
    _device: &Device,
    _world: &World,
    _ext: &str,
) -> Result<Vec<PathBuf>> {
    Ok(Vec::new())
}
