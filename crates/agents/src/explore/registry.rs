//! Every explorer by name, classical and learned, with its options: the one list that
//! `explore`, `plot explore` and `demo` (and later the Python package) use.
//!
//! Classical explorers ([`ExplorerKind`]): `nearest-frontier`, `utility`, `random-frontier`,
//! `random-walk`, and `oracle` (full knowledge of the true map: the lower-bound yardstick).
//! Learned ones:
//!
//! - `learned-frontier`: the frontier-selection policy picks a cluster, the pose planner
//!   executes it under the classical replan rules and budget. Weights: the `global` option
//!   (default `assets/frontier_policy.safetensors`).
//! - `hierarchical`: a global policy proposes a sub-goal cell and the local policy drives there
//!   on the growing map (budget `2 * optimal + 10` per sub-goal, 2000 steps and 1000 proposals
//!   per episode; `on-change` also ends a drive when its frontier goal stops being a frontier).
//!   `global` is a frontier-selection policy (default), a polar `train global` checkpoint
//!   (always *sampled*, from a stream seeded per episode by its env seed), or
//!   `nearest-frontier` (the classical proposer); `local` a `train local` checkpoint (default
//!   `assets/local_any.safetensors`, the any-size policy; `assets/local_policy.safetensors` is the paper's FourRooms one).
//!
//! What `global` holds is read from the file ([`GlobalKind::Auto`]): a frontier-policy file
//! (format tag `fnav-frontier-policy-v1`, or a PPO checkpoint whose policy config is a frontier
//! policy's) is `frontier`, a `train global` checkpoint is `polar`. A default `assets/...` path
//! is looked up in the working directory, then in the source tree the crate was built from. A
//! missing or unreadable weights file is an error naming it.
//!
//! Episodes run in parallel over rayon's threads, one runner (one copy of the networks) per
//! thread; an episode depends only on its seed, so results do not depend on the thread count.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fnav_learning::agent::ActMode;
use fnav_mapping::{EpisodeRunner, EpisodeStats, ExploreConfig, ExplorerKind, RunEpisode};
use fnav_tasks::seeds::Seeds;
use fnav_world::Layout;
use rayon::prelude::*;

use crate::error::ResultExt;
use crate::frontier::{FrontierScorer, LearnedFrontier};
use crate::global::PolarProposer;
use crate::global::eval::load_global_policy;
use crate::local::{LocalDriver, load_policy};
use crate::{Result, bail, msg};
use fnav_infer::hierarchical::{HierarchicalConfig, HierarchicalExplorer};
use fnav_infer::proposer::{FrontierProposer, NearestFrontierProposer, Proposer};

/// The learned explorers' names, after the classical ones ([`ExplorerKind::ALL`]).
pub const LEARNED: [&str; 2] = ["learned-frontier", "hierarchical"];

/// Every explorer's name, classical first.
pub fn names() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = ExplorerKind::ALL.map(ExplorerKind::name).to_vec();
    v.extend(LEARNED);
    v
}

/// A shipped asset: `assets/NAME` in the working directory if it is there, else in the source
/// tree this crate was built from (so the defaults work from any directory of a checkout).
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

/// What a `global` weights file holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum GlobalKind {
    /// Read it from the file's metadata.
    #[default]
    Auto,
    /// A frontier-selection policy.
    Frontier,
    /// A polar `train global` policy.
    Polar,
}

/// The options of the learned explorers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExplorerOptions {
    /// The global policy: a weights path or `nearest-frontier` (hierarchical only)
    /// (default: the shipped frontier-selection policy).
    pub global: Option<String>,
    /// What `global` holds (default: read from the file).
    pub global_kind: GlobalKind,
    /// The local policy of `hierarchical` (default: the shipped one).
    pub local: Option<PathBuf>,
    /// A frontier-selection policy's logit lead needed to overrule nearest-frontier's pick
    /// ([`FrontierScorer::with_margin`]; default 0: its argmax).
    pub margin: f32,
}

/// An explorer named on the command line, before its weights are loaded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ExplorerSpec {
    /// A classical explorer.
    Classical(ExplorerKind),
    /// `learned-frontier` or `hierarchical`.
    Learned(&'static str),
}

