//! A hand-written forward pass of the frontier-selection policy (`fnav-learning`'s
//! `FrontierPolicy`) for acting (logits only, no critic, no
//! autodiff), the hot loop of `explore --explorer learned-frontier`: the burn forward at batch
//! 1 spent about 0.15 ms per decision in tensor bookkeeping (copies, layout changes,
//! allocation) around 0.6 M multiply-adds, most of which multiply zeros.
//!
//! What it skips, exactly (it computes the same function as `fnav-learning`'s
//! `FrontierPolicy::logits_any`, up to the rounding of a different summation order):
//!
//! - **Background regions.** The input cells that hold the `background` vector (the planes of
//!   an unseen cell, most of any canvas early in an episode and all of the canvas margin) give
//!   every conv layer one fixed output wherever its whole 2x2 receptive field is background;
//!   that output is computed once, when the kernel is built, and copied. Padding cells (an odd
//!   side) are zeros, not background, as in the network.
//! - **Zero inputs.** A dense layer adds `x_i * W_i` only for non-zero `x_i`: the map planes
//!   are one-hot and ReLU outputs are about half zeros, and a skipped term adds exactly zero.
//! - **Padding candidates.** Only rows whose feature 0 is at least 0.5 are scored (the network
//!   masks the others with [`MASKED_LOGIT`], which is what they get here).
//!
//! Everything runs on flat `Vec<f32>` scratch owned by the kernel: no allocation per decision
//! once the largest canvas has been seen.

use crate::dense::{Dense, Scratch, dispatch, relu};
use crate::params::{Params, Result};
use crate::{CHECKPOINT_FORMAT, FRONTIER_FORMAT, MASKED_LOGIT};

/// Which input cells may differ from the last call's (the embedding is recomputed only where
/// they do).
#[derive(Clone, Copy, Debug)]
pub enum Changes<'a> {
    /// Unknown: the kernel compares the planes with its copy of the last ones.
    Compare,
    /// Exactly these cells (canvas indices, repeats allowed) may differ; the caller
    /// guarantees every other cell is as in the last call (e.g.
    /// `fnav_tasks::frontier_task::MapPlanes`). No canvas-wide pass runs.
    Listed(&'a [u32]),
    /// Everything may differ: the embedding is recomputed whole.
    All,
}

/// One conv layer's output kept between calls.
#[derive(Clone, Debug, Default)]
struct LayerCache {
    act: Vec<f32>,
    /// 1 where the output is the background output.
    bg: Vec<u8>,
    /// Marks of the cells already on this call's changed list.
    marked: Vec<u8>,
}

/// The acting forward pass of a frontier-selection policy (see the module docs).
#[derive(Clone, Debug)]
pub struct FrontierInference {
    convs: Vec<Dense>,
    /// Each conv layer's output where its receptive field is all background.
    bg_out: Vec<Vec<f32>>,
    background: Vec<f32>,
    map_fc: Dense,
    cand_in: Dense,
    cand_map: Dense,
    cand_hidden: Dense,
    cand_ctx: Dense,
    cand_out: Dense,
    /// The critic (`critic_hidden`, `critic_out`) where the weights hold it: PPO rollouts
    /// need values, explorers do not.
    critic: Option<(Dense, Dense)>,
    /// Per candidate feature: read (true) or ignored (the config's `ignore_features`).
    keep: Vec<bool>,
    map_channels: usize,
    cand_features: usize,
    hidden: usize,
    /// The last input (its side, and planes): cells equal to it are not recomputed.
    prev_side: usize,
    prev_planes: Vec<f32>,
    /// Whether `prev_planes` holds the last input (not after a [`Changes::Listed`] call).
    prev_valid: bool,
    /// Which input cells are background, and which differ from the last input (0 or 1:
    /// bytes vectorise where `bool`s did not).
    in_bg: Vec<u8>,
    in_dirty: Vec<u8>,
    /// The changed cells of the layer input being read, and those of its output.
    dirty_in: Vec<u32>,
    dirty_out: Vec<u32>,
    /// Each conv layer's output as of the last call (channels last), with its background
    /// and changed flags per cell.
    layers: Vec<LayerCache>,
    // Scratch.
    patch: Vec<f32>,
    h1: Vec<f32>,
    /// The critic's hidden layer.
    critic_act: Vec<f32>,
    nonzero: Scratch,
    tmp: Vec<f32>,
}

