//! Action distributions: a masked categorical for discrete actions and a diagonal Gaussian with a
//! state-independent log-std for continuous ones.
//!
//! Each distribution has two faces. The tensor functions (`*_log_prob`, `*_entropy`) run inside
//! the PPO loss and carry gradients. The slice functions (`sample_*`, `*_argmax`, `*_mean`) run
//! during rollouts on host copies of the network outputs, draw from the trainer's seeded RNG and
//! return the log-probability of what they drew, so sampling never touches a backend RNG.

use burn::tensor::activation::log_softmax;
use burn::tensor::{Bool, Int, Tensor};
use rand::Rng;

/// The logit given to masked (unavailable) actions: so negative that `exp` underflows to zero
/// probability, yet finite so `0 * logit` stays 0 in the entropy.
pub const MASKED_LOGIT: f32 = -1.0e8;

/// `ln(2 pi)`, used by the Gaussian's density and entropy.
const LN_2PI: f32 = 1.837_877_1;

/// Replaces the logits of masked actions (`mask` false) by [`MASKED_LOGIT`].
///
/// `logits` and `mask` are `[batch, actions]`; without a mask the logits are returned as is.
pub fn mask_logits(logits: Tensor<2>, mask: Option<Tensor<2, Bool>>) -> Tensor<2> {
    match mask {
        Some(mask) => logits.mask_fill(mask.bool_not(), MASKED_LOGIT),
        None => logits,
    }
}

/// Log-probabilities `[batch]` of `actions` (`[batch]`, action indices) under the masked
/// categorical with `logits` `[batch, actions]`.
pub fn categorical_log_prob(
    logits: Tensor<2>,
    mask: Option<Tensor<2, Bool>>,
    actions: Tensor<1, Int>,
) -> Tensor<1> {
    let [batch, _] = logits.dims();
    let log_p = log_softmax(mask_logits(logits, mask), 1);
    log_p
        .gather(1, actions.reshape([batch, 1]))
        .reshape([batch])
}

/// Entropies `[batch]` of the masked categoricals with `logits` `[batch, actions]`; masked
/// actions contribute nothing.
pub fn categorical_entropy(logits: Tensor<2>, mask: Option<Tensor<2, Bool>>) -> Tensor<1> {
    let [batch, _] = logits.dims();
    let log_p = log_softmax(mask_logits(logits, mask), 1);
    let p = log_p.clone().exp();
    (p * log_p).sum_dim(1).reshape([batch]).neg()
}

/// Host-side log-softmax of one row of logits under an optional mask, in `f32`.
fn masked_log_softmax(logits: &[f32], mask: Option<&[bool]>) -> Vec<f32> {
    let allowed = |a: usize| mask.is_none_or(|m| m[a]);
    let masked: Vec<f32> = (0..logits.len())
        .map(|a| if allowed(a) { logits[a] } else { MASKED_LOGIT })
        .collect();
    let max = masked.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = masked.iter().map(|&l| (l - max).exp()).sum();
    let log_sum = max + sum.ln();
    masked.iter().map(|&l| l - log_sum).collect()
}

/// Draws one action from the masked categorical with `logits` (one row) and returns it with
/// its log-probability. A masked action is never drawn while any action is allowed.
///
/// # Panics
///
/// Panics if `logits` is empty or the mask has another length.
pub fn sample_categorical<R: Rng + ?Sized>(
    logits: &[f32],
    mask: Option<&[bool]>,
    rng: &mut R,
) -> (u32, f32) {
    assert!(!logits.is_empty(), "sample_categorical: no actions");
    if let Some(m) = mask {
        assert_eq!(m.len(), logits.len(), "sample_categorical: mask length");
    }
    let log_p = masked_log_softmax(logits, mask);
    let allowed = |a: usize| mask.is_none_or(|m| m[a]);
    let u: f32 = rng.random();
    let mut cumulative = 0.0f32;
    let mut last_allowed = 0;
    for (a, lp) in log_p.iter().enumerate() {
        if !allowed(a) {
            continue;
        }
        last_allowed = a;
        cumulative += lp.exp();
        if u < cumulative {
            return (a as u32, *lp);
        }
    }
    // Rounding left `cumulative` just below `u`: take the last allowed action.
    (last_allowed as u32, log_p[last_allowed])
}

/// The most likely allowed action of the masked categorical with `logits` (one row), with its
/// log-probability; ties go to the lowest index.
pub fn categorical_argmax(logits: &[f32], mask: Option<&[bool]>) -> (u32, f32) {
    let log_p = masked_log_softmax(logits, mask);
    let allowed = |a: usize| mask.is_none_or(|m| m[a]);
    let mut best = None::<usize>;
    for a in 0..logits.len() {
        if allowed(a) && best.is_none_or(|b| log_p[a] > log_p[b]) {
            best = Some(a);
        }
    }
    let best = best.unwrap_or(0);
    (best as u32, log_p[best])
}

