//! Behaviour cloning of the frontier-selection policy on expert decisions (stage 1 of
//! DESIGN.md's "Frontier-selection global policy"): the expert's chosen candidate is the label,
//! the loss the masked cross-entropy of the policy's categorical, the optimiser our [`Adam`].
//!
//! - **Split by episode.** Decisions of one episode are strongly correlated, so the held-out
//!   set is whole episodes: episode seed `e` is held out when `derive_seed(seed, e)` falls in
//!   the lowest `held_out_fraction` of the `u64` range (a fixed, seeded, order-free rule).
//! - **Minibatches.** Every epoch shuffles the training decisions with a ChaCha RNG seeded from
//!   `(seed, epoch)` and cuts them into `batch_size` minibatches (the last, partial one is
//!   kept), so a run resumed at an epoch boundary continues exactly.
//! - **Masks.** The data's masks are applied to the logits before the softmax (the network
//!   also masks rows whose feature 0 is not 1), so missing candidates get no probability and
//!   argmax never picks one.
//! - **Report.** Top-1 agreement of the argmax with the expert on held-out decisions, next to
//!   the agreement a uniform random choice among the valid candidates would have
//!   (the mean of `1 / count`), and the held-out loss.
//!
//! The data comes through the [`Decisions`] trait: the real
//! [`ImitationSet`](fnav_tasks::frontier_task::ImitationSet), or synthetic decisions in tests.

use std::collections::BTreeMap;
use std::path::Path;

use fnav_learning::burn::module::Module;
use fnav_learning::burn::optim::GradientsParams;
use fnav_learning::burn::tensor::activation::log_softmax;
use fnav_learning::burn::tensor::{Bool, Device, Int, Tensor, TensorData};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use fnav_learning::checkpoint::{f32s, read_file, read_safetensors, write_tensors};
use fnav_learning::distributions::{categorical_argmax, mask_logits};
use fnav_learning::grad_clip::clip_global_norm;
use fnav_learning::nets::frontier_net::{FORMAT, FrontierPolicy, FrontierPolicyConfig};
use fnav_learning::optimizer::{Adam, AdamState};
use fnav_learning::params::named_params;
use fnav_learning::policy::Policy;
use fnav_learning::ppo::derive_seed;
use fnav_learning::{Error, Result};

/// Labelled expert decisions in the frontier-task observation layout.
pub trait Decisions: Sync {
    /// Canvas side of the map planes.
    fn side(&self) -> usize;
    /// Candidate rows per observation.
    fn max_candidates(&self) -> usize;
    /// Features per candidate row (16, or 20 with the tour features).
    fn cand_features(&self) -> usize;
    /// Number of decisions.
    fn len(&self) -> usize;
    /// Whether there are none.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The chosen candidate of decision `i`.
    fn label(&self, i: usize) -> u32;
    /// The episode (env seed) decision `i` belongs to.
    fn episode(&self, i: usize) -> u64;
    /// Writes decision `i`'s flat observation and candidate mask.
    fn write_obs(&self, i: usize, obs: &mut [f32], mask: &mut [bool]);
}

impl Decisions for fnav_tasks::frontier_task::ImitationSet {
    fn side(&self) -> usize {
        self.layout.side
    }
    fn max_candidates(&self) -> usize {
        self.layout.max_candidates
    }
    fn cand_features(&self) -> usize {
        self.layout.cand_features
    }
    fn len(&self) -> usize {
        self.len
    }
    fn label(&self, i: usize) -> u32 {
        fnav_tasks::frontier_task::ImitationSet::label(self, i)
    }
    fn episode(&self, i: usize) -> u64 {
        fnav_tasks::frontier_task::ImitationSet::episode(self, i)
    }
    fn write_obs(&self, i: usize, obs: &mut [f32], mask: &mut [bool]) {
        fnav_tasks::frontier_task::ImitationSet::write_obs(self, i, obs, mask)
    }
}

/// Settings of behaviour cloning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImitationConfig {
    /// Seed of the split and the shuffles (default: 1).
    pub seed: u64,
    /// Passes over the training decisions (default: 4).
    pub epochs: usize,
    /// Decisions per minibatch (default: 256).
    pub batch_size: usize,
    /// Adam's learning rate (default: 1e-3).
    pub learning_rate: f32,
    /// Adam's epsilon (default: 1e-5).
    pub adam_epsilon: f32,
    /// Global gradient-norm limit (default: 1.0).
    pub max_grad_norm: f32,
    /// Fraction of episodes held out for the agreement report, in [0, 1) (default: 0.1).
    pub held_out_fraction: f64,
    /// Label smoothing `eps` in [0, 1): the target puts `1 - eps` on the expert's choice and
    /// `eps` spread uniformly over the valid candidates. A little keeps the cloned policy from
    /// becoming deterministic, so PPO fine-tuning can still explore (default: 0.05).
    pub label_smoothing: f32,
}

