//! Mazes (`FrontierNav-Maze-<W>x<H>-v0`, `FrontierNav-BraidMaze-<W>x<H>-v0`).
//!
//! The grid inside the outer wall is a lattice of square "rooms" `corridor_width` cells wide
//! separated by walls one cell thick; a perfect maze opens the walls along a spanning tree drawn
//! by the randomized depth-first search (recursive backtracker, long winding corridors), so
//! there is exactly one path between any two cells. A braided maze then removes dead ends: each
//! dead end, in random order, is opened with probability `braid` into a neighbour (another dead
//! end where there is one), which closes a loop; `braid = 1` leaves no dead end. When
//! `width - 1` is not a multiple of `corridor_width + 1`, the last column of corridors is wider
//! by the remainder (the same for rows), so walls stay one cell thick at every size. No doors, no
//! goal; the agent starts on a uniformly drawn free cell with a uniform heading.

use serde::{Deserialize, Serialize};

use super::floorplan::shuffle;
use super::params::{FamilyParams, canonical_id, check_prob, check_range};
use super::{Layout, random_free_pose};
use crate::cell::Cell;
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};
use crate::np_rng::NpRandom;

/// Parameters of a maze; sizes count cells. Checked by [`MazeParams::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MazeParams {
    /// Grid width, outer wall included, in 12..=1024 (default: 31).
    pub width: usize,
    /// Grid height, outer wall included, in 12..=1024 (default: 31).
    pub height: usize,
    /// Corridor width in free cells; the lattice needs at least 2 corridors each way, so
    /// `width` and `height` must be at least `2 * corridor_width + 3` (default: 1).
    pub corridor_width: usize,
    /// Fraction of dead ends opened into loops, in [0, 1]; 0 is a perfect maze (a tree)
    /// (default: 0; `BraidMaze` ids: 0.5).
    pub braid: f64,
    /// MiniGrid truncation limit; `none` means `4 * width * height` (default: none).
    pub max_steps: Option<u32>,
}

/// The `braid` of `FrontierNav-BraidMaze-*` ids.
pub const BRAID_DEFAULT: f64 = 0.5;

impl Default for MazeParams {
    fn default() -> Self {
        MazeParams {
            width: 31,
            height: 31,
            corridor_width: 1,
            braid: 0.0,
            max_steps: None,
        }
    }
}

impl FamilyParams for MazeParams {
    fn validate(&self) -> Result<()> {
        check_range("width", self.width, 12, 1024)?;
        check_range("height", self.height, 12, 1024)?;
        let side = self.width.min(self.height);
        if self.corridor_width < 1 || 2 * self.corridor_width + 3 > side {
            return Err(Error::Env(format!(
                "`corridor_width` = {} must be in 1..={} for a {}x{} maze (two corridors and \
                 three walls across the smaller side)",
                self.corridor_width,
                (side - 3) / 2,
                self.width,
                self.height
            )));
        }
        check_prob("braid", self.braid)?;
        if self.max_steps == Some(0) {
            return Err(Error::Env("`max_steps` must be at least 1".into()));
        }
        Ok(())
    }
}

impl MazeParams {
    /// A perfect maze of size `width x height` (`FrontierNav-Maze-<W>x<H>-v0`).
    pub fn perfect(width: usize, height: usize) -> MazeParams {
        MazeParams {
            width,
            height,
            ..MazeParams::default()
        }
    }

    /// A braided maze of size `width x height` (`FrontierNav-BraidMaze-<W>x<H>-v0`).
    pub fn braided(width: usize, height: usize) -> MazeParams {
        MazeParams {
            braid: BRAID_DEFAULT,
            ..MazeParams::perfect(width, height)
        }
    }
}

/// A maze layout (see the module docs); build it with [`Maze::new`].
#[derive(Clone, Debug)]
pub struct Maze {
    params: MazeParams,
}

