//! `frontier-nav train local` and `eval local` end to end with tiny budgets, and bad configs.
//!
//! The `smoke_*` tests check that whole jobs run, write their files, resume and report: their
//! budgets are far too small to learn, so they say nothing about learning (a random policy
//! passes their checks). Learning is tested in the learning and agents crates against measured
//! random baselines.

mod common;

use common::{
    Scratch, TINY_LOCAL, TINY_LOCAL_IMITATION, assert_config_rejected, assert_files, assert_keys,
    jsonl, stdout,
};

#[test]
fn smoke_train_then_eval_local_and_bad_configs() {
    let t = Scratch::new();
    t.write("tiny.toml", TINY_LOCAL);
    let train = "train local --config tiny.toml --out run";
    t.run(train);
    assert_files(
        &t.join("run"),
        &[
            "config.toml",
            "metrics.jsonl",
            "last.safetensors",
            "best.safetensors",
        ],
    );
    let first = &jsonl(&t.join("run/metrics.jsonl"))[0];
    assert_keys(
        first,
        &[
            "charts/SPS",
            "losses/approx_kl",
            "charts/curriculum_stage",
            "val/success_rate",
        ],
    );
    // A fresh run into the same directory is refused; resuming the finished run is accepted
    // and trains nothing more (the metrics log keeps its rows).
    t.run_fail(train);
    let rows = jsonl(&t.join("run/metrics.jsonl")).len();
    t.run(&format!("{train} --resume"));
    assert_eq!(jsonl(&t.join("run/metrics.jsonl")).len(), rows);
    // Rows written after the last checkpoint (a run killed between the two) and a torn last
    // line are dropped on resume, so the log has no duplicates: append a later update and half
    // a line, resume, and the log is the finished run's again.
    let log = t.join("run/metrics.jsonl");
    let before = std::fs::read_to_string(&log).unwrap();
    let mut later: serde_json::Value = jsonl(&log).last().unwrap().clone();
    later["update"] = serde_json::json!(999_999);
    std::fs::write(&log, format!("{before}{later}\n{{\"update\": 1, \"glo")).unwrap();
    t.run(&format!("{train} --resume"));
    assert_eq!(std::fs::read_to_string(&log).unwrap(), before);

    for policy in ["run/best.safetensors", "random"] {
        let v = t.run_json(&format!(
            "eval local --policy {policy} --episodes 20 --expert-episodes 2 --seed 100000 --json"
        ));
        assert_keys(
            &v,
            &[
                "policy",
                "episodes",
                "success_rate",
                "spl",
                "mean_return",
                "by_size",
                "by_side",
                "by_distance",
            ],
        );
        assert_eq!(v["episodes"], 20);
        let b = &v["by_size"][0];
        assert_keys(b, &["known_cells_max", "episodes", "success_rate", "spl"]);
        // FourRooms: canvas 40; every episode in exactly one distance bucket.
        assert_eq!(v["by_side"][0]["side"], 40);
        let n: u64 = v["by_distance"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b["episodes"].as_u64().unwrap())
            .sum();
        assert_eq!(n, 20);
    }
    // Another layout through --env (canvas side 2 * 25 + 2); the tiny world-frame policy reads
    // only its own 40x40 canvas, which the error says.
    let v = t.run_json(
        "eval local --policy random --env MiniGrid-MultiRoom-N6-v0 --episodes 8 \
         --expert-episodes 2 --seed 100000 --json",
    );
    assert_eq!(v["by_side"][0]["side"], 52);
    let e = t.run_fail(
        "eval local --policy run/best.safetensors --env MiniGrid-MultiRoom-N6-v0 --episodes 2",
    );
    let e = common::stderr(&e);
    assert!(e.contains("side 52") && e.contains("40x40"), "{e}");
    t.run_fail("eval local --policy random --env MiniGrid-Bogus-v0 --episodes 2");

    // A GIF of the policy.
    t.run(
        "eval local --policy random --episodes 2 --expert-episodes 1 --gif-episodes 2 \
         --gif local.gif",
    );
    assert!(std::fs::metadata(t.join("local.gif")).unwrap().len() > 100);

    // Bad configs: an unknown key and a bad value, both naming the file, non-zero exit.
    assert_config_rejected(
        &t,
        "local",
        "typo.toml",
        "[ppo]\nlearnin_rate = 1.0\n",
        "learnin_rate",
    );
    assert_config_rejected(&t, "local", "bad.toml", "[task]\ngamma = -1.0\n", "gamma");
}

/// The imitation phase then PPO: a session cut short by `--total-steps` resumes into the
/// rest of imitation and the PPO phase; the weights-only export loads in `eval local`.
#[test]
fn smoke_imitation_then_ppo_resumes_and_exports_weights() {
    let t = Scratch::new();
    t.write(
        "tiny_dagger.toml",
        format!("{TINY_LOCAL}{TINY_LOCAL_IMITATION}"),
    );
    let train = "train local --config tiny_dagger.toml --out run";
    let first = stdout(&t.run(&format!("{train} --total-steps 256")));
    assert!(first.contains("imitation: 256 frames"), "{first}");
    let second = stdout(&t.run(&format!("{train} --resume")));
    assert!(second.contains("512 imitation frames"), "{second}");
    let metrics = jsonl(&t.join("run/metrics.jsonl"));
    let phases: Vec<&str> = metrics
        .iter()
        .map(|v| v["charts/phase"].as_str().unwrap())
        .collect();
    assert_eq!(phases, ["imitation", "imitation", "ppo"], "{metrics:?}");
    assert_files(
        &t.join("run"),
        &[
            "best_policy.safetensors",
            "best_policy.toml",
            "best.safetensors",
        ],
    );
    let v = t.run_json(
        "eval local --policy run/best_policy.safetensors --episodes 4 --expert-episodes 1 --json",
    );
    assert_eq!(v["episodes"], 4);
}
