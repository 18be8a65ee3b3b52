//! Environment ids → layouts: MiniGrid's ids and the FrontierNav procedural families.
//!
//! Registered MiniGrid 3.2.0 ids behave exactly as there, quirks included: the legacy id
//! `MiniGrid-MultiRoom-N4-S5-v0` is registered in MiniGrid with `minNumRooms = maxNumRooms = 6`
//! and builds 6 rooms. Unregistered sizes of the same families (`Empty-12x12`, `DoorKey-10x10`,
//! `MultiRoom-N3-S6`) are accepted as an extension, with MiniGrid's constructor defaults.
//!
//! FrontierNav ids name the family and the size:
//!
//! | id | layout |
//! |----|--------|
//! | `FrontierNav-Floorplan-<W>x<H>-v0` | [`FloorplanParams::sized`]`(W, H)`: rooms, corridors, doors |
//! | `FrontierNav-Maze-<W>x<H>-v0` | [`MazeParams::perfect`]`(W, H)`: a perfect maze |
//! | `FrontierNav-BraidMaze-<W>x<H>-v0` | [`MazeParams::braided`]`(W, H)`: braid 0.5 |
//! | `FrontierNav-MultiRoom-N<n>-S<s>-v0` | [`MultiRoomParams::chain`]`(n, s)`: `n` rooms of side <= `s` |
//! | `FrontierNav-<Family>-v0` | the family's `Default` parameters |
//!
//! Any size in range is accepted; [`registered_ids`] lists the documented set (floorplans of
//! side 32, 48, 64, 96, 128, 256 and 512; mazes of side 31 to 511; MultiRoom chains of 4 to 32
//! rooms). Any parameter can be set in the id after a `:`, as comma-separated `key=value` pairs
//! named as the fields of the family's parameter struct, e.g.
//! `FrontierNav-Floorplan-v0:width=80,height=60,loop_prob=0.2` or
//! `FrontierNav-Maze-63x63-v0:corridor_width=2,braid=0.3`; they override the preset that the id
//! names. An unknown key, a malformed value or an impossible combination is an error naming the
//! key. [`Layout::id`] of a FrontierNav layout is its canonical id (the sized base id plus the
//! keys that differ from its preset), which `make` parses back to the same parameters.

use std::sync::Arc;

use super::params::apply_overrides;
use super::{
    DoorKey, Empty, Floorplan, FloorplanParams, FourRooms, Layout, Maze, MazeParams, MultiRoom,
    MultiRoomParams,
};
use crate::error::{Error, Result};

/// The layout for an id, e.g. `MiniGrid-FourRooms-v0`, `MiniGrid-DoorKey-8x8-v0`,
/// `FrontierNav-Floorplan-64x64-v0` or `FrontierNav-Maze-v0:width=41,braid=0.2`.
pub fn make(id: &str) -> Result<Arc<dyn Layout>> {
    parse_env_id(id)
}

/// The documented FrontierNav ids (any other size or parameter set parses as well).
pub fn registered_ids() -> Vec<String> {
    let mut ids = Vec::new();
    for s in [32, 48, 64, 96, 128, 256, 512] {
        ids.push(format!("FrontierNav-Floorplan-{s}x{s}-v0"));
    }
    for family in ["Maze", "BraidMaze"] {
        for s in [31, 63, 127, 255, 511] {
            ids.push(format!("FrontierNav-{family}-{s}x{s}-v0"));
        }
    }
    for (n, s) in [(4, 8), (8, 10), (12, 10), (16, 10), (24, 10), (32, 10)] {
        ids.push(format!("FrontierNav-MultiRoom-N{n}-S{s}-v0"));
    }
    ids
}

