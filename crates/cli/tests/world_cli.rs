//! Whole-job tests of the world subcommands: conformance, render, bench env, and their errors.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
}

fn traces() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference/minigrid")
}

#[test]
fn conformance_passes_all_vendored_traces() {
    let out = bin().arg("conformance").arg(traces()).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert_eq!(
        stdout.trim_end().lines().last().unwrap(),
        "conformance: 65 passed, 0 failed"
    );
}

#[test]
fn conformance_reports_malformed_and_mismatching_files_and_checks_the_rest() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("a_malformed.json"),
        "{\"format_version\": 1",
    )
    .unwrap();
    // A real trace with one recorded reward changed: a conformance failure at that step.
    let src = std::fs::read_to_string(traces().join("fourrooms-route-seed1100.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&src).unwrap();
    let mut doc = doc;
    let n = doc["steps"].as_array().unwrap().len();
    doc["steps"][n - 1]["reward"] = serde_json::json!(0.5);
    std::fs::write(dir.path().join("b_tampered.json"), doc.to_string()).unwrap();
    std::fs::copy(
        traces().join("empty8-route-seed1310.json"),
        dir.path().join("c_good.json"),
    )
    .unwrap();
    let out = bin().arg("conformance").arg(dir.path()).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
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
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("f.png");
    let out = bin()
        .args([
            "render",
            "--env",
            "MiniGrid-FourRooms-v0",
            "--seed",
            "3",
            "--tile",
            "8",
            "--out",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (19 * 8, 19 * 8));
}

#[test]
fn bad_inputs_fail_with_clear_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("bad.txt");
    std::fs::write(&map, "#####\n#>..#\n###\n").unwrap();
    let png = dir.path().join("never.png");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "render".into(),
                "--map".into(),
                map.display().to_string(),
                "--out".into(),
                png.display().to_string(),
            ],
            "bad.txt:3: row has 3 cells",
        ),
        (
            vec![
                "render".into(),
                "--env".into(),
                "MiniGrid-Nope-v0".into(),
                "--out".into(),
                png.display().to_string(),
            ],
            "MiniGrid-Nope-v0",
        ),
        (
            vec!["bench".into(), "env".into(), "--steps".into(), "0".into()],
            "--steps",
        ),
        (vec!["bench".into(), "nothing".into()], "unknown benchmark"),
        (
            vec![
                "conformance".into(),
                dir.path().join("missing").display().to_string(),
            ],
            "no such file",
        ),
    ];
    for (args, want) in cases {
        let out = bin().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!png.exists());
}
