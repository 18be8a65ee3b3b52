//! The seed ranges of DESIGN.md ("Conventions for numbers") and the training layout schedule.
//!
//! Training uses layout seeds `0..90000` ([`TRAIN_SEEDS`]), validation (model choice, best
//! checkpoints) `90000..100000` ([`VALIDATION_SEED`]..[`EVAL_SEED`]), evaluation and benchmarks
//! `100000` and above ([`EVAL_SEED`]).
//!
//! **Held-out layouts.** Seeds are not maps: FourRooms has only 8^4 = 4096 wall layouts, so the
//! 90,000 training seeds see every one of them many times and a "new" evaluation seed is a new
//! start pose on a known map. One layout in [`HELD_OUT_EVERY`] (by [`Grid::structure_hash`] of
//! its walls, doors and lava) is therefore reserved for evaluation: training episodes, expert
//! data and validation skip seeds whose layout is held out ([`training_seed_by`],
//! [`Layouts::NotHeldOut`]), and evaluation can keep only those ([`Layouts::HeldOut`],
//! `--held-out-layouts`), which are maps never trained on. A family whose structure does not
//! change with the seed (a text map, Empty) has nothing to hold out: it is used as it is.

use std::sync::Arc;

use fnav_world::np_rng::NpRandom;
use fnav_world::{Grid, Layout};
use serde::{Deserialize, Serialize};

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

/// One layout structure in this many is held out of training and validation.
pub const HELD_OUT_EVERY: u64 = 8;

/// Whether `grid`'s structure is one of the held-out layouts.
pub fn is_held_out(grid: &Grid) -> bool {
    grid.structure_hash().is_multiple_of(HELD_OUT_EVERY)
}

/// Consecutive seeds tried before a filter gives up: a family with varying layouts finds a
/// held-out one within 256 seeds except with probability (7/8)^256 < 1e-14.
const PROBE_LIMIT: u64 = 256;

/// Builds the grids of seeds without an [`Env`](fnav_world::Env) (the layout's generator
/// only), to test them against the held-out rule.
#[derive(Clone, Debug)]
pub struct LayoutProbe {
    layout: Arc<dyn Layout>,
    grid: Grid,
}

impl LayoutProbe {
    /// A probe of `layout`'s seeds.
    pub fn new(layout: Arc<dyn Layout>) -> Self {
        let (w, h) = layout.size();
        let grid = Grid::new(w.max(1), h.max(1)).expect("a layout's size is a valid grid");
        LayoutProbe { layout, grid }
    }

    /// Whether seed `seed`'s layout is held out.
    pub fn held_out(&mut self, seed: u64) -> bool {
        let mut rng = NpRandom::from_seed(seed);
        self.layout.generate(&mut rng, &mut self.grid);
        is_held_out(&self.grid)
    }
}

/// The training seed for a scheduled `candidate` (below 90000): the first of `candidate`,
/// `candidate + 1`, ... (wrapping within `0..90000`) whose layout is not held out by
/// `held_out(seed)`; `candidate` itself when none of the next 256 is (a family whose layout
/// does not vary with the seed). The test is a closure so that a task can reset itself to
/// look at the layout and keep the last reset (or a [`LayoutProbe`] can build the grid).
pub fn training_seed_by(candidate: u64, mut held_out: impl FnMut(u64) -> bool) -> u64 {
    let mut s = candidate % TRAIN_SEEDS;
    for _ in 0..PROBE_LIMIT {
        if !held_out(s) {
            return s;
        }
        s = (s + 1) % TRAIN_SEEDS;
    }
    let s = candidate % TRAIN_SEEDS;
    held_out(s);
    s
}

/// Which layouts a run of consecutive seeds keeps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layouts {
    /// Every seed (`S + i`, DESIGN.md).
    #[default]
    All,
    /// Only seeds whose layout is not held out (training data and validation).
    NotHeldOut,
    /// Only seeds whose layout is held out: maps never trained on (evaluation).
    HeldOut,
}

/// Where a run's episode seeds come from: consecutive seeds from `start`; below 100000
/// (training and validation) only those whose layout is not held out; from 100000 every seed,
/// or with `held_out_only` only the held-out layouts (maps never trained on).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Seeds {
    /// The first candidate seed.
    pub start: u64,
    /// Keep only held-out layouts (evaluation seeds only).
    pub held_out_only: bool,
}

