//! The settings of a `train global` run (DESIGN.md, "Global policy task"): the task, PPO, the
//! paper's MLP, validation and checkpoint cadence. Documented serde structs with defaults;
//! [`RunConfig::validate`] names the field that is wrong.

use fnav_learning::agent::ActMode;
use fnav_learning::env::ActionSpace;
use fnav_learning::nets::MlpPolicyConfig;
use fnav_learning::ppo::PpoConfig;
use fnav_tasks::global_task::GlobalConfig;
use fnav_tasks::seeds::{VALIDATION_SEED, check_validation_range};
use serde::{Deserialize, Serialize};

use crate::error::ResultExt;
use crate::run::{CheckpointConfig, RunConfig};
use crate::{Result, bail, msg};

/// How a learned policy acts during evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The Gaussian mean.
    Deterministic,
    /// A draw from the policy's Gaussian (seeded).
    Sampled,
}

impl Mode {
    /// The agent's mode.
    pub fn act_mode(self) -> ActMode {
        match self {
            Mode::Deterministic => ActMode::Deterministic,
            Mode::Sampled => ActMode::Sample,
        }
    }

    /// Both modes, deterministic first.
    pub const ALL: [Mode; 2] = [Mode::Deterministic, Mode::Sampled];

    /// The name printed in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Deterministic => "deterministic",
            Mode::Sampled => "sampled",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;

    /// `deterministic` or `sampled`.
    fn from_str(s: &str) -> std::result::Result<Mode, String> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown mode {s:?}: deterministic or sampled"))
    }
}

/// Network settings: the paper's MLP, separate actor and critic.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Hidden layer widths of actor and critic (default: [64, 64]).
    pub hidden: Vec<usize>,
    /// Initial log standard deviation of the Gaussian head (default: 0.0).
    pub init_log_std: f32,
    /// When set, the Gaussian's state-independent log-std is not learned: it is annealed
    /// linearly from `init_log_std` at the first update to this value at the last. Why: a
    /// learned log-std stays wide on this task, and the mean of a wide policy is a poor policy
    /// (DESIGN.md: a deterministic polar policy repeats its wasted proposals to the cap).
    /// With the spread annealed away, the sampled actions converge on the mean, so the returns
    /// PPO optimises become those of the mean action, the deterministic mode's (default: none,
    /// learned).
    pub log_std_final: Option<f32>,
    /// Fraction of the run over which `log_std_final` is reached; the log-std then stays
    /// there, so the narrow policy still trains while the learning rate is high (default: 1,
    /// the whole run).
    pub log_std_anneal_frac: f32,
    /// Log-std added per consecutive stalled proposal, read from the observation's streak
    /// (needs `task.waste_streak`; counts up to 32), capped at `streak_log_std_max`. `ln 2`
    /// (0.693) doubles the spread with every repeat. Why: a deterministic policy fails by
    /// repeating a stalled proposal, and a narrow policy cannot find a way out there; a wide one
    /// can, and PPO then moves the *mean* of such states off the loop. The mean ignores the
    /// spread, so the deterministic mode is the policy's mean as always. Measured: worse in
    /// both modes at ln 2 and 0.35 (README) (default: 0, off).
    pub streak_log_std: f32,
    /// Cap of the streak-widened log-std (default: 0, a standard deviation of 1).
    pub streak_log_std_max: f32,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            hidden: vec![64, 64],
            init_log_std: 0.0,
            log_std_final: None,
            log_std_anneal_frac: 1.0,
            streak_log_std: 0.0,
            streak_log_std_max: 0.0,
        }
    }
}

impl NetConfig {
    /// The MLP config for observations of `obs_dim` values and the polar action; with
    /// `streak_log_std`, the log-std reads the streak's saturating value `min(k, 32) / 32`, the
    /// observation's last value when the task has `waste_streak`.
    pub fn mlp(&self, obs_dim: usize) -> MlpPolicyConfig {
        let streak = self.streak_log_std != 0.0;
        MlpPolicyConfig {
            obs_dim,
            action_space: ActionSpace::Continuous { dim: 2 },
            hidden: self.hidden.clone(),
            init_log_std: self.init_log_std,
            log_std_input: streak.then(|| obs_dim.saturating_sub(1)),
            log_std_gain: 32.0 * self.streak_log_std,
            log_std_max: self.streak_log_std_max,
        }
    }

    /// The scheduled log-std for update `update` (0-based) of `num_updates`, if annealed.
    pub fn scheduled_log_std(&self, update: u64, num_updates: u64) -> Option<f32> {
        self.log_std_final.map(|end| {
            let frac = if num_updates > 1 {
                (update.min(num_updates - 1) as f64 / (num_updates - 1) as f64) as f32
            } else {
                1.0
            };
            let frac = (frac / self.log_std_anneal_frac).min(1.0);
            self.init_log_std + (end - self.init_log_std) * frac
        })
    }
}

/// Which modes validation runs; best.safetensors ranks by [`Validation::score`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ValidationMode {
    /// Seeded draws from the policy.
    Sampled,
    /// The Gaussian mean.
    Deterministic,
    /// Both, so the kept checkpoint is good in both modes (DESIGN.md reports both).
    Both,
}

