//! Procedural floorplans (`FrontierNav-Floorplan-<W>x<H>-v0`): rooms and corridors behind
//! doors, like the plan of an office floor.
//!
//! The map inside the outer wall is split recursively (binary space partition) along straight
//! walls one cell thick that neighbouring rooms share, until no room is wider or taller than
//! `max_room_size`; a split of a region that is long in both directions may instead cut a
//! corridor `corridor_width` cells wide across it. Corridors that meet are joined by an opening.
//! The rooms are then joined by doors on the walls between them: a random spanning tree of the
//! room adjacency graph (corridor doors first, so rooms open onto the corridors next to them),
//! plus each remaining adjacent pair with probability `loop_prob`, which closes loops. Each door
//! is a MiniGrid door of a random colour, closed with probability `closed_door_prob`, else open
//! (never locked). Every free cell is reachable from every other (closed doors count as
//! passable, as they are for the planners), and the agent starts on a uniformly drawn empty cell
//! with a uniform heading. There is no goal: the MiniGrid task on a floorplan only truncates.
//!
//! Generation is a pure function of the seed and the parameters, drawn from the same
//! [`NpRandom`] stream as MiniGrid's layouts (so `S + i` seeding applies unchanged), on flat
//! arrays: a 512x512 plan takes a few milliseconds.

use serde::{Deserialize, Serialize};

use super::params::{FamilyParams, canonical_id, check_prob, check_range};
use super::{Layout, random_free_pose};
use crate::cell::{Cell, Color, DoorState};
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// Parameters of a floorplan; sizes count cells. Checked by [`FloorplanParams::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FloorplanParams {
    /// Grid width, outer wall included, in 12..=1024 (default: 64).
    pub width: usize,
    /// Grid height, outer wall included, in 12..=1024 (default: 64).
    pub height: usize,
    /// Smallest side of a room's free interior (walls excluded), at least 2 (default: 4).
    pub min_room_size: usize,
    /// A region whose interior is wider or taller than this is split again, so rooms are at most
    /// this size; at least `2 * min_room_size`, so that any larger region can be split (default:
    /// 10).
    pub max_room_size: usize,
    /// Probability that the split of a region longer than `max_room_size` in both directions
    /// (and long enough for two rooms and a corridor) is a corridor instead of a wall (default:
    /// 0.5).
    pub corridor_prob: f64,
    /// Width of a corridor in free cells, in 1..=`max_room_size` (default: 2).
    pub corridor_width: usize,
    /// Probability that two adjacent rooms that the spanning tree already connects get a door of
    /// their own as well, closing a loop (default: 0.15).
    pub loop_prob: f64,
    /// Probability that a door is closed (unlocked) rather than open (default: 0.5).
    pub closed_door_prob: f64,
    /// MiniGrid truncation limit; `none` means `4 * width * height` (default: none).
    pub max_steps: Option<u32>,
}

impl Default for FloorplanParams {
    fn default() -> Self {
        FloorplanParams {
            width: 64,
            height: 64,
            min_room_size: 4,
            max_room_size: 10,
            corridor_prob: 0.5,
            corridor_width: 2,
            loop_prob: 0.15,
            closed_door_prob: 0.5,
            max_steps: None,
        }
    }
}

impl FamilyParams for FloorplanParams {
    fn validate(&self) -> Result<()> {
        check_range("width", self.width, 12, 1024)?;
        check_range("height", self.height, 12, 1024)?;
        let inner = self.width.min(self.height) - 2;
        if self.min_room_size < 2 || self.min_room_size > inner {
            return Err(Error::Env(format!(
                "`min_room_size` = {} must be in 2..={inner} (the interior of a {}x{} map)",
                self.min_room_size, self.width, self.height
            )));
        }
        if self.max_room_size < 2 * self.min_room_size {
            return Err(Error::Env(format!(
                "`max_room_size` = {} must be at least 2 * `min_room_size` = {}: a region just \
                 larger than max_room_size could not be split into two rooms of min_room_size",
                self.max_room_size,
                2 * self.min_room_size
            )));
        }
        check_range("corridor_width", self.corridor_width, 1, self.max_room_size)?;
        check_prob("corridor_prob", self.corridor_prob)?;
        check_prob("loop_prob", self.loop_prob)?;
        check_prob("closed_door_prob", self.closed_door_prob)?;
        if self.max_steps == Some(0) {
            return Err(Error::Env("`max_steps` must be at least 1".into()));
        }
        Ok(())
    }
}

