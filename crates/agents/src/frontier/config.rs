//! The settings of a `train frontier` run: the frontier-selection task, the network, the
//! expert data, imitation, PPO fine-tuning, validation and checkpoints. Documented serde
//! structs with defaults; [`RunConfig::validate`] names the field that is wrong.

use std::path::PathBuf;

use fnav_learning::nets::FrontierPolicyConfig;
use fnav_learning::ppo::PpoConfig;
use fnav_mapping::Replan;
use fnav_tasks::frontier_task::FrontierTaskConfig;
use fnav_tasks::seeds::{check_training_range, check_validation_range};
use serde::{Deserialize, Serialize};

use super::imitation::ImitationConfig;
use super::improve::ImproveConfig;
use crate::error::ResultExt;
use crate::run::{CheckpointConfig, RunConfig};
use crate::{Result, bail, msg};

/// Network settings; the canvas side and the candidate rows come from the task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Output channels of each 2x2 stride-2 conv layer (default: [16, 32, 32]).
    pub conv_channels: Vec<usize>,
    /// Width of the map embedding, candidate MLP and critic (default: 64).
    pub hidden: usize,
    /// Candidate features the network does not read, for ablations: `[1]` drops "this is
    /// nearest-frontier's pick" (fnav_tasks::frontier_task's feature table) (default: none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ignore_features: Vec<usize>,
}

impl Default for NetConfig {
    fn default() -> Self {
        let d = FrontierPolicyConfig::default();
        NetConfig {
            conv_channels: d.conv_channels,
            hidden: d.hidden,
            ignore_features: Vec::new(),
        }
    }
}

/// Where the expert data comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DataConfig {
    /// Expert directory; relative paths are relative to the run directory (default: "expert").
    pub dir: PathBuf,
    /// Episodes to generate when `dir` has no manifest (default: 2000).
    pub episodes: u64,
    /// First env seed of the generated episodes; they must stay below 90000 (default: 0).
    pub seed: u64,
    /// Replan rule of the expert when generating (default: commit, the task's).
    pub replan: Replan,
    /// Read at most this many decisions, 0 for all (default: 0).
    pub max_decisions: usize,
}

impl Default for DataConfig {
    fn default() -> Self {
        DataConfig {
            dir: PathBuf::from("expert"),
            episodes: 2000,
            seed: 0,
            replan: Replan::Commit,
            max_decisions: 0,
        }
    }
}

/// Periodic validation for `best.safetensors`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Validate every this many PPO updates, and after the last one (default: 10).
    pub every_updates: u64,
    /// First validation seed; seeds must stay in 90000..100000 (default: 90000).
    pub seed: u64,
    /// Validation episodes, one per seed (default: 200).
    pub episodes: u64,
    /// Episodes run in lock step for batched inference (default: 25).
    pub parallel: usize,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            every_updates: 10,
            seed: 90_000,
            episodes: 200,
            parallel: 25,
        }
    }
}

/// A `train frontier` run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontierTrainConfig {
    /// Environments stepped together in PPO (default: 16).
    pub num_envs: usize,
    /// The frontier-selection task (env, candidates, replan, budget, reward scale).
    pub task: FrontierTaskConfig,
    /// The network.
    pub net: NetConfig,
    /// Expert data for stage 1.
    pub data: DataConfig,
    /// Stage 1: behaviour cloning (epochs = 0 skips it).
    pub imitation: ImitationConfig,
    /// Stage 1b: policy improvement over nearest-frontier by cost-to-go regression on a
    /// mixture of layouts (`iterations = 0`, the default, skips it).
    pub improve: ImproveConfig,
    /// Stage 2: PPO (timesteps are decisions).
    pub ppo: PpoConfig,
    /// Skip PPO fine-tuning entirely (default: false).
    pub skip_ppo: bool,
    /// Collect PPO rollouts through the policy's hand-written kernel
    /// (`fnav_agents::kernels::FrontierHostForward`: one per env, embeddings kept between
    /// decisions) instead of burn's batched forward (default: true). The kernel computes the
    /// same network up to float rounding, so the recorded log-probabilities match the
    /// update's to about 1e-6, not bit for bit; false acts through burn, as before session 11.
    pub kernel_rollouts: bool,
    /// Start PPO from this frontier-policy file instead of stage 1 (which is then skipped):
    /// any canvas side (the network pools over the map), the same `[net]` shape and
    /// candidate rows; e.g. the shipped FourRooms policy fine-tuned on another family
    /// (default: none). Ignored on `--resume` once PPO has started.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init: Option<PathBuf>,
    /// Validation for best.safetensors.
    pub eval: ValidationConfig,
    /// Checkpoints.
    pub checkpoint: CheckpointConfig,
}

