//! MiniGrid's `MultiRoomEnv` (`MiniGrid-MultiRoom-N2-S4-v0`, `-N4-S5-v0`, `-N6-v0`), and the
//! same algorithm at any number of rooms and grid size (`FrontierNav-MultiRoom-N<n>-S<s>-v0`).
//!
//! A chain of rooms joined by closed, unlocked, coloured doors (consecutive doors differ in
//! colour); the agent starts in the first room, the goal is in the last. The recursive placement
//! below follows MiniGrid 3.2.0's `_placeRoom` draw for draw, so a seed gives MiniGrid's rooms on
//! MiniGrid's 25x25 grid, where the cells outside the rooms stay empty.
//!
//! MiniGrid's limits become parameters ([`MultiRoomParams`]): grid width and height, number of
//! rooms, smallest and largest room side. MiniGrid retries whole chains until one has enough
//! rooms, forever; here at most `max_attempts` times, after which the longest chain found is
//! used (so a combination that can hardly fit gives fewer rooms instead of hanging). The MiniGrid
//! ids keep the unbounded loop. FrontierNav ids fill the cells outside the rooms with wall
//! (`fill_outside`), so every free cell is reachable; the room placement draws are unchanged.

use serde::{Deserialize, Serialize};

use super::params::{FamilyParams, canonical_id, check_range};
use super::{Layout, place_agent, place_obj};
use crate::cell::{Cell, Color, DoorState};
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// Parameters of a MultiRoom layout (MiniGrid's constructor arguments and limits); sizes are
/// room sides and grid sides with walls included. Checked by [`MultiRoomParams::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MultiRoomParams {
    /// Grid width in 8..=1024 (MiniGrid: 25) (default: 25).
    pub width: usize,
    /// Grid height in 8..=1024 (MiniGrid: 25) (default: 25).
    pub height: usize,
    /// Fewest rooms, at least 1 (default: 6).
    pub min_rooms: u32,
    /// Most rooms, at least `min_rooms` and at most 10000; the count is drawn uniformly in
    /// between (default: 6).
    pub max_rooms: u32,
    /// Smallest room side, walls included, at least 4 (MiniGrid: 4) (default: 4).
    pub min_room_size: u32,
    /// Largest room side, walls included, in `min_room_size..min(width, height)` (default: 10).
    pub max_room_size: u32,
    /// Whole chains tried before the longest one found is used, at least 1 (default: 10000).
    pub max_attempts: u32,
    /// Fill the cells outside every room with wall (MiniGrid leaves them empty, unreachable)
    /// (default: true).
    pub fill_outside: bool,
    /// MiniGrid truncation limit; `none` means `20 * max_rooms`, as in MiniGrid (default: none).
    pub max_steps: Option<u32>,
}

impl Default for MultiRoomParams {
    fn default() -> Self {
        MultiRoomParams {
            width: 25,
            height: 25,
            min_rooms: 6,
            max_rooms: 6,
            min_room_size: 4,
            max_room_size: 10,
            max_attempts: 10_000,
            fill_outside: true,
            max_steps: None,
        }
    }
}

impl FamilyParams for MultiRoomParams {
    fn validate(&self) -> Result<()> {
        check_range("width", self.width, 8, 1024)?;
        check_range("height", self.height, 8, 1024)?;
        check_range("min_rooms", self.min_rooms, 1, 10_000)?;
        check_range("max_rooms", self.max_rooms, self.min_rooms, 10_000)?;
        let side = self.width.min(self.height) as u32;
        check_range("min_room_size", self.min_room_size, 4, side - 1)?;
        check_range(
            "max_room_size",
            self.max_room_size,
            self.min_room_size,
            side - 1,
        )?;
        check_range("max_attempts", self.max_attempts, 1, u32::MAX)?;
        // Rooms share at most one wall line with the previous room, so each covers at least
        // (min_room_size - 1)^2 cells of its own.
        let need = self.min_rooms as u64 * ((self.min_room_size - 1) as u64).pow(2);
        let have = (self.width * self.height) as u64;
        if need > have {
            return Err(Error::Env(format!(
                "`min_rooms` = {} rooms of side >= `min_room_size` = {} need at least {need}                  cells, more than the {}x{} grid has",
                self.min_rooms, self.min_room_size, self.width, self.height
            )));
        }
        if self.max_steps == Some(0) {
            return Err(Error::Env("`max_steps` must be at least 1".into()));
        }
        Ok(())
    }
}