impl ExplorerSpec {
    /// Parses a name, naming the known explorers on failure.
    pub fn parse(name: &str) -> Result<ExplorerSpec> {
        if let Some(l) = LEARNED.iter().find(|l| **l == name) {
            return Ok(ExplorerSpec::Learned(l));
        }
        ExplorerKind::from_name(name)
            .map(ExplorerSpec::Classical)
            .map_err(|_| {
                msg!(
                    "--explorer {name:?} is unknown: known explorers are {}, learned-frontier, hierarchical",
                    ExplorerKind::ALL.map(ExplorerKind::name).join(", ")
                )
            })
    }

    /// Loads the weights a learned explorer needs with `opts`; a classical explorer takes no
    /// options.
    pub fn load(&self, opts: &ExplorerOptions) -> Result<LoadedExplorer> {
        match self {
            ExplorerSpec::Classical(kind) => {
                if opts.global.is_some() || opts.local.is_some() || opts.margin != 0.0 {
                    bail!(
                        "--global, --local and --margin are for learned-frontier and hierarchical"
                    );
                }
                Ok(LoadedExplorer::Classical(*kind))
            }
            ExplorerSpec::Learned(name) => load_learned(name, opts),
        }
    }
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
    pub fn load(spec: &str, kind: GlobalKind) -> Result<GlobalPolicy> {
        if spec == "nearest-frontier" {
            return Ok(GlobalPolicy::NearestFrontier);
        }
        if spec.contains('+') {
            // An ensemble of frontier-selection policies: `A+B+...`.
            if kind == GlobalKind::Polar {
                bail!("--global {spec}: an ensemble (`A+B`) is of frontier-selection policies");
            }
            let mut members = Vec::new();
            for part in spec.split('+') {
                match GlobalPolicy::load(part, GlobalKind::Frontier)? {
                    GlobalPolicy::Frontier(s) => members.push(s),
                    _ => bail!("--global {spec}: {part} is not a frontier-selection policy"),
                }
            }
            return Ok(GlobalPolicy::Frontier(
                FrontierScorer::ensemble(members).map_err(|e| msg!("--global {spec}: {e}"))?,
            ));
        }
        let path = Path::new(spec);
        if !path.is_file() {
            bail!("--global {}: no such weights file", path.display());
        }
        let device = fnav_learning::default_device();
        let frontier = || -> Result<GlobalPolicy> {
            Ok(GlobalPolicy::Frontier(
                crate::frontier::learned::load_scorer(path, &device)?,
            ))
        };
        let polar = || -> Result<GlobalPolicy> {
            let (net, task) = load_global_policy(path, &device)?;
            // Sampled, seeded per episode: see the module docs.
            Ok(GlobalPolicy::Polar(crate::global::polar_proposer_of(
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
            GlobalKind::Frontier => which(frontier(), "frontier-selection"),
            GlobalKind::Polar => which(polar(), "polar"),
            GlobalKind::Auto => match frontier() {
                Ok(p) => Ok(p),
                Err(fe) => polar().map_err(|pe| {
                    msg!(
                        "--global {}: neither a frontier-selection policy ({}) nor a polar \
                         policy ({})",
                        path.display(),
                        chain(&fe),
                        chain(&pe)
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

/// An error and its causes joined by `: ` (as `anyhow`'s `{:#}` prints them).
fn chain(e: &crate::Error) -> String {
    let mut out = e.to_string();
    let mut cause = std::error::Error::source(e);
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}

/// An explorer with its weights loaded; every thread builds its own runner from it.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)] // one per run, never stored in bulk
pub enum LoadedExplorer {
    /// A classical explorer.
    Classical(ExplorerKind),
    /// `learned-frontier`: planner-executed picks of a frontier-selection policy.
    Frontier(FrontierScorer),
    /// `hierarchical`: a global policy and the local driver.
    Hierarchical(GlobalPolicy, LocalDriver),
}

fn load_learned(explorer: &str, opts: &ExplorerOptions) -> Result<LoadedExplorer> {
    let global_default = default_asset("frontier_policy.safetensors");
    let global = opts
        .global
        .clone()
        .unwrap_or_else(|| global_default.display().to_string());
    if !(opts.margin.is_finite() && opts.margin >= 0.0) {
        bail!("--margin {} must be finite and at least 0", opts.margin);
    }
    let load = || -> Result<GlobalPolicy> {
        Ok(match GlobalPolicy::load(&global, opts.global_kind)? {
            GlobalPolicy::Frontier(s) => GlobalPolicy::Frontier(s.with_margin(opts.margin)),
            other if opts.margin > 0.0 => bail!(
                "--margin needs a frontier-selection policy; --global {global} is {}",
                other.name()
            ),
            other => other,
        })
    };
    match explorer {
        "learned-frontier" => match load()? {
            GlobalPolicy::Frontier(s) => Ok(LoadedExplorer::Frontier(s)),
            other => bail!(
                "--explorer learned-frontier needs a frontier-selection policy; --global {global} \
                 is {}",
                other.name()
            ),
        },
        _ => {
            let g = load()?;
            let local = opts
                .local
                .clone()
                .unwrap_or_else(|| default_asset("local_any.safetensors"));
            if !local.is_file() {
                bail!("--local {}: no such weights file", local.display());
            }
            let p = load_policy(&local).with_context(|| format!("--local {}", local.display()))?;
            let driver = crate::local::driver_of(&p.net, p.task)
                .with_context(|| format!("--local {}", local.display()))?;
            Ok(LoadedExplorer::Hierarchical(g, driver))
        }
    }
}

impl LoadedExplorer {
    /// The explorer's name.
    pub fn name(&self) -> &'static str {
        match self {
            LoadedExplorer::Classical(k) => k.name(),
            LoadedExplorer::Frontier(_) => "learned-frontier",
            LoadedExplorer::Hierarchical(..) => "hierarchical",
        }
    }

    /// Whether it is a learned explorer.
    pub fn is_learned(&self) -> bool {
        !matches!(self, LoadedExplorer::Classical(_))
    }

    /// The classical settings for this explorer from `config` (a learned explorer ignores
    /// the explorer field).
    fn settings(&self, config: &ExploreConfig) -> ExploreConfig {
        match self {
            LoadedExplorer::Classical(k) => ExploreConfig {
                explorer: *k,
                ..config.clone()
            },
            _ => config.clone(),
        }
    }

    /// One runner on `layout` with the classical settings `config` (budget, threshold,
    /// replan, view, curve; the explorer field is this explorer's).
    pub fn runner(&self, layout: &Arc<dyn Layout>, config: &ExploreConfig) -> Result<Runner> {
        let config = self.settings(config);
        Ok(match self {
            LoadedExplorer::Classical(_) => {
                Box::new(EpisodeRunner::with_layout(layout.clone(), config)?)
            }
            LoadedExplorer::Frontier(s) => Box::new(EpisodeRunner::with_explorer(
                layout.clone(),
                config,
                Box::new(LearnedFrontier::new(s.clone())),
            )?),
            LoadedExplorer::Hierarchical(g, d) => {
                let cfg = HierarchicalConfig::with(&config);
                Box::new(HierarchicalExplorer::new(
                    layout.clone(),
                    cfg,
                    d.clone(),
                    g.proposer(),
                )?)
            }
        })
    }

    /// Runs the first `n` episodes of `seeds` (from a start seed, held-out layouts only if
    /// asked; [`Seeds`]) in parallel over rayon's threads; results in seed order
    /// (each episode depends only on its seed, so the output does not depend on the thread
    /// count). `tick` is called once per finished episode (a progress bar).
    pub fn run_episodes(
        &self,
        layout: &Arc<dyn Layout>,
        config: &ExploreConfig,
        seeds: impl Into<Seeds>,
        n: u64,
        tick: &(dyn Fn() + Sync),
    ) -> Result<Vec<EpisodeStats>> {
        // Build one here so that settings or shape errors surface before the threads start.
        self.runner(layout, config).context("explore settings")?;
        let seeds = seeds.into().first(layout, n).map_err(crate::Error::Env)?;
        Ok(seeds
            .into_par_iter()
            .map_init(
                || self.runner(layout, config).expect("checked above"),
                |runner, seed| {
                    let mut s = EpisodeStats::default();
                    runner.run_with(seed, &mut s, &mut fnav_mapping::NoObserver);
                    tick();
                    s
                },
            )
            .collect())
    }
}

/// An explorer's episode runner (one per thread).
pub type Runner = Box<dyn RunEpisode>;
