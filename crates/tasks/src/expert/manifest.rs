//! `manifest.json`: what a dataset directory holds, written last so its presence means the
//! dataset is complete.

use std::path::Path;

use fnav_mapping::ObservedMap;
use fnav_world::Layout;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::expert::ExpertConfig;
use crate::expert::shard::{ArraySpec, ShardInfo, schema};

/// The manifest's file name.
pub const MANIFEST_FILE: &str = "manifest.json";

/// The format tag of this dataset layout; readers refuse others.
pub const FORMAT: &str = "frontier-nav-expert/1";

/// Env seeds of the dataset: episode `i` uses the `i`-th seed from `first` that `layouts`
/// keeps (`first + i` for all layouts), `i < count`; each episode's own seed is in its shard.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SeedRange {
    /// The first candidate seed.
    pub first: u64,
    /// Number of episodes.
    pub count: u64,
    /// Which layouts the seeds keep (default, in older manifests: all).
    #[serde(default)]
    pub layouts: crate::seeds::Layouts,
}

/// Totals over all shards.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Episodes.
    pub episodes: u64,
    /// Episodes covered.
    pub covered: u64,
    /// Decisions (sub-goals, also the number of submaps).
    pub decisions: u64,
    /// Frontier clusters over all decisions.
    pub clusters: u64,
    /// Low-level steps.
    pub steps: u64,
    /// Shard files.
    pub shards: u64,
}

/// The dataset description (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The resolved config that produced the data.
    pub config: ExpertConfig,
    /// World `[width, height]`.
    pub world_size: [usize; 2],
    /// Canvas side `C = 2 * max(W, H) + 2`.
    pub canvas_side: usize,
    /// Env seeds.
    pub seeds: SeedRange,
    /// Totals.
    pub counts: Counts,
    /// Shards in seed order.
    pub shards: Vec<ShardInfo>,
    /// Dimension symbols of the schema's shapes.
    pub dims: std::collections::BTreeMap<String, String>,
    /// Every array of every shard.
    pub schema: Vec<ArraySpec>,
}

impl Manifest {
    /// The manifest of a dataset made by `config` on `layout` with these shards.
    pub fn new(config: &ExpertConfig, layout: &dyn Layout, shards: Vec<ShardInfo>) -> Manifest {
        let (w, h) = layout.size();
        let sum = |f: fn(&ShardInfo) -> u64| shards.iter().map(f).sum::<u64>();
        let counts = Counts {
            episodes: sum(|s| s.episodes),
            covered: sum(|s| s.covered),
            decisions: sum(|s| s.decisions),
            clusters: sum(|s| s.clusters),
            steps: sum(|s| s.steps),
            shards: shards.len() as u64,
        };
        let dims = [
            ("E", "episodes in the shard"),
            ("D", "decisions in the shard (one submap each)"),
            ("K", "frontier clusters over the shard's decisions"),
            ("T", "low-level steps in the shard"),
            ("C", "canvas side, 2 * max(W, H) + 2"),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        Manifest {
            format: FORMAT.into(),
            config: config.clone(),
            world_size: [w, h],
            canvas_side: ObservedMap::side_for(w, h),
            seeds: SeedRange {
                first: config.seed,
                count: config.episodes,
                layouts: config.seeds().filter(),
            },
            counts,
            shards,
            dims,
            schema: schema(),
        }
    }

    /// Writes `dir/manifest.json` atomically (temp file, then rename); returns its size.
    pub fn write(&self, dir: &Path) -> Result<u64> {
        let path = dir.join(MANIFEST_FILE);
        let mut text = serde_json::to_string_pretty(self).map_err(|e| Error::Json {
            path: path.clone(),
            source: e,
        })?;
        text.push('\n');
        fnav_base::write_atomic(&path, text.as_bytes()).map_err(|e| Error::io(&path, e))?;
        Ok(text.len() as u64)
    }

    /// Reads `dir/manifest.json`, checking its format tag.
    pub fn read(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| Error::Json {
            path: path.clone(),
            source: e,
        })?;
        if m.format != FORMAT {
            return Err(Error::Format(format!(
                "{}: format {:?}, expected {FORMAT:?}",
                path.display(),
                m.format
            )));
        }
        m.check()
            .map_err(|problem| Error::Format(format!("{}: {problem}", path.display())))?;
        Ok(m)
    }

    /// Checks what readers size their buffers by against each other, so that a corrupt
    /// manifest is an error and never an allocation of its own choosing: the world size is a
    /// legal grid (at most 1024 a side), the canvas side is the one it implies, and the counts
    /// are the sums over the listed shards.
    fn check(&self) -> std::result::Result<(), String> {
        let [w, h] = self.world_size;
        if w == 0 || h == 0 || w > 1024 || h > 1024 {
            return Err(format!("world_size {w}x{h} is not in 1..=1024 a side"));
        }
        let side = ObservedMap::side_for(w, h);
        if self.canvas_side != side {
            return Err(format!(
                "canvas_side {} does not match world_size {w}x{h} (expected {side})",
                self.canvas_side
            ));
        }
        let sum = |f: fn(&ShardInfo) -> u64| {
            self.shards
                .iter()
                .try_fold(0u64, |a, s| a.checked_add(f(s)))
        };
        let totals = [
            ("episodes", self.counts.episodes, sum(|s| s.episodes)),
            ("covered", self.counts.covered, sum(|s| s.covered)),
            ("decisions", self.counts.decisions, sum(|s| s.decisions)),
            ("clusters", self.counts.clusters, sum(|s| s.clusters)),
            ("steps", self.counts.steps, sum(|s| s.steps)),
            ("shards", self.counts.shards, Some(self.shards.len() as u64)),
        ];
        for (name, count, total) in totals {
            if Some(count) != total {
                return Err(format!(
                    "counts.{name} is {count} but the shards list {}",
                    total.map_or("more than 2^64".into(), |t| t.to_string())
                ));
            }
        }
        Ok(())
    }
}