impl ValidationMode {
    /// The modes, sampled first.
    pub fn modes(self) -> &'static [Mode] {
        match self {
            ValidationMode::Sampled => &[Mode::Sampled],
            ValidationMode::Deterministic => &[Mode::Deterministic],
            ValidationMode::Both => &[Mode::Sampled, Mode::Deterministic],
        }
    }
}

/// Periodic validation for `best.safetensors` (never on evaluation seeds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Validate every this many updates, and after the last one (default: 10).
    pub every_updates: u64,
    /// First validation seed; seeds must stay in 90000..100000 (default: 90000).
    pub seed: u64,
    /// Proposal budget of the paper's protocol, per mode (default: 2000).
    pub proposals: u64,
    /// How the policy acts (default: sampled).
    pub mode: ValidationMode,
    /// Episodes run in lock step for batched inference (default: 8).
    pub parallel: usize,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            every_updates: 10,
            seed: VALIDATION_SEED,
            proposals: 2000,
            mode: ValidationMode::Sampled,
            parallel: 8,
        }
    }
}

/// A `train global` run: everything that decides what is trained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GlobalTrainConfig {
    /// Environments stepped together (default: 8).
    pub num_envs: usize,
    /// The task (reward, frame, r_max, ...).
    pub task: GlobalConfig,
    /// PPO (timesteps are proposals).
    pub ppo: PpoConfig,
    /// The network.
    pub net: NetConfig,
    /// Validation for best.safetensors.
    pub eval: ValidationConfig,
    /// Checkpoints.
    pub checkpoint: CheckpointConfig,
}

impl Default for GlobalTrainConfig {
    fn default() -> Self {
        GlobalTrainConfig {
            num_envs: 8,
            task: GlobalConfig::default(),
            ppo: PpoConfig {
                num_steps: 256,
                learning_rate: 3e-4,
                ent_coef: 0.0,
                ..PpoConfig::default()
            },
            net: NetConfig::default(),
            eval: ValidationConfig::default(),
            checkpoint: CheckpointConfig::default(),
        }
    }
}

impl RunConfig for GlobalTrainConfig {
    /// Checks every section; the message names the field.
    fn validate(&self) -> Result<()> {
        if self.num_envs == 0 || self.num_envs > 1024 {
            bail!("num_envs must be in 1..=1024, got {}", self.num_envs);
        }
        self.task.validate().context("[task]")?;
        self.ppo
            .validate_for(self.num_envs, false)
            .context("[ppo]")?;
        self.net.mlp(1).validate().context("[net]")?;
        if !(self.net.log_std_anneal_frac > 0.0 && self.net.log_std_anneal_frac <= 1.0) {
            bail!(
                "[net] log_std_anneal_frac must lie in (0, 1], got {}",
                self.net.log_std_anneal_frac
            );
        }
        if self.net.streak_log_std != 0.0 && !self.task.waste_streak {
            bail!("[net] streak_log_std reads the streak: it needs [task] waste_streak = true");
        }
        let e = &self.eval;
        if e.every_updates == 0 || self.checkpoint.every_updates == 0 {
            bail!("eval.every_updates and checkpoint.every_updates must be at least 1");
        }
        if e.proposals == 0 || e.parallel == 0 {
            bail!("eval.proposals and eval.parallel must be at least 1");
        }
        check_validation_range(e.seed, e.proposals).map_err(|m| msg!("eval: {m}"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn defaults_validate_and_unknown_keys_fail() {
        GlobalTrainConfig::default().validate().unwrap();
        assert!(toml::from_str::<GlobalTrainConfig>("[ppo]\nlerning_rate = 1.0\n").is_err());
        let c: GlobalTrainConfig =
            toml::from_str("num_envs = 4\n[task]\nreward = \"dense\"\n").unwrap();
        assert_eq!(c.num_envs, 4);
        let bad = GlobalTrainConfig {
            eval: ValidationConfig {
                seed: 100_000,
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("validation seeds")
        );
    }

    #[test]
    fn the_log_std_schedule_reaches_its_end_at_the_anneal_fraction_and_stays() {
        let net = |frac: f32| NetConfig {
            init_log_std: 0.0,
            log_std_final: Some(-3.0),
            log_std_anneal_frac: frac,
            ..Default::default()
        };
        // 11 updates: update u is u/10 of the way.
        for u in 0..11u64 {
            let whole = net(1.0).scheduled_log_std(u, 11).unwrap();
            assert!(
                (whole - (-0.3 * u as f32)).abs() < 1e-6,
                "update {u}: {whole}"
            );
            let half = net(0.5).scheduled_log_std(u, 11).unwrap();
            let want = -3.0 * (u as f32 / 5.0).min(1.0);
            assert!((half - want).abs() < 1e-6, "update {u}: {half} vs {want}");
        }
        assert_eq!(NetConfig::default().scheduled_log_std(3, 11), None);
        let bad = GlobalTrainConfig {
            net: net(0.0),
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("log_std_anneal_frac")
        );
    }
}
