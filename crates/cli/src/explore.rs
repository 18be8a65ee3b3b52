//! `frontier-nav explore`: run an explorer over many layouts and report steps to coverage
//! (DESIGN.md's decision rule, budget and coverage), optionally rendering the first episode as
//! a GIF.
//!
//! Classical explorers: nearest-frontier, utility, random-frontier, random-walk. Learned ones
//! (issue 6, `fnav_learning::explore`):
//!
//! - `learned-frontier`: the frontier-selection policy picks a cluster, the pose planner executes
//!   it under the classical replan rules (`--replan`) and budget. Weights: `--global PATH`
//!   (default `assets/frontier_policy.safetensors`).
//! - `hierarchical`: a global policy proposes a sub-goal cell and the local policy drives there
//!   on the growing map (budget `2 * optimal + 10` per sub-goal, 2000 steps and 1000 proposals
//!   per episode; `--replan on-change` also ends a drive when its frontier goal stops being a
//!   frontier). `--global` is a frontier-selection policy (default
//!   `assets/frontier_policy.safetensors`), a polar `train global` checkpoint
//!   (`assets/global_sparse.safetensors`; always *sampled*, from a stream seeded per episode by
//!   its env seed), or `nearest-frontier` (the classical proposer). `--local PATH` is a `train
//!   local` checkpoint (default `assets/local_policy.safetensors`), loaded as `eval local` does.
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

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use fnav_learning::agent::ActMode;
use fnav_learning::explore::{
    FrontierProposer, FrontierScorer, HierarchicalConfig, HierarchicalExplorer, LearnedFrontier,
    LocalDriver, NearestFrontierProposer, PolarProposer, Proposer,
};
use fnav_learning::nets::FrontierPolicy;
use fnav_mapping::{
    EpisodeObserver, EpisodeRunner, EpisodeStats, ExploreConfig, ExploreSummary, ExplorerKind,
    Replan,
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
            "--explorer {name:?} is unknown: known explorers are {}, learned-frontier, hierarchical",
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
    /// Explorer: nearest-frontier, utility, random-frontier, random-walk, learned-frontier or
    /// hierarchical.
    #[arg(long, default_value = "nearest-frontier")]
    explorer: String,
    #[command(flatten)]
    opts: ExploreOpts,
    /// Global policy of learned-frontier and hierarchical: a frontier-selection weights file, a
    /// polar `train global` checkpoint (hierarchical only), or `nearest-frontier` (hierarchical
    /// only) [default: assets/frontier_policy.safetensors].
    #[arg(long, value_name = "PATH")]
    global: Option<String>,
    /// What `--global` is: `auto` reads it from the file's metadata.
    #[arg(long, value_enum, default_value = "auto")]
    global_kind: GlobalKindArg,
    /// Local policy of hierarchical, a `train local` checkpoint
    /// [default: assets/local_policy.safetensors].
    #[arg(long, value_name = "PATH")]
    local: Option<PathBuf>,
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

/// A shipped asset: `assets/NAME` in the working directory if it is there, else in the source
/// tree this binary was built from (so the defaults work from any directory of a checkout).
pub fn default_asset(name: &str) -> PathBuf {
    let here = Path::new("assets").join(name);
    if here.exists() {
        return here;
    }
    let tree = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets")
        .join(name);
    if tree.exists() { tree } else { here }
}

/// A loaded global policy; each thread makes its own proposer from it.
#[derive(Clone)]
pub enum GlobalPolicy {
    /// The classical nearest-frontier proposer.
    NearestFrontier,
    /// A frontier-selection policy.
    Frontier(FrontierScorer),
    /// A polar policy (sampled).
    Polar(PolarProposer),
}

impl GlobalPolicy {
    /// Loads `spec` (a path or `nearest-frontier`) as `kind`; errors name the file.
    pub fn load(spec: &str, kind: GlobalKindArg) -> Result<GlobalPolicy> {
        if spec == "nearest-frontier" {
            return Ok(GlobalPolicy::NearestFrontier);
        }
        let path = Path::new(spec);
        if !path.is_file() {
            bail!("--global {}: no such weights file", path.display());
        }
        let device = fnav_learning::default_device();
        let frontier = || -> Result<GlobalPolicy> {
            let net = FrontierPolicy::load(path, &device)?;
            Ok(GlobalPolicy::Frontier(FrontierScorer::new(&net)))
        };
        let polar = || -> Result<GlobalPolicy> {
            let (net, task) = crate::eval_global::load_global_policy(path, &device)?;
            // Sampled, seeded per episode: see the module docs.
            Ok(GlobalPolicy::Polar(PolarProposer::new(
                &net,
                task,
                ActMode::Sample,
                0,
            )?))
        };
        let which = |r: Result<GlobalPolicy>, what: &str| {
            r.with_context(|| format!("--global {}: not a usable {what} policy", path.display()))
        };
        match kind {
            GlobalKindArg::Frontier => which(frontier(), "frontier-selection"),
            GlobalKindArg::Polar => which(polar(), "polar"),
            GlobalKindArg::Auto => match frontier() {
                Ok(p) => Ok(p),
                Err(fe) => polar().map_err(|pe| {
                    anyhow!(
                        "--global {}: neither a frontier-selection policy ({fe:#}) nor a polar \
                         policy ({pe:#})",
                        path.display()
                    )
                }),
            },
        }
    }

    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            GlobalPolicy::NearestFrontier => "nearest-frontier",
            GlobalPolicy::Frontier(_) => "frontier-selection",
            GlobalPolicy::Polar(_) => "polar (sampled)",
        }
    }

    /// A proposer of this policy.
    pub fn proposer(&self) -> Box<dyn Proposer> {
        match self {
            GlobalPolicy::NearestFrontier => Box::new(NearestFrontierProposer),
            GlobalPolicy::Frontier(s) => Box::new(FrontierProposer::new(s.clone())),
            GlobalPolicy::Polar(p) => Box::new(p.clone()),
        }
    }
}

