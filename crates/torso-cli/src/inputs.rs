//! Command-line options shared by several subcommands: which device configuration and rider
//! profile to use (built-in SPEC §6 defaults when not given).

use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use torso_core::mapping::Mapping;
use torso_runtime::{LoadedConfig, load_config, load_profile};

/// `--config` and `--profile`.
#[derive(Args, Debug, Clone)]
pub struct DeviceArgs {
    /// Device configuration (torso.toml); the built-in defaults when omitted.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Rider profile (profiles/NAME.toml); the built-in example profile when omitted.
    #[arg(long, value_name = "FILE")]
    pub profile: Option<PathBuf>,
}

impl DeviceArgs {
    /// Loads and validates both files.
    pub fn load(&self) -> Result<(LoadedConfig, Mapping)> {
        let cfg = load_config(self.config.as_deref())?;
        let profile = load_profile(self.profile.as_deref(), &cfg.device)?;
        let mapping = Mapping::new(cfg.device.clone(), profile);
        Ok((cfg, mapping))
    }
}

/// Output format for commands that print results.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Format {
    /// A human-readable table.
    #[default]
    Table,
    /// One JSON document.
    Json,
}
