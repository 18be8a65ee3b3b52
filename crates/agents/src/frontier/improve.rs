//! Stage 1b of `train frontier`: policy improvement over nearest-frontier by regression on its
//! cost-to-go, over a mixture of layouts and sizes (issue 14).
//!
//! This is AggreVaTe (Ross & Bagnell 2014) with nearest-frontier as the expert:
//!
//! 1. **States.** Iteration 0 runs nearest-frontier, later iterations the current policy;
//!    either picks a uniformly random candidate with probability `epsilon` (so states off both
//!    policies' paths are seen). Each env of the mixture has its own episodes: seeds below
//!    90000 whose layout is not held out (`fnav_tasks::seeds`), a new block each iteration.
//! 2. **Labels.** A decision is labelled with probability `label_prob`: for every candidate,
//!    the low-level steps to the end of the episode if it is picked now and nearest-frontier
//!    decides afterwards ([`returns_to_go`], rollouts of a copy of the task on the true
//!    world). A policy that picks the lowest *expected* cost-to-go given its observation is one
//!    step of policy improvement over nearest-frontier; labelling the learner's own states
//!    keeps that guarantee for the states it visits (DAgger-style aggregation: every
//!    iteration's data is kept, saved as `improve/ENV_iterN.npz`).
//!
//!    With `continuation = "policy"` the iteration's own policy both collects the states
//!    (from iteration 0 on) and finishes the rollouts, so the labels are its cost-to-go and
//!    each iteration improves on the last one (approximate policy iteration, Bertsekas'
//!    rollout algorithm) instead of improving on nearest-frontier once more; its rollouts run
//!    the network at every decision.
//! 3. **Regression.** The policy's logit of candidate `k` is fitted to
//!    `-min(Q_k - min_j Q_j, cap) / step_unit` with a shift-invariant squared error (the
//!    error's mean over the decision's candidates is removed first), so argmax of the logits
//!    is the lowest predicted cost-to-go and the softmax is a Boltzmann policy over it (PPO
//!    can start from it). Minibatches come from one env each (one canvas side), in a seeded
//!    shuffled order over all envs.
//! 4. **Validation.** After every iteration the policy runs `eval_episodes` validation
//!    episodes (seeds from `eval_seed`, in 90000..100000) of each env; the score is the mean
//!    over envs of its steps divided by nearest-frontier's on the same seeds (an uncovered
//!    episode counts its whole budget). The best iteration is `improve.safetensors`.
//!
//! `improve_last.safetensors` (weights, Adam, the iteration) and the data files make the stage
//! resumable at iteration boundaries; `improve.jsonl` logs every iteration.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use fnav_learning::burn::module::Module;
use fnav_learning::burn::optim::GradientsParams;
use fnav_learning::burn::tensor::{Bool, Device, Tensor, TensorData};
use fnav_learning::checkpoint::{read_file, read_safetensors};
use fnav_learning::grad_clip::clip_global_norm;
use fnav_learning::nets::FrontierPolicy;
use fnav_learning::optimizer::Adam;
use fnav_learning::ppo::derive_seed;
use fnav_tasks::frontier_task::{
    FrontierTask, FrontierTaskConfig, MAP_CHANNELS, OracleTail, ReturnSet, coupled_returns_to_go,
    mean_returns_to_go, returns_to_go, truncated_returns_to_go,
};
use fnav_tasks::seeds::{Seeds, check_training_range, check_validation_range};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::imitation::{read_adam, save_with_adam};
use super::learned::scorer;
use crate::error::ResultExt;
use crate::{Result, bail, msg};

/// One env of the training mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImproveEnv {
    /// Env id, any registered family and size (default: "MiniGrid-FourRooms-v0").
    pub env: String,
    /// Training episodes per iteration (default: 100).
    pub episodes: u64,
    /// Probability that a decision is labelled, in (0, 1]: large layouts have hundreds of
    /// decisions per episode and each label costs one rollout per candidate (default: 1.0).
    pub label_prob: f64,
    /// Low-level step budget of its episodes and rollouts (default: 50000).
    pub max_steps: u32,
    /// Validation episodes per iteration (default: 50).
    pub eval_episodes: u64,
    /// This env's [`ImproveConfig::horizon`], in place of the stage's. Why: full labels are
    /// mostly signal on small maps and mostly the continuation's chaos on large ones (the
    /// `label_noise` example), and in one mixture each kind of label won on its own side
    /// (docs/explore/small_maps.md) (default: the stage's).
    pub horizon: Option<u32>,
    /// This env's [`ImproveConfig::tail_scale`], in place of the stage's (default: the
    /// stage's).
    pub tail_scale: Option<TailScale>,
    /// This env's [`ImproveConfig::coupled`], in place of the stage's (default: the stage's).
    pub coupled: Option<bool>,
    /// This env's [`ImproveConfig::rollouts`], in place of the stage's (default: the stage's).
    pub rollouts: Option<usize>,
}

impl Default for ImproveEnv {
    fn default() -> Self {
        ImproveEnv {
            env: "MiniGrid-FourRooms-v0".into(),
            episodes: 100,
            label_prob: 1.0,
            max_steps: 50_000,
            eval_episodes: 50,
            horizon: None,
            tail_scale: None,
            coupled: None,
            rollouts: None,
        }
    }
}

/// How a truncated label prices the rest after its horizon: the oracle's tour of the rest,
/// scaled or not.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TailScale {
    /// Times the continuation's steps over the oracle's tour from the episode's start: an
    /// estimate of what the continuation would pay for the rest, so the label stays the
    /// continuation's cost-to-go (one step of improvement over it).
    #[default]
    Continuation,
    /// Unscaled: the steps taken plus the oracle's own tour of the rest, the cost-to-go of a
    /// continuation that knows the map. With a horizon of one decision, the best candidate is
    /// the frontier the oracle would go to next (the `rollout_bound` example's `oracle1`: 0.87x
    /// nearest-frontier on Floorplan-32 when followed with the map known). Why: one step of
    /// improvement over nearest-frontier is bounded by nearest-frontier's own cost-to-go, while
    /// a privileged teacher is not ("learning by cheating", Chen et al. 2019): the student
    /// learns where the oracle would go from what it can see.
    Oracle,
}

/// The regression loss of the improvement stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImproveLoss {
    /// Cross-entropy against `softmax(target)`.
    Soft,
    /// [`centred_mse`].
    Mse,
}

/// Who decides after a labelled decision's first pick in its rollouts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Continuation {
    /// Nearest-frontier: the labels are the expert's cost-to-go (AggreVaTe), and every
    /// iteration is one step of improvement over nearest-frontier.
    #[default]
    Expert,
    /// The iteration's own policy (the one that collects the states, from the first
    /// iteration on): the labels are that policy's cost-to-go, so each iteration is a step of
    /// approximate policy iteration over the previous one rather than over nearest-frontier
    /// again. Rollouts run the network at every decision, several times slower.
    Policy,
}