impl FloorplanParams {
    /// The defaults at size `width x height`: what `FrontierNav-Floorplan-<W>x<H>-v0` builds.
    pub fn sized(width: usize, height: usize) -> FloorplanParams {
        FloorplanParams {
            width,
            height,
            ..FloorplanParams::default()
        }
    }
}

/// A floorplan layout (see the module docs); build it with [`Floorplan::new`].
#[derive(Clone, Debug)]
pub struct Floorplan {
    params: FloorplanParams,
}

/// A rectangle of the partition given by its wall lines (inclusive); its free interior is
/// `x0 + 1 ..= x1 - 1` by `y0 + 1 ..= y1 - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Region {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
    pub corridor: bool,
}

/// What one generation built, for tests: the rooms and corridors and each door with the two
/// regions it joins.
#[derive(Clone, Debug)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) struct Plan {
    pub regions: Vec<Region>,
    pub doors: Vec<(Pos, u32, u32)>,
}

const NONE: u32 = u32::MAX;

/// Union-find over region indices (path halving, union by size).
struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> UnionFind {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }
    fn find(&mut self, mut a: u32) -> u32 {
        while self.parent[a as usize] != a {
            let p = self.parent[self.parent[a as usize] as usize];
            self.parent[a as usize] = p;
            a = p;
        }
        a
    }
    /// Joins the sets of `a` and `b`; false if they were already one.
    fn union(&mut self, a: u32, b: u32) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
        true
    }
}

/// Fisher-Yates with numpy's `integers`, last element first.
pub(crate) fn shuffle<T>(rng: &mut NpRandom, v: &mut [T]) {
    for i in (1..v.len()).rev() {
        let j = rng.integers(0, i as i64 + 1) as usize;
        v.swap(i, j);
    }
}

/// Adjacent regions `a < b` and their door candidates `cand[start .. start + len]`.
#[derive(Clone, Copy)]
struct Edge {
    a: u32,
    b: u32,
    start: u32,
    len: u32,
}

impl Floorplan {
    /// A floorplan with checked parameters.
    pub fn new(params: FloorplanParams) -> Result<Floorplan> {
        params.validate()?;
        Ok(Floorplan { params })
    }

    /// The parameters.
    pub fn params(&self) -> &FloorplanParams {
        &self.params
    }

    /// Binary space partition into rooms and corridors (a stack, so the draw order is fixed).
    fn partition(&self, rng: &mut NpRandom) -> Vec<Region> {
        let p = &self.params;
        let (min, max, c) = (
            p.min_room_size as i32,
            p.max_room_size as i32,
            p.corridor_width as i32,
        );
        let (w, h) = (p.width as i32, p.height as i32);
        let mut leaves = Vec::new();
        let mut stack = vec![Region {
            x0: 0,
            y0: 0,
            x1: w - 1,
            y1: h - 1,
            corridor: false,
        }];
        while let Some(r) = stack.pop() {
            let (iw, ih) = (r.x1 - r.x0 - 1, r.y1 - r.y0 - 1);
            if r.corridor || (iw <= max && ih <= max) {
                leaves.push(r);
                continue;
            }
            // Split across the longer side among those above max (a coin on a tie).
            let vertical = if iw > max && ih > max {
                if iw != ih {
                    iw > ih
                } else {
                    rng.integers(0, 2) == 0
                }
            } else {
                iw > max
            };
            let (lo, hi, n, m) = if vertical {
                (r.x0, r.x1, iw, ih)
            } else {
                (r.y0, r.y1, ih, iw)
            };
            let part = |a: i32, b: i32, corridor: bool| {
                if vertical {
                    Region {
                        x0: a,
                        x1: b,
                        corridor,
                        ..r
                    }
                } else {
                    Region {
                        y0: a,
                        y1: b,
                        corridor,
                        ..r
                    }
                }
            };
            let corridor = n >= 2 * min + c + 2
                && m > max
                && p.corridor_prob > 0.0
                && rng.random() < p.corridor_prob;
            if corridor {
                // Walls at s and s + c + 1; rooms of at least min on both sides.
                let s = rng.integers((lo + min + 1) as i64, (hi - min - c - 1) as i64) as i32;
                stack.push(part(lo, s, false));
                stack.push(part(s, s + c + 1, true));
                stack.push(part(s + c + 1, hi, false));
            } else {
                // n > max >= 2 * min, so both sides get at least min cells.
                let s = rng.integers((lo + min + 1) as i64, (hi - min) as i64) as i32;
                stack.push(part(lo, s, false));
                stack.push(part(s, hi, false));
            }
        }
        leaves
    }

