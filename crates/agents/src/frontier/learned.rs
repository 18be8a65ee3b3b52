//! The frontier-selection policy as a classical [`Explorer`]: `explore --explorer
//! learned-frontier`.
//!
//! At each decision the episode runner updates the frontiers with every target
//! ([`Explorer::needs_all_targets`]); [`FrontierScorer`] writes the task's map planes and
//! candidate rows ([`fnav_tasks::frontier_task::write_map_planes`] and
//! [`write_candidates`](fnav_tasks::frontier_task::write_candidates), the very functions the
//! policy was trained on), runs the policy's acting kernel ([`FrontierInference`]: the same
//! function as [`FrontierPolicy::logits_any`] at batch 1, hand-written) and takes the argmax
//! over the real candidates; the choice is that candidate's cluster, so the pose planner
//! executes it under the classical replan rules and budget
//! ([`fnav_mapping::EpisodeRunner::with_explorer`]). The map embedding pools over the canvas
//! and the scorer takes any number of candidates, so the same weights run on any layout.

use std::path::Path;

use fnav_learning::burn::tensor::Device;
use fnav_mapping::{Choice, DecisionContext, Explorer, Frontiers, ObservedMap};
use fnav_tasks::frontier_task::{
    CAND_FEATURES, MAP_CHANNELS, UNSEEN_PLANES, write_candidates, write_map_planes,
};

use crate::Result;
use fnav_learning::nets::{FrontierInference, FrontierPolicy};

/// Scores the frontier clusters of a map with a [`FrontierPolicy`] (see the module docs).
#[derive(Clone, Debug)]
pub struct FrontierScorer {
    kernel: FrontierInference,
    max_candidates: usize,
    planes: Vec<f32>,
    feats: Vec<f32>,
    mask: Vec<bool>,
    index: Vec<usize>,
    logits: Vec<f32>,
    ranked: Vec<(f32, usize)>,
}

impl FrontierScorer {
    /// A scorer with `net`'s weights, run by the hand-written acting kernel
    /// ([`FrontierInference`], which skips the unseen background of the canvas); candidates
    /// per decision are the network's `max_candidates` (the cheapest clusters, as in
    /// training).
    pub fn new(net: &FrontierPolicy) -> FrontierScorer {
        let max_candidates = net.config().max_candidates;
        FrontierScorer {
            kernel: FrontierInference::new(net, &UNSEEN_PLANES),
            max_candidates,
            planes: Vec::new(),
            feats: vec![0.0; max_candidates * CAND_FEATURES],
            mask: vec![false; max_candidates],
            index: Vec::with_capacity(max_candidates),
            logits: Vec::with_capacity(max_candidates),
            ranked: Vec::with_capacity(max_candidates),
        }
    }

    /// Loads frontier-policy weights ([`FrontierPolicy::load`]); errors name the file.
    pub fn load(path: &Path, device: &Device) -> Result<FrontierScorer> {
        Ok(FrontierScorer::new(&FrontierPolicy::load(path, device)?))
    }

    /// Candidate clusters of `frontiers` (updated on `map` with every target) ranked by the
    /// policy, best first: `(logit, cluster index)`. Empty when no cluster is reachable.
    pub fn rank(&mut self, map: &ObservedMap, frontiers: &Frontiers) -> &[(f32, usize)] {
        self.ranked.clear();
        let count = write_candidates(
            map,
            frontiers,
            self.max_candidates,
            &mut self.feats,
            &mut self.mask,
            &mut self.index,
        );
        if count == 0 {
            return &self.ranked;
        }
        let s = map.side();
        self.planes.resize(MAP_CHANNELS * s * s, 0.0);
        write_map_planes(map, &mut self.planes);
        self.kernel
            .logits(&self.planes, s, &self.feats, &mut self.logits);
        let logits = &self.logits;
        self.ranked
            .extend((0..count).map(|j| (logits.get(j).copied().unwrap_or(f32::MIN), j)));
        // Best logit first; ties keep the candidate order (nearest-frontier's).
        self.ranked
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for r in &mut self.ranked {
            r.1 = self.index[r.1];
        }
        &self.ranked
    }

    /// The argmax cluster, `None` when no cluster is reachable.
    pub fn pick(&mut self, map: &ObservedMap, frontiers: &Frontiers) -> Option<usize> {
        self.rank(map, frontiers).first().map(|r| r.1)
    }
}

/// The frontier-selection policy as an [`Explorer`] (see the module docs).
#[derive(Clone, Debug)]
pub struct LearnedFrontier {
    scorer: FrontierScorer,
}

impl LearnedFrontier {
    /// An explorer with `scorer`'s policy.
    pub fn new(scorer: FrontierScorer) -> LearnedFrontier {
        LearnedFrontier { scorer }
    }

    /// Loads frontier-policy weights; errors name the file.
    pub fn load(path: &Path, device: &Device) -> Result<LearnedFrontier> {
        Ok(LearnedFrontier::new(FrontierScorer::load(path, device)?))
    }
}

impl Explorer for LearnedFrontier {
    fn name(&self) -> &'static str {
        "learned-frontier"
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        self.scorer
            .pick(ctx.map, ctx.frontiers)
            .map_or(Choice::Stop, Choice::Cluster)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_learning::nets::FrontierPolicyConfig;
    use fnav_mapping::{EpisodeRunner, ExploreConfig, Replan};
    use fnav_world::make;

    /// An untrained network (any weights): the masked argmax only ever picks a reachable
    /// cluster, the episode ends within the budget, and the runner's decision loop works.
    #[test]
    fn picks_are_reachable_clusters_and_episodes_end_in_budget() {
        let dev = fnav_learning::default_device();
        let net = FrontierPolicyConfig::default().init(&dev, 3).unwrap();
        let mut scorer = FrontierScorer::new(&net);
        let mut exec =
            fnav_mapping::Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        let mut fr = Frontiers::new();
        let mut pl = fnav_mapping::PosePlanner::new();
        for seed in [100_000u64, 100_005] {
            exec.reset(seed);
            let mut plan = Vec::new();
            for _ in 0..6 {
                fr.update(exec.map(), &mut pl);
                let ranked = scorer.rank(exec.map(), &fr).to_vec();
                let reachable = fr.clusters().iter().filter(|c| c.reach.is_some()).count();
                assert_eq!(ranked.len(), reachable.min(32));
                assert!(ranked.windows(2).all(|w| w[0].0 >= w[1].0));
                for &(_, k) in &ranked {
                    assert!(fr.clusters()[k].reach.is_some(), "cluster {k} is reachable");
                }
                let Some(&(_, k)) = ranked.first() else { break };
                let reach = fr.clusters()[k].reach.unwrap();
                assert!(pl.path(reach, &mut plan));
                exec.follow(&plan, |_, _| fnav_mapping::Control::Continue);
            }
        }
        let cfg = ExploreConfig {
            replan: Replan::Commit,
            max_steps: 600,
            ..ExploreConfig::default()
        };
        let mut r = EpisodeRunner::with_explorer(
            make("MiniGrid-FourRooms-v0").unwrap(),
            cfg,
            Box::new(LearnedFrontier::new(scorer)),
        )
        .unwrap();
        let s = r.run(100_001);
        assert!(s.steps <= 600 && s.decisions > 0, "{s:?}");
        assert!(s.covered || s.steps == 600 || s.stuck);
    }
}
