//! `frontier-nav explore`: run an explorer over many layouts and report steps to coverage
//! (DESIGN.md's decision rule, budget and coverage), optionally rendering the first episode as
//! a GIF.
//!
//! Classical explorers: nearest-frontier, utility, random-frontier, random-walk, and the
//! full-knowledge `oracle` (reads the true map: the lower-bound yardstick). Learned ones
//! (`fnav_agents::explore::registry`):
//!
//! - `learned-frontier`: the frontier-selection policy picks a cluster, the pose planner executes
//!   it under the classical replan rules (`--replan`) and budget. Weights: `--global PATH`
//!   (default `assets/frontier_policy.safetensors`), or `--global A+B+...`: an ensemble of
//!   frontier-selection policies whose logits are averaged (`FrontierScorer::ensemble`).
//! - `hierarchical`: a global policy proposes a sub-goal cell and the local policy drives there
//!   on the growing map (budget `2 * optimal + 10` per sub-goal, 2000 steps and 1000 proposals
//!   per episode; `--replan on-change` also ends a drive when its frontier goal stops being a
//!   frontier). `--global` is a frontier-selection policy (default
//!   `assets/frontier_policy.safetensors`), a polar `train global` checkpoint
//!   (`assets/global_sparse.safetensors`; always *sampled*, from a stream seeded per episode by
//!   its env seed), or `nearest-frontier` (the classical proposer). `--local PATH` is a `train
//!   local` checkpoint (default `assets/local_any.safetensors`, any map size), loaded as `eval local` does.
//!
//! What `--global` holds is read from the file (`--global-kind auto`): a frontier-policy file
//! (format tag `fnav-frontier-policy-v1`, or a PPO checkpoint whose policy config is a frontier
//! policy's) is `frontier`, a `train global` checkpoint is `polar`; `--global-kind` forces one.
//! A default `assets/...` path is looked up in the working directory, then in the source tree
//! the binary was built from. A missing or unreadable weights file is an error naming it.
//!
//! The JSON output has the classical explorers' keys exactly. Episodes run in parallel over
//! rayon's threads, one copy of the networks per thread; an episode depends only on its seed,
//! so results do not depend on the thread count.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use fnav_agents::explore::registry::{ExplorerOptions, ExplorerSpec, LoadedExplorer};
use fnav_mapping::{COVERAGE_AT, ExploreSummary, ExplorerKind, mean_coverage_after, mean_steps_to};
use serde_json::json;

use fnav_viz::gif::record_episode;

use crate::util::progress;
use fnav_agents::explore::{ExploreJob, GlobalKind};

