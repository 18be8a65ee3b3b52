//! Expert trajectories: nearest-frontier episodes written as `.npz` shards plus a manifest.
//!
//! Episode `i` of a dataset with seed `S` runs env seed `S + i` (DESIGN.md). Workers (the
//! current rayon pool) run episodes in parallel in waves; a writer thread appends them to the
//! current shard **in seed order** and writes every `shard_size` episodes as
//! `shard-NNNNN.npz`, so the bytes are the same for any thread count, and memory is bounded by
//! one shard plus two waves. Each shard is written to a temp file and renamed; `manifest.json`
//! (config, seeds, counts, shard list, schema) is written last, the same way, so a directory
//! with a manifest is complete.
//!
//! Per decision the shards hold the observed map (full MiniGrid encoding per canvas cell, whose
//! object channel is the canvas encoding), the mask, the agent's canvas pose, the chosen target
//! and reach pose, and every frontier cluster (ragged, with offsets: size, target, reach pose,
//! costs); per step the action and the decision it executes; per episode the final map. The
//! decision snapshots are the local task's submaps ([`crate::submap_source`]). Full array list:
//! [`SCHEMA`].

mod manifest;
mod record;
mod shard;

pub use manifest::{Counts, MANIFEST_FILE, Manifest, SeedRange};
pub use record::{Collector, EpisodeRecord, Recorder};
pub use shard::{
    ArraySpec, PackedEpisode, SCHEMA, ShardBuilder, ShardInfo, schema, shard_file_name,
};

use std::path::Path;
use std::sync::mpsc;

use fnav_mapping::{ExploreConfig, ExplorerKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::npz::Compression;

/// Settings of an expert dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExpertConfig {
    /// MiniGrid env id (default: MiniGrid-FourRooms-v0).
    pub env: String,
    /// Episodes to generate (default: 1000).
    pub episodes: u64,
    /// Env seed of the first episode; episode `i` uses `seed + i` (default: 0), except that
    /// below 100000 (training and validation data) seeds whose layout is held out for
    /// evaluation are skipped (`seeds::Seeds`).
    pub seed: u64,
    /// From evaluation seeds, keep only held-out layouts (maps never trained on; default:
    /// false).
    pub held_out_layouts: bool,
    /// Episodes per shard (default: 1000).
    pub shard_size: u64,
    /// Deflate level of the shard members, 0..=9; 0 stores them uncompressed (default: 1).
    pub compression_level: u32,
    /// The expert: explorer, replan rule, budget (default: nearest-frontier, on-change, 2000
    /// steps, no coverage curve).
    pub explore: ExploreConfig,
}

impl Default for ExpertConfig {
    fn default() -> Self {
        ExpertConfig {
            env: "MiniGrid-FourRooms-v0".into(),
            episodes: 1000,
            seed: 0,
            held_out_layouts: false,
            shard_size: 1000,
            compression_level: 1,
            explore: ExploreConfig {
                record_curve: false,
                ..ExploreConfig::default()
            },
        }
    }
}

impl ExpertConfig {
    /// Where the episodes' seeds come from.
    pub fn seeds(&self) -> crate::seeds::Seeds {
        crate::seeds::Seeds::new(self.seed, self.held_out_layouts)
    }

    /// Checks every field, naming the field on failure (the env id is checked by building it).
    pub fn validate(&self) -> Result<()> {
        if self.episodes == 0 {
            return Err(Error::Config("episodes must be at least 1".into()));
        }
        if self.shard_size == 0 {
            return Err(Error::Config("shard_size must be at least 1".into()));
        }
        if self.seed.checked_add(self.episodes).is_none() {
            return Err(Error::Config(format!(
                "seed {} + episodes {} overflows u64",
                self.seed, self.episodes
            )));
        }
        if self.compression_level > 9 {
            return Err(Error::Config(format!(
                "compression_level = {} must be in 0..=9",
                self.compression_level
            )));
        }
        if matches!(
            self.explore.explorer,
            ExplorerKind::RandomWalk | ExplorerKind::Oracle
        ) {
            return Err(Error::Config(format!(
                "explore.explorer = {} makes no frontier decisions to record",
                self.explore.explorer.name()
            )));
        }
        self.explore.validate()?;
        fnav_world::make(&self.env).map_err(fnav_mapping::Error::from)?;
        Ok(())
    }