/// Log-densities `[batch]` of `actions` `[batch, dim]` under the diagonal Gaussian with
/// `mean` `[batch, dim]` and `log_std` `[1, dim]` (the same for every row) or `[batch, dim]`.
pub fn gaussian_log_prob(mean: Tensor<2>, log_std: Tensor<2>, actions: Tensor<2>) -> Tensor<1> {
    let [batch, _] = mean.dims();
    let z = (actions - mean) * log_std.clone().neg().exp();
    let per_dim = z.powi_scalar(2).mul_scalar(-0.5) - log_std - LN_2PI * 0.5;
    per_dim.sum_dim(1).reshape([batch])
}

/// Mean entropy of the diagonal Gaussian over the rows of `log_std` (`[1, dim]` or
/// `[batch, dim]`): `sum_j (0.5 + 0.5 ln(2 pi) + log_std_j)`, as a one-element tensor.
pub fn gaussian_entropy(log_std: Tensor<2>) -> Tensor<1> {
    let [rows, _] = log_std.dims();
    log_std
        .add_scalar(0.5 + 0.5 * LN_2PI)
        .sum()
        .div_scalar(rows as f32)
}

/// One standard-normal draw (Box-Muller) from the trainer's RNG.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    // 1 - u lies in (0, 1], so the logarithm is finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

/// Host-side log-density of `action` under the diagonal Gaussian (`mean`, `log_std`).
pub fn gaussian_log_prob_host(mean: &[f32], log_std: &[f32], action: &[f32]) -> f32 {
    mean.iter()
        .zip(log_std)
        .zip(action)
        .map(|((m, ls), a)| {
            let z = (a - m) * (-ls).exp();
            -0.5 * z * z - ls - 0.5 * LN_2PI
        })
        .sum()
}

