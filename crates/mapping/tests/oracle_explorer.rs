//! The full-knowledge oracle explorer: it covers, it beats nearest-frontier by a clear margin,
//! its plans predict the steps they take, and on small maps its step count is compared with the
//! exact optimum of an exhaustive search over `(pose, seen set)` states.

use std::sync::Arc;

use fnav_mapping::{
    EpisodeRunner, EpisodeStats, Executor, ExploreConfig, ExploreSummary, ExplorerKind, Pose,
    Replan, TourPlanner, tree_cover_bound,
};
use fnav_world::layout::FixedLayout;
use fnav_world::{Cell, Dir, Grid, Pos, State, make};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FOURROOMS: &str = "MiniGrid-FourRooms-v0";

fn cfg(kind: ExplorerKind, replan: Replan) -> ExploreConfig {
    ExploreConfig {
        explorer: kind,
        replan,
        ..ExploreConfig::default()
    }
}

fn run_all(c: ExploreConfig, seeds: std::ops::Range<u64>) -> Vec<EpisodeStats> {
    let mut r = EpisodeRunner::new(FOURROOMS, c).unwrap();
    seeds.map(|s| r.run(s)).collect()
}

#[test]
fn oracle_covers_fourrooms_and_beats_nearest_frontier_by_a_clear_margin() {
    for replan in [Replan::Commit, Replan::OnChange] {
        let oracle = run_all(cfg(ExplorerKind::Oracle, replan), 100000..100200);
        let nf = run_all(cfg(ExplorerKind::NearestFrontier, replan), 100000..100200);
        for s in &oracle {
            assert!(s.covered && !s.stuck, "{replan:?} seed {}: {s:?}", s.seed);
            assert_eq!(s.reachable, 260);
            assert_eq!(s.steps_to(1.0), Some(s.steps));
            assert!(s.decisions > 0);
        }
        let o = ExploreSummary::from_stats(&oracle);
        let n = ExploreSummary::from_stats(&nf);
        let worse = oracle
            .iter()
            .zip(&nf)
            .filter(|(a, b)| a.steps > b.steps)
            .count();
        eprintln!(
            "{replan:?}: oracle {:.1} steps, nearest-frontier {:.1}, ratio {:.3}, oracle worse on {worse}/200",
            o.steps_mean,
            n.steps_mean,
            n.steps_mean / o.steps_mean
        );
        // Measured: 58.9 vs 97.1 (commit), 51.5 vs 75.4 (on-change): ratios 1.65 and 1.47.
        assert!(
            n.steps_mean > 1.3 * o.steps_mean,
            "{replan:?}: nearest-frontier {} vs oracle {}",
            n.steps_mean,
            o.steps_mean
        );
        assert!(worse <= 4, "{replan:?}: oracle worse on {worse} seeds");
    }
}

#[test]
fn same_seed_same_steps() {
    for replan in [Replan::Commit, Replan::OnChange] {
        let a = run_all(cfg(ExplorerKind::Oracle, replan), 100000..100020);
        let b = run_all(cfg(ExplorerKind::Oracle, replan), 100000..100020);
        assert_eq!(a, b);
        let mut r = EpisodeRunner::new(FOURROOMS, cfg(ExplorerKind::Oracle, replan)).unwrap();
        assert_eq!(
            r.run(100007),
            a[7],
            "a seed alone gives what it gave in a sequence"
        );
    }
}

/// The reachable-index bitset of what `exec`'s map has seen.
fn seen_bits(tp: &TourPlanner, exec: &Executor) -> Vec<u64> {
    let mut seen = vec![0u64; tp.words()];
    let m = exec.map();
    for r in 0..tp.reachable() {
        if m.is_seen(m.to_canvas(tp.cell_pos(r))) {
            seen[r / 64] |= 1 << (r % 64);
        }
    }
    seen
}

