//! The local task's submaps, in curriculum order: snapshots of the expert's observed map at its
//! decisions (and optionally each episode's final map), read from a dataset's shards or
//! generated on the fly by running the expert, ordered by known-area size (seen cells; ties by
//! seed, then decision).
//!
//! Tasks are drawn per submap and repeat with a seeded stream, so the same source config gives
//! the same tasks in any order of calls.

use std::path::Path;

use fnav_mapping::explorer::mix_seed;
use fnav_mapping::{Pose, PosePlanner};
use fnav_world::{Dir, Pos};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::expert::{EpisodeRecord, ExpertConfig, Manifest, collect_waves};
use crate::npz::NpzReader;
use crate::submap::{NavTask, Submap, SubmapOrigin};

/// Which snapshots become submaps.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SubmapConfig {
    /// Keep decisions whose index in the episode is a multiple of this (default: 1).
    pub decision_stride: u32,
    /// Also keep each episode's final map (default: true).
    pub include_final: bool,
    /// Drop submaps with fewer known traversable cells; at least 2, so a start and a distinct
    /// goal exist (default: 2).
    pub min_free_cells: u32,
    /// Keep at most this many submaps, taken in seed order before sorting; 0 keeps all. One
    /// FourRooms submap holds about 10 KB (default: 20000).
    pub max_submaps: usize,
    /// Seed of the start/goal streams (default: 0).
    pub seed: u64,
}

impl Default for SubmapConfig {
    fn default() -> Self {
        SubmapConfig {
            decision_stride: 1,
            include_final: true,
            min_free_cells: 2,
            max_submaps: 20000,
            seed: 0,
        }
    }
}

impl SubmapConfig {
    /// Checks every field, naming the field on failure.
    pub fn validate(&self) -> Result<()> {
        if self.decision_stride == 0 {
            return Err(Error::Config("decision_stride must be at least 1".into()));
        }
        if self.min_free_cells < 2 {
            return Err(Error::Config(format!(
                "min_free_cells = {} must be at least 2",
                self.min_free_cells
            )));
        }
        Ok(())
    }

    fn keeps(&self, s: &Submap) -> bool {
        s.free_cells() >= self.min_free_cells && s.pair_count() > 0
    }

    fn full(&self, n: usize) -> bool {
        self.max_submaps != 0 && n >= self.max_submaps
    }
}

/// Submaps in curriculum order (see the module docs).
#[derive(Clone, Debug)]
pub struct SubmapSource {
    submaps: Vec<Submap>,
    config: SubmapConfig,
}

impl SubmapSource {
    /// Orders `submaps` by known-area size (ties: seed, then decision, final maps last).
    pub fn from_submaps(mut submaps: Vec<Submap>, config: SubmapConfig) -> SubmapSource {
        submaps.sort_by_key(|s| {
            let o = s.origin();
            (s.known_cells(), o.seed, o.decision.unwrap_or(u32::MAX))
        });
        SubmapSource { submaps, config }
    }

