//! `frontier-nav train global|local|frontier`.

use std::process::ExitCode;

use anyhow::Result;

/// Arguments of `train`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Train the global (frontier-proposal) policy with PPO.
    Global(crate::train_global::Args),
    /// Train the local (goal-conditioned navigation) policy with recurrent PPO.
    Local(crate::train_local::Args),
    /// Train the frontier-selection global policy: imitation of the expert, then PPO.
    Frontier(crate::train_frontier::Args),
}

/// Runs `train`.
pub fn run(args: Args) -> Result<ExitCode> {
    match args.what {
        What::Global(a) => crate::train_global::run(a),
        What::Local(a) => crate::train_local::run(a),
        What::Frontier(a) => crate::train_frontier::run(a),
    }
}
