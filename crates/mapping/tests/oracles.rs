//! Oracle tests: every planner against a brute-force answer on the same seeded random problems,
//! and frontier detection against its definition computed naively.

use std::collections::{HashMap, VecDeque};

use fnav_mapping::traversable::grid_classes;
use fnav_mapping::{
    AStar, DistanceField, Executor, Frontiers, Passage, PlanGrid, Pose, PosePlanner,
};
use fnav_world::{Action, Cell, Color, Dir, DoorState, Env, Grid, Object, Pos, State, make};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_classes(rng: &mut ChaCha8Rng, w: usize, h: usize) -> Vec<Passage> {
    (0..w * h)
        .map(|_| match rng.random_range(0..10) {
            0..=2 => Passage::Blocked,
            3 => Passage::Unseen,
            4 => Passage::Door,
            _ => Passage::Free,
        })
        .collect()
}

#[test]
fn astar_length_equals_bfs_distance_on_random_grids() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut astar = AStar::new();
    let mut bfs = DistanceField::new();
    let mut path = Vec::new();
    let mut reached = 0;
    for _ in 0..300 {
        let (w, h) = (rng.random_range(2..25), rng.random_range(2..25));
        let class = random_classes(&mut rng, w, h);
        let g = PlanGrid::new(w, h, &class).unwrap();
        let s = Pos::new(rng.random_range(0..w as i32), rng.random_range(0..h as i32));
        bfs.compute(g, &[s], Passage::traversable);
        for _ in 0..10 {
            let t = Pos::new(rng.random_range(0..w as i32), rng.random_range(0..h as i32));
            let a = astar.path(g, s, t, Passage::traversable, &mut path);
            assert_eq!(a, bfs.get(t), "{w}x{h} {s:?} -> {t:?}");
            if let Some(len) = a {
                reached += 1;
                assert_eq!(path.len(), len as usize + 1);
                assert_eq!((path[0], *path.last().unwrap()), (s, t));
                for win in path.windows(2) {
                    let d = win[1] - win[0];
                    assert_eq!(d.x.abs() + d.y.abs(), 1);
                    assert!(g.get(win[1]).traversable());
                }
            }
        }
    }
    assert!(
        reached > 500,
        "the problems must be non-trivial ({reached})"
    );
}

/// A random walled grid with walls, closed/open/locked doors and keys, and a free start.
fn random_world(rng: &mut ChaCha8Rng) -> State {
    let (w, h) = (rng.random_range(4..10), rng.random_range(4..10));
    let mut g = Grid::new(w, h).unwrap();
    g.wall_rect(0, 0, w as i32, h as i32);
    let mut doors = 0;
    for x in 1..w as i32 - 1 {
        for y in 1..h as i32 - 1 {
            let c = match rng.random_range(0..20) {
                0..=4 => Cell::WALL,
                5 | 6 if doors < 4 => {
                    doors += 1;
                    Cell::door(Color::Red, DoorState::Closed)
                }
                7 => Cell::door(Color::Blue, DoorState::Open),
                8 => Cell::door(Color::Green, DoorState::Locked),
                9 => Cell::new(Object::Key, Color::Yellow),
                10 => Cell::new(Object::Floor, Color::Blue),
                _ => Cell::EMPTY,
            };
            g.set(Pos::new(x, y), c);
        }
    }
    let free: Vec<Pos> = (0..w as i32)
        .flat_map(|x| (0..h as i32).map(move |y| Pos::new(x, y)))
        .filter(|&p| g.get(p) == Cell::EMPTY)
        .collect();
    let agent = if free.is_empty() {
        g.set(Pos::new(1, 1), Cell::EMPTY);
        Pos::new(1, 1)
    } else {
        free[rng.random_range(0..free.len())]
    };
    State {
        grid: g,
        agent_pos: agent,
        agent_dir: Dir::ALL[rng.random_range(0..4)],
        carrying: None,
        step_count: 0,
        max_steps: u32::MAX,
        see_through_walls: false,
    }
}

