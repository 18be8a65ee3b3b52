//! A random walk: the no-map lower bar.

use fnav_world::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Choice, DecisionContext, Explorer, mix_seed};

/// Uniformly random `left` / `right` / `forward`, one per step, ignoring the map (reseeded per
/// episode like [`super::RandomFrontier`]).
#[derive(Clone, Debug)]
pub struct RandomWalk {
    seed: u64,
    rng: ChaCha8Rng,
}

impl RandomWalk {
    /// A random walk with stream seed `seed`.
    pub fn new(seed: u64) -> RandomWalk {
        RandomWalk {
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Explorer for RandomWalk {
    fn name(&self) -> &'static str {
        "random-walk"
    }

    fn uses_frontiers(&self) -> bool {
        false
    }

    fn reset(&mut self, env_seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(mix_seed(self.seed, env_seed));
    }

    fn choose(&mut self, _ctx: &DecisionContext<'_>) -> Choice {
        const ACTIONS: [Action; 3] = [Action::Left, Action::Right, Action::Forward];
        Choice::Action(ACTIONS[self.rng.random_range(0..3)])
    }
}
