//! Whole-job tests of the world subcommands: conformance, render, bench env, and their errors.

mod common;

use common::{Scratch, bin, output, run, stderr, stdout};

fn traces() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference/minigrid")
}

#[test]
fn conformance_passes_all_vendored_traces() {
    let out = stdout(&run(bin().arg("conformance").arg(traces())));
    assert_eq!(
        out.trim_end().lines().last().unwrap(),
        "conformance: 65 passed, 0 failed"
    );
}

#[test]
fn conformance_reports_malformed_and_mismatching_files_and_checks_the_rest() {
    let t = Scratch::new();
    t.write("a_malformed.json", "{\"format_version\": 1");
    // A real trace with one recorded reward changed: a conformance failure at that step.
    let src = std::fs::read_to_string(traces().join("fourrooms-route-seed1100.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&src).unwrap();
    let mut doc = doc;
    let n = doc["steps"].as_array().unwrap().len();
    doc["steps"][n - 1]["reward"] = serde_json::json!(0.5);
    t.write("b_tampered.json", doc.to_string());
    std::fs::copy(
        traces().join("empty8-route-seed1310.json"),
        t.join("c_good.json"),
    )
    .unwrap();
    let out = output(bin().arg("conformance").arg(t.path()));
    let stdout = stdout(&out);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("a_malformed.json: malformed"), "{stdout}");
    assert!(
        stdout.contains(&format!("b_tampered.json: step {}: reward", n - 1)),
        "{stdout}"
    );
    assert!(
        stdout.ends_with("conformance: 1 passed, 2 failed\n"),
        "{stdout}"
    );
}

#[test]
fn render_writes_a_png_of_the_right_size() {
    let t = Scratch::new();
    t.run("render --env MiniGrid-FourRooms-v0 --seed 3 --tile 8 --out f.png");
    let img = image::open(t.join("f.png")).unwrap();
    assert_eq!((img.width(), img.height()), (19 * 8, 19 * 8));
}

#[test]
fn bad_inputs_fail_with_clear_errors_and_write_nothing() {
    let t = Scratch::new();
    t.write("bad.txt", "#####\n#>..#\n###\n");
    for (line, want) in [
        (
            "render --map bad.txt --out never.png",
            "bad.txt:3: row has 3 cells",
        ),
        (
            "render --env MiniGrid-Nope-v0 --out never.png",
            "MiniGrid-Nope-v0",
        ),
        ("bench env --steps 0", "--steps"),
        ("bench nothing", "unknown benchmark"),
        ("conformance missing", "no such file"),
    ] {
        let stderr = stderr(&t.run_fail(line));
        assert!(stderr.contains(want), "{line}: {stderr}");
        assert!(!stderr.contains("panicked"), "{line}: {stderr}");
    }
    assert!(!t.join("never.png").exists());
}

/// Bad render requests fail before any work, naming the flag (issue 16): a tile of 0 or
/// 100000 px, a map too large for the image limit, a `.jpg` name for a PNG writer, `--map`
/// with figure 4 (which does not read it).
#[test]
fn render_refuses_what_it_cannot_do() {
    let t = Scratch::new();
    for (line, needle) in [
        ("render --tile 0 --out a.png", "--tile"),
        ("render --tile 100000 --out a.png", "--tile"),
        ("render --out a.jpg", ".png"),
        ("explore --episodes 1 --gif g.gif --tile 0", "--tile"),
    ] {
        let err = stderr(&t.run_fail(line));
        assert!(err.contains(needle), "{line}: {err}");
        assert!(!t.join("a.png").exists() && !t.join("a.jpg").exists());
    }
    let map = t.write("m.txt", "#####\n#>..#\n#####\n");
    let err = stderr(&t.run_fail(&format!(
        "render --figure 4 --map {} --out f.png",
        map.display()
    )));
    assert!(err.contains("--map"), "{err}");
}

/// Conformance never passes what it did not check (issue 16): an empty folder, `/dev/null` and
/// a trace of an unknown env id all fail with the reason.
#[test]
fn conformance_fails_when_it_checks_nothing() {
    let t = Scratch::new();
    std::fs::create_dir(t.join("empty")).unwrap();
    let err = stderr(&t.run_fail("conformance empty"));
    assert!(err.contains("nothing to check"), "{err}");
    let err = stderr(&t.run_fail("conformance /dev/null"));
    assert!(err.contains("not a trace file"), "{err}");
    let src = std::fs::read_to_string(traces().join("fourrooms-route-seed1100.json")).unwrap();
    let bogus = src.replacen("MiniGrid-FourRooms-v0", "MiniGrid-Bogus-v9", 1);
    assert_ne!(bogus, src);
    t.write("bogus.json", bogus);
    let o = t.run_fail("conformance bogus.json");
    let text = format!("{}{}", stdout(&o), stderr(&o));
    assert!(
        text.contains("MiniGrid-Bogus-v9") && text.contains("0 passed"),
        "{text}"
    );
}

/// Sizes that would exhaust memory are refused before anything is allocated (issue 16 #1).
#[test]
fn memory_bombs_are_refused_up_front() {
    let t = Scratch::new();
    for (line, needle) in [
        (
            "eval global --policy nearest-frontier --proposals 100 --parallel 1000000",
            "--parallel",
        ),
        ("bench env --num-envs 100000000 --steps 10", "--num-envs"),
    ] {
        let err = stderr(&t.run_fail(line));
        assert!(err.contains(needle), "{line}: {err}");
    }
}

/// An output that cannot be written (its path is a folder) fails and leaves no hidden temp
/// file behind (issue 16 #11).
#[test]
fn failed_outputs_leave_no_temp_files() {
    let t = Scratch::new();
    std::fs::create_dir(t.join("taken.png")).unwrap();
    std::fs::create_dir(t.join("taken.gif")).unwrap();
    t.run_fail("render --out taken.png");
    t.run_fail("explore --episodes 1 --gif taken.gif");
    let left: Vec<String> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "temp files left: {left:?}");
}
