//! The full-knowledge oracle explorer: DESIGN.md's lower-bound yardstick.
//!
//! It reads the *true* world ([`DecisionContext::env`], privileged) and plans a tour of poses
//! whose views together see every reachable cell, then executes it one low-level step at a time
//! under the same step rules as every explorer (left, right, forward, toggle for closed doors;
//! the runner observes after every step, so coverage is counted exactly as for the others).
//!
//! # Planner ([`TourPlanner`])
//!
//! - Candidates: every reachable cell x 4 headings. Each pose's visible set of reachable cells is
//!   a bitset computed with the world's own view code ([`fnav_world::view::view_cells`],
//!   MiniGrid's occlusion, the configured view size), minus the agent's own cell (the map skips
//!   it).
//! - The walk is *simulated exactly*: after every planned action the simulated seen set grows by
//!   that pose's view, as the observed map will, so a plan's step count is known before it runs
//!   and waypoints whose cells an earlier leg already saw are skipped.
//! - Several tours are built and the one with the fewest simulated steps wins:
//!   greedy next-best-view (`gain / (cost + alpha)` for a few `alpha`, re-scored after every leg)
//!   and greedy set cover (pruned of redundant poses) ordered by a nearest-neighbour tour over
//!   pose-space costs, improved by 2-opt and or-opt.
//! - Closed doors are opaque until a planned `toggle` opens them in the simulated grid; then
//!   the visible sets of the poses within view reach of the door are recomputed, so the
//!   simulation stays exact with doors too.
//! - Caches, none of which changes a tour ([`TourPlanner::plain`] is the planner without
//!   them; a test in `fnav-tasks` compares the two plan for plan): simulated toggles write an
//!   undo log that restoring copies back; a door opening's changed visible sets are kept per
//!   door and reused when the grid around it is the same; the set cover is a lazy greedy over
//!   a heap of stale gains; a greedy tour keeps every pose's gain current as cells are seen
//!   (through per-cell lists of the poses that see them) instead of counting it afresh at
//!   every leg. On Floorplan-64 a plan takes about a quarter of the plain planner's time, on
//!   Floorplan-128 a tenth (`examples/tail_cost.rs` in `fnav-tasks`).
//!
//! # Replan modes
//!
//! `commit` plans once and executes the tour to its end (re-planning only if the world did not
//! do what the plan expected). `on-change` also re-plans the rest of the tour at every
//! `ceil(legs / 10)`-th waypoint (legs of its first plan: about ten re-plans an episode on any
//! map), and keeps the new tour only when it is shorter, so it is never worse than its own
//! remaining plan, unless the executed path saw more than the simulation predicted (through a
//! door it opened): then the new tour replaces the stale one.
//!
//! It is not a possible policy (it knows the map), only the reference the others are divided by.
//! How far from optimal it is was measured against an exhaustive search over
//! `(pose, seen set)` states on small maps (`tests/oracle_explorer.rs`, `docs/explore/oracle.md`).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use fnav_world::view::{view_cells, view_to_world};
use fnav_world::{Action, Cell, Dir, DoorState, Env, Grid, Object, Pos};

use super::{Choice, DecisionContext, Explorer, Replan};
use crate::pose::Pose;
use crate::pose_planner::PosePlanner;
use crate::traversable::{Passage, PlanGrid, grid_classes};

/// `alpha` values of the greedy next-best-view tours (`gain / (cost + alpha)`).
const ALPHAS: [f64; 4] = [0.0, 1.0, 3.0, 8.0];
const NO_CELL: u32 = u32::MAX;

/// A planned tour: actions, where each waypoint's leg starts, and the simulated seen count
/// after every action.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Tour {
    /// The actions, in order.
    pub actions: Vec<Action>,
    /// Indices into `actions` where a waypoint's leg starts.
    pub legs: Vec<usize>,
    /// Seen reachable cells predicted after each action.
    pub seen_after: Vec<u32>,
    /// Whether the simulated walk sees every reachable cell.
    pub complete: bool,
}

impl Tour {
    fn clear(&mut self) {
        self.actions.clear();
        self.legs.clear();
        self.seen_after.clear();
        self.complete = false;
    }
}

