//! Whole-job tests of `train global`, `eval global` and `plot run` with tiny budgets.

use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(args: &[&str], dir: &Path) -> Output {
    let o = run(args, dir);
    assert!(o.status.success(), "{args:?} failed: {}", stderr(&o));
    o
}

fn json(o: &Output) -> serde_json::Value {
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.trim().lines().count(), 1, "one line of JSON: {out}");
    serde_json::from_str(out.trim()).expect("valid JSON")
}

/// Four updates of 4 envs x 32 proposals, validation every 2 updates on 200 proposals.
const TINY: &str = r#"
num_envs = 4
[task]
reward = "sparse"
[ppo]
total_timesteps = 512
num_steps = 32
num_minibatches = 2
update_epochs = 2
[eval]
every_updates = 2
proposals = 200
parallel = 4
[checkpoint]
every_updates = 2
"#;

fn steps(metrics: &Path) -> Vec<u64> {
    std::fs::read_to_string(metrics)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["global_step"].as_u64().unwrap()
        })
        .collect()
}

#[test]
fn train_writes_its_run_resumes_and_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("tiny.toml"), TINY).unwrap();
    ok(
        &[
            "train",
            "global",
            "--config",
            "tiny.toml",
            "--out",
            "run",
            "--seed",
            "3",
        ],
        d,
    );
    for f in [
        "metrics.jsonl",
        "last.safetensors",
        "best.safetensors",
        "best_policy.safetensors",
        "config.toml",
    ] {
        assert!(d.join("run").join(f).exists(), "{f} missing");
    }
    let first = steps(&d.join("run/metrics.jsonl"));
    assert_eq!(first, vec![128, 256, 384, 512]);
    let line: serde_json::Value = serde_json::from_str(
        std::fs::read_to_string(d.join("run/metrics.jsonl"))
            .unwrap()
            .lines()
            .nth(1)
            .unwrap(),
    )
    .unwrap();
    for k in [
        "charts/episodic_return",
        "charts/SPS",
        "losses/value_loss",
        "losses/policy_loss",
        "losses/entropy",
        "losses/approx_kl",
        "losses/clipfrac",
        "eval/episodes_covered",
    ] {
        assert!(line.get(k).is_some(), "missing {k}");
    }
    let saved = std::fs::read_to_string(d.join("run/config.toml")).unwrap();
    assert!(saved.contains("seed = 3"), "{saved}");

    // A second run into the same directory is refused; --resume continues it.
    let o = run(
        &["train", "global", "--config", "tiny.toml", "--out", "run"],
        d,
    );
    assert!(
        !o.status.success() && stderr(&o).contains("--resume"),
        "{}",
        stderr(&o)
    );
    ok(
        &[
            "train",
            "global",
            "--out",
            "run",
            "--resume",
            "--total-steps",
            "768",
        ],
        d,
    );
    let all = steps(&d.join("run/metrics.jsonl"));
    assert_eq!(&all[4..], &[640, 768], "{all:?}");

    // The checkpoint evaluates, in both modes, with the documented keys.
    // (the full checkpoint and the exported network alone)
    for (mode, file) in [
        ("deterministic", "run/best.safetensors"),
        ("sampled", "run/best_policy.safetensors"),
    ] {
        let v = json(&ok(
            &[
                "eval",
                "global",
                "--policy",
                file,
                "--proposals",
                "300",
                "--json",
                "--mode",
                mode,
            ],
            d,
        ));
        assert_eq!(v["mode"], mode);
        assert_eq!(v["proposals"], 300);
        assert!(v["episodes_covered"].as_u64().is_some());
    }

    // plot run draws the curves.
    ok(&["plot", "run", "run", "--out", "curves.png"], d);
    assert!(std::fs::metadata(d.join("curves.png")).unwrap().len() > 1000);
}

