//! The frontier-selection global policy (DESIGN.md, "Frontier-selection global policy"): a
//! masked categorical over the current frontier clusters, each candidate scored from its own
//! features together with an embedding of the observed map.
//!
//! **Map embedding.** Small 2x2 convolutions with stride 2 (default `4 -> 16 -> 32 -> 32`
//! channels, `40 -> 20 -> 10 -> 5` cells; an odd side is padded with one unseen-free zero row),
//! then global average *and* max pooling over the cells and a linear layer. Pooling makes the
//! embedding independent of the canvas side, so the same weights run on any layout (a MultiRoom
//! or Empty-16x16 canvas). Non-overlapping 2x2 stride-2 patches are exactly a reshape, so each
//! layer is one matrix product (as in `conv_lstm`): burn's general `conv2d` with 3x3 kernels
//! cost 0.26 s of the 0.39 s of a 256-decision training step on 2 cores, this about a tenth.
//!
//! **Candidate scorer.** A per-candidate MLP with weights shared over candidates, so any number
//! `K` of candidates works: `h1 = relu(W_c f_k + W_m map)` (the concatenation `[f_k, map]`
//! through one linear layer, split in two so the map term is computed once per frame), then a
//! masked mean of `h1` over the real candidates as context (`h2 = relu(W_h h1 + W_x ctx)`: a
//! candidate's score can depend on what the alternatives are), then one logit per candidate.
//! **Critic**: an MLP over `[map embedding, masked mean and max of h1]`.
//!
//! **Masks.** Candidate rows whose feature 0 is not 1 (missing candidates, DESIGN.md's padding
//! rows) get the logit [`MASKED_LOGIT`] inside the network, so argmax and sampling never pick
//! them even when a caller forgets the env's mask; the PPO trainer masks again with the env's
//! masks, which changes nothing.
//!
//! **Flat layout** ([`Policy`]): `[MAP_CHANNELS * side * side]` map planes (channel-major, then
//! the canvas index `x * side + y`), then `max_candidates` rows of `cand_features`, exactly what
//! `fnav_tasks::frontier_task` writes. [`FrontierPolicy::logits_any`] takes the two parts as
//! tensors of any side and any `K`.
//!
//! **Files.** [`FrontierPolicy::save`] writes the weights alone (`policy.<path>` tensors, f32)
//! with the network config as JSON in the metadata (`policy_config`) and a format tag;
//! [`FrontierPolicy::load`] reads that, and also a PPO training checkpoint whose
//! `extra.policy_config` is a [`FrontierPolicyConfig`] (`train frontier`'s `best.safetensors`).

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};

use crate::checkpoint::{Owned, f32s, prefixed_params, read_file, read_safetensors, write_tensors};
use crate::distributions::MASKED_LOGIT;
use crate::env::ActionSpace;
use crate::nets::init;
use crate::params::{load_named_params, named_params};
use crate::policy::{DistParams, Policy, PolicyOutput, RecurrentState};
use crate::{Error, Result};

/// Format tag of a weights-only frontier-policy file.
pub const FORMAT: &str = "fnav-frontier-policy-v1";

/// Shape of a [`FrontierPolicy`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrontierPolicyConfig {
    /// Canvas side of the flat observation the [`Policy`] impl reads (default: 40, FourRooms);
    /// [`FrontierPolicy::logits_any`] accepts any side.
    pub side: usize,
    /// Candidate rows in the flat observation = discrete actions (default: 32).
    pub max_candidates: usize,
    /// Map planes (default: 4, `fnav_tasks::frontier_task::MAP_CHANNELS`).
    pub map_channels: usize,
    /// Features per candidate (default: 16, `fnav_tasks::frontier_task::CAND_FEATURES`).
    pub cand_features: usize,
    /// Output channels of each 2x2 stride-2 conv layer (default: [16, 32, 32]).
    pub conv_channels: Vec<usize>,
    /// Width of the map embedding, the candidate MLP and the critic (default: 64).
    pub hidden: usize,
    /// Candidate features the network does not read (set to 0 at its input), for ablations:
    /// e.g. `[1]`, "this is nearest-frontier's pick" (default: none; feature 0, which tells
    /// real rows from padding, cannot be dropped).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ignore_features: Vec<usize>,
}

impl Default for FrontierPolicyConfig {
    fn default() -> Self {
        FrontierPolicyConfig {
            side: 40,
            max_candidates: 32,
            map_channels: 4,
            cand_features: 16,
            conv_channels: vec![16, 32, 32],
            hidden: 64,
            ignore_features: Vec::new(),
        }
    }
}

impl FrontierPolicyConfig {
    /// Length of one flat observation: `map_channels * side^2 + max_candidates * cand_features`.
    pub fn obs_dim(&self) -> usize {
        self.map_channels * self.side * self.side + self.max_candidates * self.cand_features
    }