/// Plans view tours on a true grid (see the module docs). Buffers are kept between calls.
#[derive(Clone, Debug)]
pub struct TourPlanner {
    view: usize,
    see_through: bool,
    /// The simulated world (doors open as planned toggles open them).
    grid: Grid,
    class: Vec<Passage>,
    w: usize,
    h: usize,
    /// Flat cell `x * h + y` -> reachable index, or [`NO_CELL`].
    index: Vec<u32>,
    /// Reachable index -> flat cell.
    cells: Vec<u32>,
    words: usize,
    /// Visible sets, `words` per pose, pose `r * 4 + dir`.
    vis: Vec<u64>,
    /// Largest visible set over all poses (a bound on any pose's gain).
    max_vis: u32,
    planner: PosePlanner,
    view_buf: Vec<Cell>,
    mask_buf: Vec<bool>,
    scratch: Vec<Action>,
    best: Tour,
    cand: Tour,
    /// What the simulated toggles since the last [`TourPlanner::restore`] overwrote, so that
    /// restoring copies it back instead of recomputing views: grid cells, and pose indices
    /// with their old visible sets (`words` each).
    undo_cells: Vec<(Pos, Cell)>,
    undo_poses: Vec<u32>,
    undo_vis: Vec<u64>,
    /// Door openings already simulated, per flat cell: the visible sets an opening changes
    /// depend only on the grid within twice the view reach of the door, so the same opening
    /// in the same surroundings (every tour of every plan on one world opens the same doors)
    /// is a copy.
    openings: Vec<Vec<Opening>>,
    window_buf: Vec<Cell>,
    old_buf: Vec<u64>,
    /// Per reachable cell, the poses whose visible set holds it or once held it (a superset:
    /// read with a check of the pose's current set), so that a greedy tour keeps every pose's
    /// gain current as cells are seen instead of counting it again at every leg.
    seers: Vec<Vec<u32>>,
    /// Every pose's count of visible cells not in the greedy tour's seen set, while
    /// `tracking`.
    gain: Vec<u32>,
    tracking: bool,
    /// Plans without the undo log, the door-opening cache, the lazy set cover and the tracked
    /// gains ([`TourPlanner::plain`]).
    plain: bool,
}

/// One simulated door opening: the grid around the door before it (`window`), and the poses
/// whose visible sets it changed, with their new sets (`words` each).
#[derive(Clone, Debug)]
struct Opening {
    window: Vec<Cell>,
    poses: Vec<u32>,
    vis: Vec<u64>,
}

fn count(bits: &[u64]) -> u32 {
    bits.iter().map(|w| w.count_ones()).sum()
}

fn new_bits(vis: &[u64], seen: &[u64]) -> u32 {
    vis.iter()
        .zip(seen)
        .map(|(v, s)| (v & !s).count_ones())
        .sum()
}

impl TourPlanner {
    /// Empty buffers with a `view`-sized view.
    pub fn new(view: usize) -> TourPlanner {
        TourPlanner {
            view,
            see_through: false,
            grid: Grid::new(1, 1).expect("a 1x1 grid"),
            class: Vec::new(),
            w: 0,
            h: 0,
            index: Vec::new(),
            cells: Vec::new(),
            words: 1,
            vis: Vec::new(),
            max_vis: 0,
            planner: PosePlanner::new(),
            view_buf: Vec::new(),
            mask_buf: Vec::new(),
            scratch: Vec::new(),
            best: Tour::default(),
            cand: Tour::default(),
            undo_cells: Vec::new(),
            undo_poses: Vec::new(),
            undo_vis: Vec::new(),
            openings: Vec::new(),
            window_buf: Vec::new(),
            old_buf: Vec::new(),
            seers: Vec::new(),
            gain: Vec::new(),
            tracking: false,
            plain: false,
        }
    }

    /// A planner that recomputes every visible set a simulated door changes, rescans every
    /// pose for each set-cover pick and counts every pose's gain afresh at every greedy leg:
    /// the plain algorithm, which the default planner's caches must reproduce tour for tour
    /// (tested), and the reference for what they save (`examples/tail_cost.rs` in
    /// `fnav-tasks`).
    pub fn plain(view: usize) -> TourPlanner {
        TourPlanner {
            plain: true,
            ..TourPlanner::new(view)
        }
    }

    /// Loads the world: its grid, the reachable area from `from` (world coordinates) and every
    /// pose's visible set.
    pub fn load(&mut self, grid: &Grid, see_through_walls: bool, from: Pos) {
        self.grid.clone_from(grid);
        self.see_through = see_through_walls;
        self.w = grid.width();
        self.h = grid.height();
        grid_classes(grid, &mut self.class);
        // Reachable area: 4-connected traversable cells from `from` (DESIGN.md).
        self.index.clear();
        self.index.resize(self.w * self.h, NO_CELL);
        self.cells.clear();
        let s = from.x as usize * self.h + from.y as usize;
        if self.class[s].traversable() {
            self.index[s] = 0;
            self.cells.push(s as u32);
        }
        let mut k = 0;
        while k < self.cells.len() {
            let c = self.cells[k] as usize;
            k += 1;
            let p = Pos::new((c / self.h) as i32, (c % self.h) as i32);
            for d in Dir::ALL {
                let q = p + d.vec();
                if !q.in_bounds(self.w, self.h) {
                    continue;
                }
                let qi = q.x as usize * self.h + q.y as usize;
                if self.index[qi] == NO_CELL && self.class[qi].traversable() {
                    self.index[qi] = self.cells.len() as u32;
                    self.cells.push(qi as u32);
                }
            }
        }
        self.words = self.cells.len().div_ceil(64).max(1);
        self.compute_vis();
        self.undo_cells.clear();
        self.undo_poses.clear();
        self.undo_vis.clear();
        self.openings.clear();
        self.openings.resize_with(self.w * self.h, Vec::new);
        self.seers.iter_mut().for_each(Vec::clear);
        self.seers.resize_with(self.cells.len(), Vec::new);
        for k in 0..self.cells.len() * 4 {
            let b = k * self.words;
            for (wi, &v) in self.vis[b..b + self.words].iter().enumerate() {
                let mut v = v;
                while v != 0 {
                    self.seers[wi * 64 + v.trailing_zeros() as usize].push(k as u32);
                    v &= v - 1;
                }
            }
        }
    }

