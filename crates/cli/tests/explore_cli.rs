//! Whole-job tests of `explore`, `demo`, `bench explore`, `render --figure` and `plot explore`
//! with tiny budgets.

mod common;

use common::{Scratch, assert_keys, json, run, run_fail, stderr, stdout};
use std::path::Path;

#[test]
fn explore_json_covers_every_episode_with_the_documented_keys() {
    let t = Scratch::new();
    let v = t.run_json(
        "explore --explorer nearest-frontier --env MiniGrid-FourRooms-v0 --episodes 20 \
         --seed 100000 --json",
    );
    assert_keys(
        &v,
        &[
            "explorer",
            "env",
            "episodes",
            "covered",
            "steps_mean",
            "steps_median",
            "steps_p90",
            "subgoals_mean",
            "coverage_at",
            "steps_to",
        ],
    );
    assert_eq!(v["explorer"], "nearest-frontier");
    // Every episode was covered, so reached 90% and 95% first: 0 < to 90% <= to 95% <= mean.
    let (s90, s95) = (
        v["steps_to"]["0.9"].as_f64().unwrap(),
        v["steps_to"]["0.95"].as_f64().unwrap(),
    );
    assert!(
        0.0 < s90 && s90 <= s95 && s95 <= v["steps_mean"].as_f64().unwrap(),
        "{v}"
    );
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
    let again = t.run_json("explore --episodes 20 --seed 100000 --json");
    assert_eq!(again, v);
    // Commit needs more steps on the same seeds, fewer sub-goals.
    let commit = t.run_json("explore --episodes 20 --replan commit --json");
    assert_eq!(commit["covered"], 20);
    assert!(commit["subgoals_mean"].as_f64() < v["subgoals_mean"].as_f64());
}

#[test]
fn bad_inputs_fail_naming_the_problem() {
    let t = Scratch::new();
    t.write("bad.txt", "#####\n#>..#\n###\n");
    // Walls all round the agent: only its own cell is reachable.
    t.write("boxed.txt", "#####\n#>#.#\n#####\n");
    let cases: [(&str, &[&str]); 9] = [
        (
            "explore --map boxed.txt --episodes 1",
            &["boxed.txt", "nothing is reachable"],
        ),
        (
            "explore --explorer hierarchical --map boxed.txt --episodes 1",
            &["boxed.txt", "nothing is reachable"],
        ),
        (
            "explore --explorer nearest --episodes 1",
            &["nearest", "nearest-frontier", "random-walk"],
        ),
        ("explore --episodes 0", &["--episodes"]),
        ("explore --map bad.txt --episodes 1", &["--map", "bad.txt"]),
        (
            "explore --threshold 1.5 --episodes 1",
            &["--threshold", "1.5"],
        ),
        ("explore --replan sometimes", &["sometimes"]),
        (
            "explore --explorer nearest-frontier --margin 0.2 --episodes 1",
            &["--margin", "learned-frontier"],
        ),
        (
            "explore --explorer learned-frontier --margin=-1 --episodes 1",
            &["--margin -1", "at least 0"],
        ),
    ];
    for (line, words) in cases {
        let o = t.run_fail(line);
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{line}: {w:?} not in {err}");
        }
        assert!(stdout(&o).is_empty(), "{line} printed {}", stdout(&o));
    }
    // Ensembles (`--global A+B`): a missing member, a member of another kind, a polar kind.
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let any = assets
        .join("frontier_any.safetensors")
        .display()
        .to_string();
    let local = assets.join("local_any.safetensors").display().to_string();
    let cases: [(String, &[&str]); 3] = [
        (
            format!(
                "explore --explorer learned-frontier --global {any}+missing.safetensors --episodes 1"
            ),
            &["missing.safetensors", "no such weights file"],
        ),
        (
            format!("explore --explorer learned-frontier --global {any}+{local} --episodes 1"),
            &["local_any.safetensors", "frontier-selection"],
        ),
        (
            format!(
                "explore --explorer hierarchical --global {any}+{any} --global-kind polar --episodes 1"
            ),
            &["ensemble", "frontier-selection"],
        ),
    ];
    for (line, words) in cases {
        let o = t.run_fail(&line);
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{line}: {w:?} not in {err}");
        }
        assert!(stdout(&o).is_empty(), "{line} printed {}", stdout(&o));
    }
}