/// Parses an id into its layout; the error names the id and what is wrong with it.
pub fn parse_env_id(id: &str) -> Result<Arc<dyn Layout>> {
    if id.starts_with("FrontierNav-") {
        return parse_frontiernav(id).map_err(|e| match e {
            Error::Env(m) => Error::Env(format!("{id:?}: {m}")),
            other => other,
        });
    }
    let bad = |why: &str| {
        Error::Env(format!(
            "{id:?}: {why} (supported: MiniGrid-FourRooms-v0, MiniGrid-Empty-NxN-v0, \
             MiniGrid-Empty-Random-NxN-v0, MiniGrid-DoorKey-NxN-v0, MiniGrid-MultiRoom-N<rooms>-S<size>-v0, \
             MiniGrid-MultiRoom-N6-v0, MiniGrid-MultiRoom-N4-S5-v1, FrontierNav-Floorplan-<W>x<H>-v0, FrontierNav-Maze-<W>x<H>-v0, \
             FrontierNav-BraidMaze-<W>x<H>-v0, FrontierNav-MultiRoom-N<rooms>-S<size>-v0, each \
             FrontierNav id optionally followed by :key=value,...)"
        ))
    };
    if id == "MiniGrid-MultiRoom-N4-S5-v1" {
        // MiniGrid 3.2.0's corrected registration of the legacy id: 4 rooms of size <= 5.
        return Ok(Arc::new(MultiRoom::minigrid(id, 4, 4, 5)));
    }
    let body = id
        .strip_prefix("MiniGrid-")
        .and_then(|s| s.strip_suffix("-v0"))
        .ok_or_else(|| bad("not of the form MiniGrid-<name>-v0"))?;
    if body == "FourRooms" {
        return Ok(Arc::new(FourRooms::default()));
    }
    let square = |s: &str, min: usize| -> Result<usize> {
        let (a, b) = s.split_once('x').ok_or_else(|| bad("size must be NxN"))?;
        let (a, b): (usize, usize) = (
            a.parse()
                .map_err(|_| bad("size must be NxN with integers"))?,
            b.parse()
                .map_err(|_| bad("size must be NxN with integers"))?,
        );
        if a != b {
            return Err(bad("width and height must be equal"));
        }
        if !(min..=1024).contains(&a) {
            return Err(bad(&format!("size must be in {min}..=1024")));
        }
        Ok(a)
    };
    if let Some(s) = body.strip_prefix("Empty-Random-") {
        // At side 3 the goal fills the only free cell and the start-pose draw never ends.
        return Ok(Arc::new(Empty {
            size: square(s, 4)?,
            random_start: true,
        }));
    }
    if let Some(s) = body.strip_prefix("Empty-") {
        return Ok(Arc::new(Empty {
            size: square(s, 3)?,
            random_start: false,
        }));
    }
    if let Some(s) = body.strip_prefix("DoorKey-") {
        return Ok(Arc::new(DoorKey {
            size: square(s, 5)?,
        }));
    }
    if let Some(s) = body.strip_prefix("MultiRoom-") {
        let (min_rooms, max_rooms, max_room_size) = match s {
            "N2-S4" => (2, 2, 4),
            // MiniGrid 3.2.0's registration of this legacy id passes 6 rooms (see module docs).
            "N4-S5" => (6, 6, 5),
            "N6" => (6, 6, 10),
            _ => {
                let (n, sz) = match s.split_once('-') {
                    Some((n, sz)) => (n, Some(sz)),
                    None => (s, None),
                };
                let n: u32 = n
                    .strip_prefix('N')
                    .and_then(|v| v.parse().ok())
                    .ok_or_else(|| bad("MultiRoom needs N<rooms>"))?;
                let sz: i32 = match sz {
                    None => 10,
                    Some(v) => v
                        .strip_prefix('S')
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| bad("MultiRoom size must be S<max room size>"))?,
                };
                if !(1..=12).contains(&n) || !(4..=12).contains(&sz) {
                    return Err(bad("MultiRoom needs 1..=12 rooms of size 4..=12"));
                }
                (n, n, sz)
            }
        };
        return Ok(Arc::new(MultiRoom::minigrid(
            id,
            min_rooms,
            max_rooms,
            max_room_size as u32,
        )));
    }
    Err(bad("unknown environment"))
}

