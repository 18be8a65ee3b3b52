//! Batched inference: one forward pass for all `N` envs, actions drawn on the host from the
//! trainer's seeded RNG (or taken deterministically), the recurrent state carried between calls.
//! The trainer collects rollouts with it; evaluation code uses it the same way.

use burn::tensor::{Device, Tensor, TensorData};
use rand::Rng;

use crate::distributions::{
    categorical_argmax, gaussian_log_prob_host, sample_categorical, sample_gaussian,
};
use crate::env::ActionSpace;
use crate::policy::{DistParams, Policy, RecurrentState};

/// How actions are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ActMode {
    /// Draw from the policy's distribution (training, sampled evaluation).
    Sample,
    /// Take the most likely action: the argmax or the Gaussian mean.
    Deterministic,
    /// Per env and step, take the most likely action with probability `mode_prob`, else a
    /// sample (one extra uniform draw per env and step). PPO rollouts use it so that the
    /// states a deterministic policy reaches, its repeated wasted proposals included, appear
    /// in training: a mode action's log-probability gradient is zero, but the clipped ratio
    /// of a mode action with a negative advantage moves the mean away from it.
    Mixed {
        /// Probability of the most likely action, in `[0, 1]`.
        mode_prob: f32,
    },
}

impl ActMode {
    /// Whether this env's action at this step is the most likely one.
    pub fn take_mode<R: Rng + ?Sized>(self, rng: &mut R) -> bool {
        match self {
            ActMode::Sample => false,
            ActMode::Deterministic => true,
            ActMode::Mixed { mode_prob } => rng.random::<f32>() < mode_prob,
        }
    }
}

/// The result of one [`Agent::act`] call, reused between calls.
#[derive(Clone, Debug, Default)]
pub struct Acted {
    /// `[N]` discrete actions (empty for continuous spaces).
    pub discrete: Vec<u32>,
    /// `[N * dim]` continuous actions (empty for discrete spaces).
    pub continuous: Vec<f32>,
    /// `[N]` log-probabilities of the chosen actions.
    pub log_probs: Vec<f32>,
    /// `[N]` critic values of the observations.
    pub values: Vec<f32>,
}

/// A policy in inference mode for `N` envs, with its recurrent state.
#[derive(Clone, Debug)]
pub struct Agent<P: Policy> {
    policy: P,
    device: Device,
    num_envs: usize,
    state: Option<RecurrentState>,
    /// [`Agent::act_host`]'s logits.
    host_logits: Vec<f32>,
}

impl<P: Policy> Agent<P> {
    /// Wraps a copy of `policy` without autodiff for `num_envs` envs, with a zero state.
    pub fn new(policy: &P, num_envs: usize) -> Self {
        let policy = policy.valid();
        let device = policy
            .devices()
            .first()
            .cloned()
            .unwrap_or_else(crate::default_device)
            .inner();
        let mut agent = Self {
            policy,
            device,
            num_envs,
            state: None,
            host_logits: Vec::new(),
        };
        agent.reset_state();
        agent
    }

    /// Replaces the network (after an update) and keeps the recurrent state.
    pub fn set_policy(&mut self, policy: &P) {
        self.policy = policy.valid();
    }

    /// The wrapped network.
    pub fn policy(&self) -> &P {
        &self.policy
    }

    /// Zeroes the recurrent state of every env.
    pub fn reset_state(&mut self) {
        self.state = self.policy.hidden_size().map(|h| RecurrentState {
            h: Tensor::zeros([self.num_envs, h], &self.device),
            c: Tensor::zeros([self.num_envs, h], &self.device),
        });
    }

    /// The recurrent state on the host, `(h, c)`, each `[N * hidden]`.
    pub fn state_host(&self) -> Option<(Vec<f32>, Vec<f32>)> {
        self.state.as_ref().map(|s| {
            let read = |t: &Tensor<2>| t.to_data().try_to_vec::<f32>().unwrap_or_default();
            (read(&s.h), read(&s.c))
        })
    }

    /// Sets the recurrent state from host copies `(h, c)`, each `[N * hidden]`.
    pub fn set_state_host(&mut self, h: Vec<f32>, c: Vec<f32>) {
        if let Some(hidden) = self.policy.hidden_size() {
            let shape = [self.num_envs, hidden];
            self.state = Some(RecurrentState {
                h: Tensor::from_data(TensorData::new(h, shape), &self.device),
                c: Tensor::from_data(TensorData::new(c, shape), &self.device),
            });
        }
    }

