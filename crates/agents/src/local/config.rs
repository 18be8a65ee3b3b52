//! The settings of a `train local` run: the task, the curriculum, the expert data, PPO, the
//! conv-LSTM, the loop and the optional DAgger phase. Documented serde structs with defaults;
//! [`RunConfig::validate`] names the field that is wrong.

use std::path::PathBuf;

use fnav_learning::nets::ConvLstmPolicyConfig;
use fnav_learning::ppo::PpoConfig;
use fnav_tasks::expert::ExpertConfig;
use fnav_tasks::local_task::{CurriculumConfig, LocalObservation, LocalTaskConfig};
use fnav_tasks::{SubmapConfig, SubmapSource};
use serde::{Deserialize, Serialize};

use super::dagger::DaggerConfig;
use crate::error::ResultExt;
use crate::run::RunConfig;
use fnav_tasks::seeds::{check_training_range, check_validation_range};

use crate::{Result, bail, msg};

/// Where the submaps come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// MiniGrid env id of the expert episodes (default: MiniGrid-FourRooms-v0).
    pub env: String,
    /// First expert seed of the training submaps (default: 0).
    pub train_seed: u64,
    /// Expert episodes of the training submaps; about 15 submaps each in FourRooms
    /// (default: 200).
    pub train_episodes: u64,
    /// First expert seed of the validation submaps, disjoint from training (default: 90000).
    pub val_seed: u64,
    /// Expert episodes of the validation submaps (default: 20).
    pub val_episodes: u64,
    /// Which snapshots become submaps (default: every decision and the final map).
    pub submaps: SubmapConfig,
    /// Further env ids whose expert episodes (the same seeds and counts) join the submaps: a
    /// mixture of layout families and sizes (default: none). Canvases of different sides need
    /// `task.window` (one network input for all).
    pub more_envs: Vec<String>,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            env: "MiniGrid-FourRooms-v0".into(),
            train_seed: 0,
            train_episodes: 200,
            val_seed: 90_000,
            val_episodes: 20,
            submaps: SubmapConfig::default(),
            more_envs: Vec::new(),
        }
    }
}

impl DataConfig {
    /// `env` and then `more_envs`.
    pub fn envs(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.env.as_str()).chain(self.more_envs.iter().map(String::as_str))
    }

    /// The submaps of `episodes` expert episodes from `seed` (below 100000 on layouts that are
    /// not held out; from 100000 only held-out layouts if `held_out_only`).
    pub fn source(&self, seed: u64, episodes: u64, held_out_only: bool) -> Result<SubmapSource> {
        let mut all = Vec::new();
        for env in self.envs() {
            let expert = ExpertConfig {
                env: env.to_string(),
                episodes,
                seed,
                held_out_layouts: held_out_only,
                ..ExpertConfig::default()
            };
            let part =
                SubmapSource::generate(&expert, self.submaps.clone()).with_context(|| {
                    format!("{env}: expert submaps of seeds {seed}..{}", seed + episodes)
                })?;
            all.extend_from_slice(part.submaps());
        }
        let s = SubmapSource::from_submaps(all, self.submaps.clone());
        if s.is_empty() {
            bail!("expert seeds {seed}..{} gave no submaps", seed + episodes);
        }
        Ok(s)
    }
}

/// Training-loop settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopConfig {
    /// Factor on the task's rewards before PPO sees them (+100 becomes +1) (default: 0.01).
    pub reward_scale: f32,
    /// Validate every this many updates (and at the end), at least 1: the best policy is
    /// chosen by validation (default: 10).
    pub eval_every: u64,
    /// Validation episodes, at least 1 (default: 200).
    pub val_tasks: u64,
    /// Write last.safetensors at least this often, seconds (default: 120).
    pub checkpoint_secs: u64,
    /// Run the PPO phase (after the imitation phase when `[imitation]` is set); false stops
    /// after imitation (default: true).
    pub ppo: bool,
    /// Start the network from this checkpoint's weights (a `train local` file of the same
    /// network shape, e.g. a PPO run's best.safetensors) instead of a random draw; ignored on
    /// `--resume` (default: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init: Option<PathBuf>,
}

impl Default for LoopConfig {
    fn default() -> Self {
        LoopConfig {
            reward_scale: 0.01,
            eval_every: 10,
            val_tasks: 200,
            checkpoint_secs: 120,
            ppo: true,
            init: None,
        }
    }
}

/// Everything `train local` reads from its TOML file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainLocalConfig {
    /// The task: reward, observation (default: shortest-path reward, global view).
    pub task: LocalTaskConfig,
    /// Envs and submap repeats (default: 16 envs, 20 episodes per submap).
    pub curriculum: CurriculumConfig,
    /// Expert data (default: FourRooms, train seeds 0.., validation 90000..).
    pub data: DataConfig,
    /// PPO (default: recurrent, 128 steps per env, 16-step sequences, minibatches of 64
    /// sequences, 2 epochs, no value clipping).
    pub ppo: PpoConfig,
    /// The conv-LSTM; channels, height, width and goal_dim are set from the task (default: 4
    /// convs of 64 2x2 filters with strides [2, 2, 2, 1], LSTM 128).
    pub net: ConvLstmPolicyConfig,
    /// Validation and checkpoint cadence, reward scale.
    #[serde(rename = "loop")]
    pub train: LoopConfig,
    /// The DAgger warm start from the pose-space oracle before PPO
    /// ([`fnav_learning::dagger::DaggerConfig`]); absent: PPO alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub imitation: Option<DaggerConfig>,
}

