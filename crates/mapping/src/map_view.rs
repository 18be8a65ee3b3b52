//! What every square canvas of cells can say about itself: its side and which cells were seen.
//!
//! The observed map, the local task's submaps (snapshots of it) and the frontier task's rebuilt
//! imitation snapshots all lay their cells out the same way (flat `x * side + y`, MiniGrid's
//! `[x][y]` order, see [`canvas_index`]). Code that only needs "on the canvas?" and "seen?" is
//! written once over [`MapView`] (e.g. [`crate::explorer::view_gain`]) instead of once per type.

use fnav_world::Pos;

use crate::observed_map::{canvas_index, canvas_pos};

/// Read access to a square canvas: its side and its seen mask. Only [`MapView::side`] and
/// [`MapView::is_seen_at`] are required; the cell lookups follow from them.
pub trait MapView {
    /// Canvas side `C` (the canvas is `C x C`).
    fn side(&self) -> usize;

    /// Whether the cell at flat index `i` (`x * C + y`, below `C * C`) has been seen.
    fn is_seen_at(&self, i: usize) -> bool;

    /// Flat index of a cell, `None` off the canvas.
    #[inline]
    fn index(&self, p: Pos) -> Option<usize> {
        canvas_index(self.side(), p)
    }

    /// The cell of a flat index.
    #[inline]
    fn pos(&self, i: usize) -> Pos {
        canvas_pos(self.side(), i)
    }

    /// Whether a cell is on the canvas and seen.
    #[inline]
    fn is_seen(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| self.is_seen_at(i))
    }

    /// Whether a cell is on the canvas and not seen yet (cells off the canvas are neither seen
    /// nor unseen: they can never be seen).
    #[inline]
    fn is_unseen(&self, p: Pos) -> bool {
        self.index(p).is_some_and(|i| !self.is_seen_at(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::executor::Executor;
    use crate::observed_map::ObservedMap;
    use fnav_world::make;

    /// The trait's lookups agree with the observed map's own, on and off the canvas.
    #[test]
    fn observed_map_lookups_agree_with_the_trait() {
        let mut exec = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        exec.reset(100000);
        let m = exec.map();
        let side = m.side() as i32;
        assert_eq!(MapView::side(m), m.side());
        for x in -2..side + 2 {
            for y in -2..side + 2 {
                let p = Pos::new(x, y);
                assert_eq!(MapView::index(m, p), m.index(p));
                assert_eq!(MapView::is_seen(m, p), ObservedMap::is_seen(m, p));
                assert_eq!(m.is_unseen(p), m.index(p).is_some() && !m.is_seen(p));
                if let Some(i) = m.index(p) {
                    assert_eq!(MapView::pos(m, i), p);
                    assert_eq!(m.is_seen_at(i), m.mask()[i]);
                }
            }
        }
    }
}
