//! `torso stats`: not built yet.

use clap::Subcommand;

/// `torso stats` subcommands.
#[derive(Subcommand)]
pub enum StatsCmd {}

/// Runs a `torso stats` subcommand.
pub fn run(cmd: StatsCmd) -> anyhow::Result<()> {
    match cmd {}
}
