//! One `.npz` shard: episodes concatenated in seed order, with offsets, and the schema that
//! names every array.
//!
//! Dimensions: `E` episodes in the shard, `D` decisions, `K` clusters (over all decisions),
//! `T` low-level steps, `C` the canvas side. Map arrays are `[x][y]` (MiniGrid's
//! `grid.encode()` order): `cells[d, x, y]` is the encoding of canvas cell `(x, y)`. Row indices
//! stored in one array (`step_decision`, `decision_episode`, offsets) are rows of this shard.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::expert::record::EpisodeRecord;
use crate::npz::{Compression, NpzWriter, Piece};

/// One array of the schema.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArraySpec {
    /// Array name in the `.npz` (`name.npy` inside).
    pub name: String,
    /// numpy dtype string.
    pub dtype: String,
    /// Shape in the dimension symbols `E`, `D`, `K`, `T`, `C` (`E+1`: offsets).
    pub shape: Vec<String>,
    /// What it holds.
    pub meaning: String,
}

/// `(name, dtype, shape, meaning)` of every shard array, in the order they are written.
pub const SCHEMA: &[(&str, &str, &[&str], &str)] = &[
    (
        "episode_seed",
        "<u8",
        &["E"],
        "env seed of the episode (S + i)",
    ),
    (
        "episode_decision_offset",
        "<i8",
        &["E+1"],
        "decision rows of episode e are episode_decision_offset[e]..episode_decision_offset[e+1]",
    ),
    (
        "episode_step_offset",
        "<i8",
        &["E+1"],
        "step rows of episode e are episode_step_offset[e]..episode_step_offset[e+1]",
    ),
    (
        "episode_covered",
        "|u1",
        &["E"],
        "1 if coverage reached the threshold within the budget",
    ),
    (
        "episode_stuck",
        "|u1",
        &["E"],
        "1 if it ended because no reachable frontier was left",
    ),
    ("episode_steps", "<i4", &["E"], "low-level steps taken"),
    (
        "episode_reachable",
        "<i4",
        &["E"],
        "reachable cells of the true map",
    ),
    ("episode_coverage", "<f4", &["E"], "final coverage fraction"),
    (
        "episode_start",
        "<i2",
        &["E", "3"],
        "world start pose [x, y, heading]; canvas cell c is world cell c - C/2 + start",
    ),
    (
        "final_cells",
        "|u1",
        &["E", "C", "C", "3"],
        "observed map after the last step: MiniGrid [object, colour, state] per canvas cell [x][y], 0 = unseen",
    ),
    (
        "final_mask",
        "|u1",
        &["E", "C", "C"],
        "observed-area mask after the last step (1 = seen)",
    ),
    (
        "decision_episode",
        "<i4",
        &["D"],
        "episode row of the decision",
    ),
    (
        "decision_index",
        "<i4",
        &["D"],
        "decision index within its episode (0-based)",
    ),
    (
        "decision_step",
        "<i4",
        &["D"],
        "low-level steps taken before the decision",
    ),
    (
        "cells",
        "|u1",
        &["D", "C", "C", "3"],
        "observed map at the decision (the submap): MiniGrid [object, colour, state] per canvas cell [x][y]; cells[..., 0] is the canvas encoding (object index, 0 = unseen)",
    ),
    (
        "mask",
        "|u1",
        &["D", "C", "C"],
        "observed-area mask M_t at the decision (1 = seen; equals cells[..., 0] != 0)",
    ),
    (
        "known_cells",
        "<i4",
        &["D"],
        "seen canvas cells at the decision (mask.sum(), the curriculum's known-area size)",
    ),
    (
        "agent",
        "<i2",
        &["D", "3"],
        "agent canvas pose [x, y, heading] (heading: 0 = +x, 1 = +y, 2 = -x, 3 = -y)",
    ),
    (
        "target",
        "<i2",
        &["D", "2"],
        "chosen frontier target cell (canvas [x, y])",
    ),
    (
        "reach",
        "<i2",
        &["D", "3"],
        "pose the plan goes to: on the target facing an unseen neighbour",
    ),
    (
        "chosen",
        "<i4",
        &["D"],
        "index of the chosen cluster among the decision's clusters (row cluster_offset[d] + chosen[d])",
    ),
    (
        "plan_length",
        "<i4",
        &["D"],
        "actions in the planned path (the reach cost)",
    ),
    (
        "cluster_offset",
        "<i8",
        &["D+1"],
        "cluster rows of decision d are cluster_offset[d]..cluster_offset[d+1]",
    ),
    (
        "cluster_size",
        "<i4",
        &["K"],
        "frontier cells in the 8-connected cluster",
    ),
    (
        "cluster_target",
        "<i2",
        &["K", "2"],
        "cluster target cell (cheapest by pose-space cost), [-1, -1] if unreachable",
    ),
    (
        "cluster_target_cost",
        "<i4",
        &["K"],
        "pose-space cost to the target cell, -1 if unreachable",
    ),
    (
        "cluster_reach",
        "<i2",
        &["K", "3"],
        "reach pose of the cluster, [-1, -1, -1] if unreachable",
    ),
    (
        "cluster_reach_cost",
        "<i4",
        &["K"],
        "pose-space cost to the reach pose, -1 if unreachable",
    ),
    (
        "action",
        "|u1",
        &["T"],
        "MiniGrid action index (0 left, 1 right, 2 forward, 5 toggle)",
    ),
    (
        "step_decision",
        "<i4",
        &["T"],
        "decision row the step executes",
    ),
    (
        "step_agent",
        "<i2",
        &["T", "3"],
        "agent canvas pose after the step",
    ),
    ("step_coverage", "<f4", &["T"], "coverage after the step"),
    (
        "step_newly_seen",
        "<u2",
        &["T"],
        "canvas cells first seen by the step's observation",
    ),
];

