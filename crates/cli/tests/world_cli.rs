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
