//! Whole-job tests of `train global`, `eval global` and `plot run` with tiny budgets.
//!
//! The `smoke_*` tests check that whole jobs run, write their files, resume and report: their
//! budgets are far too small to learn, so they say nothing about learning (a random policy
//! passes their checks). Learning is tested in the learning and agents crates against measured
//! random baselines.

mod common;

use common::{
    Scratch, TINY_GLOBAL, assert_config_rejected, assert_files, assert_keys, json, jsonl, stderr,
};

/// The `global_step` of every metrics row of the run in `run/`.
fn steps(t: &Scratch) -> Vec<u64> {
    jsonl(&t.join("run/metrics.jsonl"))
        .iter()
        .map(|v| v["global_step"].as_u64().unwrap())
        .collect()
}

#[test]
fn smoke_train_global_writes_its_run_resumes_and_evaluates() {
    let t = Scratch::new();
    t.write("tiny.toml", TINY_GLOBAL);
    t.run("train global --config tiny.toml --out run --seed 3");
    assert_files(
        &t.join("run"),
        &[
            "metrics.jsonl",
            "last.safetensors",
            "best.safetensors",
            "best_policy.safetensors",
            "config.toml",
        ],
    );
    assert_eq!(steps(&t), vec![128, 256, 384, 512]);
    let line = &jsonl(&t.join("run/metrics.jsonl"))[1];
    assert_keys(
        line,
        &[
            "charts/episodic_return",
            "charts/SPS",
            "losses/value_loss",
            "losses/policy_loss",
            "losses/entropy",
            "losses/approx_kl",
            "losses/clipfrac",
            "eval/episodes_covered",
        ],
    );
    let saved = std::fs::read_to_string(t.join("run/config.toml")).unwrap();
    assert!(saved.contains("seed = 3"), "{saved}");

    // A second run into the same directory is refused; --resume continues it.
    let o = t.run_fail("train global --config tiny.toml --out run");
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    t.run("train global --out run --resume --total-steps 768");
    let all = steps(&t);
    assert_eq!(&all[4..], &[640, 768], "{all:?}");

    // The checkpoint evaluates, in both modes, with the documented keys.
    // (the full checkpoint and the exported network alone)
    for (mode, file) in [
        ("deterministic", "run/best.safetensors"),
        ("sampled", "run/best_policy.safetensors"),
    ] {
        let v = t.run_json(&format!(
            "eval global --policy {file} --proposals 300 --json --mode {mode}"
        ));
        assert_eq!(v["mode"], mode);
        assert_eq!(v["proposals"], 300);
        assert!(v["episodes_covered"].as_u64().is_some());
    }

    // plot run draws the curves.
    t.run("plot run run --out curves.png");
    assert!(std::fs::metadata(t.join("curves.png")).unwrap().len() > 1000);
}

#[test]
fn bad_configs_and_checkpoints_fail_clearly_and_write_nothing() {
    let t = Scratch::new();
    assert_config_rejected(
        &t,
        "global",
        "bad.toml",
        "[ppo]\nlerning_rate = 0.1\n",
        "lerning_rate",
    );
    assert_config_rejected(&t, "global", "range.toml", "[task]\nr_max = 0.0\n", "r_max");

    std::fs::create_dir(t.join("broken")).unwrap();
    t.write("broken/last.safetensors", b"not a checkpoint");
    t.write("broken/config.toml", TINY_GLOBAL);
    let e = stderr(&t.run_fail("train global --out broken --resume"));
    assert!(e.contains("last.safetensors"), "{e}");
    let o = t.run_fail("eval global --policy broken/last.safetensors --json");
    assert!(stderr(&o).contains("last.safetensors"));
    assert!(o.stdout.is_empty());
}

