//! Frontier cells and their 8-connected clusters (Yamauchi 1997), DESIGN.md's definitions.
//!
//! A frontier cell is seen, traversable and 4-adjacent to an unseen canvas cell. Clusters are its
//! 8-connected components. Each cluster gets, from a pose-planner pass started at the agent:
//! a *target* (its cell with the cheapest cost over all headings; ties to the smaller `(x, y)`)
//! and a *reach pose* (standing on the target facing one of its unseen 4-neighbours, the
//! cheapest; ties to the lower heading index) with the reach cost, which is what executing the
//! sub-goal costs. Scans only cover the seen bounding box and all buffers are reused, so a
//! decision allocates nothing once warmed up.

use fnav_world::{Dir, Pos};

use crate::observed_map::ObservedMap;
use crate::pose::Pose;
use crate::pose_planner::PosePlanner;

/// One 8-connected frontier cluster.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cluster {
    /// Offset of its cells in [`Frontiers::cluster_cells`]' backing array.
    start: u32,
    /// Number of cells.
    pub size: u32,
    /// Target cell (canvas), `None` when no cell of the cluster is reachable.
    pub target: Option<Pos>,
    /// Cost of the target cell with the cheapest heading.
    pub target_cost: u32,
    /// The pose that reveals the target's unseen neighbour, cheapest first.
    pub reach: Option<Pose>,
    /// Cost of the reach pose (the sub-goal's plan length).
    pub reach_cost: u32,
}

/// Frontier cells and clusters of one map state (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct Frontiers {
    cells: Vec<u32>,
    cluster_cells: Vec<u32>,
    clusters: Vec<Cluster>,
    mark: Vec<u32>,
    label: Vec<u32>,
    generation: u32,
    stack: Vec<u32>,
    complete: bool,
}

impl Frontiers {
    /// Empty buffers.
    pub fn new() -> Frontiers {
        Frontiers::default()
    }

