//! The agent's belief: DESIGN.md's observed map on an agent-centred, world-aligned canvas.
//!
//! The agent knows its heading but not its absolute position, so the map is anchored at the start
//! cell: world cell `w` lives at canvas cell `w - start + (C/2, C/2)` with `C = 2 * max(W, H) + 2`,
//! big enough for any start. Every canvas cell keeps the MiniGrid encoding last seen there
//! (`[0, 0, 0]` = unseen), its object index alone (the compact "canvas encoding"), the seen mask
//! and its [`Passage`] class for the planners. All arrays are flat, `[x][y]` order
//! (index `x * C + y`, MiniGrid's `grid.encode()` order), allocated once per map size; integrating
//! an observation allocates nothing.

use fnav_world::{Dir, Pos, view::view_to_world};

use crate::error::{Error, Result};
use crate::map_view::MapView;
use crate::pose::Pose;
use crate::traversable::{Passage, PlanGrid};

/// Flat index (`x * side + y`, MiniGrid's `[x][y]` order) of a cell of a square canvas,
/// `None` off the canvas. Shared by every canvas-shaped array (observed maps, submaps).
#[inline]
pub fn canvas_index(side: usize, p: Pos) -> Option<usize> {
    if p.in_bounds(side, side) {
        Some(p.x as usize * side + p.y as usize)
    } else {
        None
    }
}

/// The cell of a flat canvas index (inverse of [`canvas_index`]).
#[inline]
pub fn canvas_pos(side: usize, idx: usize) -> Pos {
    Pos::new((idx / side) as i32, (idx % side) as i32)
}

/// The empty encoding recorded for the start cell (the view's agent cell shows the carried
/// object, never the ground, so the start cell would otherwise stay unseen).
pub const EMPTY_ENCODING: [u8; 3] = [1, 0, 0];

/// What one [`ObservedMap::integrate`] changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Update {
    /// Cells seen for the first time (listed in [`ObservedMap::newly_seen`]).
    pub newly_seen: u32,
    /// Already-seen cells whose encoding changed (a door opened or closed).
    pub changed: u32,
}

/// The id of one history of an observed map (see [`ObservedMap::history`]): unique in the
/// process, fresh at every reset and on every clone, so a mirror kept in step with one map is
/// never mistaken for the mirror of another.
#[derive(Debug)]
struct HistoryId(u64);

impl HistoryId {
    fn fresh() -> HistoryId {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        HistoryId(NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
    }
}

impl Clone for HistoryId {
    /// A clone starts a history of its own: it diverges from the original from here on.
    fn clone(&self) -> HistoryId {
        HistoryId::fresh()
    }
}

/// The observed map (see the module docs).
#[derive(Clone, Debug)]
pub struct ObservedMap {
    side: usize,
    world: (usize, usize),
    start: Pos,
    agent: Pose,
    cells: Vec<[u8; 3]>,
    objects: Vec<u8>,
    seen: Vec<bool>,
    passage: Vec<Passage>,
    frontier: Vec<bool>,
    newly_seen: Vec<u32>,
    seen_count: u32,
    bbox: (Pos, Pos),
    /// Every cell write since the reset (first seen or changed), in order.
    journal: Vec<u32>,
    history: HistoryId,
}

impl ObservedMap {
    /// Canvas side for a `width x height` world: `2 * max(W, H) + 2`.
    pub fn side_for(width: usize, height: usize) -> usize {
        2 * width.max(height) + 2
    }

    /// An empty map for a `width x height` world with the agent at the canvas centre facing
    /// right; call [`ObservedMap::reset`] with the real start pose.
    pub fn new(width: usize, height: usize) -> Result<ObservedMap> {
        if width == 0 || height == 0 || width > 1024 || height > 1024 {
            return Err(Error::Size(format!(
                "world {width}x{height} is not in 1..=1024 x 1..=1024"
            )));
        }
        let mut m = ObservedMap {
            side: 0,
            world: (0, 0),
            start: Pos::new(0, 0),
            agent: Pose::default(),
            cells: Vec::new(),
            objects: Vec::new(),
            seen: Vec::new(),
            passage: Vec::new(),
            frontier: Vec::new(),
            newly_seen: Vec::new(),
            seen_count: 0,
            bbox: (Pos::new(0, 0), Pos::new(0, 0)),
            journal: Vec::new(),
            history: HistoryId::fresh(),
        };
        m.reset(width, height, Pos::new(0, 0), Dir::Right);
        Ok(m)
    }

