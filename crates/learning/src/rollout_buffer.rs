//! Rollout storage for one PPO update, time-major (`t * N + i`), and the gathering of
//! minibatches: random frames for feed-forward policies, random fixed-length sequences (with
//! the recurrent state stored at each sequence's start) for recurrent ones.

use burn::tensor::{Bool, Device, Int, Tensor, TensorData};

use crate::env::{Actions, EnvSpec};
use crate::policy::{ObsColumns, RecurrentState};

/// Everything a rollout of `num_steps` steps over `N` envs records.
#[derive(Clone, Debug)]
pub struct RolloutBuffer {
    /// Steps per env.
    pub num_steps: usize,
    /// Env count `N`.
    pub num_envs: usize,
    /// Observation length.
    pub obs_dim: usize,
    /// Logit count (discrete) or action dimension (continuous).
    pub head: usize,
    /// Whether actions are discrete.
    pub discrete: bool,
    /// Frames per training sequence: 1 for feed-forward, the BPTT length for recurrent.
    pub seq_len: usize,
    /// LSTM width of a recurrent policy.
    pub hidden: Option<usize>,
    /// `[T * N * obs_dim]` observations.
    pub obs: Vec<f32>,
    /// `[T * N]` the observation begins an episode.
    pub starts: Vec<bool>,
    /// `[T * N]` discrete actions.
    pub actions_discrete: Vec<u32>,
    /// `[T * N * dim]` continuous actions.
    pub actions_continuous: Vec<f32>,
    /// `[T * N * n]` action masks (empty without masks).
    pub masks: Vec<bool>,
    /// `[T * N]` log-probabilities under the rollout policy.
    pub log_probs: Vec<f32>,
    /// `[T * N]` critic values.
    pub values: Vec<f32>,
    /// `[T * N]` rewards.
    pub rewards: Vec<f32>,
    /// `[T * N]` the episode ended with the step (terminated or truncated).
    pub dones: Vec<bool>,
    /// `[T / seq_len * N * hidden]` LSTM `h` at the start of each sequence.
    pub init_h: Vec<f32>,
    /// `[T / seq_len * N * hidden]` LSTM `c` at the start of each sequence.
    pub init_c: Vec<f32>,
    /// `[T * N]` GAE advantages.
    pub advantages: Vec<f32>,
    /// `[T * N]` returns (advantages + values).
    pub returns: Vec<f32>,
}

/// Action tensors of a minibatch.
#[derive(Clone, Debug)]
pub enum MinibatchActions {
    /// `[frames]` indices.
    Discrete(Tensor<1, Int>),
    /// `[frames, dim]` vectors.
    Continuous(Tensor<2>),
}

/// One minibatch as tensors, frames ordered `sequence * seq_len + t`.
#[derive(Clone, Debug)]
pub struct Minibatch {
    /// `[S, L, obs_dim]` observations, or `[S, L, columns.len()]` with `columns`.
    pub obs: Tensor<3>,
    /// The observation columns `obs` holds when it was compacted (`None`: all).
    pub columns: Option<ObsColumns>,
    /// `[S, L]` episode-start flags.
    pub starts: Tensor<2>,
    /// Recurrent state at each sequence's start.
    pub state: Option<RecurrentState>,
    /// The actions taken.
    pub actions: MinibatchActions,
    /// `[frames, n]` allowed actions.
    pub masks: Option<Tensor<2, Bool>>,
    /// `[frames]` rollout log-probabilities.
    pub old_log_probs: Tensor<1>,
    /// `[frames]` advantages (normalised if asked).
    pub advantages: Tensor<1>,
    /// `[frames]` returns.
    pub returns: Tensor<1>,
    /// `[frames]` rollout values.
    pub old_values: Tensor<1>,
}