/// Settings of the improvement stage (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImproveConfig {
    /// Iterations of collect, label and fit; 0 skips the stage (default: 0).
    pub iterations: usize,
    /// The mixture; empty means the task's env with [`ImproveEnv`]'s defaults (default: empty).
    pub envs: Vec<ImproveEnv>,
    /// Seed of the run's random streams (default: 1).
    pub seed: u64,
    /// First training env seed; iteration `i` of an env with `episodes = E` uses the `i`-th
    /// block of `E` seeds from here whose layout is not held out, all below 90000 (default: 0).
    pub first_seed: u64,
    /// Probability of a uniformly random candidate at a behaviour decision (default: 0.1).
    pub epsilon: f64,
    /// Passes over the aggregated data per iteration (default: 3).
    pub epochs: usize,
    /// Decisions per minibatch (default: 64).
    pub batch_size: usize,
    /// Adam's learning rate (default: 1e-3).
    pub learning_rate: f32,
    /// Adam's epsilon (default: 1e-5).
    pub adam_epsilon: f32,
    /// Global gradient-norm limit (default: 1.0).
    pub max_grad_norm: f32,
    /// Low-level steps per logit unit (default: 8).
    pub step_unit: f32,
    /// Cost-to-go excess over the decision's best beyond which candidates are equally bad, in
    /// steps (default: 64).
    pub cap: f32,
    /// Steps added to the cost-to-go of every candidate but nearest-frontier's pick before the
    /// fit: the policy then leaves the expert's choice only where it expects to gain more than
    /// this, which keeps estimation noise in the fitted cost-to-go from turning into
    /// deviations that lose (default: 0).
    pub deviation_cost: f32,
    /// The fit: `soft` (cross-entropy against the Boltzmann distribution `exp(-excess /
    /// step_unit)` over the candidates, which weighs the choice among the best ones) or `mse`
    /// (the shift-invariant squared error on the logits) (default: soft).
    pub loss: ImproveLoss,
    /// Fraction of each env's training episodes held out of the fit, in [0, 1): after every
    /// epoch the held-out decisions score the fit (the mean excess cost-to-go of its picks
    /// over nearest-frontier's), and the best epoch, or the policy before the fit if no epoch
    /// beats it, is kept. The labels are noisy (they depend on the unseen map), so the fit
    /// overfits them quickly on small sets (default: 0.15).
    pub held_out_fraction: f64,
    /// First validation seed, in 90000..100000; validation skips held-out layouts too
    /// (default: 90000).
    pub eval_seed: u64,
    /// Who finishes the label rollouts: `expert` (nearest-frontier) or `policy` (the
    /// iteration's policy, which then also collects the first iteration's states)
    /// (default: expert).
    pub continuation: Continuation,
    /// Low-level steps after which a label's rollout stops (at the end of the decision that
    /// reaches it); what is left is then estimated by the full-knowledge oracle's tour of the
    /// rest on the true world (`fnav_tasks::frontier_task::OracleTail`), scaled by the
    /// continuation's steps over the oracle's tour from that episode's start. Why: on large
    /// maps most of a full label's spread between candidates is the chaos of the long
    /// continuation (the `label_noise` example: 88% on Floorplan-64), which no observation
    /// predicts; a truncated label carries `horizon` steps of it only. 0: every rollout runs to
    /// the end (default: 0).
    pub horizon: u32,
    /// How a truncated label's oracle tail is scaled: `continuation` or `oracle` (unscaled,
    /// see [`TailScale`]); used only where the horizon is above 0 (default: continuation).
    pub tail_scale: TailScale,
    /// Coupled labels (`fnav_tasks::frontier_task::coupled_returns_to_go`): every candidate's
    /// rollout keeps the tour of nearest-frontier's own pick, visiting its targets in its order.
    /// Why: two full rollouts from different picks diverge into different tours on large maps,
    /// and that divergence, not the pick, is most of their difference; coupled, a label's
    /// difference from the expert's is what the pick costs the same tour. Needs the expert
    /// continuation and a horizon of 0 (default: false).
    pub coupled: bool,
    /// Full rollouts averaged per candidate label, each continued by a randomised
    /// nearest-frontier (with probability `rollout_epsilon` per later decision, one of its
    /// three cheapest candidates). Why: on large maps a single rollout's label is mostly the
    /// chaos of its continuation (r1 = 0.12 on Floorplan-64); the mean of `S` of them has a
    /// reliability of about `S r1 / (1 + (S - 1) r1)`, at `S` times the labelling cost. Needs
    /// the expert continuation, no horizon and no coupling (default: 1, the deterministic
    /// rollout).
    pub rollouts: usize,
    /// The randomised continuation's probability of a random pick among the three cheapest,
    /// where `rollouts > 1` (default: 0.02, `label_bias`'s reference).
    pub rollout_epsilon: f64,
}

impl Default for ImproveConfig {
    fn default() -> Self {
        ImproveConfig {
            iterations: 0,
            envs: Vec::new(),
            seed: 1,
            first_seed: 0,
            epsilon: 0.1,
            epochs: 3,
            batch_size: 64,
            learning_rate: 1e-3,
            adam_epsilon: 1e-5,
            max_grad_norm: 1.0,
            step_unit: 8.0,
            cap: 64.0,
            loss: ImproveLoss::Soft,
            deviation_cost: 0.0,
            held_out_fraction: 0.15,
            eval_seed: 90_000,
            continuation: Continuation::Expert,
            horizon: 0,
            tail_scale: TailScale::Continuation,
            coupled: false,
            rollouts: 1,
            rollout_epsilon: 0.02,
        }
    }
}

impl ImproveConfig {
    /// How env `e` of the mixture labels its decisions (its own settings, else the stage's).
    pub fn label_rule(&self, e: &ImproveEnv) -> LabelRule {
        LabelRule {
            prob: e.label_prob,
            horizon: e.horizon.unwrap_or(self.horizon),
            scale: e.tail_scale.unwrap_or(self.tail_scale),
            coupled: e.coupled.unwrap_or(self.coupled),
            rollouts: e.rollouts.unwrap_or(self.rollouts),
            rollout_epsilon: self.rollout_epsilon,
        }
    }

    /// The mixture, the task's env alone when `envs` is empty.
    pub fn mixture(&self, task: &FrontierTaskConfig) -> Vec<ImproveEnv> {
        if self.envs.is_empty() {
            vec![ImproveEnv {
                env: task.env.clone(),
                ..ImproveEnv::default()
            }]
        } else {
            self.envs.clone()
        }
    }

    /// Checks the ranges against `task` (whose candidates and replan rule every env uses);
    /// messages name the field.
    pub fn validate(&self, task: &FrontierTaskConfig) -> Result<()> {
        let positive = |x: f32| x > 0.0 && x.is_finite();
        if self.epochs == 0 || self.batch_size == 0 {
            bail!("epochs and batch_size must be at least 1");
        }
        if !(self.deviation_cost >= 0.0 && self.deviation_cost.is_finite()) {
            bail!(
                "deviation_cost = {} must be finite and >= 0",
                self.deviation_cost
            );
        }
        if !positive(self.learning_rate)
            || !positive(self.adam_epsilon)
            || !positive(self.max_grad_norm)
            || !positive(self.step_unit)
            || !positive(self.cap)
        {
            bail!("learning_rate, adam_epsilon, max_grad_norm, step_unit and cap must be positive");
        }
        if !(0.0..1.0).contains(&self.held_out_fraction) {
            bail!(
                "held_out_fraction = {} must be in [0, 1)",
                self.held_out_fraction
            );
        }
        if !(0.0..=1.0).contains(&self.epsilon) {
            bail!("epsilon = {} must be in [0, 1]", self.epsilon);
        }
        for (j, e) in self.mixture(task).iter().enumerate() {
            let at = |m: String| msg!("envs[{j}] ({}): {m}", e.env);
            if e.episodes == 0 || e.eval_episodes == 0 || e.max_steps == 0 {
                return Err(at(
                    "episodes, eval_episodes and max_steps must be at least 1".into(),
                ));
            }
            if !(e.label_prob > 0.0 && e.label_prob <= 1.0) {
                return Err(at(format!(
                    "label_prob = {} must be in (0, 1]",
                    e.label_prob
                )));
            }
            let rule = self.label_rule(e);
            if rule.coupled && (rule.horizon > 0 || self.continuation != Continuation::Expert) {
                return Err(at(format!(
                    "coupled labels run nearest-frontier to the end: they need horizon = 0 \
                     (it is {}) and continuation = \"expert\"",
                    rule.horizon
                )));
            }
            if rule.rollouts == 0 {
                return Err(at("rollouts must be at least 1".into()));
            }
            if rule.rollouts > 1
                && (rule.horizon > 0 || rule.coupled || self.continuation != Continuation::Expert)
            {
                return Err(at(format!(
                    "rollouts = {} averages full nearest-frontier rollouts: it needs horizon = \
                     0, no coupling and continuation = \"expert\"",
                    rule.rollouts
                )));
            }
            if !(0.0..=1.0).contains(&self.rollout_epsilon) {
                return Err(at(format!(
                    "rollout_epsilon = {} must be in [0, 1]",
                    self.rollout_epsilon
                )));
            }
            let n = e.episodes.saturating_mul(self.iterations as u64);
            check_training_range(self.first_seed, n).map_err(|m| at(format!("training {m}")))?;
            check_validation_range(self.eval_seed, e.eval_episodes)
                .map_err(|m| at(format!("validation {m}")))?;
            fnav_world::make(&e.env).map_err(|x| at(x.to_string()))?;
        }
        Ok(())
    }
}

