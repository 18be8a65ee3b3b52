//! `train frontier` end to end with tiny budgets (expert generation, imitation, PPO,
//! validation, resume), the trained weights under `eval global`'s paper protocol, and a bad
//! config's error naming the file and the key.
//!
//! The `smoke_*` test checks that the whole job runs, resumes and reports; its budget is far too
//! small to learn, so it says nothing about learning (learning is tested in the agents crate).

mod common;

use common::{Scratch, TINY_FRONTIER, assert_config_rejected, assert_files, jsonl, stderr};

#[test]
fn smoke_train_frontier_runs_resumes_and_evaluates() {
    let t = Scratch::new();
    t.write("tiny.toml", TINY_FRONTIER);
    let train = "train frontier --config tiny.toml --out run";
    let err = stderr(&t.run(train));
    assert!(err.contains("held-out top-1"), "{err}");
    assert_files(
        &t.join("run"),
        &[
            "config.toml",
            "expert/manifest.json",
            "imitation.jsonl",
            "imitation.safetensors",
            "metrics.jsonl",
            "last.safetensors",
            "best.safetensors",
        ],
    );
    let metrics = jsonl(&t.join("run/metrics.jsonl"));
    assert_eq!(metrics.len(), 2, "{metrics:?}");
    assert!(metrics[0]["eval/steps_mean"].as_f64().unwrap() > 0.0);

    // A second run into the same directory is refused; --resume with more steps continues.
    t.run_fail(train);
    let text = std::fs::read_to_string(t.join("run/config.toml")).unwrap();
    let text = text.replace("total_timesteps = 64", "total_timesteps = 96");
    t.write("run/config.toml", text);
    let err = stderr(&t.run("train frontier --resume --out run"));
    assert!(err.contains("imitation: done before"), "{err}");
    assert!(err.contains("resumed"), "{err}");
    let metrics = jsonl(&t.join("run/metrics.jsonl"));
    assert_eq!(metrics.len(), 3, "{metrics:?}");

    // The weights under the paper's protocol, through `eval global`.
    let v =
        t.run_json("eval global --policy run/best.safetensors --proposals 60 --seed 100000 --json");
    assert_eq!(v["proposals"], 60);
    assert!(v["episodes_covered"].as_u64().unwrap() >= 1, "{v}");

    // PPO from another policy's weights (`init`): imitation is skipped; a missing file fails
    // before the run folder is written.
    t.write(
        "init.toml",
        format!("init = \"run/best.safetensors\"\n{TINY_FRONTIER}"),
    );
    let err = stderr(&t.run("train frontier --config init.toml --out run2"));
    assert!(
        err.contains("PPO starts from run/best.safetensors"),
        "{err}"
    );
    assert!(!t.join("run2/imitation.safetensors").exists());
    // The weights do not depend on the number of candidate rows (the candidate MLP is shared
    // over them), so they start a task with other rows; another hidden width is refused.
    t.write(
        "init_k.toml",
        format!("init = \"run/best.safetensors\"\n{TINY_FRONTIER}")
            .replace("max_candidates = 8", "max_candidates = 3"),
    );
    let err = stderr(&t.run("train frontier --config init_k.toml --out run_k"));
    assert!(err.contains("PPO starts from"), "{err}");
    let k = jsonl(&t.join("run_k/metrics.jsonl"));
    assert!(k[0]["eval/steps_mean"].as_f64().unwrap() > 0.0, "{k:?}");
    t.write(
        "init_h.toml",
        format!("init = \"run/best.safetensors\"\n{TINY_FRONTIER}")
            .replace("hidden = 16", "hidden = 24"),
    );
    let err = stderr(&t.run_fail("train frontier --config init_h.toml --out run_h"));
    assert!(
        err.contains("run/best.safetensors") && err.contains("hidden 16"),
        "{err}"
    );
    // Rows that begin with the policy's own (16 features, then the candidate view) widen its
    // first layer; rows that do not (the tour features from a candidate-view policy) are
    // refused.
    let with = |key: &str| {
        format!("init = \"run/best.safetensors\"\n{TINY_FRONTIER}")
            .replace("[task]\n", &format!("[task]\n{key} = true\n"))
    };
    t.write("init_v.toml", with("candidate_view"));
    let err = stderr(&t.run("train frontier --config init_v.toml --out run_v"));
    assert!(err.contains("rows widened from 16 to 258"), "{err}");
    t.write(
        "init_t.toml",
        with("tour_features").replace("run/best", "run_v/best"),
    );
    let err = stderr(&t.run_fail("train frontier --config init_t.toml --out run_t"));
    assert!(err.contains("258 features"), "{err}");
    t.write(
        "noinit.toml",
        format!("init = \"nope.safetensors\"\n{TINY_FRONTIER}"),
    );
    let err = stderr(&t.run_fail("train frontier --config noinit.toml --out run3"));
    assert!(
        err.contains("nope.safetensors") && err.contains("no such file"),
        "{err}"
    );
    assert!(!t.join("run3").exists());
}