/// Draws one action from the diagonal Gaussian (`mean`, `log_std`, one row each) into `out`
/// and returns its log-density.
pub fn sample_gaussian<R: Rng + ?Sized>(
    mean: &[f32],
    log_std: &[f32],
    rng: &mut R,
    out: &mut [f32],
) -> f32 {
    for ((o, m), ls) in out.iter_mut().zip(mean).zip(log_std) {
        *o = m + ls.exp() * standard_normal(rng);
    }
    gaussian_log_prob_host(mean, log_std, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn device() -> Device {
        crate::default_device()
    }

    fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    #[test]
    fn categorical_log_prob_and_entropy_match_brute_force() {
        let dev = device();
        let logits = [0.5f32, -1.0, 2.0, 0.0, 1.0, 1.0, 1.0, -3.0];
        let mask = [true, true, false, true, true, false, true, true];
        let logits_t = Tensor::<2>::from_data(TensorData::new(logits.to_vec(), [2, 4]), &dev);
        let mask_t = Tensor::<2, Bool>::from_data(TensorData::new(mask.to_vec(), [2, 4]), &dev);
        let actions = Tensor::<1, Int>::from_data(TensorData::new(vec![3i64, 2], [2]), &dev);
        let lp = to_vec(categorical_log_prob(
            logits_t.clone(),
            Some(mask_t.clone()),
            actions,
        ));
        let ent = to_vec(categorical_entropy(logits_t, Some(mask_t)));
        for row in 0..2 {
            let l = &logits[row * 4..row * 4 + 4];
            let m = &mask[row * 4..row * 4 + 4];
            let z: f64 = (0..4).filter(|&a| m[a]).map(|a| (l[a] as f64).exp()).sum();
            let p = |a: usize| if m[a] { (l[a] as f64).exp() / z } else { 0.0 };
            let action = [3, 2][row];
            assert!((lp[row] as f64 - p(action).ln()).abs() < 1e-5);
            let h: f64 = (0..4).filter(|&a| m[a]).map(|a| -p(a) * p(a).ln()).sum();
            assert!((ent[row] as f64 - h).abs() < 1e-5, "{} vs {h}", ent[row]);
        }
        // A masked action carries no probability at all.
        let dev = device();
        let logits_t = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 5.0], [1, 2]), &dev);
        let mask_t = Tensor::<2, Bool>::from_data(TensorData::new(vec![true, false], [1, 2]), &dev);
        let actions = Tensor::<1, Int>::from_data(TensorData::new(vec![1i64], [1]), &dev);
        let lp = to_vec(categorical_log_prob(logits_t, Some(mask_t), actions));
        assert!(lp[0].exp() == 0.0);
    }

    #[test]
    fn categorical_sampling_follows_probabilities_and_respects_masks() {
        let logits = [1.0f32, 0.0, 3.0, -1.0];
        let mask = [true, true, false, true];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut counts = [0usize; 4];
        let draws = 200_000;
        for _ in 0..draws {
            let (a, lp) = sample_categorical(&logits, Some(&mask), &mut rng);
            counts[a as usize] += 1;
            // The log-probability returned with the draw, by hand over the allowed actions.
            let z: f64 = [0, 1, 3].iter().map(|&b| (logits[b] as f64).exp()).sum();
            let expected = (logits[a as usize] as f64).exp() / z;
            assert!(
                (lp as f64 - expected.ln()).abs() < 1e-5,
                "{lp} vs {}",
                expected.ln()
            );
        }
        assert_eq!(counts[2], 0, "a masked action was sampled");
        let z: f64 = [0, 1, 3].iter().map(|&a| (logits[a] as f64).exp()).sum();
        for a in [0, 1, 3] {
            let p = (logits[a] as f64).exp() / z;
            let freq = counts[a] as f64 / draws as f64;
            assert!((freq - p).abs() < 0.005, "action {a}: {freq} vs {p}");
        }
        assert_eq!(categorical_argmax(&logits, Some(&mask)).0, 0);
        assert_eq!(categorical_argmax(&logits, None).0, 2);
    }

    #[test]
    fn gaussian_matches_closed_forms() {
        let dev = device();
        let mean = [0.5f32, -1.0, 0.0, 2.0];
        let log_std = [-0.5f32, 0.3];
        let actions = [0.0f32, 0.0, 1.0, 2.5];
        let lp = to_vec(gaussian_log_prob(
            Tensor::from_data(TensorData::new(mean.to_vec(), [2, 2]), &dev),
            Tensor::from_data(TensorData::new(log_std.to_vec(), [1, 2]), &dev),
            Tensor::from_data(TensorData::new(actions.to_vec(), [2, 2]), &dev),
        ));
        // Per-row log-stds: the same rows given explicitly give the same densities.
        let rows = to_vec(gaussian_log_prob(
            Tensor::from_data(TensorData::new(mean.to_vec(), [2, 2]), &dev),
            Tensor::from_data(TensorData::new([log_std, log_std].concat(), [2, 2]), &dev),
            Tensor::from_data(TensorData::new(actions.to_vec(), [2, 2]), &dev),
        ));
        assert_eq!(rows, lp);
        for row in 0..2 {
            let mut expected = 0.0f64;
            for j in 0..2 {
                let s = (log_std[j] as f64).exp();
                let x = (actions[row * 2 + j] - mean[row * 2 + j]) as f64;
                expected += (-(x * x) / (2.0 * s * s)).exp().ln()
                    - (s * (2.0 * std::f64::consts::PI).sqrt()).ln();
            }
            assert!((lp[row] as f64 - expected).abs() < 1e-5);
            let host = gaussian_log_prob_host(
                &mean[row * 2..row * 2 + 2],
                &log_std,
                &actions[row * 2..row * 2 + 2],
            );
            assert!((host as f64 - expected).abs() < 1e-5);
        }
        let ent = to_vec(gaussian_entropy(Tensor::from_data(
            TensorData::new(log_std.to_vec(), [1, 2]),
            &dev,
        )));
        // Two rows: the mean of their entropies.
        let two = to_vec(gaussian_entropy(Tensor::from_data(
            TensorData::new(
                vec![log_std[0], log_std[1], log_std[0] + 1.0, log_std[1] + 1.0],
                [2, 2],
            ),
            &dev,
        )));
        assert!((two[0] - ent[0] - 1.0).abs() < 1e-5, "{two:?} vs {ent:?}");
        let expected: f64 = log_std
            .iter()
            .map(|&ls| 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln() + ls as f64)
            .sum();
        assert!((ent[0] as f64 - expected).abs() < 1e-5);
    }

    #[test]
    fn gaussian_samples_have_the_right_moments() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mean, log_std) = ([1.0f32, -2.0], [0.0f32, (0.5f32).ln()]);
        let n = 100_000;
        let mut sum = [0.0f64; 2];
        let mut sq = [0.0f64; 2];
        let mut out = [0.0f32; 2];
        for _ in 0..n {
            let lp = sample_gaussian(&mean, &log_std, &mut rng, &mut out);
            assert!((lp - gaussian_log_prob_host(&mean, &log_std, &out)).abs() < 1e-6);
            for j in 0..2 {
                sum[j] += out[j] as f64;
                sq[j] += (out[j] as f64).powi(2);
            }
        }
        for j in 0..2 {
            let m = sum[j] / n as f64;
            let var = sq[j] / n as f64 - m * m;
            let std = (log_std[j] as f64).exp();
            assert!((m - mean[j] as f64).abs() < 0.01, "mean {m}");
            assert!((var.sqrt() - std).abs() < 0.01, "std {}", var.sqrt());
        }
    }
}