impl FrontierInference {
    /// The kernel of a frontier policy's weights (`convs.{i}`, `map_fc`, `cand_in`,
    /// `cand_map`, `cand_hidden`, `cand_ctx`, `cand_out`: the network's module paths) with
    /// candidate features `ignore_features` zeroed at the input (the config's ablation);
    /// `background` is the map-plane vector of the cells to skip (one value per map channel;
    /// any vector is correct, a common one is fast). Shapes are checked against each other.
    pub fn from_params(
        params: &Params,
        ignore_features: &[usize],
        background: &[f32],
    ) -> Result<FrontierInference> {
        let map_channels = background.len();
        if map_channels == 0 {
            return Err(params.error("the background names no map channel"));
        }
        let mut convs = Vec::new();
        let mut c_in = map_channels;
        while params
            .map
            .contains_key(&format!("convs.{}.weight", convs.len()))
        {
            let conv = params.dense(&format!("convs.{}", convs.len()), Some(4 * c_in))?;
            c_in = conv.d_out;
            convs.push(conv);
        }
        if convs.is_empty() {
            return Err(params.error("no conv layer (`convs.0.weight`)"));
        }
        let map_fc = params.dense("map_fc", Some(2 * c_in))?;
        let h = map_fc.d_out;
        let cand_in = params.dense("cand_in", None)?;
        let cand_features = cand_in.d_in();
        let cand_map = params.dense("cand_map", Some(h))?;
        let cand_hidden = params.dense("cand_hidden", Some(h))?;
        let cand_ctx = params.dense("cand_ctx", Some(h))?;
        let cand_out = params.dense("cand_out", Some(h))?;
        for (name, d) in [
            ("cand_in", &cand_in),
            ("cand_map", &cand_map),
            ("cand_hidden", &cand_hidden),
            ("cand_ctx", &cand_ctx),
        ] {
            if d.d_out != h {
                return Err(params.error(format!("`{name}` has {} outputs, not {h}", d.d_out)));
            }
        }
        if cand_out.d_out != 1 {
            return Err(params.error("`cand_out` must have one output"));
        }
        let critic = if params.map.contains_key("critic_hidden.weight") {
            let hidden = params.dense("critic_hidden", Some(3 * h))?;
            let out = params.dense("critic_out", Some(hidden.d_out))?;
            if out.d_out != 1 {
                return Err(params.error("`critic_out` must have one output"));
            }
            Some((hidden, out))
        } else {
            None
        };
        if let Some(f) = ignore_features
            .iter()
            .find(|&&f| f == 0 || f >= cand_features)
        {
            return Err(params.error(format!("ignore_features: {f} is not in 1..{cand_features}")));
        }
        let mut bg_out = Vec::with_capacity(convs.len());
        let mut prev = background.to_vec();
        let mut scratch = Scratch::default();
        for conv in &convs {
            let patch: Vec<f32> = (0..4).flat_map(|_| prev.iter().copied()).collect();
            let mut out = vec![0.0; conv.d_out];
            conv.forward(&patch, &mut out, &mut scratch);
            relu(&mut out);
            bg_out.push(out.clone());
            prev = out;
        }
        Ok(FrontierInference {
            convs,
            bg_out,
            background: background.to_vec(),
            map_fc,
            cand_in,
            cand_map,
            cand_hidden,
            cand_ctx,
            cand_out,
            critic,
            keep: (0..cand_features)
                .map(|f| !ignore_features.contains(&f))
                .collect(),
            map_channels,
            cand_features,
            hidden: h,
            prev_side: 0,
            prev_planes: Vec::new(),
            prev_valid: false,
            in_bg: Vec::new(),
            in_dirty: Vec::new(),
            dirty_in: Vec::new(),
            dirty_out: Vec::new(),
            layers: Vec::new(),
            patch: Vec::new(),
            h1: Vec::new(),
            critic_act: Vec::new(),
            nonzero: Scratch::default(),
            tmp: vec![0.0; 3 * h],
        })
    }

