//! `frontier-nav plot` (not built yet).

use std::process::ExitCode;

use anyhow::{Result, bail};

/// Arguments of `plot`.
#[derive(clap::Args)]
pub struct Args {
    /// Arguments, to be defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `plot`.
pub fn run(_args: Args) -> Result<ExitCode> {
    bail!("`plot` is not implemented yet")
}