impl Default for FrontierTrainConfig {
    fn default() -> Self {
        FrontierTrainConfig {
            num_envs: 16,
            task: FrontierTaskConfig::default(),
            net: NetConfig::default(),
            data: DataConfig::default(),
            imitation: ImitationConfig::default(),
            improve: ImproveConfig::default(),
            ppo: PpoConfig {
                total_timesteps: 100_000,
                learning_rate: 1e-4,
                num_steps: 32,
                num_minibatches: 4,
                update_epochs: 4,
                gamma: 1.0,
                gae_lambda: 0.95,
                clip_coef: 0.1,
                ent_coef: 0.001,
                ..PpoConfig::default()
            },
            skip_ppo: false,
            kernel_rollouts: true,
            init: None,
            eval: ValidationConfig::default(),
            checkpoint: CheckpointConfig::default(),
        }
    }
}

impl FrontierTrainConfig {
    /// The network config for observations of this task.
    pub fn net_config(&self, side: usize) -> FrontierPolicyConfig {
        FrontierPolicyConfig {
            side,
            max_candidates: self.task.max_candidates,
            cand_features: self.task.cand_features(),
            conv_channels: self.net.conv_channels.clone(),
            hidden: self.net.hidden,
            ignore_features: self.net.ignore_features.clone(),
            ..FrontierPolicyConfig::default()
        }
    }
}

impl RunConfig for FrontierTrainConfig {
    /// Checks every section; the message names the field.
    fn validate(&self) -> Result<()> {
        if self.num_envs == 0 || self.num_envs > 1024 {
            bail!("num_envs must be in 1..=1024, got {}", self.num_envs);
        }
        self.task.validate().context("[task]")?;
        self.net_config(40).validate().context("[net]")?;
        if self.imitation.epochs > 0 {
            self.imitation.validate().context("[imitation]")?;
        }
        if self.improve.iterations > 0 {
            self.improve.validate(&self.task)?;
        }
        self.ppo
            .validate_for(self.num_envs, false)
            .context("[ppo]")?;
        let d = &self.data;
        if d.episodes == 0 {
            bail!("[data] episodes must be at least 1");
        }
        check_training_range(d.seed, d.episodes).map_err(|m| msg!("[data]: generated {m}"))?;
        let e = &self.eval;
        if e.every_updates == 0 || self.checkpoint.every_updates == 0 {
            bail!("eval.every_updates and checkpoint.every_updates must be at least 1");
        }
        if e.episodes == 0 || e.parallel == 0 {
            bail!("eval.episodes and eval.parallel must be at least 1");
        }
        check_validation_range(e.seed, e.episodes).map_err(|m| msg!("eval: {m}"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_are_named() {
        FrontierTrainConfig::default().validate().unwrap();
        assert!(toml::from_str::<FrontierTrainConfig>("[imitation]\nepochz = 1\n").is_err());
        let eval = ValidationConfig {
            seed: 100_000,
            ..Default::default()
        };
        let data = DataConfig {
            seed: 89_999,
            episodes: 2,
            ..Default::default()
        };
        for (bad, needle) in [
            (
                FrontierTrainConfig {
                    eval,
                    ..Default::default()
                },
                "validation seeds",
            ),
            (
                FrontierTrainConfig {
                    data,
                    ..Default::default()
                },
                "below 90000",
            ),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
    }
}