    fn inputs(&self, obs: &[f32], starts: &[bool]) -> (Tensor<3>, Tensor<2>) {
        let n = self.num_envs;
        let d = self.policy.obs_dim();
        assert_eq!(obs.len(), n * d, "agent: observation buffer size");
        assert_eq!(starts.len(), n, "agent: starts size");
        let obs = Tensor::from_data(TensorData::new(obs.to_vec(), [n, 1, d]), &self.device);
        let starts: Vec<f32> = starts.iter().map(|&s| if s { 1.0 } else { 0.0 }).collect();
        let starts = Tensor::from_data(TensorData::new(starts, [n, 1]), &self.device);
        (obs, starts)
    }

    /// The critic's values `[N]` of `obs`, without advancing the recurrent state.
    pub fn values(&self, obs: &[f32], starts: &[bool]) -> Vec<f32> {
        let (obs, starts) = self.inputs(obs, starts);
        let out = self.policy.forward(obs, starts, self.state.clone());
        out.value
            .into_data()
            .try_to_vec::<f32>()
            .unwrap_or_default()
    }

    /// Chooses one action per env for `obs` `[N * obs_dim]`; `starts` `[N]` flags envs whose
    /// observation begins an episode (their recurrent state is zeroed first) and `masks`
    /// `[N * n]` the allowed discrete actions. Advances the recurrent state.
    pub fn act<R: Rng + ?Sized>(
        &mut self,
        obs: &[f32],
        starts: &[bool],
        masks: Option<&[bool]>,
        mode: ActMode,
        rng: &mut R,
        out: &mut Acted,
    ) {
        let n = self.num_envs;
        let (obs_t, starts_t) = self.inputs(obs, starts);
        let result = self.policy.forward(obs_t, starts_t, self.state.take());
        self.state = result.state;
        out.values = result
            .value
            .into_data()
            .try_to_vec::<f32>()
            .unwrap_or_default();
        out.log_probs.clear();
        match (result.dist, self.policy.action_space()) {
            (DistParams::Categorical { logits }, ActionSpace::Discrete { n: a }) => {
                let logits = logits.into_data().try_to_vec::<f32>().unwrap_or_default();
                sample_discrete(&logits, a, n, masks, mode, rng, out);
            }
            (DistParams::Gaussian { mean, log_std }, ActionSpace::Continuous { dim }) => {
                let mean = mean.into_data().try_to_vec::<f32>().unwrap_or_default();
                // One row for all envs, or one per env.
                let per_env = log_std.dims()[0] > 1;
                let log_std = log_std.into_data().try_to_vec::<f32>().unwrap_or_default();
                out.discrete.clear();
                out.continuous.resize(n * dim, 0.0);
                for i in 0..n {
                    let m = &mean[i * dim..(i + 1) * dim];
                    let row = if per_env { i } else { 0 };
                    let log_std = &log_std[row * dim..(row + 1) * dim];
                    let slot = &mut out.continuous[i * dim..(i + 1) * dim];
                    let lp = if mode.take_mode(rng) {
                        slot.copy_from_slice(m);
                        gaussian_log_prob_host(m, log_std, slot)
                    } else {
                        sample_gaussian(m, log_std, rng, slot)
                    };
                    out.log_probs.push(lp);
                }
            }
            _ => panic!("policy head does not match its action space"),
        }
    }
}

impl<P: Policy> Agent<P> {
    /// [`Agent::act`] with the logits and values computed by `host` instead of the network
    /// (a feed-forward, discrete policy: see [`HostForward`]). The sampling, and so its use
    /// of `rng`, is `act`'s.
    pub fn act_host<R: Rng + ?Sized>(
        &mut self,
        host: &mut dyn HostForward<P>,
        obs: &[f32],
        masks: Option<&[bool]>,
        mode: ActMode,
        rng: &mut R,
        out: &mut Acted,
    ) {
        let n = self.num_envs;
        let ActionSpace::Discrete { n: a } = self.policy.action_space() else {
            panic!("a host forward needs a discrete action space");
        };
        host.forward(obs, n, &mut self.host_logits, &mut out.values);
        sample_discrete(&self.host_logits, a, n, masks, mode, rng, out);
    }
}