/// A learned explorer, loaded once; every thread builds its own runner from it.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)] // one per run, never stored in bulk
pub enum Learned {
    /// `learned-frontier`: planner-executed picks of a frontier-selection policy.
    Frontier(FrontierScorer),
    /// `hierarchical`: a global policy and the local driver.
    Hierarchical(GlobalPolicy, LocalDriver),
}

impl Learned {
    /// Loads the weights `explorer` needs; `None` for a classical explorer.
    pub fn load(
        explorer: &str,
        global: Option<&str>,
        kind: GlobalKindArg,
        local: Option<&Path>,
    ) -> Result<Option<Learned>> {
        let global_default = default_asset("frontier_policy.safetensors");
        let global = global.map_or_else(|| global_default.display().to_string(), str::to_string);
        match explorer {
            "learned-frontier" => match GlobalPolicy::load(&global, kind)? {
                GlobalPolicy::Frontier(s) => Ok(Some(Learned::Frontier(s))),
                other => bail!(
                    "--explorer learned-frontier needs a frontier-selection policy; --global {global} \
                     is {}",
                    other.name()
                ),
            },
            "hierarchical" => {
                let g = GlobalPolicy::load(&global, kind)?;
                let local = local.map_or_else(
                    || default_asset("local_policy.safetensors"),
                    Path::to_path_buf,
                );
                if !local.is_file() {
                    bail!("--local {}: no such weights file", local.display());
                }
                let p = crate::eval_local::load_policy(&local)
                    .with_context(|| format!("--local {}", local.display()))?;
                let driver = LocalDriver::new(&p.net, p.task)
                    .with_context(|| format!("--local {}", local.display()))?;
                Ok(Some(Learned::Hierarchical(g, driver)))
            }
            _ => Ok(None),
        }
    }

    /// The explorer's name.
    pub fn name(&self) -> &'static str {
        match self {
            Learned::Frontier(_) => "learned-frontier",
            Learned::Hierarchical(..) => "hierarchical",
        }
    }

    /// One runner on `layout` with the classical settings `config` (budget, threshold,
    /// replan, view, curve).
    pub fn runner(
        &self,
        layout: &Arc<dyn Layout>,
        config: &ExploreConfig,
    ) -> Result<LearnedRunner> {
        Ok(match self {
            Learned::Frontier(s) => LearnedRunner::Planner(EpisodeRunner::with_explorer(
                layout.clone(),
                config.clone(),
                Box::new(LearnedFrontier::new(s.clone())),
            )?),
            Learned::Hierarchical(g, d) => {
                let cfg = HierarchicalConfig {
                    max_steps: config.max_steps,
                    coverage_threshold: config.coverage_threshold,
                    replan: config.replan,
                    view_size: config.view_size,
                    record_curve: config.record_curve,
                    ..HierarchicalConfig::default()
                };
                LearnedRunner::Hierarchical(Box::new(HierarchicalExplorer::new(
                    layout.clone(),
                    cfg,
                    d.clone(),
                    g.proposer(),
                )?))
            }
        })
    }
}