#[test]
fn explore_runs_a_text_map_and_renders_a_gif() {
    let t = Scratch::new();
    t.write(
        "room.txt",
        "#########\n#>..#...#\n#...D...#\n#...#...#\n#########\n",
    );
    let v = t.run_json("explore --map room.txt --episodes 3 --gif room.gif --json");
    assert_eq!(v["covered"], 3, "{v}");
    let frames = gif_frames(&t.join("room.gif"));
    // Every episode of a fixed map is the same: frames = steps + 1.
    assert_eq!(frames as f64, v["steps_mean"].as_f64().unwrap() + 1.0);
    // A map's max_steps is MiniGrid's episode limit, not the explorer's budget: said, not
    // silently ignored (issue 16, #8).
    t.write(
        "limited.txt",
        "max_steps = 5\n#########\n#>..#...#\n#...D...#\n#...#...#\n#########\n",
    );
    let o = t.run("explore --map limited.txt --episodes 1 --json");
    assert!(o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("max_steps = 5") && err.contains("--budget 2000"),
        "{err}"
    );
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
    let t = Scratch::new();
    let out = stdout(&t.run("demo"));
    let hier = demo_steps(&out, "hierarchical");
    let gif = t.join("demo.gif");
    assert_eq!(gif_frames(&gif) as u32, hier + 1);
    assert!(
        std::fs::metadata(&gif).unwrap().len() < 1 << 20,
        "GIF under 1 MiB"
    );
    assert!(!t.join(".demo.gif.tmp").exists());
    // The demo's numbers are the explore subcommand's on the same layout (two code paths).
    for (name, args) in [
        ("hierarchical", "--explorer hierarchical"),
        ("learned-frontier", "--explorer learned-frontier"),
        (
            "nearest-frontier, re-deciding",
            "--explorer nearest-frontier",
        ),
        (
            "nearest-frontier, committing",
            "--explorer nearest-frontier --replan commit",
        ),
    ] {
        let v = t.run_json(&format!("explore --episodes 1 --seed 100000 --json {args}"));
        assert_eq!(
            v["steps_mean"].as_f64().unwrap(),
            demo_steps(&out, name) as f64,
            "{name}"
        );
    }
    let o = t.run("demo --classical --out c.gif");
    let nf = demo_steps(&stdout(&o), "nearest-frontier, re-deciding");
    assert_eq!(gif_frames(&t.join("c.gif")) as u32, nf + 1);
}

#[test]
fn bench_explore_reports_episodes_per_second_and_bench_env_still_works() {
    let t = Scratch::new();
    let v = t.run_json("bench explore --episodes 100 --json");
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["episodes_per_s", "explorer", "threads"]);
    assert_eq!(v["explorer"], "nearest-frontier");
    assert!(v["episodes_per_s"].as_f64().unwrap() > 0.0);
    // The learned explorers with the shipped weights.
    for ex in ["learned-frontier", "hierarchical"] {
        let l = t.run_json(&format!(
            "bench explore --explorer {ex} --episodes 20 --json"
        ));
        assert_eq!(l["explorer"], ex);
        assert!(l["episodes_per_s"].as_f64().unwrap() > 0.0);
    }
    t.run_fail("bench explore --explorer nope --episodes 2");
    let e = t.run_json("bench env --steps 1000 --num-envs 8 --json");
    assert_keys(
        &e,
        &[
            "env",
            "steps",
            "threads",
            "steps_per_s_single",
            "steps_per_s_vec",
        ],
    );
}