impl From<u64> for Seeds {
    fn from(start: u64) -> Self {
        Seeds {
            start,
            held_out_only: false,
        }
    }
}

impl Seeds {
    /// Seeds from `start`, held-out layouts only when `held_out_only`.
    pub fn new(start: u64, held_out_only: bool) -> Self {
        Seeds {
            start,
            held_out_only,
        }
    }

    /// The layout filter these seeds use (see the type's docs).
    pub fn filter(&self) -> Layouts {
        if self.start < EVAL_SEED {
            Layouts::NotHeldOut
        } else if self.held_out_only {
            Layouts::HeldOut
        } else {
            Layouts::All
        }
    }

    /// The episode seeds of a run on `layout`.
    pub fn stream(&self, layout: &Arc<dyn Layout>) -> EpisodeSeeds {
        EpisodeSeeds::new(layout, self.start, self.filter())
    }

    /// The first `n` episode seeds of a run on `layout`.
    pub fn first(&self, layout: &Arc<dyn Layout>, n: u64) -> Result<Vec<u64>, String> {
        self.stream(layout).first(n)
    }

    /// The `layouts` field of a run's JSON report: "held-out" when only held-out layouts are
    /// kept, "all" otherwise (the CLI's `explore --json` and Python's `explore` write the same).
    pub fn layouts_field(&self) -> &'static str {
        if self.held_out_only {
            "held-out"
        } else {
            "all"
        }
    }

    /// "held-out layouts" or "all layouts", for reports.
    pub fn describe(&self) -> &'static str {
        match self.filter() {
            Layouts::All => "all layouts",
            Layouts::NotHeldOut => "training layouts (held-out ones skipped)",
            Layouts::HeldOut => "held-out layouts only",
        }
    }
}

/// The seeds of a run's episodes: episode `k` uses [`nth`](EpisodeSeeds::nth)`(k)`, the `k`-th
/// seed from `start` that [`Layouts`] keeps (`start + k` for [`Layouts::All`]). Found seeds
/// are remembered, so asking again is free.
#[derive(Clone, Debug)]
pub struct EpisodeSeeds {
    start: u64,
    filter: Layouts,
    probe: Option<LayoutProbe>,
    found: Vec<u64>,
    next: u64,
}

impl EpisodeSeeds {
    /// Seeds from `start` of `layout`, filtered by `filter`.
    pub fn new(layout: &Arc<dyn Layout>, start: u64, filter: Layouts) -> Self {
        let probe = (filter != Layouts::All).then(|| LayoutProbe::new(layout.clone()));
        EpisodeSeeds {
            start,
            filter,
            probe,
            found: Vec::new(),
            next: start,
        }
    }

    /// The seed of episode `k`. Errors when it would lie past `u64::MAX`, or when 256
    /// consecutive seeds give no layout the filter keeps (the family's layout does not vary
    /// with the seed, so none is held out, or all are).
    pub fn nth(&mut self, k: u64) -> Result<u64, String> {
        let Some(probe) = self.probe.as_mut() else {
            return self.start.checked_add(k).ok_or_else(|| {
                format!(
                    "episode {k} from seed {} runs past the last seed",
                    self.start
                )
            });
        };
        let want = self.filter == Layouts::HeldOut;
        while self.found.len() as u64 <= k {
            let mut tried = 0;
            loop {
                let s = self.next;
                self.next = s.checked_add(1).ok_or_else(|| {
                    format!(
                        "held-out layouts from seed {} run past the last seed",
                        self.start
                    )
                })?;
                if probe.held_out(s) == want {
                    self.found.push(s);
                    break;
                }
                tried += 1;
                if tried == PROBE_LIMIT {
                    return Err(format!(
                        "{} consecutive seeds from {s} give no {} layout of {}: its layout does \
                         not vary with the seed (a text map or a fixed family has no held-out \
                         layouts)",
                        PROBE_LIMIT,
                        if want { "held-out" } else { "training" },
                        probe.layout.id()
                    ));
                }
            }
        }
        Ok(self.found[k as usize])
    }

