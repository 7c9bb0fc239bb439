//! `torso eval`: not built yet.

use clap::Subcommand;

/// `torso eval` subcommands.
#[derive(Subcommand)]
pub enum EvalCmd {}

/// Runs a `torso eval` subcommand.
pub fn run(cmd: EvalCmd) -> anyhow::Result<()> {
    match cmd {}
}