    /// Forgets everything and starts a new episode in a `width x height` world whose start pose
    /// is `start`/`dir` (world coordinates). Reuses the buffers when the size is unchanged.
    /// The start cell is recorded as empty and seen.
    pub fn reset(&mut self, width: usize, height: usize, start: Pos, dir: Dir) {
        let side = Self::side_for(width, height);
        let n = side * side;
        self.side = side;
        self.world = (width, height);
        self.start = start;
        self.cells.clear();
        self.cells.resize(n, [0; 3]);
        self.objects.clear();
        self.objects.resize(n, 0);
        self.seen.clear();
        self.seen.resize(n, false);
        self.passage.clear();
        self.passage.resize(n, Passage::Unseen);
        self.frontier.clear();
        self.frontier.resize(n, false);
        self.newly_seen.clear();
        self.newly_seen.reserve(64);
        self.seen_count = 0;
        self.journal.clear();
        self.history = HistoryId::fresh();
        let c = self.centre();
        self.agent = Pose::new(c, dir);
        self.bbox = (c, c);
        let i = self.index(c).expect("centre is on the canvas");
        self.write(i, c, EMPTY_ENCODING);
        self.refresh_frontiers_around(c);
    }

    /// Canvas side `C`.
    #[inline]
    pub fn side(&self) -> usize {
        self.side
    }

    /// The canvas cell of the start, `(C/2, C/2)`.
    #[inline]
    pub fn centre(&self) -> Pos {
        let h = (self.side / 2) as i32;
        Pos::new(h, h)
    }

    /// World size this canvas was made for.
    #[inline]
    pub fn world_size(&self) -> (usize, usize) {
        self.world
    }

    /// The start cell in world coordinates (known to the runner, not to the agent).
    #[inline]
    pub fn start_world(&self) -> Pos {
        self.start
    }

    /// The canvas cell a world cell maps to.
    #[inline]
    pub fn to_canvas(&self, world: Pos) -> Pos {
        world - self.start + self.centre()
    }

    /// The world cell a canvas cell maps to.
    #[inline]
    pub fn to_world(&self, canvas: Pos) -> Pos {
        canvas - self.centre() + self.start
    }

    /// Flat index of a canvas cell (`x * C + y`), `None` off the canvas.
    #[inline]
    pub fn index(&self, p: Pos) -> Option<usize> {
        canvas_index(self.side, p)
    }

    /// Canvas cell of a flat index.
    #[inline]
    pub fn pos(&self, idx: usize) -> Pos {
        canvas_pos(self.side, idx)
    }

    /// The agent's canvas pose after the last integration.
    #[inline]
    pub fn agent(&self) -> Pose {
        self.agent
    }

    /// Encoding at a canvas cell (`[0, 0, 0]` unseen or off the canvas).
    #[inline]
    pub fn cell(&self, p: Pos) -> [u8; 3] {
        self.index(p).map_or([0; 3], |i| self.cells[i])
    }

    /// Whether a canvas cell has been seen (false off the canvas).
    #[inline]
    pub fn is_seen(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.seen[i])
    }

    /// Passage class at a canvas cell (blocked off the canvas).
    #[inline]
    pub fn passage_at(&self, p: Pos) -> Passage {
        self.index(p).map_or(Passage::Blocked, |i| self.passage[i])
    }

    /// All encodings, `[x][y]`.
    #[inline]
    pub fn cells(&self) -> &[[u8; 3]] {
        &self.cells
    }

    /// The canvas encoding: one object index per cell (0 = unseen), `[x][y]`. Door state is in
    /// [`ObservedMap::cells`].
    #[inline]
    pub fn objects(&self) -> &[u8] {
        &self.objects
    }

    /// The observed-area mask `M_t`, `[x][y]`.
    #[inline]
    pub fn mask(&self) -> &[bool] {
        &self.seen
    }

    /// Passage classes, `[x][y]`.
    #[inline]
    pub fn passages(&self) -> &[Passage] {
        &self.passage
    }

