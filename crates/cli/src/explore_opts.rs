//! What the exploration subcommands (`explore`, `plot explore`, `demo`, `bench explore`)
//! share: the layout and explore-settings flags, the `--global` kind, progress bars, and
//! running any registered explorer (`fnav_agents::explore::registry`) over many seeds, with or
//! without a GIF of the first episode.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use fnav_agents::explore::GlobalKind;
use fnav_agents::explore::registry::LoadedExplorer;
use fnav_mapping::{EpisodeStats, ExploreConfig, ExplorerKind, Replan};
use fnav_world::Layout;
use indicatif::{ProgressBar, ProgressStyle};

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
    /// Allow seeds below 100000 (training and validation layouts), e.g. to look at a training
    /// layout; evaluation numbers must not come from them.
    #[arg(long)]
    pub any_seed: bool,
    /// Env seed of the first episode (evaluation seeds start at 100000).
    #[arg(long, default_value_t = 100_000)]
    pub seed: u64,
    /// When to re-decide: `on-change` (as soon as the target is no longer a frontier) or
    /// `commit` (finish each plan).
    #[arg(long, value_enum, default_value = "on-change")]
    pub replan: ReplanArg,
    /// `utility`'s weight of path cost against information gain (score = gain - lambda * cost).
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Coverage (fraction of reachable cells seen) at which an episode counts as covered and
    /// ends, in (0, 1].
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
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
        check_seeds(self.seed, self.episodes, self.any_seed)?;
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

/// Mean coverage after `step` low-level steps (an episode that ended earlier counts with its
/// final coverage). Needs the episodes' curves.
pub fn mean_coverage_after(stats: &[EpisodeStats], step: u32) -> f64 {
    stats.iter().map(|s| s.coverage_after(step)).sum::<f64>() / stats.len().max(1) as f64
}

/// What a `--global` file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum GlobalKindArg {
    /// Read it from the file's metadata.
    Auto,
    /// A frontier-selection policy.
    Frontier,
    /// A polar `train global` policy.
    Polar,
}

impl From<GlobalKindArg> for GlobalKind {
    fn from(k: GlobalKindArg) -> GlobalKind {
        match k {
            GlobalKindArg::Auto => GlobalKind::Auto,
            GlobalKindArg::Frontier => GlobalKind::Frontier,
            GlobalKindArg::Polar => GlobalKind::Polar,
        }
    }
}

/// Checks `--seed`/`--episodes` against the evaluation range (DESIGN.md: evaluation seeds
/// start at 100000) unless `any_seed`; the last seed must exist either way.
pub fn check_seeds(seed: u64, n: u64, any_seed: bool) -> Result<()> {
    let check = fnav_tasks::seeds::check_eval_range(seed, n);
    match check {
        Err(m) if !any_seed || m.contains("past the last seed") => bail!("--seed: {m}"),
        _ => Ok(()),
    }
}

/// Runs episodes `seed .. seed + n` of `explorer` in parallel (results in seed order, the same
/// for any thread count), ticking `pb`.
pub fn run_episodes(
    explorer: &LoadedExplorer,
    layout: &Arc<dyn Layout>,
    config: &ExploreConfig,
    seed: u64,
    n: u64,
    pb: &ProgressBar,
) -> Result<Vec<EpisodeStats>> {
    let stats = explorer.run_episodes(layout, config, seed, n, &|| pb.inc(1))?;
    pb.finish_and_clear();
    Ok(stats)
}

/// Renders episode `seed` of `explorer` to a GIF at `path`; returns `(stats, frames, bytes)`.
pub fn write_gif(
    explorer: &LoadedExplorer,
    layout: &Arc<dyn Layout>,
    config: &ExploreConfig,
    seed: u64,
    tile: u32,
    path: &std::path::Path,
) -> Result<(EpisodeStats, usize, usize)> {
    let mut runner = explorer.runner(layout, config)?;
    let mut rec = EpisodeGif::new(tile);
    let mut stats = EpisodeStats::default();
    runner.run_with(seed, &mut stats, &mut rec);
    let (frames, bytes) = rec
        .save(path)
        .with_context(|| format!("--gif {}", path.display()))?;
    Ok((stats, frames, bytes))
}
