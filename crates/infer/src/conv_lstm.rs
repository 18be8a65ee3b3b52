//! A hand-written acting step of the local policy's ConvLSTM (`fnav-learning`'s
//! `ConvLstmPolicy`) (one frame, batch 1: logits only, no
//! critic, no autodiff), the hot loop of the hierarchical explorer's local policy: burn's
//! forward at batch 1 spent about 0.1 ms a step in tensor bookkeeping around some 0.3 M
//! multiply-adds. It computes the same function as the network's forward, up to the
//! rounding of another summation order: the same patch order, channels-last features, gate
//! order (input, forget, cell, output) and burn's sigmoid formula. Zero inputs are skipped in
//! every dense layer (the canvas planes are mostly zeros, ReLU outputs about half). All scratch
//! is owned: no allocation per step.

use crate::dense::{Dense, Scratch, dispatch, relu, sigmoid};
use crate::params::{Params, Result};

/// The input and conv shape of a ConvLSTM policy (the fields of `fnav-learning`'s
/// `ConvLstmPolicyConfig` that the weights do not tell).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConvLstmShape {
    /// Canvas channels.
    pub channels: usize,
    /// Canvas height.
    pub height: usize,
    /// Canvas width.
    pub width: usize,
    /// Goal-embedding values after the canvas.
    pub goal_dim: usize,
    /// Square kernel side of every conv layer.
    pub kernel: usize,
    /// Stride of each conv layer.
    pub strides: Vec<usize>,
}

/// The acting step of a ConvLSTM policy with its LSTM state (see the module docs).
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
    nonzero: Scratch,
}

impl ConvLstmInference {
    /// The kernel of a ConvLSTM policy's weights (`convs.{i}`, `lstm_input`, `lstm_hidden`,
    /// `actor`: the network's module paths) for a `channels x height x width` canvas plus
    /// `goal_dim` goal values, `kernel x kernel` convolutions with these `strides` (each 1 or
    /// the kernel size), with a zero LSTM state. Shapes are checked against each other.
    pub fn from_params(params: &Params, shape: &ConvLstmShape) -> Result<ConvLstmInference> {
        let ConvLstmShape {
            channels,
            height,
            width,
            goal_dim,
            kernel,
            ref strides,
        } = *shape;
        if kernel == 0 || strides.iter().any(|&s| s != 1 && s != kernel) || strides.is_empty() {
            return Err(params.error("every stride must be 1 or the kernel size"));
        }
        let (mut h, mut w, mut c_in) = (height, width, channels);
        let mut convs = Vec::new();
        for (i, &s) in strides.iter().enumerate() {
            if h < kernel || w < kernel {
                return Err(params.error("the conv stack shrinks the canvas to nothing"));
            }
            let conv = params.dense(&format!("convs.{i}"), Some(kernel * kernel * c_in))?;
            (h, w, c_in) = ((h - kernel) / s + 1, (w - kernel) / s + 1, conv.d_out);
            convs.push(conv);
        }
        let lstm_input = params.dense("lstm_input", Some(h * w * c_in + goal_dim))?;
        if lstm_input.d_out % 4 != 0 {
            return Err(params.error("`lstm_input` must have 4 x hidden outputs"));
        }
        let hidden = lstm_input.d_out / 4;
        let lstm_hidden = params.dense("lstm_hidden", Some(hidden))?;
        if lstm_hidden.d_out != 4 * hidden {
            return Err(params.error("`lstm_hidden` must have 4 x hidden outputs"));
        }
        let actor = params.dense("actor", Some(hidden))?;
        Ok(ConvLstmInference {
            convs,
            strides: strides.clone(),
            kernel,
            channels,
            height,
            width,
            goal_dim,
            lstm_input,
            lstm_hidden,
            actor,
            hidden,
            h: vec![0.0; hidden],
            c: vec![0.0; hidden],
            act: Vec::new(),
            next: Vec::new(),
            patch: Vec::new(),
            gates: vec![0.0; 4 * hidden],
            nonzero: Scratch::default(),
        })
    }

    /// Zeroes the LSTM state (as a `start` step does).
    pub fn reset(&mut self) {
        self.h.fill(0.0);
        self.c.fill(0.0);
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
                    conv.forward(&self.patch, out, &mut self.nonzero);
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
        self.lstm_input
            .forward(&self.act, &mut self.gates, &mut self.nonzero);
        self.lstm_hidden
            .add(&self.h, &mut self.gates, &mut self.nonzero);
        for j in 0..hs {
            let i = sigmoid(self.gates[j]);
            let f = sigmoid(self.gates[hs + j]);
            let g = self.gates[2 * hs + j].tanh();
            let o = sigmoid(self.gates[3 * hs + j]);
            self.c[j] = f * self.c[j] + i * g;
            self.h[j] = o * self.c[j].tanh();
        }
        logits.resize(self.actor.d_out, 0.0);
        self.actor.forward(&self.h, logits, &mut self.nonzero);
    }
}
