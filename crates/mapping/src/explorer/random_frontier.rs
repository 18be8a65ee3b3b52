//! A random-frontier explorer: the frontier-based lower bar.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Choice, DecisionContext, Explorer, mix_seed};

/// Goes to a uniformly random reachable cluster. The stream is reseeded every episode from the
/// explorer seed mixed with the env seed, so an episode's choices do not depend on which
/// episodes ran before it.
#[derive(Clone, Debug)]
pub struct RandomFrontier {
    seed: u64,
    rng: ChaCha8Rng,
}

impl RandomFrontier {
    /// A random-frontier explorer with stream seed `seed`.
    pub fn new(seed: u64) -> RandomFrontier {
        RandomFrontier {
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Explorer for RandomFrontier {
    fn name(&self) -> &'static str {
        "random-frontier"
    }

    fn reset(&mut self, env_seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(mix_seed(self.seed, env_seed));
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        let clusters = ctx.frontiers.clusters();
        let n = clusters.iter().filter(|c| c.reach.is_some()).count();
        if n == 0 {
            return Choice::Stop;
        }
        let pick = self.rng.random_range(0..n);
        let k = clusters
            .iter()
            .enumerate()
            .filter(|(_, c)| c.reach.is_some())
            .nth(pick)
            .map(|(k, _)| k)
            .expect("pick < n");
        Choice::Cluster(k)
    }
}
