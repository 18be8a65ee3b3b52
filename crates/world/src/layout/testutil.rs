//! Checks shared by the procedural families' tests: connectivity, wall thickness, door
//! placement, loop counting and grid hashes, all computed from the grid alone.

use std::collections::VecDeque;
use std::hash::{DefaultHasher, Hash, Hasher};

use crate::cell::{Cell, Object};
use crate::grid::{Dir, Grid, Pos};

/// Free = anything but a wall (doors of every state included, as the planners count them).
pub fn free(g: &Grid, p: Pos) -> bool {
    g.contains(p) && g.get(p).object != Object::Wall
}

/// The number of 4-connected components of the cells that `passable` admits.
pub fn components(g: &Grid, passable: impl Fn(Cell) -> bool) -> usize {
    let (w, h) = (g.width(), g.height());
    let mut seen = vec![false; w * h];
    let mut queue = VecDeque::new();
    let mut n = 0;
    for start in 0..w * h {
        if seen[start] || !passable(g.cells()[start]) {
            continue;
        }
        n += 1;
        seen[start] = true;
        queue.push_back(start);
        while let Some(i) = queue.pop_front() {
            let p = Pos::new((i % w) as i32, (i / w) as i32);
            for d in Dir::ALL {
                let q = p + d.vec();
                if g.contains(q) {
                    let j = q.y as usize * w + q.x as usize;
                    if !seen[j] && passable(g.cells()[j]) {
                        seen[j] = true;
                        queue.push_back(j);
                    }
                }
            }
        }
    }
    n
}

/// Every free cell reaches every other by BFS, closed doors passable.
pub fn assert_free_cells_connected(g: &Grid) {
    let n = components(g, |c| c.object != Object::Wall);
    assert_eq!(n, 1, "free cells form {n} components");
}

/// The border of the grid is wall.
pub fn assert_outer_wall(g: &Grid) {
    let (w, h) = (g.width() as i32, g.height() as i32);
    for x in 0..w {
        assert_eq!(g.get(Pos::new(x, 0)), Cell::WALL);
        assert_eq!(g.get(Pos::new(x, h - 1)), Cell::WALL);
    }
    for y in 0..h {
        assert_eq!(g.get(Pos::new(0, y)), Cell::WALL);
        assert_eq!(g.get(Pos::new(w - 1, y)), Cell::WALL);
    }
}

/// Walls are one cell thick: no 2x2 block of wall cells anywhere.
pub fn assert_walls_one_thick(g: &Grid) {
    let wall = |x: i32, y: i32| g.get(Pos::new(x, y)).object == Object::Wall;
    for y in 0..g.height() as i32 - 1 {
        for x in 0..g.width() as i32 - 1 {
            assert!(
                !(wall(x, y) && wall(x + 1, y) && wall(x, y + 1) && wall(x + 1, y + 1)),
                "2x2 block of walls at ({x}, {y})"
            );
        }
    }
}

/// Every door sits in a straight wall: walls on the two sides along one axis, free cells on
/// the two sides along the other.
pub fn assert_doors_between_free_cells(g: &Grid) {
    for y in 0..g.height() as i32 {
        for x in 0..g.width() as i32 {
            let p = Pos::new(x, y);
            if g.get(p).object != Object::Door {
                continue;
            }
            let wall = |q: Pos| g.get(q).object == Object::Wall;
            let (l, r, u, d) = (
                Pos::new(x - 1, y),
                Pos::new(x + 1, y),
                Pos::new(x, y - 1),
                Pos::new(x, y + 1),
            );
            let in_vertical_wall = wall(u) && wall(d) && free(g, l) && free(g, r);
            let in_horizontal_wall = wall(l) && wall(r) && free(g, u) && free(g, d);
            assert!(
                in_vertical_wall || in_horizontal_wall,
                "door at {p:?} is not in a straight wall between two free cells"
            );
        }
    }
}

/// Independent loops of the free cells (a connected set): `E - V + 1` minus the 2x2 free
/// blocks, by Euler's formula for polyominoes. 0 for a tree-like region.
pub fn holes(g: &Grid) -> i64 {
    let f = |x: i32, y: i32| free(g, Pos::new(x, y));
    let (mut v, mut e, mut sq) = (0i64, 0i64, 0i64);
    for y in 0..g.height() as i32 {
        for x in 0..g.width() as i32 {
            if !f(x, y) {
                continue;
            }
            v += 1;
            e += f(x + 1, y) as i64 + f(x, y + 1) as i64;
            sq += (f(x + 1, y) && f(x, y + 1) && f(x + 1, y + 1)) as i64;
        }
    }
    e - v + 1 - sq
}

/// A hash of the grid and the start pose.
pub fn layout_hash(g: &Grid, pose: (Pos, Dir)) -> u64 {
    let mut h = DefaultHasher::new();
    (g, pose).hash(&mut h);
    h.finish()
}
