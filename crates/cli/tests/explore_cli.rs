//! Whole-job tests of `explore`, `demo`, `bench explore`, `render --figure` and `plot explore`
//! with tiny budgets.

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
}

fn run(args: &[&str], dir: &Path) -> Output {
    bin().args(args).current_dir(dir).output().expect("runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs, expects success and exactly one JSON object on stdout.
fn run_json(args: &[&str], dir: &Path) -> serde_json::Value {
    let o = run(args, dir);
    assert!(o.status.success(), "{args:?} failed: {}", stderr(&o));
    let out = stdout(&o);
    assert_eq!(out.trim().lines().count(), 1, "one line of JSON: {out}");
    serde_json::from_str(out.trim()).expect("valid JSON")
}

#[test]
fn explore_json_covers_every_episode_with_the_documented_keys() {
    let dir = tempfile::tempdir().unwrap();
    let v = run_json(
        &[
            "explore",
            "--explorer",
            "nearest-frontier",
            "--env",
            "MiniGrid-FourRooms-v0",
            "--episodes",
            "20",
            "--seed",
            "100000",
            "--json",
        ],
        dir.path(),
    );
    for k in [
        "explorer",
        "env",
        "episodes",
        "covered",
        "steps_mean",
        "steps_median",
        "steps_p90",
        "subgoals_mean",
        "coverage_at",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["explorer"], "nearest-frontier");
    assert_eq!(v["env"], "MiniGrid-FourRooms-v0");
    assert_eq!(v["episodes"], 20);
    assert_eq!(v["covered"], 20);
    let steps = v["steps_mean"].as_f64().unwrap();
    assert!((40.0..150.0).contains(&steps), "{v}");
    let cov: Vec<f64> = ["25", "50", "75", "100"]
        .iter()
        .map(|k| v["coverage_at"][k].as_f64().unwrap())
        .collect();
    assert!(
        cov.windows(2).all(|w| w[0] <= w[1]) && cov[0] > 0.1 && cov[3] <= 1.0,
        "{v}"
    );
    // Same seeds, same numbers (parallel collection keeps episode order).
    let again = run_json(
        &["explore", "--episodes", "20", "--seed", "100000", "--json"],
        dir.path(),
    );
    assert_eq!(again, v);
    // Commit needs more steps on the same seeds, fewer sub-goals.
    let commit = run_json(
        &[
            "explore",
            "--episodes",
            "20",
            "--replan",
            "commit",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(commit["covered"], 20);
    assert!(commit["subgoals_mean"].as_f64() < v["subgoals_mean"].as_f64());
}

#[test]
fn bad_inputs_fail_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let bad_map = dir.path().join("bad.txt");
    std::fs::write(&bad_map, "#####\n#>..#\n###\n").unwrap();
    let bad_map = bad_map.to_str().unwrap().to_string();
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["explore", "--explorer", "nearest", "--episodes", "1"],
            &["nearest", "nearest-frontier", "random-walk"],
        ),
        (&["explore", "--episodes", "0"], &["--episodes"]),
        (
            &["explore", "--map", &bad_map, "--episodes", "1"],
            &["--map", "bad.txt"],
        ),
        (
            &["explore", "--threshold", "1.5", "--episodes", "1"],
            &["--threshold", "1.5"],
        ),
        (&["explore", "--replan", "sometimes"], &["sometimes"]),
    ];
    for (args, words) in cases {
        let o = run(args, dir.path());
        assert!(!o.status.success(), "{args:?} should fail");
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
        }
        assert!(stdout(&o).is_empty(), "{args:?} printed {}", stdout(&o));
    }
}