#[test]
fn baselines_follow_the_protocol() {
    let t = Scratch::new();
    let nf =
        t.run_json("eval global --policy nearest-frontier --proposals 300 --seed 100000 --json");
    assert_keys(
        &nf,
        &[
            "policy",
            "mode",
            "proposals",
            "episodes_covered",
            "mean_reward",
            "proposals_per_episode_mean",
            "used_per_episode_mean",
            "steps_per_episode_mean",
        ],
    );
    assert_eq!(nf.as_object().unwrap().len(), 8);
    let covered = nf["episodes_covered"].as_u64().unwrap();
    assert!(covered >= 10, "{nf}");
    let ppe = nf["proposals_per_episode_mean"].as_f64().unwrap();
    assert!(ppe * covered as f64 <= 300.0 && ppe < 30.0, "{nf}");
    assert!(nf["mean_reward"].as_f64().unwrap() > 0.95);

    let random = "eval global --policy random --proposals 600 --json";
    let r1 = t.run_json(random);
    let r2 = t.run_json(random);
    assert_eq!(r1, r2, "seeded");
    assert!(r1["episodes_covered"].as_u64().unwrap() >= 1, "{r1}");
    let r = t.run_json(
        "eval global --policy untrained --proposals 300 --json --plots figs --hist-episodes 3",
    );
    assert_eq!(r["mode"], "deterministic");
    assert_files(
        &t.join("figs"),
        &["fig6.png", "fig9.png", "results.json", "hist.json"],
    );
}

/// An annealed log-std is what PPO trains with (the entropy is the Gaussian's at the scheduled
/// value), validation runs both modes, and the compact observation options train and evaluate.
#[test]
fn annealed_log_std_both_mode_validation_and_compact_observation() {
    let t = Scratch::new();
    // The tiny config has no [task] or [net] table (a second one would not parse).
    assert!(TINY_GLOBAL.contains("\n[eval]\n"), "{TINY_GLOBAL}");
    let cfg = TINY_GLOBAL.replace(
        "\n[eval]\n",
        "\n[task]\nreward = \"dense\"\nframe = \"agent\"\ncells = \"signed\"\nwaste_streak = true\n\
         [net]\nlog_std_final = -2.0\n[eval]\nmode = \"both\"\n",
    );
    t.write("anneal.toml", cfg);
    t.run("train global --config anneal.toml --out run");
    let lines = jsonl(&t.join("run/metrics.jsonl"));
    let log_std: Vec<f64> = lines
        .iter()
        .map(|l| l["charts/log_std"].as_f64().unwrap())
        .collect();
    let want = [0.0, -2.0 / 3.0, -4.0 / 3.0, -2.0];
    for (got, want) in log_std.iter().zip(want) {
        assert!((got - want).abs() < 1e-6, "{log_std:?}");
    }
    // Entropy of a 2-d Gaussian with log-std s in both dimensions: 2 (0.5 ln(2 pi e) + s).
    let h = |s: f64| 2.0 * (0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln() + s);
    for (l, s) in lines.iter().zip(want) {
        let e = l["losses/entropy"].as_f64().unwrap();
        assert!((e - h(s)).abs() < 1e-4, "entropy {e}, want {}", h(s));
    }
    assert_keys(
        &lines[1],
        &[
            "eval/episodes_covered",
            "eval/deterministic/episodes_covered",
        ],
    );
    for mode in ["deterministic", "sampled"] {
        let o = t.run(&format!(
            "eval global --policy run/best.safetensors --proposals 300 --mode {mode} --json"
        ));
        assert_eq!(json(&o)["mode"], mode);
    }
}

/// A protocol run that covers nothing reports its means over covered episodes as null, not 0
/// (issue 16).
#[test]
fn means_over_no_covered_episode_are_null() {
    let t = Scratch::new();
    let v = t.run_json("eval global --policy nearest-frontier --proposals 1 --json");
    assert_eq!(v["episodes_covered"], 0, "{v}");
    for k in [
        "mean_reward",
        "proposals_per_episode_mean",
        "used_per_episode_mean",
        "steps_per_episode_mean",
    ] {
        assert!(v[k].is_null(), "{k}: {v}");
    }
    let v = t.run_json("eval global --policy nearest-frontier --proposals 100 --json");
    assert!(v["mean_reward"].as_f64().unwrap() > 0.5, "{v}");
}

