//! Tiny tasks for the learning tests, each where a random policy clearly fails.
#![allow(dead_code)]

use fnav_learning::Result;
use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_learning::env::{ActionSpace, Actions, EnvSpec, EpisodeEnd, StepBuffers, VecEnv};
use fnav_learning::nets::ConvLstmPolicyConfig;
use fnav_learning::policy::Policy;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn to_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

fn from_bytes(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// A 1-D corridor of `LEN` cells: start at 0, goal at LEN-1, actions left/right/stay (left is
/// masked at the wall), reward 1 on reaching the goal, cut off after `LIMIT` steps.
pub struct Corridor {
    pub n: usize,
    pos: Vec<u32>,
    steps: Vec<u32>,
    ret: Vec<f32>,
}

pub const CORRIDOR_LEN: usize = 8;
pub const CORRIDOR_LIMIT: u32 = 20;

impl Corridor {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            pos: vec![0; n],
            steps: vec![0; n],
            ret: vec![0.0; n],
        }
    }

    fn write_obs(&self, i: usize, buf: &mut StepBuffers) {
        let o = &mut buf.obs[i * CORRIDOR_LEN..(i + 1) * CORRIDOR_LEN];
        o.fill(0.0);
        o[self.pos[i] as usize] = 1.0;
        let m = &mut buf.action_masks[i * 3..(i + 1) * 3];
        m.copy_from_slice(&[self.pos[i] > 0, true, true]);
    }
}

impl VecEnv for Corridor {
    fn spec(&self) -> EnvSpec {
        EnvSpec {
            num_envs: self.n,
            obs_dim: CORRIDOR_LEN,
            action_space: ActionSpace::Discrete { n: 3 },
            action_masks: true,
        }
    }

    fn reset(&mut self, _seed: u64, buf: &mut StepBuffers) -> Result<()> {
        for i in 0..self.n {
            (self.pos[i], self.steps[i], self.ret[i]) = (0, 0, 0.0);
            self.write_obs(i, buf);
        }
        Ok(())
    }

    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()> {
        let Actions::Discrete(a) = actions else {
            panic!("discrete env")
        };
        for i in 0..self.n {
            match a[i] {
                0 => {
                    assert!(self.pos[i] > 0, "a masked action was taken");
                    self.pos[i] -= 1;
                }
                1 => self.pos[i] += 1,
                _ => {}
            }
            self.steps[i] += 1;
            let at_goal = self.pos[i] as usize == CORRIDOR_LEN - 1;
            buf.rewards[i] = if at_goal { 1.0 } else { 0.0 };
            self.ret[i] += buf.rewards[i];
            buf.terminated[i] = at_goal;
            buf.truncated[i] = !at_goal && self.steps[i] >= CORRIDOR_LIMIT;
            if buf.terminated[i] || buf.truncated[i] {
                buf.episodes.push(EpisodeEnd {
                    env: i,
                    episode_return: self.ret[i],
                    length: self.steps[i],
                });
                (self.pos[i], self.steps[i], self.ret[i]) = (0, 0, 0.0);
            }
            self.write_obs(i, buf);
        }
        Ok(())
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        let mut w = self.pos.clone();
        w.extend(&self.steps);
        w.extend(self.ret.iter().map(|r| r.to_bits()));
        Some(to_bytes(&w))
    }

    fn load_state(&mut self, state: &[u8]) -> Result<()> {
        let w = from_bytes(state);
        let n = self.n;
        assert_eq!(w.len(), 3 * n);
        self.pos = w[..n].to_vec();
        self.steps = w[n..2 * n].to_vec();
        self.ret = w[2 * n..].iter().map(|&b| f32::from_bits(b)).collect();
        Ok(())
    }
}

/// Point reaching in 2-D: start at a seeded random point of [-1, 1]^2, reach the origin
/// (within 0.15) by steps of at most 0.15 per axis; reward: progress towards the origin plus 1
/// on arrival; cut off after 30 steps.
pub struct PointReach {
    pub n: usize,
    seed: u64,
    pos: Vec<[f32; 2]>,
    steps: Vec<u32>,
    episode: Vec<u32>,
    ret: Vec<f32>,
}

impl PointReach {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            seed: 0,
            pos: vec![[0.0; 2]; n],
            steps: vec![0; n],
            episode: vec![0; n],
            ret: vec![0.0; n],
        }
    }

    fn start(&mut self, i: usize) {
        let h = mix(self.seed ^ mix(i as u64) ^ mix(1000 + self.episode[i] as u64));
        let u = |k: u64| ((mix(h ^ k) >> 11) as f64 / (1u64 << 53) as f64) as f32 * 2.0 - 1.0;
        let mut p = [u(1), u(2)];
        // Start away from the goal.
        let d = (p[0] * p[0] + p[1] * p[1]).sqrt();
        if d < 0.5 {
            p = [p[0] / d.max(1e-3) * 0.5, p[1] / d.max(1e-3) * 0.5];
        }
        (self.pos[i], self.steps[i], self.ret[i]) = (p, 0, 0.0);
    }
}

