//! Imitation data for the frontier-selection policy, rebuilt from a `generate expert`
//! directory.
//!
//! Every decision of the shards holds the observed map (MiniGrid encodings per canvas cell), the
//! agent's canvas pose, every cluster (size, target, reach pose and costs, in the order of
//! [`fnav_mapping::Frontiers::clusters`]) and the chosen cluster. That is all the features read,
//! so [`ImitationSet::load`] recomputes them with the live task's code path (the same
//! functions over cell codes) instead of replaying episodes; a test checks
//! [`ImitationSet::write_obs`] against the live [`super::FrontierTask`] decision for decision.
//!
//! Memory: per decision the map is kept as one byte per cell (0 unseen, 1 traversable,
//! 2 blocked) cropped to the seen bounding box (everything outside is unseen), plus the
//! candidates' feature rows (`count * CAND_FEATURES` f32) and a few indices.

use std::path::Path;

use fnav_mapping::{Passage, Pose};
use fnav_world::{Dir, Pos};

use super::features::{CandInfo, Codes, RowWriter, order_key};
use super::snapshots::Snapshots;
use super::{FrontierObsLayout, RowLayout};
use crate::error::{Error, Result};
use crate::expert::Manifest;
use crate::npz::{Array, Element, NpzReader};

/// Expert decisions as (observation, label) pairs, compact in memory (see the module docs).
#[derive(Clone, Debug)]
pub struct ImitationSet {
    /// The observation layout every decision is written in.
    pub layout: FrontierObsLayout,
    /// Number of decisions.
    pub len: usize,
    seeds: Vec<u64>,
    episode: Vec<u32>,
    label: Vec<u32>,
    snaps: Snapshots,
    dropped: usize,
}

/// The shard's arrays this reader needs, checked against each other.
struct Shard {
    seeds: Vec<u64>,
    ep_offset: Vec<i64>,
    dec_episode: Vec<i32>,
    agent: Vec<i16>,
    target: Vec<i16>,
    chosen: Vec<i32>,
    cluster_offset: Vec<i64>,
    cluster_size: Vec<i32>,
    cluster_target: Vec<i16>,
    cluster_reach: Vec<i16>,
    cluster_reach_cost: Vec<i32>,
    cells: Array<u8>,
}

impl Shard {
    fn read(path: &Path, side: usize) -> Result<Shard> {
        let mut r = NpzReader::open(path)?;
        let bad = |m: String| Error::Format(format!("{}: {m}", path.display()));
        fn get<T: Element>(
            r: &mut NpzReader<std::io::BufReader<std::fs::File>>,
            name: &str,
            tail: &[usize],
            path: &Path,
        ) -> Result<Array<T>> {
            let a = r.read::<T>(name)?;
            if a.shape.is_empty() || a.shape[1..] != *tail {
                return Err(Error::Format(format!(
                    "{}: array {name} has shape {:?}, expected [_, {tail:?}]",
                    path.display(),
                    a.shape
                )));
            }
            Ok(a)
        }
        let seeds = get::<u64>(&mut r, "episode_seed", &[], path)?;
        let ep_offset = get::<i64>(&mut r, "episode_decision_offset", &[], path)?;
        let dec_episode = get::<i32>(&mut r, "decision_episode", &[], path)?;
        let agent = get::<i16>(&mut r, "agent", &[3], path)?;
        let target = get::<i16>(&mut r, "target", &[2], path)?;
        let chosen = get::<i32>(&mut r, "chosen", &[], path)?;
        let cluster_offset = get::<i64>(&mut r, "cluster_offset", &[], path)?;
        let cluster_size = get::<i32>(&mut r, "cluster_size", &[], path)?;
        let cluster_target = get::<i16>(&mut r, "cluster_target", &[2], path)?;
        let cluster_reach = get::<i16>(&mut r, "cluster_reach", &[3], path)?;
        let cluster_reach_cost = get::<i32>(&mut r, "cluster_reach_cost", &[], path)?;
        let cells = get::<u8>(&mut r, "cells", &[side, side, 3], path)?;
        let (e, d, k) = (seeds.shape[0], dec_episode.shape[0], cluster_size.shape[0]);
        let lens = [
            ("episode_decision_offset", ep_offset.shape[0], e + 1),
            ("agent", agent.shape[0], d),
            ("target", target.shape[0], d),
            ("chosen", chosen.shape[0], d),
            ("cluster_offset", cluster_offset.shape[0], d + 1),
            ("cluster_target", cluster_target.shape[0], k),
            ("cluster_reach", cluster_reach.shape[0], k),
            ("cluster_reach_cost", cluster_reach_cost.shape[0], k),
            ("cells", cells.shape[0], d),
        ];
        for (name, got, want) in lens {
            if got != want {
                return Err(bad(format!("array {name} has {got} rows, expected {want}")));
            }
        }
        let monotone = |o: &[i64], end: usize| {
            o.first() == Some(&0)
                && o.windows(2).all(|w| w[0] <= w[1])
                && o.last() == Some(&(end as i64))
        };
        if !monotone(&ep_offset.data, d) {
            return Err(bad("episode_decision_offset is not 0..=D increasing".into()));
        }
        if !monotone(&cluster_offset.data, k) {
            return Err(bad("cluster_offset is not 0..=K increasing".into()));
        }
        Ok(Shard {
            seeds: seeds.data,
            ep_offset: ep_offset.data,
            dec_episode: dec_episode.data,
            agent: agent.data,
            target: target.data,
            chosen: chosen.data,
            cluster_offset: cluster_offset.data,
            cluster_size: cluster_size.data,
            cluster_target: cluster_target.data,
            cluster_reach: cluster_reach.data,
            cluster_reach_cost: cluster_reach_cost.data,
            cells,
        })
    }
}

