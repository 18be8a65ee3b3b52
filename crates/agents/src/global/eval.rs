//! Evaluating a polar policy under the paper's protocol ([`protocol`](super::protocol)):
//! validation during training (never on evaluation seeds) and `eval global`'s proposers
//! (a checkpoint, `random`, `untrained`, `nearest-frontier`).

use std::path::Path;

use fnav_learning::agent::{Acted, Agent};
use fnav_learning::burn::tensor::Device;
use fnav_learning::nets::MlpPolicy;
use fnav_learning::policy::Policy;
use fnav_learning::ppo::{derive_seed, streams};
use fnav_tasks::global_task::{GlobalConfig, GlobalTask};
use fnav_tasks::seeds::Seeds;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use super::config::{GlobalTrainConfig, Mode};
use super::protocol::{Budget, Choice, ProtocolSummary, evaluate};
use crate::{Result, bail};

/// One validation: the protocol's summary per mode run.
#[derive(Clone, Debug)]
pub struct Validation {
    /// `(mode, summary)` for each mode of [`ValidationMode`].
    pub results: Vec<(Mode, ProtocolSummary)>,
}

impl Validation {
    /// The ranking key, larger is better: the fewest episodes covered by any mode (a policy
    /// must be good in every mode validated), then the total covered, then the summed mean
    /// rewards.
    pub fn score(&self) -> (usize, usize, f64) {
        let covered = self.results.iter().map(|(_, s)| s.episodes_covered);
        (
            covered.clone().min().unwrap_or(0),
            covered.sum(),
            self.results.iter().map(|(_, s)| s.mean_reward).sum(),
        )
    }

    /// The JSON kept in checkpoints (`best_validation`) and logged.
    pub fn to_json(&self, update: u64) -> Value {
        let (min, total, reward) = self.score();
        let mut v = json!({ "update": update, "score": [min, total, reward] });
        for (mode, s) in &self.results {
            v[mode.name()] = json!({
                "episodes_covered": s.episodes_covered,
                "mean_reward": s.mean_reward,
                "proposals": s.proposals,
                "proposals_per_episode_mean": s.proposals_per_episode_mean,
            });
        }
        v
    }
}

/// The score of a `best_validation` JSON: `score` when present, else the single-mode fields
/// that runs before multi-mode validation wrote.
pub fn score_of(v: &Value) -> (usize, usize, f64) {
    if let Some(a) = v["score"].as_array() {
        let n = |i: usize| a.get(i).and_then(Value::as_u64).unwrap_or(0) as usize;
        return (n(0), n(1), a.get(2).and_then(Value::as_f64).unwrap_or(0.0));
    }
    let c = v["episodes_covered"].as_u64().unwrap_or(0) as usize;
    (c, c, v["mean_reward"].as_f64().unwrap_or(0.0))
}

/// Runs the protocol on `policy` with the agent (used for validation and by `eval global`).
pub fn evaluate_policy(
    policy: &MlpPolicy,
    task: &GlobalConfig,
    seeds: impl Into<Seeds>,
    budget: Budget,
    parallel: usize,
    mode: Mode,
    rng_seed: u64,
) -> Result<ProtocolSummary> {
    let mut agent = Agent::new(policy, parallel);
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let mut acted = Acted::default();
    let summary = evaluate(task, seeds, budget, parallel, |obs, starts, out| {
        agent.act(obs, starts, None, mode.act_mode(), &mut rng, &mut acted);
        for (k, c) in out.iter_mut().enumerate() {
            *c = Choice::Polar(acted.continuous[2 * k], acted.continuous[2 * k + 1]);
        }
    })?;
    Ok(summary)
}

/// Validates `policy` in every mode of `cfg.eval` (seeds from `cfg.eval.seed`, never
/// evaluation seeds).
pub fn validate_policy(policy: &MlpPolicy, cfg: &GlobalTrainConfig) -> Result<Validation> {
    let mut results = Vec::new();
    for &mode in cfg.eval.mode.modes() {
        let s = evaluate_policy(
            policy,
            &cfg.task,
            cfg.eval.seed,
            Budget::Proposals(cfg.eval.proposals),
            cfg.eval.parallel,
            mode,
            derive_seed(cfg.ppo.seed, 11),
        )?;
        results.push((mode, s));
    }
    Ok(Validation { results })
}