    /// Generates the grid and returns what it built (the start pose is drawn afterwards).
    pub(crate) fn build(&self, rng: &mut NpRandom, grid: &mut Grid) -> Plan {
        let p = &self.params;
        let (w, h) = (p.width, p.height);
        let regions = self.partition(rng);
        // Region label of every free cell (NONE on walls).
        let mut label = vec![NONE; w * h];
        for (k, r) in regions.iter().enumerate() {
            for y in r.y0 + 1..r.y1 {
                let row = y as usize * w;
                label[row + r.x0 as usize + 1..row + r.x1 as usize].fill(k as u32);
            }
        }
        grid.reset(w, h);
        for (i, &l) in label.iter().enumerate() {
            if l == NONE {
                grid.set(Pos::new((i % w) as i32, (i / w) as i32), Cell::WALL);
            }
        }
        // Door candidates: wall cells with a different region on two opposite sides.
        let mut cand: Vec<(u64, u32)> = Vec::new();
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let i = y * w + x;
                if label[i] != NONE {
                    continue;
                }
                for (a, b) in [(label[i - 1], label[i + 1]), (label[i - w], label[i + w])] {
                    if a != NONE && b != NONE && a != b {
                        let (a, b) = (a.min(b), a.max(b));
                        cand.push(((a as u64) << 32 | b as u64, i as u32));
                    }
                }
            }
        }
        cand.sort_unstable();
        let mut edges: Vec<Edge> = Vec::new();
        let mut k = 0;
        while k < cand.len() {
            let key = cand[k].0;
            let start = k;
            while k < cand.len() && cand[k].0 == key {
                k += 1;
            }
            edges.push(Edge {
                a: (key >> 32) as u32,
                b: key as u32,
                start: start as u32,
                len: (k - start) as u32,
            });
        }
        let is_corr = |e: &Edge| {
            (
                regions[e.a as usize].corridor,
                regions[e.b as usize].corridor,
            )
        };
        let mut uf = UnionFind::new(regions.len());
        // Corridors that meet are one hallway: open their whole shared wall.
        for e in edges.iter().filter(|e| is_corr(e) == (true, true)) {
            uf.union(e.a, e.b);
            for &(_, i) in &cand[e.start as usize..(e.start + e.len) as usize] {
                grid.set(
                    Pos::new(i as i32 % w as i32, i as i32 / w as i32),
                    Cell::EMPTY,
                );
            }
        }
        let mut to_corridor: Vec<Edge> = edges
            .iter()
            .copied()
            .filter(|e| matches!(is_corr(e), (true, false) | (false, true)))
            .collect();
        let mut between_rooms: Vec<Edge> = edges
            .iter()
            .copied()
            .filter(|e| is_corr(e) == (false, false))
            .collect();
        shuffle(rng, &mut to_corridor);
        shuffle(rng, &mut between_rooms);
        let mut doors = Vec::new();
        for e in to_corridor.iter().chain(&between_rooms) {
            let tree = uf.union(e.a, e.b);
            let looping = !tree && p.loop_prob > 0.0 && rng.random() < p.loop_prob;
            if !(tree || looping) {
                continue;
            }
            let i = cand[e.start as usize + rng.integers(0, e.len as i64) as usize].1 as i32;
            let pos = Pos::new(i % w as i32, i / w as i32);
            let color = Color::ALL[rng.integers(0, Color::ALL.len() as i64) as usize];
            let state = if rng.random() < p.closed_door_prob {
                DoorState::Closed
            } else {
                DoorState::Open
            };
            grid.set(pos, Cell::door(color, state));
            doors.push((pos, e.a, e.b));
        }
        Plan { regions, doors }
    }
}