    /// Checks the sizes.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: &str| Err(Error::Config(format!("frontier policy: {m}")));
        if self.side == 0 || self.max_candidates == 0 {
            return bad("side and max_candidates must be positive");
        }
        if self.map_channels == 0 || self.cand_features == 0 || self.hidden == 0 {
            return bad("map_channels, cand_features and hidden must be positive");
        }
        if self.conv_channels.is_empty() || self.conv_channels.contains(&0) {
            return bad("conv_channels must list at least one layer, none of width 0");
        }
        if let Some(f) = self
            .ignore_features
            .iter()
            .find(|&&f| f == 0 || f >= self.cand_features)
        {
            return bad(&format!(
                "ignore_features: {f} is not in 1..{} (feature 0 marks real rows)",
                self.cand_features
            ));
        }
        Ok(())
    }

    /// Builds the network on `device` with weights drawn from `seed` (orthogonal: gain sqrt(2)
    /// for hidden layers, 0.01 for the logit layer, 1 for the value; zero biases).
    pub fn init(&self, device: &Device, seed: u64) -> Result<FrontierPolicy> {
        self.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = std::f32::consts::SQRT_2;
        let h = self.hidden;
        let mut convs = Vec::new();
        let mut c_in = self.map_channels;
        for &c in &self.conv_channels {
            convs.push(init::linear(4 * c_in, c, g, &mut rng, device));
            c_in = c;
        }
        let mut cand_map = init::linear(h, h, g, &mut rng, device);
        cand_map.bias = None;
        let mut cand_ctx = init::linear(h, h, g, &mut rng, device);
        cand_ctx.bias = None;
        Ok(FrontierPolicy {
            convs,
            map_fc: init::linear(2 * c_in, h, g, &mut rng, device),
            cand_in: init::linear(self.cand_features, h, g, &mut rng, device),
            cand_map,
            cand_hidden: init::linear(h, h, g, &mut rng, device),
            cand_ctx,
            cand_out: init::linear(h, 1, 0.01, &mut rng, device),
            critic_hidden: init::linear(3 * h, h, g, &mut rng, device),
            critic_out: init::linear(h, 1, 1.0, &mut rng, device),
            config: self.clone(),
        })
    }
}

/// Conv map embedding + shared per-candidate scorer + critic; see the module docs.
#[derive(Module, Debug)]
pub struct FrontierPolicy {
    /// 2x2 stride-2 conv layers as patch-to-filter matrices `[4 * c_in, c_out]` (patch
    /// entries ordered row, column, channel), each followed by a ReLU.
    pub convs: Vec<Linear>,
    /// `[avg-pool, max-pool]` of the last conv layer to the map embedding.
    pub map_fc: Linear,
    /// Candidate features to the candidate hidden layer.
    pub cand_in: Linear,
    /// Map embedding to the candidate hidden layer (no bias: `cand_in` has one).
    pub cand_map: Linear,
    /// Candidate second hidden layer.
    pub cand_hidden: Linear,
    /// Candidate context (masked mean over candidates) to the second layer (no bias).
    pub cand_ctx: Linear,
    /// One logit per candidate.
    pub cand_out: Linear,
    /// Critic hidden layer over `[map, mean, max]`.
    pub critic_hidden: Linear,
    /// The value.
    pub critic_out: Linear,
    /// The shape it was built with.
    #[module(skip)]
    pub config: FrontierPolicyConfig,
}

/// The order of a canvas's cells in which `layers` 2x2 stride-2 convolutions are each a
/// reshape: the final `H_L x W_L` grid row-major (so pooling sums in the usual order), each of
/// its cells' `2^L x 2^L` block in Morton order with the row bit first at every level (so a
/// patch's four cells come as `(0,0), (0,1), (1,0), (1,1)`, the patch layout of the weights).
///
/// Odd sides: a plain layer pads its odd input with one zero row or column, so the grid at
/// level `l` is `ceil(H_{l-1} / 2)`. Here the canvas is padded once to `H_L 2^L`; padding cells
/// read zeros at the input, and `keep` zeroes a layer's outputs that fall outside its grid,
/// which is exactly the zero padding the next layer would have added. The final grid has no
/// padding, so pooling sees the same cells.
struct PatchOrder {
    /// Input cell (`x * w + y`, or `h * w` for a padding cell) of each position.
    cells: Vec<usize>,
    /// Per layer: 1 for the outputs inside the layer's grid, 0 outside (`None`: all inside).
    keep: Vec<Option<Vec<f32>>>,
}

impl PatchOrder {
    fn new(h: usize, w: usize, layers: usize) -> Self {
        // Grid sizes per level, 0 = the input.
        let mut sizes = vec![(h, w)];
        for _ in 0..layers {
            let (a, b) = *sizes.last().expect("level 0");
            sizes.push((a.div_ceil(2), b.div_ceil(2)));
        }
        let (hl, wl) = sizes[layers];
        let block = 1usize << layers;
        // Position `p` at `level` -> its (row, col) in that level's padded grid: the final
        // grid's block `p / 4^d` (row-major), then `d = layers - level` Morton digits.
        let at = |p: usize, level: usize| -> (usize, usize) {
            let d = layers - level;
            let (blk, m) = (p >> (2 * d), p & ((1usize << (2 * d)) - 1));
            let (mut r, mut c) = (blk / wl, blk % wl);
            for i in (0..d).rev() {
                let digit = (m >> (2 * i)) & 3;
                r = 2 * r + (digit >> 1);
                c = 2 * c + (digit & 1);
            }
            (r, c)
        };
        let total = hl * wl * block * block;
        let cells = (0..total)
            .map(|p| {
                let (r, c) = at(p, 0);
                if r < h && c < w { r * w + c } else { h * w }
            })
            .collect();
        let keep = (1..=layers)
            .map(|level| {
                let (gh, gw) = sizes[level];
                let n = total >> (2 * level);
                let k: Vec<f32> = (0..n)
                    .map(|p| {
                        let (r, c) = at(p, level);
                        (r < gh && c < gw) as u8 as f32
                    })
                    .collect();
                k.contains(&0.0).then_some(k)
            })
            .collect();
        PatchOrder { cells, keep }
    }
}