#[test]
fn explore_runs_a_text_map_and_renders_a_gif() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("room.txt");
    std::fs::write(
        &map,
        "#########\n#>..#...#\n#...D...#\n#...#...#\n#########\n",
    )
    .unwrap();
    let v = run_json(
        &[
            "explore",
            "--map",
            map.to_str().unwrap(),
            "--episodes",
            "3",
            "--gif",
            "room.gif",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(v["covered"], 3, "{v}");
    let frames = gif_frames(&dir.path().join("room.gif"));
    // Every episode of a fixed map is the same: frames = steps + 1.
    assert_eq!(frames as f64, v["steps_mean"].as_f64().unwrap() + 1.0);
}

fn gif_frames(path: &Path) -> usize {
    let f = std::fs::File::open(path).unwrap();
    let mut d = gif::DecodeOptions::new().read_info(f).unwrap();
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    n
}

/// The step count of a demo line `  NAME   N steps, ...`.
fn demo_steps(out: &str, name: &str) -> u32 {
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with(name))
        .unwrap_or_else(|| panic!("no {name:?} line in {out}"));
    assert!(!line.contains("not covered"), "{line}");
    line.split(" steps,")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no step count in {line}"))
}

#[test]
fn demo_writes_a_gif_with_one_frame_per_step_plus_the_start() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&["demo"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let hier = demo_steps(&out, "hierarchical");
    let gif = dir.path().join("demo.gif");
    assert_eq!(gif_frames(&gif) as u32, hier + 1);
    assert!(
        std::fs::metadata(&gif).unwrap().len() < 1 << 20,
        "GIF under 1 MiB"
    );
    assert!(!dir.path().join(".demo.gif.tmp").exists());
    // The demo's numbers are the explore subcommand's on the same layout (two code paths).
    for (name, args) in [
        ("hierarchical", vec!["--explorer", "hierarchical"]),
        ("learned-frontier", vec!["--explorer", "learned-frontier"]),
        (
            "nearest-frontier, re-deciding",
            vec!["--explorer", "nearest-frontier"],
        ),
        (
            "nearest-frontier, committing",
            vec!["--explorer", "nearest-frontier", "--replan", "commit"],
        ),
    ] {
        let mut a = vec!["explore", "--episodes", "1", "--seed", "100000", "--json"];
        a.extend(args);
        let v = run_json(&a, dir.path());
        assert_eq!(
            v["steps_mean"].as_f64().unwrap(),
            demo_steps(&out, name) as f64,
            "{name}"
        );
    }
    let o = run(&["demo", "--classical", "--out", "c.gif"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let nf = demo_steps(&stdout(&o), "nearest-frontier, re-deciding");
    assert_eq!(gif_frames(&dir.path().join("c.gif")) as u32, nf + 1);
}

#[test]
fn bench_explore_reports_episodes_per_second_and_bench_env_still_works() {
    let dir = tempfile::tempdir().unwrap();
    let v = run_json(
        &["bench", "explore", "--episodes", "100", "--json"],
        dir.path(),
    );
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["episodes_per_s", "threads"]);
    assert!(v["episodes_per_s"].as_f64().unwrap() > 0.0);
    let e = run_json(
        &[
            "bench",
            "env",
            "--steps",
            "1000",
            "--num-envs",
            "8",
            "--json",
        ],
        dir.path(),
    );
    for k in [
        "env",
        "steps",
        "threads",
        "steps_per_s_single",
        "steps_per_s_vec",
    ] {
        assert!(e.get(k).is_some(), "{e}");
    }
}

#[test]
fn figures_and_coverage_plot_are_written() {
    let dir = tempfile::tempdir().unwrap();
    for (args, file) in [
        (
            &[
                "render", "--figure", "2", "--seed", "100000", "--out", "f2.png",
            ][..],
            "f2.png",
        ),
        (
            &[
                "render", "--figure", "3", "--seed", "100000", "--out", "f3.png",
            ][..],
            "f3.png",
        ),
        (
            &[
                "plot",
                "explore",
                "--explorers",
                "nearest-frontier,nearest-frontier:commit",
                "--episodes",
                "5",
                "--steps",
                "100",
                "--out",
                "cov.png",
            ][..],
            "cov.png",
        ),
    ] {
        let o = run(args, dir.path());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let img = image::open(dir.path().join(file)).unwrap();
        assert!(img.width() > 100 && img.height() > 100, "{file}");
    }
    // Figure 2: the canvas (40 tiles of 16 px) is the tallest panel.
    let f2 = image::open(dir.path().join("f2.png")).unwrap();
    assert_eq!(f2.height(), 40 * 16 + 16);
    let o = run(&["render", "--figure", "7"], dir.path());
    assert!(!o.status.success() && stderr(&o).contains("--figure 7"));
}

/// A shipped asset of the repository.
fn asset(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

fn keys(v: &serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort();
    k
}

#[test]
fn learned_explorers_print_the_classical_json_and_are_thread_independent() {
    let dir = tempfile::tempdir().unwrap();
    let local = asset("local_policy.safetensors");
    let common = [
        "--episodes",
        "6",
        "--seed",
        "100000",
        "--replan",
        "commit",
        "--json",
    ];
    let classical = run_json(&[&["explore"][..], &common[..]].concat(), dir.path());
    let hier_args = [
        &[
            "explore",
            "--explorer",
            "hierarchical",
            "--global",
            "nearest-frontier",
            "--local",
            &local,
        ][..],
        &common[..],
    ]
    .concat();
    let h = run_json(&hier_args, dir.path());
    assert_eq!(keys(&h), keys(&classical), "{h}");
    assert_eq!(h["explorer"], "hierarchical");
    assert_eq!(h["replan"], "commit");
    // The shipped local policy drives nearest-frontier's sub-goals to coverage on these seeds,
    // in more steps than the planner but not absurdly many.
    assert_eq!(h["covered"], 6, "{h}");
    let (hs, cs) = (
        h["steps_mean"].as_f64().unwrap(),
        classical["steps_mean"].as_f64().unwrap(),
    );
    assert!(
        hs >= cs * 0.9 && hs < cs * 2.0,
        "hierarchical {hs} vs planner {cs}"
    );
    // One thread or several: the same numbers.
    let o = bin()
        .args(&hier_args)
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let one: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(one, h);
    // The paper's polar policy (sampled) as the global policy, on a small budget.
    let polar = asset("global_sparse.safetensors");
    let p = run_json(
        &[
            "explore",
            "--explorer",
            "hierarchical",
            "--global",
            &polar,
            "--episodes",
            "2",
            "--budget",
            "150",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(keys(&p), keys(&classical), "{p}");
    let c100 = p["coverage_at"]["100"].as_f64().unwrap();
    assert!(c100 > 0.1 && c100 <= 1.0, "{p}");
}

#[test]
fn learned_explorers_fail_clearly_on_missing_or_wrong_weights() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("junk.safetensors"), b"not weights at all").unwrap();
    let polar = asset("global_sparse.safetensors");
    let local = asset("local_policy.safetensors");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec![
                "explore",
                "--explorer",
                "hierarchical",
                "--global",
                "nearest-frontier",
                "--local",
                "nope.safetensors",
            ],
            vec!["--local", "nope.safetensors"],
        ),
        (
            vec![
                "explore",
                "--explorer",
                "hierarchical",
                "--global",
                "missing.safetensors",
            ],
            vec!["--global", "missing.safetensors"],
        ),
        (
            vec![
                "explore",
                "--explorer",
                "learned-frontier",
                "--global",
                "junk.safetensors",
            ],
            vec!["junk.safetensors"],
        ),
        (
            vec![
                "explore",
                "--explorer",
                "hierarchical",
                "--global",
                "nearest-frontier",
                "--local",
                &polar,
            ],
            vec!["--local", "global_sparse.safetensors"],
        ),
        (
            vec![
                "explore",
                "--explorer",
                "learned-frontier",
                "--global",
                &polar,
            ],
            vec!["frontier-selection", "global_sparse.safetensors"],
        ),
        (
            vec![
                "explore",
                "--explorer",
                "hierarchical",
                "--global",
                &local,
                "--global-kind",
                "polar",
            ],
            vec!["--global", "local_policy.safetensors"],
        ),
        (vec!["explore", "--local", &local], vec!["--local"]),
    ];
    for (args, words) in cases {
        let o = run(&[&args[..], &["--episodes", "1"][..]].concat(), dir.path());
        assert!(!o.status.success(), "{args:?} should fail");
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{args:?}: {w:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
        assert!(stdout(&o).is_empty(), "{args:?} printed {}", stdout(&o));
    }
}

#[test]
fn learned_frontier_runs_the_shipped_frontier_policy() {
    let dir = tempfile::tempdir().unwrap();
    let global = asset("frontier_policy.safetensors");
    let args = [
        "explore",
        "--explorer",
        "learned-frontier",
        "--global",
        &global,
        "--episodes",
        "6",
        "--replan",
        "commit",
        "--json",
    ];
    if !Path::new(&global).exists() {
        // Not shipped yet: the run must fail naming the file.
        let o = run(&args, dir.path());
        assert!(!o.status.success() && stderr(&o).contains("frontier_policy.safetensors"));
        return;
    }
    let v = run_json(&args, dir.path());
    assert_eq!(v["explorer"], "learned-frontier");
    assert_eq!(v["covered"], 6, "{v}");
    let h = run_json(
        &[
            "explore",
            "--explorer",
            "hierarchical",
            "--global",
            &global,
            "--episodes",
            "3",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(h["explorer"], "hierarchical");
    assert!(h["coverage_at"]["100"].as_f64().unwrap() > 0.5, "{h}");
}

/// `plot explore` with learned entries draws what `explore` measures on the same seeds (its
/// stderr line per curve against `explore --json`), and a bad entry fails naming itself before
/// any file is written.
#[test]
fn plot_explore_draws_learned_explorers_as_explore_measures_them() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(
        &[
            "plot",
            "explore",
            "--explorers",
            "learned-frontier:commit,hierarchical/polar-dense:commit",
            "--episodes",
            "3",
            "--steps",
            "100",
            "--out",
            "cov.png",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(dir.path().join("cov.png")).unwrap();
    assert_eq!((img.width(), img.height()), (960, 600));
    let err = stderr(&o);
    for (label, explorer, global) in [
        ("learned-frontier (commit)", "learned-frontier", None),
        (
            "hierarchical/polar-dense (commit)",
            "hierarchical",
            Some(asset("global_dense_agent.safetensors")),
        ),
    ] {
        let line = err
            .lines()
            .find(|l| l.starts_with(&format!("{label}:")))
            .unwrap_or_else(|| panic!("no line for {label}: {err}"));
        let plotted: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
        let mut args = vec![
            "explore",
            "--explorer",
            explorer,
            "--replan",
            "commit",
            "--episodes",
            "3",
            "--json",
        ];
        if let Some(g) = &global {
            args.extend(["--global", g.as_str()]);
        }
        let v = run_json(&args, dir.path());
        let want = v["coverage_at"]["100"].as_f64().unwrap();
        assert!(
            (plotted - want).abs() < 6e-4,
            "{label}: plot {plotted}, explore {want}"
        );
        let covered = format!("{}/3 covered", v["covered"]);
        assert!(line.contains(&covered), "{line} vs {v}");
    }
    for (spec, want) in [
        ("nearest-frontier,bogus", "\"bogus\""),
        ("hierarchical/polar", "polar-sparse"),
        ("utility:sometimes", "commit or on-change"),
    ] {
        let o = run(
            &["plot", "explore", "--explorers", spec, "--out", "bad.png"],
            dir.path(),
        );
        assert!(
            !o.status.success() && stderr(&o).contains(want),
            "{spec}: {}",
            stderr(&o)
        );
    }
    assert!(!dir.path().join("bad.png").exists());
}