/// Clear errors for the cases issue 16 lists under "unclear errors" and "a typo creates
/// folders": a seed TOML cannot hold, a negative threshold, a policy of the wrong kind, an
/// absolute `[data] dir` that holds nothing, a bad `--expert` that must not block the retry.
#[test]
fn unclear_errors_are_clear() {
    let t = Scratch::new();
    t.write("tiny.toml", TINY_GLOBAL);
    let err = stderr(
        &t.run_fail("train global --config tiny.toml --out run --seed 18446744073709551615"),
    );
    assert!(err.contains("seed") && err.contains("TOML"), "{err}");
    assert!(!t.join("run").exists(), "a refused run writes nothing");
    let err = stderr(&t.run_fail("explore --threshold -0.1 --episodes 1"));
    assert!(err.contains("--threshold -0.1 must be in (0, 1]"), "{err}");
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let local = assets.join("local_policy.safetensors");
    let polar = assets.join("global_sparse.safetensors");
    let mut c = t.cmd_path("eval global --proposals 10 --policy", &local, "--json");
    let err = stderr(&common::run_fail(&mut c));
    assert!(err.contains("`train local` policy"), "{err}");
    let mut c = t.cmd_path(
        "eval local --episodes 2 --expert-episodes 1 --policy",
        &polar,
        "--json",
    );
    let err = stderr(&common::run_fail(&mut c));
    assert!(err.contains("`train global` policy"), "{err}");
    // train frontier: a bad --expert fails before the run folder is written.
    std::fs::create_dir(t.join("emptydir")).unwrap();
    t.write("frontier.toml", common::TINY_FRONTIER);
    let err =
        stderr(&t.run_fail("train frontier --config frontier.toml --expert emptydir --out r"));
    assert!(err.contains("--expert"), "{err}");
    assert!(!t.join("r/config.toml").exists());
    // An absolute [data] dir that holds no dataset is refused, nothing is created there.
    let elsewhere = t.join("typo/expert");
    t.write(
        "abs.toml",
        format!("{}\n", common::TINY_FRONTIER).replacen(
            "[data]",
            &format!("[data]\ndir = {:?}", elsewhere.display().to_string()),
            1,
        ),
    );
    let err = stderr(&t.run_fail("train frontier --config abs.toml --out r2"));
    assert!(err.contains("[data] dir"), "{err}");
    assert!(!elsewhere.exists());
}

/// `kill -9` in the middle of `train global`, then `--resume`: the same metrics (one line per
/// update, equal but for the wall-clock fields) and the same final files, bit for bit, as the
/// run that was never interrupted (issue 16's principle; `crates/agents/tests/resume_exact.rs`
/// holds the same at the trainer level without a process).
#[test]
fn a_run_killed_with_sigkill_resumes_exactly() {
    let t = Scratch::new();
    // 16 updates of 4 envs x 32 proposals, a checkpoint after every update.
    let config = TINY_GLOBAL
        .replace("total_timesteps = 512", "total_timesteps = 2048")
        .replace(
            "[checkpoint]\nevery_updates = 2",
            "[checkpoint]\nevery_updates = 1",
        );
    assert!(config.contains("total_timesteps = 2048") && config.contains("every_updates = 1"));
    t.write("tiny.toml", &config);
    t.run("train global --config tiny.toml --out straight --seed 5");
    let rows = |dir: &str| -> Vec<serde_json::Value> {
        jsonl(&t.join(dir).join("metrics.jsonl"))
            .into_iter()
            .map(|mut v| {
                // Wall-clock fields differ between any two runs.
                v.as_object_mut().unwrap().retain(|k, _| {
                    !(k.ends_with("SPS") || k.starts_with("perf/") || k.ends_with("seconds"))
                });
                v
            })
            .collect()
    };
    let straight = rows("straight");
    assert_eq!(straight.len(), 16);

    let mut child = t
        .cmd("train global --config tiny.toml --out killed --seed 5")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let metrics = t.join("killed/metrics.jsonl");
    let lines = || {
        std::fs::read_to_string(&metrics)
            .map(|s| s.lines().count())
            .unwrap_or(0)
    };
    while lines() < 3 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let at_kill = lines();
    assert!(
        at_kill < 16,
        "killed after its last update ({at_kill} lines)"
    );

    t.run("train global --out killed --resume");
    let resumed = rows("killed");
    assert_eq!(resumed.len(), straight.len(), "one line per update");
    for (a, b) in straight.iter().zip(&resumed) {
        assert_eq!(a, b, "killed at {at_kill} lines");
    }
    for file in [
        "last.safetensors",
        "best.safetensors",
        "best_policy.safetensors",
    ] {
        let a = std::fs::read(t.join("straight").join(file)).unwrap();
        let b = std::fs::read(t.join("killed").join(file)).unwrap();
        assert!(a == b, "{file} differs after the kill at {at_kill} lines");
    }
}
