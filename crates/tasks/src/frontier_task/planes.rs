//! The map planes of a live observed map, kept up to date from its change journal
//! ([`ObservedMap::journal`]) instead of rewritten over the whole canvas at every decision:
//! what an explorer that reads the planes at every decision (`learned-frontier`) needs on
//! large maps, where the canvas is four times the world and a decision changes a few cells.

use fnav_mapping::ObservedMap;

use super::MAP_CHANNELS;
use super::features::{BLOCKED, CodeMap, TRAVERSABLE, write_planes};

/// The map planes of one observed map ([`super::write_map_planes`]'s layout and values), and
/// the cells rewritten at the last update (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct MapPlanes {
    planes: Vec<f32>,
    side: usize,
    /// The map history and journal length the planes reflect (history 0: none yet).
    history: u64,
    read: usize,
    /// The agent cell the agent plane marks.
    agent: Option<usize>,
    changed: Vec<u32>,
}

impl MapPlanes {
    /// Empty planes; the first update writes them whole.
    pub fn new() -> MapPlanes {
        MapPlanes::default()
    }

    /// Brings the planes up to date with `map`. Returns `false` when they were written whole
    /// (a new map, a reset or a new side: [`MapPlanes::changed`] is then meaningless), `true`
    /// when only the cells of [`MapPlanes::changed`] were rewritten: every cell whose planes
    /// can differ from the last update's is listed (a cell may be listed twice).
    pub fn update(&mut self, map: &ObservedMap) -> bool {
        let side = map.side();
        let n = side * side;
        self.changed.clear();
        if map.history() != self.history || side != self.side {
            self.planes.resize(MAP_CHANNELS * n, 0.0);
            write_planes(map, map.agent().pos, &mut self.planes);
            self.side = side;
            self.history = map.history();
            self.read = map.journal().len();
            self.agent = map.index(map.agent().pos);
            return false;
        }
        for &i in &map.journal()[self.read..] {
            let i = i as usize;
            let ch = match map.code(i) {
                TRAVERSABLE => 0,
                BLOCKED => 1,
                _ => 2,
            };
            for c in 0..3 {
                self.planes[c * n + i] = (c == ch) as u32 as f32;
            }
            self.changed.push(i as u32);
        }
        self.read = map.journal().len();
        let agent = map.index(map.agent().pos);
        if agent != self.agent {
            for (a, v) in [(self.agent, 0.0), (agent, 1.0)] {
                if let Some(i) = a {
                    self.planes[3 * n + i] = v;
                    self.changed.push(i as u32);
                }
            }
            self.agent = agent;
        }
        true
    }

    /// The planes (`MAP_CHANNELS * side * side` values, channel-major).
    pub fn planes(&self) -> &[f32] {
        &self.planes
    }

    /// The canvas side of the planes.
    pub fn side(&self) -> usize {
        self.side
    }

    /// The cells rewritten by the last [`MapPlanes::update`] that returned `true`.
    pub fn changed(&self) -> &[u32] {
        &self.changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frontier_task::write_map_planes;
    use fnav_mapping::Executor;
    use fnav_world::{Action, make};

    /// Updated at every step of random walks (doors toggled, resets, maps of two sizes), the
    /// planes equal a whole rewrite, and every cell that differs from the last update's planes
    /// is listed as changed.
    #[test]
    fn updated_planes_equal_a_rewrite_and_list_every_change() {
        let mut planes = MapPlanes::new();
        let mut rng = fnav_base::fuzz::Mix(0x2545_F491_4F6C_DD1D);
        let (mut incremental, mut toggles_seen) = (0u32, 0u32);
        for (id, seeds) in [
            ("MiniGrid-MultiRoom-N6-v0", 0..4u64),
            ("MiniGrid-FourRooms-v0", 10..12),
            ("MiniGrid-MultiRoom-N6-v0", 20..22),
        ] {
            let mut exec = Executor::new(make(id).unwrap(), 7).unwrap();
            for seed in seeds {
                exec.reset(seed);
                let mut last: Vec<f32> = Vec::new();
                for step in 0..300 {
                    let whole = !planes.update(exec.map());
                    assert_eq!(whole, step == 0, "{id} seed {seed} step {step}");
                    let n = exec.map().side() * exec.map().side();
                    let mut want = vec![0.0; MAP_CHANNELS * n];
                    write_map_planes(exec.map(), &mut want);
                    assert_eq!(planes.planes(), &want[..], "{id} seed {seed} step {step}");
                    if !whole {
                        incremental += 1;
                        for i in 0..n {
                            let differs =
                                (0..MAP_CHANNELS).any(|c| want[c * n + i] != last[c * n + i]);
                            if differs {
                                assert!(
                                    planes.changed().contains(&(i as u32)),
                                    "cell {i} unlisted"
                                );
                            }
                        }
                    }
                    last = want;
                    let a = Action::wander(rng.next_u64());
                    toggles_seen += exec.step(a).update.changed;
                }
            }
        }
        assert!(
            incremental > 1000 && toggles_seen > 0,
            "{incremental} {toggles_seen}"
        );
    }
}