/// The task config of env `e` of the mixture: `task`'s candidates and replan rule.
pub fn env_task(task: &FrontierTaskConfig, e: &ImproveEnv) -> FrontierTaskConfig {
    FrontierTaskConfig {
        env: e.env.clone(),
        max_steps: e.max_steps,
        ..task.clone()
    }
}

/// Who decides in an episode run by [`run_episode`].
#[derive(Clone, Copy)]
pub enum Behaviour<'a> {
    /// Nearest-frontier (candidate 0).
    Expert,
    /// The policy's argmax.
    Policy(&'a fnav_infer::FrontierScorer),
}

/// What [`run_episode`] returns: the episode's steps and ending, and its labelled decisions.
pub struct EpisodeRun {
    /// Low-level steps.
    pub steps: u32,
    /// Whether it ended covered.
    pub covered: bool,
    /// Labelled decisions (empty when `label_prob` was 0).
    pub data: ReturnSet,
}

/// The candidate of `t`'s decision that `scorer` picks (its argmax), or nearest-frontier's
/// (0) without one.
fn pick(scorer: Option<&mut fnav_infer::FrontierScorer>, t: &FrontierTask) -> usize {
    let Some(s) = scorer else { return 0 };
    let c = s
        .pick(t.executor().map(), t.frontiers())
        .expect("a decision has candidates");
    t.cluster_index()
        .iter()
        .position(|&i| i == c)
        .expect("the scorer ranks the task's candidates")
}

/// How [`run_episode`] labels decisions ([`ImproveConfig::label_rule`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LabelRule {
    /// Probability that a decision is labelled (0: none).
    pub prob: f64,
    /// [`ImproveConfig::horizon`]: 0, rollouts to the end.
    pub horizon: u32,
    /// [`ImproveConfig::tail_scale`], where the horizon is above 0.
    pub scale: TailScale,
    /// [`ImproveConfig::coupled`].
    pub coupled: bool,
    /// [`ImproveConfig::rollouts`].
    pub rollouts: usize,
    /// [`ImproveConfig::rollout_epsilon`].
    pub rollout_epsilon: f64,
}

impl LabelRule {
    /// No labels.
    pub const NONE: LabelRule = LabelRule::every(0.0, 0);

    /// Labels with probability `prob`, rollouts truncated at `horizon` (0: none) with the
    /// scaled oracle tail, not coupled.
    pub const fn every(prob: f64, horizon: u32) -> LabelRule {
        LabelRule {
            prob,
            horizon,
            scale: TailScale::Continuation,
            coupled: false,
            rollouts: 1,
            rollout_epsilon: 0.0,
        }
    }
}

/// Runs episode `seed` of `cfg` with `behaviour`, a random candidate with probability
/// `epsilon`, labelling each decision with probability `labels.prob` by rollouts that
/// `continuation` finishes (coupled or not), or continues for `labels.horizon` low-level steps
/// before the oracle's tail scaled by `labels.scale` (0: to the end) (random draws from
/// `stream`, so the episode is a function of its arguments alone).
pub fn run_episode(
    cfg: &FrontierTaskConfig,
    seed: u64,
    behaviour: Behaviour<'_>,
    continuation: Behaviour<'_>,
    epsilon: f64,
    labels: LabelRule,
    stream: u64,
) -> Result<EpisodeRun> {
    let LabelRule {
        prob: label_prob,
        horizon,
        scale,
        coupled,
        rollouts,
        rollout_epsilon,
    } = labels;
    let mut t = FrontierTask::new(cfg.clone()).map_err(|e| msg!("{}: {e}", cfg.env))?;
    let mut data = ReturnSet::new(t.layout());
    let mut rng = ChaCha8Rng::seed_from_u64(stream);
    let own = |b: Behaviour<'_>| match b {
        Behaviour::Policy(s) => Some(s.clone()),
        Behaviour::Expert => None,
    };
    let (mut scorer, mut after) = (own(behaviour), own(continuation));
    let (mut scratch, mut out, mut cut) = (None, Vec::new(), Vec::new());
    let mut order = Vec::new();
    t.reset(seed);
    // The oracle tail and its scale: the continuation's steps over the oracle's tour, from
    // this episode's start (or 1, unscaled).
    let mut tail = if horizon > 0 && label_prob > 0.0 {
        let mut o = OracleTail::new(&t);
        let beta = match scale {
            TailScale::Oracle => 1.0,
            TailScale::Continuation => {
                let mut full = t.clone();
                while !full.done() {
                    let k = pick(after.as_mut(), &full);
                    full.step(k).map_err(|e| msg!("{e}"))?;
                }
                o.scale(&t, full.steps())
            }
        };
        Some((o, beta))
    } else {
        None
    };
    while !t.done() {
        if label_prob > 0.0 && rng.random::<f64>() < label_prob {
            let mut base = |c: &FrontierTask| pick(after.as_mut(), c);
            match &mut tail {
                None if rollouts > 1 => {
                    let d = t.decisions() as u64;
                    let seed_of = |s: usize| derive_seed(stream, (d << 16) | s as u64);
                    let (eps, count) = (rollout_epsilon, t.count());
                    let mut mean = Vec::new();
                    mean_returns_to_go(
                        &t,
                        count,
                        rollouts,
                        eps,
                        seed_of,
                        &mut scratch,
                        &mut out,
                        &mut mean,
                    );
                    out.clear();
                    out.extend(mean.iter().map(|&x| x.round() as u32));
                }
                None if coupled => {
                    coupled_returns_to_go(&t, t.count(), &mut scratch, &mut order, &mut out)
                }
                None => returns_to_go(&t, t.count(), &mut base, &mut scratch, &mut out),
                Some((o, beta)) => {
                    let beta = *beta;
                    let mut rest = |c: &FrontierTask| beta * o.cost(c) as f64;
                    truncated_returns_to_go(
                        &t,
                        t.count(),
                        horizon,
                        &mut base,
                        &mut rest,
                        &mut scratch,
                        &mut cut,
                    );
                    out.clear();
                    out.extend(cut.iter().map(|&x| x.round() as u32));
                }
            }
            data.push(&t, &out).map_err(|e| msg!("{e}"))?;
        }
        let k = if epsilon > 0.0 && rng.random::<f64>() < epsilon {
            rng.random_range(0..t.count())
        } else {
            pick(scorer.as_mut(), &t)
        };
        t.step(k).map_err(|e| msg!("{e}"))?;
    }
    Ok(EpisodeRun {
        steps: if t.covered() {
            t.steps()
        } else {
            cfg.max_steps
        },
        covered: t.covered(),
        data,
    })
}