impl FrontierPolicy {
    /// The shape it was built with.
    pub fn config(&self) -> &FrontierPolicyConfig {
        &self.config
    }

    /// The same policy reading rows of `width >= cand_features` values whose first
    /// `cand_features` are the rows it was trained on: the first layer gets zero weights for
    /// the new columns, so its logits and values do not depend on them (until training moves
    /// those weights). Why: a feature block appended to the rows (the coarse view after the
    /// candidate view) can start from a trained policy instead of a fresh network.
    pub fn with_wider_rows(mut self, width: usize) -> Result<FrontierPolicy> {
        let old = self.config.cand_features;
        if width < old {
            return Err(Error::Config(format!(
                "frontier policy: cannot narrow its rows from {old} to {width} features"
            )));
        }
        if width > old {
            let w = self.cand_in.weight.val(); // [old, hidden]
            let device = w.device();
            let pad = Tensor::zeros([width - old, self.config.hidden], &device);
            // Through the host, so the new weight is a leaf of its own (autodiff backends
            // refuse to track a tensor computed from another).
            let data = Tensor::cat(vec![w, pad], 0).into_data();
            self.cand_in.weight = Param::from_tensor(Tensor::from_data(data, &device));
            self.config.cand_features = width;
        }
        Ok(self)
    }

    /// Map embedding `[B, hidden]` of map planes `[B, C, S, S]`, any `S`.
    ///
    /// The cells are put once, at the input, in [`PatchOrder`]: an order in which every 2x2
    /// stride-2 patch of every layer is four consecutive rows, so each layer is a reshape and
    /// one matrix product. Patchifying each layer's activations with a six-dimensional
    /// permute instead (the same products) cost a copy forward and another backward per layer:
    /// burn's tiled copy, which those permutes ran through, was 20% of a `train frontier` PPO
    /// profile.
    fn embed_map(&self, map: Tensor<4>) -> Tensor<2> {
        let [b, c, h, w] = map.dims();
        let device = map.device();
        let order = PatchOrder::new(h, w, self.convs.len());
        // Channels last, one zero cell appended for the padding to read.
        let cells = map.permute([0, 2, 3, 1]).reshape([b, h * w, c]);
        let cells = Tensor::cat(vec![cells, Tensor::zeros([b, 1, c], &device)], 1);
        let idx: Vec<i64> = order.cells.iter().map(|&k| k as i64).collect();
        let n = idx.len();
        let x = cells.select(1, Tensor::from_data(TensorData::new(idx, [n]), &device));
        self.embed_cells(x, &order)
    }

    /// The map embedding of cells already in `order` (`[B, positions, C]`, padding zero).
    fn embed_cells(&self, x: Tensor<3>, order: &PatchOrder) -> Tensor<2> {
        let device = x.device();
        let mut x = x;
        for (layer, conv) in self.convs.iter().enumerate() {
            let [b, n, c] = x.dims();
            let out = conv.weight.dims()[1];
            x = relu(conv.forward(x.reshape([b * n / 4, 4 * c]))).reshape([b, n / 4, out]);
            if let Some(keep) = &order.keep[layer] {
                let keep = Tensor::<1>::from_floats(keep.as_slice(), &device);
                x = x * keep.reshape([1, n / 4, 1]);
            }
        }
        let [b, _, c] = x.dims();
        let avg = x.clone().mean_dim(1).reshape([b, c]);
        let max = x.max_dim(1).reshape([b, c]);
        relu(self.map_fc.forward(Tensor::cat(vec![avg, max], 1)))
    }

    /// Logits `[B, K]` and values `[B]` for map planes `[B, C, S, S]` and candidate rows
    /// `[B, K, F]`, any `S` and `K`; rows whose feature 0 is below 0.5 are masked.
    pub fn logits_and_value(&self, map: Tensor<4>, cands: Tensor<3>) -> (Tensor<2>, Tensor<1>) {
        self.head(self.embed_map(map), cands)
    }