/// The lattice and its open walls, for tests.
#[derive(Clone, Debug)]
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) struct Lattice {
    pub nx: usize,
    pub ny: usize,
    /// `east[j * nx + i]`: the wall between nodes `(i, j)` and `(i + 1, j)` is open.
    pub east: Vec<bool>,
    /// `south[j * nx + i]`: the wall between nodes `(i, j)` and `(i, j + 1)` is open.
    pub south: Vec<bool>,
}

#[cfg_attr(not(test), allow(dead_code))]
impl Lattice {
    /// Number of open walls.
    pub fn passages(&self) -> usize {
        self.east.iter().chain(&self.south).filter(|&&o| o).count()
    }
}

/// The free cells `start .. start + len` of each lattice column (or row) along a side of
/// `n` cells: corridors of `c` cells, the last one wider by the remainder.
fn spans(n: usize, c: usize) -> Vec<(i32, i32)> {
    let k = (n - 1) / (c + 1);
    let rem = (n - 1) % (c + 1);
    (0..k)
        .map(|i| {
            let len = if i + 1 == k { c + rem } else { c };
            ((1 + i * (c + 1)) as i32, len as i32)
        })
        .collect()
}

impl Maze {
    /// A maze with checked parameters.
    pub fn new(params: MazeParams) -> Result<Maze> {
        params.validate()?;
        Ok(Maze { params })
    }

    /// The parameters.
    pub fn params(&self) -> &MazeParams {
        &self.params
    }

    /// Generates the grid and returns the lattice it opened (the start pose is drawn after).
    pub(crate) fn build(&self, rng: &mut NpRandom, grid: &mut Grid) -> Lattice {
        let p = &self.params;
        let (xs, ys) = (
            spans(p.width, p.corridor_width),
            spans(p.height, p.corridor_width),
        );
        let (nx, ny) = (xs.len(), ys.len());
        let n = nx * ny;
        let mut east = vec![false; n];
        let mut south = vec![false; n];
        let open = |east: &mut [bool], south: &mut [bool], a: usize, b: usize| {
            let (a, b) = (a.min(b), a.max(b));
            if b == a + 1 {
                east[a] = true;
            } else {
                south[a] = true;
            }
        };
        let neighbours = |v: usize| {
            let (i, j) = (v % nx, v / nx);
            let mut out = [0usize; 4];
            let mut k = 0;
            for (ok, u) in [
                (i + 1 < nx, v + 1),
                (j + 1 < ny, v + nx),
                (i > 0, v.wrapping_sub(1)),
                (j > 0, v.wrapping_sub(nx)),
            ] {
                if ok {
                    out[k] = u;
                    k += 1;
                }
            }
            (out, k)
        };
        // Recursive backtracker on an explicit stack.
        let mut visited = vec![false; n];
        let mut stack = Vec::with_capacity(n);
        let start = rng.integers(0, n as i64) as usize;
        visited[start] = true;
        stack.push(start);
        while let Some(&v) = stack.last() {
            let (nb, k) = neighbours(v);
            let mut fresh = [0usize; 4];
            let mut m = 0;
            for &u in &nb[..k] {
                if !visited[u] {
                    fresh[m] = u;
                    m += 1;
                }
            }
            if m == 0 {
                stack.pop();
                continue;
            }
            let u = fresh[rng.integers(0, m as i64) as usize];
            open(&mut east, &mut south, v, u);
            visited[u] = true;
            stack.push(u);
        }
        if p.braid > 0.0 {
            let is_open = |east: &[bool], south: &[bool], a: usize, b: usize| {
                let (a, b) = (a.min(b), a.max(b));
                if b == a + 1 { east[a] } else { south[a] }
            };
            let mut degree = vec![0u8; n];
            for v in 0..n {
                let (nb, k) = neighbours(v);
                degree[v] = nb[..k]
                    .iter()
                    .filter(|&&u| is_open(&east, &south, v, u))
                    .count() as u8;
            }
            let mut order: Vec<usize> = (0..n).collect();
            shuffle(rng, &mut order);
            for v in order {
                if degree[v] != 1 || rng.random() >= p.braid {
                    continue;
                }
                let (nb, k) = neighbours(v);
                let mut closed = [0usize; 4];
                let mut dead = [0usize; 4];
                let (mut nc, mut nd) = (0, 0);
                for &u in &nb[..k] {
                    if !is_open(&east, &south, v, u) {
                        closed[nc] = u;
                        nc += 1;
                        if degree[u] == 1 {
                            dead[nd] = u;
                            nd += 1;
                        }
                    }
                }
                let u = if nd > 0 {
                    dead[rng.integers(0, nd as i64) as usize]
                } else if nc > 0 {
                    closed[rng.integers(0, nc as i64) as usize]
                } else {
                    continue;
                };
                open(&mut east, &mut south, v, u);
                degree[v] += 1;
                degree[u] += 1;
            }
        }
        // Draw: all wall, then the corridors and the open walls between them.
        let (w, h) = (p.width, p.height);
        grid.reset(w, h);
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                grid.set(Pos::new(x, y), Cell::WALL);
            }
        }
        let carve = |grid: &mut Grid, x0: i32, xl: i32, y0: i32, yl: i32| {
            for y in y0..y0 + yl {
                for x in x0..x0 + xl {
                    grid.set(Pos::new(x, y), Cell::EMPTY);
                }
            }
        };
        for (j, &(y0, yl)) in ys.iter().enumerate() {
            for (i, &(x0, xl)) in xs.iter().enumerate() {
                carve(grid, x0, xl, y0, yl);
                let v = j * nx + i;
                if east[v] {
                    carve(grid, x0 + xl, 1, y0, yl);
                }
                if south[v] {
                    carve(grid, x0, xl, y0 + yl, 1);
                }
            }
        }
        Lattice {
            nx,
            ny,
            east,
            south,
        }
    }
}