#[test]
fn figures_and_coverage_plot_are_written() {
    let t = Scratch::new();
    for (line, file) in [
        ("render --figure 2 --seed 100000 --out f2.png", "f2.png"),
        ("render --figure 3 --seed 100000 --out f3.png", "f3.png"),
        (
            "plot explore --explorers nearest-frontier,nearest-frontier:commit --episodes 5 \
             --steps 100 --out cov.png",
            "cov.png",
        ),
    ] {
        t.run(line);
        let img = image::open(t.join(file)).unwrap();
        assert!(img.width() > 100 && img.height() > 100, "{file}");
    }
    // Figure 2: the canvas (40 tiles of 16 px) is the tallest panel.
    let f2 = image::open(t.join("f2.png")).unwrap();
    assert_eq!(f2.height(), 40 * 16 + 16);
    assert!(stderr(&t.run_fail("render --figure 7")).contains("--figure 7"));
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
    let t = Scratch::new();
    let local = asset("local_policy.safetensors");
    let common = "--episodes 6 --seed 100000 --replan commit --json";
    let classical = t.run_json(&format!("explore {common}"));
    let hier = || {
        t.cmd_path(
            "explore --explorer hierarchical --global nearest-frontier --local",
            &local,
            common,
        )
    };
    let h = json(&run(&mut hier()));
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
    let one = json(&run(hier().env("RAYON_NUM_THREADS", "1")));
    assert_eq!(one, h);
    // The paper's polar policy (sampled) as the global policy, on a small budget.
    let polar = asset("global_sparse.safetensors");
    let p = json(&run(&mut t.cmd_path(
        "explore --explorer hierarchical --global",
        &polar,
        "--episodes 2 --budget 150 --json",
    )));
    assert_eq!(keys(&p), keys(&classical), "{p}");
    let c100 = p["coverage_at"]["100"].as_f64().unwrap();
    assert!(c100 > 0.1 && c100 <= 1.0, "{p}");
}