/// An acting forward pass outside burn for a feed-forward policy with a discrete action
/// space: a hand-written kernel of the same network (`fnav-agents` has the frontier
/// policy's). At rollout batch sizes burn's per-call bookkeeping (tensor creation, layout
/// copies, allocation) costs more than the arithmetic; a kernel skips it. It computes the
/// network's function up to float rounding, so the log-probabilities a rollout records differ
/// from the update's recomputation in the last bits (the PPO ratio starts at 1 +- 1e-6, not
/// exactly 1). Deterministic for given weights and inputs, whatever the thread count.
pub trait HostForward<P>: Send {
    /// Takes the network's current weights; called before every rollout.
    fn load(&mut self, policy: &P) -> crate::Result<()>;

    /// Logits `[n * actions]` and values `[n]` (both cleared and refilled) of the flat
    /// observations `obs` `[n * obs_dim]`.
    fn forward(&mut self, obs: &[f32], n: usize, logits: &mut Vec<f32>, values: &mut Vec<f32>);
}

/// Draws (or takes the mode of) one action per env from `logits` `[n * a]` under `masks`,
/// pushing actions and log-probabilities into `out` (cleared first).
fn sample_discrete<R: Rng + ?Sized>(
    logits: &[f32],
    a: usize,
    n: usize,
    masks: Option<&[bool]>,
    mode: ActMode,
    rng: &mut R,
    out: &mut Acted,
) {
    out.discrete.clear();
    out.continuous.clear();
    out.log_probs.clear();
    for i in 0..n {
        let row = &logits[i * a..(i + 1) * a];
        let mask = masks.map(|m| &m[i * a..(i + 1) * a]);
        let (action, lp) = if mode.take_mode(rng) {
            categorical_argmax(row, mask)
        } else {
            sample_categorical(row, mask, rng)
        };
        out.discrete.push(action);
        out.log_probs.push(lp);
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::nets::mlp::MlpPolicyConfig;

    fn act_all(agent: &mut Agent<crate::nets::mlp::MlpPolicy>, mode: ActMode, seed: u64) -> Acted {
        let n = 400;
        let obs: Vec<f32> = (0..n * 3)
            .map(|i| ((i * 7919) % 13) as f32 / 13.0)
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Acted::default();
        agent.act(&obs, &vec![true; n], None, mode, &mut rng, &mut out);
        out
    }

    #[test]
    fn mixed_mode_takes_the_mean_at_its_rate_and_is_seeded() {
        let dev = crate::default_device();
        let cfg = MlpPolicyConfig {
            obs_dim: 3,
            ..Default::default()
        };
        let policy = cfg.init(&dev, 3).unwrap();
        let mut agent = Agent::new(&policy, 400);
        let mean = act_all(&mut agent, ActMode::Deterministic, 0);
        let all = act_all(&mut agent, ActMode::Mixed { mode_prob: 1.0 }, 0);
        assert_eq!(all.continuous, mean.continuous);
        assert_eq!(all.log_probs, mean.log_probs);
        let none = act_all(&mut agent, ActMode::Mixed { mode_prob: 0.0 }, 0);
        let half = act_all(&mut agent, ActMode::Mixed { mode_prob: 0.5 }, 0);
        let is_mean = |a: &Acted, i: usize| {
            a.continuous[2 * i..2 * i + 2] == mean.continuous[2 * i..2 * i + 2]
        };
        assert_eq!((0..400).filter(|&i| is_mean(&none, i)).count(), 0);
        // Binomial(400, 0.5): 4.5 standard deviations either side.
        let k = (0..400).filter(|&i| is_mean(&half, i)).count();
        assert!(
            (155..=245).contains(&k),
            "{k} of 400 mean actions at mode_prob 0.5"
        );
        // A mean action carries the mean's log-probability, a sample its own.
        for i in 0..400 {
            if is_mean(&half, i) {
                assert_eq!(half.log_probs[i], mean.log_probs[i]);
            } else {
                assert!(half.log_probs[i] < mean.log_probs[i]);
            }
        }
        let again = act_all(&mut agent, ActMode::Mixed { mode_prob: 0.5 }, 0);
        assert_eq!(again.continuous, half.continuous);
        let other = act_all(&mut agent, ActMode::Mixed { mode_prob: 0.5 }, 1);
        assert_ne!(other.continuous, half.continuous);
    }
}