    /// Reads the submaps of a dataset directory (its `manifest.json` and shards), one shard at
    /// a time.
    pub fn from_shards(dir: &Path, config: SubmapConfig) -> Result<SubmapSource> {
        config.validate()?;
        let manifest = Manifest::read(dir)?;
        let side = manifest.canvas_side;
        let mut out = Vec::new();
        'shards: for shard in &manifest.shards {
            let path = dir.join(&shard.file);
            let mut r = NpzReader::open(&path)?;
            let seeds = r.read::<u64>("episode_seed")?.data;
            let dec_episode = r.read::<i32>("decision_episode")?.data;
            let dec_index = r.read::<i32>("decision_index")?.data;
            let agent = r.read::<i16>("agent")?.data;
            let cells = r.read::<u8>("cells")?;
            let finals = if config.include_final {
                Some(r.read::<u8>("final_cells")?)
            } else {
                None
            };
            let bad = |m: &str| Error::Format(format!("{}: {m}", path.display()));
            if cells.shape != [dec_episode.len(), side, side, 3] {
                return Err(bad("cells shape does not match the manifest"));
            }
            let ep_offsets = r.read::<i64>("episode_decision_offset")?.data;
            for e in 0..seeds.len() {
                let (lo, hi) = (ep_offsets[e] as usize, ep_offsets[e + 1] as usize);
                for d in lo..hi {
                    if dec_episode[d] as usize != e {
                        return Err(bad("decision_episode disagrees with the offsets"));
                    }
                    let k = dec_index[d] as u32;
                    if !k.is_multiple_of(config.decision_stride) {
                        continue;
                    }
                    let a = &agent[d * 3..d * 3 + 3];
                    let origin = SubmapOrigin {
                        seed: seeds[e],
                        decision: Some(k),
                        agent: Some(Pose::new(
                            Pos::new(a[0] as i32, a[1] as i32),
                            Dir::from_index(a[2] as u8).map_err(|_| bad("agent heading"))?,
                        )),
                    };
                    let s = Submap::from_bytes(side, cells.row(d), origin)?;
                    if config.keeps(&s) {
                        out.push(s);
                        if config.full(out.len()) {
                            break 'shards;
                        }
                    }
                }
                if let Some(f) = &finals {
                    let origin = SubmapOrigin {
                        seed: seeds[e],
                        decision: None,
                        agent: None,
                    };
                    let s = Submap::from_bytes(side, f.row(e), origin)?;
                    if config.keeps(&s) {
                        out.push(s);
                        if config.full(out.len()) {
                            break 'shards;
                        }
                    }
                }
            }
        }
        Ok(SubmapSource::from_submaps(out, config))
    }

    /// Runs the expert `expert` describes (on the current rayon pool, no files) and keeps the
    /// submaps of its episodes. Deterministic for any thread count.
    pub fn generate(expert: &ExpertConfig, config: SubmapConfig) -> Result<SubmapSource> {
        config.validate()?;
        expert.validate()?;
        let mut out = Vec::new();
        let result = collect_waves(
            expert,
            &|_| {},
            |r| r,
            |recs| {
                for r in &recs {
                    for s in submaps_of(r, &config)? {
                        out.push(s);
                        if config.full(out.len()) {
                            return Err(Error::Config("enough submaps".into()));
                        }
                    }
                }
                Ok(())
            },
        );
        match result {
            Ok(()) => {}
            Err(_) if config.full(out.len()) => {}
            Err(e) => return Err(e),
        }
        Ok(SubmapSource::from_submaps(out, config))
    }

    /// Number of submaps.
    pub fn len(&self) -> usize {
        self.submaps.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.submaps.is_empty()
    }

    /// Submap `i` in curriculum order.
    pub fn get(&self, i: usize) -> &Submap {
        &self.submaps[i]
    }

    /// All submaps, curriculum order.
    pub fn submaps(&self) -> &[Submap] {
        &self.submaps
    }

    /// The config.
    pub fn config(&self) -> &SubmapConfig {
        &self.config
    }

    /// Task `repeat` on submap `i`: the same `(seed, i, repeat)` always gives the same task.
    pub fn task(&self, i: usize, repeat: u64, planner: &mut PosePlanner) -> NavTask {
        let mut rng =
            ChaCha8Rng::seed_from_u64(mix_seed(mix_seed(self.config.seed, i as u64), repeat));
        self.submaps[i]
            .sample_task(&mut rng, planner)
            .expect("kept submaps have a reachable pair")
    }

    /// The index range of the submaps whose known-area size lies in `lo..=hi`
    /// (for curriculum stages and size buckets).
    pub fn size_range(&self, lo: u32, hi: u32) -> std::ops::Range<usize> {
        let a = self.submaps.partition_point(|s| s.known_cells() < lo);
        let b = self.submaps.partition_point(|s| s.known_cells() <= hi);
        a..b.max(a)
    }
}

/// The submaps of one recorded episode that `config` keeps, in decision order (final map
/// last).
pub fn submaps_of(rec: &EpisodeRecord, config: &SubmapConfig) -> Result<Vec<Submap>> {
    let c = rec.side;
    let n = c * c * 3;
    let mut out = Vec::new();
    for k in 0..rec.decisions() {
        if !(k as u32).is_multiple_of(config.decision_stride) {
            continue;
        }
        let a = rec.agent[k];
        let origin = SubmapOrigin {
            seed: rec.seed,
            decision: Some(k as u32),
            agent: Some(Pose::new(
                Pos::new(a[0] as i32, a[1] as i32),
                Dir::ALL[a[2] as usize & 3],
            )),
        };
        let s = Submap::from_bytes(c, &rec.cells[k * n..(k + 1) * n], origin)?;
        if config.keeps(&s) {
            out.push(s);
        }
    }
    if config.include_final {
        let origin = SubmapOrigin {
            seed: rec.seed,
            decision: None,
            agent: None,
        };
        let s = Submap::from_bytes(c, &rec.final_cells, origin)?;
        if config.keeps(&s) {
            out.push(s);
        }
    }
    Ok(out)
}