#[test]
fn learned_explorers_fail_clearly_on_missing_or_wrong_weights() {
    let t = Scratch::new();
    t.write("junk.safetensors", b"not weights at all");
    let polar = asset("global_sparse.safetensors");
    let local = asset("local_policy.safetensors");
    let hier = "explore --explorer hierarchical --global";
    let frontier = "explore --explorer learned-frontier --global";
    // (the words before a path, the path, the words after it; what the error names)
    let cases: [(&str, &str, &str, &[&str]); 7] = [
        (
            &format!("{hier} nearest-frontier --local"),
            "nope.safetensors",
            "",
            &["--local", "nope.safetensors"],
        ),
        (
            hier,
            "missing.safetensors",
            "",
            &["--global", "missing.safetensors"],
        ),
        (frontier, "junk.safetensors", "", &["junk.safetensors"]),
        (
            &format!("{hier} nearest-frontier --local"),
            &polar,
            "",
            &["--local", "global_sparse.safetensors"],
        ),
        (
            frontier,
            &polar,
            "",
            &["frontier-selection", "global_sparse.safetensors"],
        ),
        (
            hier,
            &local,
            "--global-kind polar",
            &["--global", "local_policy.safetensors"],
        ),
        ("explore --local", &local, "", &["--local"]),
    ];
    for (before, path, after, words) in cases {
        let mut cmd = t.cmd_path(before, path, &format!("{after} --episodes 1"));
        let o = run_fail(&mut cmd);
        let err = stderr(&o);
        for w in words {
            assert!(err.contains(w), "{cmd:?}: {w:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{cmd:?} panicked: {err}");
        assert!(stdout(&o).is_empty(), "{cmd:?} printed {}", stdout(&o));
    }
}

#[test]
fn learned_frontier_runs_the_shipped_frontier_policy() {
    let t = Scratch::new();
    let global = asset("frontier_policy.safetensors");
    let mut learned = t.cmd_path(
        "explore --explorer learned-frontier --global",
        &global,
        "--episodes 6 --replan commit --json",
    );
    // The policy is shipped: a missing asset is a failure, not a weaker test.
    assert!(Path::new(&global).exists(), "{global:?} is not shipped");
    let v = json(&run(&mut learned));
    assert_eq!(v["explorer"], "learned-frontier");
    assert_eq!(v["covered"], 6, "{v}");
    let h = json(&run(&mut t.cmd_path(
        "explore --explorer hierarchical --global",
        &global,
        "--episodes 3 --json",
    )));
    assert_eq!(h["explorer"], "hierarchical");
    assert!(h["coverage_at"]["100"].as_f64().unwrap() > 0.5, "{h}");
}

/// The small-map policy (`assets/frontier_small.safetensors`: trained on no map larger than
/// 24x24) and its ensemble with the any policy (`--global A+B`) take fewer steps than
/// nearest-frontier on 32x32 floorplans, a size neither was trained on (validation seeds:
/// docs/explore/small_maps.md measured 0.973x and 0.963x on 200 of them). So do the
/// mixed-horizon policy (`assets/frontier_mixed.safetensors`, whose mixture has Floorplan-32 at
/// training seeds; 0.962x) and the three-member families ensemble (0.957x). On these 100:
/// 346.9 (small), 343.7 (any + small), 342.7 (mixed) and 343.1 (the three) against 355.3. An
/// untrained policy or a broken ensemble does not.
#[test]
fn the_small_map_policies_and_their_ensembles_beat_nearest_frontier_on_larger_floorplans() {
    let t = Scratch::new();
    let (small, any) = (
        asset("frontier_small.safetensors"),
        asset("frontier_any.safetensors"),
    );
    let args = "--env FrontierNav-Floorplan-32x32-v0 --episodes 100 --any-seed --seed 90000 --json";
    let steps = |explorer: &str, global: Option<&str>| -> f64 {
        let mut c = match global {
            Some(g) => t.cmd_path(&format!("explore --explorer {explorer} --global"), g, args),
            None => t.cmd(&format!("explore --explorer {explorer} {args}")),
        };
        let v = json(&run(&mut c));
        assert_eq!(v["covered"], 100, "{v}");
        v["steps_mean"].as_f64().unwrap()
    };
    let nf = steps("nearest-frontier", None);
    let s = steps("learned-frontier", Some(&small));
    let e = steps("learned-frontier", Some(&format!("{any}+{small}")));
    let mixed = asset("frontier_mixed.safetensors");
    let m = steps("learned-frontier", Some(&mixed));
    let e3 = steps("learned-frontier", Some(&format!("{any}+{small}+{mixed}")));
    assert!(
        s < 0.99 * nf && e < 0.99 * nf && m < 0.99 * nf && e3 < 0.98 * nf,
        "nf {nf}, small {s}, ensemble {e}, mixed {m}, ensemble of three {e3}"
    );
}

/// `plot explore` with learned entries draws what `explore` measures on the same seeds (its
/// stderr line per curve against `explore --json`), and a bad entry fails naming itself before
/// any file is written.
#[test]
fn plot_explore_draws_learned_explorers_as_explore_measures_them() {
    let t = Scratch::new();
    let o = t.run(
        "plot explore --explorers learned-frontier:commit,hierarchical/polar-dense:commit \
         --episodes 3 --steps 100 --out cov.png",
    );
    let img = image::open(t.join("cov.png")).unwrap();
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
        let mut cmd = t.cmd(&format!(
            "explore --explorer {explorer} --replan commit --episodes 3 --json"
        ));
        if let Some(g) = &global {
            cmd.arg("--global").arg(g);
        }
        let v = json(&run(&mut cmd));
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
        let e = stderr(&t.run_fail(&format!("plot explore --explorers {spec} --out bad.png")));
        assert!(e.contains(want), "{spec}: {e}");
    }
    assert!(!t.join("bad.png").exists());
}

/// Evaluation commands refuse training and validation layouts (seeds below 100000) unless
/// `--any-seed` says so, and the last seed of a run may be u64::MAX but never past it.
#[test]
fn evaluation_seeds_are_enforced() {
    let t = Scratch::new();
    for line in [
        "explore --episodes 2 --seed 99999 --json",
        "plot explore --episodes 2 --seed 5 --out p.png",
        "eval global --policy nearest-frontier --proposals 50 --seed 90000 --json",
        "eval local --policy random --episodes 2 --expert-episodes 1 --seed 0 --json",
        "bench explore --episodes 10 --seed 1000",
        "demo --seed 3 --classical --out d.gif",
    ] {
        let err = stderr(&t.run_fail(line));
        assert!(err.contains("below 100000"), "{line}: {err}");
    }
    // Explicitly overridden, a training layout may be looked at.
    let v = t.run_json("explore --episodes 2 --seed 99999 --any-seed --json");
    assert_eq!(v["seed"], 99999);
    // The last seed may be u64::MAX (one episode); one more runs past it.
    let v = t.run_json("explore --episodes 1 --seed 18446744073709551615 --json");
    assert_eq!(v["episodes"], 1);
    let err = stderr(&t.run_fail("explore --episodes 2 --seed 18446744073709551615 --json"));
    assert!(err.contains("past the last seed"), "{err}");
    let err = stderr(&t.run_fail(
        "eval global --policy nearest-frontier --proposals 50 --seed 18446744073709551615 --json",
    ));
    assert!(err.contains("past the last seed"), "{err}");
}