/// Mean steps (an uncovered episode counting its budget) and covered count over the first
/// `episodes` seeds from `seed` (below 100000: only layouts that are not held out), in
/// parallel.
pub fn mean_steps(
    cfg: &FrontierTaskConfig,
    seed: u64,
    episodes: u64,
    behaviour: Behaviour<'_>,
) -> Result<(f64, usize)> {
    let layout = fnav_world::make(&cfg.env).map_err(|x| msg!("{}: {x}", cfg.env))?;
    let seeds = Seeds::from(seed)
        .first(&layout, episodes)
        .map_err(|x| msg!("{}: {x}", cfg.env))?;
    let runs: Vec<(u32, bool)> = seeds
        .par_iter()
        .map(|&s| {
            run_episode(
                cfg,
                s,
                behaviour,
                Behaviour::Expert,
                0.0,
                LabelRule::NONE,
                0,
            )
            .map(|r| (r.steps, r.covered))
        })
        .collect::<Result<_>>()?;
    let mean = runs.iter().map(|r| r.0 as f64).sum::<f64>() / runs.len().max(1) as f64;
    Ok((mean, runs.iter().filter(|r| r.1).count()))
}

/// The training seeds of iteration `iter` of env `e`: the `iter`-th block of `e.episodes`
/// seeds from `first_seed` whose layout is not held out (`fnav_tasks::seeds`), so iterations
/// never share a seed and no held-out map is trained on.
pub fn training_seeds(cfg: &ImproveConfig, e: &ImproveEnv, iter: usize) -> Result<Vec<u64>> {
    let layout = fnav_world::make(&e.env).map_err(|x| msg!("{}: {x}", e.env))?;
    let all = Seeds::from(cfg.first_seed)
        .first(&layout, e.episodes * (iter as u64 + 1))
        .map_err(|x| msg!("[improve] {}: {x}", e.env))?;
    let seeds = all[(e.episodes * iter as u64) as usize..].to_vec();
    if let Some(&last) = seeds.last()
        && last >= fnav_tasks::seeds::VALIDATION_SEED
    {
        bail!(
            "[improve] {}: training seed {last} reaches the validation range (fewer episodes or a \
             lower first_seed)",
            e.env
        );
    }
    Ok(seeds)
}

/// The labelled episodes of iteration `iter` of env `j`, in seed order.
fn collect(
    cfg: &ImproveConfig,
    task: &FrontierTaskConfig,
    j: usize,
    e: &ImproveEnv,
    iter: usize,
    behaviour: Behaviour<'_>,
    continuation: Behaviour<'_>,
) -> Result<ReturnSet> {
    let tc = env_task(task, e);
    let seeds = training_seeds(cfg, e, iter)?;
    let runs: Vec<ReturnSet> = seeds
        .par_iter()
        .map(|&s| {
            let stream = derive_seed(cfg.seed, ((j as u64) << 40) ^ ((iter as u64) << 32) ^ s);
            run_episode(
                &tc,
                s,
                behaviour,
                continuation,
                cfg.epsilon,
                cfg.label_rule(e),
                stream,
            )
            .map(|r| r.data)
        })
        .collect::<Result<_>>()?;
    let mut all = ReturnSet::new(runs[0].layout());
    for r in &runs {
        all.extend(r).map_err(|x| msg!("{x}"))?;
    }
    Ok(all)
}

/// The regression targets and validity of decision `i` of `set`, `max_candidates` wide.
fn targets(cfg: &ImproveConfig, set: &ReturnSet, i: usize, t: &mut [f32], v: &mut [bool]) {
    let q = set.returns(i);
    let cost = |k: usize| q[k] as f32 + if k == 0 { 0.0 } else { cfg.deviation_cost };
    let best = (0..q.len()).map(cost).fold(f32::INFINITY, f32::min);
    t.fill(0.0);
    v.fill(false);
    for k in 0..q.len() {
        t[k] = -(cost(k) - best).min(cfg.cap) / cfg.step_unit;
        v[k] = true;
    }
}

/// A minibatch as tensors: map planes, candidate rows, targets and validity.
fn batch_tensors(
    cfg: &ImproveConfig,
    set: &ReturnSet,
    idx: &[usize],
    device: &Device,
) -> (Tensor<4>, Tensor<3>, Tensor<2>, Tensor<2, Bool>) {
    let l = set.layout();
    let (d, k, n) = (l.obs_dim(), l.max_candidates, idx.len());
    let mut obs = vec![0.0f32; n * d];
    let mut mask = vec![false; n * k];
    let mut tg = vec![0.0f32; n * k];
    let mut valid = vec![false; n * k];
    obs.par_chunks_mut(d)
        .zip(mask.par_chunks_mut(k))
        .zip(tg.par_chunks_mut(k).zip(valid.par_chunks_mut(k)))
        .zip(idx.par_iter())
        .for_each(|(((o, m), (t, v)), &i)| {
            set.write_obs(i, o, m);
            targets(cfg, set, i, t, v);
        });
    let (map_len, side) = (l.map_len(), l.side);
    let mut maps = Vec::with_capacity(n * map_len);
    let mut cands = Vec::with_capacity(n * k * l.cand_features);
    for o in obs.chunks(d) {
        maps.extend_from_slice(&o[..map_len]);
        cands.extend_from_slice(&o[map_len..]);
    }
    (
        Tensor::from_data(TensorData::new(maps, [n, MAP_CHANNELS, side, side]), device),
        Tensor::from_data(TensorData::new(cands, [n, k, l.cand_features]), device),
        Tensor::from_data(TensorData::new(tg, [n, k]), device),
        Tensor::from_data(TensorData::new(valid, [n, k]), device),
    )
}

/// The shift-invariant squared error of `logits` against `targets` over the valid
/// candidates: per decision the errors' mean is removed, then the squares are averaged over
/// every valid candidate of the batch.
pub fn centred_mse(logits: Tensor<2>, targets: Tensor<2>, valid: Tensor<2, Bool>) -> Tensor<1> {
    let invalid = valid.clone().bool_not();
    let vf = valid.float();
    let err = (logits - targets).mask_fill(invalid.clone(), 0.0);
    let count = vf.clone().sum_dim(1).clamp_min(1.0);
    let mean = err.clone().sum_dim(1) / count;
    let c = (err - mean).mask_fill(invalid, 0.0);
    (c.clone() * c).sum() / vf.sum().clamp_min(1.0)
}

/// Cross-entropy of `softmax(logits)` against `softmax(targets)` over the valid candidates,
/// averaged over the decisions.
pub fn soft_cross_entropy(
    logits: Tensor<2>,
    targets: Tensor<2>,
    valid: Tensor<2, Bool>,
) -> Tensor<1> {
    use fnav_learning::burn::tensor::activation::{log_softmax, softmax};
    let invalid = valid.bool_not();
    let [b, _] = logits.dims();
    let p = softmax(targets.mask_fill(invalid.clone(), -1.0e8), 1);
    let log_q = log_softmax(logits.mask_fill(invalid.clone(), -1.0e8), 1).mask_fill(invalid, 0.0);
    (p * log_q).sum().neg() / b as f32
}

/// The fraction of `idx`'s decisions where the policy's argmax is a candidate with the lowest
/// cost-to-go, and the mean excess cost-to-go of its argmax over the best (steps).
pub fn pick_quality(policy: &FrontierPolicy, set: &ReturnSet, idx: &[usize]) -> (f64, f64) {
    if idx.is_empty() {
        return (0.0, 0.0);
    }
    let net = policy.valid();
    let device = fnav_learning::default_device();
    let k = set.layout().max_candidates;
    let (mut hits, mut excess) = (0usize, 0.0f64);
    let cfg = ImproveConfig::default();
    for chunk in idx.chunks(128) {
        let (map, cands, _, _) = batch_tensors(&cfg, set, chunk, &device);
        let (logits, _) = net.logits_and_value(map, cands);
        let l = logits.into_data().try_to_vec::<f32>().unwrap_or_default();
        for (j, &i) in chunk.iter().enumerate() {
            let q = set.returns(i);
            let row = &l[j * k..j * k + q.len()];
            let a = (0..q.len())
                .max_by(|&x, &y| row[x].total_cmp(&row[y]).then(y.cmp(&x)))
                .expect("candidates");
            let best = *q.iter().min().expect("candidates");
            hits += (q[a] == best) as usize;
            excess += (q[a] - best) as f64;
        }
    }
    (hits as f64 / idx.len() as f64, excess / idx.len() as f64)
}