/// Fewest MiniGrid actions (left, right, forward, toggle) to stand on each cell, by BFS over full
/// env states (pose and every door's state) stepped by the world crate itself.
fn brute_force_cell_costs(state: &State) -> HashMap<Pos, u32> {
    let mut env = Env::from_state(state.clone(), 7).unwrap();
    let (w, h) = (state.grid.width() as i32, state.grid.height() as i32);
    let doors: Vec<Pos> = (0..w)
        .flat_map(|x| (0..h).map(move |y| Pos::new(x, y)))
        .filter(|&p| state.grid.get(p).object == Object::Door)
        .collect();
    let key = |s: &State| {
        let d: Vec<u8> = doors.iter().map(|&p| s.grid.get(p).state as u8).collect();
        (s.agent_pos, s.agent_dir, d)
    };
    let mut seen = HashMap::new();
    let mut best: HashMap<Pos, u32> = HashMap::new();
    let mut q = VecDeque::new();
    seen.insert(key(state), 0u32);
    q.push_back((state.clone(), 0u32));
    while let Some((s, c)) = q.pop_front() {
        best.entry(s.agent_pos).or_insert(c);
        for a in [Action::Left, Action::Right, Action::Forward, Action::Toggle] {
            env.set_state(s.clone()).unwrap();
            env.step(a);
            let n = env.state();
            let k = key(&n);
            if let std::collections::hash_map::Entry::Vacant(e) = seen.entry(k) {
                e.insert(c + 1);
                q.push_back((n, c + 1));
            }
        }
    }
    best
}

#[test]
fn pose_planner_cost_equals_brute_force_over_env_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut planner = PosePlanner::new();
    let mut class = Vec::new();
    let mut plan = Vec::new();
    let mut through_doors = 0;
    for _ in 0..60 {
        let state = random_world(&mut rng);
        let truth = brute_force_cell_costs(&state);
        grid_classes(&state.grid, &mut class);
        let g = PlanGrid::new(state.grid.width(), state.grid.height(), &class).unwrap();
        let start = Pose::new(state.agent_pos, state.agent_dir);
        planner.search(g, start);
        for x in 0..g.width() as i32 {
            for y in 0..g.height() as i32 {
                let p = Pos::new(x, y);
                let ours = planner.cell_cost(p).map(|(c, _)| c);
                assert_eq!(ours, truth.get(&p).copied(), "cell {p:?} in {state:?}");
                let Some((cost, d)) = planner.cell_cost(p) else {
                    continue;
                };
                // The plan is executable in the world and lands on the goal pose.
                assert!(planner.path(Pose::new(p, d), &mut plan));
                assert_eq!(plan.len() as u32, cost);
                through_doors += plan.contains(&Action::Toggle) as u32;
                let mut env = Env::from_state(state.clone(), 7).unwrap();
                for &a in &plan {
                    env.step(a);
                }
                assert_eq!((env.agent_pos(), env.agent_dir()), (p, d));
            }
        }
        // Multi-target: the cheapest of several cells, any heading.
        let goals: Vec<Pos> = truth.keys().copied().take(3).collect();
        let c = planner.plan_to_cells(g, start, &goals, &mut plan);
        let want = goals.iter().filter_map(|p| truth.get(p)).min().copied();
        assert_eq!(c, want);
    }
    assert!(
        through_doors > 20,
        "plans must open doors ({through_doors})"
    );
}

#[test]
fn search_until_and_full_search_agree() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut a = PosePlanner::new();
    let mut b = PosePlanner::new();
    for _ in 0..200 {
        let (w, h) = (rng.random_range(2..20), rng.random_range(2..20));
        let class = random_classes(&mut rng, w, h);
        let g = PlanGrid::new(w, h, &class).unwrap();
        let s = Pose::new(
            Pos::new(rng.random_range(0..w as i32), rng.random_range(0..h as i32)),
            Dir::ALL[rng.random_range(0..4)],
        );
        let goal = Pose::new(
            Pos::new(rng.random_range(0..w as i32), rng.random_range(0..h as i32)),
            Dir::ALL[rng.random_range(0..4)],
        );
        a.search(g, s);
        let found = b.search_until(g, s, |p| p == goal).map(|(_, c)| c);
        assert_eq!(found, a.cost(goal));
    }
}

