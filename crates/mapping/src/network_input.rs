//! The network input: a fixed, documented encoding of the observed map into caller-owned `f32`
//! buffers, in DESIGN.md's two frames.
//!
//! Channels (one-hot per cell, [`CHANNELS`] of them, channel-major):
//!
//! | channel | meaning |
//! |---|---|
//! | [`CH_FREE`] | seen and free (empty, floor, goal, open door) |
//! | [`CH_OBSTACLE`] | seen and never entered (wall, locked door, key, ball, box, lava) |
//! | [`CH_UNSEEN`] | never seen |
//! | [`CH_DOOR`] | closed unlocked door (traversable at one toggle) |
//! | [`CH_FRONTIER`] | frontier cell (also set in its free/door channel) |
//! | [`CH_AGENT`] | the agent's cell |
//!
//! Exactly one of the first four channels is 1 on every canvas cell; a window cell that falls
//! off the canvas has all channels 0. The heading is not a channel: in the `world` frame the
//! caller appends it (and the history) as scalars; in the `agent` frame it is implicit.
//!
//! Frames: `world` is the canvas as is, `[c][x][y]` (MiniGrid's `[x][y]`), `C * C` per channel.
//! `agent` is a `S x S` window (odd `S`) centred on the agent and rotated so that its first
//! index runs ahead and its second to the agent's right: window cell `[i][j]` shows canvas cell
//! `a + (i - S/2) * F + (j - S/2) * R`, with `F` the heading and `R = (-F.y, F.x)`. Heading right
//! (`F = +x`) gives exactly the world frame's `[x][y]` window, and the polar action's
//! `(r cos θ, r sin θ)` is `(i - S/2, j - S/2)`.

use fnav_world::Pos;

use crate::error::{Error, Result};
use crate::observed_map::{ObservedMap, canvas_index};
use crate::pose::Pose;
use crate::traversable::Passage;

/// Number of channels.
pub const CHANNELS: usize = 6;
/// Seen free cell.
pub const CH_FREE: usize = 0;
/// Seen obstacle.
pub const CH_OBSTACLE: usize = 1;
/// Unseen cell.
pub const CH_UNSEEN: usize = 2;
/// Closed door.
pub const CH_DOOR: usize = 3;
/// Frontier cell.
pub const CH_FRONTIER: usize = 4;
/// Agent cell.
pub const CH_AGENT: usize = 5;

/// The input frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Frame {
    /// The canvas as is (the paper's).
    World,
    /// A window centred on the agent, rotated to its heading.
    Agent,
}

/// The canvas cell that agent-frame window cell `[i][j]` of a side-`s` window shows.
#[inline]
pub fn agent_frame_cell(agent: Pose, s: usize, i: usize, j: usize) -> Pos {
    let h = (s / 2) as i32;
    let f = agent.dir.vec();
    let r = agent.dir.right_vec();
    let a = i as i32 - h;
    let b = j as i32 - h;
    Pos::new(
        agent.pos.x + a * f.x + b * r.x,
        agent.pos.y + a * f.y + b * r.y,
    )
}

/// Crops any per-cell canvas array (`[x][y]`, side `side`) into the agent frame: `out[i * s + j]`
/// = `src` at [`agent_frame_cell`], `fill` off the canvas. Used for the u8 canvas encoding, the
/// mask and the input channels alike.
pub fn crop_agent_frame<T: Copy>(
    src: &[T],
    side: usize,
    agent: Pose,
    s: usize,
    fill: T,
    out: &mut [T],
) -> Result<()> {
    if s.is_multiple_of(2) || out.len() < s * s || src.len() != side * side {
        return Err(Error::Size(format!(
            "agent frame: window {s} must be odd with {} output cells (got {}), source {} \
             cells for side {side}",
            s * s,
            out.len(),
            src.len()
        )));
    }
    for i in 0..s {
        for j in 0..s {
            let p = agent_frame_cell(agent, s, i, j);
            out[i * s + j] = canvas_index(side, p).map_or(fill, |k| src[k]);
        }
    }
    Ok(())
}

#[inline]
fn write_cell(map: &ObservedMap, p: Pos, plane: usize, k: usize, out: &mut [f32]) {
    let Some(i) = map.index(p) else { return };
    let ch = match map.passages()[i] {
        Passage::Unseen => CH_UNSEEN,
        Passage::Free => CH_FREE,
        Passage::Door => CH_DOOR,
        Passage::Blocked => CH_OBSTACLE,
    };
    out[ch * plane + k] = 1.0;
    if map.is_frontier(p) {
        out[CH_FRONTIER * plane + k] = 1.0;
    }
    if p == map.agent().pos {
        out[CH_AGENT * plane + k] = 1.0;
    }
}