/// [`pick_quality`]'s two figures for nearest-frontier's own pick (candidate 0).
pub fn expert_quality(set: &ReturnSet, idx: &[usize]) -> (f64, f64) {
    if idx.is_empty() {
        return (0.0, 0.0);
    }
    let (mut hits, mut excess) = (0usize, 0.0f64);
    for &i in idx {
        let q = set.returns(i);
        let best = *q.iter().min().expect("candidates");
        hits += (q[0] == best) as usize;
        excess += (q[0] - best) as f64;
    }
    (hits as f64 / idx.len() as f64, excess / idx.len() as f64)
}

/// Whether episode `seed` is held out of the fit (a seeded, order-free rule, as imitation's).
pub fn held_out(cfg: &ImproveConfig, seed: u64) -> bool {
    (derive_seed(cfg.seed ^ 0x5eed, seed) as f64) < cfg.held_out_fraction * u64::MAX as f64
}

/// The excess cost-to-go of `policy`'s picks over nearest-frontier's on the decisions
/// `idx[j]` of `sets[j]`, per env (steps per decision; negative is better than
/// nearest-frontier; `None` for an env without such decisions).
pub fn held_out_excess(
    policy: &FrontierPolicy,
    sets: &[Option<ReturnSet>],
    idx: &[Vec<usize>],
) -> Vec<Option<f64>> {
    sets.iter()
        .zip(idx)
        .map(|(s, idx)| {
            let s = s.as_ref().filter(|_| !idx.is_empty())?;
            let (_, excess) = pick_quality(policy, s, idx);
            Some(excess - expert_quality(s, idx).1)
        })
        .collect()
}

/// The mean over envs of [`held_out_excess`]; `None` without held-out decisions.
pub fn held_out_score(per_env: &[Option<f64>]) -> Option<f64> {
    let v: Vec<f64> = per_env.iter().flatten().copied().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// What [`fit`] did.
#[derive(Clone, Debug)]
pub struct FitStats {
    /// Mean training loss of the last epoch.
    pub train_loss: f64,
    /// The kept epoch (0: the policy before the fit).
    pub kept_epoch: usize,
    /// Held-out score of the kept policy ([`held_out_score`]), if any decisions are held out.
    pub held_out: Option<f64>,
    /// [`held_out_excess`] per epoch (0: before the fit), per env.
    pub per_epoch: Vec<Vec<Option<f64>>>,
}

/// `cfg.epochs` passes of the fit over the decisions `train[j]` of `sets[j]` (one set per
/// env; minibatches of one env each, in an order seeded by `(cfg.seed, iteration, epoch)`).
/// With held-out decisions (`held`), returns the policy of the epoch with the best
/// [`held_out_score`] (the one before the fit included); without, the last epoch's.
pub fn fit(
    cfg: &ImproveConfig,
    mut policy: FrontierPolicy,
    adam: &mut Adam,
    sets: &[Option<ReturnSet>],
    (train, held): (&[Vec<usize>], &[Vec<usize>]),
    iteration: usize,
    device: &Device,
) -> (FrontierPolicy, FitStats) {
    let mut train_loss = 0.0;
    let mut per_epoch = vec![held_out_excess(&policy, sets, held)];
    let mut best = held_out_score(&per_epoch[0]).map(|s| (s, 0usize, policy.clone()));
    for epoch in 0..cfg.epochs {
        let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(
            cfg.seed,
            ((iteration as u64) << 20) | epoch as u64 | (1 << 50),
        ));
        let mut batches: Vec<(usize, Vec<usize>)> = Vec::new();
        for (j, idx) in train.iter().enumerate() {
            let mut idx = idx.clone();
            idx.shuffle(&mut rng);
            for c in idx.chunks(cfg.batch_size) {
                batches.push((j, c.to_vec()));
            }
        }
        batches.shuffle(&mut rng);
        let mut sum = 0.0f64;
        for (j, idx) in &batches {
            let s = sets[*j].as_ref().expect("listed sets exist");
            let (map, cands, tg, valid) = batch_tensors(cfg, s, idx, device);
            let (logits, _) = policy.logits_and_value(map, cands);
            let loss = match cfg.loss {
                ImproveLoss::Soft => soft_cross_entropy(logits, tg, valid),
                ImproveLoss::Mse => centred_mse(logits, tg, valid),
            };
            sum += loss.clone().inner().into_scalar::<f32>() as f64;
            let mut grads = GradientsParams::from_grads(loss.backward(), &policy);
            clip_global_norm(&policy, &mut grads, cfg.max_grad_norm);
            policy = adam.step(cfg.learning_rate, policy.clone(), grads);
        }
        train_loss = sum / batches.len().max(1) as f64;
        if best.is_some() {
            per_epoch.push(held_out_excess(&policy, sets, held));
        }
        if let Some(b) = &mut best
            && let Some(score) = held_out_score(per_epoch.last().expect("pushed"))
            && score < b.0
        {
            *b = (score, epoch + 1, policy.clone());
        }
    }
    match best {
        Some((score, kept_epoch, p)) => (
            p,
            FitStats {
                train_loss,
                kept_epoch,
                held_out: Some(score),
                per_epoch,
            },
        ),
        None => (
            policy,
            FitStats {
                train_loss,
                kept_epoch: cfg.epochs,
                held_out: None,
                per_epoch: Vec::new(),
            },
        ),
    }
}

/// One iteration's figures (`improve.jsonl`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IterationStats {
    /// Iterations done, this one included.
    pub iteration: usize,
    /// Labelled decisions collected this iteration, per env.
    pub collected: Vec<usize>,
    /// Mean training loss of the last epoch.
    pub train_loss: f64,
    /// The epoch kept by the held-out score (0: the policy before this fit).
    pub kept_epoch: usize,
    /// Held-out excess cost-to-go of the kept policy's picks over nearest-frontier's (steps
    /// per decision, mean over envs; negative is better).
    pub held_out_excess: Option<f64>,
    /// The same per epoch of the fit (0: before it), per env.
    pub held_out_per_epoch: Vec<Vec<Option<f64>>>,
    /// Fraction of this iteration's decisions where the fitted policy picks a best candidate
    /// (measured on data collected before the fit, i.e. not yet trained on for this
    /// iteration's states).
    pub fresh_best_pick: f64,
    /// Mean excess cost-to-go of its pick there (steps).
    pub fresh_excess: f64,
    /// The same two figures for nearest-frontier's pick (candidate 0) on the same decisions:
    /// what the fit has to beat.
    pub expert_best_pick: f64,
    /// Mean excess cost-to-go of nearest-frontier's pick (steps).
    pub expert_excess: f64,
    /// Validation steps per env and nearest-frontier's on the same seeds.
    pub validation: Vec<(String, f64, f64)>,
    /// Mean over envs of the validation steps / nearest-frontier's.
    pub score: f64,
    /// Seconds for collecting, fitting and validating.
    pub seconds: [f64; 3],
}

