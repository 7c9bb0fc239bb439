//! `torso design`: not built yet.

use clap::Subcommand;

/// `torso design` subcommands.
#[derive(Subcommand)]
pub enum DesignCmd {}

/// Runs a `torso design` subcommand.
pub fn run(cmd: DesignCmd) -> anyhow::Result<()> {
    match cmd {}
}
