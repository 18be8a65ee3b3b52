//! `frontier-nav explore`: run a classical explorer over many layouts and report steps to
//! coverage (DESIGN.md's decision rule, budget and coverage), optionally rendering the first
//! episode as a GIF.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use fnav_mapping::{
    EpisodeRunner, EpisodeStats, ExploreConfig, ExploreSummary, ExplorerKind, Replan,
};
use fnav_world::Layout;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;

use crate::gif_out::EpisodeGif;

/// Step counts at which `coverage_at` reports mean coverage.
pub const COVERAGE_AT: [u32; 4] = [25, 50, 75, 100];

/// When the explorer re-decides (DESIGN.md's `replan`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ReplanArg {
    /// Re-decide as soon as the target is no longer a frontier.
    OnChange,
    /// Execute each plan to its end.
    Commit,
}

impl From<ReplanArg> for Replan {
    fn from(r: ReplanArg) -> Replan {
        match r {
            ReplanArg::OnChange => Replan::OnChange,
            ReplanArg::Commit => Replan::Commit,
        }
    }
}

/// The options every exploration job shares (`explore`, `plot explore`).
#[derive(clap::Args, Clone, Debug)]
pub struct ExploreOpts {
    /// MiniGrid id of the layouts.
    #[arg(long, default_value = "MiniGrid-FourRooms-v0")]
    pub env: String,
    /// A text map file to explore instead of `--env` (every episode uses that one map; see
    /// crates/world/src/textmap.rs for the format).
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// Episodes to run; episode i uses env seed SEED + i.
    #[arg(long, default_value_t = 1000)]
    pub episodes: u64,
    /// Env seed of the first episode.
    #[arg(long, default_value_t = 100_000)]
    pub seed: u64,
    /// When to re-decide: `on-change` (as soon as the target is no longer a frontier) or
    /// `commit` (finish each plan).
    #[arg(long, value_enum, default_value = "on-change")]
    pub replan: ReplanArg,
    /// `utility`'s weight of path cost against information gain (score = gain - lambda * cost).
    #[arg(long, default_value_t = 0.3)]
    pub lambda: f64,
    /// Coverage (fraction of reachable cells seen) at which an episode counts as covered and
    /// ends, in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub threshold: f64,
    /// Low-level step budget per episode.
    #[arg(long, default_value_t = 2000)]
    pub budget: u32,
}

impl ExploreOpts {
    /// The layout (`--map` or `--env`) and a name for reports.
    pub fn layout(&self) -> Result<(Arc<dyn Layout>, String)> {
        match &self.map {
            Some(p) => {
                let l = crate::util::layout(&self.env, Some(p))
                    .with_context(|| format!("--map {}", p.display()))?;
                Ok((l, p.display().to_string()))
            }
            None => Ok((crate::util::layout(&self.env, None)?, self.env.clone())),
        }
    }

    /// The validated config for `explorer`.
    pub fn config(&self, explorer: ExplorerKind) -> Result<ExploreConfig> {
        if self.episodes == 0 {
            bail!("--episodes must be at least 1");
        }
        if !(self.threshold > 0.0 && self.threshold <= 1.0) {
            bail!("--threshold {} must be in (0, 1]", self.threshold);
        }
        if self.budget == 0 {
            bail!("--budget must be at least 1");
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            bail!("--lambda {} must be finite and >= 0", self.lambda);
        }
        let cfg = ExploreConfig {
            explorer,
            replan: self.replan.into(),
            lambda: self.lambda,
            coverage_threshold: self.threshold,
            max_steps: self.budget,
            ..ExploreConfig::default()
        };
        cfg.validate().context("explore settings")?;
        Ok(cfg)
    }
}

/// Parses `--explorer`, naming the known explorers on failure.
pub fn explorer_kind(name: &str) -> Result<ExplorerKind> {
    ExplorerKind::from_name(name).map_err(|_| {
        anyhow!(
            "--explorer {name:?} is unknown: known explorers are {} (learned explorers come with \
             the learning layer)",
            ExplorerKind::ALL.map(ExplorerKind::name).join(", ")
        )
    })
}