impl MultiRoomParams {
    /// The grid side of `FrontierNav-MultiRoom-N<n>-S<s>-v0`: `max(25, ceil(0.65 * s *
    /// n^0.75))` (at most 1024), 25 for MiniGrid's N6-S10. A chain of rooms is a self-avoiding
    /// walk that spreads like `n^0.75`; at this side a full chain of `n` rooms takes 2 to 10
    /// attempts on average for up to 32 rooms, about 30 for 64 (100 seeds, sides 6 to 14).
    pub fn auto_side(num_rooms: u32, max_room_size: u32) -> usize {
        let side = (0.65 * max_room_size as f64 * (num_rooms as f64).powf(0.75)).ceil() as usize;
        side.clamp(25, 1024)
    }

    /// `FrontierNav-MultiRoom-N<n>-S<s>-v0`: exactly `n` rooms of side up to `s` on a square
    /// grid of [`MultiRoomParams::auto_side`], other fields at their defaults.
    pub fn chain(num_rooms: u32, max_room_size: u32) -> MultiRoomParams {
        let side = MultiRoomParams::auto_side(num_rooms, max_room_size);
        MultiRoomParams {
            width: side,
            height: side,
            min_rooms: num_rooms,
            max_rooms: num_rooms,
            max_room_size,
            ..MultiRoomParams::default()
        }
    }
}

/// A MultiRoom layout: a MiniGrid id ([`MultiRoom::minigrid`]) or any checked parameters
/// ([`MultiRoom::new`]).
#[derive(Clone, Debug)]
pub struct MultiRoom {
    /// The MiniGrid id it was made from (registered ids do not map one-to-one to parameters);
    /// `None` for FrontierNav layouts, whose id is derived from the parameters.
    minigrid_id: Option<String>,
    params: MultiRoomParams,
}

#[derive(Clone, Copy, Debug)]
struct Room {
    top: (i32, i32),
    size: (i32, i32),
    entry_door: (i32, i32),
}

impl MultiRoom {
    /// MiniGrid's `MultiRoomEnv(minNumRooms, maxNumRooms, maxRoomSize)` on its 25x25 grid, with
    /// MiniGrid's unbounded retry loop and empty cells outside the rooms; `id` is reported as is.
    pub fn minigrid(id: &str, min_rooms: u32, max_rooms: u32, max_room_size: u32) -> MultiRoom {
        MultiRoom {
            minigrid_id: Some(id.to_string()),
            params: MultiRoomParams {
                width: 25,
                height: 25,
                min_rooms,
                max_rooms,
                min_room_size: 4,
                max_room_size,
                max_attempts: u32::MAX,
                fill_outside: false,
                max_steps: None,
            },
        }
    }