impl VecEnv for PointReach {
    fn spec(&self) -> EnvSpec {
        EnvSpec {
            num_envs: self.n,
            obs_dim: 2,
            action_space: ActionSpace::Continuous { dim: 2 },
            action_masks: false,
        }
    }

    fn reset(&mut self, seed: u64, buf: &mut StepBuffers) -> Result<()> {
        self.seed = seed;
        for i in 0..self.n {
            self.episode[i] = 0;
            self.start(i);
            buf.obs[i * 2..i * 2 + 2].copy_from_slice(&self.pos[i]);
        }
        Ok(())
    }

    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()> {
        let Actions::Continuous(a) = actions else {
            panic!("continuous env")
        };
        for i in 0..self.n {
            let p = self.pos[i];
            let before = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let q = [
                p[0] + 0.15 * a[2 * i].clamp(-1.0, 1.0),
                p[1] + 0.15 * a[2 * i + 1].clamp(-1.0, 1.0),
            ];
            let after = (q[0] * q[0] + q[1] * q[1]).sqrt();
            self.pos[i] = q;
            self.steps[i] += 1;
            let arrived = after < 0.15;
            buf.rewards[i] = (before - after) + if arrived { 1.0 } else { 0.0 };
            self.ret[i] += buf.rewards[i];
            buf.terminated[i] = arrived;
            buf.truncated[i] = !arrived && self.steps[i] >= 30;
            if arrived || buf.truncated[i] {
                buf.episodes.push(EpisodeEnd {
                    env: i,
                    episode_return: self.ret[i],
                    length: self.steps[i],
                });
                self.episode[i] += 1;
                self.start(i);
            }
            buf.obs[i * 2..i * 2 + 2].copy_from_slice(&self.pos[i]);
        }
        Ok(())
    }
}

/// Memory: a cue (one of two) is shown only at t = 0; at t = `MEMORY_DELAY` a query flag
/// appears and the action must name the cue (+1, else 0); the episode then ends. Observations
/// fill a 1 x 2 x 2 canvas: [cue a, cue b, query, 0].
pub struct Memory {
    pub n: usize,
    seed: u64,
    cue: Vec<u32>,
    t: Vec<u32>,
    episode: Vec<u32>,
}

pub const MEMORY_DELAY: u32 = 4;

impl Memory {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            seed: 0,
            cue: vec![0; n],
            t: vec![0; n],
            episode: vec![0; n],
        }
    }

    fn start(&mut self, i: usize) {
        self.cue[i] =
            (mix(self.seed ^ mix(i as u64 + 7) ^ mix(self.episode[i] as u64)) >> 40) as u32 & 1;
        self.t[i] = 0;
    }

    fn write_obs(&self, i: usize, buf: &mut StepBuffers) {
        let o = &mut buf.obs[i * 4..(i + 1) * 4];
        o.fill(0.0);
        if self.t[i] == 0 {
            o[self.cue[i] as usize] = 1.0;
        }
        if self.t[i] == MEMORY_DELAY {
            o[2] = 1.0;
        }
    }
}

impl VecEnv for Memory {
    fn spec(&self) -> EnvSpec {
        EnvSpec {
            num_envs: self.n,
            obs_dim: 4,
            action_space: ActionSpace::Discrete { n: 2 },
            action_masks: false,
        }
    }

    fn reset(&mut self, seed: u64, buf: &mut StepBuffers) -> Result<()> {
        self.seed = seed;
        for i in 0..self.n {
            self.episode[i] = 0;
            self.start(i);
            self.write_obs(i, buf);
        }
        Ok(())
    }

