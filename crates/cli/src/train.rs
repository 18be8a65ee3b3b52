//! `frontier-nav train {global,local,frontier}`: flags to a [`RunOptions`] and the agents
//! layer's training run (`fnav_agents::{global,local,frontier}::train`), which documents the
//! run folder each writes.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use fnav_agents::RunOptions;

/// What `train` trains.
#[derive(clap::Subcommand)]
pub enum What {
    /// PPO on the global frontier-proposal task (configs/global_*.toml).
    Global(PpoArgs),
    /// The local navigation policy on expert submaps (configs/local_*.toml).
    Local(PpoArgs),
    /// The frontier-selection policy: imitation of the expert, then PPO (configs/frontier*.toml).
    Frontier(FrontierArgs),
}

/// The flags every trainer takes.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Run config (TOML; presets in configs/). Without it, the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run directory (created; must not hold a run unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from its last checkpoint.
    #[arg(long)]
    resume: bool,
}

impl RunArgs {
    fn options(self, seed: Option<u64>, total_steps: Option<u64>) -> RunOptions {
        RunOptions {
            config: self.config,
            out: self.out,
            resume: self.resume,
            seed,
            total_steps,
        }
    }
}

/// The flags of the PPO trainers (`train global`, `train local`).
#[derive(clap::Args)]
pub struct PpoArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Training steps: `train global`, proposals in total (overrides ppo.total_timesteps; may
    /// extend a resumed run); `train local`, this session's env steps over both phases (the
    /// schedules keep the configured totals).
    #[arg(long)]
    total_steps: Option<u64>,
    /// Master seed (overrides ppo.seed; `train global` refuses it with --resume).
    #[arg(long)]
    seed: Option<u64>,
}

/// Arguments of `train frontier`.
#[derive(clap::Args)]
pub struct FrontierArgs {
    #[command(flatten)]
    run: RunArgs,
    /// An existing expert directory (`generate expert`) to imitate instead of `[data]`'s.
    #[arg(long)]
    expert: Option<PathBuf>,
}

/// Runs `train`.
pub fn run(what: What) -> Result<ExitCode> {
    match what {
        What::Global(a) => {
            fnav_agents::global::train::train(&a.run.options(a.seed, a.total_steps))?
        }
        What::Local(a) => fnav_agents::local::train::train(&a.run.options(a.seed, a.total_steps))?,
        What::Frontier(a) => {
            let expert = a.expert;
            fnav_agents::frontier::train::train(&a.run.options(None, None), expert.as_deref())?
        }
    }
    Ok(ExitCode::SUCCESS)
}
