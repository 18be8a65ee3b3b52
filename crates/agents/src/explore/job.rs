//! The settings every exploration job shares (`explore`, `plot explore`, anything that runs
//! explorers over a range of layouts): the layout (an id or a text map file), the episodes and
//! their seeds, the replan rule and the classical explorers' settings, checked with errors that
//! name the setting (by its command-line flag: these are the jobs' flags). With the `cli`
//! feature the struct is also a clap argument group, so every job's command takes the same
//! flags with the same help.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fnav_mapping::{ExploreConfig, ExplorerKind, Replan};
use fnav_tasks::seeds::{Seeds, check_eval_range};
use fnav_world::Layout;

use crate::error::ResultExt;
use crate::{Result, bail, msg};

/// When the explorer re-decides (DESIGN.md's `replan`), as a job setting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum ReplanArg {
    /// Re-decide as soon as the target is no longer a frontier.
    #[default]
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

/// The settings every exploration job shares (see the module docs).
#[derive(Clone, Debug)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct ExploreJob {
    /// MiniGrid id of the layouts.
    #[cfg_attr(feature = "cli", arg(long, default_value = "MiniGrid-FourRooms-v0"))]
    pub env: String,
    /// A text map file to explore instead of `--env` (every episode uses that one map; see
    /// crates/world/src/textmap.rs for the format).
    #[cfg_attr(feature = "cli", arg(long, value_name = "FILE"))]
    pub map: Option<PathBuf>,
    /// Episodes to run; episode i uses env seed SEED + i.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 1000))]
    pub episodes: u64,
    /// Allow seeds below 100000 (training and validation layouts), e.g. to look at a training
    /// layout; evaluation numbers must not come from them.
    #[cfg_attr(feature = "cli", arg(long))]
    pub any_seed: bool,
    /// Env seed of the first episode (evaluation seeds start at 100000).
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 100_000))]
    pub seed: u64,
    /// Keep only seeds whose layout is held out of training (maps never trained on; one
    /// layout structure in 8, see crates/tasks/src/seeds.rs): episode i uses the i-th such
    /// seed from SEED.
    #[cfg_attr(feature = "cli", arg(long))]
    pub held_out_layouts: bool,
    /// When to re-decide: `on-change` (as soon as the target is no longer a frontier) or
    /// `commit` (finish each plan).
    #[cfg_attr(feature = "cli", arg(long, value_enum, default_value = "on-change"))]
    pub replan: ReplanArg,
    /// `utility`'s weight of path cost against information gain (score = gain - lambda * cost).
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = 0.3, allow_negative_numbers = true)
    )]
    pub lambda: f64,
    /// `distance-advantage`'s weight of a cluster's isolation (its BFS distance to the
    /// nearest other frontier) against its reach cost (score = cost - advantage * isolation;
    /// 0 is nearest-frontier).
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = 0.2, allow_negative_numbers = true)
    )]
    pub advantage: f64,
    /// `room-first`'s extra actions for a frontier whose reach pose is outside the agent's
    /// room (what it reaches without crossing a door; 0 is nearest-frontier).
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    pub door_penalty: f64,
    /// Coverage (fraction of reachable cells seen) at which an episode counts as covered and
    /// ends, in (0, 1].
    #[cfg_attr(
        feature = "cli",
        arg(long, default_value_t = 1.0, allow_negative_numbers = true)
    )]
    pub threshold: f64,
    /// Low-level step budget per episode.
    #[cfg_attr(feature = "cli", arg(long, default_value_t = 2000))]
    pub budget: u32,
}

/// The layout of a job: the text map file `map` if given (errors name it), else the layout id
/// `env_id` (errors name `--env`).
pub fn job_layout(env_id: &str, map: Option<&Path>) -> Result<Arc<dyn Layout>> {
    match map {
        Some(p) => {
            let state = fnav_world::textmap::load(p)?;
            Ok(Arc::new(fnav_world::layout::FixedLayout::new(state)))
        }
        None => fnav_world::make(env_id).with_context(|| format!("--env {env_id}")),
    }
}

/// `--seed`/`--episodes` checked by [`check_eval_range`] (evaluation seeds start at 100000
/// unless `--any-seed`; the last seed must exist), the error naming the flag.
pub fn check_job_seeds(seed: u64, n: u64, any_seed: bool) -> Result<()> {
    check_eval_range(seed, n, any_seed).map_err(|m| msg!("--seed: {m}"))
}

impl ExploreJob {
    /// The layout (`--map` or `--env`) and a name for reports.
    pub fn layout(&self) -> Result<(Arc<dyn Layout>, String)> {
        match &self.map {
            Some(p) => {
                let l = job_layout(&self.env, Some(p))
                    .with_context(|| format!("--map {}", p.display()))?;
                Ok((l, p.display().to_string()))
            }
            None => Ok((job_layout(&self.env, None)?, self.env.clone())),
        }
    }

    /// The episodes' seeds (`--seed`, `--held-out-layouts`).
    pub fn seeds(&self) -> Seeds {
        Seeds::new(self.seed, self.held_out_layouts)
    }

    /// The validated config for `explorer`.
    pub fn config(&self, explorer: ExplorerKind) -> Result<ExploreConfig> {
        if self.episodes == 0 {
            bail!("--episodes must be at least 1");
        }
        check_job_seeds(self.seed, self.episodes, self.any_seed)?;
        if !(self.threshold > 0.0 && self.threshold <= 1.0) {
            bail!("--threshold {} must be in (0, 1]", self.threshold);
        }
        if self.budget == 0 {
            bail!("--budget must be at least 1");
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            bail!("--lambda {} must be finite and >= 0", self.lambda);
        }
        if !(self.advantage.is_finite() && self.advantage >= 0.0) {
            bail!("--advantage {} must be finite and >= 0", self.advantage);
        }
        if !(self.door_penalty.is_finite() && self.door_penalty >= 0.0) {
            bail!(
                "--door-penalty {} must be finite and >= 0",
                self.door_penalty
            );
        }
        let cfg = ExploreConfig {
            explorer,
            replan: self.replan.into(),
            lambda: self.lambda,
            advantage: self.advantage,
            door_penalty: self.door_penalty,
            coverage_threshold: self.threshold,
            max_steps: self.budget,
            ..ExploreConfig::default()
        };
        cfg.validate().context("explore settings")?;
        Ok(cfg)
    }
}
