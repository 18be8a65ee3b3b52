//! The local policy's network (the paper's section 4.1): a conv stack over a `C x 40 x 40`
//! canvas, an optional goal-embedding vector concatenated to its features, an LSTM, and actor
//! and critic heads on the LSTM output (a shared trunk).
//!
//! The paper's shape is kept: 4 conv layers of 64 filters with 2x2 kernels, LSTM of 128. The
//! stride-1 version costs about 6 s per 1024-frame training step on 2 cores; strides 2, 2, 2, 1
//! (40 → 20 → 10 → 5 → 4) cut the work about tenfold while every cell still feeds a
//! receptive field (see `examples/local_net_cost.rs` for the measured cost).
//!
//! The convolutions are computed as patch matrices times a weight matrix, channels last
//! (`[frames, y, x, channels]`): a 2x2 stride-2 layer is exactly a reshape of non-overlapping
//! patches and a stride-1 layer a concatenation of four shifted views. On burn's Flex backend
//! this is about twice as fast as its general `conv2d` (forward and backward), and the result
//! is the same convolution. Each layer's stride must be 1 or its kernel size.

use burn::module::Module;
use burn::nn::Linear;
use burn::tensor::Tensor;
use burn::tensor::activation::{relu, sigmoid};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::ActionSpace;
use crate::nets::init;
use crate::policy::{DistParams, Policy, PolicyOutput, RecurrentState};
use crate::{Error, Result};

/// Shape of a [`ConvLstmPolicy`]. Observations are flat: the `channels x height x width`
/// canvas (channel-major), then `goal_dim` goal-embedding values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConvLstmPolicyConfig {
    /// Canvas channels (default: 4).
    pub channels: usize,
    /// Canvas height in cells (default: 40).
    pub height: usize,
    /// Canvas width in cells (default: 40).
    pub width: usize,
    /// Length of the goal-embedding vector appended to the canvas, 0 for none (default: 0).
    pub goal_dim: usize,
    /// Number of discrete actions (default: 3, left/right/forward).
    pub num_actions: usize,
    /// Filters per conv layer (default: 64).
    pub filters: usize,
    /// Square kernel size of every conv layer (default: 2).
    pub kernel: usize,
    /// Stride of each conv layer, 1 or `kernel`; its length is the number of layers
    /// (default: [2, 2, 2, 1]).
    pub strides: Vec<usize>,
    /// LSTM width (default: 128).
    pub lstm_hidden: usize,
}

impl Default for ConvLstmPolicyConfig {
    fn default() -> Self {
        Self {
            channels: 4,
            height: 40,
            width: 40,
            goal_dim: 0,
            num_actions: 3,
            filters: 64,
            kernel: 2,
            strides: vec![2, 2, 2, 1],
            lstm_hidden: 128,
        }
    }
}

impl ConvLstmPolicyConfig {
    /// Length of one flat observation: `channels * height * width + goal_dim`.
    pub fn obs_dim(&self) -> usize {
        self.channels * self.height * self.width + self.goal_dim
    }

    /// Spatial size after the conv stack, or `None` if it shrinks to nothing.
    pub fn conv_output(&self) -> Option<(usize, usize)> {
        let (mut h, mut w) = (self.height, self.width);
        for &s in &self.strides {
            if h < self.kernel || w < self.kernel || s == 0 {
                return None;
            }
            h = (h - self.kernel) / s + 1;
            w = (w - self.kernel) / s + 1;
        }
        Some((h, w))
    }

