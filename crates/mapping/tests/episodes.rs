//! Whole exploration episodes: nearest-frontier covers FourRooms within budget, runs are
//! deterministic, random explorers depend on their seed, records stream as promised.

use fnav_mapping::{
    DecisionRecord, EpisodeObserver, EpisodeRunner, EpisodeStats, Executor, ExploreConfig,
    ExploreSummary, ExplorerKind, Replan, StepRecord,
};
use fnav_world::Action;

const FOURROOMS: &str = "MiniGrid-FourRooms-v0";

fn run_all(cfg: ExploreConfig, seeds: std::ops::Range<u64>) -> Vec<EpisodeStats> {
    let mut r = EpisodeRunner::new(FOURROOMS, cfg).unwrap();
    seeds.map(|s| r.run(s)).collect()
}

#[test]
fn nearest_frontier_covers_fourrooms_seeds_100000_to_100199_in_both_modes() {
    for (replan, lo, hi) in [
        (Replan::Commit, 85.0, 105.0),
        (Replan::OnChange, 65.0, 85.0),
    ] {
        let cfg = ExploreConfig {
            replan,
            ..ExploreConfig::default()
        };
        let stats = run_all(cfg, 100000..100200);
        for s in &stats {
            assert!(
                s.covered && s.steps <= 2000,
                "{replan:?} seed {}: {s:?}",
                s.seed
            );
            assert_eq!(s.reachable, 260);
            assert!((s.coverage - 1.0).abs() < 1e-12);
        }
        let sum = ExploreSummary::from_stats(&stats);
        // The independent Python implementation on MiniGrid measured ~95 (commit) and ~74
        // (on-change) on these seeds; the layouts are seed-compatible.
        assert!(
            sum.steps_mean > lo && sum.steps_mean < hi,
            "{replan:?}: mean steps {}",
            sum.steps_mean
        );
        eprintln!("{replan:?}: {sum:?}");
    }
}

#[test]
fn every_frontier_explorer_covers_and_every_layout_runs() {
    for kind in [
        ExplorerKind::Utility,
        ExplorerKind::RandomFrontier,
        ExplorerKind::NearestFrontier,
    ] {
        let cfg = ExploreConfig {
            explorer: kind,
            ..ExploreConfig::default()
        };
        for s in run_all(cfg, 100000..100020) {
            assert!(s.covered, "{kind:?} seed {}", s.seed);
        }
    }
    for id in [
        "MiniGrid-Empty-8x8-v0",
        "MiniGrid-DoorKey-8x8-v0",
        "MiniGrid-MultiRoom-N4-S5-v0",
    ] {
        let mut r = EpisodeRunner::new(id, ExploreConfig::default()).unwrap();
        for seed in 0..20 {
            let s = r.run(seed);
            assert!(s.covered, "{id} seed {seed}: {s:?}");
        }
    }
}

#[test]
fn same_seed_same_stats_and_random_explorers_depend_on_their_seed() {
    for kind in ExplorerKind::ALL {
        let cfg = ExploreConfig {
            explorer: kind,
            max_steps: 400,
            ..ExploreConfig::default()
        };
        let a = run_all(cfg.clone(), 100000..100010);
        let b = run_all(cfg.clone(), 100000..100010);
        assert_eq!(a, b, "{kind:?} is not deterministic");
        // Running a seed alone gives what it gave inside a sequence.
        let mut r = EpisodeRunner::new(FOURROOMS, cfg.clone()).unwrap();
        assert_eq!(r.run(100005), a[5]);
        if matches!(
            kind,
            ExplorerKind::RandomFrontier | ExplorerKind::RandomWalk
        ) {
            let other = run_all(
                ExploreConfig {
                    seed: 1,
                    ..cfg.clone()
                },
                100000..100010,
            );
            assert_ne!(a, other, "{kind:?} ignores its seed");
        }
    }
}

#[derive(Default)]
struct Recorder {
    decisions: Vec<(u32, u32, usize, usize)>,
    actions: Vec<Action>,
    last_coverage: f64,
    resets: u32,
}

impl EpisodeObserver for Recorder {
    fn on_reset(&mut self, _exec: &Executor) {
        self.resets += 1;
    }
    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        let m = rec.map;
        assert_eq!(m.objects().len(), m.side() * m.side());
        assert_eq!(m.mask().len(), m.side() * m.side());
        assert!(m.is_frontier(rec.target));
        assert_eq!(rec.reach.pos, rec.target);
        assert!(!m.is_seen(rec.reach.front()), "reach faces an unseen cell");
        assert_eq!(rec.agent, m.agent());
        assert_eq!(
            rec.frontiers.clusters()[rec.chosen].target,
            Some(rec.target)
        );
        self.decisions.push((
            rec.index,
            rec.step,
            rec.frontiers.clusters().len(),
            rec.plan.len(),
        ));
    }
    fn on_step(&mut self, _exec: &Executor, rec: &StepRecord) {
        assert!(rec.coverage >= self.last_coverage);
        self.last_coverage = rec.coverage;
        self.actions.push(rec.action);
        assert_eq!(rec.step as usize, self.actions.len());
    }
}

#[test]
fn records_stream_decisions_and_steps() {
    let mut r = EpisodeRunner::new(FOURROOMS, ExploreConfig::default()).unwrap();
    let mut rec = Recorder::default();
    let mut stats = EpisodeStats::default();
    r.run_with(100000, &mut stats, &mut rec);
    assert_eq!(rec.resets, 1);
    assert_eq!(rec.actions.len() as u32, stats.steps);
    assert_eq!(rec.decisions.len() as u32, stats.decisions);
    assert_eq!(rec.decisions[0].1, 0, "first decision before any step");
    assert_eq!(stats.curve.len() as u32, stats.steps);
    assert_eq!(*stats.curve.last().unwrap(), 1.0);
    // Replaying the recorded actions in a fresh executor gives the same map.
    let mut ex = Executor::new(fnav_world::make(FOURROOMS).unwrap(), 7).unwrap();
    ex.reset(100000);
    for &a in &rec.actions {
        ex.step(a);
    }
    assert_eq!(ex.map().cells(), r.executor().map().cells());
    assert_eq!(ex.coverage().seen_cells(), 260);
}