/// Weights whose bytes are all 0xFF (every value NaN) are refused with the reason, by every
/// command that loads them, instead of running as a constant policy (issue 16).
#[test]
fn nan_weights_are_refused() {
    let t = Scratch::new();
    let nan = |name: &str| {
        let mut bytes = std::fs::read(asset(name)).unwrap();
        let header = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        bytes[8 + header..].fill(0xFF);
        t.write(name, bytes)
    };
    let frontier = nan("frontier_policy.safetensors");
    let local = nan("local_policy.safetensors");
    let polar = nan("global_sparse.safetensors");
    for mut cmd in [
        t.cmd_path(
            "explore --explorer learned-frontier --global",
            &frontier,
            "--episodes 1",
        ),
        t.cmd_path("eval global --proposals 50 --policy", &polar, "--json"),
        t.cmd_path("eval global --proposals 50 --policy", &frontier, "--json"),
        t.cmd_path(
            "eval local --episodes 2 --expert-episodes 1 --policy",
            &local,
            "--json",
        ),
        t.cmd_path("demo --out d.gif --local", &local, ""),
    ] {
        let err = stderr(&run_fail(&mut cmd));
        assert!(err.contains("non-finite"), "{cmd:?}: {err}");
    }
}

/// `plot scaling` draws the runs `explore --json` writes (two sizes of two explorers here, as
/// `scripts/scaling_learned.sh` lays them out), prints each explorer's exponent, and refuses
/// an empty or malformed directory naming the file.
#[test]
fn plot_scaling_draws_explore_runs_and_names_bad_files() {
    let t = Scratch::new();
    std::fs::create_dir(t.join("runs")).unwrap();
    for (side, explorer, time) in [
        (16, "nearest-frontier", "0.05 20000"),
        (24, "nearest-frontier", "0.20 30000"),
        (16, "learned-frontier", "0.10 25000"),
    ] {
        let out = t.run(&format!(
            "explore --explorer {explorer} --env FrontierNav-Floorplan-{side}x{side}-v0 \
             --episodes 4 --json"
        ));
        t.write(&format!("runs/{side}.{explorer}.json"), out.stdout);
        t.write(&format!("runs/{side}.{explorer}.time"), time);
    }
    let o = t.run("plot scaling runs --out scaling.png");
    let img = image::open(t.join("scaling.png")).unwrap();
    assert!(img.width() > 1000 && img.height() > 400);
    let s = stdout(&o);
    assert!(
        s.contains("nearest-frontier: 2 sizes, ms per decision ~ area^"),
        "{s}"
    );
    // One size only: no exponent line.
    assert!(!s.contains("learned-frontier:"), "{s}");
    std::fs::create_dir(t.join("empty")).unwrap();
    assert!(stderr(&t.run_fail("plot scaling empty")).contains("no scaling runs"));
    t.write("runs/24.learned-frontier.json", "{not json");
    let e = stderr(&t.run_fail("plot scaling runs"));
    assert!(
        e.contains("24.learned-frontier.json") && e.contains("not an explore --json"),
        "{e}"
    );
}