/// Arguments of `explore`.
#[derive(clap::Args)]
#[command(
    after_help = "With --json, prints one object: {\"explorer\", \"env\", \"replan\", \
    \"seed\", \"layouts\" (\"all\" or \"held-out\"), \"episodes\", \"covered\", \"steps_mean\", \"steps_median\", \"steps_p90\", \
    \"subgoals_mean\", \"coverage_at\": {\"25\", \"50\", \"75\", \"100\"}, \"steps_to\": \
    {\"0.9\", \"0.95\"}}. Step statistics are \
    over covered episodes (low-level steps; numpy's linear percentiles); subgoals = frontier \
    decisions. coverage_at[k] is the mean, over all episodes, of the fraction of reachable cells \
    seen after k low-level steps; an episode that ended earlier counts with its final coverage. \
    steps_to[f] is the mean first step count at which coverage reached f, over the episodes that \
    reached it (null if none did)."
)]
pub struct Args {
    /// Explorer: nearest-frontier, utility, frontier-tour, distance-advantage, room-first,
    /// random-frontier, random-walk, oracle (knows the true map: the lower-bound yardstick),
    /// learned-frontier or hierarchical.
    #[arg(long, default_value = "nearest-frontier")]
    explorer: String,
    #[command(flatten)]
    opts: ExploreJob,
    /// Global policy of learned-frontier and hierarchical: a frontier-selection weights file
    /// (`A+B+...`: an ensemble, the mean of their logits), a polar `train global` checkpoint
    /// (hierarchical only), or `nearest-frontier` (hierarchical only)
    /// [default: assets/frontier_policy.safetensors].
    #[arg(long, value_name = "PATH")]
    global: Option<String>,
    /// What `--global` is: `auto` reads it from the file's metadata.
    #[arg(long, value_enum, default_value = "auto")]
    global_kind: GlobalKind,
    /// With a frontier-selection policy (learned-frontier, hierarchical): keep
    /// nearest-frontier's pick unless the policy's best logit leads its logit by at least
    /// this much (0: the policy's argmax; large: nearest-frontier).
    #[arg(long, default_value_t = 0.0)]
    margin: f32,
    /// Local policy of hierarchical, a `train local` checkpoint
    /// [default: assets/local_any.safetensors].
    #[arg(long, value_name = "PATH")]
    local: Option<PathBuf>,
    /// Also render the first episode (seed SEED) to this GIF: true map beside observed map,
    /// one frame per low-level step.
    #[arg(long, value_name = "FILE")]
    gif: Option<PathBuf>,
    /// Tile size in pixels of the GIF.
    #[arg(long, default_value_t = 16)]
    tile: u32,
    /// Also write every episode (seed, covered, steps, decisions, final coverage) to this CSV
    /// file, for `compare` (paired ratios with bootstrap intervals).
    #[arg(long, value_name = "FILE")]
    episodes_out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs `explore`.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.gif.is_some() {
        crate::util::check_tile(args.tile)?;
    }
    let spec = ExplorerSpec::parse(&args.explorer)?;
    let explorer = spec.load(&ExplorerOptions {
        global: args.global.clone(),
        global_kind: args.global_kind,
        local: args.local.clone(),
        margin: args.margin,
    })?;
    let kind = match &explorer {
        LoadedExplorer::Classical(k) => *k,
        // The config's explorer field is ignored by learned runners.
        _ => ExplorerKind::NearestFrontier,
    };
    let name = explorer.name();
    let cfg = args.opts.config(kind)?;
    let (layout, env_name) = args.opts.layout()?;
    if args.opts.map.is_some() && layout.max_steps() != cfg.max_steps {
        // DESIGN.md: explorers run to coverage under their own step budget; a map's
        // `max_steps` is MiniGrid's episode limit, which exploration does not use.
        eprintln!(
            "note: {env_name} sets max_steps = {}, MiniGrid's episode limit; explore stops at \
             --budget {} low-level steps instead",
            layout.max_steps(),
            cfg.max_steps
        );
    }
    let (seed, n) = (args.opts.seed, args.opts.episodes);
    fnav_mapping::Executor::check_explorable(layout.clone(), cfg.view_size, seed)
        .with_context(|| env_name.clone())?;
    if let LoadedExplorer::Hierarchical(g, _) = &explorer {
        eprintln!(
            "hierarchical: global policy {}, local policy argmax",
            g.name()
        );
    }
    let t = Instant::now();
    let pb = progress(n, name);
    let stats = explorer.run_episodes(&layout, &cfg, args.opts.seeds(), n, &|| pb.inc(1))?;
    pb.finish_and_clear();
    let dt = t.elapsed().as_secs_f64();
    let s = ExploreSummary::from_stats(&stats);
    let cov: Vec<f64> = COVERAGE_AT
        .iter()
        .map(|&k| mean_coverage_after(&stats, k))
        .collect();
    let total_steps: u64 = stats.iter().map(|s| s.steps as u64).sum();
    eprintln!(
        "{n} episodes in {dt:.2} s ({:.1} episodes/s, {:.0} low-level steps/s, {} threads)",
        n as f64 / dt,
        total_steps as f64 / dt,
        rayon::current_num_threads()
    );
    if let Some(path) = &args.episodes_out {
        crate::util::write_atomic(path, crate::compare::episodes_csv(&stats).as_bytes())
            .context("--episodes-out")?;
    }
    if let Some(path) = &args.gif {
        // The first episode's seed (with --held-out-layouts, the first held-out one).
        let seed = stats.first().map_or(seed, |s| s.seed);
        let mut runner = explorer.runner(&layout, &cfg)?;
        let (st, frames, bytes) = record_episode(runner.as_mut(), seed, args.tile, path)
            .with_context(|| format!("--gif {}", path.display()))?;
        eprintln!(
            "wrote {} (seed {seed}: {} steps, {frames} frames, {} KiB)",
            path.display(),
            st.steps,
            bytes.div_ceil(1024)
        );
    }
    if args.json {
        let layouts = args.opts.seeds().layouts_field();
        let coverage_at: serde_json::Map<String, serde_json::Value> = COVERAGE_AT
            .iter()
            .zip(&cov)
            .map(|(k, c)| (k.to_string(), json!(c)))
            .collect();
        println!(
            "{}",
            json!({
                "explorer": name,
                "env": env_name,
                "replan": cfg.replan.name(),
                "seed": seed,
                "layouts": layouts,
                "episodes": s.episodes,
                "covered": s.covered,
                "steps_mean": s.steps_mean,
                "steps_median": s.steps_median,
                "steps_p90": s.steps_p90,
                "subgoals_mean": s.subgoals_mean,
                "coverage_at": coverage_at,
                "steps_to": {
                    "0.9": mean_steps_to(&stats, 0.9),
                    "0.95": mean_steps_to(&stats, 0.95),
                },
            })
        );
    } else {
        let name = if !explorer.is_learned() && kind == ExplorerKind::Utility {
            format!("utility (lambda {})", cfg.lambda)
        } else if !explorer.is_learned() && kind == ExplorerKind::DistanceAdvantage {
            format!("distance-advantage (weight {})", cfg.advantage)
        } else if !explorer.is_learned() && kind == ExplorerKind::RoomFirst {
            format!("room-first (door penalty {})", cfg.door_penalty)
        } else {
            name.to_string()
        };
        println!(
            "{name} | {} | {env_name} {} | covered {}/{} | steps mean {:.1} median \
             {:.1} p90 {:.1} | subgoals {:.1} | coverage after 25/50/75/100 steps {:.3} {:.3} \
             {:.3} {:.3}",
            cfg.replan.name(),
            if args.opts.held_out_layouts {
                format!(
                    "held-out layouts, seeds {}..={}",
                    stats.first().map_or(seed, |s| s.seed),
                    stats.last().map_or(seed, |s| s.seed)
                )
            } else {
                format!("seeds {seed}..{}", seed + n - 1)
            },
            s.covered,
            s.episodes,
            s.steps_mean,
            s.steps_median,
            s.steps_p90,
            s.subgoals_mean,
            cov[0],
            cov[1],
            cov[2],
            cov[3]
        );
    }
    Ok(ExitCode::SUCCESS)
}
