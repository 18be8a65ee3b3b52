//! A hand-written acting step of [`ConvLstmPolicy`] (one frame, batch 1: logits only, no
//! critic, no autodiff), the hot loop of the hierarchical explorer's local policy: burn's
//! forward at batch 1 spent about 0.1 ms a step in tensor bookkeeping around some 0.3 M
//! multiply-adds. It computes the same function as [`ConvLstmPolicy`]'s forward, up to the
//! rounding of another summation order: the same patch order, channels-last features, gate
//! order (input, forget, cell, output) and burn's sigmoid formula. Zero inputs are skipped in
//! every dense layer (the canvas planes are mostly zeros, ReLU outputs about half). All scratch
//! is owned: no allocation per step.

use super::ConvLstmPolicy;
use super::dense::{Dense, dispatch, relu};

/// burn-flex's sigmoid, branch for branch.
#[inline(always)]
fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The acting step of a [`ConvLstmPolicy`] with its LSTM state (see the module docs).
#[derive(Clone, Debug)]
pub struct ConvLstmInference {
    convs: Vec<Dense>,
    strides: Vec<usize>,
    kernel: usize,
    channels: usize,
    height: usize,
    width: usize,
    goal_dim: usize,
    lstm_input: Dense,
    lstm_hidden: Dense,
    actor: Dense,
    hidden: usize,
    h: Vec<f32>,
    c: Vec<f32>,
    // Scratch.
    act: Vec<f32>,
    next: Vec<f32>,
    patch: Vec<f32>,
    gates: Vec<f32>,
}

impl ConvLstmInference {
    /// The kernel of `net`'s current weights, with a zero LSTM state.
    pub fn new(net: &ConvLstmPolicy) -> ConvLstmInference {
        let hidden = net.hidden;
        ConvLstmInference {
            convs: net.convs.iter().map(Dense::of).collect(),
            strides: net.strides.clone(),
            kernel: net.kernel,
            channels: net.channels,
            height: net.height,
            width: net.width,
            goal_dim: net.goal_dim,
            lstm_input: Dense::of(&net.lstm_input),
            lstm_hidden: Dense::of(&net.lstm_hidden),
            actor: Dense::of(&net.actor),
            hidden,
            h: vec![0.0; hidden],
            c: vec![0.0; hidden],
            act: Vec::new(),
            next: Vec::new(),
            patch: Vec::new(),
            gates: vec![0.0; 4 * hidden],
        }
    }

    /// Length of the flat observation it reads: the canvas, then the goal embedding.
    pub fn obs_dim(&self) -> usize {
        self.channels * self.height * self.width + self.goal_dim
    }

