//! The flags `explore` and `plot explore` share (layout, seeds, explore settings, the
//! `--global` kind) and their translation into the library's settings; running the explorers
//! is the library's (`fnav_agents::explore::registry`).

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use fnav_agents::explore::GlobalKind;
use fnav_mapping::{ExploreConfig, ExplorerKind, Replan};
use fnav_world::Layout;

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
    /// Keep only seeds whose layout is held out of training (maps never trained on; one
    /// layout structure in 8, see crates/tasks/src/seeds.rs): episode i uses the i-th such
    /// seed from SEED.
    #[arg(long)]
    pub held_out_layouts: bool,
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

    /// The episodes' seeds (`--seed`, `--held-out-layouts`).
    pub fn seeds(&self) -> fnav_tasks::seeds::Seeds {
        fnav_tasks::seeds::Seeds::new(self.seed, self.held_out_layouts)
    }

    /// The validated config for `explorer`.
    pub fn config(&self, explorer: ExplorerKind) -> Result<ExploreConfig> {
        if self.episodes == 0 {
            bail!("--episodes must be at least 1");
        }
        crate::util::check_seeds(self.seed, self.episodes, self.any_seed)?;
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