    /// Checks the sizes.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Config(format!("conv-lstm policy: {m}")));
        if self.channels == 0 || self.filters == 0 || self.lstm_hidden == 0 || self.kernel == 0 {
            return bad("channels, filters, kernel and lstm_hidden must be positive");
        }
        if self.num_actions == 0 {
            return bad("num_actions must be positive");
        }
        if self.strides.is_empty() {
            return bad("strides must name at least one conv layer");
        }
        if self.strides.iter().any(|&s| s != 1 && s != self.kernel) {
            return bad("every stride must be 1 or the kernel size");
        }
        if self.conv_output().is_none() {
            return bad("the conv stack shrinks the canvas to nothing");
        }
        Ok(())
    }

    /// Builds the network on `device` with weights drawn from `seed` (orthogonal: gain
    /// sqrt(2) for convs, 1 for the LSTM, 0.01 for the actor, 1 for the critic; zero biases).
    pub fn init(&self, device: &burn::tensor::Device, seed: u64) -> Result<ConvLstmPolicy> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.build(|d_in, d_out, gain| init::linear(d_in, d_out, gain, &mut rng, device))
    }

    /// The network's shape with zero weights, as a template for
    /// [`checkpoint::load_policy`](crate::checkpoint::load_policy), which overwrites every
    /// parameter: the orthogonal draws of [`init`](Self::init) (a Gram-Schmidt over the
    /// 1031x512 LSTM input matrix) took about 3 s of a load that needs none of them (issue 17).
    pub fn init_for_load(&self, device: &burn::tensor::Device) -> Result<ConvLstmPolicy> {
        self.build(|d_in, d_out, _| init::zeros_linear(d_in, d_out, device))
    }

    /// The network with each linear layer made by `make(d_in, d_out, gain)`, in a fixed order.
    fn build(
        &self,
        mut make: impl FnMut(usize, usize, f32) -> burn::nn::Linear,
    ) -> Result<ConvLstmPolicy> {
        self.validate()?;
        let gain = std::f32::consts::SQRT_2;
        let mut convs = Vec::new();
        let mut c_in = self.channels;
        for _ in &self.strides {
            let patch = c_in * self.kernel * self.kernel;
            convs.push(make(patch, self.filters, gain));
            c_in = self.filters;
        }
        let (h, w) = self.conv_output().unwrap_or((1, 1));
        let features = self.filters * h * w + self.goal_dim;
        let hidden = self.lstm_hidden;
        let lstm_input = make(features, 4 * hidden, 1.0);
        let mut lstm_hidden = make(hidden, 4 * hidden, 1.0);
        lstm_hidden.bias = None;
        let actor = make(hidden, self.num_actions, 0.01);
        let critic = make(hidden, 1, 1.0);
        Ok(ConvLstmPolicy {
            convs,
            lstm_input,
            lstm_hidden,
            actor,
            critic,
            channels: self.channels,
            height: self.height,
            width: self.width,
            goal_dim: self.goal_dim,
            num_actions: self.num_actions,
            hidden,
            kernel: self.kernel,
            strides: self.strides.clone(),
        })
    }
}

/// Conv stack → (goal concat) → LSTM → actor and critic; see [`ConvLstmPolicyConfig`].
#[derive(Module, Debug)]
pub struct ConvLstmPolicy {
    /// Conv layers as patch-to-filter matrices `[kernel * kernel * c_in, filters]` (patch
    /// entries ordered row, column, channel), each followed by a ReLU.
    pub convs: Vec<Linear>,
    /// LSTM input projection to the four gates (input, forget, cell, output), with bias.
    pub lstm_input: Linear,
    /// LSTM recurrent projection to the four gates, without bias.
    pub lstm_hidden: Linear,
    /// Actor head: action logits.
    pub actor: Linear,
    /// Critic head: the value.
    pub critic: Linear,
    /// Canvas channels.
    pub channels: usize,
    /// Canvas height.
    pub height: usize,
    /// Canvas width.
    pub width: usize,
    /// Goal-embedding length.
    pub goal_dim: usize,
    /// Number of actions.
    pub num_actions: usize,
    /// LSTM width.
    pub hidden: usize,
    /// Square kernel size of the conv layers.
    pub kernel: usize,
    /// Stride of each conv layer.
    #[module(skip)]
    pub strides: Vec<usize>,
}

/// The patches of a channels-last `[frames, h, w, c]` tensor for a `k x k` convolution with
/// stride `k` (non-overlapping) or 1, as `[frames * h_out * w_out, k * k * c]`.
fn patches(x: Tensor<4>, k: usize, stride: usize) -> (Tensor<2>, [usize; 3]) {
    let [f, h, w, c] = x.dims();
    if stride == k {
        let (ho, wo) = (h / k, w / k);
        let x = x.narrow(1, 0, ho * k).narrow(2, 0, wo * k);
        let p = x.reshape([f, ho, k, wo, k, c]).permute([0, 1, 3, 2, 4, 5]);
        (p.reshape([f * ho * wo, k * k * c]), [f, ho, wo])
    } else {
        let (ho, wo) = (h - k + 1, w - k + 1);
        let mut views = Vec::with_capacity(k * k);
        for dy in 0..k {
            for dx in 0..k {
                views.push(x.clone().narrow(1, dy, ho).narrow(2, dx, wo));
            }
        }
        (
            Tensor::cat(views, 3).reshape([f * ho * wo, k * k * c]),
            [f, ho, wo],
        )
    }
}