/// Naive frontier cells: scan the whole canvas with the definition.
fn naive_frontier(ex: &Executor) -> Vec<u32> {
    let m = ex.map();
    let c = m.side() as i32;
    let mut out = Vec::new();
    for x in 0..c {
        for y in 0..c {
            let p = Pos::new(x, y);
            let cell = m.cell(p);
            let traversable = matches!(cell[0], 1 | 3 | 8) || (cell[0] == 4 && cell[2] < 2);
            let borders_unseen = Dir::ALL.iter().any(|d| {
                let q = p + d.vec();
                q.x >= 0 && q.y >= 0 && q.x < c && q.y < c && !m.is_seen(q)
            });
            if m.is_seen(p) && traversable && borders_unseen {
                out.push(m.index(p).unwrap() as u32);
            }
        }
    }
    out
}

#[test]
fn frontiers_match_the_definition_on_random_episodes() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut fr = Frontiers::new();
    let mut quick = Frontiers::new();
    let mut planner = PosePlanner::new();
    let actions = [
        Action::Left,
        Action::Right,
        Action::Forward,
        Action::Forward,
        Action::Toggle,
    ];
    let mut checks = 0;
    for id in [
        "MiniGrid-FourRooms-v0",
        "MiniGrid-Empty-8x8-v0",
        "MiniGrid-DoorKey-8x8-v0",
        "MiniGrid-MultiRoom-N4-S5-v0",
    ] {
        let mut ex = Executor::new(make(id).unwrap(), 7).unwrap();
        for ep in 0..8u64 {
            ex.reset(500 + ep);
            for t in 0..120 {
                if t % 7 == 0 {
                    fr.update(ex.map(), &mut planner);
                    let m = ex.map();
                    assert_eq!(fr.cells(), &naive_frontier(&ex)[..], "{id} ep {ep} t {t}");
                    // Clusters partition the cells into 8-connected components.
                    let mut label = HashMap::new();
                    for k in 0..fr.clusters().len() {
                        for &i in fr.cluster_cells(k) {
                            assert!(label.insert(i, k).is_none());
                        }
                    }
                    assert_eq!(label.len(), fr.cells().len());
                    for &i in fr.cells() {
                        for &j in fr.cells() {
                            let (p, q) = (m.pos(i as usize), m.pos(j as usize));
                            if (p.x - q.x).abs() <= 1 && (p.y - q.y).abs() <= 1 {
                                assert_eq!(label[&i], label[&j], "adjacent cells split");
                            }
                        }
                    }
                    // Targets and reach poses are the naive argmins.
                    for (k, c) in fr.clusters().iter().enumerate() {
                        let best = fr
                            .cluster_cells(k)
                            .iter()
                            .filter_map(|&i| {
                                let p = m.pos(i as usize);
                                planner.cell_cost(p).map(|(cost, _)| (cost, p.x, p.y))
                            })
                            .min();
                        assert_eq!(c.target.map(|p| (c.target_cost, p.x, p.y)), best);
                        if let Some(t) = c.target {
                            let reach = Dir::ALL
                                .iter()
                                .filter(|d| !m.is_seen(t + d.vec()))
                                .filter_map(|&d| planner.cost(Pose::new(t, d)).map(|c| (c, d)))
                                .min();
                            assert_eq!(c.reach.map(|r| (c.reach_cost, r.dir)), reach);
                        }
                    }
                    // The early-exit decision picks exactly the full pass's nearest cluster.
                    let nearest = |f: &Frontiers| {
                        f.clusters()
                            .iter()
                            .filter_map(|c| {
                                let t = c.target?;
                                Some((c.reach_cost, t.x, t.y, c.reach?))
                            })
                            .min()
                    };
                    let want = nearest(&fr);
                    quick.update_nearest(ex.map(), &mut planner);
                    assert_eq!(quick.cells(), fr.cells());
                    assert_eq!(nearest(&quick), want, "{id} ep {ep} t {t}");
                    checks += 1;
                }
                ex.step(actions[rng.random_range(0..actions.len())]);
            }
        }
    }
    assert!(checks > 100);
}