impl Default for ImitationConfig {
    fn default() -> Self {
        ImitationConfig {
            seed: 1,
            epochs: 4,
            batch_size: 256,
            learning_rate: 1e-3,
            adam_epsilon: 1e-5,
            max_grad_norm: 1.0,
            held_out_fraction: 0.1,
            label_smoothing: 0.05,
        }
    }
}

impl ImitationConfig {
    /// Checks the ranges; the message names the field.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(Error::Config(format!("imitation: {m}")));
        if self.epochs == 0 || self.batch_size == 0 {
            return bad("epochs and batch_size must be at least 1".into());
        }
        let positive = |x: f32| x > 0.0 && x.is_finite();
        if !positive(self.learning_rate)
            || !positive(self.adam_epsilon)
            || !positive(self.max_grad_norm)
        {
            return bad("learning_rate, adam_epsilon and max_grad_norm must be positive".into());
        }
        if !(0.0..1.0).contains(&self.label_smoothing) {
            return bad(format!(
                "label_smoothing must be in [0, 1), got {}",
                self.label_smoothing
            ));
        }
        if !(0.0..1.0).contains(&self.held_out_fraction) {
            return bad(format!(
                "held_out_fraction must be in [0, 1), got {}",
                self.held_out_fraction
            ));
        }
        Ok(())
    }
}

/// Whether episode `episode` is held out under `cfg` (see the module docs).
pub fn held_out(cfg: &ImitationConfig, episode: u64) -> bool {
    (derive_seed(cfg.seed, episode) as f64) < cfg.held_out_fraction * u64::MAX as f64
}

/// Agreement of a policy with the expert on some decisions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Agreement {
    /// Decisions scored.
    pub decisions: usize,
    /// Fraction where the argmax is the expert's choice.
    pub top1: f64,
    /// What a uniform random choice among the valid candidates agrees on average: the mean of
    /// `1 / count`.
    pub uniform: f64,
    /// Mean masked cross-entropy.
    pub loss: f64,
}

/// One epoch's figures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EpochStats {
    /// Epochs done, this one included (1-based).
    pub epoch: usize,
    /// Mean training loss over the epoch's minibatches.
    pub train_loss: f64,
    /// Held-out agreement after the epoch (`decisions == 0` without a held-out set).
    pub held_out: Agreement,
    /// Seconds the epoch took (training and held-out scoring).
    pub seconds: f64,
}

/// A behaviour-cloning run: the network, Adam, the split and the progress.
pub struct Imitation {
    cfg: ImitationConfig,
    policy: FrontierPolicy,
    adam: Adam,
    device: Device,
    train: Vec<usize>,
    held: Vec<usize>,
    epoch: usize,
}

/// Format tag of an imitation checkpoint's metadata (`imitation` key); the file itself is a
/// frontier-policy file ([`FrontierPolicy::load`] reads it) with Adam's moments added.
pub const CHECKPOINT_KIND: &str = "fnav-imitation-checkpoint-v1";

impl Imitation {
    /// A run on `data` starting from `policy` (fresh or pre-trained); splits the decisions by
    /// episode. Fails when the policy and the data disagree on the layout.
    pub fn new(
        cfg: ImitationConfig,
        policy: FrontierPolicy,
        data: &dyn Decisions,
        device: Device,
    ) -> Result<Imitation> {
        cfg.validate()?;
        check_layout(policy.config(), data)?;
        if data.is_empty() {
            return Err(Error::Config(
                "imitation: the data set has no decisions".into(),
            ));
        }
        let (mut train, mut held) = (Vec::new(), Vec::new());
        for i in 0..data.len() {
            if held_out(&cfg, data.episode(i)) {
                held.push(i);
            } else {
                train.push(i);
            }
        }
        if train.is_empty() {
            // Tiny sets: train on everything rather than on nothing.
            train = std::mem::take(&mut held);
        }
        let adam = Adam::new(0.9, 0.999, cfg.adam_epsilon);
        Ok(Imitation {
            cfg,
            policy,
            adam,
            device,
            train,
            held,
            epoch: 0,
        })
    }

    /// The network as trained so far.
    pub fn policy(&self) -> &FrontierPolicy {
        &self.policy
    }