    /// Logits and values from the map embedding `emb` `[B, hidden]` and candidate rows.
    fn head(&self, emb: Tensor<2>, cands: Tensor<3>) -> (Tensor<2>, Tensor<1>) {
        let [b, k, f] = cands.dims();
        let h = self.config.hidden;
        let valid = cands.clone().narrow(2, 0, 1).greater_elem(0.5); // [B, K, 1]
        let valid_f = valid.clone().float();
        let count = valid_f.clone().sum_dim(1).clamp_min(1.0); // [B, 1, 1]

        let read = if self.config.ignore_features.is_empty() {
            cands
        } else {
            let keep: Vec<f32> = (0..f)
                .map(|i| (!self.config.ignore_features.contains(&i)) as u8 as f32)
                .collect();
            let keep =
                Tensor::<1>::from_floats(keep.as_slice(), &cands.device()).reshape([1, 1, f]);
            cands * keep
        };
        let hc = self
            .cand_in
            .forward(read.reshape([b * k, f]))
            .reshape([b, k, h]);
        let hm = self.cand_map.forward(emb.clone()).reshape([b, 1, h]);
        let h1 = relu(hc + hm); // [B, K, H]
        let h1_masked = h1.clone() * valid_f.clone();
        let mean = h1_masked.clone().sum_dim(1) / count; // [B, 1, H]
        let ctx = self
            .cand_ctx
            .forward(mean.clone().reshape([b, h]))
            .reshape([b, 1, h]);
        let h2 = relu(
            self.cand_hidden
                .forward(h1.reshape([b * k, h]))
                .reshape([b, k, h])
                + ctx,
        );
        let logits = self
            .cand_out
            .forward(h2.reshape([b * k, h]))
            .reshape([b, k]);
        let logits = logits.mask_fill(valid.reshape([b, k]).bool_not(), MASKED_LOGIT);

        // h1 >= 0 (ReLU), so zeroing missing rows leaves the max over real ones (0 if none).
        let max = h1_masked.max_dim(1).reshape([b, h]);
        let critic_in = Tensor::cat(vec![emb, mean.reshape([b, h]), max], 1);
        let value = self
            .critic_out
            .forward(relu(self.critic_hidden.forward(critic_in)))
            .reshape([b]);
        (logits, value)
    }

    /// Logits `[B, K]` for map planes `[B, C, S, S]` and candidate rows `[B, K, F]`, any side
    /// `S` and any number of candidates `K` (the transfer entry point: explorers on other
    /// layouts call this). Missing candidates (feature 0 below 0.5) get [`MASKED_LOGIT`].
    pub fn logits_any(&self, map: Tensor<4>, cands: Tensor<3>) -> Tensor<2> {
        self.logits_and_value(map, cands).0
    }

    /// The map cells in [`PatchOrder`] (`[N, positions, C]`) and the candidate rows of flat
    /// observations `[N, obs_dim]`, laid out on the host in one pass. Observations carry no
    /// gradient, and the tensor route (slice, permute, pad, gather) copied the map four
    /// times, the largest tensor of a training step. `None` if the data cannot be read as
    /// f32 (the tensor route then runs).
    fn host_inputs(
        &self,
        data: &TensorData,
        n: usize,
        dim: usize,
        device: &Device,
    ) -> Option<(Tensor<3>, PatchOrder, Tensor<3>)> {
        let c = &self.config;
        let v = data.as_slice::<f32>().ok()?;
        let (side, ch) = (c.side, c.map_channels);
        let plane = side * side;
        let order = PatchOrder::new(side, side, self.convs.len());
        let np = order.cells.len();
        let mut cells = vec![0.0f32; n * np * ch];
        let cand_len = c.max_candidates * c.cand_features;
        let mut cands = Vec::with_capacity(n * cand_len);
        for (frame, out) in v.chunks_exact(dim).zip(cells.chunks_exact_mut(np * ch)) {
            for k in 0..ch {
                let src = &frame[k * plane..(k + 1) * plane];
                for (p, &cell) in order.cells.iter().enumerate() {
                    if cell < plane {
                        out[p * ch + k] = src[cell];
                    }
                }
            }
            cands.extend_from_slice(&frame[ch * plane..ch * plane + cand_len]);
        }
        Some((
            Tensor::from_data(TensorData::new(cells, [n, np, ch]), device),
            order,
            Tensor::from_data(
                TensorData::new(cands, [n, c.max_candidates, c.cand_features]),
                device,
            ),
        ))
    }

    /// Splits flat observations `[N, obs_dim]` into map planes and candidate rows.
    fn split(&self, flat: Tensor<2>) -> (Tensor<4>, Tensor<3>) {
        let c = &self.config;
        let [n, _] = flat.dims();
        let map_len = c.map_channels * c.side * c.side;
        let map = flat
            .clone()
            .narrow(1, 0, map_len)
            .reshape([n, c.map_channels, c.side, c.side]);
        let cands = flat
            .narrow(1, map_len, c.max_candidates * c.cand_features)
            .reshape([n, c.max_candidates, c.cand_features]);
        (map, cands)
    }

