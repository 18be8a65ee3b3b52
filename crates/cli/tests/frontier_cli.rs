//! `train frontier` end to end with tiny budgets (expert generation, imitation, PPO,
//! validation, resume), the trained weights under `eval global`'s paper protocol, and a bad
//! config's error naming the file and the key.

use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
}

const TINY: &str = r#"
num_envs = 2
[task]
max_candidates = 8
[net]
conv_channels = [8, 8]
hidden = 16
[data]
episodes = 12
[imitation]
epochs = 2
batch_size = 32
[ppo]
total_timesteps = 64
num_steps = 16
num_minibatches = 2
update_epochs = 1
[eval]
episodes = 4
parallel = 4
every_updates = 1
[checkpoint]
every_updates = 1
"#;

#[test]
fn tiny_train_frontier_runs_resumes_and_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = dir.path().join("run");
    let o = cli()
        .args(["train", "frontier", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("held-out top-1"), "{err}");
    for f in [
        "config.toml",
        "expert/manifest.json",
        "imitation.jsonl",
        "imitation.safetensors",
        "metrics.jsonl",
        "last.safetensors",
        "best.safetensors",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 2, "{lines}");
    let first: serde_json::Value = serde_json::from_str(lines.lines().next().unwrap()).unwrap();
    assert!(first["eval/steps_mean"].as_f64().unwrap() > 0.0);

    // A second run into the same directory is refused; --resume with more steps continues.
    let again = cli()
        .args(["train", "frontier", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!again.status.success());
    let text = std::fs::read_to_string(out.join("config.toml")).unwrap();
    let text = text.replace("total_timesteps = 64", "total_timesteps = 96");
    std::fs::write(out.join("config.toml"), text).unwrap();
    let o = cli()
        .args(["train", "frontier", "--resume", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("imitation: done before"), "{err}");
    assert!(err.contains("resumed"), "{err}");
    let lines = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 3, "{lines}");

    // The weights under the paper's protocol, through `eval global`.
    let o = cli()
        .args(["eval", "global", "--policy"])
        .arg(out.join("best.safetensors"))
        .args(["--proposals", "60", "--seed", "100000", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["proposals"], 60);
    assert!(v["episodes_covered"].as_u64().unwrap() >= 1, "{v}");
}

#[test]
fn bad_config_names_the_file_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[imitation]\nepochz = 3\n").unwrap();
    let o = cli()
        .args(["train", "frontier", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.path().join("run"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml") && err.contains("epochz"), "{err}");
    assert!(!dir.path().join("run").exists());

    let corrupt = dir.path().join("weights.safetensors");
    std::fs::write(&corrupt, b"garbage").unwrap();
    let o = cli()
        .args(["eval", "global", "--policy"])
        .arg(&corrupt)
        .arg("--json")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("weights.safetensors"));
}