#[test]
fn the_simulated_walk_predicts_the_executed_steps() {
    // The planner simulates the observation after every action; in commit mode the episode
    // must take exactly the planned number of steps, and the tour's predicted seen counts
    // must match coverage step by step.
    for (id, seeds) in [
        (FOURROOMS, 100000..100050u64),
        ("MiniGrid-MultiRoom-N4-S5-v0", 0..30),
    ] {
        let mut exec = Executor::new(make(id).unwrap(), 7).unwrap();
        let mut tp = TourPlanner::new(7);
        let mut r = EpisodeRunner::new(id, cfg(ExplorerKind::Oracle, Replan::Commit)).unwrap();
        for seed in seeds {
            exec.reset(seed);
            let env = exec.env();
            tp.load(env.grid(), env.see_through_walls(), env.agent_pos());
            assert_eq!(tp.reachable() as u32, exec.coverage().reachable_cells());
            let seen = seen_bits(&tp, &exec);
            let start = Pose::new(env.agent_pos(), env.agent_dir());
            let grid = env.grid().clone();
            let tour = tp.plan(&grid, start, &seen).clone();
            assert!(tour.complete);
            for (k, &a) in tour.actions.iter().enumerate() {
                exec.step(a);
                assert_eq!(
                    exec.coverage().seen_cells(),
                    tour.seen_after[k],
                    "{id} seed {seed} step {k}"
                );
            }
            assert_eq!(exec.coverage().fraction(), 1.0);
            let s = r.run(seed);
            assert_eq!(s.steps as usize, tour.actions.len(), "{id} seed {seed}");
            assert_eq!(s.decisions as usize, tour.legs.len(), "{id} seed {seed}");
        }
    }
}

#[test]
fn oracle_covers_doors_and_the_procedural_families() {
    for (id, seeds) in [
        ("MiniGrid-MultiRoom-N4-S5-v0", 0..20u64),
        ("MiniGrid-DoorKey-8x8-v0", 0..20),
        ("MiniGrid-Empty-8x8-v0", 0..5),
        ("FrontierNav-Floorplan-32x32-v0", 100000..100010),
        ("FrontierNav-Maze-31x31-v0", 100000..100010),
    ] {
        for replan in [Replan::Commit, Replan::OnChange] {
            let mut o = EpisodeRunner::new(id, cfg(ExplorerKind::Oracle, replan)).unwrap();
            let mut n = EpisodeRunner::new(id, cfg(ExplorerKind::NearestFrontier, replan)).unwrap();
            let (mut so, mut sn) = (0, 0);
            for seed in seeds.clone() {
                let a = o.run(seed);
                let b = n.run(seed);
                assert!(a.covered, "{id} {replan:?} seed {seed}: {a:?}");
                so += a.steps;
                sn += b.steps;
            }
            eprintln!("{id} {replan:?}: oracle {so} steps, nearest-frontier {sn}");
            assert!(
                so < sn,
                "{id} {replan:?}: oracle {so} vs nearest-frontier {sn}"
            );
        }
    }
}

/// A random small map: a walled `w x h` box with random interior walls, a random start pose;
/// `None` unless `cells` holds the number of reachable cells.
fn tiny_map(
    rng: &mut ChaCha8Rng,
    cells: std::ops::RangeInclusive<usize>,
    view: usize,
) -> Option<(State, TourPlanner)> {
    let w = rng.random_range(4..=9);
    let h = rng.random_range(4..=8);
    let mut g = Grid::new(w, h).unwrap();
    g.wall_rect(0, 0, w as i32, h as i32);
    let p_wall = rng.random_range(0.1..0.45);
    let mut free = vec![];
    for x in 1..w as i32 - 1 {
        for y in 1..h as i32 - 1 {
            if rng.random_bool(p_wall) {
                g.set(Pos::new(x, y), Cell::WALL);
            } else {
                free.push(Pos::new(x, y));
            }
        }
    }
    if free.is_empty() {
        return None;
    }
    let start = free[rng.random_range(0..free.len())];
    let dir = Dir::ALL[rng.random_range(0..4)];
    let mut tp = TourPlanner::new(view);
    tp.load(&g, false, start);
    if !cells.contains(&tp.reachable()) {
        return None;
    }
    let state = State {
        grid: g,
        agent_pos: start,
        agent_dir: dir,
        carrying: None,
        step_count: 0,
        max_steps: 100,
        see_through_walls: false,
    };
    Some((state, tp))
}