impl Layout for Maze {
    fn id(&self) -> String {
        let p = &self.params;
        let (family, preset) = if p.braid > 0.0 {
            ("BraidMaze", MazeParams::braided(p.width, p.height))
        } else {
            ("Maze", MazeParams::perfect(p.width, p.height))
        };
        canonical_id(
            &format!("FrontierNav-{family}-{}x{}-v0", p.width, p.height),
            &preset,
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
    use crate::layout::testutil::*;
    use proptest::prelude::*;

    fn maze(params: MazeParams, seed: u64) -> (Grid, Lattice, (Pos, Dir)) {
        let m = Maze::new(params).unwrap();
        let mut g = Grid::new(1, 1).unwrap();
        let mut rng = NpRandom::from_seed(seed);
        let lat = m.build(&mut rng, &mut g);
        let pose = random_free_pose(&mut rng, &g);
        (g, lat, pose)
    }

    fn dead_ends(l: &Lattice) -> usize {
        (0..l.nx * l.ny)
            .filter(|&v| {
                let (i, j) = (v % l.nx, v / l.nx);
                let d = l.east[v] as u8
                    + l.south[v] as u8
                    + (i > 0 && l.east[v - 1]) as u8
                    + (j > 0 && l.south[v - l.nx]) as u8;
                d == 1
            })
            .count()
    }

    fn check(params: &MazeParams, g: &Grid, pose: (Pos, Dir)) {
        assert_eq!((g.width(), g.height()), (params.width, params.height));
        assert_outer_wall(g);
        assert_free_cells_connected(g);
        assert_walls_one_thick(g);
        assert_eq!(g.get(pose.0), Cell::EMPTY);
    }

    #[test]
    fn perfect_mazes_are_trees_and_braided_ones_have_loops() {
        for size in [12, 31, 32, 63, 64, 127] {
            for seed in 0..8 {
                let params = MazeParams::perfect(size, size + seed as usize % 3);
                let (g, lat, pose) = maze(params.clone(), seed);
                check(&params, &g, pose);
                assert_eq!(lat.passages(), lat.nx * lat.ny - 1, "a spanning tree");
                assert_eq!(holes(&g), 0, "no loop in a perfect maze");
                assert!(dead_ends(&lat) > 0);
                let braided = MazeParams {
                    braid: 0.5,
                    ..params
                };
                let (g, lat, pose) = maze(braided.clone(), seed);
                check(&braided, &g, pose);
                let loops = lat.passages() as i64 - (lat.nx * lat.ny) as i64 + 1;
                assert_eq!(holes(&g), loops);
                assert!(loops > 0 || size < 31, "braid 0.5 closes loops");
            }
        }
        let full = MazeParams {
            braid: 1.0,
            ..MazeParams::perfect(63, 63)
        };
        let (_, lat, _) = maze(full, 1);
        assert_eq!(dead_ends(&lat), 0, "braid 1 removes every dead end");
    }

    #[test]
    fn corridor_width_sets_the_corridors_and_walls_stay_thin() {
        for c in [1, 2, 3, 5] {
            let params = MazeParams {
                corridor_width: c,
                ..MazeParams::perfect(64, 50)
            };
            let (g, lat, pose) = maze(params.clone(), 9);
            check(&params, &g, pose);
            assert_eq!(lat.nx, 63 / (c + 1));
            assert_eq!(lat.ny, 49 / (c + 1));
            // A perfect maze of wide corridors is still a tree of c x c squares.
            assert_eq!(lat.passages(), lat.nx * lat.ny - 1);
            assert_eq!(holes(&g), 0);
            // The first lattice square is c x c free cells, walled off unless a passage opens.
            let c = c as i32;
            for y in 1..=c {
                for x in 1..=c {
                    assert!(free(&g, Pos::new(x, y)));
                }
            }
            assert_eq!(free(&g, Pos::new(1, c + 1)), lat.south[0]);
            assert_eq!(free(&g, Pos::new(c + 1, 1)), lat.east[0]);
            assert!(
                !free(&g, Pos::new(c + 1, c + 1)),
                "lattice corners are wall"
            );
        }
    }

    #[test]
    fn bad_parameters_are_rejected_with_the_field_named() {
        let ok = MazeParams::default();
        for (bad, field) in [
            (
                MazeParams {
                    width: 11,
                    ..ok.clone()
                },
                "width",
            ),
            (
                MazeParams {
                    height: 2000,
                    ..ok.clone()
                },
                "height",
            ),
            (
                MazeParams {
                    corridor_width: 0,
                    ..ok.clone()
                },
                "corridor_width",
            ),
            (
                MazeParams {
                    corridor_width: 15,
                    ..ok.clone()
                },
                "corridor_width",
            ),
            (
                MazeParams {
                    braid: 2.0,
                    ..ok.clone()
                },
                "braid",
            ),
            (
                MazeParams {
                    max_steps: Some(0),
                    ..ok.clone()
                },
                "max_steps",
            ),
        ] {
            let e = Maze::new(bad).unwrap_err().to_string();
            assert!(e.contains(&format!("`{field}`")), "{e}");
        }
        assert!(
            Maze::new(MazeParams {
                corridor_width: 14,
                ..ok
            })
            .is_ok()
        );
    }

    #[test]
    fn a_511_maze_is_valid() {
        let params = MazeParams::braided(511, 512);
        let (g, _, pose) = maze(params.clone(), 100_000);
        check(&params, &g, pose);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn any_size_gives_a_valid_maze(
            w in 12usize..140,
            h in 12usize..140,
            c in 1usize..4,
            braid in 0.0f64..1.0,
            seed in 0u64..1_000_000,
        ) {
            let params = MazeParams { width: w, height: h, corridor_width: c, braid, max_steps: None };
            let (g, lat, pose) = maze(params.clone(), seed);
            check(&params, &g, pose);
            prop_assert_eq!(holes(&g), lat.passages() as i64 - (lat.nx * lat.ny) as i64 + 1);
        }
    }
}
