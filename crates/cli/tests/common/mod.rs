//! What the CLI's whole-job tests share: running the `frontier-nav` binary in a scratch folder,
//! reading what it printed, and the tiny training configs under `tests/data/` (which
//! `scripts/behaviour_outputs.sh` trains with too).
#![allow(dead_code)] // each test file uses a part of it

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `train local` in seconds (`tests/data/tiny_local.toml`).
pub const TINY_LOCAL: &str = include_str!("../data/tiny_local.toml");
/// An `[imitation]` phase to append to [`TINY_LOCAL`] (`tests/data/tiny_local_imitation.toml`).
pub const TINY_LOCAL_IMITATION: &str = include_str!("../data/tiny_local_imitation.toml");
/// `train frontier` in seconds (`tests/data/tiny_frontier.toml`).
pub const TINY_FRONTIER: &str = include_str!("../data/tiny_frontier.toml");
/// `train global` in seconds: four updates of 4 envs x 32 proposals, validation every 2
/// updates on 200 proposals (`tests/data/tiny_global.toml`).
pub const TINY_GLOBAL: &str = include_str!("../data/tiny_global.toml");

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_frontier-nav"))
}

/// Runs `cmd` to its end, whatever its exit status.
pub fn output(cmd: &mut Command) -> Output {
    cmd.output()
        .unwrap_or_else(|e| panic!("{cmd:?} did not start: {e}"))
}

/// Runs `cmd` and asserts that it succeeds; the message names the command and what it printed.
pub fn run(cmd: &mut Command) -> Output {
    let o = output(cmd);
    assert!(
        o.status.success(),
        "{cmd:?} failed ({}):\n{}\n{}",
        o.status,
        stderr(&o),
        stdout(&o)
    );
    o
}

/// Runs `cmd` and asserts that it fails.
pub fn run_fail(cmd: &mut Command) -> Output {
    let o = output(cmd);
    assert!(!o.status.success(), "{cmd:?} should fail: {}", stdout(&o));
    o
}

/// What the command printed on stdout.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// What the command printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Stdout as exactly one line of JSON.
pub fn json(o: &Output) -> serde_json::Value {
    let out = stdout(o);
    assert_eq!(out.trim().lines().count(), 1, "one line of JSON: {out}");
    serde_json::from_str(out.trim()).expect("valid JSON")
}

/// Every line of a JSON-lines file (a run's `metrics.jsonl`).
pub fn jsonl(path: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// Asserts that the JSON object `v` has every one of `keys`.
pub fn assert_keys(v: &serde_json::Value, keys: &[&str]) {
    for k in keys {
        assert!(v.get(k).is_some(), "missing {k:?} in {v}");
    }
}

/// Asserts that every one of `files` exists in `dir`.
pub fn assert_files(dir: &Path, files: &[&str]) {
    for f in files {
        assert!(dir.join(f).exists(), "{f} missing in {}", dir.display());
    }
}

/// A temporary folder that the binary runs in, so relative paths in its arguments land there.
pub struct Scratch(tempfile::TempDir);

impl Scratch {
    /// A new, empty folder, removed when dropped.
    pub fn new() -> Self {
        Scratch(tempfile::tempdir().unwrap())
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        self.0.path()
    }

    /// A path inside the folder.
    pub fn join(&self, rel: impl AsRef<Path>) -> PathBuf {
        self.path().join(rel)
    }

    /// Writes a file into the folder and returns its path.
    pub fn write(&self, rel: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let p = self.join(rel);
        std::fs::write(&p, contents).unwrap();
        p
    }

    /// The binary, run in this folder, with the whitespace-separated words of `line` as its
    /// first arguments (add paths with `.arg`).
    pub fn cmd(&self, line: &str) -> Command {
        let mut c = bin();
        c.args(line.split_whitespace()).current_dir(self.path());
        c
    }

    /// [`Scratch::cmd`] with the words of `before`, then `path` as one argument (a path may hold
    /// spaces), then the words of `after`.
    pub fn cmd_path(&self, before: &str, path: impl AsRef<OsStr>, after: &str) -> Command {
        let mut c = self.cmd(before);
        c.arg(path).args(after.split_whitespace());
        c
    }

    /// [`run`] of [`Scratch::cmd`].
    pub fn run(&self, line: &str) -> Output {
        run(&mut self.cmd(line))
    }

    /// [`run_fail`] of [`Scratch::cmd`].
    pub fn run_fail(&self, line: &str) -> Output {
        run_fail(&mut self.cmd(line))
    }

    /// [`json`] of a successful [`Scratch::cmd`].
    pub fn run_json(&self, line: &str) -> serde_json::Value {
        json(&self.run(line))
    }
}

/// `train TRAINER` with the config `text` in `file` fails, names the file and `key`, and
/// writes no run folder.
pub fn assert_config_rejected(t: &Scratch, trainer: &str, file: &str, text: &str, key: &str) {
    t.write(file, text);
    let o = t.run_fail(&format!("train {trainer} --config {file} --out rejected"));
    let err = stderr(&o);
    assert!(err.contains(file) && err.contains(key), "{err}");
    assert!(!t.join("rejected").exists(), "a run folder for {file}");
}
