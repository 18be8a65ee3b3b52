//! The seed ranges of DESIGN.md ("Conventions for numbers") and the training layout schedule.
//!
//! Training uses layout seeds `0..90000` ([`TRAIN_SEEDS`]), validation (model choice, best
//! checkpoints) `90000..100000` ([`VALIDATION_SEED`]..[`EVAL_SEED`]), evaluation and benchmarks
//! `100000` and above ([`EVAL_SEED`]).

/// Layout seeds reserved for training: `0..TRAIN_SEEDS` (validation starts at 90000).
pub const TRAIN_SEEDS: u64 = 90_000;

/// First validation seed (best-checkpoint selection; training never uses 90000-99999).
pub const VALIDATION_SEED: u64 = 90_000;

/// First evaluation seed.
pub const EVAL_SEED: u64 = 100_000;

/// The layout seed of env `env`'s `episode`-th episode (0-based) after a reset with `seed`, for
/// `num_envs` envs: `(seed + env + episode * num_envs) mod 90000`.
pub fn train_layout_seed(seed: u64, env: usize, episode: u64, num_envs: usize) -> u64 {
    let k = (env as u64).wrapping_add(episode.wrapping_mul(num_envs as u64));
    (seed % TRAIN_SEEDS + k % TRAIN_SEEDS) % TRAIN_SEEDS
}

/// Checks evaluation seeds `seed..seed + n`: the last one, `seed + n - 1`, must exist, and
/// unless `any_seed` they must start at [`EVAL_SEED`] (100000): evaluation and benchmarks never
/// run on training or validation layouts (DESIGN.md) unless the caller explicitly allows it.
pub fn check_eval_range(seed: u64, n: u64, any_seed: bool) -> Result<(), String> {
    if seed.checked_add(n.saturating_sub(1)).is_none() {
        return Err(format!(
            "seed {seed} + {n} episodes runs past the last seed"
        ));
    }
    if seed < EVAL_SEED && !any_seed {
        return Err(format!(
            "seed {seed} is below 100000: training (0..90000) and validation (90000..100000) \
             use those layouts; evaluation starts at 100000 (pass --any-seed to look at them \
             anyway)"
        ));
    }
    Ok(())
}

/// Checks that training seeds `seed..seed + n` lie below 90000 (validation and evaluation
/// layouts come after).
pub fn check_training_range(seed: u64, n: u64) -> Result<(), String> {
    let end = seed.saturating_add(n);
    if end > TRAIN_SEEDS {
        return Err(format!(
            "training seeds {seed}..{end} must lie below 90000 (validation seeds are \
             90000-99999, evaluation seeds 100000 and above)"
        ));
    }
    Ok(())
}

/// Checks that validation seeds `seed..seed + n` lie in `90000..100000`; the message says
/// which ranges are which.
pub fn check_validation_range(seed: u64, n: u64) -> Result<(), String> {
    let end = seed.saturating_add(n);
    if seed < VALIDATION_SEED || end > EVAL_SEED {
        return Err(format!(
            "validation seeds {seed}..{end} must lie in 90000..100000 (evaluation seeds are \
             100000 and above, training seeds below 90000)"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `N` envs running `K` episodes each after a reset use `N * K` distinct training layouts
    /// (no env repeats another's layout before the training set is used up), all below 90000,
    /// forming one cyclic block from `S mod 90000`; with more episodes than layouts every
    /// layout is used equally often.
    #[test]
    fn training_schedules_use_distinct_layouts_below_validation() {
        for (s, n, k) in [
            (0u64, 8usize, 100u64),
            (89_990, 3, 7),
            (u64::MAX, 16, 50),
            (12, 1, 500),
        ] {
            let mut seen = std::collections::HashSet::new();
            for env in 0..n {
                for ep in 0..k {
                    let l = train_layout_seed(s, env, ep, n);
                    assert!(l < VALIDATION_SEED, "{l}");
                    assert!(
                        seen.insert(l),
                        "layout {l} repeats (S {s}, env {env}, episode {ep})"
                    );
                }
            }
            let start = s % TRAIN_SEEDS;
            let block: std::collections::HashSet<u64> = (0..n as u64 * k)
                .map(|i| (start + i) % TRAIN_SEEDS)
                .collect();
            assert_eq!(seen, block);
        }
        // 4 envs x 45000 episodes = twice the training set: each layout exactly twice.
        let mut count = vec![0u8; TRAIN_SEEDS as usize];
        for env in 0..4 {
            for ep in 0..45_000 {
                count[train_layout_seed(7, env, ep, 4) as usize] += 1;
            }
        }
        assert!(count.iter().all(|&c| c == 2));
    }

    #[test]
    fn eval_and_training_ranges() {
        assert!(check_eval_range(100_000, 1000, false).is_ok());
        let e = check_eval_range(99_999, 1, false).unwrap_err();
        assert!(e.contains("below 100000"), "{e}");
        assert!(check_eval_range(99_999, 1, true).is_ok());
        // The last seed exists: u64::MAX itself is a seed; one past it is not, allowed or not.
        assert!(check_eval_range(u64::MAX, 1, false).is_ok());
        for any in [false, true] {
            let e = check_eval_range(u64::MAX - 1, 3, any).unwrap_err();
            assert!(e.contains("past the last seed"), "{e}");
        }
        assert!(check_training_range(0, 90_000).is_ok());
        assert!(check_training_range(89_999, 2).is_err());
        assert!(check_training_range(u64::MAX, 2).is_err());
    }

    #[test]
    fn validation_ranges_are_checked_without_overflow() {
        assert!(check_validation_range(90_000, 10_000).is_ok());
        for (s, n) in [(89_999, 1), (99_999, 2), (100_000, 1), (95_000, u64::MAX)] {
            let e = check_validation_range(s, n).unwrap_err();
            assert!(e.contains("90000..100000"), "{e}");
        }
    }
}