    /// A MultiRoom layout with checked parameters (a FrontierNav id).
    pub fn new(params: MultiRoomParams) -> Result<MultiRoom> {
        params.validate()?;
        Ok(MultiRoom {
            minigrid_id: None,
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MultiRoomParams {
        &self.params
    }

    fn place_room(
        &self,
        rng: &mut NpRandom,
        num_left: u32,
        rooms: &mut Vec<Room>,
        entry_wall: i32,
        entry_door: (i32, i32),
    ) -> bool {
        let (min_sz, max_sz) = (
            self.params.min_room_size as i64,
            self.params.max_room_size as i64,
        );
        let (width, height) = (self.params.width as i32, self.params.height as i32);
        let size_x = rng.integers(min_sz, max_sz + 1) as i32;
        let size_y = rng.integers(min_sz, max_sz + 1) as i32;
        let (top_x, top_y) = if rooms.is_empty() {
            entry_door
        } else {
            match entry_wall {
                0 => {
                    let y = entry_door.1;
                    (
                        entry_door.0 - size_x + 1,
                        rng.integers((y - size_y + 2) as i64, y as i64) as i32,
                    )
                }
                1 => {
                    let x = entry_door.0;
                    (
                        rng.integers((x - size_x + 2) as i64, x as i64) as i32,
                        entry_door.1 - size_y + 1,
                    )
                }
                2 => {
                    let y = entry_door.1;
                    (
                        entry_door.0,
                        rng.integers((y - size_y + 2) as i64, y as i64) as i32,
                    )
                }
                _ => {
                    let x = entry_door.0;
                    (
                        rng.integers((x - size_x + 2) as i64, x as i64) as i32,
                        entry_door.1,
                    )
                }
            }
        };
        if top_x < 0 || top_y < 0 {
            return false;
        }
        if top_x + size_x > width || top_y + size_y >= height {
            return false;
        }
        // MiniGrid checks every room but the last one placed (the one this door leaves from).
        let n = rooms.len();
        for room in rooms.iter().take(n.saturating_sub(1)) {
            let non_overlap = top_x + size_x < room.top.0
                || room.top.0 + room.size.0 <= top_x
                || top_y + size_y < room.top.1
                || room.top.1 + room.size.1 <= top_y;
            if !non_overlap {
                return false;
            }
        }
        rooms.push(Room {
            top: (top_x, top_y),
            size: (size_x, size_y),
            entry_door,
        });
        if num_left == 1 {
            return true;
        }
        for _ in 0..8 {
            let walls: Vec<i32> = (0..4).filter(|&w| w != entry_wall).collect();
            let exit_wall = walls[rng.integers(0, walls.len() as i64) as usize];
            let next_entry = (exit_wall + 2) % 4;
            let exit_door = match exit_wall {
                0 => (
                    top_x + size_x - 1,
                    top_y + rng.integers(1, (size_y - 1) as i64) as i32,
                ),
                1 => (
                    top_x + rng.integers(1, (size_x - 1) as i64) as i32,
                    top_y + size_y - 1,
                ),
                2 => (top_x, top_y + rng.integers(1, (size_y - 1) as i64) as i32),
                _ => (top_x + rng.integers(1, (size_x - 1) as i64) as i32, top_y),
            };
            if self.place_room(rng, num_left - 1, rooms, next_entry, exit_door) {
                break;
            }
        }
        true
    }
}

impl Layout for MultiRoom {
    fn id(&self) -> String {
        match &self.minigrid_id {
            Some(id) => id.clone(),
            None => {
                let p = &self.params;
                canonical_id(
                    &format!(
                        "FrontierNav-MultiRoom-N{}-S{}-v0",
                        p.max_rooms, p.max_room_size
                    ),
                    &MultiRoomParams::chain(p.max_rooms, p.max_room_size),
                    p,
                )
            }
        }
    }
    fn size(&self) -> (usize, usize) {
        (self.params.width, self.params.height)
    }
    fn max_steps(&self) -> u32 {
        self.params
            .max_steps
            .unwrap_or(self.params.max_rooms.saturating_mul(20))
    }
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        let p = &self.params;
        let (width, height) = (p.width as i32, p.height as i32);
        let num_rooms = rng.integers(p.min_rooms as i64, p.max_rooms as i64 + 1) as usize;
        let mut rooms: Vec<Room> = Vec::new();
        let mut attempts = 0u32;
        while rooms.len() < num_rooms && attempts < p.max_attempts {
            attempts += 1;
            let mut cur = Vec::new();
            let entry = (
                rng.integers(0, (width - 2) as i64) as i32,
                rng.integers(0, (height - 2) as i64) as i32,
            );
            self.place_room(rng, num_rooms as u32, &mut cur, 2, entry);
            if cur.len() > rooms.len() {
                rooms = cur;
            }
        }
        if rooms.is_empty() {
            // Only reachable with a tiny max_attempts: one room in the corner, which always fits.
            let s = p.min_room_size as i32;
            rooms.push(Room {
                top: (0, 0),
                size: (s, s),
                entry_door: (0, 0),
            });
        }
        grid.reset(p.width, p.height);
        let mut prev_color: Option<Color> = None;
        for (idx, room) in rooms.iter().enumerate() {
            let (tx, ty) = room.top;
            let (sx, sy) = room.size;
            for i in 0..sx {
                grid.set(Pos::new(tx + i, ty), Cell::WALL);
                grid.set(Pos::new(tx + i, ty + sy - 1), Cell::WALL);
            }
            for j in 0..sy {
                grid.set(Pos::new(tx, ty + j), Cell::WALL);
                grid.set(Pos::new(tx + sx - 1, ty + j), Cell::WALL);
            }
            if idx > 0 {
                // sorted(set(COLOR_NAMES) - {prev}): alphabetical colour names.
                let mut names: Vec<Color> = Color::ALL
                    .iter()
                    .copied()
                    .filter(|&c| Some(c) != prev_color)
                    .collect();
                names.sort_by_key(|c| c.name());
                let color = names[rng.integers(0, names.len() as i64) as usize];
                let (dx, dy) = room.entry_door;
                grid.set(Pos::new(dx, dy), Cell::door(color, DoorState::Closed));
                prev_color = Some(color);
            }
        }
        if p.fill_outside {
            // Draws nothing: the agent and the goal are placed inside rooms.
            let mut inside = vec![false; p.width * p.height];
            for room in &rooms {
                for y in room.top.1..room.top.1 + room.size.1 {
                    let row = y as usize * p.width;
                    inside[row + room.top.0 as usize..row + (room.top.0 + room.size.0) as usize]
                        .fill(true);
                }
            }
            for (i, _) in inside.iter().enumerate().filter(|(_, b)| !**b) {
                grid.set(
                    Pos::new((i % p.width) as i32, (i / p.width) as i32),
                    Cell::WALL,
                );
            }
        }
        let first = rooms[0];
        let last = rooms[rooms.len() - 1];
        let (pos, dir) = place_agent(rng, grid, first.top, first.size);
        place_obj(
            rng,
            grid,
            Some(Cell::GOAL),
            last.top,
            last.size,
            pos,
            |_| false,
        );
        (pos, dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::Object;
    use crate::layout::testutil::*;

    fn generate(m: &MultiRoom, seed: u64) -> (Grid, (Pos, Dir)) {
        let mut g = Grid::new(1, 1).unwrap();
        let pose = m.generate(&mut NpRandom::from_seed(seed), &mut g);
        (g, pose)
    }

    /// Rooms are the components of free cells with doors counted as walls.
    fn rooms(g: &Grid) -> usize {
        components(g, |c| c.can_overlap())
    }

    #[test]
    fn any_n_gives_n_rooms_chained_by_closed_doors() {
        for (n, s) in [(1, 6), (2, 4), (8, 10), (12, 8), (20, 10), (40, 7)] {
            let m = MultiRoom::new(MultiRoomParams::chain(n, s)).unwrap();
            for seed in 0..10 {
                let (g, (pos, _)) = generate(&m, seed);
                assert_eq!(rooms(&g), n as usize, "N{n}-S{s} seed {seed}");
                assert_free_cells_connected(&g);
                assert_doors_between_free_cells(&g);
                let doors: Vec<Cell> = g
                    .cells()
                    .iter()
                    .copied()
                    .filter(|c| c.object == Object::Door)
                    .collect();
                assert_eq!(doors.len(), n as usize - 1);
                assert!(doors.iter().all(|d| d.state == DoorState::Closed));
                assert_eq!(holes(&g), 0, "a chain has no loop");
                assert_eq!(g.get(pos), Cell::EMPTY);
                assert_eq!(g.cells().iter().filter(|&&c| c == Cell::GOAL).count(), 1);
            }
        }
    }

    #[test]
    fn minigrid_layouts_keep_empty_outside_and_their_id() {
        let m = MultiRoom::minigrid("MiniGrid-MultiRoom-N6-v0", 6, 6, 10);
        assert_eq!(
            (m.id(), m.size(), m.max_steps()),
            ("MiniGrid-MultiRoom-N6-v0".to_string(), (25, 25), 120)
        );
        let (g, _) = generate(&m, 3);
        assert!(
            components(&g, |c| c.object != Object::Wall) > 1,
            "outside is empty"
        );
        // The same placement with fill_outside: same rooms and doors, walls outside.
        let filled = MultiRoom::new(MultiRoomParams {
            max_attempts: u32::MAX,
            ..MultiRoomParams::default()
        })
        .unwrap();
        let (f, _) = generate(&filled, 3);
        for (a, b) in g.cells().iter().zip(f.cells()) {
            assert!(a == b || (*a == Cell::EMPTY && *b == Cell::WALL));
        }
        assert_free_cells_connected(&f);
    }

    #[test]
    fn impossible_parameters_are_rejected_and_hard_ones_give_fewer_rooms() {
        let ok = MultiRoomParams::default();
        for (bad, field) in [
            (
                MultiRoomParams {
                    width: 7,
                    ..ok.clone()
                },
                "width",
            ),
            (
                MultiRoomParams {
                    min_rooms: 0,
                    ..ok.clone()
                },
                "min_rooms",
            ),
            (
                MultiRoomParams {
                    max_rooms: 5,
                    ..ok.clone()
                },
                "max_rooms",
            ),
            (
                MultiRoomParams {
                    min_room_size: 3,
                    ..ok.clone()
                },
                "min_room_size",
            ),
            (
                MultiRoomParams {
                    max_room_size: 25,
                    ..ok.clone()
                },
                "max_room_size",
            ),
            (
                MultiRoomParams {
                    max_attempts: 0,
                    ..ok.clone()
                },
                "max_attempts",
            ),
            (
                MultiRoomParams {
                    min_rooms: 80,
                    max_rooms: 80,
                    ..ok.clone()
                },
                "min_rooms",
            ),
            (
                MultiRoomParams {
                    max_steps: Some(0),
                    ..ok.clone()
                },
                "max_steps",
            ),
        ] {
            let e = MultiRoom::new(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("`{field}`")), "{e}");
        }
        // 40 rooms on 25x25 pass the area check but rarely fit: bounded attempts, longest chain.
        let hard = MultiRoom::new(MultiRoomParams {
            min_rooms: 40,
            max_rooms: 40,
            max_attempts: 50,
            ..ok
        })
        .unwrap();
        let (g, _) = generate(&hard, 0);
        let n = rooms(&g);
        assert!((2..40).contains(&n), "{n}");
        assert_free_cells_connected(&g);
    }
}