    /// Loads a frontier-policy file (`frontier-nav train frontier`'s `best_policy` or
    /// `best.safetensors`, e.g. `assets/frontier_policy.safetensors`) without burn: the
    /// weights under `policy.`, and from the config in the metadata the candidate rows per
    /// decision and the ignored features. Returns the kernel and `max_candidates`.
    pub fn load(path: &std::path::Path, background: &[f32]) -> Result<(FrontierInference, usize)> {
        let (params, meta) = Params::read(path, "policy.")?;
        Self::from_file_params(&params, &meta, background)
    }

    /// [`FrontierInference::load`] of a file's bytes (e.g. a policy embedded in a binary);
    /// `source` names it in errors.
    pub fn from_bytes(
        bytes: &[u8],
        source: &str,
        background: &[f32],
    ) -> Result<(FrontierInference, usize)> {
        let (params, meta) = Params::from_bytes(bytes, source, "policy.")?;
        Self::from_file_params(&params, &meta, background)
    }

    fn from_file_params(
        params: &Params,
        meta: &std::collections::HashMap<String, String>,
        background: &[f32],
    ) -> Result<(FrontierInference, usize)> {
        let config = match meta.get("format").map(String::as_str) {
            Some(FRONTIER_FORMAT) => meta.get("policy_config"),
            Some(CHECKPOINT_FORMAT)
                if meta.get("extra.task").map(String::as_str) == Some("frontier") =>
            {
                meta.get("extra.policy_config")
            }
            Some(other) => {
                return Err(params.error(format!("format `{other}`: not a frontier-policy file")));
            }
            None => return Err(params.error("no format tag: not a frontier-policy file")),
        }
        .ok_or_else(|| params.error("no policy_config in the metadata"))?;
        let config: serde_json::Value = serde_json::from_str(config)
            .map_err(|e| params.error(format!("policy_config: {e}")))?;
        let max_candidates = config["max_candidates"]
            .as_u64()
            .filter(|&k| k > 0)
            .ok_or_else(|| params.error("policy_config has no positive max_candidates"))?
            as usize;
        let ignore: Vec<usize> = match config.get("ignore_features") {
            None => Vec::new(),
            Some(v) => serde_json::from_value(v.clone())
                .map_err(|e| params.error(format!("policy_config.ignore_features: {e}")))?,
        };
        Ok((
            FrontierInference::from_params(params, &ignore, background)?,
            max_candidates,
        ))
    }