    /// Pose `k`'s visible set changed from `old`: adds it to the seers of the cells it now
    /// sees and did not before (a greedy tour refreshes its gain itself).
    fn vis_changed(&mut self, k: usize, old: &[u64]) {
        let b = k * self.words;
        for wi in 0..self.words {
            let mut v = self.vis[b + wi] & !old[wi];
            while v != 0 {
                let list = &mut self.seers[wi * 64 + v.trailing_zeros() as usize];
                if !list.contains(&(k as u32)) {
                    list.push(k as u32);
                }
                v &= v - 1;
            }
        }
    }

    /// Number of reachable cells.
    pub fn reachable(&self) -> usize {
        self.cells.len()
    }

    /// The reachable index of world cell `p`, if it is reachable.
    pub fn cell_index(&self, p: Pos) -> Option<usize> {
        if !p.in_bounds(self.w, self.h) {
            return None;
        }
        let i = self.index[p.x as usize * self.h + p.y as usize];
        (i != NO_CELL).then_some(i as usize)
    }

    /// The world cell of reachable index `r`.
    pub fn cell_pos(&self, r: usize) -> Pos {
        let c = self.cells[r] as usize;
        Pos::new((c / self.h) as i32, (c % self.h) as i32)
    }

    /// Bitset words per set.
    pub fn words(&self) -> usize {
        self.words
    }

    fn compute_vis(&mut self) {
        let v = self.view;
        self.view_buf.resize(v * v, Cell::WALL);
        self.mask_buf.resize(v * v, false);
        self.vis.clear();
        self.vis.resize(self.cells.len() * 4 * self.words, 0);
        self.max_vis = 0;
        for r in 0..self.cells.len() {
            for d in Dir::ALL {
                self.fill_vis(r, d);
            }
        }
    }

    /// Recomputes the visible set of pose `(cell r, d)` on the simulated grid. A pose on a
    /// closed door's cell sees as if the door were open: the agent can stand there only after
    /// opening it, and MiniGrid's occlusion starts from the agent's own cell, so a closed door
    /// there would hide everything (a pocket seen only from a doorway was then never visible,
    /// no tour was complete, and the oracle stopped at step 0).
    fn fill_vis(&mut self, r: usize, d: Dir) {
        let v = self.view;
        let own = (v / 2) * v + v - 1;
        let p = self.cell_pos(r);
        let here = self.grid.get(p);
        let closed = here.object == Object::Door && here.state == DoorState::Closed;
        if closed {
            self.grid.set(p, Cell::door(here.color, DoorState::Open));
        }
        view_cells(
            &self.grid,
            p,
            d,
            v,
            self.see_through,
            &mut self.view_buf,
            &mut self.mask_buf,
        );
        if closed {
            self.grid.set(p, here);
        }
        let base = (r * 4 + d as usize) * self.words;
        self.vis[base..base + self.words].fill(0);
        for k in 0..v * v {
            if k == own || !self.mask_buf[k] {
                continue;
            }
            let q = view_to_world(p, d, v, k / v, k % v);
            if let Some(i) = self.cell_index(q) {
                self.vis[base + i / 64] |= 1 << (i % 64);
            }
        }
        // Only ever raised, so it stays an upper bound on every pose's gain.
        self.max_vis = self.max_vis.max(count(&self.vis[base..base + self.words]));
    }