/// `bench train` times a short run of a trainer and leaves nothing behind; an unknown trainer
/// or zero steps is refused.
#[test]
fn bench_train_times_a_short_run() {
    let t = Scratch::new();
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/global_sparse.toml");
    let v = t.run_json(&format!(
        "bench train --trainer global --config {} --train-steps 4096 --json",
        cfg.display()
    ));
    assert_keys(
        &v,
        &[
            "trainer",
            "steps",
            "seconds",
            "steps_per_s",
            "phase_steps_per_s",
            "threads",
        ],
    );
    assert_eq!(v["steps"], 4096);
    assert!(v["steps_per_s"].as_f64().unwrap() > 0.0, "{v}");
    // The trainer's own rate leaves out start-up and validation: at least the overall one.
    let phase = v["phase_steps_per_s"].as_f64().unwrap();
    assert!(phase >= v["steps_per_s"].as_f64().unwrap() * 0.9, "{v}");
    // The frontier trainer, its PPO stage shortened to the steps asked for.
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/frontier_bench.toml");
    let f = t.run_json(&format!(
        "bench train --trainer frontier --config {} --train-steps 1024 --json",
        cfg.display()
    ));
    assert_eq!(
        (f["trainer"].as_str(), f["steps"].as_u64()),
        (Some("frontier"), Some(1024)),
        "{f}"
    );
    assert!(f["phase_steps_per_s"].as_f64().unwrap() > 0.0, "{f}");
    assert!(
        stderr(&t.run_fail("bench train --trainer nope"))
            .contains("`global`, `local` or `frontier`")
    );
    assert!(stderr(&t.run_fail("bench train --train-steps 0")).contains("positive"));
}

/// `explore --episodes-out` and `compare`: the files hold every episode, `compare` pairs them
/// by seed (its means are explore's own, its ratio their quotient, its interval holds it), and
/// files on other seeds or broken ones are refused with the file named.
#[test]
fn compare_pairs_two_explorers_by_seed() {
    let t = Scratch::new();
    let nf = t.run_json(
        "explore --explorer nearest-frontier --episodes 12 --seed 100000 --episodes-out nf.csv --json",
    );
    let rw = t.run_json(
        "explore --explorer random-frontier --episodes 12 --seed 100000 --episodes-out rf.csv --json",
    );
    let text = std::fs::read_to_string(t.join("nf.csv")).unwrap();
    assert_eq!(text.lines().count(), 13, "{text}");
    assert!(text.starts_with("seed,covered,steps,decisions,coverage\n100000,1,"));
    let c = t.run_json("compare nf.csv rf.csv --resamples 500 --json");
    assert_eq!(c["episodes"], 12);
    assert_eq!(
        (c["base_covered"].clone(), c["other_covered"].clone()),
        (nf["covered"].clone(), rw["covered"].clone())
    );
    // Every episode is covered, so the means are explore's (over covered episodes).
    let (a, b) = (
        c["base_mean"].as_f64().unwrap(),
        c["other_mean"].as_f64().unwrap(),
    );
    assert!((a - nf["steps_mean"].as_f64().unwrap()).abs() < 1e-9);
    assert!((b - rw["steps_mean"].as_f64().unwrap()).abs() < 1e-9);
    let r = c["ratio"].as_f64().unwrap();
    assert!((r - b / a).abs() < 1e-12 && r > 1.0, "{c}");
    let ci = c["ratio_ci95"].as_array().unwrap();
    assert!(
        ci[0].as_f64().unwrap() <= r && r <= ci[1].as_f64().unwrap(),
        "{c}"
    );
    let n = ["other_shorter", "equal", "other_longer"].map(|k| c[k].as_u64().unwrap());
    assert_eq!(n.iter().sum::<u64>(), 12);
    // Same seeds, same result (a seeded bootstrap).
    assert_eq!(
        t.run_json("compare nf.csv rf.csv --resamples 500 --json"),
        c
    );

    t.run("explore --episodes 5 --seed 100003 --episodes-out other.csv");
    let err = stderr(&t.run_fail("compare nf.csv other.csv"));
    assert!(
        err.contains("nf.csv has seed 100000 but other.csv does not"),
        "{err}"
    );
    t.write("bad.csv", "seed,steps\n1,2\n");
    let err = stderr(&t.run_fail("compare bad.csv nf.csv"));
    assert!(
        err.contains("bad.csv") && err.contains("first line"),
        "{err}"
    );
}