    /// The map embedding of `planes` (`[map_channels][side * side]`, channel-major, canvas
    /// index `x * side + y`, as `fnav_tasks::frontier_task` writes them) into `self.tmp[..h]`;
    /// `changes` says which cells may differ from the last call's planes.
    #[inline(always)]
    fn embed(&mut self, planes: &[f32], side: usize, changes: Changes<'_>) {
        let c = self.map_channels;
        let n = side * side;
        assert_eq!(planes.len(), c * n, "map planes of side {side}");
        let fresh = side != self.prev_side
            || match changes {
                Changes::All => true,
                Changes::Compare => !self.prev_valid,
                Changes::Listed(_) => false,
            };
        self.dirty_in.clear();
        if let (false, Changes::Listed(cells)) = (fresh, changes) {
            // The caller names the changed cells: only they are looked at (their background
            // flags are redone; the copy of the planes is no longer kept up to date).
            for &i in cells {
                let i = i as usize;
                self.in_bg[i] = self
                    .background
                    .iter()
                    .enumerate()
                    .all(|(ch, &b)| planes[ch * n + i] == b) as u8;
            }
            self.dirty_in.extend_from_slice(cells);
            self.prev_valid = false;
        } else {
            // Which cells are background, and which changed since the last call (all of them
            // when fresh): one contiguous, vectorised pass per plane.
            self.in_bg.clear();
            self.in_bg.resize(n, 1);
            self.in_dirty.clear();
            self.in_dirty.resize(n, 0);
            if fresh {
                self.prev_planes.clear();
                self.prev_planes.resize(c * n, 0.0);
            }
            for (ch, &b) in self.background.iter().enumerate() {
                let plane = &planes[ch * n..(ch + 1) * n];
                let prev = &self.prev_planes[ch * n..(ch + 1) * n];
                for (bg, &v) in self.in_bg.iter_mut().zip(plane) {
                    *bg &= (v == b) as u8;
                }
                for ((dirty, &v), &p) in self.in_dirty.iter_mut().zip(plane).zip(prev) {
                    // Bitwise: a changed NaN or -0.0 counts as a change.
                    *dirty |= (v.to_bits() != p.to_bits()) as u8;
                }
            }
            self.prev_planes.copy_from_slice(planes);
            self.prev_valid = true;
            // The changed input cells as a list (unused when fresh: everything is redone).
            if !fresh {
                for (j, block) in self.in_dirty.chunks(64).enumerate() {
                    if block.iter().any(|&d| d != 0) {
                        for (i, &d) in block.iter().enumerate() {
                            if d != 0 {
                                self.dirty_in.push((j * 64 + i) as u32);
                            }
                        }
                    }
                }
            }
        }
        self.prev_side = side;
        self.layers.resize(self.convs.len(), LayerCache::default());
        let (mut h, mut w, mut c_in) = (side, side, c);
        for (l, conv) in self.convs.iter().enumerate() {
            let (ho, wo) = (h.div_ceil(2), w.div_ceil(2));
            let c_out = conv.d_out;
            // The layer's input: the planes, or the layer below as of this call.
            let (below, out_layers) = self.layers.split_at_mut(l);
            let (in_bg, in_act): (&[u8], Option<&[f32]>) = match below.last() {
                None => (&self.in_bg, None),
                Some(b) => (&b.bg, Some(&b.act)),
            };
            let cache = &mut out_layers[0];
            // The outputs to compute: all of them on a fresh side, else those whose field
            // holds a changed cell (each listed once).
            self.dirty_out.clear();
            if fresh {
                cache.act.clear();
                cache.act.resize(ho * wo * c_out, 0.0);
                cache.bg.clear();
                cache.bg.resize(ho * wo, 0);
                cache.marked.clear();
                cache.marked.resize(ho * wo, 0);
                self.dirty_out.extend(0..(ho * wo) as u32);
            } else {
                for &i in &self.dirty_in {
                    let (x, y) = (i as usize / w, i as usize % w);
                    let o = (x / 2) * wo + y / 2;
                    if cache.marked[o] == 0 {
                        cache.marked[o] = 1;
                        self.dirty_out.push(o as u32);
                    }
                }
                for &o in &self.dirty_out {
                    cache.marked[o as usize] = 0;
                }
            }
            self.patch.resize(4 * c_in, 0.0);
            for &o in &self.dirty_out {
                let o = o as usize;
                let (ox, oy) = (o / wo, o % wo);
                // The 2x2 field, entries ordered (dx, dy, channel) as the network's patch
                // reshape; off-grid cells are zero padding.
                let mut all_bg = true;
                for dx in 0..2 {
                    for dy in 0..2 {
                        let (x, y) = (2 * ox + dx, 2 * oy + dy);
                        all_bg &= x < h && y < w && in_bg[x * w + y] != 0;
                    }
                }
                cache.bg[o] = all_bg as u8;
                let out = &mut cache.act[o * c_out..(o + 1) * c_out];
                if all_bg {
                    out.copy_from_slice(&self.bg_out[l]);
                    continue;
                }
                for dx in 0..2 {
                    for dy in 0..2 {
                        let (x, y) = (2 * ox + dx, 2 * oy + dy);
                        let at = (dx * 2 + dy) * c_in;
                        let dst = &mut self.patch[at..at + c_in];
                        let i = x * w + y;
                        if x >= h || y >= w {
                            dst.fill(0.0);
                        } else if let Some(act) = in_act {
                            dst.copy_from_slice(&act[i * c_in..(i + 1) * c_in]);
                        } else {
                            // The input planes, channel-major: no transposed copy.
                            for (ch, d) in dst.iter_mut().enumerate() {
                                *d = planes[ch * n + i];
                            }
                        }
                    }
                }
                conv.forward(&self.patch, out, &mut self.nonzero);
                relu(out);
            }
            std::mem::swap(&mut self.dirty_in, &mut self.dirty_out);
            (h, w, c_in) = (ho, wo, c_out);
        }
        let top = &self
            .layers
            .last()
            .expect("validate() requires a conv layer")
            .act;
        // [mean, max] over the cells, then the embedding layer. Cells outer, channels inner
        // (contiguous, vectorised); each channel still sums its cells in order.
        let cells = h * w;
        let pooled = &mut self.patch;
        pooled.clear();
        pooled.resize(2 * c_in, 0.0);
        let (sum, max) = pooled.split_at_mut(c_in);
        max.fill(f32::NEG_INFINITY);
        for cell in top[..cells * c_in].chunks_exact(c_in) {
            for ((s, m), &v) in sum.iter_mut().zip(max.iter_mut()).zip(cell) {
                *s += v;
                *m = m.max(v);
            }
        }
        for s in sum.iter_mut() {
            *s /= cells as f32;
        }
        let hd = self.hidden;
        self.map_fc
            .forward(pooled, &mut self.tmp[..hd], &mut self.nonzero);
        relu(&mut self.tmp[..hd]);
    }