#[test]
fn bad_config_names_the_file_and_the_key() {
    let t = Scratch::new();
    assert_config_rejected(
        &t,
        "frontier",
        "bad.toml",
        "[imitation]\nepochz = 3\n",
        "epochz",
    );

    t.write("weights.safetensors", b"garbage");
    let o = t.run_fail("eval global --policy weights.safetensors --json");
    assert!(stderr(&o).contains("weights.safetensors"));
}

/// The improvement stage (`[improve]`) on a two-env mixture: it writes its data, log and
/// weights, the best weights explore as `learned-frontier`, and `--resume` with more
/// iterations continues from the saved iteration without relabelling the earlier data.
#[test]
fn smoke_improve_stage_runs_resumes_and_explores() {
    let t = Scratch::new();
    let cfg = r#"skip_ppo = true
[task]
max_candidates = 4
replan = "on-change"
[imitation]
epochs = 0
[improve]
iterations = 1
epochs = 1
[[improve.envs]]
env = "MiniGrid-FourRooms-v0"
episodes = 4
eval_episodes = 3
[[improve.envs]]
env = "FrontierNav-Maze-15x15-v0"
episodes = 2
label_prob = 0.5
eval_episodes = 2
[eval]
episodes = 4
"#;
    t.write("imp.toml", cfg);
    let err = stderr(&t.run("train frontier --config imp.toml --out run"));
    assert!(err.contains("improve iteration 1"), "{err}");
    assert_files(
        &t.join("run"),
        &[
            "improve.jsonl",
            "improve.safetensors",
            "improve_last.safetensors",
            "improve/00_MiniGrid_FourRooms_v0_iter0.npz",
            "improve/01_FrontierNav_Maze_15x15_v0_iter0.npz",
            "best.safetensors",
        ],
    );
    let log = jsonl(&t.join("run/improve.jsonl"));
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0]["validation"].as_array().unwrap().len(), 2);
    let data0 = std::fs::read(t.join("run/improve/00_MiniGrid_FourRooms_v0_iter0.npz")).unwrap();

    let text = std::fs::read_to_string(t.join("run/config.toml")).unwrap();
    t.write(
        "run/config.toml",
        text.replace("iterations = 1", "iterations = 2"),
    );
    let err = stderr(&t.run("train frontier --resume --out run"));
    assert!(err.contains("improve: resumed after iteration 1"), "{err}");
    assert!(err.contains("improve iteration 2"), "{err}");
    assert_eq!(jsonl(&t.join("run/improve.jsonl")).len(), 2);
    let again = std::fs::read(t.join("run/improve/00_MiniGrid_FourRooms_v0_iter0.npz")).unwrap();
    assert_eq!(data0, again);
    assert!(
        t.join("run/improve/00_MiniGrid_FourRooms_v0_iter1.npz")
            .is_file()
    );

    let v = t.run_json(
        "explore --explorer learned-frontier --global run/improve.safetensors --env FrontierNav-Maze-15x15-v0 --episodes 3 --seed 100000 --json",
    );
    assert_eq!(v["episodes"], 3);

    // From another policy's weights (`init`) imitation is skipped and the log names the stage
    // that starts; an env's own `horizon` is read from its mixture entry.
    let init = cfg.replace("label_prob = 0.5", "label_prob = 0.5\nhorizon = 20");
    t.write(
        "init.toml",
        format!("init = \"run/improve.safetensors\"\n{init}"),
    );
    let err = stderr(&t.run("train frontier --config init.toml --out run_init"));
    assert!(
        err.contains(
            "imitation: skipped, the improvement stage starts from run/improve.safetensors"
        ),
        "{err}"
    );
    let saved = std::fs::read_to_string(t.join("run_init/config.toml")).unwrap();
    assert!(saved.contains("horizon = 20"), "{saved}");

    // A bad mixture entry names the section and the env.
    t.write(
        "bad.toml",
        cfg.replace("FrontierNav-Maze-15x15-v0", "FrontierNav-Nope-v0"),
    );
    let err = stderr(&t.run_fail("train frontier --config bad.toml --out bad"));
    assert!(err.contains("envs[1]") && err.contains("Nope"), "{err}");
}