    /// Writes the weights alone to `path` (atomically): `policy.<path>` f32 tensors, metadata
    /// `format`, `policy_config` (JSON) and `extra.<key>` for each of `extra` (e.g. the task
    /// config and how the weights were made).
    pub fn save(&self, path: &Path, extra: &BTreeMap<String, String>) -> Result<()> {
        let problem = |p: String| Error::Checkpoint {
            path: path.to_path_buf(),
            problem: p,
        };
        let tensors: Vec<Owned> = named_params(self)
            .into_iter()
            .map(|p| f32s(format!("policy.{}", p.name), p.shape, &p.values))
            .collect();
        let mut meta = HashMap::new();
        meta.insert("format".to_string(), FORMAT.to_string());
        let cfg = serde_json::to_string(&self.config)
            .map_err(|e| problem(format!("cannot encode the config: {e}")))?;
        meta.insert("policy_config".to_string(), cfg);
        for (k, v) in extra {
            meta.insert(format!("extra.{k}"), v.clone());
        }
        write_tensors(path, &tensors, meta)
    }

    /// Loads a file written by [`save`](FrontierPolicy::save), or a PPO training checkpoint
    /// whose `extra.policy_config` is a frontier-policy config; errors name the file and say
    /// what is wrong (unreadable, another format, a config that does not parse, weights that do
    /// not fit the config).
    pub fn load(path: &Path, device: &Device) -> Result<FrontierPolicy> {
        Ok(Self::load_with_extras(path, device)?.0)
    }

    /// Like [`load`](FrontierPolicy::load), and also returns the file's `extra.*` metadata
    /// (keys without the prefix).
    pub fn load_with_extras(
        path: &Path,
        device: &Device,
    ) -> Result<(FrontierPolicy, BTreeMap<String, String>)> {
        let problem = |p: String| Error::Checkpoint {
            path: path.to_path_buf(),
            problem: p,
        };
        let bytes = read_file(path)?;
        let (tensors, meta) = read_safetensors(path, &bytes)?;
        let config_json = match meta.get("format").map(String::as_str) {
            Some(FORMAT) => meta.get("policy_config"),
            Some(crate::checkpoint::FORMAT) => meta.get("extra.policy_config"),
            Some(other) => {
                return Err(problem(format!(
                    "format `{other}`: not a frontier-policy file"
                )));
            }
            None => return Err(problem("no format tag: not a frontier-policy file".into())),
        }
        .ok_or_else(|| problem("no policy_config in the metadata".into()))?;
        let config: FrontierPolicyConfig = serde_json::from_str(config_json).map_err(|e| {
            problem(format!(
                "policy_config is not a frontier-policy config: {e}"
            ))
        })?;
        let net = config
            .init(device, 0)
            .map_err(|e| problem(format!("policy_config: {e}")))?;
        let params = prefixed_params(path, &tensors, "policy.")?;
        if params.is_empty() {
            return Err(problem("it holds no network parameters".into()));
        }
        let net = load_named_params(net, params).map_err(problem)?;
        let extras = meta
            .iter()
            .filter_map(|(k, v)| k.strip_prefix("extra.").map(|k| (k.to_string(), v.clone())))
            .collect();
        Ok((net, extras))
    }
}

/// Whether `path` is a frontier-policy file (a [`FrontierPolicy::save`] file, or a training
/// checkpoint whose `extra.task` is `frontier`), from its header alone; false for anything
/// unreadable, so callers can dispatch on it and let the real loader report errors.
pub fn is_frontier_file(path: &Path) -> bool {
    let Ok(bytes) = std::fs::read(path) else {
        return false;
    };
    let Ok((_, header)) = SafeTensors::read_metadata(&bytes) else {
        return false;
    };
    let meta = header.metadata().clone().unwrap_or_default();
    meta.get("format").map(String::as_str) == Some(FORMAT)
        || meta.get("extra.task").map(String::as_str) == Some("frontier")
}

impl Policy for FrontierPolicy {
    fn obs_dim(&self) -> usize {
        self.config.obs_dim()
    }

    fn action_space(&self) -> ActionSpace {
        ActionSpace::Discrete {
            n: self.config.max_candidates,
        }
    }

