//! The two habits every layer of frontier-nav shares, in one place so that no layer keeps its
//! own copy (DESIGN.md's conventions):
//!
//! - [`mix_seed`]: every random stream besides the layout seeds is derived from a master seed
//!   by mixing (SplitMix64), never from the OS;
//! - [`write_atomic`] / [`write_atomic_with`]: every output is written to a temporary file
//!   beside its target, synced, then renamed over it, so an interrupted job never leaves a
//!   half-written file;
//! - [`fuzz`]: the seeded mutation fuzzing that every parser's tests use.
//!
//! No dependencies, so the light crates (world, mapping, tasks) and the learning crate can all
//! use it without pulling anything in.

#![warn(missing_docs)]

pub mod fuzz;

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// SplitMix64 of `a` and `b`: the seed of stream `b` of a run (or episode) with seed `a`, so
/// streams never overlap, are independent of the order they are used in, and none comes from
/// the OS.
///
/// ```
/// use fnav_base::mix_seed;
/// assert_eq!(mix_seed(1, 2), mix_seed(1, 2));
/// assert_ne!(mix_seed(1, 2), mix_seed(2, 1));
/// ```
pub fn mix_seed(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The temporary file beside `path` that [`write_atomic_with`] writes first:
/// `dir/.NAME.tmp-PID` (hidden, and unique per process so two jobs never share one).
pub fn tmp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (see [`write_atomic_with`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically: `write` fills a temporary file beside it (buffered by 1 MiB, so
/// streamed archives write in large blocks), which is then flushed, synced and renamed over
/// `path`. On any error the temporary file is removed and
/// `path` is left as it was.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let tmp = tmp_path(path);
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        write(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference SplitMix64 output (Vigna's splitmix64.c seeded with 0, first value).
    #[test]
    fn mix_seed_is_splitmix64() {
        assert_eq!(mix_seed(0, 0), 0xE220_A839_7B1D_CDAF);
        // Different streams of one seed and one stream of different seeds all differ.
        let mut seen: Vec<u64> = (0..64).map(|b| mix_seed(7, b)).collect();
        seen.extend((0..64).map(|a| mix_seed(a + 100, 3)));
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 128);
    }

    #[test]
    fn atomic_writes_replace_or_leave_the_target() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.bin");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        // A failing writer leaves the old content and no temporary file behind.
        let err = write_atomic_with(&p, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // A missing directory is an error, not a panic.
        assert!(write_atomic(&dir.path().join("no/such/dir/x"), b"x").is_err());
    }
}
