//! A proven lower bound on the steps of *any* explorer on a perfect maze, with the map known,
//! against nearest-frontier's steps on the same seeds: how far below nearest-frontier full
//! coverage can be there at all.
//!
//! On a perfect maze the reachable cells form a tree (checked: edges = cells - 1). A cell `c`
//! is seen only from a position in `V(c)`, the positions of the poses whose view holds it (the
//! oracle planner's visible sets, [`TourPlanner::visible`], the env's own view rule). Where
//! `V(c)` is connected in the tree, every walk from the start that reaches it passes through
//! `p(c)`, its node closest to the start. MiniGrid's view leaks diagonally past wall corners,
//! so `V(c)` may have parts in other corridors; then `p(c)` is the lowest common ancestor of
//! `V(c)` in the tree, which every walk into any part passes. A walk from the root through every `p(c)` covers
//! the Steiner tree `T` of the root and the `p(c)`, and no such walk is shorter than
//! `2 |E(T)| - max depth` moves (each edge twice except on the way to where it ends). Turns
//! are steps too: at least two below every leaf of `T` but one (to come back) and one at every
//! corner of `T` but one (a node whose two edges in `T` are perpendicular).
//!
//! Prints, per seed and in the mean, nearest-frontier's steps, the bound, and their ratio.
//!
//! ```sh
//! cargo run --release -p fnav-tasks --example maze_bound -- FrontierNav-Maze-63x63-v0 30 100000
//! # ENV EPISODES FIRST_SEED; on-change, budget 200000
//! ```

use fnav_mapping::{Pose, Replan, TourPlanner};
use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig};
use fnav_world::{Dir, Pos};
use rayon::prelude::*;

/// One seed: nearest-frontier's steps, the bound, and how many cells' `p(c)` is a common
/// ancestor outside `V(c)` (MiniGrid's view leaks diagonally past wall corners, so a cell can
/// be seen from another corridor).
struct Bound {
    seed: u64,
    nf: u32,
    bound: u32,
    outside: usize,
}

