//! Whole exploration episodes: nearest-frontier covers FourRooms within budget, runs are
//! deterministic, random explorers depend on their seed, records stream as promised.

use fnav_mapping::{
    DecisionRecord, EpisodeObserver, EpisodeRunner, EpisodeStats, Executor, ExploreConfig,
    ExplorerKind, Replan, StepRecord,
};
use fnav_world::Action;

const FOURROOMS: &str = "MiniGrid-FourRooms-v0";

fn run_all(cfg: ExploreConfig, seeds: std::ops::Range<u64>) -> Vec<EpisodeStats> {
    let mut r = EpisodeRunner::new(FOURROOMS, cfg).unwrap();
    seeds.map(|s| r.run(s)).collect()
}

/// Per-seed reference from `scripts/reference/nearest_frontier.py`: an independent
/// nearest-frontier explorer on pip's MiniGrid 3.2.0 (its own env, step rules and occluded 7x7
/// observation), written from DESIGN.md's definitions; `scripts/reference/README.md` regenerates it.
const REFERENCE: &str = include_str!("data/nearest_frontier_reference.json");

/// One reference run: a replan mode under one reading of the choices DESIGN.md leaves open.
struct RefRun {
    covered: Vec<bool>,
    steps: Vec<u32>,
    subgoals: Vec<u32>,
    reachable: Vec<u32>,
}

fn reference_seeds() -> std::ops::Range<u64> {
    let v: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    assert_eq!(v["header"]["minigrid"], "3.2.0");
    assert_eq!(v["header"]["env"], FOURROOMS);
    assert_eq!(v["header"]["max_steps"], 2000);
    let first = v["header"]["first_seed"].as_u64().unwrap();
    first..first + v["header"]["seeds"].as_u64().unwrap()
}

fn reference(target_cost: &str, plan_ties: &str, mode: &str) -> RefRun {
    let v: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    let run = v["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| {
            r["target_cost"] == target_cost && r["plan_ties"] == plan_ties && r["mode"] == mode
        })
        .unwrap_or_else(|| panic!("no reference run {target_cost}:{plan_ties} {mode}"));
    let list = |k: &str| -> Vec<u32> {
        run[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as u32)
            .collect()
    };
    RefRun {
        covered: run["covered"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_bool().unwrap())
            .collect(),
        steps: list("steps"),
        subgoals: list("subgoals"),
        reachable: list("reachable"),
    }
}

/// Step agreement of our explorer with a reference run over the same seeds.
#[derive(Debug)]
#[allow(dead_code)] // read through Debug in the test's report
struct Agreement {
    equal: usize,
    mean_abs_diff: f64,
    max_abs_diff: u64,
    /// Mean of (ours - reference).
    mean_diff: f64,
    ours_mean: f64,
    ref_mean: f64,
}

fn agreement(ours: &[EpisodeStats], r: &RefRun) -> Agreement {
    let n = r.steps.len() as f64;
    let d: Vec<i64> = ours
        .iter()
        .zip(&r.steps)
        .map(|(o, &s)| i64::from(o.steps) - i64::from(s))
        .collect();
    Agreement {
        equal: d.iter().filter(|d| **d == 0).count(),
        mean_abs_diff: d.iter().map(|d| d.abs() as f64).sum::<f64>() / n,
        max_abs_diff: d.iter().map(|d| d.unsigned_abs()).max().unwrap_or(0),
        mean_diff: d.iter().sum::<i64>() as f64 / n,
        ours_mean: ours.iter().map(|o| f64::from(o.steps)).sum::<f64>() / n,
        ref_mean: r.steps.iter().map(|&s| f64::from(s)).sum::<f64>() / n,
    }
}

