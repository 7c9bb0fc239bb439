//! `torso sim`: not built yet.

use clap::Subcommand;

/// `torso sim` subcommands.
#[derive(Subcommand)]
pub enum SimCmd {}

/// Runs a `torso sim` subcommand.
pub fn run(cmd: SimCmd) -> anyhow::Result<()> {
    match cmd {}
}
