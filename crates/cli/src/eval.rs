//! `frontier-nav eval` (not built yet).

use std::process::ExitCode;

use anyhow::{Result, bail};

/// Arguments of `eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Arguments, to be defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `eval`.
pub fn run(_args: Args) -> Result<ExitCode> {
    bail!("`eval` is not implemented yet")
}