/// Nearest frontier against the independent Python reference on MiniGrid itself, per seed, on
/// FourRooms seeds 100000..100199 in both replan modes.
///
/// The reference run `cell-reach:lex` reads DESIGN.md literally where it is explicit (a
/// cluster's target is its cell cheapest over all headings, ties to the smaller (x, y); the
/// nearest cluster is the one whose target's reach pose is cheapest, ties to the smaller target;
/// the plan goes to the cheapest reach pose) and fixes what it leaves open: among equally cheap
/// plans, the lexicographically smallest action sequence in MiniGrid's action order
/// (left < right < forward). That is also the path a FIFO breadth-first search that tries the
/// actions in that order records, which is what our pose planner's Dial queue does, and ties
/// between equally cheap reach poses then never changed a step on these seeds. So everything
/// must agree exactly, per seed: reachable count, covered, low-level steps and sub-goals. Any
/// difference is a real divergence (map update, occlusion, frontier rule, replan rule, coverage
/// or the end of the episode), never tie-breaking.
///
/// Two more runs are compared only for reachable and covered, and their step agreement is
/// printed, to show what the choices DESIGN.md leaves open are worth (measured when vendored):
/// `cell-reach:fwd` (equal plans broken forward first) equals ours on 113 (commit) / 43
/// (on-change) of 200 seeds, mean |diff| 3.2 / 4.1 steps, largest 50 / 37, mean 95.3 / 75.1
/// against our 97.1 / 75.4; `reach:lex` (a cluster's target is its cell with the cheapest reach
/// pose) equals ours on 31 / 22 seeds, mean |diff| 9.3 / 6.0, largest 66 / 43, mean 94.8 / 73.9:
/// DESIGN.md's "about 95 / 74" matches that reading, not the literal one we implement.
#[test]
fn nearest_frontier_matches_the_minigrid_reference_per_seed_in_both_modes() {
    let seeds = reference_seeds();
    assert_eq!(seeds, 100000..100200);
    for (replan, mode) in [(Replan::Commit, "commit"), (Replan::OnChange, "on-change")] {
        let cfg = ExploreConfig {
            replan,
            ..ExploreConfig::default()
        };
        let ours = run_all(cfg, seeds.clone());
        let exact = reference("cell-reach", "lex", mode);
        // DESIGN.md: 260 reachable cells in every FourRooms layout.
        assert!(exact.reachable.iter().all(|&r| r == 260), "{mode}");
        for (i, o) in ours.iter().enumerate() {
            let seed = o.seed;
            assert_eq!(
                o.reachable, exact.reachable[i],
                "{mode} seed {seed}: reachable"
            );
            assert_eq!(o.covered, exact.covered[i], "{mode} seed {seed}: covered");
            assert!(o.covered && o.steps <= 2000, "{mode} seed {seed}: {o:?}");
            assert!((o.coverage - 1.0).abs() < 1e-12);
            assert_eq!(o.steps, exact.steps[i], "{mode} seed {seed}: steps");
            assert_eq!(
                o.decisions, exact.subgoals[i],
                "{mode} seed {seed}: sub-goals"
            );
        }
        for (target_cost, plan_ties) in [
            ("cell-reach", "lex"),
            ("cell-reach", "fwd"),
            ("reach", "lex"),
        ] {
            let r = reference(target_cost, plan_ties, mode);
            for (i, o) in ours.iter().enumerate() {
                assert_eq!(
                    o.reachable, r.reachable[i],
                    "{target_cost}:{plan_ties} {mode} seed {}",
                    o.seed
                );
                assert_eq!(
                    o.covered, r.covered[i],
                    "{target_cost}:{plan_ties} {mode} seed {}",
                    o.seed
                );
            }
            eprintln!(
                "{mode} vs {target_cost}:{plan_ties}: {:?}",
                agreement(&ours, &r)
            );
        }
    }
}