    /// How shard members are compressed.
    pub fn compression(&self) -> Compression {
        match self.compression_level {
            0 => Compression::Stored,
            l => Compression::Deflate(l),
        }
    }

    /// Number of shards the dataset will have.
    pub fn shard_count(&self) -> u64 {
        self.episodes.div_ceil(self.shard_size)
    }
}

/// What [`generate`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ExpertSummary {
    /// Counts over the dataset.
    pub counts: Counts,
    /// Bytes written (shards and manifest).
    pub bytes: u64,
}

/// Makes `dir` ready for a dataset: creates it if missing; an existing non-empty directory is
/// refused unless `overwrite`, which removes a previous dataset's files (`manifest.json`,
/// `shard-*.npz`, temp files) and nothing else.
pub fn prepare_out_dir(dir: &Path, overwrite: bool) -> Result<()> {
    let out_err = |reason: String| Error::OutDir {
        path: dir.to_path_buf(),
        reason,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(out_err("exists and is not a directory".into()));
    }
    std::fs::create_dir_all(dir).map_err(|e| out_err(format!("cannot create it: {e}")))?;
    let entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| out_err(format!("cannot list it: {e}")))?
        .filter_map(|e| e.ok())
        .collect();
    if !entries.is_empty() {
        if !overwrite {
            return Err(out_err(format!(
                "is not empty ({} entries); pass --force to replace a previous dataset",
                entries.len()
            )));
        }
        for e in entries {
            let name = e.file_name().to_string_lossy().into_owned();
            let ours = name == MANIFEST_FILE
                || (name.starts_with("shard-") && name.ends_with(".npz"))
                || (name.starts_with('.') && name.ends_with(".tmp"));
            if ours {
                std::fs::remove_file(e.path()).map_err(|err| Error::io(e.path(), err))?;
            }
        }
    }
    // Fail now, not after minutes of work, if the directory is not writable.
    let probe = dir.join(".write-probe.tmp");
    std::fs::write(&probe, b"").map_err(|e| out_err(format!("is not writable: {e}")))?;
    std::fs::remove_file(&probe).map_err(|e| Error::io(&probe, e))?;
    Ok(())
}

/// Runs the expert on every episode of `config` in parallel on the current rayon pool, in
/// waves of `32 * threads` episodes, and hands each wave's records, in seed order, to `sink`
/// (which may stop the run by returning an error). Each record first goes through `prepare`,
/// in the worker. `progress` is called once per finished episode (from the workers).
pub fn collect_waves<T: Send>(
    config: &ExpertConfig,
    progress: &(dyn Fn(u64) + Sync),
    prepare: impl Fn(EpisodeRecord) -> T + Sync,
    mut sink: impl FnMut(Vec<T>) -> Result<()>,
) -> Result<()> {
    // Fails here (not in a worker) on a bad env or explorer.
    Collector::new(config)?;
    let layout = fnav_world::make(&config.env).map_err(|e| Error::Config(e.to_string()))?;
    let seeds = config
        .seeds()
        .first(&layout, config.episodes)
        .map_err(Error::Config)?;
    let wave = (rayon::current_num_threads() as u64 * 32).max(64);
    let mut lo = 0;
    while lo < config.episodes {
        let hi = (lo + wave).min(config.episodes);
        let recs: Vec<T> = (lo..hi)
            .into_par_iter()
            .map_init(
                || Collector::new(config).expect("config was validated"),
                |c, i| {
                    let r = prepare(c.run(seeds[i as usize]));
                    progress(1);
                    r
                },
            )
            .collect();
        sink(recs)?;
        lo = hi;
    }
    Ok(())
}