/// The fewest low-level steps that see every reachable cell: breadth-first search over
/// `(pose, seen set)` with the same step rules and views (no doors on these maps).
fn optimal_steps(state: &State, tp: &mut TourPlanner) -> u32 {
    let n = tp.reachable();
    assert!(n <= 24);
    let all = (1u32 << n) - 1;
    let poses = n * 4;
    let pose_of = |k: usize, tp: &TourPlanner| Pose::new(tp.cell_pos(k / 4), Dir::ALL[k % 4]);
    let vis: Vec<u32> = (0..poses)
        .map(|k| tp.visible(pose_of(k, tp))[0] as u32)
        .collect();
    // Successor poses of each pose: left, right, and forward when it enters a reachable cell.
    let succ: Vec<Vec<usize>> = (0..poses)
        .map(|k| {
            let p = pose_of(k, tp);
            let mut v = vec![(k & !3) | ((k + 3) & 3), (k & !3) | ((k + 1) & 3)];
            if let Some(c) = tp.cell_index(p.pos + p.dir.vec()) {
                v.push(c * 4 + k % 4);
            }
            v
        })
        .collect();
    let start = Pose::new(state.agent_pos, state.agent_dir);
    let s0 = tp.cell_index(start.pos).unwrap() * 4 + start.dir as usize;
    let seen0 = (1 << (s0 / 4)) | vis[s0];
    if seen0 == all {
        return 0;
    }
    let mut visited = vec![0u64; (poses << n).div_ceil(64)];
    let mark = |visited: &mut Vec<u64>, k: usize, s: u32| {
        let i = (k << n) | s as usize;
        let fresh = visited[i / 64] & (1 << (i % 64)) == 0;
        visited[i / 64] |= 1 << (i % 64);
        fresh
    };
    mark(&mut visited, s0, seen0);
    let mut layer = vec![(s0, seen0)];
    let mut next = vec![];
    for d in 1.. {
        assert!(
            !layer.is_empty(),
            "every reachable cell is visible from some pose"
        );
        for &(k, seen) in &layer {
            for &nk in &succ[k] {
                let ns = seen | vis[nk];
                if ns == all {
                    return d;
                }
                if mark(&mut visited, nk, ns) {
                    next.push((nk, ns));
                }
            }
        }
        std::mem::swap(&mut layer, &mut next);
        next.clear();
    }
    unreachable!()
}

#[test]
fn oracle_against_the_exhaustive_optimum_on_small_maps() {
    // (view, reachable cells, maps, bound on total excess, bound on the worst excess)
    let cases = [
        (3usize, 3..=12usize, 300, 1.05, 3),
        (5, 3..=12, 300, 1.05, 3),
        (7, 3..=12, 300, 1.05, 3),
        (3, 13..=18, 40, 1.15, 6),
        (5, 13..=18, 40, 1.15, 6),
        (3, 19..=22, 20, 1.15, 8),
    ];
    for (i, (view, cells, n_maps, total_bound, worst_bound)) in cases.into_iter().enumerate() {
        for replan in [Replan::Commit, Replan::OnChange] {
            let mut rng = ChaCha8Rng::seed_from_u64(13 + i as u64);
            let (mut maps, mut sum_opt, mut sum_or, mut worst, mut worst_ratio) =
                (0, 0u32, 0u32, 0u32, 1.0f64);
            let mut optimal_hits = 0;
            while maps < n_maps {
                let Some((state, mut tp)) = tiny_map(&mut rng, cells.clone(), view) else {
                    continue;
                };
                maps += 1;
                let opt = optimal_steps(&state, &mut tp);
                let c = ExploreConfig {
                    view_size: view,
                    ..cfg(ExplorerKind::Oracle, replan)
                };
                let mut r =
                    EpisodeRunner::with_layout(Arc::new(FixedLayout::new(state)), c).unwrap();
                let s = r.run(0);
                assert!(s.covered, "view {view} map {maps}: {s:?}");
                assert!(s.steps >= opt, "below the optimum: {} < {opt}", s.steps);
                sum_opt += opt;
                sum_or += s.steps;
                worst = worst.max(s.steps - opt);
                if opt > 0 {
                    worst_ratio = worst_ratio.max(s.steps as f64 / opt as f64);
                }
                optimal_hits += (s.steps == opt) as u32;
            }
            eprintln!(
                "view {view}, {cells:?} cells, {replan:?}: {maps} maps, oracle {sum_or} steps vs \
                 optimum {sum_opt} (+{:.1}%), optimal on {optimal_hits}, worst +{worst} steps, \
                 worst ratio {worst_ratio:.2}",
                100.0 * (sum_or as f64 / sum_opt as f64 - 1.0)
            );
            assert!(
                sum_or as f64 <= total_bound * sum_opt as f64,
                "view {view} {cells:?} {replan:?}"
            );
            assert!(
                worst <= worst_bound,
                "view {view} {cells:?} {replan:?}: worst gap {worst}"
            );
        }
    }
}