impl Default for TrainLocalConfig {
    fn default() -> Self {
        TrainLocalConfig {
            task: LocalTaskConfig::default(),
            curriculum: CurriculumConfig::default(),
            data: DataConfig::default(),
            ppo: PpoConfig {
                total_timesteps: 500_000,
                num_steps: 128,
                num_minibatches: 2,
                update_epochs: 2,
                clip_vloss: false,
                seq_len: 16,
                learning_rate: 5e-4,
                ..PpoConfig::default()
            },
            net: ConvLstmPolicyConfig::default(),
            train: LoopConfig::default(),
            imitation: None,
        }
    }
}

impl RunConfig for TrainLocalConfig {
    /// Sets the network's input shape from the task (canvas side of the env's layout).
    fn complete(&mut self) {
        let side = canvas_side(&self.data.env).unwrap_or(40);
        let (c, h, w) = self.task.planes(side);
        self.net.channels = c;
        self.net.height = h;
        self.net.width = w;
        self.net.goal_dim = self.task.goal_dim();
        self.net.num_actions = fnav_tasks::local_task::NUM_ACTIONS;
        if self.task.observation == LocalObservation::View && self.net.strides == [2, 2, 2, 1] {
            // A 7x7 view cannot take three stride-2 layers: stride 1 keeps 7 -> 3.
            self.net.strides = vec![1, 1, 1, 1];
        }
    }

    /// Checks every section.
    fn validate(&self) -> Result<()> {
        self.task.validate().context("[task]")?;
        self.curriculum.validate().context("[curriculum]")?;
        self.data.submaps.validate().context("[data.submaps]")?;
        self.ppo.validate().context("[ppo]")?;
        self.ppo
            .validate_for(self.curriculum.num_envs, true)
            .context("[ppo] with [curriculum] num_envs")?;
        self.net.validate().context("[net]")?;
        let sides: Vec<Option<usize>> = self.data.envs().map(canvas_side).collect();
        if let Some(k) = sides.iter().position(Option::is_none) {
            let env = self.data.envs().nth(k).unwrap_or_default();
            bail!("[data] env {env:?} is not a layout id");
        }
        if sides.windows(2).any(|w| w[0] != w[1]) && self.task.window == 0 {
            bail!(
                "[data] envs of different canvas sides ({:?}) need task.window (one network \
                 input for every canvas)",
                sides.iter().flatten().collect::<Vec<_>>()
            );
        }
        if self.data.train_episodes == 0 || self.data.val_episodes == 0 {
            bail!("[data] train_episodes and val_episodes must be positive");
        }
        // DESIGN.md's ranges: training layouts below 90000, validation 90000..100000 (so the
        // two never overlap and neither touches an evaluation layout).
        let d = &self.data;
        check_training_range(d.train_seed, d.train_episodes).map_err(|m| msg!("[data] {m}"))?;
        check_validation_range(d.val_seed, d.val_episodes).map_err(|m| msg!("[data] {m}"))?;
        if let Some(im) = &self.imitation {
            im.validate().context("[imitation]")?;
        }
        if !self.train.ppo && self.imitation.as_ref().is_none_or(|i| i.total_frames == 0) {
            bail!("[loop] ppo = false needs an [imitation] phase with total_frames > 0");
        }
        if self.train.eval_every == 0 || self.train.val_tasks == 0 {
            bail!(
                "[loop] eval_every and val_tasks must be at least 1: the best policy is chosen \
                 by validation, and a validation over nothing would pick any"
            );
        }
        if !(self.train.reward_scale > 0.0 && self.train.reward_scale.is_finite()) {
            bail!("[loop] reward_scale must be positive");
        }
        Ok(())
    }
}

/// `C = 2 * max(W, H) + 2` of an env id's layout (DESIGN.md, "Observed map").
pub fn canvas_side(env: &str) -> Option<usize> {
    let layout = fnav_world::make(env).ok()?;
    let mut e = fnav_world::Env::new(layout, 7).ok()?;
    e.reset(0);
    let g = e.grid();
    Some(2 * g.width().max(g.height()) + 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mixture of canvases needs one network input (`task.window`); with it, the submaps of
    /// every env are in the source, each on its own canvas.
    #[test]
    fn a_mixture_of_canvas_sizes_needs_a_window_and_keeps_every_env() {
        let mut cfg = TrainLocalConfig::default();
        cfg.task.frame = fnav_mapping::Frame::Agent;
        cfg.data.more_envs = vec!["FrontierNav-Maze-15x15-v0".into()];
        cfg.complete();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("task.window"), "{e}");
        cfg.task.window = 40;
        cfg.complete();
        cfg.validate().unwrap();
        assert_eq!((cfg.net.height, cfg.net.width), (40, 40));
        let s = cfg.data.source(0, 3, false).unwrap();
        let mut sides: Vec<usize> = s.submaps().iter().map(|m| m.side()).collect();
        sides.dedup();
        sides.sort();
        sides.dedup();
        assert_eq!(sides, vec![32, 40]);
        cfg.data.more_envs = vec!["MiniGrid-Bogus-v9".into()];
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("MiniGrid-Bogus-v9"), "{e}");
    }
}
