//! `frontier-nav generate expert` end to end with a tiny budget, and its bad-input errors.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
}

#[test]
fn generate_expert_writes_a_dataset_and_refuses_bad_input() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("expert");
    let args = |extra: &[&str]| {
        let mut c = bin();
        c.args([
            "generate",
            "expert",
            "--episodes",
            "8",
            "--seed",
            "7",
            "--shard-size",
            "3",
        ])
        .arg("--out")
        .arg(&out)
        .args(extra);
        c
    };
    let o = args(&["--threads", "2"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("8 episodes") && stdout.contains("3 shards"),
        "{stdout}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["counts"]["episodes"], 8);
    assert_eq!(m["seeds"]["first"], 7);
    assert_eq!(m["shards"].as_array().unwrap().len(), 3);
    for k in 0..3 {
        assert!(out.join(format!("shard-0000{k}.npz")).is_file());
    }
    let first = std::fs::read(out.join("shard-00001.npz")).unwrap();

    // An existing dataset is refused without --force, replaced (identically) with it.
    let o = args(&[]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("not empty"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = args(&["--force", "--threads", "1"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(out.join("shard-00001.npz")).unwrap(), first);

    // Zero episodes, and an output below a regular file.
    let o = bin()
        .args(["generate", "expert", "--episodes", "0", "--out"])
        .arg(t.path().join("zero"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("episodes must be at least 1"));
    let file = t.path().join("a-file");
    std::fs::write(&file, b"").unwrap();
    let o = bin()
        .args(["generate", "expert", "--episodes", "1", "--out"])
        .arg(file.join("below"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("cannot create"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
