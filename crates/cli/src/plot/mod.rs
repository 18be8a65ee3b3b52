//! `frontier-nav plot`: PNG figures. `plot explore` ([`explore`]) draws mean coverage against
//! low-level steps for several explorers on the same seeds, classical and learned (issue 6),
//! through the same loaders and episode runners as `explore` (so a curve is what `explore` would
//! measure); `plot run RUN_DIR` ([`run`]) draws a run's training curves, or figure 5 of a `train
//! local` run ([`figure5`]); `plot scaling DIR` ([`scaling`]) draws the scaling study's cost
//! against map area.

use std::process::ExitCode;

use anyhow::Result;

mod axis_labels;
mod explore;
mod explorer_entry;
mod figure5;
mod run;
mod run_dir;
mod scaling;

/// What `plot` draws.
#[derive(clap::Subcommand)]
pub enum What {
    /// Mean coverage (fraction of reachable cells seen) versus low-level steps, one curve per
    /// explorer, all on the same seeds.
    Explore(explore::Args),
    /// Training curves of a run directory (`plot run RUN_DIR`).
    Run(run::Args),
    /// Cost per decision, per step and peak memory against map area, from the runs of
    /// `scripts/scaling_learned.sh DIR` (`plot scaling DIR`).
    Scaling(scaling::Args),
}

/// Runs `plot`.
pub fn run(what: What) -> Result<ExitCode> {
    match what {
        What::Explore(a) => explore::run(a),
        What::Run(a) => run::run(a),
        What::Scaling(a) => scaling::run(a),
    }
}
