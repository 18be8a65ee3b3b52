//! The README's two commands, `cargo test --release` and `cargo run --release -- demo`, must
//! share one build of the dependencies. Cargo unifies features per build, so a feature that
//! only a dev-dependency turns on (criterion and proptest turn on `std` in either, bitflags and
//! regex) makes `cargo run` compile that crate again without it, and with it rayon, burn and
//! every crate above them: 404 s of a clean-clone CI run before the pins in the CLI's
//! Cargo.toml. This test asks cargo for both feature sets and compares them.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `package version -> features` as `cargo tree` resolves them for the default members, with
/// the given dependency kinds.
fn resolved_features(edges: &str) -> BTreeMap<String, BTreeSet<String>> {
    let workspace = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let out = Command::new(env!("CARGO"))
        .current_dir(workspace)
        .args([
            "tree",
            "--offline",
            "--locked",
            "--prefix",
            "none",
            "-e",
            edges,
        ])
        .args(["-f", "{p}|{f}"])
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        let Some((package, features)) = line.split_once('|') else {
            continue;
        };
        // "name vX.Y.Z (path or proc-macro)" -> "name vX.Y.Z"; a repeated subtree ends in "(*)".
        let key: String = package
            .split_whitespace()
            .take(2)
            .collect::<Vec<_>>()
            .join(" ");
        let features = features.trim_end_matches(" (*)");
        let set = map.entry(key).or_default();
        set.extend(
            features
                .split(',')
                .filter(|f| !f.is_empty())
                .map(str::to_owned),
        );
    }
    map
}

#[test]
fn cargo_run_after_cargo_test_reuses_its_build() {
    let run = resolved_features("normal,build");
    let test = resolved_features("normal,build,dev");
    assert!(
        run.len() > 100,
        "cargo tree listed only {} packages",
        run.len()
    );
    let differing: Vec<String> = run
        .iter()
        .filter_map(|(package, features)| {
            let with_dev = test.get(package)?;
            (with_dev != features).then(|| {
                let extra: Vec<&String> = with_dev.difference(features).collect();
                format!("{package}: dev-dependencies add {extra:?}")
            })
        })
        .collect();
    assert!(
        differing.is_empty(),
        "`cargo run` would rebuild these (pin the features in crates/cli/Cargo.toml):\n{}",
        differing.join("\n")
    );
}
