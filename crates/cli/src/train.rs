//! `frontier-nav train` (not built yet).

use std::process::ExitCode;

use anyhow::{Result, bail};

/// Arguments of `train`.
#[derive(clap::Args)]
pub struct Args {
    /// Arguments, to be defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `train`.
pub fn run(_args: Args) -> Result<ExitCode> {
    bail!("`train` is not implemented yet")
}
