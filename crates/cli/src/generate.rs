//! `frontier-nav generate` (not built yet).

use std::process::ExitCode;

use anyhow::{Result, bail};

/// Arguments of `generate`.
#[derive(clap::Args)]
pub struct Args {
    /// Arguments, to be defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `generate`.
pub fn run(_args: Args) -> Result<ExitCode> {
    bail!("`generate` is not implemented yet")
}
