//! A lower bound on the steps of any walk that sees every reachable cell, for maps whose
//! reachable cells form a tree (perfect mazes): the floor under the oracle's tour, which is
//! only an upper bound on the optimum.
//!
//! A cell `c` other than the start (seen at the start) is seen only from a position in `V(c)`,
//! the cells of the poses whose visible sets ([`TourPlanner::visible`], the env's own view rule)
//! hold it. Every walk from the start
//! into `V(c)` passes through the lowest common ancestor of `V(c)` in the tree rooted at the
//! start (MiniGrid's view leaks diagonally past wall corners, so `V(c)` can have parts in other
//! corridors; where it is connected the ancestor is its cell nearest the start). A walk through
//! all those cells covers their Steiner tree `T`, which takes at least `2 |E(T)| - depth(T)`
//! moves: every edge twice but those on the way to where it ends. Turns are steps too: below
//! every leaf of `T` the walk turns around (two turns), and at every corner of `T` (a cell
//! whose two edges in `T` are perpendicular) it turns at least once, except at the one leaf
//! or corner where it may end.

use fnav_world::{Dir, Pos};

use crate::{Pose, TourPlanner};

/// [`tree_cover_bound`]'s result.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeBound {
    /// Low-level steps no walk that sees every reachable cell can go below.
    pub steps: u32,
    /// Of which moves (the rest are turns).
    pub moves: u32,
    /// Cells whose required cell (the common ancestor) lies outside `V(c)`.
    pub seen_from_beyond: usize,
}

/// The bound for the world `tp` has loaded, from `start` (a reachable cell); `None` when its
/// reachable cells do not form a tree (a cycle: a braided maze, a room).
pub fn tree_cover_bound(tp: &TourPlanner, start: Pos) -> Option<TreeBound> {
    let n = tp.reachable();
    let root = tp.cell_index(start)?;
    let adjacent: Vec<Vec<usize>> = (0..n)
        .map(|r| {
            let p = tp.cell_pos(r);
            Dir::ALL
                .into_iter()
                .filter_map(|d| tp.cell_index(p + d.vec()))
                .collect()
        })
        .collect();
    if adjacent.iter().map(Vec::len).sum::<usize>() / 2 + 1 != n {
        return None;
    }
    let (mut depth, mut parent) = (vec![u32::MAX; n], vec![usize::MAX; n]);
    let mut queue = Vec::with_capacity(n);
    queue.push(root);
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
    // For every cell, the common ancestor of the cells that see it.
    let mut meet = vec![usize::MAX; n];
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
    // The start cell is seen at the start (the observed map records it).
    meet[root] = root;
    for r in 0..n {
        for d in Dir::ALL {
            for (wi, &w) in tp.visible(Pose::new(tp.cell_pos(r), d)).iter().enumerate() {
                let mut w = w;
                while w != 0 {
                    let c = wi * 64 + w.trailing_zeros() as usize;
                    meet[c] = if meet[c] == usize::MAX {
                        r
                    } else {
                        lca(meet[c], r)
                    };
                    w &= w - 1;
                }
            }
        }
    }
    // A reachable cell no pose sees cannot be covered at all.
    if meet.contains(&usize::MAX) {
        return None;
    }
    let sees = |r: usize, c: usize| {
        Dir::ALL
            .into_iter()
            .any(|d| tp.visible(Pose::new(tp.cell_pos(r), d))[c / 64] >> (c % 64) & 1 == 1)
    };
    let seen_from_beyond = (0..n).filter(|&c| c != root && !sees(meet[c], c)).count();
    // The Steiner tree of the root and the required cells.
    let mut in_tree = vec![false; n];
    in_tree[root] = true;
    let (mut edges, mut deepest) = (0u32, 0u32);
    for &m in &meet {
        deepest = deepest.max(depth[m]);
        let mut r = m;
        while !in_tree[r] {
            in_tree[r] = true;
            edges += 1;
            r = parent[r];
        }
    }
    let (mut leaves, mut corners) = (0u32, 0u32);
    for r in (0..n).filter(|&r| in_tree[r]) {
        let mut nbrs = adjacent[r]
            .iter()
            .copied()
            .filter(|&q| in_tree[q] && (parent[q] == r || parent[r] == q));
        match (nbrs.next(), nbrs.next(), nbrs.next()) {
            (Some(_), None, None) if r != root => leaves += 1,
            (Some(a), Some(b), None) => {
                let (pa, pb) = (tp.cell_pos(a), tp.cell_pos(b));
                corners += (pa.x != pb.x && pa.y != pb.y) as u32;
            }
            _ => {}
        }
    }
    let moves = 2 * edges - deepest;
    let turns = 2 * leaves.saturating_sub(1) + corners.saturating_sub(1);
    Some(TreeBound {
        steps: moves + turns,
        moves,
        seen_from_beyond,
    })
}
