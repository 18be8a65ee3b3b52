//! The paper's polar global policy as a [`Proposer`] of the hierarchical explorer, without
//! burn: an MLP (tanh hidden layers) reads the global task's observation and gives the mean of
//! a Gaussian over `(u, v)`, mapped to a cell in polar coordinates around the agent.
//!
//! The observation is the global task's ([`fnav_tasks::global_task::GlobalObs`]: the cell
//! planes in the policy's frame and encoding, the last [`HISTORY`] proposals with used flags
//! and, for checkpoints trained with `waste_streak`, the wasted-proposal streak), written by
//! the task's own [`write_global_obs`] from the explorer's map and proposal history, so a
//! checkpoint with any [`GlobalConfig`] option reads what it read in training. The explorer's
//! history holds only the last [`HISTORY`] proposals, so the proposer counts the streak itself
//! (see [`PolarProposer::observe`]); a test in `fnav-agents` proves the observation equals
//! [`GlobalTask::write_obs`] in the same state. The action's cell is [`polar_cell`].
//!
//! Actions are *sampled* from the policy's Gaussian with a ChaCha stream seeded per episode
//! from `mix_seed(seed, env seed)`, as `fnav-learning`'s `Agent::act` samples
//! (`ActMode::Sample`: one Box-Muller draw per action value): DESIGN.md notes that a
//! deterministic polar policy whose proposal is wasted sees nearly the same observation again
//! and repeats itself to the cap. Deterministic mode (the mean) is available for comparison.
//!
//! [`HISTORY`]: fnav_tasks::global_task::HISTORY
//! [`GlobalTask::write_obs`]: fnav_tasks::global_task::GlobalTask::write_obs

use std::path::Path;

use fnav_tasks::global_task::{GlobalConfig, global_obs_layout, polar_cell, write_global_obs};
use fnav_world::Pos;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::dense::{Dense, Scratch, dispatch, sigmoid};
use crate::params::Params;
use crate::proposer::{ProposalContext, Proposer};
use crate::{CHECKPOINT_FORMAT, Error, Result};

/// The acting half of `fnav-learning`'s `MlpPolicy` with a Gaussian head: the actor tower
/// (`fast_tanh`, i.e. `2 sigmoid(2x) - 1`, after every hidden layer) and the log-std, state
/// independent or with the configured state-dependent term.
#[derive(Clone, Debug)]
pub struct MlpInference {
    hidden: Vec<Dense>,
    out: Dense,
    log_std: Vec<f32>,
    log_std_input: Option<(usize, f32, f32)>,
    obs_dim: usize,
    a: Vec<f32>,
    b: Vec<f32>,
    scratch: Scratch,
}

impl MlpInference {
    /// The kernel of an MLP policy's weights (`actor.{i}`, `actor_out`, `log_std`: the
    /// network's module paths), reading `obs_dim` values, with the state-dependent log-std
    /// `(index, gain, cap)` if the policy has one. Shapes are checked against each other.
    pub fn from_params(
        params: &Params,
        obs_dim: usize,
        log_std_input: Option<(usize, f32, f32)>,
    ) -> Result<MlpInference> {
        let mut hidden = Vec::new();
        let mut d = obs_dim;
        while params
            .map
            .contains_key(&format!("actor.{}.weight", hidden.len()))
        {
            let layer = params.dense(&format!("actor.{}", hidden.len()), Some(d))?;
            d = layer.d_out;
            hidden.push(layer);
        }
        let out = params.dense("actor_out", Some(d))?;
        let log_std = params
            .map
            .get("log_std")
            .ok_or_else(|| params.error("no `log_std`: not a Gaussian (polar) policy"))?;
        if log_std.shape != [out.d_out] {
            return Err(params.error(format!(
                "`log_std` has shape {:?}, the head {} outputs",
                log_std.shape, out.d_out
            )));
        }
        if let Some((i, _, _)) = log_std_input
            && i >= obs_dim
        {
            return Err(params.error(format!("log_std_input {i} is outside the observation")));
        }
        Ok(MlpInference {
            hidden,
            log_std: log_std.values.clone(),
            out,
            log_std_input,
            obs_dim,
            a: Vec::new(),
            b: Vec::new(),
            scratch: Scratch::default(),
        })
    }