    /// The map as a planner sees it.
    #[inline]
    pub fn plan_grid(&self) -> PlanGrid<'_> {
        PlanGrid::new(self.side, self.side, &self.passage).expect("canvas is square and sized")
    }

    /// Canvas indices first seen by the last [`ObservedMap::integrate`] (the start cell after a
    /// reset).
    #[inline]
    pub fn newly_seen(&self) -> &[u32] {
        &self.newly_seen
    }

    /// The canvas cells whose encoding was written since the last reset, in order: one entry
    /// each time a cell is first seen or its encoding changes (a door opened), so a cell may
    /// appear more than once. With [`ObservedMap::history`] it lets a consumer that mirrors
    /// the map (a network's input planes, a submap) bring its copy up to date by rewriting
    /// only the cells listed after the position it last read, instead of rescanning the
    /// canvas. It grows by at most the canvas size plus one entry per changed cell per step.
    #[inline]
    pub fn journal(&self) -> &[u32] {
        &self.journal
    }

    /// The id of this map's history since its last reset, unique in the process: a reset and
    /// a clone each start a new one. A mirror records the id and the [`ObservedMap::journal`]
    /// length it has applied; while the id is the same, the entries after that length are
    /// exactly the cells written since, and when it differs the mirror must rebuild.
    #[inline]
    pub fn history(&self) -> u64 {
        self.history.0
    }

    /// Number of seen canvas cells.
    #[inline]
    pub fn seen_count(&self) -> u32 {
        self.seen_count
    }

    /// Inclusive bounding box `(min, max)` of the seen cells: scans (frontiers, inputs) only need
    /// to look there.
    #[inline]
    pub fn seen_bbox(&self) -> (Pos, Pos) {
        self.bbox
    }

    #[inline]
    fn write(&mut self, i: usize, p: Pos, enc: [u8; 3]) -> (bool, bool) {
        let fresh = !self.seen[i];
        let changed = !fresh && self.cells[i] != enc;
        if fresh {
            self.seen[i] = true;
            self.seen_count += 1;
            self.newly_seen.push(i as u32);
            let (lo, hi) = &mut self.bbox;
            lo.x = lo.x.min(p.x);
            lo.y = lo.y.min(p.y);
            hi.x = hi.x.max(p.x);
            hi.y = hi.y.max(p.y);
        }
        if fresh || changed {
            self.journal.push(i as u32);
            self.cells[i] = enc;
            self.objects[i] = enc[0];
            self.passage[i] = Passage::of_encoding(enc);
        }
        (fresh, changed)
    }

    /// Integrates one observation: `obs` is MiniGrid's image (`V * V * 3`, `[i][j][c]`), `mask`
    /// the view's visibility (`[i * V + j]`), taken at world pose `agent`/`dir`. Every visible
    /// view cell except the agent's own (which shows the carried object, not the ground) is
    /// written to its canvas cell; view cells that fall off the canvas are skipped.
    ///
    /// # Panics
    /// If `obs` or `mask` is shorter than the view.
    pub fn integrate(
        &mut self,
        obs: &[u8],
        mask: &[bool],
        agent: Pos,
        dir: Dir,
        view: usize,
    ) -> Update {
        assert!(obs.len() >= view * view * 3 && mask.len() >= view * view);
        self.newly_seen.clear();
        let a = self.to_canvas(agent);
        self.agent = Pose::new(a, dir);
        let own = (view / 2) * view + view - 1;
        let mut up = Update::default();
        for k in 0..view * view {
            if !mask[k] || k == own {
                continue;
            }
            let p = view_to_world(a, dir, view, k / view, k % view);
            let Some(i) = self.index(p) else { continue };
            let enc = [obs[k * 3], obs[k * 3 + 1], obs[k * 3 + 2]];
            let (fresh, changed) = self.write(i, p, enc);
            up.newly_seen += fresh as u32;
            up.changed += changed as u32;
            if changed {
                self.frontier[i] = self.frontier_by_definition(p);
            }
        }
        // A newly seen cell can stop its 4-neighbours being frontiers and may be one itself;
        // nothing else changes, so the frontier flags stay exact at O(newly seen) per step.
        for k in 0..self.newly_seen.len() {
            let p = self.pos(self.newly_seen[k] as usize);
            self.refresh_frontiers_around(p);
        }
        up
    }

    fn refresh_frontiers_around(&mut self, p: Pos) {
        for q in [
            p,
            p + Dir::Right.vec(),
            p + Dir::Down.vec(),
            p + Dir::Left.vec(),
            p + Dir::Up.vec(),
        ] {
            if let Some(j) = self.index(q) {
                self.frontier[j] = self.frontier_by_definition(q);
            }
        }
    }

    /// The frontier definition evaluated from the cells (what the kept flags cache).
    #[inline]
    fn frontier_by_definition(&self, p: Pos) -> bool {
        let Some(i) = self.index(p) else { return false };
        self.seen[i] && self.passage[i].traversable() && self.unseen_neighbours(p) != 0
    }

    /// Frontier flags, `[x][y]`, kept up to date by every integration.
    #[inline]
    pub fn frontier_mask(&self) -> &[bool] {
        &self.frontier
    }

    /// Whether a canvas cell is a frontier: seen, traversable, 4-adjacent to an unseen canvas
    /// cell (cells off the canvas can never be seen and do not count).
    #[inline]
    pub fn is_frontier(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.frontier[i])
    }

    /// Bit `d` set when the 4-neighbour in direction `d` (MiniGrid's heading index) is an
    /// unseen canvas cell.
    #[inline]
    pub fn unseen_neighbours(&self, p: Pos) -> u8 {
        let mut bits = 0;
        for d in Dir::ALL {
            if let Some(j) = self.index(p + d.vec())
                && !self.seen[j]
            {
                bits |= 1 << d as u8;
            }
        }
        bits
    }
}

