//! Generalised advantage estimation, GAE(lambda) (Schulman et al. 2016), as a pure function.
//!
//! Buffers are flat and time-major: entry `t * n + i` belongs to step `t` of env `i`.

/// Computes GAE(lambda) advantages and the matching returns (`advantage + value`).
///
/// - `rewards[t * n + i]`: reward received after the action of step `t` in env `i`;
/// - `values[t * n + i]`: the critic's value of the observation at step `t`;
/// - `dones[t * n + i]`: the episode ended with step `t` (terminated or truncated), so step
///   `t + 1` starts a new episode and nothing is bootstrapped across the boundary;
/// - `last_values[i]`: the critic's value of the observation after the last step.
///
/// Returns `(advantages, returns)`, both `[T * n]`.
///
/// # Panics
///
/// Panics if the slice lengths disagree (`rewards`, `values` and `dones` must have the same
/// length, a multiple of `last_values.len()`).
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = last_values.len();
    assert!(n > 0, "gae: no envs");
    assert_eq!(
        rewards.len(),
        values.len(),
        "gae: rewards and values differ in length"
    );
    assert_eq!(
        rewards.len(),
        dones.len(),
        "gae: rewards and dones differ in length"
    );
    assert_eq!(
        rewards.len() % n,
        0,
        "gae: length is not a multiple of the env count"
    );
    let steps = rewards.len() / n;
    let mut advantages = vec![0.0f32; rewards.len()];
    let mut running = vec![0.0f32; n];
    for t in (0..steps).rev() {
        for i in 0..n {
            let k = t * n + i;
            let next_value = if t + 1 == steps {
                last_values[i]
            } else {
                values[k + n]
            };
            let not_done = if dones[k] { 0.0 } else { 1.0 };
            let delta = rewards[k] + gamma * next_value * not_done - values[k];
            running[i] = delta + gamma * lambda * not_done * running[i];
            advantages[k] = running[i];
        }
    }
    let returns = advantages.iter().zip(values).map(|(a, v)| a + v).collect();
    (advantages, returns)
}

/// Bootstraps episodes cut off by a time limit: `rewards[i] += gamma * final_values[i]` where
/// `truncated[i]`, so that the return of the cut-off step stands for the rest of the episode
/// (the step is then treated as an end by [`gae`], which does not look across it).
///
/// # Panics
///
/// Panics if the three slices differ in length.
pub fn bootstrap_truncated(
    rewards: &mut [f32],
    truncated: &[bool],
    final_values: &[f32],
    gamma: f32,
) {
    assert_eq!(rewards.len(), truncated.len(), "bootstrap: lengths differ");
    assert_eq!(
        rewards.len(),
        final_values.len(),
        "bootstrap: lengths differ"
    );
    for ((r, &cut), &v) in rewards.iter_mut().zip(truncated).zip(final_values) {
        if cut {
            *r += gamma * v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The textbook definition for one env: A_t = sum_k (gamma lambda)^k delta_{t+k}, summed
    /// until the episode ends, written independently of the recursive form.
    fn naive_one_env(r: &[f32], v: &[f32], d: &[bool], last: f32, g: f32, l: f32) -> Vec<f32> {
        let steps = r.len();
        let value_after = |t: usize| if t + 1 == steps { last } else { v[t + 1] };
        let delta = |t: usize| {
            let bootstrap = if d[t] { 0.0 } else { g * value_after(t) };
            r[t] + bootstrap - v[t]
        };
        (0..steps)
            .map(|t| {
                let mut sum = 0.0f64;
                let mut weight = 1.0f64;
                for k in t..steps {
                    sum += weight * delta(k) as f64;
                    if d[k] {
                        break;
                    }
                    weight *= (g * l) as f64;
                }
                sum as f32
            })
            .collect()
    }

    #[test]
    fn matches_naive_loop_on_random_data() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..20 {
            let steps = rng.random_range(1..40);
            let n = rng.random_range(1..6);
            let len = steps * n;
            let rewards: Vec<f32> = (0..len).map(|_| rng.random_range(-1.0..1.0)).collect();
            let values: Vec<f32> = (0..len).map(|_| rng.random_range(-2.0..2.0)).collect();
            let dones: Vec<bool> = (0..len).map(|_| rng.random_bool(0.15)).collect();
            let last: Vec<f32> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let (gamma, lambda) = (rng.random_range(0.8..1.0), rng.random_range(0.0..1.0));
            let (adv, ret) = gae(&rewards, &values, &dones, &last, gamma, lambda);
            for i in 0..n {
                let pick = |xs: &[f32]| (0..steps).map(|t| xs[t * n + i]).collect::<Vec<_>>();
                let d: Vec<bool> = (0..steps).map(|t| dones[t * n + i]).collect();
                let expected =
                    naive_one_env(&pick(&rewards), &pick(&values), &d, last[i], gamma, lambda);
                for t in 0..steps {
                    let k = t * n + i;
                    assert!((adv[k] - expected[t]).abs() < 1e-4, "t={t} i={i}");
                    assert!((ret[k] - (expected[t] + values[k])).abs() < 1e-4);
                }
            }
        }
    }

    #[test]
    fn hand_computed_tiny_case() {
        // One env, three steps, the episode ends with step 1; gamma 0.5, lambda 0.5.
        // delta_2 = 1 + 0.5*4 - 3 = 0            A_2 = 0
        // delta_1 = 2 + 0     - 2 = 0 (done)     A_1 = 0
        // delta_0 = 0 + 0.5*2 - 1 = 0            A_0 = 0 + 0.25 * A_1 = 0
        let (adv, ret) = gae(
            &[0.0, 2.0, 1.0],
            &[1.0, 2.0, 3.0],
            &[false, true, false],
            &[4.0],
            0.5,
            0.5,
        );
        assert_eq!(adv, vec![0.0, 0.0, 0.0]);
        assert_eq!(ret, vec![1.0, 2.0, 3.0]);
        // Two steps, no done, gamma 1, lambda 1: the advantage is the discounted return minus V.
        // delta_1 = 1 + 10 - 0 = 11; delta_0 = 1 + 0 - 0 = 1; A_0 = 1 + 11 = 12.
        let (adv, ret) = gae(&[1.0, 1.0], &[0.0, 0.0], &[false, false], &[10.0], 1.0, 1.0);
        assert_eq!(adv, vec![12.0, 11.0]);
        assert_eq!(ret, vec![12.0, 11.0]);
        // Two envs interleaved, gamma 0.9, lambda 0.8; env 1 ends at step 0.
        // env 0: delta_1 = 1 + 0.9*1 - 0.5 = 1.4; delta_0 = 0 + 0.9*0.5 - 0 = 0.45;
        //        A_0 = 0.45 + 0.72 * 1.4 = 1.458.
        // env 1: delta_1 = 0 + 0.9*2 - 1 = 0.8; delta_0 = 1 - 0 = 1 (done); A_0 = 1.
        let (adv, _) = gae(
            &[0.0, 1.0, 1.0, 0.0],
            &[0.0, 0.0, 0.5, 1.0],
            &[false, true, false, false],
            &[1.0, 2.0],
            0.9,
            0.8,
        );
        let expected = [1.458, 1.0, 1.4, 0.8];
        for (a, e) in adv.iter().zip(expected) {
            assert!((a - e).abs() < 1e-6, "{adv:?}");
        }
    }
}