    /// Values of the observation it reads.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The Gaussian's mean and log-std for `obs`.
    pub fn forward(&mut self, obs: &[f32], mean: &mut Vec<f32>, log_std: &mut Vec<f32>) {
        struct Run<'a> {
            k: &'a mut MlpInference,
            obs: &'a [f32],
            mean: &'a mut Vec<f32>,
            log_std: &'a mut Vec<f32>,
        }
        impl pulp::WithSimd for Run<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) {
                self.k.forward_inline(self.obs, self.mean, self.log_std);
            }
        }
        dispatch(Run {
            k: self,
            obs,
            mean,
            log_std,
        });
    }

    #[inline(always)]
    fn forward_inline(&mut self, obs: &[f32], mean: &mut Vec<f32>, log_std: &mut Vec<f32>) {
        assert_eq!(obs.len(), self.obs_dim, "observation length");
        self.a.clear();
        self.a.extend_from_slice(obs);
        for layer in &self.hidden {
            self.b.resize(layer.d_out, 0.0);
            layer.forward(&self.a, &mut self.b, &mut self.scratch);
            for v in &mut self.b {
                *v = sigmoid(*v * 2.0) * 2.0 - 1.0;
            }
            std::mem::swap(&mut self.a, &mut self.b);
        }
        mean.resize(self.out.d_out, 0.0);
        self.out.forward(&self.a, mean, &mut self.scratch);
        log_std.clear();
        log_std.extend_from_slice(&self.log_std);
        if let Some((i, gain, cap)) = self.log_std_input {
            for l in log_std.iter_mut() {
                *l = (*l + obs[i] * gain).min(cap);
            }
        }
    }
}

/// One standard-normal draw (Box-Muller), as `fnav-learning`'s `standard_normal`.
fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// What the proposer reads of a `train global` file's `policy_config`.
#[derive(serde::Deserialize)]
struct PolicyShape {
    obs_dim: usize,
    action_space: serde_json::Value,
    #[serde(default)]
    log_std_input: Option<usize>,
    #[serde(default)]
    log_std_gain: f32,
    #[serde(default)]
    log_std_max: f32,
}

/// The polar policy as a proposer (see the module docs).
#[derive(Clone, Debug)]
pub struct PolarProposer {
    net: MlpInference,
    cfg: GlobalConfig,
    sampling: bool,
    seed: u64,
    rng: ChaCha8Rng,
    obs: Vec<f32>,
    mean: Vec<f32>,
    log_std: Vec<f32>,
    /// Consecutive wasted proposals ending with the latest one (the global task's streak;
    /// with `streak_no_gain`, proposals after which no canvas cell was newly seen).
    streak: u32,
    /// The map's seen-cell count at the previous proposal (for `streak_no_gain`).
    last_seen: u32,
}

impl PolarProposer {
    /// A proposer of the kernel `net` of a policy trained on task settings `cfg`: sampled
    /// (`sampling`) or the mean; `seed` is mixed with each env seed into the episode's stream.
    pub fn new(net: MlpInference, cfg: GlobalConfig, sampling: bool, seed: u64) -> PolarProposer {
        PolarProposer {
            obs: vec![0.0; net.obs_dim()],
            net,
            cfg,
            sampling,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            mean: Vec::new(),
            log_std: Vec::new(),
            streak: 0,
            last_seen: 0,
        }
    }

    /// Loads a `train global` file (e.g. `assets/global_sparse.safetensors`) without burn:
    /// the network from the metadata `policy_config`, the task settings from `task_config`,
    /// the weights under `policy.`; sampled with stream seed 0 (the CLI's). Errors name the
    /// file.
    pub fn load(path: &Path) -> Result<PolarProposer> {
        let (params, meta) = Params::read(path, "policy.")?;
        Self::from_file_params(&params, &meta)
    }