impl Layout for Floorplan {
    fn id(&self) -> String {
        let p = &self.params;
        canonical_id(
            &format!("FrontierNav-Floorplan-{}x{}-v0", p.width, p.height),
            &FloorplanParams::sized(p.width, p.height),
            p,
        )
    }
    fn size(&self) -> (usize, usize) {
        (self.params.width, self.params.height)
    }
    fn max_steps(&self) -> u32 {
        let p = &self.params;
        p.max_steps.unwrap_or(4 * (p.width * p.height) as u32)
    }
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        self.build(rng, grid);
        random_free_pose(rng, grid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::Object;
    use crate::layout::testutil::*;
    use proptest::prelude::*;

    fn gen_plan(params: FloorplanParams, seed: u64) -> (Grid, Plan, (Pos, Dir)) {
        let f = Floorplan::new(params).unwrap();
        let mut g = Grid::new(1, 1).unwrap();
        let mut rng = NpRandom::from_seed(seed);
        let plan = f.build(&mut rng, &mut g);
        let pose = random_free_pose(&mut rng, &g);
        (g, plan, pose)
    }

    fn check_plan(params: &FloorplanParams, g: &Grid, plan: &Plan, pose: (Pos, Dir)) {
        let (w, h) = (params.width as i32, params.height as i32);
        assert_eq!((g.width(), g.height()), (params.width, params.height));
        assert_outer_wall(g);
        assert_free_cells_connected(g);
        assert_walls_one_thick(g);
        assert_doors_between_free_cells(g);
        assert_eq!(g.get(pose.0), Cell::EMPTY, "agent starts on an empty cell");
        // Rooms tile the interior, within the size range; corridors have their width.
        let (min, max) = (params.min_room_size as i32, params.max_room_size as i32);
        let mut area = 0;
        for r in &plan.regions {
            let (iw, ih) = (r.x1 - r.x0 - 1, r.y1 - r.y0 - 1);
            area += (iw * ih) as i64;
            assert!(r.x0 >= 0 && r.y0 >= 0 && r.x1 < w && r.y1 < h);
            if r.corridor {
                assert!(iw.min(ih) == params.corridor_width as i32, "{r:?}");
                assert!(iw.max(ih) > max, "corridors are long: {r:?}");
            } else {
                assert!(iw >= min && ih >= min && iw <= max && ih <= max, "{r:?}");
            }
        }
        let walls_and_doors = g
            .cells()
            .iter()
            .filter(|c| matches!(c.object, Object::Wall | Object::Door))
            .count() as i64;
        let openings = g.cells().len() as i64 - walls_and_doors - area;
        assert!(
            openings >= 0,
            "corridor openings are the only extra free cells"
        );
        // Every door lies on the wall between the two regions it joins.
        for &(p, a, b) in &plan.doors {
            assert_eq!(g.get(p).object, Object::Door);
            let inside = |r: &Region, q: Pos| q.x > r.x0 && q.x < r.x1 && q.y > r.y0 && q.y < r.y1;
            let (ra, rb) = (&plan.regions[a as usize], &plan.regions[b as usize]);
            let horiz = [Pos::new(p.x - 1, p.y), Pos::new(p.x + 1, p.y)];
            let vert = [Pos::new(p.x, p.y - 1), Pos::new(p.x, p.y + 1)];
            let joins = |[q1, q2]: [Pos; 2]| {
                (inside(ra, q1) && inside(rb, q2)) || (inside(rb, q1) && inside(ra, q2))
            };
            assert!(
                joins(horiz) || joins(vert),
                "door {p:?} not between {ra:?} {rb:?}"
            );
        }
    }

    #[test]
    fn default_plans_are_connected_thin_walled_and_doors_are_on_boundaries() {
        for (size, seeds) in [(12, 0..20), (32, 0..40), (64, 100..120), (128, 7..10)] {
            let params = FloorplanParams::sized(size, size);
            for seed in seeds {
                let (g, plan, pose) = gen_plan(params.clone(), seed);
                check_plan(&params, &g, &plan, pose);
                if size >= 32 {
                    assert!(plan.regions.len() > 4 && !plan.doors.is_empty());
                }
            }
        }
    }

    #[test]
    fn doors_are_open_and_closed_and_loops_follow_loop_prob() {
        let base = FloorplanParams::sized(96, 96);
        let (g, plan, _) = gen_plan(base.clone(), 5);
        let states: Vec<DoorState> = plan.doors.iter().map(|d| g.get(d.0).state).collect();
        assert!(states.contains(&DoorState::Open) && states.contains(&DoorState::Closed));
        assert!(!states.contains(&DoorState::Locked));
        // No loops: the doors (and corridor openings) form a tree over the regions.
        let tree = FloorplanParams {
            loop_prob: 0.0,
            corridor_prob: 0.0,
            ..base.clone()
        };
        let (g, plan, _) = gen_plan(tree.clone(), 5);
        assert_eq!(plan.doors.len(), plan.regions.len() - 1);
        assert_eq!(holes(&g), 0, "a tree of rooms has no loop");
        let all = FloorplanParams {
            loop_prob: 1.0,
            ..tree
        };
        let (g2, plan2, _) = gen_plan(all, 5);
        assert!(plan2.doors.len() > plan.doors.len() + 10);
        assert!(holes(&g2) > 10);
        let closed = FloorplanParams {
            closed_door_prob: 1.0,
            ..base.clone()
        };
        let (g, plan, _) = gen_plan(closed, 5);
        assert!(
            plan.doors
                .iter()
                .all(|d| g.get(d.0).state == DoorState::Closed)
        );
    }

    #[test]
    fn corridors_appear_and_can_be_turned_off() {
        let base = FloorplanParams::sized(128, 128);
        let (_, p, _) = gen_plan(base.clone(), 1);
        assert!(p.regions.iter().any(|r| r.corridor));
        let none = FloorplanParams {
            corridor_prob: 0.0,
            ..base
        };
        let (_, p, _) = gen_plan(none, 1);
        assert!(!p.regions.iter().any(|r| r.corridor));
    }

    #[test]
    fn bad_parameters_are_rejected_with_the_field_named() {
        let ok = FloorplanParams::default();
        for (bad, field) in [
            (
                FloorplanParams {
                    width: 11,
                    ..ok.clone()
                },
                "width",
            ),
            (
                FloorplanParams {
                    height: 1025,
                    ..ok.clone()
                },
                "height",
            ),
            (
                FloorplanParams {
                    min_room_size: 1,
                    ..ok.clone()
                },
                "min_room_size",
            ),
            (
                FloorplanParams {
                    width: 12,
                    min_room_size: 11,
                    max_room_size: 30,
                    ..ok.clone()
                },
                "min_room_size",
            ),
            (
                FloorplanParams {
                    max_room_size: 7,
                    ..ok.clone()
                },
                "max_room_size",
            ),
            (
                FloorplanParams {
                    corridor_width: 0,
                    ..ok.clone()
                },
                "corridor_width",
            ),
            (
                FloorplanParams {
                    corridor_width: 11,
                    ..ok.clone()
                },
                "corridor_width",
            ),
            (
                FloorplanParams {
                    loop_prob: 1.5,
                    ..ok.clone()
                },
                "loop_prob",
            ),
            (
                FloorplanParams {
                    corridor_prob: f64::NAN,
                    ..ok.clone()
                },
                "corridor_prob",
            ),
            (
                FloorplanParams {
                    closed_door_prob: -0.1,
                    ..ok.clone()
                },
                "closed_door_prob",
            ),
            (
                FloorplanParams {
                    max_steps: Some(0),
                    ..ok.clone()
                },
                "max_steps",
            ),
        ] {
            let e = Floorplan::new(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("`{field}`")), "{e}");
        }
    }

    #[test]
    fn a_512_plan_is_valid() {
        let params = FloorplanParams::sized(512, 512);
        let (g, plan, pose) = gen_plan(params.clone(), 100_000);
        check_plan(&params, &g, &plan, pose);
        let params = FloorplanParams::sized(1024, 12);
        let (g, plan, pose) = gen_plan(params.clone(), 3);
        check_plan(&params, &g, &plan, pose);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn any_size_and_valid_parameters_give_a_valid_plan(
            w in 12usize..160,
            h in 12usize..160,
            min in 2usize..6,
            extra in 0usize..8,
            corridor_width in 1usize..4,
            loop_prob in 0.0f64..1.0,
            seed in 0u64..1_000_000,
        ) {
            let params = FloorplanParams {
                width: w,
                height: h,
                min_room_size: min.min(w.min(h) - 2),
                max_room_size: 2 * min + extra,
                corridor_width,
                loop_prob,
                ..FloorplanParams::default()
            };
            let (g, plan, pose) = gen_plan(params.clone(), seed);
            check_plan(&params, &g, &plan, pose);
        }
    }
}