#[test]
fn bad_configs_and_checkpoints_fail_clearly_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bad.toml"), "[ppo]\nlerning_rate = 0.1\n").unwrap();
    let o = run(
        &["train", "global", "--config", "bad.toml", "--out", "run"],
        d,
    );
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains("bad.toml") && e.contains("lerning_rate"), "{e}");
    std::fs::write(d.join("range.toml"), "[task]\nr_max = 0.0\n").unwrap();
    let o = run(
        &["train", "global", "--config", "range.toml", "--out", "run"],
        d,
    );
    let e = stderr(&o);
    assert!(
        !o.status.success() && e.contains("range.toml") && e.contains("r_max"),
        "{e}"
    );
    assert!(
        !d.join("run").exists(),
        "nothing is written for a bad config"
    );

    std::fs::create_dir(d.join("broken")).unwrap();
    std::fs::write(d.join("broken/last.safetensors"), b"not a checkpoint").unwrap();
    std::fs::write(d.join("broken/config.toml"), TINY).unwrap();
    let o = run(&["train", "global", "--out", "broken", "--resume"], d);
    let e = stderr(&o);
    assert!(!o.status.success() && e.contains("last.safetensors"), "{e}");
    let o = run(
        &[
            "eval",
            "global",
            "--policy",
            "broken/last.safetensors",
            "--json",
        ],
        d,
    );
    assert!(!o.status.success() && stderr(&o).contains("last.safetensors"));
    assert!(o.stdout.is_empty());
}

#[test]
fn baselines_follow_the_protocol() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let nf = json(&ok(
        &[
            "eval",
            "global",
            "--policy",
            "nearest-frontier",
            "--proposals",
            "300",
            "--seed",
            "100000",
            "--json",
        ],
        d,
    ));
    for k in [
        "policy",
        "mode",
        "proposals",
        "episodes_covered",
        "mean_reward",
        "proposals_per_episode_mean",
        "used_per_episode_mean",
        "steps_per_episode_mean",
    ] {
        assert!(nf.get(k).is_some(), "missing {k}");
    }
    assert_eq!(nf.as_object().unwrap().len(), 8);
    let covered = nf["episodes_covered"].as_u64().unwrap();
    assert!(covered >= 10, "{nf}");
    let ppe = nf["proposals_per_episode_mean"].as_f64().unwrap();
    assert!(ppe * covered as f64 <= 300.0 && ppe < 30.0, "{nf}");
    assert!(nf["mean_reward"].as_f64().unwrap() > 0.95);

    let args = [
        "eval",
        "global",
        "--policy",
        "random",
        "--proposals",
        "600",
        "--json",
    ];
    let r1 = json(&ok(&args, d));
    let r2 = json(&ok(&args, d));
    assert_eq!(r1, r2, "seeded");
    assert!(r1["episodes_covered"].as_u64().unwrap() >= 1, "{r1}");
    let r = json(&ok(
        &[
            "eval",
            "global",
            "--policy",
            "untrained",
            "--proposals",
            "300",
            "--json",
            "--plots",
            "figs",
            "--hist-episodes",
            "3",
        ],
        d,
    ));
    assert_eq!(r["mode"], "deterministic");
    for f in ["fig6.png", "fig9.png", "results.json", "hist.json"] {
        assert!(d.join("figs").join(f).exists(), "{f}");
    }
}

/// An annealed log-std is what PPO trains with (the entropy is the Gaussian's at the scheduled
/// value), validation runs both modes, and the compact observation options train and evaluate.
#[test]
fn annealed_log_std_both_mode_validation_and_compact_observation() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = TINY
        .replace(
            "reward = \"sparse\"",
            "reward = \"dense\"\nframe = \"agent\"\ncells = \"signed\"\nwaste_streak = true",
        )
        .replace(
            "[eval]",
            "[net]\nlog_std_final = -2.0\n[eval]\nmode = \"both\"",
        );
    std::fs::write(d.join("anneal.toml"), cfg).unwrap();
    ok(
        &["train", "global", "--config", "anneal.toml", "--out", "run"],
        d,
    );
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(d.join("run/metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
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
    for k in [
        "eval/episodes_covered",
        "eval/deterministic/episodes_covered",
    ] {
        assert!(lines[1].get(k).is_some(), "missing {k} in {}", lines[1]);
    }
    for mode in ["deterministic", "sampled"] {
        let o = ok(
            &[
                "eval",
                "global",
                "--policy",
                "run/best.safetensors",
                "--proposals",
                "300",
                "--mode",
                mode,
                "--json",
            ],
            d,
        );
        assert_eq!(json(&o)["mode"], mode);
    }
}
