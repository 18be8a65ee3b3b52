//! MiniGrid ids → layouts.
//!
//! Registered MiniGrid 3.2.0 ids behave exactly as there, quirks included: the legacy id
//! `MiniGrid-MultiRoom-N4-S5-v0` is registered in MiniGrid with `minNumRooms = maxNumRooms = 6`
//! and builds 6 rooms. Unregistered sizes of the same families (`Empty-12x12`, `DoorKey-10x10`,
//! `MultiRoom-N3-S6`) are accepted as an extension, with MiniGrid's constructor defaults.

use std::sync::Arc;

use super::{DoorKey, Empty, FourRooms, Layout, MultiRoom};
use crate::error::{Error, Result};

/// The layout for a MiniGrid id, e.g. `MiniGrid-FourRooms-v0` or `MiniGrid-DoorKey-8x8-v0`.
pub fn make(id: &str) -> Result<Arc<dyn Layout>> {
    parse_env_id(id)
}

/// Parses a MiniGrid id into its layout; the error lists the supported families.
pub fn parse_env_id(id: &str) -> Result<Arc<dyn Layout>> {
    let bad = |why: &str| {
        Error::Env(format!(
            "{id:?}: {why} (supported: MiniGrid-FourRooms-v0, MiniGrid-Empty-NxN-v0, \
             MiniGrid-Empty-Random-NxN-v0, MiniGrid-DoorKey-NxN-v0, MiniGrid-MultiRoom-N<rooms>-S<size>-v0, \
             MiniGrid-MultiRoom-N6-v0)"
        ))
    };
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
        return Ok(Arc::new(Empty {
            size: square(s, 3)?,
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
        return Ok(Arc::new(MultiRoom {
            id: id.to_string(),
            min_rooms,
            max_rooms,
            max_room_size,
            max_steps: max_rooms * 20,
        }));
    }
    Err(bad("unknown environment"))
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
        ] {
            let e = make(id).unwrap_err().to_string();
            assert!(e.contains(id), "{e}");
        }
    }
}
