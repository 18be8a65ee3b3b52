//! `frontier-nav explore` (not built yet).

use std::process::ExitCode;

use anyhow::{Result, bail};

/// Arguments of `explore`.
#[derive(clap::Args)]
pub struct Args {
    /// Arguments, to be defined.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `explore`.
pub fn run(_args: Args) -> Result<ExitCode> {
    bail!("`explore` is not implemented yet")
}