/// A pocket seen only from a doorway: the cell above the closed door has walls and a ball
/// around it, so only an agent standing in the (then open) doorway sees it. The oracle used to
/// compute that pose's view with the door closed (MiniGrid's occlusion starts at the agent's
/// own cell), found no complete tour and stopped at step 0 (MiniGrid's ObstructedMaze-Full,
/// seed 100007, exported as a text map). Nearest-frontier covers the same map.
#[test]
fn oracle_covers_a_pocket_seen_only_from_a_doorway() {
    let walled = "#####\n##.##\n##D##\n#>..#\n#####\n";
    let ball = "#####\n#A.##\n##D##\n#>..#\n#####\n";
    for t in [walled, ball] {
        let state = fnav_world::textmap::parse(t, std::path::Path::new("pocket.txt"))
            .unwrap_or_else(|e| panic!("{e}"));
        for kind in [ExplorerKind::Oracle, ExplorerKind::NearestFrontier] {
            for replan in [Replan::Commit, Replan::OnChange] {
                let mut r = EpisodeRunner::with_layout(
                    Arc::new(FixedLayout::new(state.clone())),
                    cfg(kind, replan),
                )
                .unwrap();
                let s = r.run(0);
                assert!(s.covered, "{kind:?} {replan:?} on\n{t}{s:?}");
            }
        }
    }
}

/// The tree bound ([`tree_cover_bound`]) against the exhaustive optimum on the random small
/// maps whose reachable cells form a tree: never above it (else it is no bound), equal to a
/// positive optimum on some maps and above zero on many (else it bounds nothing), and `None`
/// on maps with a cycle. It is loose (about a third of the optimum in total): a cell seen from
/// down a corridor only requires a cell far back, and turns at junctions are not counted.
#[test]
fn the_tree_bound_never_exceeds_the_exhaustive_optimum() {
    // (view, least tight maps, least positive bounds); measured 6 / 42 and 2 / 6: a 5-wide
    // view sees most of these maps from near the start.
    for (view, least_tight, least_positive) in [(3usize, 5, 30), (5, 1, 3)] {
        let mut rng = ChaCha8Rng::seed_from_u64(71 + view as u64);
        let (mut trees, mut cyclic, mut tight, mut positive) = (0, 0, 0, 0);
        let (mut sum_bound, mut sum_opt) = (0u32, 0u32);
        while trees < 150 {
            let Some((state, mut tp)) = tiny_map(&mut rng, 3..=20, view) else {
                continue;
            };
            let Some(b) = tree_cover_bound(&tp, state.agent_pos) else {
                cyclic += 1;
                continue;
            };
            trees += 1;
            let opt = optimal_steps(&state, &mut tp);
            assert!(
                b.steps <= opt,
                "view {view} map {trees}: bound {b:?} above the optimum {opt}"
            );
            tight += (b.steps == opt && opt > 0) as u32;
            positive += (b.steps > 0) as u32;
            sum_bound += b.steps;
            sum_opt += opt;
        }
        eprintln!(
            "view {view}: {trees} trees ({cyclic} maps with a cycle skipped), bound {sum_bound} \
             steps against the optimum's {sum_opt}, tight on {tight} (above 0), positive on {positive}"
        );
        assert!(cyclic > 0, "view {view}: no map with a cycle was refused");
        assert!(
            tight >= least_tight && positive >= least_positive,
            "view {view}: tight {tight}, positive {positive}"
        );
    }
}