    fn forward(
        &self,
        obs: Tensor<3>,
        _starts: Tensor<2>,
        _state: Option<RecurrentState>,
    ) -> PolicyOutput {
        let [batch, time, dim] = obs.dims();
        let flat = obs.reshape([batch * time, dim]);
        let device = flat.device();
        // Consumed, not cloned: the only handle on its buffer, so reading it copies nothing.
        let data = flat.into_data();
        let (logits, value) = match self.host_inputs(&data, batch * time, dim, &device) {
            Some((cells, order, cands)) => self.head(self.embed_cells(cells, &order), cands),
            None => {
                let flat = Tensor::<2>::from_data(data, &device);
                let (map, cands) = self.split(flat);
                self.logits_and_value(map, cands)
            }
        };
        PolicyOutput {
            dist: DistParams::Categorical { logits },
            value,
            state: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributions::{categorical_argmax, sample_categorical};
    use burn::tensor::{Distribution, TensorData};

    fn small() -> FrontierPolicyConfig {
        FrontierPolicyConfig {
            side: 9,
            max_candidates: 5,
            hidden: 16,
            conv_channels: vec![8, 8],
            ..Default::default()
        }
    }

    /// Random observation with `count` real candidates (feature 0 = 1, the rest random).
    fn obs(cfg: &FrontierPolicyConfig, n: usize, count: usize, seed: u64) -> Vec<f32> {
        use rand::Rng;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let map_len = cfg.map_channels * cfg.side * cfg.side;
        let mut out = vec![0.0f32; n * cfg.obs_dim()];
        for o in out.chunks_mut(cfg.obs_dim()) {
            for v in &mut o[..map_len] {
                *v = (rng.random::<f32>() < 0.3) as u8 as f32;
            }
            for k in 0..count {
                let row = &mut o[map_len + k * cfg.cand_features..][..cfg.cand_features];
                row[0] = 1.0;
                for v in &mut row[1..] {
                    *v = rng.random::<f32>() * 4.0 - 2.0;
                }
            }
        }
        out
    }

    fn logits_of(net: &FrontierPolicy, o: &[f32], n: usize) -> Vec<f32> {
        let dev = crate::default_device();
        let d = net.obs_dim();
        let t = Tensor::<3>::from_data(TensorData::new(o.to_vec(), [n, 1, d]), &dev);
        let out = net.forward(t, Tensor::zeros([n, 1], &dev), None);
        let DistParams::Categorical { logits } = out.dist else {
            panic!("categorical")
        };
        logits.into_data().try_to_vec::<f32>().unwrap()
    }

    /// The map embedding as each layer's six-dimensional permute computes it (the layout
    /// `embed_map` replaced), with one zero row or column padded where a layer's input is odd.
    fn embed_by_permutes(net: &FrontierPolicy, map: Tensor<4>) -> Tensor<2> {
        // Channels last: [B, S, S, C].
        let mut x = map.permute([0, 2, 3, 1]);
        for conv in &net.convs {
            let [b, h, w, c] = x.dims();
            if h % 2 == 1 {
                let pad = Tensor::zeros([b, 1, w, c], &x.device());
                x = Tensor::cat(vec![x, pad], 1);
            }
            if w % 2 == 1 {
                let pad = Tensor::zeros([b, h + h % 2, 1, c], &x.device());
                x = Tensor::cat(vec![x, pad], 2);
            }
            let (ho, wo) = (h.div_ceil(2), w.div_ceil(2));
            let patches = x
                .reshape([b, ho, 2, wo, 2, c])
                .permute([0, 1, 3, 2, 4, 5])
                .reshape([b * ho * wo, 4 * c]);
            let out = conv.weight.dims()[1];
            x = relu(conv.forward(patches)).reshape([b, ho, wo, out]);
        }
        let [b, h, w, c] = x.dims();
        let flat = x.reshape([b, h * w, c]);
        let avg = flat.clone().mean_dim(1).reshape([b, c]);
        let max = flat.max_dim(1).reshape([b, c]);
        relu(net.map_fc.forward(Tensor::cat(vec![avg, max], 1)))
    }

    /// `forward` lays the observation out on the host; the tensor route of `logits_and_value`
    /// must give the same logits and values (odd side, two layers, padding at both).
    #[test]
    fn host_layout_and_tensor_route_agree() {
        let dev = crate::default_device();
        let cfg = small();
        let net = cfg
            .init(&dev, 5)
            .unwrap()
            .map(&mut Jitter(ChaCha8Rng::seed_from_u64(8)));
        let n = 3;
        let o = obs(&cfg, n, 4, 2);
        let t = Tensor::<3>::from_data(TensorData::new(o.clone(), [n, 1, cfg.obs_dim()]), &dev);
        let out = net.forward(t, Tensor::zeros([n, 1], &dev), None);
        let DistParams::Categorical { logits } = out.dist else {
            panic!("categorical")
        };
        let flat = Tensor::<2>::from_data(TensorData::new(o, [n, cfg.obs_dim()]), &dev);
        let (map, cands) = net.split(flat);
        let (l2, v2) = net.logits_and_value(map, cands);
        let host = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().unwrap();
        let close = |a: Vec<f32>, b: Vec<f32>| {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-6 * y.abs().max(1.0), "{x} against {y}");
            }
        };
        close(host(logits), host(l2));
        close(
            out.value.into_data().try_to_vec::<f32>().unwrap(),
            v2.into_data().try_to_vec::<f32>().unwrap(),
        );
    }

    /// Adds uniform noise in [-0.5, 0.5) to every parameter.
    struct Jitter(ChaCha8Rng);

    impl burn::module::ModuleMapper for Jitter {
        fn map_float<const D: usize>(
            &mut self,
            param: burn::module::Param<Tensor<D>>,
        ) -> burn::module::Param<Tensor<D>> {
            use rand::Rng;
            param.map(|t| {
                let dims = t.dims();
                let noise: Vec<f32> = (0..dims.iter().product::<usize>())
                    .map(|_| self.0.random::<f32>() - 0.5)
                    .collect();
                let device = t.device();
                t + Tensor::from_data(TensorData::new(noise, dims), &device)
            })
        }
    }