/// Loads a `train global` checkpoint: the network and the task config it was trained on.
pub fn load_global_policy(path: &Path, device: &Device) -> Result<(MlpPolicy, GlobalConfig)> {
    let (policy, task) = super::proposer::load_polar_policy(path, device)?;
    let obs_dim = GlobalTask::new(task.clone())?.obs_layout().len();
    if policy.obs_dim() != obs_dim {
        bail!(
            "{}: the network reads {} values but its task writes {obs_dim}",
            path.display(),
            policy.obs_dim()
        );
    }
    Ok((policy, task))
}

/// What `eval global` evaluates: a network (a checkpoint or an untrained draw), uniform random
/// polar proposals, or the nearest frontier's target.
pub enum GlobalProposer {
    /// A polar network, acting in the mode given to [`GlobalProposer::run`].
    Net(Box<MlpPolicy>),
    /// Uniform `(u, v)` in `[-1, 1]^2`, seeded.
    Random,
    /// The target of the nearest frontier cluster.
    NearestFrontier,
}

impl GlobalProposer {
    /// The proposer named `spec` (`random`, `nearest-frontier`, `untrained`, or a `train
    /// global` checkpoint path), the task it runs on (a checkpoint's own, else `base`'s) and
    /// the mode it is reported in. `seed` seeds an untrained network.
    pub fn load(
        spec: &str,
        base: &GlobalTrainConfig,
        mode: Mode,
        seed: u64,
        device: &Device,
    ) -> Result<(GlobalProposer, GlobalConfig, &'static str)> {
        Ok(match spec {
            "random" => (GlobalProposer::Random, base.task.clone(), "sampled"),
            "nearest-frontier" => (
                GlobalProposer::NearestFrontier,
                base.task.clone(),
                "deterministic",
            ),
            "untrained" => {
                let obs_dim = GlobalTask::new(base.task.clone())?.obs_layout().len();
                let net = base
                    .net
                    .mlp(obs_dim)
                    .init(device, derive_seed(seed, streams::NETWORK))?;
                (
                    GlobalProposer::Net(Box::new(net)),
                    base.task.clone(),
                    mode.name(),
                )
            }
            path => {
                let (net, task) = load_global_policy(Path::new(path), device)?;
                (GlobalProposer::Net(Box::new(net)), task, mode.name())
            }
        })
    }

    /// Runs the protocol from layout `seed` (see [`evaluate`]); random draws come from
    /// `derive_seed(seed, 21)`.
    pub fn run(
        &self,
        task: &GlobalConfig,
        seeds: impl Into<Seeds>,
        budget: Budget,
        parallel: usize,
        mode: Mode,
    ) -> Result<ProtocolSummary> {
        let seeds: Seeds = seeds.into();
        let rng_seed = derive_seed(seeds.start, 21);
        match self {
            GlobalProposer::Net(net) => {
                evaluate_policy(net, task, seeds, budget, parallel, mode, rng_seed)
            }
            GlobalProposer::Random => {
                let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
                evaluate(task, seeds, budget, parallel, |_, _, out| {
                    for c in out.iter_mut() {
                        *c = Choice::Polar(
                            rng.random_range(-1.0..=1.0),
                            rng.random_range(-1.0..=1.0),
                        );
                    }
                })
            }
            GlobalProposer::NearestFrontier => {
                evaluate(task, seeds, budget, parallel, |_, _, out| {
                    out.fill(Choice::NearestFrontier)
                })
            }
        }
    }
}

/// The JSON `eval global` prints for one protocol run; the means over covered episodes are
/// `null` when no episode was covered (a mean over nothing is not 0).
pub fn report(policy: &str, mode: &str, proposals: u64, s: &ProtocolSummary) -> Value {
    let mean = |x: f64| {
        if s.episodes_covered > 0 {
            json!(x)
        } else {
            Value::Null
        }
    };
    json!({
        "policy": policy,
        "mode": mode,
        "proposals": proposals,
        "episodes_covered": s.episodes_covered,
        "mean_reward": mean(s.mean_reward),
        "proposals_per_episode_mean": mean(s.proposals_per_episode_mean),
        "used_per_episode_mean": mean(s.used_per_episode_mean),
        "steps_per_episode_mean": mean(s.steps_per_episode_mean),
    })
}