    /// One step on the flat observation `obs` (as the policy's [`obs_dim`](Self::obs_dim));
    /// `start` zeroes the LSTM state first (an episode's first frame). Writes one logit per
    /// action into `logits` and advances the state.
    pub fn step(&mut self, obs: &[f32], start: bool, logits: &mut Vec<f32>) {
        struct Run<'a> {
            kernel: &'a mut ConvLstmInference,
            obs: &'a [f32],
            start: bool,
            logits: &'a mut Vec<f32>,
        }
        impl pulp::WithSimd for Run<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) {
                self.kernel.step_inline(self.obs, self.start, self.logits);
            }
        }
        dispatch(Run {
            kernel: self,
            obs,
            start,
            logits,
        });
    }

    #[inline(always)]
    fn step_inline(&mut self, obs: &[f32], start: bool, logits: &mut Vec<f32>) {
        assert_eq!(obs.len(), self.obs_dim(), "observation length");
        let (ch, ht, wd, k) = (self.channels, self.height, self.width, self.kernel);
        let plane = ht * wd;
        // Channels last: act[(y * w + x) * c + ch] (the network's permute).
        self.act.resize(plane * ch, 0.0);
        for c in 0..ch {
            for (i, &v) in obs[c * plane..(c + 1) * plane].iter().enumerate() {
                self.act[i * ch + c] = v;
            }
        }
        let (mut h, mut w, mut c_in) = (ht, wd, ch);
        for (conv, &stride) in self.convs.iter().zip(&self.strides) {
            let (ho, wo) = ((h - k) / stride + 1, (w - k) / stride + 1);
            let c_out = conv.d_out;
            self.next.resize(ho * wo * c_out, 0.0);
            self.patch.resize(k * k * c_in, 0.0);
            for oy in 0..ho {
                for ox in 0..wo {
                    // Patch entries ordered (dy, dx, channel), as the network's patches.
                    for dy in 0..k {
                        for dx in 0..k {
                            let i = (oy * stride + dy) * w + ox * stride + dx;
                            let at = (dy * k + dx) * c_in;
                            self.patch[at..at + c_in]
                                .copy_from_slice(&self.act[i * c_in..(i + 1) * c_in]);
                        }
                    }
                    let o = oy * wo + ox;
                    let out = &mut self.next[o * c_out..(o + 1) * c_out];
                    conv.forward(&self.patch, out);
                    relu(out);
                }
            }
            std::mem::swap(&mut self.act, &mut self.next);
            (h, w, c_in) = (ho, wo, c_out);
        }
        // Features: the conv output, then the goal embedding.
        let feat = h * w * c_in;
        self.act.truncate(feat);
        self.act
            .extend_from_slice(&obs[ch * plane..ch * plane + self.goal_dim]);
        if start {
            self.h.fill(0.0);
            self.c.fill(0.0);
        }
        let hs = self.hidden;
        self.lstm_input.forward(&self.act, &mut self.gates);
        self.lstm_hidden.add(&self.h, &mut self.gates);
        for j in 0..hs {
            let i = sigmoid(self.gates[j]);
            let f = sigmoid(self.gates[hs + j]);
            let g = self.gates[2 * hs + j].tanh();
            let o = sigmoid(self.gates[3 * hs + j]);
            self.c[j] = f * self.c[j] + i * g;
            self.h[j] = o * self.c[j].tanh();
        }
        logits.resize(self.actor.d_out, 0.0);
        self.actor.forward(&self.h, logits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::ConvLstmPolicyConfig;
    use crate::policy::Policy;
    use burn::tensor::{Tensor, TensorData};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Differential test against the burn network over whole sequences: random weights of
    /// several shapes (the shipped local_any shape, the paper's strides, a stride-1 stack),
    /// sparse random observations, episode starts in the middle. Logits agree to rounding at
    /// every step, the LSTM state carried by both.
    #[test]
    fn the_kernel_steps_like_the_network() {
        let dev = crate::default_device();
        let shapes = [
            ConvLstmPolicyConfig {
                channels: 5,
                height: 16,
                width: 16,
                goal_dim: 7,
                filters: 32,
                strides: vec![2, 2, 1],
                ..ConvLstmPolicyConfig::default()
            },
            ConvLstmPolicyConfig {
                channels: 4,
                height: 12,
                width: 10,
                goal_dim: 0,
                filters: 8,
                strides: vec![2, 2, 1],
                lstm_hidden: 16,
                ..ConvLstmPolicyConfig::default()
            },
            ConvLstmPolicyConfig {
                channels: 3,
                height: 7,
                width: 9,
                goal_dim: 2,
                filters: 6,
                kernel: 3,
                strides: vec![1, 3],
                lstm_hidden: 10,
                num_actions: 4,
                ..ConvLstmPolicyConfig::default()
            },
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for (s, cfg) in shapes.iter().enumerate() {
            let net = cfg.init(&dev, 70 + s as u64).unwrap();
            let mut kernel = ConvLstmInference::new(&net);
            assert_eq!(kernel.obs_dim(), net.obs_dim());
            let mut state = None;
            let mut logits = Vec::new();
            for t in 0..12 {
                let obs: Vec<f32> = (0..net.obs_dim())
                    .map(|_| {
                        if rng.random::<f32>() < 0.7 {
                            0.0
                        } else {
                            rng.random_range(-1.0..1.0)
                        }
                    })
                    .collect();
                let start = t == 0 || t == 7;
                let o =
                    Tensor::<3>::from_data(TensorData::new(obs.clone(), [1, 1, obs.len()]), &dev);
                let st =
                    Tensor::<2>::from_data(TensorData::new(vec![start as u8 as f32], [1, 1]), &dev);
                let out = net.forward(o, st, state.take());
                state = out.state;
                let want = match out.dist {
                    crate::policy::DistParams::Categorical { logits } => {
                        logits.into_data().try_to_vec::<f32>().unwrap()
                    }
                    _ => unreachable!(),
                };
                kernel.step(&obs, start, &mut logits);
                assert_eq!(logits.len(), cfg.num_actions);
                for (a, b) in logits.iter().zip(&want) {
                    assert!(
                        (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                        "shape {s} step {t}: {logits:?} vs {want:?}"
                    );
                }
            }
        }
    }
}