    /// The patch order gives the embedding the per-layer permutes give, on even, odd and
    /// mixed sides with one to four layers (padding at every level), and on non-square maps.
    #[test]
    fn the_patch_order_embeds_as_per_layer_permutes() {
        use rand::Rng;
        let dev = crate::default_device();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for layers in 1..=4 {
            let net = FrontierPolicyConfig {
                side: 8,
                hidden: 8,
                conv_channels: (0..layers).map(|l| 3 + l).collect(),
                ..Default::default()
            }
            .init(&dev, layers as u64)
            .unwrap()
            // Non-zero biases: a padding patch's output relu(b) must be zeroed, as the
            // permutes' zero padding is (zero biases would hide a missing mask).
            .map(&mut Jitter(ChaCha8Rng::seed_from_u64(layers as u64)));
            for (h, w) in [
                (40, 40),
                (25, 25),
                (13, 13),
                (7, 9),
                (1, 1),
                (2, 5),
                (19, 6),
            ] {
                let c = net.config.map_channels;
                let v: Vec<f32> = (0..2 * c * h * w)
                    .map(|_| (rng.random::<f32>() < 0.4) as u8 as f32 * rng.random::<f32>())
                    .collect();
                let map = Tensor::<4>::from_data(TensorData::new(v, [2, c, h, w]), &dev);
                let got = net
                    .embed_map(map.clone())
                    .into_data()
                    .try_to_vec::<f32>()
                    .unwrap();
                let want = embed_by_permutes(&net, map)
                    .into_data()
                    .try_to_vec::<f32>()
                    .unwrap();
                for (a, b) in got.iter().zip(&want) {
                    assert!(
                        (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                        "{layers} layers, {h}x{w}: {a} against {b}"
                    );
                }
                assert!(
                    want.iter().any(|&x| x != 0.0),
                    "{layers} layers, {h}x{w}: all zero"
                );
            }
        }
    }

    /// `ignore_features = [1]`: changing feature 1 of every row leaves the logits as they
    /// are; the same weights without the mask read it (the logits change); the config
    /// round-trips and feature 0 cannot be dropped.
    #[test]
    fn ignored_features_are_not_read() {
        let dev = crate::default_device();
        let cfg = FrontierPolicyConfig {
            ignore_features: vec![1],
            ..small()
        };
        cfg.validate().unwrap();
        let net = cfg.init(&dev, 3).unwrap();
        let mut full = net.clone();
        full.config.ignore_features.clear();
        let o = obs(&cfg, 2, 4, 1);
        let mut o2 = o.clone();
        let map_len = cfg.map_channels * cfg.side * cfg.side;
        for n in 0..2 {
            for k in 0..4 {
                o2[n * cfg.obs_dim() + map_len + k * cfg.cand_features + 1] += 3.0;
            }
        }
        assert_eq!(logits_of(&net, &o, 2), logits_of(&net, &o2, 2));
        assert_ne!(logits_of(&full, &o, 2), logits_of(&full, &o2, 2));
        let json = serde_json::to_string(&cfg).unwrap();
        assert_eq!(
            serde_json::from_str::<FrontierPolicyConfig>(&json).unwrap(),
            cfg
        );
        assert!(
            !serde_json::to_string(&small())
                .unwrap()
                .contains("ignore_features")
        );
        for bad in [vec![0], vec![16]] {
            let c = FrontierPolicyConfig {
                ignore_features: bad,
                ..small()
            };
            assert!(c.validate().is_err());
        }
    }

    /// A policy widened to more columns scores rows with anything in the new columns as the
    /// original scores their first columns; it is refused a narrower width.
    #[test]
    fn wider_rows_start_at_the_same_policy() {
        let dev = crate::default_device();
        let cfg = small();
        let net = cfg.init(&dev, 4).unwrap();
        let wide = net.clone().with_wider_rows(cfg.cand_features + 7).unwrap();
        let wcfg = wide.config().clone();
        assert_eq!(wcfg.cand_features, cfg.cand_features + 7);
        let o = obs(&cfg, 3, 4, 2);
        let mut w = obs(&wcfg, 3, 4, 9); // random in every column, real rows as in `o`
        let (map_len, f) = (cfg.map_channels * cfg.side * cfg.side, cfg.cand_features);
        for n in 0..3 {
            let (src, dst) = (&o[n * cfg.obs_dim()..], n * wcfg.obs_dim());
            w[dst..dst + map_len].copy_from_slice(&src[..map_len]);
            for k in 0..cfg.max_candidates {
                let row = dst + map_len + k * wcfg.cand_features;
                w[row..row + f].copy_from_slice(&src[map_len + k * f..][..f]);
                if k >= 4 {
                    w[row..row + wcfg.cand_features].fill(0.0);
                }
            }
        }
        let (a, b) = (logits_of(&net, &o, 3), logits_of(&wide, &w, 3));
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| (x - y).abs() <= 1e-5 * (1.0 + x.abs())),
            "{a:?} {b:?}"
        );
        // The new columns matter once their weights move: a fresh network of the wide shape
        // reads them.
        let fresh = wcfg.init(&dev, 4).unwrap();
        let mut w2 = w.clone();
        w2[map_len + f] += 3.0;
        assert_ne!(logits_of(&fresh, &w, 3), logits_of(&fresh, &w2, 3));
        assert_eq!(logits_of(&wide, &w, 3), logits_of(&wide, &w2, 3));
        assert!(net.with_wider_rows(cfg.cand_features - 1).is_err());
    }

    #[test]
    fn shapes_any_side_any_k_and_seeded_init() {
        let dev = crate::default_device();
        let cfg = small();
        let a = cfg.init(&dev, 3).unwrap();
        let b = cfg.init(&dev, 3).unwrap();
        let c = cfg.init(&dev, 4).unwrap();
        let o = obs(&cfg, 2, 3, 0);
        assert_eq!(logits_of(&a, &o, 2), logits_of(&b, &o, 2));
        assert_ne!(logits_of(&a, &o, 2), logits_of(&c, &o, 2));
        assert_eq!(logits_of(&a, &o, 2).len(), 2 * 5);
        // Other canvas sides and candidate counts through logits_any.
        for (s, k) in [(1, 1), (16, 7), (40, 32), (23, 2)] {
            let map = Tensor::<4>::random([3, 4, s, s], Distribution::Default, &dev);
            let cands = Tensor::<3>::ones([3, k, 16], &dev);
            assert_eq!(a.logits_any(map, cands).dims(), [3, k]);
        }
        assert!(
            FrontierPolicyConfig {
                conv_channels: vec![],
                ..Default::default()
            }
            .validate()
            .is_err()
        );
    }

    /// Logits of real candidates do not depend on the garbage in missing rows' other features
    /// once feature 0 says "missing", and a missing candidate is never picked.
    #[test]
    fn missing_candidates_are_masked_even_against_huge_logits() {
        let dev = crate::default_device();
        let cfg = small();
        let mut net = cfg.init(&dev, 1).unwrap();
        // Make the logit layer huge and positive in a feature that only missing rows carry.
        let w = vec![1.0e6f32; cfg.hidden];
        net.cand_out.weight =
            burn::module::Param::from_data(TensorData::new(w, [cfg.hidden, 1]), &dev);
        let map_len = cfg.map_channels * cfg.side * cfg.side;
        let mut o = obs(&cfg, 4, 2, 7);
        for (i, row) in o.chunks_mut(cfg.obs_dim()).enumerate() {
            // Missing rows 2..5 with large features (feature 0 stays 0).
            for k in 2..5 {
                let r = &mut row[map_len + k * cfg.cand_features..][..cfg.cand_features];
                for v in &mut r[1..] {
                    *v = 50.0 + i as f32;
                }
            }
        }
        let logits = logits_of(&net, &o, 4);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for i in 0..4 {
            let row = &logits[i * 5..(i + 1) * 5];
            for &l in &row[2..] {
                assert_eq!(l, MASKED_LOGIT);
            }
            assert!(categorical_argmax(row, None).0 < 2, "{row:?}");
            for _ in 0..200 {
                assert!(sample_categorical(row, None, &mut rng).0 < 2);
            }
        }
    }

    #[test]
    fn save_load_round_trip_and_clear_errors() {
        let dev = crate::default_device();
        let dir = tempfile::tempdir().unwrap();
        let cfg = small();
        let net = cfg.init(&dev, 5).unwrap();
        let path = dir.path().join("p.safetensors");
        let mut extra = BTreeMap::new();
        extra.insert("made_by".to_string(), "test".to_string());
        net.save(&path, &extra).unwrap();
        let (back, ex) = FrontierPolicy::load_with_extras(&path, &dev).unwrap();
        assert_eq!(back.config(), &cfg);
        assert_eq!(ex.get("made_by").map(String::as_str), Some("test"));
        let o = obs(&cfg, 2, 4, 1);
        assert_eq!(logits_of(&net, &o, 2), logits_of(&back, &o, 2));

        // Corrupt, truncated and mismatched files name the file.
        let bad = dir.path().join("bad.safetensors");
        std::fs::write(&bad, b"not a safetensors file").unwrap();
        let e = FrontierPolicy::load(&bad, &dev).unwrap_err().to_string();
        assert!(
            e.contains("bad.safetensors") && e.contains("safetensors"),
            "{e}"
        );
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
        let e = FrontierPolicy::load(&bad, &dev).unwrap_err().to_string();
        assert!(e.contains("bad.safetensors"), "{e}");
        // Weights of another shape under this config.
        let other = FrontierPolicyConfig {
            hidden: 8,
            ..small()
        }
        .init(&dev, 0)
        .unwrap();
        let mismatched = dir.path().join("mismatch.safetensors");
        other.save(&mismatched, &BTreeMap::new()).unwrap();
        let mut text = std::fs::read(&mismatched).unwrap();
        // Rewrite the metadata's hidden width (same length) so config and weights disagree.
        let pat = b"\\\"hidden\\\":8";
        let at = text
            .windows(pat.len())
            .position(|w| w == pat)
            .expect("hidden width in the metadata");
        text[at + pat.len() - 1] = b'9';
        std::fs::write(&mismatched, &text).unwrap();
        let e = FrontierPolicy::load(&mismatched, &dev)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mismatch.safetensors") && e.contains("shape"),
            "{e}"
        );
        let e = FrontierPolicy::load(&dir.path().join("none.safetensors"), &dev)
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.safetensors"), "{e}");
    }
}