    /// Epochs done.
    pub fn epochs_done(&self) -> usize {
        self.epoch
    }

    /// Whether every configured epoch is done.
    pub fn finished(&self) -> bool {
        self.epoch >= self.cfg.epochs
    }

    /// Training and held-out decision counts.
    pub fn split_sizes(&self) -> (usize, usize) {
        (self.train.len(), self.held.len())
    }

    /// Minibatches per epoch.
    pub fn batches_per_epoch(&self) -> usize {
        self.train.len().div_ceil(self.cfg.batch_size)
    }

    /// Runs one epoch; `progress(batches_done)` is called after every minibatch.
    pub fn train_epoch(
        &mut self,
        data: &dyn Decisions,
        mut progress: impl FnMut(usize),
    ) -> Result<EpochStats> {
        let t0 = std::time::Instant::now();
        let mut order = self.train.clone();
        let mut rng =
            ChaCha8Rng::seed_from_u64(derive_seed(self.cfg.seed, 1000 + self.epoch as u64));
        order.shuffle(&mut rng);
        let mut loss_sum = 0.0f64;
        let mut batches = 0usize;
        let mut batch = Batch::default();
        for chunk in order.chunks(self.cfg.batch_size) {
            batch.fill(data, chunk);
            let (obs, mask, labels) = batch.tensors(&self.device);
            let out = self
                .policy
                .forward(obs, Tensor::zeros([chunk.len(), 1], &self.device), None);
            let fnav_learning::policy::DistParams::Categorical { logits } = out.dist else {
                unreachable!("the frontier policy is categorical")
            };
            let loss = smoothed_cross_entropy(logits, mask, labels, self.cfg.label_smoothing);
            loss_sum += loss.clone().inner().into_scalar::<f32>() as f64;
            let mut grads = GradientsParams::from_grads(loss.backward(), &self.policy);
            clip_global_norm(&self.policy, &mut grads, self.cfg.max_grad_norm);
            self.policy = self
                .adam
                .step(self.cfg.learning_rate, self.policy.clone(), grads);
            batches += 1;
            progress(batches);
        }
        self.epoch += 1;
        let held_out = if self.held.is_empty() {
            Agreement::default()
        } else {
            agreement(&self.policy, data, &self.held, self.cfg.batch_size)
        };
        Ok(EpochStats {
            epoch: self.epoch,
            train_loss: loss_sum / batches.max(1) as f64,
            held_out,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// Held-out agreement of the current network.
    pub fn held_out_agreement(&self, data: &dyn Decisions) -> Agreement {
        agreement(&self.policy, data, &self.held, self.cfg.batch_size)
    }

    /// Writes the run (network, Adam, epoch, config) to `path` atomically. The file loads with
    /// [`FrontierPolicy::load`] as well as [`Imitation::resume`].
    pub fn save_checkpoint(&self, path: &Path, extra: &BTreeMap<String, String>) -> Result<()> {
        let problem = |p: String| Error::Checkpoint {
            path: path.to_path_buf(),
            problem: p,
        };
        let mut meta = std::collections::HashMap::new();
        meta.insert("imitation".to_string(), CHECKPOINT_KIND.to_string());
        meta.insert(
            "imitation_config".to_string(),
            serde_json::to_string(&self.cfg).map_err(|e| problem(e.to_string()))?,
        );
        meta.insert("epoch".to_string(), self.epoch.to_string());
        for (k, v) in extra {
            meta.insert(format!("extra.{k}"), v.clone());
        }
        save_with_adam(&self.policy, &self.adam, path, meta)
    }

    /// Continues a run saved by [`save_checkpoint`](Imitation::save_checkpoint) on the same
    /// data with `cfg` (its `epochs` may be larger than the saved run's). Errors name the file.
    pub fn resume(
        path: &Path,
        cfg: ImitationConfig,
        data: &dyn Decisions,
        device: Device,
    ) -> Result<Imitation> {
        let problem = |p: String| Error::Checkpoint {
            path: path.to_path_buf(),
            problem: p,
        };
        let policy = FrontierPolicy::load(path, &device)?;
        let bytes = read_file(path)?;
        let (tensors, meta) = read_safetensors(path, &bytes)?;
        if meta.get("imitation").map(String::as_str) != Some(CHECKPOINT_KIND) {
            return Err(problem("not an imitation checkpoint".into()));
        }
        let num = |k: &str| -> Result<u64> {
            meta.get(k)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| problem(format!("metadata `{k}` is missing or invalid")))
        };
        let epoch = num("epoch")? as usize;
        let state = read_adam(path, &tensors, &meta)?;
        let mut run = Imitation::new(cfg, policy, data, device.clone())?;
        run.adam.load_state(state, &device);
        run.epoch = epoch;
        Ok(run)
    }
}

/// Writes `policy`'s weights (`policy.<name>`), Adam's moments (`adam.m.<name>`,
/// `adam.v.<name>`) and `meta` plus the format, the policy config and Adam's step count to
/// `path` atomically: a frontier-policy file ([`FrontierPolicy::load`] reads it) that a
/// training stage can resume from with [`read_adam`].
pub(crate) fn save_with_adam(
    policy: &FrontierPolicy,
    adam: &Adam,
    path: &Path,
    mut meta: std::collections::HashMap<String, String>,
) -> Result<()> {
    let mut owned = Vec::new();
    for p in named_params(policy) {
        owned.push(f32s(format!("policy.{}", p.name), p.shape, &p.values));
    }
    let state = adam.state();
    for (name, m, v) in &state.moments {
        owned.push(f32s(format!("adam.m.{name}"), vec![m.len()], m));
        owned.push(f32s(format!("adam.v.{name}"), vec![v.len()], v));
    }
    meta.insert("format".to_string(), FORMAT.to_string());
    meta.insert(
        "policy_config".to_string(),
        serde_json::to_string(policy.config()).map_err(|e| Error::Checkpoint {
            path: path.to_path_buf(),
            problem: e.to_string(),
        })?,
    );
    meta.insert("adam_step".to_string(), state.step.to_string());
    write_tensors(path, &owned, meta)
}

/// Adam's state from a file written by [`save_with_adam`]; errors name the file.
pub(crate) fn read_adam(
    path: &Path,
    tensors: &safetensors::SafeTensors<'_>,
    meta: &std::collections::HashMap<String, String>,
) -> Result<AdamState> {
    let problem = |p: String| Error::Checkpoint {
        path: path.to_path_buf(),
        problem: p,
    };
    let step = meta
        .get("adam_step")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| problem("metadata `adam_step` is missing or invalid".into()))?;
    let read = |name: &str| -> Result<Vec<f32>> {
        let v = tensors
            .tensor(name)
            .map_err(|_| problem(format!("tensor `{name}` is missing")))?;
        Ok(v.data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    };
    let mut moments = Vec::new();
    for (name, _) in tensors.tensors() {
        if let Some(p) = name.strip_prefix("adam.m.") {
            moments.push((p.to_string(), read(&name)?, read(&format!("adam.v.{p}"))?));
        }
    }
    moments.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(AdamState { step, moments })
}

fn check_layout(cfg: &FrontierPolicyConfig, data: &dyn Decisions) -> Result<()> {
    if cfg.side != data.side()
        || cfg.max_candidates != data.max_candidates()
        || cfg.cand_features != data.cand_features()
    {
        return Err(Error::Mismatch(format!(
            "the policy reads side {} with {} candidates of {} features, the data has side {} \
             with {} of {}",
            cfg.side,
            cfg.max_candidates,
            cfg.cand_features,
            data.side(),
            data.max_candidates(),
            data.cand_features()
        )));
    }
    Ok(())
}

/// Reused host buffers of one minibatch.
#[derive(Default)]
struct Batch {
    obs: Vec<f32>,
    mask: Vec<bool>,
    labels: Vec<i64>,
    n: usize,
    obs_dim: usize,
    k: usize,
}

impl Batch {
    fn fill(&mut self, data: &dyn Decisions, idx: &[usize]) {
        let k = data.max_candidates();
        let d = obs_dim_of(data);
        self.obs.resize(idx.len() * d, 0.0);
        self.mask.resize(idx.len() * k, false);
        self.obs
            .par_chunks_mut(d)
            .zip(self.mask.par_chunks_mut(k))
            .zip(idx.par_iter())
            .for_each(|((o, m), &i)| data.write_obs(i, o, m));
        self.labels.clear();
        self.labels
            .extend(idx.iter().map(|&i| data.label(i) as i64));
        (self.n, self.obs_dim, self.k) = (idx.len(), d, k);
    }

    fn tensors(&self, device: &Device) -> (Tensor<3>, Tensor<2, Bool>, Tensor<1, Int>) {
        let obs = Tensor::from_data(
            TensorData::new(self.obs.clone(), [self.n, 1, self.obs_dim]),
            device,
        );
        let mask = Tensor::from_data(TensorData::new(self.mask.clone(), [self.n, self.k]), device);
        let labels = Tensor::from_data(TensorData::new(self.labels.clone(), [self.n]), device);
        (obs, mask, labels)
    }
}

/// Flat observation length of the frontier task for `data`'s layout.
fn obs_dim_of(data: &dyn Decisions) -> usize {
    FrontierPolicyConfig {
        side: data.side(),
        max_candidates: data.max_candidates(),
        cand_features: data.cand_features(),
        ..FrontierPolicyConfig::default()
    }
    .obs_dim()
}

/// Mean masked cross-entropy of `labels` under `logits` `[B, K]`.
pub fn cross_entropy(
    logits: Tensor<2>,
    mask: Tensor<2, Bool>,
    labels: Tensor<1, Int>,
) -> Tensor<1> {
    let [b, _] = logits.dims();
    let log_p = log_softmax(mask_logits(logits, Some(mask)), 1);
    log_p
        .gather(1, labels.reshape([b, 1]))
        .reshape([b])
        .mean()
        .neg()
}

/// `(1 - eps) * cross_entropy + eps * (mean over valid candidates of -log p)`: cross-entropy
/// against the label smoothed uniformly over the valid candidates.
pub fn smoothed_cross_entropy(
    logits: Tensor<2>,
    mask: Tensor<2, Bool>,
    labels: Tensor<1, Int>,
    eps: f32,
) -> Tensor<1> {
    if eps == 0.0 {
        return cross_entropy(logits, mask, labels);
    }
    let [b, _] = logits.dims();
    let log_p = log_softmax(mask_logits(logits, Some(mask.clone())), 1);
    let valid = mask.float();
    let count = valid.clone().sum_dim(1).clamp_min(1.0);
    let uniform = ((log_p.clone() * valid).sum_dim(1) / count).reshape([b]);
    let nll = log_p.gather(1, labels.reshape([b, 1])).reshape([b]);
    (nll.mul_scalar(1.0 - eps) + uniform.mul_scalar(eps))
        .mean()
        .neg()
}

/// Top-1 agreement of `policy`'s masked argmax with the labels of decisions `idx`, the
/// uniform-choice baseline and the mean loss, in batches of `batch` (no gradients).
pub fn agreement(
    policy: &FrontierPolicy,
    data: &dyn Decisions,
    idx: &[usize],
    batch: usize,
) -> Agreement {
    if idx.is_empty() {
        return Agreement::default();
    }
    let net = policy.valid();
    let device = net
        .devices()
        .first()
        .cloned()
        .unwrap_or_else(fnav_learning::default_device);
    let k = data.max_candidates();
    let (mut hits, mut uniform, mut loss) = (0usize, 0.0f64, 0.0f64);
    let mut b = Batch::default();
    for chunk in idx.chunks(batch.max(1)) {
        b.fill(data, chunk);
        let (obs, mask, labels) = b.tensors(&device);
        let out = net.forward(obs, Tensor::zeros([chunk.len(), 1], &device), None);
        let fnav_learning::policy::DistParams::Categorical { logits } = out.dist else {
            unreachable!("the frontier policy is categorical")
        };
        loss += cross_entropy(logits.clone(), mask, labels).into_scalar::<f32>() as f64
            * chunk.len() as f64;
        let l = logits.into_data().try_to_vec::<f32>().unwrap_or_default();
        for j in 0..chunk.len() {
            let m = &b.mask[j * k..(j + 1) * k];
            let (a, _) = categorical_argmax(&l[j * k..(j + 1) * k], Some(m));
            hits += (a as i64 == b.labels[j]) as usize;
            let count = m.iter().filter(|&&v| v).count().max(1);
            uniform += 1.0 / count as f64;
        }
    }
    let n = idx.len() as f64;
    Agreement {
        decisions: idx.len(),
        top1: hits as f64 / n,
        uniform: uniform / n,
        loss: loss / n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_is_by_episode_and_seeded() {
        let cfg = ImitationConfig::default();
        let held: Vec<u64> = (0..1000u64).filter(|&e| held_out(&cfg, e)).collect();
        assert!((60..140).contains(&held.len()), "{}", held.len());
        let other = ImitationConfig {
            seed: 2,
            ..cfg.clone()
        };
        let held2: Vec<u64> = (0..1000u64).filter(|&e| held_out(&other, e)).collect();
        assert_ne!(held, held2);
        assert!(
            ImitationConfig {
                held_out_fraction: 1.0,
                ..cfg
            }
            .validate()
            .is_err()
        );
    }
}
