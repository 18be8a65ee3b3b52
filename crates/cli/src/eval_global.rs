//! `eval_global` (not built yet).

use std::process::ExitCode;

use anyhow::{Result, bail};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Arguments, to be defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs it.
pub fn run(_args: Args) -> Result<ExitCode> {
    bail!("not implemented yet")
}
