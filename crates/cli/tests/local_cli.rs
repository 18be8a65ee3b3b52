//! `frontier-nav train local` and `eval local` end to end with tiny budgets, and bad configs.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
}

const TINY: &str = r#"
[data]
train_episodes = 2
val_episodes = 1
[curriculum]
num_envs = 8
repeats = 2
[ppo]
total_timesteps = 256
num_steps = 32
num_minibatches = 1
update_epochs = 1
[net]
filters = 8
lstm_hidden = 16
[loop]
eval_every = 1
val_tasks = 8
"#;

#[test]
fn train_then_eval_local_and_bad_configs() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = t.path().join("run");
    let o = bin()
        .args(["train", "local", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "config.toml",
        "metrics.jsonl",
        "last.safetensors",
        "best.safetensors",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let metrics = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(metrics.lines().next().unwrap()).unwrap();
    for k in [
        "charts/SPS",
        "losses/approx_kl",
        "charts/curriculum_stage",
        "val/success_rate",
    ] {
        assert!(first.get(k).is_some(), "metrics lack {k}: {first}");
    }
    // Resuming a finished run is accepted and a fresh run into the same directory is not.
    let again = bin()
        .args(["train", "local", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!again.status.success());

    for policy in [
        out.join("best.safetensors").display().to_string(),
        "random".into(),
    ] {
        let o = bin()
            .args(["eval", "local", "--policy", &policy, "--episodes", "20"])
            .args(["--expert-episodes", "2", "--seed", "100000", "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for k in [
            "policy",
            "episodes",
            "success_rate",
            "spl",
            "mean_return",
            "by_size",
        ] {
            assert!(v.get(k).is_some(), "eval JSON lacks {k}: {v}");
        }
        assert_eq!(v["episodes"], 20);
        let b = &v["by_size"][0];
        for k in ["known_cells_max", "episodes", "success_rate", "spl"] {
            assert!(b.get(k).is_some(), "bucket lacks {k}: {b}");
        }
    }

    // A GIF of the policy.
    let gif = t.path().join("local.gif");
    let o = bin()
        .args(["eval", "local", "--policy", "random", "--episodes", "2"])
        .args(["--expert-episodes", "1", "--gif-episodes", "2", "--gif"])
        .arg(&gif)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(&gif).unwrap().len() > 100);

    // Bad configs: an unknown key and a bad value, both naming the file, non-zero exit.
    for (name, text, needle) in [
        ("typo.toml", "[ppo]\nlearnin_rate = 1.0\n", "learnin_rate"),
        ("bad.toml", "[task]\ngamma = -1.0\n", "gamma"),
    ] {
        let p = t.path().join(name);
        std::fs::write(&p, text).unwrap();
        let o = bin()
            .args(["train", "local", "--config"])
            .arg(&p)
            .arg("--out")
            .arg(t.path().join("never"))
            .output()
            .unwrap();
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(name) && err.contains(needle), "{err}");
    }
}

/// The imitation phase then PPO: a session cut short by `--total-steps` resumes into the
/// rest of imitation and the PPO phase; the weights-only export loads in `eval local`.
#[test]
fn imitation_then_ppo_resumes_and_exports_weights() {
    let t = tempfile::tempdir().unwrap();
    let cfg = t.path().join("tiny_dagger.toml");
    let text = format!(
        "{TINY}\n[imitation]\ntotal_frames = 512\nnum_steps = 32\nseq_len = 16\nminibatch_seqs = 8\nexpert_mix_frames = 256\n"
    );
    std::fs::write(&cfg, text).unwrap();
    let out = t.path().join("run");
    let train = |extra: &[&str]| {
        let o = bin()
            .args(["train", "local", "--config"])
            .arg(&cfg)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let first = train(&["--total-steps", "256"]);
    assert!(first.contains("imitation: 256 frames"), "{first}");
    let second = train(&["--resume"]);
    assert!(second.contains("512 imitation frames"), "{second}");
    let metrics = std::fs::read_to_string(out.join("metrics.jsonl")).unwrap();
    let phases: Vec<String> = metrics
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            v["charts/phase"].as_str().unwrap().to_string()
        })
        .collect();
    assert_eq!(phases, ["imitation", "imitation", "ppo"], "{metrics}");
    for f in [
        "best_policy.safetensors",
        "best_policy.toml",
        "best.safetensors",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let o = bin()
        .args(["eval", "local", "--policy"])
        .arg(out.join("best_policy.safetensors"))
        .args(["--episodes", "4", "--expert-episodes", "1", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["episodes"], 4);
}