/// The schema as manifest entries.
pub fn schema() -> Vec<ArraySpec> {
    SCHEMA
        .iter()
        .map(|(name, dtype, shape, meaning)| ArraySpec {
            name: name.to_string(),
            dtype: dtype.to_string(),
            shape: shape.iter().map(|s| s.to_string()).collect(),
            meaning: meaning.to_string(),
        })
        .collect()
}

/// What a written shard holds.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// File name inside the dataset directory.
    pub file: String,
    /// Env seed of its first episode.
    pub first_seed: u64,
    /// Episodes.
    pub episodes: u64,
    /// Decisions.
    pub decisions: u64,
    /// Clusters over all decisions.
    pub clusters: u64,
    /// Low-level steps.
    pub steps: u64,
    /// Episodes covered.
    pub covered: u64,
    /// File size in bytes.
    pub bytes: u64,
}

/// The file name of shard `k`.
pub fn shard_file_name(k: usize) -> String {
    format!("shard-{k:05}.npz")
}

/// An episode ready for a shard: its big map arrays compressed into [`Piece`]s (done by the
/// workers, in parallel), the small per-decision and per-step arrays kept as they are. A shard
/// in the making therefore holds compressed maps only.
#[derive(Clone, Debug)]
pub struct PackedEpisode {
    rec: EpisodeRecord,
    cells: Piece,
    mask: Piece,
    final_cells: Piece,
    final_mask: Piece,
}

impl PackedEpisode {
    /// Compresses `rec`'s map arrays with `compression` (the shard writer's).
    pub fn new(mut rec: EpisodeRecord, compression: Compression) -> PackedEpisode {
        let take = |v: &mut Vec<u8>| Piece::new(&std::mem::take(v), compression);
        PackedEpisode {
            cells: take(&mut rec.cells),
            mask: take(&mut rec.mask),
            final_cells: take(&mut rec.final_cells),
            final_mask: take(&mut rec.final_mask),
            rec,
        }
    }

    /// The record without its map arrays.
    pub fn record(&self) -> &EpisodeRecord {
        &self.rec
    }
}

/// Accumulates episodes (in the order given) until written as one shard.
#[derive(Debug, Default)]
pub struct ShardBuilder {
    side: usize,
    episodes: Vec<PackedEpisode>,
}

impl ShardBuilder {
    /// An empty shard.
    pub fn new() -> ShardBuilder {
        ShardBuilder::default()
    }