impl RolloutBuffer {
    /// Empty storage for `num_steps` steps of the envs in `spec`.
    pub fn new(spec: &EnvSpec, num_steps: usize, seq_len: usize, hidden: Option<usize>) -> Self {
        let n = spec.num_envs;
        let frames = num_steps * n;
        let head = spec.action_space.head_size();
        let discrete = matches!(spec.action_space, crate::env::ActionSpace::Discrete { .. });
        let chunks = num_steps / seq_len.max(1);
        let h = hidden.unwrap_or(0);
        Self {
            num_steps,
            num_envs: n,
            obs_dim: spec.obs_dim,
            head,
            discrete,
            seq_len,
            hidden,
            obs: vec![0.0; frames * spec.obs_dim],
            starts: vec![false; frames],
            actions_discrete: if discrete {
                vec![0; frames]
            } else {
                Vec::new()
            },
            actions_continuous: if discrete {
                Vec::new()
            } else {
                vec![0.0; frames * head]
            },
            masks: if spec.action_masks {
                vec![true; frames * head]
            } else {
                Vec::new()
            },
            log_probs: vec![0.0; frames],
            values: vec![0.0; frames],
            rewards: vec![0.0; frames],
            dones: vec![false; frames],
            init_h: vec![0.0; chunks * n * h],
            init_c: vec![0.0; chunks * n * h],
            advantages: vec![0.0; frames],
            returns: vec![0.0; frames],
        }
    }

    /// Records what the agent saw and chose at step `t` (before the env steps).
    pub fn record_inputs(
        &mut self,
        t: usize,
        obs: &[f32],
        starts: &[bool],
        masks: &[bool],
        actions: Actions<'_>,
        log_probs: &[f32],
        values: &[f32],
    ) {
        let (n, d, a) = (self.num_envs, self.obs_dim, self.head);
        self.obs[t * n * d..(t + 1) * n * d].copy_from_slice(obs);
        self.starts[t * n..(t + 1) * n].copy_from_slice(starts);
        if !self.masks.is_empty() {
            self.masks[t * n * a..(t + 1) * n * a].copy_from_slice(masks);
        }
        match actions {
            Actions::Discrete(x) => self.actions_discrete[t * n..(t + 1) * n].copy_from_slice(x),
            Actions::Continuous(x) => {
                self.actions_continuous[t * n * a..(t + 1) * n * a].copy_from_slice(x)
            }
        }
        self.log_probs[t * n..(t + 1) * n].copy_from_slice(log_probs);
        self.values[t * n..(t + 1) * n].copy_from_slice(values);
    }

    /// Records the recurrent state `(h, c)` `[N * hidden]` before step `t` (a sequence start).
    pub fn record_state(&mut self, t: usize, h: &[f32], c: &[f32]) {
        let chunk = t / self.seq_len;
        let len = self.num_envs * self.hidden.unwrap_or(0);
        self.init_h[chunk * len..(chunk + 1) * len].copy_from_slice(h);
        self.init_c[chunk * len..(chunk + 1) * len].copy_from_slice(c);
    }

    /// Number of training units: frames (feed-forward) or sequences (recurrent).
    pub fn units(&self) -> usize {
        self.num_steps / self.seq_len * self.num_envs
    }

    /// The frame (`t * N + env`) of step `t` of unit `u` (`chunk * N + env`).
    fn frame(&self, u: usize, t: usize) -> usize {
        let n = self.num_envs;
        (u / n * self.seq_len + t) * n + u % n
    }

    /// Mean and standard deviation (unbiased) of the advantages of `units`' frames, `None`
    /// for fewer than two frames: the normalisation of a minibatch, shared by its shards.
    pub fn advantage_stats(&self, units: &[usize]) -> Option<(f32, f32)> {
        let adv: Vec<f32> = units
            .iter()
            .flat_map(|&u| (0..self.seq_len).map(move |t| self.advantages[self.frame(u, t)]))
            .collect();
        if adv.len() < 2 {
            return None;
        }
        let mean = adv.iter().sum::<f32>() / adv.len() as f32;
        let var = adv.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / (adv.len() - 1) as f32;
        Some((mean, var.sqrt()))
    }