/// A learned explorer's episode runner.
#[allow(clippy::large_enum_variant)] // one per thread, never stored in bulk
pub enum LearnedRunner {
    /// Planner-executed (the classical runner with a learned explorer).
    Planner(EpisodeRunner),
    /// The hierarchical explorer.
    Hierarchical(Box<HierarchicalExplorer>),
}

impl LearnedRunner {
    /// Runs episode `seed` into `stats`, streaming to `observer`.
    pub fn run_with(
        &mut self,
        seed: u64,
        stats: &mut EpisodeStats,
        observer: &mut dyn EpisodeObserver,
    ) {
        match self {
            LearnedRunner::Planner(r) => r.run_with(seed, stats, observer),
            LearnedRunner::Hierarchical(h) => h.run_with(seed, stats, observer),
        }
    }
}

/// [`run_episodes`] for a learned explorer: one runner (one copy of the networks) per thread.
pub fn run_learned_episodes(
    learned: &Learned,
    layout: &Arc<dyn Layout>,
    config: &ExploreConfig,
    seed: u64,
    n: u64,
    pb: &ProgressBar,
) -> Result<Vec<EpisodeStats>> {
    // Build one here so that settings or shape errors surface before the threads start.
    learned.runner(layout, config).context("explore settings")?;
    let stats = (0..n)
        .into_par_iter()
        .map_init(
            || learned.runner(layout, config).expect("checked above"),
            |runner, i| {
                let mut s = EpisodeStats::default();
                runner.run_with(seed + i, &mut s, &mut fnav_mapping::NoObserver);
                pb.inc(1);
                s
            },
        )
        .collect();
    pb.finish_and_clear();
    Ok(stats)
}

/// Runs `explore`.
pub fn run(args: Args) -> Result<ExitCode> {
    let learned = Learned::load(
        &args.explorer,
        args.global.as_deref(),
        args.global_kind,
        args.local.as_deref(),
    )?;
    let kind = match &learned {
        // The config's explorer field is ignored by learned runners.
        Some(_) => ExplorerKind::NearestFrontier,
        None => {
            if args.global.is_some() || args.local.is_some() {
                bail!("--global and --local are for learned-frontier and hierarchical");
            }
            explorer_kind(&args.explorer)?
        }
    };
    let name = learned.as_ref().map_or(kind.name(), Learned::name);
    let cfg = args.opts.config(kind)?;
    let (layout, env_name) = args.opts.layout()?;
    let (seed, n) = (args.opts.seed, args.opts.episodes);
    if seed.checked_add(n).is_none() {
        bail!("--seed {seed} + --episodes {n} overflows");
    }
    if let Some(Learned::Hierarchical(g, _)) = &learned {
        eprintln!(
            "hierarchical: global policy {}, local policy argmax",
            g.name()
        );
    }
    let t = Instant::now();
    let pb = progress(n, name);
    let stats = match &learned {
        Some(l) => run_learned_episodes(l, &layout, &cfg, seed, n, &pb)?,
        None => run_episodes(&layout, &cfg, seed, n, &pb)?,
    };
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
    if let Some(path) = &args.gif {
        let (st, frames, bytes) = match &learned {
            Some(l) => {
                let mut runner = l.runner(&layout, &cfg)?;
                let mut rec = EpisodeGif::new(args.tile);
                let mut st = EpisodeStats::default();
                runner.run_with(seed, &mut st, &mut rec);
                let (frames, bytes) = rec
                    .save(path)
                    .with_context(|| format!("--gif {}", path.display()))?;
                (st, frames, bytes)
            }
            None => write_gif(&layout, &cfg, seed, args.tile, path)?,
        };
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
                "explorer": name,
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
        let name = if learned.is_none() && kind == ExplorerKind::Utility {
            format!("utility (lambda {})", cfg.lambda)
        } else {
            name.to_string()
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