    /// The seeds of episodes `0..n`.
    pub fn first(&mut self, n: u64) -> Result<Vec<u64>, String> {
        (0..n).map(|k| self.nth(k)).collect()
    }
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

    fn fourrooms() -> Arc<dyn Layout> {
        fnav_world::make("MiniGrid-FourRooms-v0").unwrap()
    }

    fn structure(layout: &Arc<dyn Layout>, seed: u64) -> u64 {
        let mut env = fnav_world::Env::new(layout.clone(), 7).unwrap();
        env.reset(seed);
        env.grid().structure_hash()
    }

    /// FourRooms has a few thousand wall layouts, so training seeds cover nearly all of them;
    /// the held-out ones (about one in 8) never occur in a training or validation schedule,
    /// and the held-out evaluation seeds are exactly those maps. Checked through `Env` resets
    /// (not the probe the filter uses).
    #[test]
    fn held_out_layouts_never_reach_training_or_validation() {
        let l = fourrooms();
        let mut probe = LayoutProbe::new(l.clone());
        let training: std::collections::HashSet<u64> = (0..6000)
            .map(|k| {
                structure(
                    &l,
                    training_seed_by(train_layout_seed(3, 0, k, 1), |s| probe.held_out(s)),
                )
            })
            .collect();
        let validation = Seeds::from(VALIDATION_SEED).first(&l, 500).unwrap();
        let held_out = Seeds::new(EVAL_SEED, true).first(&l, 300).unwrap();
        let held: std::collections::HashSet<u64> =
            held_out.iter().map(|&s| structure(&l, s)).collect();
        assert!(
            training.len() > 2500,
            "distinct training layouts {}",
            training.len()
        );
        assert!(held.len() > 200, "distinct held-out layouts {}", held.len());
        assert!(training.is_disjoint(&held));
        for s in validation {
            assert!(!held.contains(&structure(&l, s)), "validation seed {s}");
        }
        // The held-out seeds are increasing from 100000 and the skipped ones are not held out.
        assert!(held_out.windows(2).all(|w| w[0] < w[1]) && held_out[0] >= EVAL_SEED);
        let kept: std::collections::HashSet<u64> = held_out.iter().copied().collect();
        let last = *held_out.last().unwrap();
        for s in EVAL_SEED..=last {
            assert_eq!(
                kept.contains(&s),
                structure(&l, s).is_multiple_of(HELD_OUT_EVERY),
                "seed {s}"
            );
        }
        // About one in 8 of all seeds (the layouts are uniform over door positions).
        let frac = held_out.len() as f64 / (last - EVAL_SEED + 1) as f64;
        assert!((0.09..0.17).contains(&frac), "held-out fraction {frac}");
        // All layouts: every seed, in order.
        assert_eq!(
            Seeds::from(EVAL_SEED).first(&l, 4).unwrap(),
            vec![100_000, 100_001, 100_002, 100_003]
        );
    }

    /// A family whose structure never changes has nothing to hold out: training uses its seeds
    /// as scheduled, and asking for held-out layouts is an error that says why (or keeps
    /// every seed, if that one structure happens to be a held-out one).
    #[test]
    fn fixed_layouts_have_nothing_to_hold_out() {
        for id in [
            "MiniGrid-Empty-8x8-v0",
            "MiniGrid-Empty-16x16-v0",
            "MiniGrid-Empty-6x6-v0",
        ] {
            let l = fnav_world::make(id).unwrap();
            let mut probe = LayoutProbe::new(l.clone());
            assert_eq!(training_seed_by(77, |s| probe.held_out(s)), 77, "{id}");
            for (start, held) in [(EVAL_SEED, true), (VALIDATION_SEED, false)] {
                match Seeds::new(start, held).first(&l, 3) {
                    Ok(s) => assert_eq!(s, vec![start, start + 1, start + 2], "{id}"),
                    Err(e) => assert!(e.contains("does not vary"), "{id}: {e}"),
                }
            }
        }
        // The seeds past u64::MAX do not exist.
        let e = Seeds::new(u64::MAX - 1, true)
            .first(&fourrooms(), 40)
            .unwrap_err();
        assert!(e.contains("past the last seed"), "{e}");
    }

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