    /// Episodes held.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Whether it holds no episode.
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    /// Appends an episode (all episodes of a shard share one canvas side).
    pub fn push(&mut self, ep: PackedEpisode) {
        if self.episodes.is_empty() {
            self.side = ep.rec.side;
        }
        debug_assert_eq!(ep.rec.side, self.side);
        self.episodes.push(ep);
    }

    /// Writes the shard to `path` atomically (a temp file beside it, then a rename) and
    /// empties the builder.
    pub fn write(&mut self, path: &Path, compression: Compression) -> Result<ShardInfo> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        // The task error of a failed write (an I/O error travels as itself).
        let mut failure: Option<Error> = None;
        let mut written: Option<ShardInfo> = None;
        fnav_base::write_atomic_with(path, |file| {
            let mut w = NpzWriter::new(file, compression);
            let done = self
                .write_arrays(&mut w)
                .and_then(|info| w.finish().map(|_| info));
            match done {
                Ok(info) => {
                    written = Some(info);
                    Ok(())
                }
                Err(Error::Io { source, .. }) => Err(source),
                Err(e) => {
                    failure = Some(e);
                    Err(std::io::Error::other("shard not written"))
                }
            }
        })
        .map_err(|e| failure.take().unwrap_or_else(|| Error::io(path, e)))?;
        let info = written.ok_or_else(|| Error::Format("shard not written".into()))?;
        let bytes = std::fs::metadata(path)
            .map_err(|e| Error::io(path, e))?
            .len();
        self.episodes.clear();
        Ok(ShardInfo {
            file: name,
            bytes,
            ..info
        })
    }

    fn write_arrays<W: std::io::Write>(&self, w: &mut NpzWriter<W>) -> Result<ShardInfo> {
        let packed = &self.episodes;
        let eps: Vec<&EpisodeRecord> = packed.iter().map(|p| &p.rec).collect();
        let eps = &eps[..];
        let e = eps.len();
        let c = self.side;
        let d: usize = eps.iter().map(|r| r.decisions()).sum();
        let k: usize = eps.iter().map(|r| r.clusters()).sum();
        let t: usize = eps.iter().map(|r| r.action.len()).sum();
        // Each array is gathered just before it is written, so only one copy is alive at a time.
        fn cat<T: Copy, F: Fn(&EpisodeRecord) -> &[T]>(eps: &[&EpisodeRecord], f: F) -> Vec<T> {
            let mut out = Vec::with_capacity(eps.iter().map(|r| f(r).len()).sum());
            for r in eps {
                out.extend_from_slice(f(r));
            }
            out
        }
        // The big map arrays are concatenated from the workers' compressed pieces.
        let pieces = |f: fn(&PackedEpisode) -> &Piece| packed.iter().map(f).collect::<Vec<_>>();
        fn offsets(eps: &[&EpisodeRecord], n: impl Fn(&EpisodeRecord) -> usize) -> Vec<i64> {
            let mut o = Vec::with_capacity(eps.len() + 1);
            o.push(0i64);
            for r in eps {
                o.push(o.last().unwrap() + n(r) as i64);
            }
            o
        }
        let per =
            |f: &dyn Fn(&EpisodeRecord) -> i32| eps.iter().map(|r| f(r)).collect::<Vec<i32>>();
        let flat2 = |v: Vec<[i16; 2]>| v.into_iter().flatten().collect::<Vec<i16>>();
        let flat3 = |v: Vec<[i16; 3]>| v.into_iter().flatten().collect::<Vec<i16>>();

        w.add(
            "episode_seed",
            &[e],
            &eps.iter().map(|r| r.seed).collect::<Vec<_>>(),
        )?;
        w.add(
            "episode_decision_offset",
            &[e + 1],
            &offsets(eps, |r| r.decisions()),
        )?;
        w.add(
            "episode_step_offset",
            &[e + 1],
            &offsets(eps, |r| r.action.len()),
        )?;
        w.add(
            "episode_covered",
            &[e],
            &eps.iter().map(|r| r.covered as u8).collect::<Vec<_>>(),
        )?;
        w.add(
            "episode_stuck",
            &[e],
            &eps.iter().map(|r| r.stuck as u8).collect::<Vec<_>>(),
        )?;
        w.add("episode_steps", &[e], &per(&|r| r.steps as i32))?;
        w.add("episode_reachable", &[e], &per(&|r| r.reachable as i32))?;
        w.add(
            "episode_coverage",
            &[e],
            &eps.iter().map(|r| r.coverage).collect::<Vec<_>>(),
        )?;
        w.add(
            "episode_start",
            &[e, 3],
            &eps.iter().flat_map(|r| r.start).collect::<Vec<_>>(),
        )?;
        w.add_pieces::<u8>("final_cells", &[e, c, c, 3], &pieces(|p| &p.final_cells))?;
        w.add_pieces::<u8>("final_mask", &[e, c, c], &pieces(|p| &p.final_mask))?;
        let mut dec_episode = Vec::with_capacity(d);
        let mut dec_index = Vec::with_capacity(d);
        for (i, r) in eps.iter().enumerate() {
            for j in 0..r.decisions() {
                dec_episode.push(i as i32);
                dec_index.push(j as i32);
            }
        }
        w.add("decision_episode", &[d], &dec_episode)?;
        w.add("decision_index", &[d], &dec_index)?;
        w.add("decision_step", &[d], &cat(eps, |r| &r.decision_step))?;
        w.add_pieces::<u8>("cells", &[d, c, c, 3], &pieces(|p| &p.cells))?;
        w.add_pieces::<u8>("mask", &[d, c, c], &pieces(|p| &p.mask))?;
        w.add("known_cells", &[d], &cat(eps, |r| &r.known_cells))?;
        w.add("agent", &[d, 3], &flat3(cat(eps, |r| &r.agent)))?;
        w.add("target", &[d, 2], &flat2(cat(eps, |r| &r.target)))?;
        w.add("reach", &[d, 3], &flat3(cat(eps, |r| &r.reach)))?;
        w.add("chosen", &[d], &cat(eps, |r| &r.chosen))?;
        w.add("plan_length", &[d], &cat(eps, |r| &r.plan_length))?;
        let mut cluster_offset = Vec::with_capacity(d + 1);
        cluster_offset.push(0i64);
        for r in eps {
            for &n in &r.cluster_count {
                cluster_offset.push(cluster_offset.last().unwrap() + n as i64);
            }
        }
        w.add("cluster_offset", &[d + 1], &cluster_offset)?;
        w.add("cluster_size", &[k], &cat(eps, |r| &r.cluster_size))?;
        w.add(
            "cluster_target",
            &[k, 2],
            &flat2(cat(eps, |r| &r.cluster_target)),
        )?;
        w.add(
            "cluster_target_cost",
            &[k],
            &cat(eps, |r| &r.cluster_target_cost),
        )?;
        w.add(
            "cluster_reach",
            &[k, 3],
            &flat3(cat(eps, |r| &r.cluster_reach)),
        )?;
        w.add(
            "cluster_reach_cost",
            &[k],
            &cat(eps, |r| &r.cluster_reach_cost),
        )?;
        w.add("action", &[t], &cat(eps, |r| &r.action))?;
        let mut step_decision = Vec::with_capacity(t);
        let mut base = 0i32;
        for r in eps {
            step_decision.extend(
                r.step_decision
                    .iter()
                    .map(|&k| if k < 0 { -1 } else { base + k }),
            );
            base += r.decisions() as i32;
        }
        w.add("step_decision", &[t], &step_decision)?;
        w.add("step_agent", &[t, 3], &flat3(cat(eps, |r| &r.step_agent)))?;
        w.add("step_coverage", &[t], &cat(eps, |r| &r.step_coverage))?;
        w.add("step_newly_seen", &[t], &cat(eps, |r| &r.step_newly_seen))?;
        Ok(ShardInfo {
            file: String::new(),
            first_seed: eps.first().map_or(0, |r| r.seed),
            episodes: e as u64,
            decisions: d as u64,
            clusters: k as u64,
            steps: t as u64,
            covered: eps.iter().filter(|r| r.covered).count() as u64,
            bytes: 0,
        })
    }
}