    /// Logits of the `cands.len() / cand_features` candidate rows for map planes of side
    /// `side` into `out` (resized to one per row): [`MASKED_LOGIT`] for rows whose feature 0
    /// is below 0.5, as the network's `logits_any` at batch 1.
    pub fn logits(&mut self, planes: &[f32], side: usize, cands: &[f32], out: &mut Vec<f32>) {
        self.logits_with(planes, side, Changes::Compare, cands, out);
    }

    /// [`FrontierInference::logits`] told which cells changed since the last call (see
    /// [`Changes`]), so that nothing proportional to the canvas runs when few did.
    pub fn logits_with(
        &mut self,
        planes: &[f32],
        side: usize,
        changes: Changes<'_>,
        cands: &[f32],
        out: &mut Vec<f32>,
    ) {
        struct Run<'a> {
            kernel: &'a mut FrontierInference,
            planes: &'a [f32],
            side: usize,
            changes: Changes<'a>,
            cands: &'a [f32],
            out: &'a mut Vec<f32>,
        }
        impl pulp::WithSimd for Run<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) {
                self.kernel.logits_inline(
                    self.planes,
                    self.side,
                    self.changes,
                    self.cands,
                    self.out,
                );
            }
        }
        dispatch(Run {
            kernel: self,
            planes,
            side,
            changes,
            cands,
            out,
        });
    }

    /// [`FrontierInference::logits_with`], and the critic's value of the same input (the
    /// network's `logits_and_value` at batch 1, up to summation order). `None` (and the
    /// logits all the same) when the weights hold no critic.
    pub fn logits_and_value_with(
        &mut self,
        planes: &[f32],
        side: usize,
        changes: Changes<'_>,
        cands: &[f32],
        out: &mut Vec<f32>,
    ) -> Option<f32> {
        self.logits_with(planes, side, changes, cands, out);
        struct Run<'a> {
            kernel: &'a mut FrontierInference,
            cands: &'a [f32],
        }
        impl pulp::WithSimd for Run<'_> {
            type Output = Option<f32>;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> Option<f32> {
                self.kernel.value_inline(self.cands)
            }
        }
        dispatch(Run {
            kernel: self,
            cands,
        })
    }

    /// Features per candidate row the policy reads (its `cand_in` inputs).
    pub fn cand_features(&self) -> usize {
        self.cand_features
    }

    /// Whether the weights hold a critic ([`FrontierInference::logits_and_value_with`]).
    pub fn has_critic(&self) -> bool {
        self.critic.is_some()
    }

    /// The value from what [`Self::logits_inline`] left: the embedding in `tmp[..h]`, the
    /// candidates' mean first-layer output in `tmp[2h..3h]` and the real rows' outputs in
    /// `h1` (rows of padding candidates hold stale values and are skipped, as the network
    /// zeroes them; every real output is at least 0, so the max starts at 0 as the network's
    /// max over zeroed rows does).
    #[inline(always)]
    fn value_inline(&mut self, cands: &[f32]) -> Option<f32> {
        let (hidden, out) = self.critic.as_ref()?;
        let (f, hd) = (self.cand_features, self.hidden);
        let input = &mut self.patch;
        input.clear();
        input.extend_from_slice(&self.tmp[..hd]);
        input.extend_from_slice(&self.tmp[2 * hd..3 * hd]);
        input.resize(3 * hd, 0.0);
        for (r, row) in cands.chunks_exact(f).enumerate() {
            if row[0] < 0.5 || row[0].is_nan() {
                continue;
            }
            for (m, &v) in input[2 * hd..]
                .iter_mut()
                .zip(&self.h1[r * hd..(r + 1) * hd])
            {
                *m = m.max(v);
            }
        }
        let z = &mut self.critic_act;
        z.resize(hidden.d_out, 0.0);
        hidden.forward(input, z, &mut self.nonzero);
        relu(z);
        let mut v = [0.0f32];
        out.forward(z, &mut v, &mut self.nonzero);
        Some(v[0])
    }

    #[inline(always)]
    fn logits_inline(
        &mut self,
        planes: &[f32],
        side: usize,
        changes: Changes<'_>,
        cands: &[f32],
        out: &mut Vec<f32>,
    ) {
        let (f, hd) = (self.cand_features, self.hidden);
        let k = cands.len() / f;
        self.embed(planes, side, changes);
        // hm = emb W_map (no bias), in tmp[h..2h].
        let (emb, rest) = self.tmp.split_at_mut(hd);
        let (hm, mean) = rest.split_at_mut(hd);
        hm.fill(0.0);
        self.cand_map.add(emb, hm, &mut self.nonzero);
        // h1 of the real rows, and their mean.
        self.h1.resize(k * hd, 0.0);
        self.patch.resize(f.max(hd), 0.0);
        mean.fill(0.0);
        let mut count = 0usize;
        for r in 0..k {
            let row = &cands[r * f..(r + 1) * f];
            if row[0] < 0.5 || row[0].is_nan() {
                continue;
            }
            count += 1;
            let x = &mut self.patch[..f];
            for ((xi, &v), &keep) in x.iter_mut().zip(row).zip(&self.keep) {
                *xi = if keep { v } else { 0.0 };
            }
            let h1 = &mut self.h1[r * hd..(r + 1) * hd];
            self.cand_in.forward(x, h1, &mut self.nonzero);
            for (a, &b) in h1.iter_mut().zip(hm.iter()) {
                *a = (*a + b).max(0.0);
            }
            for (m, &v) in mean.iter_mut().zip(h1.iter()) {
                *m += v;
            }
        }
        let denom = count.max(1) as f32;
        for m in mean.iter_mut() {
            *m /= denom;
        }
        // ctx = mean W_ctx (no bias), in tmp[h..2h] (hm is no longer needed).
        hm.fill(0.0);
        self.cand_ctx.add(mean, hm, &mut self.nonzero);
        out.clear();
        out.resize(k, MASKED_LOGIT);
        let mut logit = [0.0f32];
        for (r, o) in out.iter_mut().enumerate() {
            let row0 = cands[r * f];
            if row0 < 0.5 || row0.is_nan() {
                continue;
            }
            let h2 = &mut self.patch[..hd];
            self.cand_hidden
                .forward(&self.h1[r * hd..(r + 1) * hd], h2, &mut self.nonzero);
            for (a, &b) in h2.iter_mut().zip(hm.iter()) {
                *a = (*a + b).max(0.0);
            }
            self.cand_out.forward(h2, &mut logit, &mut self.nonzero);
            *o = logit[0];
        }
    }
}
