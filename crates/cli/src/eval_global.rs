//! `frontier-nav eval global`: the paper's evaluation protocol (DESIGN.md, "Paper evaluation
//! protocol") for a trained checkpoint or a baseline proposer.
//!
//! Episodes run back to back on consecutive seeds from `--seed` until `--proposals` proposals;
//! the episode in progress at the budget is dropped; an episode that hit `max_proposals`
//! uncovered counts as not covered; means are over covered episodes. Proposers: a checkpoint
//! (`train global`'s `best.safetensors` / `last.safetensors`, or `assets/...`; its task config
//! comes from the checkpoint), `random` (uniform `(u, v)` in `[-1, 1]^2`, seeded), `untrained`
//! (a freshly initialised network, seeded), `nearest-frontier` (the target of the nearest
//! frontier cluster). `--plots DIR` adds this run to `DIR/results.json` and redraws
//! `DIR/fig6.png` (episodes covered and mean reward per policy, the paper's figure 6), and runs
//! a separate 100-episode run whose proposals and used proposals per episode go to
//! `DIR/hist.json` and `DIR/fig9.png` (the paper's figure 9); evaluating several policies into
//! the same DIR compares them.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, bail};
use fnav_agents::RunConfig;
use fnav_agents::frontier::eval::evaluate_file;
use fnav_agents::global::eval::{GlobalProposer, report};
use fnav_agents::global::{Budget, GlobalTrainConfig, Mode, ProtocolSummary};
use fnav_learning::nets::frontier_net::is_frontier_file;
use fnav_tasks::seeds::Seeds;

/// Arguments of `eval global`.
#[derive(clap::Args)]
pub struct Args {
    /// A checkpoint path, or `random`, `untrained`, `nearest-frontier`.
    #[arg(long)]
    policy: String,
    /// Proposal budget of the protocol.
    #[arg(long, default_value_t = 20_000)]
    proposals: u64,
    /// Allow a first seed below 100000 (training and validation layouts); evaluation numbers
    /// must not come from them.
    #[arg(long)]
    any_seed: bool,
    /// First layout seed (evaluation seeds are 100000 and above).
    #[arg(long, default_value_t = 100_000)]
    seed: u64,
    /// Keep only seeds whose layout is held out of training (maps never trained on; one
    /// layout structure in 8, see crates/tasks/src/seeds.rs).
    #[arg(long)]
    held_out_layouts: bool,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// How a network acts: its Gaussian mean, or a seeded draw.
    #[arg(long, default_value = "deterministic")]
    mode: Mode,
    /// A `train global` config (TOML) giving the task and network for `random`, `untrained`
    /// and `nearest-frontier` (default: the built-in defaults: FourRooms, world frame, r_max 19).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Write figure 6 and figure 9 (and their data) into this directory.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Episodes of the separate figure-9 run.
    #[arg(long, default_value_t = 100)]
    hist_episodes: usize,
    /// Episodes run in lock step (batched inference); results do not depend on it except for
    /// the order of random draws.
    #[arg(long, default_value_t = 16)]
    parallel: usize,
}

/// Episodes run in lock step at most (each holds a whole task; 4096 is far past any speed-up).
const MAX_PARALLEL: usize = 4096;

/// Runs `eval global`.
pub fn run(a: Args) -> Result<ExitCode> {
    if a.proposals == 0 || a.parallel == 0 {
        bail!("--proposals and --parallel must be at least 1");
    }
    // Each episode in lock step holds a whole task (world, map, planner): bound the memory.
    if a.parallel > MAX_PARALLEL {
        bail!(
            "--parallel {} is over {MAX_PARALLEL} episodes in lock step",
            a.parallel
        );
    }
    crate::util::check_seeds(a.seed, 1, a.any_seed)?;
    if is_frontier_file(Path::new(&a.policy)) {
        return frontier(&a);
    }
    let device = fnav_learning::default_device();
    let base = match &a.config {
        Some(p) => GlobalTrainConfig::load(p)?,
        None => GlobalTrainConfig::default(),
    };
    let (proposer, task, mode) = GlobalProposer::load(&a.policy, &base, a.mode, a.seed, &device)?;
    let t0 = std::time::Instant::now();
    let s = proposer.run(
        &task,
        seeds(&a),
        Budget::Proposals(a.proposals),
        a.parallel,
        a.mode,
    )?;
    eprintln!(
        "{} ({mode}): {} episodes covered in {} proposals ({} counted episodes), {:.1} s",
        a.policy,
        s.episodes_covered,
        a.proposals,
        s.episodes.len(),
        t0.elapsed().as_secs_f64()
    );
    let result = report(&a.policy, mode, a.proposals, &s);
    if let Some(dir) = &a.plots {
        let hist = proposer.run(
            &task,
            seeds(&a),
            Budget::Episodes(a.hist_episodes),
            a.parallel,
            a.mode,
        )?;
        crate::global_figures::write_plots(dir, &result, &hist)?;
    }
    print_report(&a, mode, &result, &s);
    Ok(ExitCode::SUCCESS)
}

/// The protocol's episode seeds (`--seed`, `--held-out-layouts`).
fn seeds(a: &Args) -> Seeds {
    Seeds::new(a.seed, a.held_out_layouts)
}

/// A frontier-selection policy under the same protocol (deterministic picks).
fn frontier(a: &Args) -> Result<ExitCode> {
    let path = Path::new(&a.policy);
    let t0 = std::time::Instant::now();
    let s = evaluate_file(path, seeds(a), Budget::Proposals(a.proposals), a.parallel)?;
    let name = path.display().to_string();
    eprintln!(
        "{name} (deterministic): {} episodes covered in {} proposals ({} counted \
         episodes), {:.1} s",
        s.episodes_covered,
        a.proposals,
        s.episodes.len(),
        t0.elapsed().as_secs_f64()
    );
    let result = report(&name, "deterministic", a.proposals, &s);
    print_report(a, "deterministic", &result, &s);
    Ok(ExitCode::SUCCESS)
}

fn print_report(a: &Args, mode: &str, result: &serde_json::Value, s: &ProtocolSummary) {
    let mut result = result.clone();
    if a.held_out_layouts {
        result["layouts"] = "held-out".into();
    }
    if a.json {
        println!("{result}");
    } else if s.episodes_covered == 0 {
        println!(
            "{} ({mode}), {} proposals from seed {} ({}): no episode covered ({} counted)",
            result["policy"].as_str().unwrap_or_default(),
            a.proposals,
            a.seed,
            seeds(a).describe(),
            s.episodes.len()
        );
    } else {
        println!(
            "{} ({mode}), {} proposals from seed {} ({}): {} episodes covered, mean reward \
             {:.3}, per covered episode {:.1} proposals, {:.1} used, {:.1} low-level steps",
            result["policy"].as_str().unwrap_or_default(),
            a.proposals,
            a.seed,
            seeds(a).describe(),
            s.episodes_covered,
            s.mean_reward,
            s.proposals_per_episode_mean,
            s.used_per_episode_mean,
            s.steps_per_episode_mean
        );
    }
}
