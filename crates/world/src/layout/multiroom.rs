//! MiniGrid's `MultiRoomEnv` (`MiniGrid-MultiRoom-N2-S4-v0`, `-N4-S5-v0`, `-N6-v0`).
//!
//! A chain of rooms on a 25x25 grid joined by closed, unlocked, coloured doors (consecutive doors
//! differ in colour); the agent starts in the first room, the goal is in the last. Cells outside
//! the rooms stay empty, as in MiniGrid. The recursive placement below follows MiniGrid 3.2.0's
//! `_placeRoom` draw for draw, so a seed gives MiniGrid's rooms.

use super::{Layout, place_agent, place_obj};
use crate::cell::{Cell, Color, DoorState};
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// Parameters of a MultiRoom env (MiniGrid's constructor arguments).
#[derive(Clone, Debug)]
pub struct MultiRoom {
    /// The id it was made from (kept because registered ids do not map one-to-one to parameters).
    pub id: String,
    /// Fewest rooms.
    pub min_rooms: u32,
    /// Most rooms.
    pub max_rooms: u32,
    /// Largest room side, walls included (at least 4).
    pub max_room_size: i32,
    /// Truncation limit (MiniGrid: `max_rooms * 20`).
    pub max_steps: u32,
}

#[derive(Clone, Copy, Debug)]
struct Room {
    top: (i32, i32),
    size: (i32, i32),
    entry_door: (i32, i32),
}

const SIZE: i32 = 25;

impl MultiRoom {
    fn place_room(
        &self,
        rng: &mut NpRandom,
        num_left: u32,
        rooms: &mut Vec<Room>,
        entry_wall: i32,
        entry_door: (i32, i32),
    ) -> bool {
        let (min_sz, max_sz) = (4i64, self.max_room_size as i64);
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
        if top_x + size_x > SIZE || top_y + size_y >= SIZE {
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
        self.id.clone()
    }
    fn size(&self) -> (usize, usize) {
        (SIZE as usize, SIZE as usize)
    }
    fn max_steps(&self) -> u32 {
        self.max_steps
    }
    fn generate(&self, rng: &mut NpRandom, grid: &mut Grid) -> (Pos, Dir) {
        let num_rooms = rng.integers(self.min_rooms as i64, self.max_rooms as i64 + 1) as usize;
        let mut rooms: Vec<Room> = Vec::new();
        while rooms.len() < num_rooms {
            let mut cur = Vec::new();
            let entry = (
                rng.integers(0, (SIZE - 2) as i64) as i32,
                rng.integers(0, (SIZE - 2) as i64) as i32,
            );
            self.place_room(rng, num_rooms as u32, &mut cur, 2, entry);
            if cur.len() > rooms.len() {
                rooms = cur;
            }
        }
        grid.reset(SIZE as usize, SIZE as usize);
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