    /// [`PolarProposer::load`] of a file's bytes; `source` names it in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<PolarProposer> {
        let (params, meta) = Params::from_bytes(bytes, source, "policy.")?;
        Self::from_file_params(&params, &meta)
    }

    fn from_file_params(
        params: &Params,
        meta: &std::collections::HashMap<String, String>,
    ) -> Result<PolarProposer> {
        if meta.get("format").map(String::as_str) != Some(CHECKPOINT_FORMAT) {
            return Err(params.error("not a `train global` checkpoint (format tag)"));
        }
        if let Some(kind) = meta.get("extra.task").filter(|k| *k != "global") {
            return Err(params.error(format!(
                "this is a `train {kind}` policy, not a `train global` one"
            )));
        }
        if meta.contains_key("extra.data_config") {
            return Err(params.error("this is a `train local` policy, not a `train global` one"));
        }
        let json = |key: &str| {
            meta.get(&format!("extra.{key}"))
                .ok_or_else(|| params.error(format!("no {key} in the metadata (train global)")))
        };
        let shape: PolicyShape = serde_json::from_str(json("policy_config")?)
            .map_err(|e| params.error(format!("policy_config: {e}")))?;
        if shape.action_space != serde_json::json!({"Continuous": {"dim": 2}}) {
            return Err(Error::Mismatch(format!(
                "a polar policy outputs (u, v); this network has {}",
                shape.action_space
            )));
        }
        let cfg: GlobalConfig = serde_json::from_str(json("task_config")?)
            .map_err(|e| params.error(format!("task_config: {e}")))?;
        let log_std_input = shape
            .log_std_input
            .map(|i| (i, shape.log_std_gain, shape.log_std_max));
        let net = MlpInference::from_params(params, shape.obs_dim, log_std_input)?;
        Ok(PolarProposer::new(net, cfg, true, 0))
    }

    /// The task settings the policy was trained with.
    pub fn config(&self) -> &GlobalConfig {
        &self.cfg
    }

    /// Updates the wasted-proposal streak from `ctx` and writes the policy's observation of it
    /// (what [`Proposer::propose`] feeds the network). Call once per proposal, in order: the
    /// streak is the global task's (reset by the first proposal of an episode and by a used one,
    /// one more for each wasted one), read from the previous proposal's flag `ctx.history[0]`,
    /// because the history itself stops at [`HISTORY`](fnav_tasks::global_task::HISTORY)
    /// proposals while a streak does not.
    pub fn observe(&mut self, ctx: &ProposalContext<'_>) -> &[f32] {
        let seen = ctx.map.seen_count();
        let stalled = match ctx.history.first() {
            Some(&(_, used)) if ctx.proposals > 0 => {
                if self.cfg.streak_no_gain {
                    seen == self.last_seen
                } else {
                    !used
                }
            }
            _ => false,
        };
        self.streak = if stalled { self.streak + 1 } else { 0 };
        self.last_seen = seen;
        write_global_obs(&self.cfg, ctx.map, ctx.history, self.streak, &mut self.obs);
        &self.obs
    }

    /// The action `(u, v)` for the last observation: a draw from the Gaussian, or its mean.
    fn action(&mut self) -> (f32, f32) {
        self.net
            .forward(&self.obs, &mut self.mean, &mut self.log_std);
        let mut a = [self.mean[0], self.mean[1]];
        if self.sampling {
            for (o, (m, ls)) in a.iter_mut().zip(self.mean.iter().zip(&self.log_std)) {
                *o = m + ls.exp() * standard_normal(&mut self.rng);
            }
        }
        (a[0], a[1])
    }
}

impl Proposer for PolarProposer {
    fn name(&self) -> &'static str {
        "polar"
    }

    fn uses_frontiers(&self) -> bool {
        false
    }

    fn check_side(&self, side: usize) -> Result<()> {
        let want = self.net.obs_dim();
        let got = global_obs_layout(&self.cfg, side).len();
        if want != got {
            return Err(Error::Mismatch(format!(
                "the polar policy reads {want} values but its {:?}-frame observation of a canvas \
                 of side {side} has {got}",
                self.cfg.frame
            )));
        }
        Ok(())
    }

    fn reset(&mut self, env_seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(fnav_mapping::explorer::mix_seed(self.seed, env_seed));
        self.streak = 0;
        self.last_seen = 0;
    }

    fn propose(&mut self, ctx: &ProposalContext<'_>) -> Option<Pos> {
        self.observe(ctx);
        let (u, v) = self.action();
        let (u, v) = self.cfg.polar.fold(u as f64, v as f64);
        Some(polar_cell(ctx.map.agent(), self.cfg.r_max, u, v))
    }
}