impl Policy for ConvLstmPolicy {
    fn obs_dim(&self) -> usize {
        self.channels * self.height * self.width + self.goal_dim
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete {
            n: self.num_actions,
        }
    }

    fn hidden_size(&self) -> Option<usize> {
        Some(self.hidden)
    }

    fn forward(
        &self,
        obs: Tensor<3>,
        starts: Tensor<2>,
        state: Option<RecurrentState>,
    ) -> PolicyOutput {
        let [batch, time, dim] = obs.dims();
        let frames = batch * time;
        let canvas = self.channels * self.height * self.width;
        let device = obs.device();
        let flat = obs.reshape([frames, dim]);

        // Conv features of every frame at once.
        let mut x = flat
            .clone()
            .narrow(1, 0, canvas)
            .reshape([frames, self.channels, self.height, self.width])
            .permute([0, 2, 3, 1]);
        for (conv, &stride) in self.convs.iter().zip(&self.strides) {
            let (p, [f, ho, wo]) = patches(x, self.kernel, stride);
            let filters = conv.weight.dims()[1];
            x = relu(conv.forward(p)).reshape([f, ho, wo, filters]);
        }
        let [_, h, w, c] = x.dims();
        let mut features = x.reshape([frames, h * w * c]);
        if self.goal_dim > 0 {
            let goal = flat.narrow(1, canvas, self.goal_dim);
            features = Tensor::cat(vec![features, goal], 1);
        }

        // LSTM over time; the input projection is batched over all frames.
        let hs = self.hidden;
        let gates_in = self
            .lstm_input
            .forward(features)
            .reshape([batch, time, 4 * hs]);
        let (mut hx, mut cx) = match state {
            Some(s) => (s.h, s.c),
            None => (
                Tensor::zeros([batch, hs], &device),
                Tensor::zeros([batch, hs], &device),
            ),
        };
        let mut outputs = Vec::with_capacity(time);
        for t in 0..time {
            let keep = starts.clone().narrow(1, t, 1).neg().add_scalar(1.0);
            hx = hx * keep.clone();
            cx = cx * keep;
            let z = gates_in.clone().narrow(1, t, 1).reshape([batch, 4 * hs])
                + self.lstm_hidden.forward(hx);
            let i = sigmoid(z.clone().narrow(1, 0, hs));
            let f = sigmoid(z.clone().narrow(1, hs, hs));
            let g = z.clone().narrow(1, 2 * hs, hs).tanh();
            let o = sigmoid(z.narrow(1, 3 * hs, hs));
            cx = f * cx + i * g;
            hx = o * cx.clone().tanh();
            outputs.push(hx.clone());
        }
        let out = Tensor::stack::<3>(outputs, 1).reshape([frames, hs]);
        let logits = self.actor.forward(out.clone());
        let value = self.critic.forward(out).reshape([frames]);
        PolicyOutput {
            dist: DistParams::Categorical { logits },
            value,
            state: Some(RecurrentState { h: hx, c: cx }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-channel, 4-filter, LSTM-8 network with the default strides.
    fn tiny() -> ConvLstmPolicyConfig {
        ConvLstmPolicyConfig {
            channels: 2,
            goal_dim: 3,
            lstm_hidden: 8,
            filters: 4,
            ..Default::default()
        }
    }

    /// Loading into the zero template gives exactly the saved network (every parameter is in
    /// the file and overwritten), so the cheap template changes no loaded policy.
    #[test]
    fn the_load_template_loads_every_parameter() {
        let dev = crate::default_device();
        let cfg = tiny();
        let net = cfg.init(&dev, 9).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.safetensors");
        let tensors: Vec<_> = crate::params::named_params(&net)
            .into_iter()
            .map(|p| crate::checkpoint::f32s(format!("policy.{}", p.name), p.shape, &p.values))
            .collect();
        let meta = [("format".to_string(), crate::checkpoint::FORMAT.to_string())].into();
        crate::checkpoint::write_tensors(&path, &tensors, meta).unwrap();
        let loaded =
            crate::checkpoint::load_policy(&path, cfg.init_for_load(&dev).unwrap()).unwrap();
        let values = |n: &ConvLstmPolicy| -> Vec<Vec<f32>> {
            crate::params::named_params(n)
                .into_iter()
                .map(|p| p.values)
                .collect()
        };
        assert_eq!(values(&loaded), values(&net));
        assert!(
            values(&cfg.init_for_load(&dev).unwrap())
                .iter()
                .flatten()
                .all(|&v| v == 0.0)
        );
    }

    #[test]
    fn shapes_strides_and_state_resets() {
        let dev = crate::default_device();
        let cfg = tiny();
        assert_eq!(cfg.conv_output(), Some((4, 4)));
        let net = cfg.init(&dev, 0).unwrap();
        let obs = Tensor::<3>::random(
            [2, 3, cfg.obs_dim()],
            burn::tensor::Distribution::Default,
            &dev,
        );
        let starts = Tensor::<2>::zeros([2, 3], &dev);
        let out = net.forward(obs.clone(), starts, None);
        assert_eq!(out.value.dims(), [6]);
        let DistParams::Categorical { logits } = out.dist else {
            panic!()
        };
        assert_eq!(logits.dims(), [6, 3]);
        // A start flag at t=0 makes the given state irrelevant.
        let state = out.state.unwrap();
        let ones = Tensor::<2>::ones([2, 3], &dev);
        let a = net.forward(obs.clone(), ones.clone(), Some(state)).value;
        let b = net.forward(obs, ones, None).value;
        assert_eq!(
            a.into_data().try_to_vec::<f32>().unwrap(),
            b.into_data().try_to_vec::<f32>().unwrap()
        );
        let bad = ConvLstmPolicyConfig {
            height: 3,
            ..Default::default()
        };
        assert!(bad.validate().is_err());
    }

    /// The patch-matrix convolution equals burn's `conv2d` with the same weights.
    #[test]
    fn patch_convolution_equals_conv2d() {
        use burn::module::Param;
        use burn::nn::PaddingConfig2d;
        use burn::nn::conv::Conv2d;
        use burn::tensor::{Distribution, TensorData};
        let dev = crate::default_device();
        let (c_in, c_out, k) = (3, 5, 2);
        for stride in [1, 2] {
            let w = Tensor::<2>::random([k * k * c_in, c_out], Distribution::Default, &dev);
            let wv = w.to_data().try_to_vec::<f32>().unwrap();
            // Conv2d weight [out, in, ky, kx] from patch rows (ky * k + kx) * c_in + c.
            let mut cw = vec![0.0f32; c_out * c_in * k * k];
            for o in 0..c_out {
                for c in 0..c_in {
                    for ky in 0..k {
                        for kx in 0..k {
                            let row = (ky * k + kx) * c_in + c;
                            cw[((o * c_in + c) * k + ky) * k + kx] = wv[row * c_out + o];
                        }
                    }
                }
            }
            let conv = Conv2d {
                weight: Param::from_data(TensorData::new(cw, [c_out, c_in, k, k]), &dev),
                bias: None,
                stride: [stride, stride],
                kernel_size: [k, k],
                dilation: [1, 1],
                groups: 1,
                padding: PaddingConfig2d::Valid,
            };
            let x = Tensor::<4>::random([2, c_in, 6, 6], Distribution::Default, &dev);
            let expected = conv.forward(x.clone()).permute([0, 2, 3, 1]);
            let (p, [f, ho, wo]) = patches(x.permute([0, 2, 3, 1]), k, stride);
            let got = p.matmul(w).reshape([f, ho, wo, c_out]);
            assert_eq!(got.dims(), expected.dims());
            let (g, e) = (
                got.into_data().try_to_vec::<f32>().unwrap(),
                expected.into_data().try_to_vec::<f32>().unwrap(),
            );
            for (a, b) in g.iter().zip(&e) {
                assert!((a - b).abs() < 1e-4, "stride {stride}: {a} vs {b}");
            }
        }
    }
}
