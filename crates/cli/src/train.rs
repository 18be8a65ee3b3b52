//! `frontier-nav train {global,local,frontier}`: flags to a [`RunOptions`] and the agents
//! layer's training run (`fnav_agents::{global,local,frontier}::train`), which documents the
//! run folder each writes.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use fnav_agents::RunOptions;

/// Arguments of `train`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// PPO on the global frontier-proposal task (configs/global_*.toml).
    Global(GlobalArgs),
    /// The local navigation policy on expert submaps (configs/local_*.toml).
    Local(LocalArgs),
    /// The frontier-selection policy: imitation of the expert, then PPO (configs/frontier*.toml).
    Frontier(FrontierArgs),
}

/// The flags every trainer takes.
#[derive(clap::Args)]
struct RunArgs {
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

/// Arguments of `train global`.
#[derive(clap::Args)]
struct GlobalArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Proposals to train for in total (overrides ppo.total_timesteps; may extend a resumed run).
    #[arg(long)]
    total_steps: Option<u64>,
    /// Master seed (overrides ppo.seed; not allowed with --resume).
    #[arg(long)]
    seed: Option<u64>,
}

/// Arguments of `train local`.
#[derive(clap::Args)]
struct LocalArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Stop this session after this many env steps over both phases (the schedules keep the
    /// configured totals).
    #[arg(long)]
    total_steps: Option<u64>,
    /// Master seed (overrides ppo.seed).
    #[arg(long)]
    seed: Option<u64>,
}

/// Arguments of `train frontier`.
#[derive(clap::Args)]
struct FrontierArgs {
    #[command(flatten)]
    run: RunArgs,
    /// An existing expert directory (`generate expert`) to imitate instead of `[data]`'s.
    #[arg(long)]
    expert: Option<PathBuf>,
}

/// Runs `train`.
pub fn run(args: Args) -> Result<ExitCode> {
    match args.what {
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