#[test]
fn every_frontier_explorer_covers_and_every_layout_runs() {
    for kind in [
        ExplorerKind::Utility,
        ExplorerKind::RandomFrontier,
        ExplorerKind::NearestFrontier,
        ExplorerKind::DistanceAdvantage,
        ExplorerKind::RoomFirst,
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

/// `distance-advantage` at weight 0 is nearest-frontier step for step (its order and tie
/// rule are nearest-frontier's), in both replan modes; a positive weight changes episodes.
#[test]
fn distance_advantage_at_weight_zero_is_nearest_frontier() {
    for replan in [Replan::OnChange, Replan::Commit] {
        let cfg = |explorer, advantage| ExploreConfig {
            explorer,
            advantage,
            replan,
            ..ExploreConfig::default()
        };
        let nf = run_all(cfg(ExplorerKind::NearestFrontier, 0.5), 100000..100060);
        let zero = run_all(cfg(ExplorerKind::DistanceAdvantage, 0.0), 100000..100060);
        assert_eq!(nf, zero, "{replan:?}");
        let one = run_all(cfg(ExplorerKind::DistanceAdvantage, 1.0), 100000..100060);
        assert!(
            nf.iter().zip(&one).any(|(a, b)| a.steps != b.steps),
            "{replan:?}: the weight changes nothing"
        );
    }
}

const FLOORPLAN: &str = "FrontierNav-Floorplan-24x24-v0";

fn run_env(env: &str, cfg: ExploreConfig, seeds: std::ops::Range<u64>) -> Vec<EpisodeStats> {
    let mut r = EpisodeRunner::new(env, cfg).unwrap();
    seeds.map(|s| r.run(s)).collect()
}

/// `room-first` at penalty 0 is nearest-frontier step for step, on floorplans (doors) and
/// FourRooms (none); on FourRooms any penalty is (no door, so no target is outside the room);
/// on floorplans a positive one changes episodes.
#[test]
fn room_first_at_penalty_zero_is_nearest_frontier() {
    let cfg = |explorer, door_penalty| ExploreConfig {
        explorer,
        door_penalty,
        max_steps: 20_000,
        ..ExploreConfig::default()
    };
    let nf = run_env(FLOORPLAN, cfg(ExplorerKind::NearestFrontier, 5.0), 0..30);
    let zero = run_env(FLOORPLAN, cfg(ExplorerKind::RoomFirst, 0.0), 0..30);
    assert_eq!(nf, zero);
    let big = run_env(FLOORPLAN, cfg(ExplorerKind::RoomFirst, 1e6), 0..30);
    assert!(big.iter().all(|s| s.covered));
    assert!(
        nf.iter().zip(&big).any(|(a, b)| a.steps != b.steps),
        "the penalty changes nothing on floorplans"
    );
    let nf = run_all(cfg(ExplorerKind::NearestFrontier, 0.0), 100000..100030);
    let big = run_all(cfg(ExplorerKind::RoomFirst, 1e6), 100000..100030);
    assert_eq!(nf, big, "FourRooms has no doors");
}

/// Checks each `room-first` decision against the rule read directly: the agent's room is
/// flooded here over the map's encodings (empty, floor or goal cells, from the agent's cell),
/// and the chosen cluster has the lowest `(cost + penalty * outside, cost, x, y)`.
struct RoomRule {
    penalty: f64,
    decisions: usize,
    left_with_inside: usize,
    chose_inside: usize,
}

impl EpisodeObserver for RoomRule {
    fn wants_all_targets(&self) -> bool {
        true
    }
    fn on_decision(&mut self, rec: &DecisionRecord<'_>) {
        let m = rec.map;
        let side = m.side() as i32;
        let open = |x: i32, y: i32| {
            (0..side).contains(&x)
                && (0..side).contains(&y)
                && matches!(m.cells()[(x * side + y) as usize][0], 1 | 3 | 8)
        };
        let mut room = vec![false; (side * side) as usize];
        let start = rec.agent.pos;
        let mut stack = vec![(start.x, start.y)];
        room[(start.x * side + start.y) as usize] = true;
        while let Some((x, y)) = stack.pop() {
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (u, v) = (x + dx, y + dy);
                if open(u, v) && !room[(u * side + v) as usize] {
                    room[(u * side + v) as usize] = true;
                    stack.push((u, v));
                }
            }
        }
        let key = |c: &fnav_mapping::Cluster| {
            let t = c.target.unwrap();
            let outside = !room[(t.x * side + t.y) as usize];
            let score = c.reach_cost as f64 + if outside { self.penalty } else { 0.0 };
            (score, c.reach_cost, t.x, t.y, outside)
        };
        let clusters = rec.frontiers.clusters();
        let best = clusters
            .iter()
            .filter(|c| c.target.is_some() && c.reach.is_some())
            .map(key)
            .min_by(|a, b| a.partial_cmp(b).unwrap())
            .unwrap();
        let chosen = key(&clusters[rec.chosen]);
        assert_eq!(chosen, best, "decision {} at step {}", rec.index, rec.step);
        self.decisions += 1;
        self.chose_inside += !chosen.4 as usize;
        let any_inside = clusters
            .iter()
            .filter(|c| c.target.is_some() && c.reach.is_some())
            .any(|c| !key(c).4);
        self.left_with_inside += (chosen.4 && any_inside) as usize;
    }
}

#[test]
fn room_first_picks_the_lowest_penalised_cost_and_finishes_rooms() {
    for penalty in [1e6, 3.0] {
        let cfg = ExploreConfig {
            explorer: ExplorerKind::RoomFirst,
            door_penalty: penalty,
            max_steps: 20_000,
            ..ExploreConfig::default()
        };
        let mut r = EpisodeRunner::new(FLOORPLAN, cfg).unwrap();
        let mut rule = RoomRule {
            penalty,
            decisions: 0,
            left_with_inside: 0,
            chose_inside: 0,
        };
        for seed in 0..10 {
            let mut stats = EpisodeStats::default();
            r.run_with(seed, &mut stats, &mut rule);
            assert!(stats.covered, "seed {seed}");
        }
        assert!(rule.decisions > 200, "{} decisions", rule.decisions);
        // Both kinds of target occur, so the rule was exercised both ways.
        assert!(rule.chose_inside > 20 && rule.chose_inside < rule.decisions);
        if penalty >= 1e6 {
            assert_eq!(rule.left_with_inside, 0);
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
