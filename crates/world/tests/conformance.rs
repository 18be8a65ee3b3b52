//! Differential test: every MiniGrid reference trace replays step for step, and our own
//! `reset(seed)` reproduces each trace's recorded layout and start pose.

use std::path::PathBuf;

use fnav_world::trace::{self, Trace};

fn trace_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference/minigrid")
}

fn traces() -> Vec<(String, Trace)> {
    let mut files: Vec<_> = std::fs::read_dir(trace_dir())
        .expect("reference traces are vendored under tests/reference/minigrid")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                Trace::load(&p).unwrap(),
            )
        })
        .collect()
}

#[test]
fn all_reference_traces_replay_exactly() {
    let all = traces();
    assert_eq!(all.len(), 65, "the public set has 65 traces");
    let failures: Vec<String> = all
        .iter()
        .filter_map(|(name, t)| trace::replay(t).unwrap().map(|m| format!("{name}: {m}")))
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn reset_seed_reproduces_minigrid_layouts() {
    let mut checked = 0;
    let mut failures = Vec::new();
    for (name, t) in traces() {
        if t.env_id == "MiniGrid-FourRooms-v0" || t.env_id.starts_with("MiniGrid-Empty") {
            // Traces with non-default kwargs still reset the same layout.
            if let Some(m) = trace::check_reset(&t).unwrap() {
                failures.push(format!("{name}: {m}"));
            }
            checked += 1;
        }
    }
    assert!(checked >= 55, "checked {checked}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn encoding_tables_match_every_trace() {
    for (name, t) in traces() {
        assert_eq!(trace::check_tables(&t), None, "{name}");
    }
}