/// Arguments of `explore`.
#[derive(clap::Args)]
#[command(
    after_help = "With --json, prints one object: {\"explorer\", \"env\", \"replan\", \
    \"seed\", \"episodes\", \"covered\", \"steps_mean\", \"steps_median\", \"steps_p90\", \
    \"subgoals_mean\", \"coverage_at\": {\"25\", \"50\", \"75\", \"100\"}}. Step statistics are \
    over covered episodes (low-level steps; numpy's linear percentiles); subgoals = frontier \
    decisions. coverage_at[k] is the mean, over all episodes, of the fraction of reachable cells \
    seen after k low-level steps; an episode that ended earlier counts with its final coverage."
)]
pub struct Args {
    /// Explorer: nearest-frontier, utility, random-frontier or random-walk.
    #[arg(long, default_value = "nearest-frontier")]
    explorer: String,
    #[command(flatten)]
    opts: ExploreOpts,
    /// Also render the first episode (seed SEED) to this GIF: true map beside observed map,
    /// one frame per low-level step.
    #[arg(long, value_name = "FILE")]
    gif: Option<PathBuf>,
    /// Tile size in pixels of the GIF.
    #[arg(long, default_value_t = 16)]
    tile: u32,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// A progress bar on stderr for `n` items, hidden when stderr is not a terminal or `n` is small.
pub fn progress(n: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() || n < 2000 {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(n);
    pb.set_style(
        ProgressStyle::with_template("{prefix} {bar:40} {pos}/{len} {per_sec} eta {eta}")
            .expect("valid template"),
    );
    pb.set_prefix(what.to_string());
    pb
}

/// Runs episodes `seed .. seed + n` in parallel over rayon's threads; results in seed order
/// (each episode depends only on its seed, so the output does not depend on the thread count).
pub fn run_episodes(
    layout: &Arc<dyn Layout>,
    config: &ExploreConfig,
    seed: u64,
    n: u64,
    pb: &ProgressBar,
) -> Result<Vec<EpisodeStats>> {
    // Validate once here, so the per-thread constructions below cannot fail.
    EpisodeRunner::with_layout(layout.clone(), config.clone()).context("explore settings")?;
    let stats = (0..n)
        .into_par_iter()
        .map_init(
            || {
                EpisodeRunner::with_layout(layout.clone(), config.clone())
                    .expect("settings validated above")
            },
            |runner, i| {
                let s = runner.run(seed + i);
                pb.inc(1);
                s
            },
        )
        .collect();
    pb.finish_and_clear();
    Ok(stats)
}

/// Mean coverage after `step` low-level steps (an episode that ended earlier counts with its
/// final coverage). Needs the episodes' curves.
pub fn mean_coverage_after(stats: &[EpisodeStats], step: u32) -> f64 {
    stats.iter().map(|s| s.coverage_after(step)).sum::<f64>() / stats.len().max(1) as f64
}

/// Renders episode `seed` to a GIF; returns `(steps, frames, bytes)`.
pub fn write_gif(
    layout: &Arc<dyn Layout>,
    config: &ExploreConfig,
    seed: u64,
    tile: u32,
    path: &std::path::Path,
) -> Result<(EpisodeStats, usize, usize)> {
    let mut runner = EpisodeRunner::with_layout(layout.clone(), config.clone())?;
    let mut rec = EpisodeGif::new(tile);
    let mut stats = EpisodeStats::default();
    runner.run_with(seed, &mut stats, &mut rec);
    let (frames, bytes) = rec
        .save(path)
        .with_context(|| format!("--gif {}", path.display()))?;
    Ok((stats, frames, bytes))
}

/// Runs `explore`.
pub fn run(args: Args) -> Result<ExitCode> {
    let kind = explorer_kind(&args.explorer)?;
    let cfg = args.opts.config(kind)?;
    let (layout, env_name) = args.opts.layout()?;
    let (seed, n) = (args.opts.seed, args.opts.episodes);
    if seed.checked_add(n).is_none() {
        bail!("--seed {seed} + --episodes {n} overflows");
    }
    let t = Instant::now();
    let stats = run_episodes(&layout, &cfg, seed, n, &progress(n, kind.name()))?;
    let dt = t.elapsed().as_secs_f64();
    let s = ExploreSummary::from_stats(&stats);
    let cov: Vec<f64> = COVERAGE_AT
        .iter()
        .map(|&k| mean_coverage_after(&stats, k))
        .collect();
    eprintln!(
        "{n} episodes in {dt:.2} s ({:.0} episodes/s, {} threads)",
        n as f64 / dt,
        rayon::current_num_threads()
    );
    if let Some(path) = &args.gif {
        let (st, frames, bytes) = write_gif(&layout, &cfg, seed, args.tile, path)?;
        eprintln!(
            "wrote {} (seed {seed}: {} steps, {frames} frames, {} KiB)",
            path.display(),
            st.steps,
            bytes.div_ceil(1024)
        );
    }
    if args.json {
        let coverage_at: serde_json::Map<String, serde_json::Value> = COVERAGE_AT
            .iter()
            .zip(&cov)
            .map(|(k, c)| (k.to_string(), json!(c)))
            .collect();
        println!(
            "{}",
            json!({
                "explorer": kind.name(),
                "env": env_name,
                "replan": cfg.replan.name(),
                "seed": seed,
                "episodes": s.episodes,
                "covered": s.covered,
                "steps_mean": s.steps_mean,
                "steps_median": s.steps_median,
                "steps_p90": s.steps_p90,
                "subgoals_mean": s.subgoals_mean,
                "coverage_at": coverage_at,
            })
        );
    } else {
        let name = if kind == ExplorerKind::Utility {
            format!("utility (lambda {})", cfg.lambda)
        } else {
            kind.name().to_string()
        };
        println!(
            "{name} | {} | {env_name} seeds {seed}..{} | covered {}/{} | steps mean {:.1} median \
             {:.1} p90 {:.1} | subgoals {:.1} | coverage after 25/50/75/100 steps {:.3} {:.3} \
             {:.3} {:.3}",
            cfg.replan.name(),
            seed + n - 1,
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