    /// Gathers the units `units` (each `chunk * N + env`) into tensors on `device`.
    /// Advantages become `(x - mean) / (std + 1e-8)` with `norm = Some((mean, std))`
    /// ([`RolloutBuffer::advantage_stats`]). With `compact`, the observations keep only the
    /// columns that are non-zero in some frame of `units` when at most three quarters are
    /// ([`Minibatch::columns`] names them).
    pub fn gather(
        &self,
        units: &[usize],
        norm: Option<(f32, f32)>,
        compact: bool,
        device: &Device,
    ) -> Minibatch {
        let (n, d, a, l) = (self.num_envs, self.obs_dim, self.head, self.seq_len);
        let s = units.len();
        let frames = s * l;
        let frame_rows = || {
            units.iter().flat_map(move |&u| {
                (0..l).map(move |t| {
                    let k = self.frame(u, t);
                    &self.obs[k * d..(k + 1) * d]
                })
            })
        };
        let columns = compact
            .then(|| ObsColumns::active(frame_rows(), d, device))
            .flatten();
        let width = columns.as_ref().map_or(d, |c| c.index.len());
        let mut obs = Vec::with_capacity(frames * width);
        let mut starts = Vec::with_capacity(frames);
        let mut idx = Vec::with_capacity(frames);
        for &u in units {
            for t in 0..l {
                let k = self.frame(u, t);
                idx.push(k);
                let row = &self.obs[k * d..(k + 1) * d];
                match &columns {
                    Some(c) => c.extend_from(row, &mut obs),
                    None => obs.extend_from_slice(row),
                }
                // The stored state is the one before the sequence's first step, as the agent
                // held it, so every frame (the first included) resets where an episode begins.
                starts.push(if self.starts[k] { 1.0f32 } else { 0.0 });
            }
        }
        let pick = |xs: &[f32]| idx.iter().map(|&k| xs[k]).collect::<Vec<f32>>();
        let mut adv = pick(&self.advantages);
        if let Some((mean, std)) = norm {
            for x in &mut adv {
                *x = (*x - mean) / (std + 1e-8);
            }
        }
        let t1 = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [frames]), device);
        let actions = if self.discrete {
            let v: Vec<i64> = idx
                .iter()
                .map(|&k| self.actions_discrete[k] as i64)
                .collect();
            MinibatchActions::Discrete(Tensor::from_data(TensorData::new(v, [frames]), device))
        } else {
            let mut v = Vec::with_capacity(frames * a);
            for &k in &idx {
                v.extend_from_slice(&self.actions_continuous[k * a..(k + 1) * a]);
            }
            MinibatchActions::Continuous(Tensor::from_data(TensorData::new(v, [frames, a]), device))
        };
        let masks = (!self.masks.is_empty()).then(|| {
            let mut v = Vec::with_capacity(frames * a);
            for &k in &idx {
                v.extend_from_slice(&self.masks[k * a..(k + 1) * a]);
            }
            Tensor::<2, Bool>::from_data(TensorData::new(v, [frames, a]), device)
        });
        let state = self.hidden.map(|h| {
            let mut hs = Vec::with_capacity(s * h);
            let mut cs = Vec::with_capacity(s * h);
            for &u in units {
                let (chunk, env) = (u / n, u % n);
                let at = (chunk * n + env) * h;
                hs.extend_from_slice(&self.init_h[at..at + h]);
                cs.extend_from_slice(&self.init_c[at..at + h]);
            }
            RecurrentState {
                h: Tensor::from_data(TensorData::new(hs, [s, h]), device),
                c: Tensor::from_data(TensorData::new(cs, [s, h]), device),
            }
        });
        Minibatch {
            obs: Tensor::from_data(TensorData::new(obs, [s, l, width]), device),
            columns,
            starts: Tensor::from_data(TensorData::new(starts, [s, l]), device),
            state,
            actions,
            masks,
            old_log_probs: t1(pick(&self.log_probs)),
            advantages: t1(adv),
            returns: t1(pick(&self.returns)),
            old_values: t1(pick(&self.values)),
        }
    }
}
