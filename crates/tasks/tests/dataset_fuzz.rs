//! Fuzzing the dataset readers: a real expert dataset (manifest and `.npz` shards, stored and
//! deflated) is mutated one file at a time (bytes flipped, set to 0x00/0xFF, cut short, a
//! block repeated or dropped; manifest fields replaced by edge values), and both readers of
//! datasets, [`ImitationSet::load`] (train frontier) and [`SubmapSource::from_shards`] (train
//! local), must return `Ok` or an error that names the file — never a panic, never an abort
//! from an allocation sized by a corrupt header. Set `FNAV_FUZZ_CASES` for more cases
//! (default 1000 per compression).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use fnav_base::fuzz::{Mix, cases, mutate_bytes};
use fnav_tasks::expert::{self, ExpertConfig, MANIFEST_FILE};
use fnav_tasks::frontier_task::{ImitationSet, RowLayout};
use fnav_tasks::{SubmapConfig, SubmapSource};

/// A JSON manifest with one number, string or list replaced by an edge value.
fn mutate_manifest(text: &str, m: &mut Mix) -> String {
    const EDGE: [&str; 10] = [
        "0",
        "-1",
        "18446744073709551615",
        "1e300",
        "null",
        "\"\"",
        "[]",
        "{}",
        "4294967296",
        "\"shard-99999.npz\"",
    ];
    let lines: Vec<&str> = text.lines().collect();
    let values: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(": "))
        .collect();
    if values.is_empty() {
        return text.to_string();
    }
    let i = values[m.below(values.len())];
    let (key, rest) = lines[i].split_once(": ").unwrap();
    let comma = if rest.trim_end().ends_with(',') {
        ","
    } else {
        ""
    };
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    out[i] = format!("{key}: {}{comma}", EDGE[m.below(EDGE.len())]);
    out.join("\n")
}

/// Runs both readers on `dir`; a panic fails the test, an error must name a file of `dir`.
/// Returns how many refused it.
fn check(dir: &Path, what: &str) -> usize {
    type Reader<'a> = (&'a str, Box<dyn Fn() -> fnav_tasks::Result<usize> + 'a>);
    let readers: [Reader; 2] = [
        (
            "ImitationSet::load",
            Box::new(|| ImitationSet::load(dir, 32, None, RowLayout::default()).map(|s| s.len)),
        ),
        (
            "SubmapSource::from_shards",
            Box::new(|| SubmapSource::from_shards(dir, SubmapConfig::default()).map(|s| s.len())),
        ),
    ];
    let mut errors = 0;
    for (name, read) in readers {
        match catch_unwind(AssertUnwindSafe(read)) {
            Err(_) => panic!("{name} panicked on {what}"),
            Ok(Err(e)) => {
                errors += 1;
                let msg = e.to_string();
                assert!(
                    msg.contains(&dir.display().to_string()),
                    "{what}: {name}'s error names no file: {msg}"
                );
            }
            Ok(Ok(_)) => {}
        }
    }
    errors
}

fn fuzz(compression_level: u32, seed: u64) {
    let t = tempfile::tempdir().unwrap();
    let good = t.path().join("good");
    let cfg = ExpertConfig {
        episodes: 4,
        shard_size: 2,
        seed: 100,
        compression_level,
        ..ExpertConfig::default()
    };
    expert::generate(&cfg, &good, false, &|_| {}).unwrap();
    assert_eq!(
        check(&good, "the intact dataset"),
        0,
        "the intact dataset loads"
    );
    let files: Vec<PathBuf> = {
        let mut v: Vec<_> = std::fs::read_dir(&good)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v
    };
    let originals: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
    let case_dir = t.path().join("case");
    std::fs::create_dir(&case_dir).unwrap();
    for (f, bytes) in files.iter().zip(&originals) {
        std::fs::write(case_dir.join(f.file_name().unwrap()), bytes).unwrap();
    }
    let mut m = Mix(seed);
    let mut errors = 0;
    let n = cases(1000);
    for case in 0..n {
        let k = m.below(files.len());
        let name = files[k].file_name().unwrap().to_string_lossy().into_owned();
        let target = case_dir.join(&name);
        let bytes = if name == MANIFEST_FILE && m.next_u64().is_multiple_of(2) {
            mutate_manifest(std::str::from_utf8(&originals[k]).unwrap(), &mut m).into_bytes()
        } else {
            let mut b = originals[k].clone();
            mutate_bytes(&mut b, &mut m);
            b
        };
        std::fs::write(&target, &bytes).unwrap();
        errors += check(&case_dir, &format!("case {case} ({name} mutated)"));
        std::fs::write(&target, &originals[k]).unwrap();
    }
    // Most mutations must be caught: a reader that ignores its input would pass the loop.
    assert!(
        errors as u64 > n / 2,
        "only {errors} errors over {n} mutated datasets (two readers each)"
    );
}

#[test]
fn mutated_stored_datasets_load_or_name_the_file() {
    fuzz(0, 1);
}

#[test]
fn mutated_deflated_datasets_load_or_name_the_file() {
    fuzz(1, 2);
}

/// The sizes readers allocate by are checked against each other first: a manifest claiming a
/// canvas side of 2^20 (a 1 TiB map buffer) or 2^40 decisions is an error naming it, not an
/// abort (found by the fuzzer at 20000 cases).
#[test]
fn manifests_with_impossible_sizes_are_refused_before_allocating() {
    let t = tempfile::tempdir().unwrap();
    let cfg = ExpertConfig {
        episodes: 2,
        shard_size: 2,
        seed: 100,
        ..ExpertConfig::default()
    };
    expert::generate(&cfg, t.path(), false, &|_| {}).unwrap();
    let path = t.path().join(MANIFEST_FILE);
    let good = std::fs::read_to_string(&path).unwrap();
    let value: serde_json::Value = serde_json::from_str(&good).unwrap();
    let edits: [(&str, serde_json::Value, &str); 4] = [
        ("/canvas_side", (1u64 << 20).into(), "canvas_side"),
        ("/world_size/0", 100_000u64.into(), "world_size"),
        ("/counts/decisions", (1u64 << 40).into(), "counts.decisions"),
        ("/counts/shards", 7u64.into(), "counts.shards"),
    ];
    for (pointer, v, field) in edits {
        let mut bad = value.clone();
        *bad.pointer_mut(pointer).unwrap() = v;
        std::fs::write(&path, serde_json::to_string(&bad).unwrap()).unwrap();
        for err in [
            ImitationSet::load(t.path(), 32, None, RowLayout::default())
                .map(|_| ())
                .unwrap_err(),
            SubmapSource::from_shards(t.path(), SubmapConfig::default())
                .map(|_| ())
                .unwrap_err(),
        ] {
            let msg = err.to_string();
            assert!(
                msg.contains(&path.display().to_string()) && msg.contains(field),
                "{pointer}: {msg}"
            );
        }
    }
}