fn bound(cfg: &FrontierTaskConfig, seed: u64) -> Result<Bound, String> {
    let mut t = FrontierTask::new(cfg.clone()).map_err(|e| e.to_string())?;
    t.reset(seed);
    let env = t.executor().env();
    let (grid, start) = (env.grid().clone(), env.agent_pos());
    let mut planner = TourPlanner::new(cfg.view_size);
    planner.load(&grid, env.see_through_walls(), start);
    let n = planner.reachable();
    // The tree: neighbours among reachable cells, BFS depth and parent from the start.
    let adjacent: Vec<Vec<usize>> = (0..n)
        .map(|r| {
            let p = planner.cell_pos(r);
            Dir::ALL
                .into_iter()
                .filter_map(|d| planner.cell_index(p + d.vec()))
                .collect()
        })
        .collect();
    let edges: usize = adjacent.iter().map(Vec::len).sum::<usize>() / 2;
    if edges + 1 != n {
        return Err(format!(
            "seed {seed}: {n} reachable cells and {edges} edges, not a tree (a braided maze?)"
        ));
    }
    let root = planner
        .cell_index(start)
        .ok_or("the start is not reachable")?;
    let (mut depth, mut parent) = (vec![u32::MAX; n], vec![usize::MAX; n]);
    let mut queue = vec![root];
    depth[root] = 0;
    let mut k = 0;
    while k < queue.len() {
        let r = queue[k];
        k += 1;
        for &q in &adjacent[r] {
            if depth[q] == u32::MAX {
                depth[q] = depth[r] + 1;
                parent[q] = r;
                queue.push(q);
            }
        }
    }
    // V(c) for every cell: the positions whose poses see it.
    let mut seers: Vec<Vec<usize>> = vec![Vec::new(); n];
    for r in 0..n {
        let pos: Pos = planner.cell_pos(r);
        for d in Dir::ALL {
            for (wi, &w) in planner.visible(Pose::new(pos, d)).iter().enumerate() {
                let mut w = w;
                while w != 0 {
                    let c = wi * 64 + w.trailing_zeros() as usize;
                    if seers[c].last() != Some(&r) {
                        seers[c].push(r);
                    }
                    w &= w - 1;
                }
            }
        }
    }
    // p(c): the lowest common ancestor of V(c). Every node of V(c) lies below it, so every
    // walk from the root into V(c) passes through it (where V(c) is connected it is V(c)'s
    // node closest to the root).
    let lca = |mut a: usize, mut b: usize| {
        while a != b {
            if depth[a] >= depth[b] {
                a = parent[a];
            } else {
                b = parent[b];
            }
        }
        a
    };
    let mut required = Vec::with_capacity(n);
    for set in &seers {
        let first = *set
            .first()
            .ok_or_else(|| format!("seed {seed}: a reachable cell no pose sees"))?;
        required.push(set.iter().fold(first, |a, &b| lca(a, b)));
    }
    let dropped = seers
        .iter()
        .zip(&required)
        .filter(|(set, p)| !set.contains(p))
        .count();
    // The Steiner tree of the root and the required nodes: each required node's path up to a
    // node already in it.
    let mut in_tree = vec![false; n];
    in_tree[root] = true;
    let (mut tree_edges, mut deepest) = (0u32, 0u32);
    for &p in &required {
        deepest = deepest.max(depth[p]);
        let mut r = p;
        while !in_tree[r] {
            in_tree[r] = true;
            tree_edges += 1;
            r = parent[r];
        }
    }
    // Turns: a walk turns around (two turns) in the subtree below every leaf of `T` but the
    // one it may end in, and turns at least once at every pass through a corner of `T` (a
    // node with two perpendicular edges in `T`), which it passes at least once, but for one
    // it may end at.
    let (mut leaves, mut corners) = (0u32, 0u32);
    for r in (0..n).filter(|&r| in_tree[r]) {
        let nbrs: Vec<usize> = adjacent[r]
            .iter()
            .copied()
            .filter(|&q| in_tree[q] && (parent[q] == r || parent[r] == q))
            .collect();
        if nbrs.len() == 1 && r != root {
            leaves += 1;
        }
        if let [a, b] = nbrs[..] {
            let (pa, pb) = (planner.cell_pos(a), planner.cell_pos(b));
            corners += (pa.x != pb.x && pa.y != pb.y) as u32;
        }
    }
    let turns = 2 * leaves.saturating_sub(1) + corners.saturating_sub(1);
    let mut nf = t.clone();
    while !nf.done() {
        nf.step(0).map_err(|e| e.to_string())?;
    }
    if !nf.covered() {
        return Err(format!(
            "seed {seed}: nearest-frontier did not cover the maze"
        ));
    }
    Ok(Bound {
        seed,
        nf: nf.steps(),
        bound: 2 * tree_edges - deepest + turns,
        outside: dropped,
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: maze_bound ENV EPISODES FIRST_SEED");
        std::process::exit(2);
    }
    let num = |i: usize, what: &str| -> u64 {
        args[i].parse().unwrap_or_else(|_| {
            eprintln!("{what} = {:?} is not a number", args[i]);
            std::process::exit(2)
        })
    };
    let (n, first) = (num(2, "EPISODES"), num(3, "FIRST_SEED"));
    let cfg = FrontierTaskConfig {
        env: args[1].clone(),
        replan: Replan::OnChange,
        max_steps: 200_000,
        ..Default::default()
    };
    let runs: Result<Vec<Bound>, String> = (0..n)
        .into_par_iter()
        .map(|i| bound(&cfg, first + i))
        .collect();
    let runs = runs.unwrap_or_else(|e| {
        eprintln!("{}: {e}", args[1]);
        std::process::exit(2)
    });
    for b in &runs {
        println!(
            "seed {}: nearest-frontier {} steps, bound {} steps ({:.3}), {} cells seen from \
             beyond their common ancestor",
            b.seed,
            b.nf,
            b.bound,
            b.bound as f64 / b.nf as f64,
            b.outside
        );
    }
    let mean = |f: &dyn Fn(&Bound) -> u32| {
        runs.iter().map(|b| f(b) as f64).sum::<f64>() / runs.len().max(1) as f64
    };
    let (nf, lb) = (mean(&|b| b.nf), mean(&|b| b.bound));
    println!(
        "{{\"env\": \"{}\", \"episodes\": {n}, \"first_seed\": {first}, \"nearest_frontier\": \
         {nf:.1}, \"bound\": {lb:.1}, \"ratio\": {:.4}, \"cells_seen_from_beyond\": {}}}",
        args[1],
        lb / nf,
        runs.iter().map(|b| b.outside).sum::<usize>()
    );
}