/// The code of a MiniGrid encoding (object 0 = unseen, as the schema says).
#[inline]
fn code_of(enc: &[u8]) -> u8 {
    if enc[0] == 0 {
        super::features::UNSEEN
    } else if Passage::of_encoding([enc[0], enc[1], enc[2]]).traversable() {
        super::features::TRAVERSABLE
    } else {
        super::features::BLOCKED
    }
}

impl ImitationSet {
    /// Reads the decisions of the dataset in `dir` (`manifest.json` and its shards, in order),
    /// at most `max_decisions`, with `max_candidates` candidate rows. A decision whose chosen
    /// cluster is not among the kept candidates (possible only for experts other than
    /// nearest-frontier, with more clusters than rows) is skipped and counted in
    /// [`ImitationSet::dropped`]. The rows are of `rows` (the task's
    /// [`super::FrontierTaskConfig::row_layout`]). Errors name the file and the problem.
    pub fn load(
        dir: &Path,
        max_candidates: usize,
        max_decisions: Option<usize>,
        rows: RowLayout,
    ) -> Result<ImitationSet> {
        if max_candidates == 0 {
            return Err(Error::Config("max_candidates must be at least 1".into()));
        }
        let manifest = Manifest::read(dir)?;
        let side = manifest.canvas_side;
        let n = side * side;
        let limit = max_decisions.unwrap_or(usize::MAX);
        // A capacity hint only: the file's count is not trusted with an allocation.
        let hint = (manifest.counts.decisions as usize).min(limit).min(1 << 16);
        let stride = rows.width();
        let layout = FrontierObsLayout {
            side,
            max_candidates,
            cand_features: stride,
        };
        let mut writer = RowWriter::new(rows);
        let mut set = ImitationSet {
            layout,
            len: 0,
            seeds: Vec::new(),
            episode: Vec::with_capacity(hint),
            label: Vec::with_capacity(hint),
            snaps: Snapshots::new(layout),
            dropped: 0,
        };
        let mut codes = vec![0u8; n];
        let mut row_buf = vec![0f32; max_candidates * stride];
        let mut cands: Vec<(CandInfo, usize)> = Vec::new();
        'shards: for info in &manifest.shards {
            if set.len >= limit {
                break;
            }
            let path = dir.join(&info.file);
            let s = Shard::read(&path, side)?;
            let bad = |d: usize, m: String| {
                Error::Format(format!("{}: decision row {d}: {m}", path.display()))
            };
            let seed_base = set.seeds.len() as u32;
            set.seeds.extend_from_slice(&s.seeds);
            for e in 0..s.seeds.len() {
                let (lo, hi) = (s.ep_offset[e] as usize, s.ep_offset[e + 1] as usize);
                for d in lo..hi {
                    if set.len >= limit {
                        break 'shards;
                    }
                    if s.dec_episode[d] as usize != e {
                        return Err(bad(d, "decision_episode disagrees with the offsets".into()));
                    }
                    let on_canvas = |x: i16, y: i16| {
                        (0..side as i32).contains(&(x as i32))
                            && (0..side as i32).contains(&(y as i32))
                    };
                    let pose = |v: &[i16]| -> Option<Pose> {
                        let dir = Dir::from_index(u8::try_from(v[2]).ok()?).ok()?;
                        on_canvas(v[0], v[1])
                            .then(|| Pose::new(Pos::new(v[0] as i32, v[1] as i32), dir))
                    };
                    let agent = pose(&s.agent[d * 3..d * 3 + 3])
                        .ok_or_else(|| bad(d, "agent pose off the canvas".into()))?;
                    // The map as codes.
                    let row = s.cells.row(d);
                    for (i, c) in codes.iter_mut().enumerate() {
                        *c = code_of(&row[i * 3..i * 3 + 3]);
                    }
                    // The candidates, in the live order.
                    let (c0, c1) = (
                        s.cluster_offset[d] as usize,
                        s.cluster_offset[d + 1] as usize,
                    );
                    cands.clear();
                    let mut total = 0u32;
                    for r in c0..c1 {
                        total += s.cluster_size[r].max(0) as u32;
                        let t = &s.cluster_target[r * 2..r * 2 + 2];
                        let cost = s.cluster_reach_cost[r];
                        if cost < 0 || t[0] < 0 {
                            continue;
                        }
                        let reach = pose(&s.cluster_reach[r * 3..r * 3 + 3])
                            .ok_or_else(|| bad(d, format!("cluster row {r}: bad reach pose")))?;
                        if !on_canvas(t[0], t[1]) || s.cluster_size[r] <= 0 {
                            return Err(bad(d, format!("cluster row {r}: bad target or size")));
                        }
                        let c = CandInfo {
                            size: s.cluster_size[r] as u32,
                            target: Pos::new(t[0] as i32, t[1] as i32),
                            reach,
                            reach_cost: cost as u32,
                        };
                        cands.push((c, r - c0));
                    }
                    cands.sort_unstable_by_key(|(c, k)| order_key(c, *k));
                    let reachable = cands.len();
                    cands.truncate(max_candidates);
                    let chosen = s.chosen[d];
                    if chosen < 0 || chosen as usize >= c1 - c0 {
                        return Err(bad(d, format!("chosen = {chosen} is not a cluster of it")));
                    }
                    let ct = &s.cluster_target[(c0 + chosen as usize) * 2..][..2];
                    if ct != &s.target[d * 2..d * 2 + 2] {
                        return Err(bad(
                            d,
                            "the chosen cluster's target is not the target".into(),
                        ));
                    }
                    let Some(label) = cands.iter().position(|&(_, k)| k == chosen as usize) else {
                        set.dropped += 1;
                        continue;
                    };
                    let count = cands.len();
                    let map = Codes {
                        side,
                        codes: &codes,
                    };
                    let cands = &cands;
                    writer.write(
                        &map,
                        agent,
                        total,
                        reachable,
                        count,
                        |k| cands[k].0,
                        &mut row_buf,
                    );
                    set.snaps.push(&map, agent.pos, &row_buf[..count * stride]);
                    set.label.push(label as u32);
                    set.episode.push(seed_base + e as u32);
                    set.len += 1;
                }
            }
        }
        set.snaps.shrink_to_fit();
        Ok(set)
    }

    /// The candidate index the expert chose at decision `i`.
    pub fn label(&self, i: usize) -> u32 {
        self.label[i]
    }

    /// The env seed of decision `i`'s episode (for held-out splits by episode).
    pub fn episode(&self, i: usize) -> u64 {
        self.seeds[self.episode[i] as usize]
    }

    /// Candidates of decision `i`.
    pub fn count(&self, i: usize) -> usize {
        self.snaps.count(i)
    }

    /// Decisions skipped because the chosen cluster was not among the kept candidates.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// Bytes of heap the set holds (capacities), for memory reports.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.seeds.capacity() * size_of::<u64>()
            + self.episode.capacity() * size_of::<u32>()
            + self.label.capacity() * size_of::<u32>()
            + self.snaps.heap_bytes()
    }

    /// Writes decision `i`'s observation and mask exactly as the live
    /// [`super::write_map_planes`] and [`super::write_candidates`] did at that decision.
    ///
    /// # Panics
    /// If `i >= len` or the buffers are shorter than the layout says.
    pub fn write_obs(&self, i: usize, obs: &mut [f32], mask: &mut [bool]) {
        self.snaps.write_obs(i, obs, mask)
    }
}
