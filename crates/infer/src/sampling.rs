//! Choosing an action from a policy's logits without burn: the argmax and the categorical
//! draw of `fnav-learning`'s `distributions` (`categorical_argmax`, `sample_categorical`
//! without a mask), operation for operation, so an explorer acting here takes the actions it
//! took there (a test in `fnav-agents` holds them equal), with no allocation.

use rand::Rng;

/// Log-softmax of `logits[a]`: `l - (max + ln(sum exp(l - max)))`, summed in order.
#[inline]
fn log_sum(logits: &[f32]) -> f32 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|&l| (l - max).exp()).sum();
    max + sum.ln()
}

/// The most likely action (ties to the lowest index), as `categorical_argmax(logits, None)`.
///
/// # Panics
/// If `logits` is empty.
pub fn argmax(logits: &[f32]) -> usize {
    assert!(!logits.is_empty(), "argmax: no actions");
    let ls = log_sum(logits);
    let mut best = 0;
    for a in 1..logits.len() {
        if logits[a] - ls > logits[best] - ls {
            best = a;
        }
    }
    best
}

/// One draw from the categorical with `logits` (one uniform `f32` from `rng`), as
/// `sample_categorical(logits, None, rng)`.
///
/// # Panics
/// If `logits` is empty.
pub fn sample<R: Rng + ?Sized>(logits: &[f32], rng: &mut R) -> usize {
    assert!(!logits.is_empty(), "sample: no actions");
    let ls = log_sum(logits);
    let u: f32 = rng.random();
    let mut cumulative = 0.0f32;
    for (a, &l) in logits.iter().enumerate() {
        cumulative += (l - ls).exp();
        if u < cumulative {
            return a;
        }
    }
    // Rounding left `cumulative` just below `u`: the last action.
    logits.len() - 1
}