    /// Sets world cell `c` of the simulated grid and recomputes the visible sets of every pose
    /// whose view can include it (cells within `view - 1` of it). With `log`, the old cell and
    /// the old sets of the poses that changed go to the undo log.
    fn set_cell(&mut self, c: Pos, cell: Cell, log: bool) {
        if log {
            self.undo_cells.push((c, self.grid.get(c)));
        }
        self.grid.set(c, cell);
        let reach = self.view as i32 - 1;
        let (w, h) = (self.w as i32, self.h as i32);
        let words = self.words;
        for x in (c.x - reach).max(0)..=(c.x + reach).min(w - 1) {
            for y in (c.y - reach).max(0)..=(c.y + reach).min(h - 1) {
                if let Some(r) = self.cell_index(Pos::new(x, y)) {
                    for d in Dir::ALL {
                        let b = (r * 4 + d as usize) * words;
                        self.old_buf.clear();
                        self.old_buf.extend_from_slice(&self.vis[b..b + words]);
                        self.fill_vis(r, d);
                        if self.old_buf[..] != self.vis[b..b + words] {
                            let old = std::mem::take(&mut self.old_buf);
                            self.vis_changed(r * 4 + d as usize, &old);
                            self.old_buf = old;
                            if log {
                                self.undo_poses.push((r * 4 + d as usize) as u32);
                                self.undo_vis.extend_from_slice(&self.old_buf);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Opens the closed door at `f` in the simulation (logged for [`TourPlanner::restore`]),
    /// from [`TourPlanner::openings`] when this opening was simulated before in the same
    /// surroundings.
    fn open_door(&mut self, f: Pos, open: Cell) {
        if self.plain {
            self.set_cell(f, open, false);
            return;
        }
        let reach = 2 * (self.view as i32 - 1);
        let (w, h) = (self.w as i32, self.h as i32);
        let mut window = std::mem::take(&mut self.window_buf);
        window.clear();
        for x in f.x - reach..=f.x + reach {
            for y in f.y - reach..=f.y + reach {
                let p = Pos::new(x, y);
                window.push(if x < 0 || y < 0 || x >= w || y >= h {
                    Cell::WALL
                } else {
                    self.grid.get(p)
                });
            }
        }
        let key = f.x as usize * self.h + f.y as usize;
        let words = self.words;
        if let Some(o) = self.openings[key].iter().find(|o| o.window == window) {
            self.undo_cells.push((f, self.grid.get(f)));
            self.grid.set(f, open);
            for (i, &k) in o.poses.iter().enumerate() {
                let b = k as usize * words;
                self.undo_poses.push(k);
                self.undo_vis.extend_from_slice(&self.vis[b..b + words]);
                self.vis[b..b + words].copy_from_slice(&o.vis[i * words..(i + 1) * words]);
            }
        } else {
            let first = self.undo_poses.len();
            self.set_cell(f, open, true);
            let poses = self.undo_poses[first..].to_vec();
            let mut vis = Vec::with_capacity(poses.len() * words);
            for &k in &poses {
                let b = k as usize * words;
                vis.extend_from_slice(&self.vis[b..b + words]);
            }
            self.openings[key].push(Opening {
                window: window.clone(),
                poses,
                vis,
            });
        }
        self.window_buf = window;
    }

    /// The visible set of `pose` (world coordinates, a reachable cell).
    pub fn visible(&self, pose: Pose) -> &[u64] {
        let r = self.cell_index(pose.pos).expect("a reachable pose");
        let b = (r * 4 + pose.dir as usize) * self.words;
        &self.vis[b..b + self.words]
    }

    /// Where `pose`'s visible set starts in `vis`.
    fn vis_base(&self, pose: Pose) -> usize {
        let r = self.cell_index(pose.pos).expect("a reachable pose");
        (r * 4 + pose.dir as usize) * self.words
    }

    fn pose_of(&self, k: usize) -> Pose {
        Pose::new(self.cell_pos(k / 4), Dir::ALL[k % 4])
    }

    fn search(&mut self, from: Pose) {
        let g = PlanGrid::new(self.w, self.h, &self.class).expect("sized grid");
        self.planner.search(g, from);
    }

    /// Simulates one action from `pose` on the simulated grid; returns the new pose.
    fn sim_step(&mut self, pose: Pose, a: Action) -> Pose {
        match a {
            Action::Left => Pose::new(pose.pos, pose.dir.left()),
            Action::Right => Pose::new(pose.pos, pose.dir.right()),
            Action::Forward => {
                let f = pose.front();
                if f.in_bounds(self.w, self.h)
                    && self.class[f.x as usize * self.h + f.y as usize] == Passage::Free
                {
                    Pose::new(f, pose.dir)
                } else {
                    pose
                }
            }
            Action::Toggle => {
                let f = pose.front();
                // The door opens: for moves, and for the views near it.
                if f.in_bounds(self.w, self.h) {
                    let c = self.grid.get(f);
                    if c.object == Object::Door && c.state == DoorState::Closed {
                        self.class[f.x as usize * self.h + f.y as usize] = Passage::Free;
                        self.open_door(f, Cell::door(c.color, DoorState::Open));
                    }
                }
                pose
            }
            _ => pose,
        }
    }

    /// Walks `plan` from `pose`, growing `seen` and appending to `tour` until everything is
    /// seen; returns the final pose.
    fn walk(&mut self, mut pose: Pose, plan: &[Action], seen: &mut [u64], tour: &mut Tour) -> Pose {
        let total = self.cells.len() as u32;
        let words = self.words;
        for &a in plan {
            let logged = self.undo_poses.len();
            pose = self.sim_step(pose, a);
            if self.tracking {
                // A door opened: the changed poses' gains against the seen set.
                for i in logged..self.undo_poses.len() {
                    let k = self.undo_poses[i] as usize;
                    self.gain[k] = new_bits(&self.vis[k * words..(k + 1) * words], seen);
                }
            }
            let b = self.vis_base(pose);
            for wi in 0..words {
                let mut fresh = self.vis[b + wi] & !seen[wi];
                seen[wi] |= fresh;
                if self.tracking {
                    while fresh != 0 {
                        let i = wi * 64 + fresh.trailing_zeros() as usize;
                        for &k in &self.seers[i] {
                            let k = k as usize;
                            if self.vis[k * words + wi] >> (i % 64) & 1 == 1 {
                                self.gain[k] -= 1;
                            }
                        }
                        fresh &= fresh - 1;
                    }
                }
            }
            let n = count(seen);
            tour.actions.push(a);
            tour.seen_after.push(n);
            if n == total {
                tour.complete = true;
                break;
            }
        }
        pose
    }

    /// Undoes the simulated toggles of the last candidate (from the undo log, newest first);
    /// takes doors the world has opened since (their views included).
    fn restore(&mut self, grid: &Grid) {
        let words = self.words;
        while let Some(k) = self.undo_poses.pop() {
            let b = k as usize * words;
            let u = self.undo_vis.len() - words;
            self.vis[b..b + words].copy_from_slice(&self.undo_vis[u..]);
            self.undo_vis.truncate(u);
        }
        while let Some((p, c)) = self.undo_cells.pop() {
            self.grid.set(p, c);
        }
        if self.grid != *grid {
            for x in 0..self.w as i32 {
                for y in 0..self.h as i32 {
                    let p = Pos::new(x, y);
                    if self.grid.get(p) != grid.get(p) {
                        self.set_cell(p, grid.get(p), false);
                    }
                }
            }
        }
        grid_classes(&self.grid, &mut self.class);
    }

    /// Greedy next-best-view: from the current pose, go to the pose with the best
    /// `new cells / (cost + alpha)`, and repeat.
    fn greedy(&mut self, start: Pose, seen0: &[u64], alpha: f64, tour: &mut Tour) {
        tour.clear();
        let mut seen = seen0.to_vec();
        let total = self.cells.len() as u32;
        if count(&seen) == total {
            tour.complete = true;
            return;
        }
        self.gain.clear();
        if self.plain {
            self.greedy_legs(start, &mut seen, alpha, tour);
            return;
        }
        let words = self.words;
        self.gain
            .extend(self.vis.chunks_exact(words).map(|v| new_bits(v, &seen)));
        self.tracking = true;
        self.greedy_legs(start, &mut seen, alpha, tour);
        self.tracking = false;
    }

    /// The legs of [`TourPlanner::greedy`], with gains tracked from `seen`.
    fn greedy_legs(&mut self, mut pose: Pose, seen: &mut [u64], alpha: f64, tour: &mut Tour) {
        let total = self.cells.len() as u32;
        loop {
            // Score poses as the search settles them (non-decreasing cost) and stop once no
            // farther pose can beat the best: its gain is at most `bound`.
            let unseen = total - count(seen);
            let bound = unseen.min(self.max_vis) as f64;
            let mut best: Option<(f64, u32, usize)> = None;
            let TourPlanner {
                planner,
                class,
                index,
                gain,
                vis,
                words,
                plain,
                w,
                h,
                ..
            } = self;
            let (words, seen_now) = (*words, &*seen);
            let g = PlanGrid::new(*w, *h, class).expect("sized grid");
            planner.search_with(g, pose, |cell, d, c| {
                if let Some((s, _, _)) = best
                    && bound / (c as f64 + alpha) < s
                {
                    return true;
                }
                let r = index[cell];
                if c == 0 || r == NO_CELL {
                    return false;
                }
                let k = r as usize * 4 + d as usize;
                let gain = if *plain {
                    new_bits(&vis[k * words..(k + 1) * words], seen_now)
                } else {
                    gain[k]
                };
                if gain == 0 {
                    return false;
                }
                let score = gain as f64 / (c as f64 + alpha);
                if best.is_none_or(|(s, _, _)| score > s) {
                    best = Some((score, c, k));
                }
                false
            });
            let Some((_, _, k)) = best else { return };
            let mut plan = std::mem::take(&mut self.scratch);
            self.planner.path(self.pose_of(k), &mut plan);
            tour.legs.push(tour.actions.len());
            pose = self.walk(pose, &plan, seen, tour);
            self.scratch = plan;
            if tour.complete {
                return;
            }
        }
    }

    /// Greedy set cover of the unseen cells by pose views, pruned of redundant poses.
    fn set_cover(&mut self, start: Pose, seen0: &[u64]) -> Vec<usize> {
        let mut seen = seen0.to_vec();
        let total = self.cells.len() as u32;
        self.search(start);
        let mut chosen = Vec::new();
        // The largest gain first, then the cheaper pose, then the lower index.
        let words = self.words;
        if self.plain {
            while count(&seen) < total {
                let mut best: Option<(u32, u32, usize)> = None;
                for k in 0..self.cells.len() * 4 {
                    let g = new_bits(&self.vis[k * words..(k + 1) * words], &seen);
                    if g == 0 {
                        continue;
                    }
                    let c = self.planner.cost(self.pose_of(k)).unwrap_or(u32::MAX);
                    if best.is_none_or(|(bg, bc, _)| g > bg || (g == bg && c < bc)) {
                        best = Some((g, c, k));
                    }
                }
                let Some((_, _, k)) = best else { break };
                for (s, v) in seen.iter_mut().zip(&self.vis[k * words..(k + 1) * words]) {
                    *s |= v;
                }
                chosen.push(k);
            }
            return self.prune(seen0, &seen, chosen);
        }
        // Lazy greedy, the same order: gains only shrink as `seen` grows, so a heap of stale
        // gains is a heap of upper bounds, and a popped pose whose gain is still current is
        // the exact argmax.
        let mut heap: BinaryHeap<(u32, Reverse<u32>, Reverse<u32>)> = (0..self.cells.len() * 4)
            .filter_map(|k| {
                let g = new_bits(&self.vis[k * words..(k + 1) * words], &seen);
                let c = self.planner.cost(self.pose_of(k)).unwrap_or(u32::MAX);
                (g > 0).then_some((g, Reverse(c), Reverse(k as u32)))
            })
            .collect();
        while count(&seen) < total {
            let Some((g, c, Reverse(k))) = heap.pop() else {
                break;
            };
            let k = k as usize;
            let now = new_bits(&self.vis[k * words..(k + 1) * words], &seen);
            if now < g {
                if now > 0 {
                    heap.push((now, c, Reverse(k as u32)));
                }
                continue;
            }
            let b = k * self.words;
            for (s, v) in seen.iter_mut().zip(&self.vis[b..b + self.words]) {
                *s |= v;
            }
            chosen.push(k);
        }
        self.prune(seen0, &seen, chosen)
    }

    /// Drops the poses of set cover `chosen` that the others (and the start's seen set
    /// `seen0`) already cover, last chosen first; `seen` is what all of them see.
    fn prune(&self, seen0: &[u64], seen: &[u64], mut chosen: Vec<usize>) -> Vec<usize> {
        let mut i = chosen.len();
        while i > 0 {
            i -= 1;
            let mut others = seen0.to_vec();
            for (j, &k) in chosen.iter().enumerate() {
                if j != i {
                    let b = k * self.words;
                    for (s, v) in others.iter_mut().zip(&self.vis[b..b + self.words]) {
                        *s |= v;
                    }
                }
            }
            if count(&others) == count(seen) {
                chosen.remove(i);
            }
        }
        chosen
    }

    /// Orders `wps` (pose indices) from `start`: nearest neighbour over pose-space costs, then
    /// 2-opt and or-opt on the open path's cost.
    fn order(&mut self, start: Pose, wps: &[usize]) -> Vec<usize> {
        let n = wps.len();
        if n <= 1 {
            return wps.to_vec();
        }
        // cost[i][j], node 0 = start, node i + 1 = wps[i].
        let m = n + 1;
        let mut cost = vec![u32::MAX / 4; m * m];
        for i in 0..m {
            let from = if i == 0 {
                start
            } else {
                self.pose_of(wps[i - 1])
            };
            self.search(from);
            for j in 1..m {
                if let Some(c) = self.planner.cost(self.pose_of(wps[j - 1])) {
                    cost[i * m + j] = c;
                }
            }
        }
        let mut left: Vec<usize> = (1..m).collect();
        // seq[0] is the start; seq[1..] the tour.
        let mut seq = Vec::with_capacity(m);
        seq.push(0);
        let mut cur = 0;
        while !left.is_empty() {
            let (pos, _) = left
                .iter()
                .enumerate()
                .min_by_key(|&(_, &x)| (cost[cur * m + x], x))
                .expect("non-empty");
            cur = left.remove(pos);
            seq.push(cur);
        }
        let c = |a: usize, b: usize| cost[a * m + b] as i64;
        // Forward and backward prefix sums of the edge costs, so a reversal's delta is O(1)
        // although costs are asymmetric (headings).
        let (mut fwd, mut bwd) = (vec![0i64; m], vec![0i64; m]);
        let prefixes = |seq: &[usize], fwd: &mut [i64], bwd: &mut [i64]| {
            for k in 1..seq.len() {
                fwd[k] = fwd[k - 1] + c(seq[k - 1], seq[k]);
                bwd[k] = bwd[k - 1] + c(seq[k], seq[k - 1]);
            }
        };
        prefixes(&seq, &mut fwd, &mut bwd);
        let mut improved = true;
        let mut rounds = 0;
        let mut reduced = Vec::with_capacity(m);
        while improved && rounds < 30 {
            improved = false;
            rounds += 1;
            // 2-opt: reverse seq[i..=j].
            for i in 1..n {
                for j in i + 1..=n {
                    let mut d = c(seq[i - 1], seq[j]) - c(seq[i - 1], seq[i]);
                    d += (bwd[j] - bwd[i]) - (fwd[j] - fwd[i]);
                    if j < n {
                        d += c(seq[i], seq[j + 1]) - c(seq[j], seq[j + 1]);
                    }
                    if d < 0 {
                        seq[i..=j].reverse();
                        prefixes(&seq, &mut fwd, &mut bwd);
                        improved = true;
                    }
                }
            }
            // Or-opt: move one waypoint to its best other place.
            for i in 1..=n {
                let x = seq[i];
                let a = seq[i - 1];
                let mut gain = c(a, x);
                if i < n {
                    gain += c(x, seq[i + 1]) - c(a, seq[i + 1]);
                }
                reduced.clear();
                reduced.extend(
                    seq.iter()
                        .enumerate()
                        .filter(|&(k, _)| k != i)
                        .map(|(_, &v)| v),
                );
                let mut best: Option<(i64, usize)> = None;
                for p in 0..reduced.len() {
                    let y = reduced[p];
                    let mut ins = c(y, x);
                    if p + 1 < reduced.len() {
                        ins += c(x, reduced[p + 1]) - c(y, reduced[p + 1]);
                    }
                    if ins - gain < 0 && best.is_none_or(|(bd, _)| ins - gain < bd) {
                        best = Some((ins - gain, p));
                    }
                }
                if let Some((_, p)) = best {
                    reduced.insert(p + 1, x);
                    seq.clone_from(&reduced);
                    prefixes(&seq, &mut fwd, &mut bwd);
                    improved = true;
                }
            }
        }
        let path = seq[1..].to_vec();
        path.into_iter().map(|x| wps[x - 1]).collect()
    }

    /// Executes waypoint sequence `wps` in simulation, skipping waypoints already seen.
    fn follow_sequence(&mut self, start: Pose, seen0: &[u64], wps: &[usize], tour: &mut Tour) {
        tour.clear();
        let mut seen = seen0.to_vec();
        let mut pose = start;
        if count(&seen) == self.cells.len() as u32 {
            tour.complete = true;
            return;
        }
        for &k in wps {
            let q = self.pose_of(k);
            if new_bits(self.visible(q), &seen) == 0 {
                continue;
            }
            self.search(pose);
            let mut plan = std::mem::take(&mut self.scratch);
            let ok = self.planner.path(q, &mut plan);
            if ok && !plan.is_empty() {
                tour.legs.push(tour.actions.len());
                pose = self.walk(pose, &plan, &mut seen, tour);
            }
            self.scratch = plan;
            if tour.complete {
                return;
            }
        }
    }

    fn consider(&mut self, cand: Tour) -> Tour {
        let better =
            cand.complete && (!self.best.complete || cand.actions.len() < self.best.actions.len());
        if better {
            std::mem::replace(&mut self.best, cand)
        } else {
            cand
        }
    }

    /// Plans the shortest tour it can find from `start` (world pose on `grid`, the loaded one or
    /// the same map with doors changed) given the cells already `seen` (reachable-index
    /// bitset, [`TourPlanner::words`] words). The result borrows the planner.
    pub fn plan(&mut self, grid: &Grid, start: Pose, seen: &[u64]) -> &Tour {
        self.restore(grid);
        self.best.clear();
        let mut cand = std::mem::take(&mut self.cand);
        for alpha in ALPHAS {
            self.greedy(start, seen, alpha, &mut cand);
            cand = self.consider(cand);
            self.restore(grid);
        }
        let cover = self.set_cover(start, seen);
        let ordered = self.order(start, &cover);
        self.follow_sequence(start, seen, &ordered, &mut cand);
        cand = self.consider(cand);
        self.restore(grid);
        self.cand = cand;
        &self.best
    }
}

/// The oracle explorer (see the module docs). Its decisions are primitive actions of its own
/// plan; the first action of each waypoint's leg counts as a decision.
#[derive(Clone, Debug)]
pub struct Oracle {
    replan: Replan,
    planner: TourPlanner,
    plan: Tour,
    cursor: usize,
    next_leg: usize,
    /// World pose predicted before `plan.actions[cursor]`.
    expect: Pose,
    seen: Vec<u64>,
    /// `on-change` re-plans at every `replan_every`-th waypoint (about ten re-plans per
    /// episode whatever the map size).
    replan_every: usize,
    legs_since: usize,
    stale: bool,
}

impl Oracle {
    /// An oracle with a `view`-sized view under `replan`.
    pub fn new(view: usize, replan: Replan) -> Oracle {
        Oracle {
            replan,
            planner: TourPlanner::new(view),
            plan: Tour::default(),
            cursor: 0,
            next_leg: 0,
            expect: Pose::default(),
            seen: Vec::new(),
            replan_every: 1,
            legs_since: 0,
            stale: false,
        }
    }

    /// The actual seen set of reachable cells on the observed map, into `self.seen`; returns
    /// its size.
    fn read_seen(&mut self, ctx: &DecisionContext<'_>) -> u32 {
        self.seen.clear();
        self.seen.resize(self.planner.words(), 0);
        let mut n = 0;
        for r in 0..self.planner.reachable() {
            let w = self.planner.cell_pos(r);
            if ctx.map.is_seen(ctx.map.to_canvas(w)) {
                self.seen[r / 64] |= 1 << (r % 64);
                n += 1;
            }
        }
        n
    }

    fn replan_from(&mut self, env: &Env, pose: Pose) {
        let t = self.planner.plan(env.grid(), pose, &self.seen);
        self.plan.clone_from(t);
        self.cursor = 0;
        self.next_leg = 0;
        self.expect = pose;
    }
}

impl Explorer for Oracle {
    fn name(&self) -> &'static str {
        "oracle"
    }

    fn uses_frontiers(&self) -> bool {
        false
    }

    fn needs_all_targets(&self) -> bool {
        false
    }

    fn reset(&mut self, _env_seed: u64) {
        self.plan.clear();
        self.cursor = 0;
        self.next_leg = 0;
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        let env = ctx.env;
        let pose = Pose::new(env.agent_pos(), env.agent_dir());
        if ctx.step == 0 {
            self.planner
                .load(env.grid(), env.see_through_walls(), env.agent_pos());
            self.read_seen(ctx);
            self.replan_from(env, pose);
            self.replan_every = self.plan.legs.len().div_ceil(10).max(1);
            self.legs_since = 0;
            self.stale = false;
        } else {
            let n = self.read_seen(ctx);
            let predicted = self.cursor.checked_sub(1).map(|k| self.plan.seen_after[k]);
            let diverged = pose != self.expect || self.cursor >= self.plan.actions.len();
            let saw_more = predicted.is_some_and(|p| n > p);
            let mut at_leg = false;
            if self.plan.legs.get(self.next_leg) == Some(&self.cursor) {
                self.legs_since += 1;
                at_leg = self.legs_since >= self.replan_every;
            }
            // Seeing more than simulated (through a door the walk opened) makes the rest of
            // the plan stale: the next waypoint re-plan adopts the new tour whatever its length.
            self.stale |= saw_more;
            if diverged || (self.replan == Replan::OnChange && at_leg) {
                self.legs_since = 0;
                let remaining = self.plan.actions.len().saturating_sub(self.cursor);
                let keep = !diverged && self.plan.complete && !self.stale;
                self.stale = false;
                let t = self.planner.plan(env.grid(), pose, &self.seen);
                if !keep || (t.complete && t.actions.len() < remaining) {
                    self.plan.clone_from(t);
                    self.cursor = 0;
                    self.next_leg = 0;
                    self.expect = pose;
                }
            }
        }
        let Some(&a) = self.plan.actions.get(self.cursor) else {
            return Choice::Stop;
        };
        let leg = self.plan.legs.get(self.next_leg) == Some(&self.cursor);
        if leg {
            self.next_leg += 1;
        }
        self.cursor += 1;
        self.expect = self.planner.sim_pose(env, self.expect, a);
        if leg {
            Choice::Waypoint(a)
        } else {
            Choice::Action(a)
        }
    }
}

impl TourPlanner {
    /// The pose `a` leads to from `pose` on the world as it is now (toggle and blocked moves
    /// stay).
    fn sim_pose(&self, env: &Env, pose: Pose, a: Action) -> Pose {
        match a {
            Action::Left => Pose::new(pose.pos, pose.dir.left()),
            Action::Right => Pose::new(pose.pos, pose.dir.right()),
            Action::Forward => {
                let f = pose.front();
                let g = env.grid();
                let free = g.contains(f) && {
                    let c = g.get(f);
                    c.can_overlap() || (c.object == Object::Door && c.state == DoorState::Open)
                };
                if free { Pose::new(f, pose.dir) } else { pose }
            }
            _ => pose,
        }
    }
}