/// `<W>x<H>` with integer sides (their range is checked by the family's `validate`).
fn parse_size(s: &str) -> Result<(usize, usize)> {
    let bad = || Error::Env(format!("size {s:?} is not <width>x<height>"));
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    Ok((w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?))
}

fn parse_frontiernav(id: &str) -> Result<Arc<dyn Layout>> {
    let (head, overrides) = id.split_once(':').unwrap_or((id, ""));
    let body = head
        .strip_prefix("FrontierNav-")
        .and_then(|s| s.strip_suffix("-v0"))
        .ok_or_else(|| {
            Error::Env("not of the form FrontierNav-<Family>[-<size>]-v0[:key=value,...]".into())
        })?;
    let (family, size) = match body.split_once('-') {
        Some((f, s)) => (f, Some(s)),
        None => (body, None),
    };
    let name = format!("FrontierNav-{family}");
    Ok(match family {
        "Floorplan" => {
            let preset = match size {
                None => FloorplanParams::default(),
                Some(s) => {
                    let (w, h) = parse_size(s)?;
                    FloorplanParams::sized(w, h)
                }
            };
            Arc::new(Floorplan::new(apply_overrides(&name, preset, overrides)?)?)
        }
        "Maze" | "BraidMaze" => {
            let (w, h) = match size {
                None => (MazeParams::default().width, MazeParams::default().height),
                Some(s) => parse_size(s)?,
            };
            let preset = if family == "Maze" {
                MazeParams::perfect(w, h)
            } else {
                MazeParams::braided(w, h)
            };
            Arc::new(Maze::new(apply_overrides(&name, preset, overrides)?)?)
        }
        "MultiRoom" => {
            let preset = match size {
                None => MultiRoomParams::default(),
                Some(s) => {
                    let bad = || Error::Env(format!("{s:?} is not N<rooms>-S<max room size>"));
                    let (n, sz) = s.split_once('-').ok_or_else(bad)?;
                    let n: u32 = n
                        .strip_prefix('N')
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(bad)?;
                    let sz: u32 = sz
                        .strip_prefix('S')
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(bad)?;
                    MultiRoomParams::chain(n, sz)
                }
            };
            Arc::new(MultiRoom::new(apply_overrides(&name, preset, overrides)?)?)
        }
        _ => {
            return Err(Error::Env(format!(
                "unknown family {family:?} (families: Floorplan, Maze, BraidMaze, MultiRoom)"
            )));
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registered_ids_have_minigrid_parameters() {
        let f = make("MiniGrid-FourRooms-v0").unwrap();
        assert_eq!(
            (f.size(), f.max_steps(), f.see_through_walls()),
            ((19, 19), 100, false)
        );
        let e = make("MiniGrid-Empty-8x8-v0").unwrap();
        assert_eq!(
            (e.size(), e.max_steps(), e.see_through_walls()),
            ((8, 8), 256, true)
        );
        let d = make("MiniGrid-DoorKey-8x8-v0").unwrap();
        assert_eq!((d.size(), d.max_steps()), ((8, 8), 640));
        let m = make("MiniGrid-MultiRoom-N4-S5-v0").unwrap();
        assert_eq!((m.size(), m.max_steps()), ((25, 25), 120));
    }

    #[test]
    fn bad_ids_are_rejected_with_the_id_in_the_message() {
        for id in [
            "FourRooms",
            "MiniGrid-Foo-v0",
            "MiniGrid-Empty-8x9-v0",
            "MiniGrid-DoorKey-3x3-v0",
            "MiniGrid-Empty-axb-v0",
            "MiniGrid-MultiRoom-Nx-v0",
            "MiniGrid-MultiRoom-N40-v0",
            // Issue 16: the goal fills the only free cell, and placing the agent looped forever.
            "MiniGrid-Empty-Random-3x3-v0",
        ] {
            let e = make(id).unwrap_err().to_string();
            assert!(e.contains(id), "{e}");
        }
    }

    use crate::grid::Grid;
    use crate::layout::testutil::{assert_free_cells_connected, layout_hash};
    use crate::np_rng::NpRandom;

    fn layout_at(l: &dyn Layout, seed: u64) -> u64 {
        let mut g = Grid::new(1, 1).unwrap();
        let pose = l.generate(&mut NpRandom::from_seed(seed), &mut g);
        assert_eq!((g.width(), g.height()), l.size());
        assert!(g.get(pose.0).can_overlap(), "{} seed {seed}", l.id());
        assert_free_cells_connected(&g);
        layout_hash(&g, pose)
    }

    #[test]
    fn every_registered_id_round_trips_and_seeds_matter() {
        let ids = registered_ids();
        assert!(ids.len() >= 20);
        for id in &ids {
            let l = make(id).unwrap();
            assert_eq!(&l.id(), id, "canonical id of a registered id is itself");
            let again = make(&l.id()).unwrap();
            assert_eq!(again.size(), l.size());
            let (a, b, c) = (layout_at(&*l, 7), layout_at(&*again, 7), layout_at(&*l, 8));
            assert_eq!(a, b, "{id}: same seed, same layout");
            assert_ne!(a, c, "{id}: another seed, another layout");
        }
        for s in [32, 48, 64, 96] {
            assert!(ids.contains(&format!("FrontierNav-Floorplan-{s}x{s}-v0")));
        }
        let l = make("FrontierNav-MultiRoom-N8-S10-v0").unwrap();
        assert_eq!((l.size(), l.max_steps()), ((31, 31), 160));
        let l = make("FrontierNav-Floorplan-128x128-v0").unwrap();
        assert_eq!(
            (l.size(), l.max_steps(), l.see_through_walls()),
            ((128, 128), 65536, false)
        );
    }

    #[test]
    fn parameters_in_the_id_override_the_preset_and_round_trip() {
        for (id, size, canonical) in [
            (
                "FrontierNav-Floorplan-v0:width=80,height=60,loop_prob=0.2",
                (80, 60),
                "FrontierNav-Floorplan-80x60-v0:loop_prob=0.2",
            ),
            (
                "FrontierNav-Floorplan-v0",
                (64, 64),
                "FrontierNav-Floorplan-64x64-v0",
            ),
            (
                "FrontierNav-Floorplan-32x32-v0: min_room_size=3 , max_steps=500",
                (32, 32),
                "FrontierNav-Floorplan-32x32-v0:max_steps=500,min_room_size=3",
            ),
            (
                "FrontierNav-Maze-v0:width=41",
                (41, 31),
                "FrontierNav-Maze-41x31-v0",
            ),
            (
                "FrontierNav-Maze-63x63-v0:braid=0.5,corridor_width=2",
                (63, 63),
                "FrontierNav-BraidMaze-63x63-v0:corridor_width=2",
            ),
            (
                "FrontierNav-BraidMaze-31x31-v0:braid=0",
                (31, 31),
                "FrontierNav-Maze-31x31-v0",
            ),
            (
                "FrontierNav-MultiRoom-v0",
                (25, 25),
                "FrontierNav-MultiRoom-N6-S10-v0",
            ),
            (
                "FrontierNav-MultiRoom-N10-S8-v0:width=40,height=33,min_rooms=5,max_attempts=500",
                (40, 33),
                "FrontierNav-MultiRoom-N10-S8-v0:height=33,max_attempts=500,min_rooms=5,width=40",
            ),
        ] {
            let l = make(id).unwrap();
            assert_eq!((l.size(), l.id().as_str()), (size, canonical), "{id}");
            let again = make(canonical).unwrap();
            assert_eq!(again.id(), canonical);
            assert_eq!(layout_at(&*l, 3), layout_at(&*again, 3), "{id}");
        }
        let closed =
            make("FrontierNav-Floorplan-48x48-v0:max_steps=9,closed_door_prob=1,max_steps=none")
                .unwrap();
        assert_eq!(closed.max_steps(), 4 * 48 * 48);
    }

    #[test]
    fn bad_frontiernav_ids_name_the_id_and_the_key() {
        for (id, needle) in [
            ("FrontierNav-Floorplan-v0:foo=1", "unknown key `foo`"),
            (
                "FrontierNav-Floorplan-v0:width=abc",
                "key `width`: expected an integer",
            ),
            ("FrontierNav-Floorplan-v0:width=-3", "key `width`"),
            (
                "FrontierNav-Floorplan-v0:width=11",
                "`width` = 11 is out of range 12..=1024",
            ),
            ("FrontierNav-Floorplan-v0:width=100000", "`width`"),
            ("FrontierNav-Floorplan-v0:loop_prob=2", "`loop_prob`"),
            (
                "FrontierNav-Floorplan-v0:loop_prob=x",
                "key `loop_prob`: expected a number",
            ),
            ("FrontierNav-Floorplan-v0:loop_prob=nan", "`loop_prob`"),
            (
                "FrontierNav-Floorplan-v0:width",
                "not of the form key=value",
            ),
            (
                "FrontierNav-Floorplan-v0:max_room_size=5",
                "`max_room_size`",
            ),
            ("FrontierNav-Floorplan-v0:max_steps=many", "key `max_steps`"),
            (
                "FrontierNav-Floorplan-v0:width=none",
                "key `width`: invalid type: null",
            ),
            ("FrontierNav-Floorplan-12-v0", "size \"12\""),
            ("FrontierNav-Floorplan-8x8-v0", "`width`"),
            ("FrontierNav-Floorplan-2000x2000-v0", "`width`"),
            (
                "FrontierNav-Maze-31x31-v0:corridor_width=20",
                "`corridor_width`",
            ),
            (
                "FrontierNav-Maze-31x31-v0:fill_outside=true",
                "unknown key `fill_outside`",
            ),
            ("FrontierNav-MultiRoom-N0-S10-v0", "`min_rooms`"),
            ("FrontierNav-MultiRoom-N4-v0", "N<rooms>-S<max room size>"),
            (
                "FrontierNav-MultiRoom-N4-S10-v0:fill_outside=yes",
                "true or false",
            ),
            ("FrontierNav-MultiRoom-N4-S3-v0", "`max_room_size`"),
            ("FrontierNav-Castle-v0", "unknown family"),
            ("FrontierNav-Floorplan", "not of the form"),
        ] {
            let e = make(id).unwrap_err().to_string();
            assert!(e.contains(id) && e.contains(needle), "{id}: {e}");
        }
    }

    #[test]
    fn minigrid_ids_are_unchanged() {
        // The ids and sizes the MiniGrid registry gives (their layouts are checked against
        // MiniGrid's own in tests/seed_compat.rs and tests/conformance.rs).
        for (id, size, max_steps) in [
            ("MiniGrid-MultiRoom-N2-S4-v0", (25, 25), 40),
            ("MiniGrid-MultiRoom-N4-S5-v0", (25, 25), 120),
            ("MiniGrid-MultiRoom-N6-v0", (25, 25), 120),
            ("MiniGrid-MultiRoom-N3-S6-v0", (25, 25), 60),
            ("MiniGrid-MultiRoom-N4-S5-v1", (25, 25), 80),
        ] {
            let l = make(id).unwrap();
            assert_eq!(
                (l.id().as_str(), l.size(), l.max_steps()),
                (id, size, max_steps)
            );
        }
    }
}
