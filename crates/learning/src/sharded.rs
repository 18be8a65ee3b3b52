//! Data-parallel gradients on one machine: a batch's loss cut into shards, each shard's part
//! differentiated on its own copy of the parameters on rayon's threads, the gradients summed.
//!
//! Why: one burn backward pass keeps about one core busy (Flex threads only the larger matrix
//! products), so on a 2-core machine half the CPU idled through every update. The copies are
//! fresh autodiff leaves under the same parameter ids, so the shards' graphs share no node
//! (burn runs a graph's backward under that graph's lock) and their gradients add up by id.
//! Summing in shard order keeps the result independent of the thread count; it differs from
//! one pass over the whole batch only in float rounding (tested in `tests/sharded_gradients.rs`).

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use rayon::prelude::*;

/// The gradient of `sum_i share_i * loss_i` over `shards` (`(shard, share)` pairs) with respect
/// to `module`'s parameters, and `sum_i share_i * stats_i`, where `loss(module, shard)` returns
/// a shard's scalar loss `[1]` and its statistics `[k]`. With shares that are each shard's
/// fraction of the batch and a loss that is a mean over the shard, this is the gradient of the
/// batch's mean loss. One shard runs on `module` itself, without copies.
pub fn sharded_gradients<M, S, F>(
    module: &M,
    shards: Vec<(S, f32)>,
    loss: F,
) -> (GradientsParams, Tensor<1>)
where
    M: Module,
    S: Send,
    F: Fn(&M, S) -> (Tensor<1>, Tensor<1>) + Sync,
{
    assert!(!shards.is_empty(), "sharded_gradients: no shard");
    if shards.len() == 1 {
        let (shard, share) = shards.into_iter().next().expect("one shard");
        let (l, stats) = loss(module, shard);
        let grads = GradientsParams::from_grads(l.mul_scalar(share).backward(), module);
        return (grads, stats.mul_scalar(share));
    }
    let jobs: Vec<(M, S, f32)> = shards
        .into_iter()
        .map(|(shard, share)| (module.clone().map(&mut FreshLeaves), shard, share))
        .collect();
    let parts: Vec<(GradientsParams, Tensor<1>)> = jobs
        .into_par_iter()
        .map(|(copy, shard, share)| {
            let (l, stats) = loss(&copy, shard);
            let grads = GradientsParams::from_grads(l.mul_scalar(share).backward(), &copy);
            (grads, stats.mul_scalar(share))
        })
        .collect();
    let mut parts = parts.into_iter();
    let (mut grads, mut stats) = parts.next().expect("two or more shards");
    for (g, s) in parts {
        add_grads(module, &mut grads, g);
        stats = stats + s;
    }
    (grads, stats)
}

/// Cuts `items` into up to `shards` consecutive parts of near-equal size (never an empty one),
/// each with its fraction of the items.
pub fn split<T>(items: &[T], shards: usize) -> Vec<(&[T], f32)> {
    let k = shards.clamp(1, items.len().max(1));
    let total = items.len().max(1) as f32;
    (0..k)
        .map(|i| {
            let part = &items[i * items.len() / k..(i + 1) * items.len() / k];
            (part, part.len() as f32 / total)
        })
        .collect()
}

/// Replaces every parameter tensor by a detached copy: a new autodiff leaf holding the same
/// values under the same parameter id, so a copy's graph shares no node with the original's
/// or another copy's. A parameter held fixed (no gradient, such as a scheduled log-std) stays
/// fixed.
struct FreshLeaves;

impl ModuleMapper for FreshLeaves {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        param.map(|t| {
            let trained = t.is_require_grad();
            let t = t.detach();
            if trained { t.require_grad() } else { t }
        })
    }
}

/// Adds `other`'s gradient of each of `module`'s parameters to `into`'s.
fn add_grads<M: Module>(module: &M, into: &mut GradientsParams, mut other: GradientsParams) {
    struct Add<'a> {
        into: &'a mut GradientsParams,
        other: &'a mut GradientsParams,
    }
    impl ModuleVisitor for Add<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let Some(b) = self.other.remove::<D>(param.id) else {
                return;
            };
            let sum = match self.into.remove::<D>(param.id) {
                Some(a) => a + b,
                None => b,
            };
            self.into.register(param.id, sum);
        }
    }
    module.visit(&mut Add {
        into,
        other: &mut other,
    });
}
