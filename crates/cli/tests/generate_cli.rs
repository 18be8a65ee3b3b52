//! `frontier-nav generate expert` end to end with a tiny budget, and its bad-input errors.

mod common;

use common::{Scratch, stderr, stdout};

#[test]
fn generate_expert_writes_a_dataset_and_refuses_bad_input() {
    let t = Scratch::new();
    let generate = |extra: &str| {
        format!("generate expert --episodes 8 --seed 7 --shard-size 3 --out expert {extra}")
    };
    let out = t.join("expert");
    let o = t.run(&generate("--threads 2"));
    let printed = stdout(&o);
    assert!(
        printed.contains("8 episodes") && printed.contains("3 shards"),
        "{printed}"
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
    let o = t.run_fail(&generate(""));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not empty"), "{}", stderr(&o));
    t.run(&generate("--force --threads 1"));
    assert_eq!(std::fs::read(out.join("shard-00001.npz")).unwrap(), first);

    // Zero episodes, and an output below a regular file.
    let o = t.run_fail("generate expert --episodes 0 --out zero");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("episodes must be at least 1"));
    t.write("a-file", b"");
    let o = t.run_fail("generate expert --episodes 1 --out a-file/below");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("cannot create"), "{}", stderr(&o));
}