/// Generates the dataset `config` describes into `dir` (see the module docs) on the current
/// rayon pool; `overwrite` as in [`prepare_out_dir`]. `progress(n)` is called as episodes
/// finish.
pub fn generate(
    config: &ExpertConfig,
    dir: &Path,
    overwrite: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ExpertSummary> {
    config.validate()?;
    prepare_out_dir(dir, overwrite)?;
    let compression = config.compression();
    let shard_size = config.shard_size as usize;
    // Two waves in flight at most: the writer's queue bounds memory.
    let (tx, rx) = mpsc::sync_channel::<Vec<PackedEpisode>>(1);
    let writer_dir = dir.to_path_buf();
    let writer = std::thread::Builder::new()
        .name("expert-writer".into())
        .spawn(move || -> Result<Vec<ShardInfo>> {
            let mut shards = Vec::new();
            let mut builder = ShardBuilder::new();
            let flush = |b: &mut ShardBuilder, shards: &mut Vec<ShardInfo>| -> Result<()> {
                let path = writer_dir.join(shard_file_name(shards.len()));
                shards.push(b.write(&path, compression)?);
                Ok(())
            };
            for wave in rx {
                for rec in wave {
                    builder.push(rec);
                    if builder.len() == shard_size {
                        flush(&mut builder, &mut shards)?;
                    }
                }
            }
            if !builder.is_empty() {
                flush(&mut builder, &mut shards)?;
            }
            Ok(shards)
        })
        .map_err(|e| Error::io(dir, e))?;
    let pack = |r| PackedEpisode::new(r, compression);
    let sent = collect_waves(config, progress, pack, |recs| {
        // A send fails only when the writer stopped on an error, reported by join below.
        tx.send(recs)
            .map_err(|_| Error::Format("the shard writer stopped".into()))
    });
    drop(tx);
    let shards = writer
        .join()
        .map_err(|_| Error::Format("the shard writer panicked".into()))??;
    sent?;
    let layout = fnav_world::make(&config.env).map_err(fnav_mapping::Error::from)?;
    let manifest = Manifest::new(config, layout.as_ref(), shards);
    let manifest_bytes = manifest.write(dir)?;
    let bytes = manifest.shards.iter().map(|s| s.bytes).sum::<u64>() + manifest_bytes;
    Ok(ExpertSummary {
        counts: manifest.counts.clone(),
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_defaults_parse_and_validate() {
        let c = ExpertConfig::default();
        c.validate().unwrap();
        let s = serde_json::to_string(&c).unwrap();
        let back: ExpertConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(back, c);
        let partial: ExpertConfig = serde_json::from_str(r#"{"episodes": 8}"#).unwrap();
        assert_eq!(partial.shard_size, 1000);
        assert!(serde_json::from_str::<ExpertConfig>(r#"{"episode": 8}"#).is_err());
        for bad in [
            ExpertConfig {
                episodes: 0,
                ..c.clone()
            },
            ExpertConfig {
                shard_size: 0,
                ..c.clone()
            },
            ExpertConfig {
                seed: u64::MAX,
                ..c.clone()
            },
            ExpertConfig {
                compression_level: 10,
                ..c.clone()
            },
            ExpertConfig {
                env: "MiniGrid-Nope-v0".into(),
                ..c.clone()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        assert_eq!(
            ExpertConfig {
                episodes: 2001,
                ..c
            }
            .shard_count(),
            3
        );
    }

    #[test]
    fn out_dir_rules() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("new");
        prepare_out_dir(&d, false).unwrap();
        std::fs::write(d.join("shard-00000.npz"), b"x").unwrap();
        std::fs::write(d.join("notes.txt"), b"keep").unwrap();
        assert!(matches!(
            prepare_out_dir(&d, false),
            Err(Error::OutDir { .. })
        ));
        prepare_out_dir(&d, true).unwrap();
        assert!(!d.join("shard-00000.npz").exists());
        assert!(d.join("notes.txt").exists());
        let f = t.path().join("file");
        std::fs::write(&f, b"").unwrap();
        assert!(prepare_out_dir(&f, true).is_err());
        assert!(prepare_out_dir(&f.join("below"), false).is_err());
    }
}