impl MapView for ObservedMap {
    #[inline]
    fn side(&self) -> usize {
        self.side
    }

    #[inline]
    fn is_seen_at(&self, i: usize) -> bool {
        self.seen[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fnav_world::{Env, make};

    #[test]
    fn canvas_is_twice_the_world_plus_two_and_start_is_centre() {
        let mut m = ObservedMap::new(19, 19).unwrap();
        assert_eq!(m.side(), 40);
        m.reset(19, 19, Pos::new(3, 5), Dir::Up);
        assert_eq!(m.centre(), Pos::new(20, 20));
        assert_eq!(m.to_canvas(Pos::new(3, 5)), Pos::new(20, 20));
        assert_eq!(m.to_world(Pos::new(21, 18)), Pos::new(4, 3));
        assert_eq!(m.cell(Pos::new(20, 20)), EMPTY_ENCODING);
        assert!(m.is_seen(Pos::new(20, 20)));
        assert_eq!(m.seen_count(), 1);
        assert_eq!(m.index(Pos::new(1, 2)), Some(42));
        assert_eq!(m.pos(42), Pos::new(1, 2));
        assert!(ObservedMap::new(0, 3).is_err());
    }

    #[test]
    fn first_observation_leaves_the_start_cell_a_frontier() {
        let mut env = Env::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        env.reset(100000);
        let mut obs = [0u8; 147];
        env.observe(&mut obs);
        let mut m = ObservedMap::new(19, 19).unwrap();
        m.reset(19, 19, env.agent_pos(), env.agent_dir());
        let up = m.integrate(&obs, env.visibility(), env.agent_pos(), env.agent_dir(), 7);
        assert!(up.newly_seen > 0 && up.changed == 0);
        assert_eq!(m.newly_seen().len(), up.newly_seen as usize);
        let a = m.agent();
        assert_eq!(a.pos, m.centre());
        let behind = a.pos - a.dir.vec();
        assert!(!m.is_seen(behind));
        assert!(m.is_frontier(a.pos));
        assert_eq!(m.cell(a.pos), EMPTY_ENCODING);
        // Integrating the same view again changes nothing.
        let again = m.integrate(&obs, env.visibility(), env.agent_pos(), env.agent_dir(), 7);
        assert_eq!(again, Update::default());
    }

    /// A mirror that copies only the journal's new entries stays equal to the map, cell for
    /// cell, through random walks with doors opened and closed; a reset and a clone each start
    /// a new history (a stale mirror would otherwise go unnoticed).
    #[test]
    fn a_mirror_fed_by_the_journal_stays_equal_to_the_map() {
        use fnav_world::Action;
        for (id, seeds) in [
            ("MiniGrid-MultiRoom-N6-v0", 0..6u64),
            ("MiniGrid-FourRooms-v0", 0..3),
        ] {
            let mut env = Env::new(make(id).unwrap(), 7).unwrap();
            let (w, h) = (env.grid().width(), env.grid().height());
            let mut m = ObservedMap::new(w, h).unwrap();
            let mut mirror: Vec<[u8; 3]> = Vec::new();
            let (mut history, mut read) = (0u64, 0usize);
            let mut rng = fnav_base::fuzz::Mix(0x9E37_79B9_7F4A_7C15);
            let mut histories = std::collections::HashSet::new();
            let mut changes = 0u32;
            for seed in seeds {
                env.reset(seed);
                m.reset(w, h, env.agent_pos(), env.agent_dir());
                assert!(
                    histories.insert(m.history()),
                    "a reset starts a new history"
                );
                let mut obs = [0u8; 147];
                for _ in 0..400 {
                    env.observe(&mut obs);
                    let up =
                        m.integrate(&obs, env.visibility(), env.agent_pos(), env.agent_dir(), 7);
                    changes += up.changed;
                    if m.history() != history {
                        (history, read) = (m.history(), 0);
                        mirror.clear();
                        mirror.resize(m.cells().len(), [0; 3]);
                    }
                    for &i in &m.journal()[read..] {
                        mirror[i as usize] = m.cells()[i as usize];
                    }
                    read = m.journal().len();
                    assert_eq!(mirror, m.cells(), "{id} seed {seed}");
                    let a = Action::wander(rng.next_u64());
                    if env.step(a).terminated {
                        break;
                    }
                }
                assert!(m.journal().len() >= m.seen_count() as usize);
            }
            if id.contains("MultiRoom") {
                assert!(
                    changes > 0,
                    "the walks toggled no door: the test shows nothing"
                );
            }
            let c = m.clone();
            assert_ne!(c.history(), m.history(), "a clone starts a new history");
            assert_eq!(c.journal(), m.journal());
        }
    }
}