    fn step(&mut self, actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()> {
        let Actions::Discrete(a) = actions else {
            panic!("discrete env")
        };
        for i in 0..self.n {
            buf.truncated[i] = false;
            if self.t[i] == MEMORY_DELAY {
                buf.rewards[i] = if a[i] == self.cue[i] { 1.0 } else { 0.0 };
                buf.terminated[i] = true;
                buf.episodes.push(EpisodeEnd {
                    env: i,
                    episode_return: buf.rewards[i],
                    length: MEMORY_DELAY + 1,
                });
                self.episode[i] += 1;
                self.start(i);
            } else {
                buf.rewards[i] = 0.0;
                buf.terminated[i] = false;
                self.t[i] += 1;
            }
            self.write_obs(i, buf);
        }
        Ok(())
    }

    fn save_state(&self) -> Option<Vec<u8>> {
        let mut w = vec![self.seed as u32, (self.seed >> 32) as u32];
        w.extend(&self.cue);
        w.extend(&self.t);
        w.extend(&self.episode);
        Some(to_bytes(&w))
    }

    fn load_state(&mut self, state: &[u8]) -> Result<()> {
        let w = from_bytes(state);
        let n = self.n;
        self.seed = w[0] as u64 | (w[1] as u64) << 32;
        self.cue = w[2..2 + n].to_vec();
        self.t = w[2 + n..2 + 2 * n].to_vec();
        self.episode = w[2 + 2 * n..2 + 3 * n].to_vec();
        Ok(())
    }
}

/// Mean return over the first `episodes` episodes that end, acting with `agent` in `mode`.
pub fn evaluate<P: Policy, E: VecEnv>(
    agent: &mut Agent<P>,
    env: &mut E,
    episodes: usize,
    mode: ActMode,
    seed: u64,
) -> f32 {
    let spec = env.spec();
    let mut buf = StepBuffers::new(&spec);
    env.reset(seed, &mut buf).unwrap();
    agent.reset_state();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut starts = vec![true; spec.num_envs];
    let mut acted = Acted::default();
    let mut returns = Vec::new();
    while returns.len() < episodes {
        let masks = (!buf.action_masks.is_empty()).then(|| buf.action_masks.clone());
        agent.act(
            &buf.obs,
            &starts,
            masks.as_deref(),
            mode,
            &mut rng,
            &mut acted,
        );
        buf.episodes.clear();
        let actions = match spec.action_space {
            ActionSpace::Discrete { .. } => Actions::Discrete(&acted.discrete),
            ActionSpace::Continuous { .. } => Actions::Continuous(&acted.continuous),
        };
        env.step(actions, &mut buf).unwrap();
        for i in 0..spec.num_envs {
            starts[i] = buf.terminated[i] || buf.truncated[i];
        }
        returns.extend(buf.episodes.iter().map(|e| e.episode_return));
    }
    returns.truncate(episodes);
    returns.iter().sum::<f32>() / episodes as f32
}

/// Mean return of a uniformly random policy (respecting masks) over `episodes` episodes.
pub fn random_baseline<E: VecEnv>(env: &mut E, episodes: usize, seed: u64) -> f32 {
    let spec = env.spec();
    let mut buf = StepBuffers::new(&spec);
    env.reset(seed, &mut buf).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut returns = Vec::new();
    let n = spec.num_envs;
    while returns.len() < episodes {
        buf.episodes.clear();
        match spec.action_space {
            ActionSpace::Discrete { n: a } => {
                let actions: Vec<u32> = (0..n)
                    .map(|i| {
                        loop {
                            let x = rng.random_range(0..a);
                            if buf.action_masks.is_empty() || buf.action_masks[i * a + x] {
                                break x as u32;
                            }
                        }
                    })
                    .collect();
                env.step(Actions::Discrete(&actions), &mut buf).unwrap();
            }
            ActionSpace::Continuous { dim } => {
                let actions: Vec<f32> = (0..n * dim).map(|_| rng.random_range(-1.0..1.0)).collect();
                env.step(Actions::Continuous(&actions), &mut buf).unwrap();
            }
        }
        returns.extend(buf.episodes.iter().map(|e| e.episode_return));
    }
    returns.truncate(episodes);
    returns.iter().sum::<f32>() / episodes as f32
}

/// A treadmill: one constant observation, two actions that do nothing, reward 1 every step,
/// cut off after `TREADMILL_LIMIT` steps (a time limit the observation does not show). The
/// true value of the observation under any policy is `1 / (1 - gamma)` when the time-out is
/// bootstrapped, and about half of it when the time-out is taken for the end of the task.
/// Writes its last observation on a time-out when `final_obs` is set.
pub struct Treadmill {
    pub n: usize,
    pub final_obs: bool,
    steps: Vec<u32>,
}

pub const TREADMILL_LIMIT: u32 = 10;

impl Treadmill {
    pub fn new(n: usize, final_obs: bool) -> Self {
        Self {
            n,
            final_obs,
            steps: vec![0; n],
        }
    }
}

impl VecEnv for Treadmill {
    fn spec(&self) -> EnvSpec {
        EnvSpec {
            num_envs: self.n,
            obs_dim: 1,
            action_space: ActionSpace::Discrete { n: 2 },
            action_masks: false,
        }
    }

    fn reset(&mut self, _seed: u64, buf: &mut StepBuffers) -> Result<()> {
        self.steps.fill(0);
        buf.obs.fill(1.0);
        Ok(())
    }

    fn step(&mut self, _actions: Actions<'_>, buf: &mut StepBuffers) -> Result<()> {
        for i in 0..self.n {
            self.steps[i] += 1;
            buf.rewards[i] = 1.0;
            buf.terminated[i] = false;
            buf.truncated[i] = self.steps[i] >= TREADMILL_LIMIT;
            buf.has_final_obs[i] = self.final_obs && buf.truncated[i];
            if buf.truncated[i] {
                buf.final_obs[i] = 1.0;
                buf.episodes.push(EpisodeEnd {
                    env: i,
                    episode_return: self.steps[i] as f32,
                    length: self.steps[i],
                });
                self.steps[i] = 0;
            }
            buf.obs[i] = 1.0;
        }
        Ok(())
    }
}

/// A tiny ConvLSTM for 2x2 one-channel observations and 2 actions ([`Memory`]'s shape).
pub fn tiny_recurrent_net() -> ConvLstmPolicyConfig {
    ConvLstmPolicyConfig {
        channels: 1,
        height: 2,
        width: 2,
        num_actions: 2,
        filters: 8,
        strides: vec![1],
        lstm_hidden: 16,
        ..Default::default()
    }
}