/// Runs the stage in `dir` from `policy` (fresh or pre-trained; resumed from
/// `improve_last.safetensors` when `resume` and it exists), calling `log` with each
/// iteration's figures; returns the best policy by validation score.
pub fn run(
    cfg: &ImproveConfig,
    task: &FrontierTaskConfig,
    mut policy: FrontierPolicy,
    dir: &Path,
    resume: bool,
    device: &Device,
    mut log: impl FnMut(&IterationStats) -> Result<()>,
) -> Result<FrontierPolicy> {
    cfg.validate(task).context("[improve]")?;
    let mix = cfg.mixture(task);
    let data_dir = dir.join("improve");
    std::fs::create_dir_all(&data_dir)
        .with_context(|| format!("creating {}", data_dir.display()))?;
    let last = dir.join("improve_last.safetensors");
    let best_path = dir.join("improve.safetensors");
    let best_json = dir.join("improve_best.json");
    let file_of = |j: usize, it: usize| -> PathBuf {
        let name: String = mix[j]
            .env
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        data_dir.join(format!("{j:02}_{name}_iter{it}.npz"))
    };
    let mut adam = Adam::new(0.9, 0.999, cfg.adam_epsilon);
    let mut done = 0usize;
    if resume && last.exists() {
        policy = FrontierPolicy::load(&last, device)?;
        let bytes = read_file(&last)?;
        let (tensors, meta) = read_safetensors(&last, &bytes)?;
        done = meta
            .get("improve_iteration")
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| msg!("{}: metadata improve_iteration is missing", last.display()))?;
        adam.load_state(read_adam(&last, &tensors, &meta)?, device);
        eprintln!("improve: resumed after iteration {done}");
    }
    // Nearest-frontier's validation steps, once.
    let reference: Vec<f64> = mix
        .iter()
        .map(|e| {
            mean_steps(
                &env_task(task, e),
                cfg.eval_seed,
                e.eval_episodes,
                Behaviour::Expert,
            )
            .map(|r| r.0)
        })
        .collect::<Result<_>>()?;
    let mut best_score: Option<f64> = std::fs::read_to_string(&best_json)
        .ok()
        .and_then(|t| t.trim().parse().ok());
    // The data of finished iterations.
    let mut sets: Vec<Option<ReturnSet>> = vec![None; mix.len()];
    let join = |sets: &mut Vec<Option<ReturnSet>>, j: usize, s: &ReturnSet| -> Result<()> {
        match &mut sets[j] {
            Some(all) => all.extend(s).map_err(|e| msg!("{e}")),
            None => {
                sets[j] = Some(s.clone());
                Ok(())
            }
        }
    };
    for it in 0..done {
        for j in 0..mix.len() {
            let s = ReturnSet::load(&file_of(j, it)).map_err(|e| msg!("{e}"))?;
            join(&mut sets, j, &s)?;
        }
    }
    let policy_labels = cfg.continuation == Continuation::Policy;
    for it in done..cfg.iterations {
        let t0 = Instant::now();
        let sc = scorer(&policy)?;
        let behaviour = if it == 0 && !policy_labels {
            Behaviour::Expert
        } else {
            Behaviour::Policy(&sc)
        };
        let continuation = if policy_labels {
            Behaviour::Policy(&sc)
        } else {
            Behaviour::Expert
        };
        let mut fresh = Vec::new();
        for (j, e) in mix.iter().enumerate() {
            let path = file_of(j, it);
            let s = if path.exists() {
                ReturnSet::load(&path).map_err(|x| msg!("{x}"))?
            } else {
                let s = collect(cfg, task, j, e, it, behaviour, continuation)?;
                s.save(&path).map_err(|x| msg!("{x}"))?;
                s
            };
            fresh.push(s);
        }
        let t_collect = t0.elapsed().as_secs_f64();
        // How the policy before this fit picks on the new states.
        let (mut hit, mut exc, mut n) = (0.0, 0.0, 0usize);
        let (mut e_hit, mut e_exc, mut e_n) = (0.0, 0.0, 0usize);
        for s in &fresh {
            let idx: Vec<usize> = (0..s.len()).collect();
            let (h, x) = expert_quality(s, &idx);
            e_hit += h * s.len() as f64;
            e_exc += x * s.len() as f64;
            e_n += s.len();
        }
        if it > 0 {
            for s in &fresh {
                let idx: Vec<usize> = (0..s.len()).collect();
                let (h, x) = pick_quality(&policy, s, &idx);
                hit += h * s.len() as f64;
                exc += x * s.len() as f64;
                n += s.len();
            }
        }
        for (j, s) in fresh.iter().enumerate() {
            join(&mut sets, j, s)?;
        }
        // Fit on everything collected so far.
        let t1 = Instant::now();
        let (mut train, mut held) = (Vec::new(), Vec::new());
        for s in &sets {
            let (mut t, mut h) = (Vec::new(), Vec::new());
            if let Some(s) = s {
                for i in 0..s.len() {
                    if held_out(cfg, s.episode(i)) {
                        h.push(i);
                    } else {
                        t.push(i);
                    }
                }
            }
            train.push(t);
            held.push(h);
        }
        let fs;
        (policy, fs) = fit(cfg, policy, &mut adam, &sets, (&train, &held), it, device);
        let t_fit = t1.elapsed().as_secs_f64();
        // Validate.
        let t2 = Instant::now();
        let sc = scorer(&policy)?;
        let mut validation = Vec::new();
        let mut score = 0.0;
        for (e, &nf) in mix.iter().zip(&reference) {
            let (m, _) = mean_steps(
                &env_task(task, e),
                cfg.eval_seed,
                e.eval_episodes,
                Behaviour::Policy(&sc),
            )?;
            score += m / nf / mix.len() as f64;
            validation.push((e.env.clone(), m, nf));
        }
        let st = IterationStats {
            iteration: it + 1,
            collected: fresh.iter().map(|s| s.len()).collect(),
            train_loss: fs.train_loss,
            kept_epoch: fs.kept_epoch,
            held_out_excess: fs.held_out,
            held_out_per_epoch: fs.per_epoch.clone(),
            fresh_best_pick: if n > 0 { hit / n as f64 } else { f64::NAN },
            fresh_excess: if n > 0 { exc / n as f64 } else { f64::NAN },
            expert_best_pick: e_hit / e_n.max(1) as f64,
            expert_excess: e_exc / e_n.max(1) as f64,
            validation,
            score,
            seconds: [t_collect, t_fit, t2.elapsed().as_secs_f64()],
        };
        let mut meta = HashMap::new();
        meta.insert("improve_iteration".to_string(), (it + 1).to_string());
        if best_score.is_none_or(|b| score < b) {
            policy.save(&best_path, &Default::default())?;
            crate::run::write_atomic(&best_json, score.to_string().as_bytes())?;
            best_score = Some(score);
        }
        save_with_adam(&policy, &adam, &last, meta)?;
        log(&st)?;
    }
    if best_path.exists() {
        let mut p = FrontierPolicy::load(&best_path, device)?;
        p.config.side = policy.config().side;
        Ok(p)
    } else {
        Ok(policy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_learning::nets::FrontierPolicyConfig;
    use fnav_mapping::Replan;

    /// The loss is zero for logits equal to the targets up to a per-decision shift, ignores
    /// masked candidates, and is positive otherwise.
    #[test]
    fn centred_mse_is_shift_invariant_and_masked() {
        let d = fnav_learning::default_device();
        let t = |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v, [2, 3]), &d);
        let valid = Tensor::<2, Bool>::from_data(
            TensorData::new(vec![true, true, false, true, true, true], [2, 3]),
            &d,
        );
        let targets = t(vec![0.0, -1.0, 0.0, -2.0, 0.0, -0.5]);
        let shifted = t(vec![5.0, 4.0, -1e8, 1.0, 3.0, 2.5]);
        let l = centred_mse(shifted, targets.clone(), valid.clone()).into_scalar::<f32>();
        assert!(l.abs() < 1e-6, "{l}");
        let wrong = t(vec![0.0, 0.0, 0.0, -2.0, 0.0, -0.5]);
        let l = centred_mse(wrong, targets, valid).into_scalar::<f32>();
        // Decision 0's errors (0, 1) centred are (-0.5, 0.5): 0.5 over 5 valid entries.
        assert!((l - 0.1).abs() < 1e-6, "{l}");
    }

    /// Truncated labels ([`ImproveConfig::horizon`]): a horizon past every episode's end
    /// gives the full labels exactly; a short one gives labels that differ, and each is at
    /// least the steps of its own first leg and at most the budget. Nearest-frontier collects
    /// and continues (the oracle tail's scale is its own episode over the oracle's tour).
    #[test]
    fn a_horizon_truncates_the_labels_and_adds_the_oracle_tail() {
        let task = FrontierTaskConfig {
            max_candidates: 8,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let (mut differs, mut labels) = (0, 0);
        for seed in 0..4 {
            let e = Behaviour::Expert;
            let full = run_episode(&task, seed, e, e, 0.0, LabelRule::every(1.0, 0), 9).unwrap();
            let past =
                run_episode(&task, seed, e, e, 0.0, LabelRule::every(1.0, u32::MAX), 9).unwrap();
            let cut = run_episode(&task, seed, e, e, 0.0, LabelRule::every(1.0, 10), 9).unwrap();
            assert_eq!(full.steps, cut.steps);
            assert_eq!(full.data.len(), past.data.len());
            assert_eq!(full.data.len(), cut.data.len());
            let mut t = FrontierTask::new(task.clone()).unwrap();
            t.reset(seed);
            for i in 0..full.data.len() {
                assert_eq!(
                    full.data.returns(i),
                    past.data.returns(i),
                    "seed {seed} {i}"
                );
                for (k, &q) in cut.data.returns(i).iter().enumerate() {
                    let mut c = t.clone();
                    let now = c.steps();
                    let first = c.step(k).unwrap().steps;
                    assert!(
                        q >= first && q <= task.max_steps - now,
                        "seed {seed} {i} {k}: {q}"
                    );
                    labels += 1;
                }
                differs += (full.data.returns(i) != cut.data.returns(i)) as usize;
                t.step(0).unwrap();
            }
        }
        assert!(
            labels > 100 && differs > 10,
            "{labels} labels, {differs} differ"
        );
    }

    /// Unscaled oracle labels ([`TailScale::Oracle`]) with a horizon of one step: each label
    /// is what a copy of the task takes for that candidate's decision plus the oracle's tour
    /// of the rest from there, replayed by hand; the scaled labels of the same decisions
    /// differ (nearest-frontier takes more steps than the oracle's tour).
    #[test]
    fn unscaled_oracle_labels_are_one_decision_and_the_oracles_tour() {
        let task = FrontierTaskConfig {
            max_candidates: 8,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let e = Behaviour::Expert;
        let (mut labels, mut differs) = (0, 0);
        for seed in 0..3 {
            let run = |scale| {
                let labels = LabelRule {
                    scale,
                    ..LabelRule::every(1.0, 1)
                };
                run_episode(&task, seed, e, e, 0.0, labels, 9).unwrap()
            };
            let (own, scaled) = (run(TailScale::Oracle), run(TailScale::Continuation));
            assert_eq!(own.data.len(), scaled.data.len());
            let mut t = FrontierTask::new(task.clone()).unwrap();
            t.reset(seed);
            let mut oracle = OracleTail::new(&t);
            for i in 0..own.data.len() {
                for (k, &q) in own.data.returns(i).iter().enumerate() {
                    let mut c = t.clone();
                    let first = c.step(k).unwrap().steps;
                    let rest = if c.done() { 0 } else { oracle.cost(&c) };
                    assert_eq!(q, first + rest, "seed {seed} decision {i} candidate {k}");
                    labels += 1;
                }
                differs += (own.data.returns(i) != scaled.data.returns(i)) as usize;
                t.step(0).unwrap();
            }
        }
        assert!(
            labels > 100 && differs > 10,
            "{labels} labels, {differs} differ"
        );
    }

    /// Coupled labels ([`ImproveConfig::coupled`], here an env's own setting): every labelled
    /// decision of a nearest-frontier episode carries `coupled_returns_to_go` of that state,
    /// replayed on a task of its own, and some differ from the uncoupled labels.
    #[test]
    fn coupled_labels_are_the_tasks_coupled_returns() {
        let task = FrontierTaskConfig {
            env: "FrontierNav-Floorplan-16x16-v0".into(),
            max_candidates: 6,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let cfg = ImproveConfig::default();
        let env = ImproveEnv {
            coupled: Some(true),
            ..Default::default()
        };
        assert!(cfg.label_rule(&env).coupled && !cfg.label_rule(&ImproveEnv::default()).coupled);
        let e = Behaviour::Expert;
        let (mut differs, mut checked) = (0, 0);
        for seed in 0..3 {
            let coupled = run_episode(&task, seed, e, e, 0.0, cfg.label_rule(&env), 9).unwrap();
            let plain = run_episode(&task, seed, e, e, 0.0, LabelRule::every(1.0, 0), 9).unwrap();
            let mut t = FrontierTask::new(task.clone()).unwrap();
            t.reset(seed);
            let (mut scratch, mut order, mut q) = (None, Vec::new(), Vec::new());
            for i in 0..coupled.data.len() {
                coupled_returns_to_go(&t, t.count(), &mut scratch, &mut order, &mut q);
                assert_eq!(coupled.data.returns(i), &q[..], "seed {seed} decision {i}");
                differs += (coupled.data.returns(i) != plain.data.returns(i)) as usize;
                checked += 1;
                t.step(0).unwrap();
            }
            assert!(t.done());
        }
        assert!(
            checked > 30 && differs > 3,
            "{checked} decisions, {differs} differ"
        );
    }

    /// Averaged labels ([`ImproveConfig::rollouts`]): with no randomisation the mean of 4
    /// rollouts is the single deterministic rollout's label exactly; randomised, the labels
    /// change on some decisions but stay within the budget, and candidate labels average what
    /// a randomised continuation takes, so they are never below the candidate's first leg.
    #[test]
    fn averaged_labels_are_the_mean_of_randomised_rollouts() {
        let task = FrontierTaskConfig {
            env: "FrontierNav-Floorplan-16x16-v0".into(),
            max_candidates: 6,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let e = Behaviour::Expert;
        let rule = |rollouts, rollout_epsilon| LabelRule {
            rollouts,
            rollout_epsilon,
            ..LabelRule::every(1.0, 0)
        };
        let (mut differs, mut checked) = (0, 0);
        for seed in 0..3 {
            let one = run_episode(&task, seed, e, e, 0.0, rule(1, 0.0), 9).unwrap();
            let same = run_episode(&task, seed, e, e, 0.0, rule(4, 0.0), 9).unwrap();
            let mixed = run_episode(&task, seed, e, e, 0.0, rule(4, 0.3), 9).unwrap();
            assert_eq!(one.data.len(), same.data.len());
            assert_eq!(one.data.len(), mixed.data.len());
            let mut t = FrontierTask::new(task.clone()).unwrap();
            t.reset(seed);
            for i in 0..one.data.len() {
                assert_eq!(one.data.returns(i), same.data.returns(i), "seed {seed} {i}");
                for (k, &q) in mixed.data.returns(i).iter().enumerate() {
                    let first = t.clone().step(k).unwrap().steps;
                    assert!(
                        q >= first && q <= task.max_steps,
                        "seed {seed} {i} {k}: {q}"
                    );
                }
                differs += (one.data.returns(i) != mixed.data.returns(i)) as usize;
                checked += 1;
                t.step(0).unwrap();
            }
        }
        assert!(
            checked > 30 && differs > 5,
            "{checked} decisions, {differs} differ"
        );
        let bad = ImproveConfig {
            rollouts: 4,
            horizon: 50,
            ..Default::default()
        };
        let err = bad.validate(&task).unwrap_err().to_string();
        assert!(err.contains("rollouts"), "{err}");
    }

    /// An env's own horizon replaces the stage's for that env only: with the stage at 10, an
    /// env that says 0 collects the full labels of a stage at 0, and one that says nothing the
    /// truncated labels of the stage's 10, which differ.
    #[test]
    fn an_envs_horizon_overrides_the_stages() {
        let task = FrontierTaskConfig {
            max_candidates: 8,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let labels = |stage: u32, own: Option<u32>| {
            let cfg = ImproveConfig {
                iterations: 1,
                horizon: stage,
                ..Default::default()
            };
            let e = ImproveEnv {
                episodes: 6,
                horizon: own,
                ..Default::default()
            };
            let set = collect(&cfg, &task, 0, &e, 0, Behaviour::Expert, Behaviour::Expert);
            let set = set.unwrap();
            (0..set.len())
                .map(|i| set.returns(i).to_vec())
                .collect::<Vec<_>>()
        };
        let full = labels(0, None);
        let cut = labels(10, None);
        assert!(full.len() > 50, "{} decisions", full.len());
        assert_ne!(full, cut);
        assert_eq!(labels(10, Some(0)), full);
        assert_eq!(labels(0, Some(10)), cut);
    }

    /// Labels that the policy's own rollouts finish: with the same policy deciding the
    /// episode (no random picks), the label of the policy's first pick is the episode's length,
    /// and the label of nearest-frontier's first candidate is what a copy of the task takes
    /// with that candidate first and the policy after it. A fresh network's picks differ from
    /// nearest-frontier's, so labels finished by nearest-frontier fail the first check.
    #[test]
    fn policy_continuation_labels_are_the_policys_cost_to_go() {
        let task = FrontierTaskConfig {
            max_candidates: 8,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let device = fnav_learning::default_device();
        let net = FrontierPolicyConfig {
            side: 40,
            max_candidates: 8,
            ..Default::default()
        }
        .init(&device, 5)
        .unwrap();
        let sc = scorer(&net).unwrap();
        let (mut checked, mut differs) = (0, 0);
        for seed in 0..6 {
            let policy = Behaviour::Policy(&sc);
            let run = run_episode(
                &task,
                seed,
                policy,
                policy,
                0.0,
                LabelRule::every(1.0, 0),
                9,
            )
            .unwrap();
            let expert = run_episode(
                &task,
                seed,
                policy,
                Behaviour::Expert,
                0.0,
                LabelRule::every(1.0, 0),
                9,
            )
            .unwrap();
            assert_eq!(
                (run.steps, run.data.len()),
                (expert.steps, expert.data.len())
            );
            let mut t = FrontierTask::new(task.clone()).unwrap();
            t.reset(seed);
            let first = pick(Some(&mut sc.clone()), &t);
            assert_eq!(run.data.returns(0)[first], run.steps, "seed {seed}");
            // Candidate 0 first, then the policy, replayed by hand.
            let mut copy = t.clone();
            let mut mine = sc.clone();
            copy.step(0).unwrap();
            while !copy.done() {
                let k = pick(Some(&mut mine), &copy);
                copy.step(k).unwrap();
            }
            assert_eq!(run.data.returns(0)[0], copy.steps(), "seed {seed}");
            differs += (run.data.returns(0) != expert.data.returns(0)) as usize;
            checked += 1;
        }
        assert_eq!(checked, 6);
        assert!(differs >= 3, "{differs} of 6 first decisions differ");
    }

    /// The fit learns: on decisions labelled by rollouts, a fresh network fitted to the
    /// cost-to-go picks a best candidate more often than nearest-frontier does and with less
    /// excess. Untrained, its picks are near random among 8 candidates (far worse than
    /// nearest-frontier), so the test fails if the targets, the loss or the gradient are wrong.
    #[test]
    fn the_fit_beats_the_experts_picks_on_its_training_decisions() {
        let task = FrontierTaskConfig {
            max_candidates: 8,
            replan: Replan::OnChange,
            ..Default::default()
        };
        let cfg = ImproveConfig {
            iterations: 1,
            epochs: 25,
            step_unit: 2.0,
            learning_rate: 2e-3,
            ..Default::default()
        };
        let env = ImproveEnv {
            episodes: 24,
            ..Default::default()
        };
        let set = collect(
            &cfg,
            &task,
            0,
            &env,
            0,
            Behaviour::Expert,
            Behaviour::Expert,
        )
        .unwrap();
        assert!(set.len() > 300, "{}", set.len());
        let idx: Vec<usize> = (0..set.len()).collect();
        let (mut e_hit, mut e_exc) = (0usize, 0.0);
        for &i in &idx {
            let q = set.returns(i);
            let best = *q.iter().min().unwrap();
            e_hit += (q[0] == best) as usize;
            e_exc += (q[0] - best) as f64;
        }
        let (e_hit, e_exc) = (e_hit as f64 / idx.len() as f64, e_exc / idx.len() as f64);
        let device = fnav_learning::default_device();
        let net = FrontierPolicyConfig {
            side: set.layout().side,
            max_candidates: 8,
            ..Default::default()
        }
        .init(&device, 3)
        .unwrap();
        let (hit0, _) = pick_quality(&net, &set, &idx);
        let mut adam = Adam::new(0.9, 0.999, cfg.adam_epsilon);
        let sets = vec![Some(set)];
        let train = vec![idx.clone()];
        let (net, _) = fit(&cfg, net, &mut adam, &sets, (&train, &[vec![]]), 0, &device);
        let set = sets[0].as_ref().unwrap();
        let (hit, exc) = pick_quality(&net, set, &idx);
        assert!(hit0 < e_hit - 0.2, "untrained {hit0} vs expert {e_hit}");
        assert!(
            hit > e_hit + 0.03 && exc < e_exc,
            "fit {hit}/{exc} vs expert {e_hit}/{e_exc}"
        );
    }

    /// Training seeds skip held-out layouts (checked with the layout probe, not the filter the
    /// code uses) and no seed is used by two iterations.
    #[test]
    fn training_seeds_skip_held_out_layouts_and_never_repeat() {
        let cfg = ImproveConfig {
            iterations: 3,
            ..Default::default()
        };
        let e = ImproveEnv {
            episodes: 50,
            ..Default::default()
        };
        let mut probe = fnav_tasks::seeds::LayoutProbe::new(fnav_world::make(&e.env).unwrap());
        let mut seen = std::collections::HashSet::new();
        for it in 0..3 {
            let s = training_seeds(&cfg, &e, it).unwrap();
            assert_eq!(s.len(), 50);
            for x in s {
                assert!(!probe.held_out(x), "seed {x} is a held-out layout");
                assert!(seen.insert(x), "seed {x} used twice");
            }
        }
        assert!(*seen.iter().max().unwrap() > 149, "some seeds were skipped");
    }

    #[test]
    fn bad_settings_are_named() {
        let task = FrontierTaskConfig::default();
        let ok = ImproveConfig {
            iterations: 2,
            ..Default::default()
        };
        ok.validate(&task).unwrap();
        for (bad, needle) in [
            (
                ImproveConfig {
                    epsilon: 1.5,
                    ..ok.clone()
                },
                "epsilon",
            ),
            (
                ImproveConfig {
                    envs: vec![ImproveEnv {
                        env: "FrontierNav-Nope-v0".into(),
                        ..Default::default()
                    }],
                    ..ok.clone()
                },
                "envs[0]",
            ),
            (
                ImproveConfig {
                    coupled: true,
                    horizon: 50,
                    ..ok.clone()
                },
                "coupled",
            ),
            (
                ImproveConfig {
                    coupled: true,
                    continuation: Continuation::Policy,
                    ..ok.clone()
                },
                "continuation",
            ),
            (
                ImproveConfig {
                    first_seed: 89_990,
                    ..ok.clone()
                },
                "training",
            ),
            (
                ImproveConfig {
                    envs: vec![ImproveEnv {
                        label_prob: 0.0,
                        ..Default::default()
                    }],
                    ..ok
                },
                "label_prob",
            ),
        ] {
            let e = bad.validate(&task).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
    }
}