    /// Finds the frontier cells of `map` and groups them into clusters (without targets: see
    /// [`Frontiers::assign_targets`]). Cells are listed in increasing `(x, y)`; clusters in the
    /// order of their smallest cell.
    pub fn detect(&mut self, map: &ObservedMap) {
        let side = map.side();
        self.cells.clear();
        self.cluster_cells.clear();
        self.clusters.clear();
        self.complete = false;
        if self.mark.len() != side * side {
            self.mark.clear();
            self.mark.resize(side * side, 0);
            self.label.clear();
            self.label.resize(side * side, 0);
            self.generation = 0;
        }
        // Two generations per call: `g` marks frontier cells, `g + 1` visited ones.
        self.generation = self.generation.wrapping_add(2);
        if self.generation < 2 {
            self.mark.fill(0);
            self.generation = 2;
        }
        let g = self.generation;
        let (lo, hi) = map.seen_bbox();
        let flags = map.frontier_mask();
        for x in lo.x as usize..=hi.x as usize {
            let col = x * side;
            for i in col + lo.y as usize..=col + hi.y as usize {
                if flags[i] {
                    self.cells.push(i as u32);
                    self.mark[i] = g;
                }
            }
        }
        let visited = g + 1;
        for k in 0..self.cells.len() {
            let i0 = self.cells[k] as usize;
            if self.mark[i0] != g {
                continue;
            }
            let start = self.cluster_cells.len() as u32;
            let id = self.clusters.len() as u32;
            self.mark[i0] = visited;
            self.stack.push(i0 as u32);
            while let Some(i) = self.stack.pop() {
                self.cluster_cells.push(i);
                self.label[i as usize] = id;
                let p = map.pos(i as usize);
                let interior = p.x > 0 && p.y > 0 && p.x + 1 < side as i32 && p.y + 1 < side as i32;
                if interior {
                    // Off-by-one-row offsets: no bounds arithmetic for the common case.
                    let s = side as isize;
                    for off in [-s - 1, -s, -s + 1, -1, 1, s - 1, s, s + 1] {
                        let j = (i as isize + off) as usize;
                        if self.mark[j] == g {
                            self.mark[j] = visited;
                            self.stack.push(j as u32);
                        }
                    }
                    continue;
                }
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        if let Some(j) = map.index(Pos::new(p.x + dx, p.y + dy))
                            && self.mark[j] == g
                        {
                            self.mark[j] = visited;
                            self.stack.push(j as u32);
                        }
                    }
                }
            }
            let end = self.cluster_cells.len();
            self.cluster_cells[start as usize..end].sort_unstable();
            self.clusters.push(Cluster {
                start,
                size: end as u32 - start,
                target: None,
                target_cost: u32::MAX,
                reach: None,
                reach_cost: u32::MAX,
            });
        }
    }

    /// Sets every cluster's target and reach pose from `planner`'s last search, which must have
    /// started at the agent's pose on this `map`.
    pub fn assign_targets(&mut self, map: &ObservedMap, planner: &PosePlanner) {
        self.complete = true;
        for c in &mut self.clusters {
            c.target = None;
            c.target_cost = u32::MAX;
            c.reach = None;
            c.reach_cost = u32::MAX;
            let cells = &self.cluster_cells[c.start as usize..(c.start + c.size) as usize];
            // Cells are in increasing (x, y): strict `<` keeps ties on the smaller cell.
            for &i in cells {
                let p = map.pos(i as usize);
                if let Some((cost, _)) = planner.cell_cost(p)
                    && cost < c.target_cost
                {
                    c.target_cost = cost;
                    c.target = Some(p);
                }
            }
            if let Some(t) = c.target {
                let unseen = map.unseen_neighbours(t);
                for d in Dir::ALL {
                    if unseen & (1 << d as u8) == 0 {
                        continue;
                    }
                    if let Some(cost) = planner.cost(Pose::new(t, d))
                        && cost < c.reach_cost
                    {
                        c.reach_cost = cost;
                        c.reach = Some(Pose::new(t, d));
                    }
                }
            }
        }
    }

    /// Detects, runs a full pose search from the agent and assigns targets: everything an
    /// explorer needs for one decision.
    pub fn update(&mut self, map: &ObservedMap, planner: &mut PosePlanner) {
        planner.search(map.plan_grid(), map.agent());
        self.detect(map);
        self.assign_targets(map, planner);
    }

    /// The cheap decision of nearest-frontier: detects clusters, then runs the pose search from
    /// the agent only until the cheapest reach pose over all clusters is settled (costs are
    /// final in pop order, and a cluster's reach cost is at least its target's cost). Every
    /// cluster whose reach cost is the minimum gets exactly the target and reach pose of
    /// [`Frontiers::update`]; the others may be left without ([`Frontiers::complete`] is false).
    pub fn update_nearest(&mut self, map: &ObservedMap, planner: &mut PosePlanner) {
        self.detect(map);
        let settled = self.generation + 1;
        let side = map.side();
        let mut best = u32::MAX;
        let (mark, label, clusters) = (&self.mark, &self.label, &mut self.clusters);
        planner.search_with(map.plan_grid(), map.agent(), |cell, d, c| {
            if c > best {
                return true;
            }
            if mark[cell] != settled {
                return false;
            }
            let k = label[cell] as usize;
            let p = Pos::new((cell / side) as i32, (cell % side) as i32);
            let cl = &mut clusters[k];
            let is_target = match cl.target {
                None => true,
                Some(t) if c == cl.target_cost && (p.x, p.y) < (t.x, t.y) => true,
                Some(t) => t == p,
            };
            if !is_target {
                return false;
            }
            if cl.target != Some(p) {
                let had_reach = cl.reach.is_some();
                cl.target = Some(p);
                cl.target_cost = c;
                cl.reach = None;
                cl.reach_cost = u32::MAX;
                if had_reach {
                    best = clusters
                        .iter()
                        .filter(|c| c.reach.is_some())
                        .map(|c| c.reach_cost)
                        .min()
                        .unwrap_or(u32::MAX);
                }
            }
            let cl = &mut clusters[k];
            if map.unseen_neighbours(p) & (1 << d as u8) != 0
                && (cl.reach.is_none() || (c, d) < (cl.reach_cost, cl.reach.unwrap().dir))
            {
                cl.reach = Some(Pose::new(p, d));
                cl.reach_cost = c;
                best = best.min(c);
            }
            false
        });
    }

    /// Whether every cluster's target and reach pose were computed (a full
    /// [`Frontiers::update`]) rather than only the nearest ones.
    #[inline]
    pub fn complete(&self) -> bool {
        self.complete
    }

    /// All frontier cells (canvas indices, increasing).
    #[inline]
    pub fn cells(&self) -> &[u32] {
        &self.cells
    }

    /// The clusters.
    #[inline]
    pub fn clusters(&self) -> &[Cluster] {
        &self.clusters
    }

    /// The cells of cluster `k` (canvas indices, increasing).
    #[inline]
    pub fn cluster_cells(&self, k: usize) -> &[u32] {
        let c = &self.clusters[k];
        &self.cluster_cells[c.start as usize..(c.start + c.size) as usize]
    }

    /// Whether no frontier is left.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::executor::Executor;
    use fnav_world::make;

    #[test]
    fn start_cell_is_a_reachable_frontier_revealed_by_turning_round() {
        // The map after the first observation of FourRooms seed 100000.
        let mut exec = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        exec.reset(100000);
        let m = exec.map();
        let mut f = Frontiers::new();
        let mut pl = PosePlanner::new();
        f.update(m, &mut pl);
        let a = m.agent();
        let k = (0..f.clusters().len())
            .find(|&k| {
                f.cluster_cells(k)
                    .contains(&(m.index(a.pos).unwrap() as u32))
            })
            .expect("start cell is in a cluster");
        let c = f.clusters()[k];
        assert_eq!(c.target, Some(a.pos));
        assert_eq!(c.target_cost, 0);
        let r = c.reach.unwrap();
        assert!(!m.is_seen(r.front()));
        assert!(c.reach_cost >= 1 && c.reach_cost <= 2);
        let total: u32 = f.clusters().iter().map(|c| c.size).sum();
        assert_eq!(total as usize, f.cells().len());
    }
}
