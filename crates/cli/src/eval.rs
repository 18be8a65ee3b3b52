//! `frontier-nav eval global|local`.

use std::process::ExitCode;

use anyhow::Result;

/// What `eval` evaluates.
#[derive(clap::Subcommand)]
pub enum What {
    /// Evaluate a global policy under the paper's 20,000-proposal protocol.
    Global(crate::eval_global::Args),
    /// Evaluate a local policy on held-out submaps.
    Local(crate::eval_local::Args),
}

/// Runs `eval`.
pub fn run(what: What) -> Result<ExitCode> {
    match what {
        What::Global(a) => crate::eval_global::run(a),
        What::Local(a) => crate::eval_local::run(a),
    }
}