/// Length of the input buffer for a frame (`CHANNELS * C * C` or `CHANNELS * S * S`).
pub fn input_len(map: &ObservedMap, frame: Frame, window: usize) -> usize {
    match frame {
        Frame::World => CHANNELS * map.side() * map.side(),
        Frame::Agent => CHANNELS * window * window,
    }
}

/// Writes the map into `out` in the given frame (`window` = agent-frame side `S`, odd; ignored
/// for the world frame). `out` must be exactly [`input_len`] long; it is overwritten.
pub fn write_input(map: &ObservedMap, frame: Frame, window: usize, out: &mut [f32]) -> Result<()> {
    let need = input_len(map, frame, window);
    if out.len() != need || (frame == Frame::Agent && window.is_multiple_of(2)) {
        return Err(Error::Size(format!(
            "network input ({frame:?}, window {window}) needs {need} floats and an odd window, got {}",
            out.len()
        )));
    }
    out.fill(0.0);
    match frame {
        Frame::World => {
            let c = map.side();
            let plane = c * c;
            for x in 0..c {
                for y in 0..c {
                    write_cell(map, Pos::new(x as i32, y as i32), plane, x * c + y, out);
                }
            }
        }
        Frame::Agent => {
            let plane = window * window;
            let a = map.agent();
            for i in 0..window {
                for j in 0..window {
                    write_cell(
                        map,
                        agent_frame_cell(a, window, i, j),
                        plane,
                        i * window + j,
                        out,
                    );
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::executor::Executor;
    use fnav_world::{Dir, make};

    /// The map after the first observation of FourRooms seed 100003.
    fn fourrooms_map() -> ObservedMap {
        let mut exec = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        exec.reset(100003);
        exec.map().clone()
    }

    #[test]
    fn world_frame_is_one_hot_and_marks_the_agent() {
        let m = fourrooms_map();
        let c = m.side();
        let mut buf = vec![0.0; input_len(&m, Frame::World, 0)];
        write_input(&m, Frame::World, 0, &mut buf).unwrap();
        for k in 0..c * c {
            let s: f32 = (0..4).map(|ch| buf[ch * c * c + k]).sum();
            assert_eq!(s, 1.0);
        }
        let a = m.agent().pos;
        let ka = a.x as usize * c + a.y as usize;
        assert_eq!(buf[CH_AGENT * c * c + ka], 1.0);
        assert_eq!(buf[(CH_AGENT * c * c)..].iter().sum::<f32>(), 1.0);
        assert_eq!(
            buf[CH_FRONTIER * c * c + ka],
            1.0,
            "start cell is a frontier"
        );
        assert!(write_input(&m, Frame::World, 0, &mut buf[1..]).is_err());
    }

    #[test]
    fn agent_frame_rows_run_ahead_and_columns_right() {
        let a = Pose::new(Pos::new(10, 10), Dir::Up);
        // One step ahead is (10, 9); one to the right of "up" is +x.
        assert_eq!(agent_frame_cell(a, 5, 3, 2), Pos::new(10, 9));
        assert_eq!(agent_frame_cell(a, 5, 2, 3), Pos::new(11, 10));
        assert_eq!(agent_frame_cell(a, 5, 2, 2), Pos::new(10, 10));
        // Heading right: the window is the world [x][y] window.
        let r = Pose::new(Pos::new(10, 10), Dir::Right);
        for i in 0..5 {
            for j in 0..5 {
                assert_eq!(
                    agent_frame_cell(r, 5, i, j),
                    Pos::new(8 + i as i32, 8 + j as i32)
                );
            }
        }
    }

    #[test]
    fn agent_frame_input_matches_cropped_world_input() {
        let m = fourrooms_map();
        let c = m.side();
        let s = 39;
        let mut world = vec![0.0; input_len(&m, Frame::World, 0)];
        write_input(&m, Frame::World, 0, &mut world).unwrap();
        let mut agent = vec![0.0; input_len(&m, Frame::Agent, s)];
        write_input(&m, Frame::Agent, s, &mut agent).unwrap();
        let mut crop = vec![0.0; s * s];
        for ch in 0..CHANNELS {
            crop_agent_frame(
                &world[ch * c * c..(ch + 1) * c * c],
                c,
                m.agent(),
                s,
                0.0,
                &mut crop,
            )
            .unwrap();
            assert_eq!(
                &agent[ch * s * s..(ch + 1) * s * s],
                &crop[..],
                "channel {ch}"
            );
        }
        let mid = (s / 2) * s + s / 2;
        assert_eq!(agent[CH_AGENT * s * s + mid], 1.0);
    }
}
