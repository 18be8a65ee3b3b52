//! MiniGrid reference traces: parsing and step-by-step replay (the conformance check).
//!
//! A trace (see `reference/minigrid/README.md`) records MiniGrid's grid and pose after
//! `reset(seed)`, then every step's action and everything MiniGrid returned. [`replay`] loads the
//! recorded state, steps our [`Env`] with the same actions and compares every field, reporting
//! the first mismatch. [`check_reset`] also checks that our own `reset(seed)` reproduces the
//! recorded grid and pose, for the layouts that are seed-compatible with MiniGrid.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::action::Action;
use crate::cell::{Cell, Color, DoorState, Object};
use crate::env::{Env, State};
use crate::error::{Error, Result};
use crate::grid::{Dir, Grid, Pos};

/// One recorded step.
#[derive(Clone, Debug, Deserialize)]
pub struct TraceStep {
    /// Action index 0..=6.
    pub action: u32,
    /// `obs["image"]` after the step, `[i][j][3]`.
    pub obs: Vec<Vec<[u8; 3]>>,
    /// Pose after the step.
    pub agent_pos: [i32; 2],
    /// Heading after the step.
    pub agent_dir: u8,
    /// Reward returned by `env.step`.
    pub reward: f64,
    /// `terminated` returned by `env.step`.
    pub terminated: bool,
    /// `truncated` returned by `env.step`.
    pub truncated: bool,
    /// Carried object after the step.
    pub carrying: Option<[u8; 3]>,
    /// Grid cells that changed during the step, `[x, y, o, c, s]`, sorted by x then y.
    pub grid_diff: Vec<[i64; 5]>,
}

/// A whole trace file.
#[derive(Clone, Debug, Deserialize)]
pub struct Trace {
    /// Format version (1).
    pub format_version: u32,
    /// The MiniGrid id.
    pub env_id: String,
    /// Seed given to `reset`.
    pub seed: u64,
    /// Grid width.
    pub width: usize,
    /// Grid height.
    pub height: usize,
    /// Truncation limit in force.
    pub max_steps: u32,
    /// View side (7).
    pub agent_view_size: usize,
    /// `see_through_walls` in force.
    pub see_through_walls: bool,
    /// `grid.encode()` after reset, `[x][y][3]`.
    pub grid: Vec<Vec<[u8; 3]>>,
    /// Start position.
    pub agent_pos: [i32; 2],
    /// Start heading.
    pub agent_dir: u8,
    /// Observation returned by reset.
    pub initial_obs: Vec<Vec<[u8; 3]>>,
    /// The steps.
    pub steps: Vec<TraceStep>,
    /// Number of steps.
    pub num_steps: usize,
    /// How the last step ended.
    pub r#final: String,
    /// MiniGrid's `OBJECT_TO_IDX`.
    pub object_to_idx: BTreeMap<String, u8>,
    /// MiniGrid's `COLOR_TO_IDX`.
    pub color_to_idx: BTreeMap<String, u8>,
    /// MiniGrid's `STATE_TO_IDX`.
    pub state_to_idx: BTreeMap<String, u8>,
    /// MiniGrid's `DIR_TO_VEC`.
    pub dir_to_vec: Vec<[i32; 2]>,
}

/// The first difference between MiniGrid's trace and our replay.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// `None` for the reset (initial observation, tables, layout), else the 0-based step index.
    pub step: Option<usize>,
    /// The field that differs (`obs[3][5]`, `reward`, `grid_diff`, ...).
    pub field: String,
    /// What MiniGrid recorded.
    pub expected: String,
    /// What we produced.
    pub got: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.step {
            Some(s) => write!(f, "step {s}")?,
            None => write!(f, "reset")?,
        }
        write!(
            f,
            ": {} expected {} got {}",
            self.field, self.expected, self.got
        )
    }
}

impl Trace {
    /// Reads and parses a trace file; errors name the file.
    pub fn load(path: &Path) -> Result<Trace> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Trace::parse(&text, path)
    }

    /// Parses trace JSON (`path` is only used in error messages) and checks its shape.
    pub fn parse(text: &str, path: &Path) -> Result<Trace> {
        let err = |line: Option<usize>, msg: String| Error::Parse {
            path: path.to_path_buf(),
            line,
            msg,
        };
        let t: Trace =
            serde_json::from_str(text).map_err(|e| err(Some(e.line()), e.to_string()))?;
        if t.format_version != 1 {
            return Err(err(
                None,
                format!("format_version {} (only 1 is known)", t.format_version),
            ));
        }
        // A trace of an env we do not know checks nothing: refuse it rather than pass it.
        let layout = crate::layout::make(&t.env_id)
            .map_err(|e| err(None, format!("unknown env_id {:?}: {e}", t.env_id)))?;
        if layout.size() != (t.width, t.height) {
            return Err(err(
                None,
                format!(
                    "{} is {}x{}, but the trace is {}x{}",
                    t.env_id,
                    layout.size().0,
                    layout.size().1,
                    t.width,
                    t.height
                ),
            ));
        }
        if t.grid.len() != t.width || t.grid.iter().any(|c| c.len() != t.height) {
            return Err(err(None, format!("grid is not {}x{}", t.width, t.height)));
        }
        if t.steps.len() != t.num_steps {
            return Err(err(
                None,
                format!("num_steps {} but {} steps", t.num_steps, t.steps.len()),
            ));
        }
        let v = t.agent_view_size;
        let square = |o: &Vec<Vec<[u8; 3]>>| o.len() == v && o.iter().all(|c| c.len() == v);
        if !square(&t.initial_obs) || !t.steps.iter().all(|s| square(&s.obs)) {
            return Err(err(None, format!("an observation is not {v}x{v}")));
        }
        Ok(t)
    }

    /// The recorded post-reset state.
    pub fn initial_state(&self) -> Result<State> {
        Ok(State {
            grid: Grid::from_encoding(&self.grid)?,
            agent_pos: Pos::new(self.agent_pos[0], self.agent_pos[1]),
            agent_dir: Dir::from_index(self.agent_dir)?,
            carrying: None,
            step_count: 0,
            max_steps: self.max_steps,
            see_through_walls: self.see_through_walls,
        })
    }
}

fn fmt_cell(c: [u8; 3]) -> String {
    format!("[{}, {}, {}]", c[0], c[1], c[2])
}

fn mismatch(
    step: Option<usize>,
    field: impl Into<String>,
    e: impl ToString,
    g: impl ToString,
) -> Mismatch {
    Mismatch {
        step,
        field: field.into(),
        expected: e.to_string(),
        got: g.to_string(),
    }
}

fn compare_obs(
    step: Option<usize>,
    want: &[Vec<[u8; 3]>],
    got: &[Vec<[u8; 3]>],
) -> Option<Mismatch> {
    for (i, col) in want.iter().enumerate() {
        for (j, &w) in col.iter().enumerate() {
            if got[i][j] != w {
                return Some(mismatch(
                    step,
                    format!("obs[{i}][{j}]"),
                    fmt_cell(w),
                    fmt_cell(got[i][j]),
                ));
            }
        }
    }
    None
}

/// Checks MiniGrid's encoding tables in the trace against our enums.
pub fn check_tables(t: &Trace) -> Option<Mismatch> {
    let mut want: BTreeMap<String, u8> = Object::ALL
        .iter()
        .map(|o| (o.name().to_string(), *o as u8))
        .collect();
    if t.object_to_idx != want {
        return Some(mismatch(
            None,
            "object_to_idx",
            format!("{:?}", t.object_to_idx),
            format!("{want:?}"),
        ));
    }
    want = Color::ALL
        .iter()
        .map(|c| (c.name().to_string(), *c as u8))
        .collect();
    if t.color_to_idx != want {
        return Some(mismatch(
            None,
            "color_to_idx",
            format!("{:?}", t.color_to_idx),
            format!("{want:?}"),
        ));
    }
    want = DoorState::ALL
        .iter()
        .map(|s| (s.name().to_string(), *s as u8))
        .collect();
    if t.state_to_idx != want {
        return Some(mismatch(
            None,
            "state_to_idx",
            format!("{:?}", t.state_to_idx),
            format!("{want:?}"),
        ));
    }
    let dirs: Vec<[i32; 2]> = Dir::ALL.iter().map(|d| [d.vec().x, d.vec().y]).collect();
    if t.dir_to_vec != dirs {
        return Some(mismatch(
            None,
            "dir_to_vec",
            format!("{:?}", t.dir_to_vec),
            format!("{dirs:?}"),
        ));
    }
    None
}

/// Checks that our `reset(seed)` for the trace's id gives the recorded grid and pose.
///
/// Returns `Ok(None)` on a match, `Ok(Some(..))` on the first differing cell or pose field.
pub fn check_reset(t: &Trace) -> Result<Option<Mismatch>> {
    let layout = crate::layout::make(&t.env_id)?;
    let mut env = Env::new(layout, t.agent_view_size)?;
    env.reset(t.seed);
    let want = Grid::from_encoding(&t.grid)?;
    let got = env.grid();
    if (got.width(), got.height()) != (want.width(), want.height()) {
        return Ok(Some(mismatch(
            None,
            "reset size",
            format!("{}x{}", want.width(), want.height()),
            format!("{}x{}", got.width(), got.height()),
        )));
    }
    for x in 0..want.width() as i32 {
        for y in 0..want.height() as i32 {
            let p = Pos::new(x, y);
            if want.get(p) != got.get(p) {
                return Ok(Some(mismatch(
                    None,
                    format!("reset grid[{x}][{y}]"),
                    fmt_cell(want.get(p).encode()),
                    fmt_cell(got.get(p).encode()),
                )));
            }
        }
    }
    let pos = env.agent_pos();
    if [pos.x, pos.y] != t.agent_pos {
        return Ok(Some(mismatch(
            None,
            "reset agent_pos",
            format!("{:?}", t.agent_pos),
            format!("{:?}", [pos.x, pos.y]),
        )));
    }
    if env.agent_dir() as u8 != t.agent_dir {
        return Ok(Some(mismatch(
            None,
            "reset agent_dir",
            t.agent_dir,
            env.agent_dir() as u8,
        )));
    }
    Ok(None)
}

/// Replays the trace from its recorded state and returns the first mismatch, if any.
///
/// Errors only when the trace itself is not a valid MiniGrid state (bad encodings, agent in a
/// wall, unknown action); those are malformed files, not conformance failures.
pub fn replay(t: &Trace) -> Result<Option<Mismatch>> {
    if let Some(m) = check_tables(t) {
        return Ok(Some(m));
    }
    let mut env = Env::from_state(t.initial_state()?, t.agent_view_size)?;
    if let Some(m) = compare_obs(None, &t.initial_obs, &env.observation()) {
        return Ok(Some(m));
    }
    for (k, s) in t.steps.iter().enumerate() {
        let before = env.grid().clone();
        let out = env.step(Action::from_index(s.action)?);
        let st = Some(k);
        if let Some(m) = compare_obs(st, &s.obs, &env.observation()) {
            return Ok(Some(m));
        }
        let pos = env.agent_pos();
        if [pos.x, pos.y] != s.agent_pos {
            return Ok(Some(mismatch(
                st,
                "agent_pos",
                format!("{:?}", s.agent_pos),
                format!("{:?}", [pos.x, pos.y]),
            )));
        }
        if env.agent_dir() as u8 != s.agent_dir {
            return Ok(Some(mismatch(
                st,
                "agent_dir",
                s.agent_dir,
                env.agent_dir() as u8,
            )));
        }
        if out.reward.to_bits() != s.reward.to_bits() {
            return Ok(Some(mismatch(
                st,
                "reward",
                format!("{:?}", s.reward),
                format!("{:?}", out.reward),
            )));
        }
        if out.terminated != s.terminated {
            return Ok(Some(mismatch(
                st,
                "terminated",
                s.terminated,
                out.terminated,
            )));
        }
        if out.truncated != s.truncated {
            return Ok(Some(mismatch(st, "truncated", s.truncated, out.truncated)));
        }
        let carrying = env.carrying().map(Cell::encode);
        if carrying != s.carrying {
            return Ok(Some(mismatch(
                st,
                "carrying",
                format!("{:?}", s.carrying),
                format!("{carrying:?}"),
            )));
        }
        let mut diff = Vec::new();
        let g = env.grid();
        for x in 0..g.width() as i32 {
            for y in 0..g.height() as i32 {
                let p = Pos::new(x, y);
                if before.get(p) != g.get(p) {
                    let e = g.get(p).encode();
                    diff.push([x as i64, y as i64, e[0] as i64, e[1] as i64, e[2] as i64]);
                }
            }
        }
        if diff != s.grid_diff {
            return Ok(Some(mismatch(
                st,
                "grid_diff",
                format!("{:?}", s.grid_diff),
                format!("{diff:?}"),
            )));
        }
    }
    let last = t.steps.last();
    let fin = match last {
        Some(s) if s.terminated && s.truncated => "terminated+truncated",
        Some(s) if s.terminated => "terminated",
        Some(s) if s.truncated => "truncated",
        _ => "running",
    };
    if fin != t.r#final {
        return Ok(Some(mismatch(
            t.steps.len().checked_sub(1),
            "final",
            &t.r#final,
            fin,
        )));
    }
    Ok(None)
}

/// The trace files named by `paths`: each folder's `*.json` files (sorted) and each file as
/// given, in order.
///
/// Every path must check something: a missing path, a folder with no `*.json` file and a path
/// that is neither a file nor a folder (`/dev/null`) are each an [`Error::Parse`] naming it (an
/// unreadable one an [`Error::Io`]), so conformance never reports "0 passed, 0 failed" as a pass.
pub fn trace_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let bad = |p: &Path, msg: &str| Error::Parse {
        path: p.to_path_buf(),
        line: None,
        msg: msg.into(),
    };
    let mut files = Vec::new();
    if paths.is_empty() {
        return Err(bad(
            Path::new("conformance"),
            "no trace files or folders given",
        ));
    }
    for p in paths {
        let io = |source| Error::Io {
            path: p.clone(),
            source,
        };
        let meta = std::fs::metadata(p).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => bad(p, "no such file or folder"),
            _ => io(e),
        })?;
        if meta.is_dir() {
            let mut found = Vec::new();
            for e in std::fs::read_dir(p).map_err(io)? {
                let f = e.map_err(io)?.path();
                if f.extension().is_some_and(|x| x == "json") {
                    found.push(f);
                }
            }
            if found.is_empty() {
                return Err(bad(
                    p,
                    "folder holds no trace files (*.json): nothing to check",
                ));
            }
            found.sort();
            files.extend(found);
        } else if meta.is_file() {
            files.push(p.clone());
        } else {
            return Err(bad(
                p,
                "not a trace file or a folder (a device, socket or pipe)",
            ));
        }
    }
    Ok(files)
}

/// Loads one trace file, replays it and, when `check_reset` is set and the id is
/// [`seed_compatible`], checks our `reset(seed)` too: `Ok(None)` is a pass, `Ok(Some(..))` the
/// first mismatch, an error a file that is not a valid trace (including an unknown `env_id`).
///
/// Every error names the file (a state the trace cannot hold, e.g. an agent in a wall, as
/// `FILE: invalid state: ...`).
pub fn check_file(path: &Path, check_reset: bool) -> Result<Option<Mismatch>> {
    let t = Trace::load(path)?;
    let named = |e: Error| match e {
        Error::Parse { .. } | Error::Io { .. } => e,
        other => Error::Parse {
            path: path.to_path_buf(),
            line: None,
            msg: other.to_string(),
        },
    };
    let m = replay(&t).map_err(named)?;
    if m.is_none() && check_reset && seed_compatible(&t.env_id) {
        return self::check_reset(&t).map_err(named);
    }
    Ok(m)
}

/// The ids whose `reset(seed)` is checked against MiniGrid by [`check_reset`] during
/// conformance: the families whose generation is implemented draw for draw.
pub fn seed_compatible(env_id: &str) -> bool {
    [
        "MiniGrid-FourRooms-",
        "MiniGrid-Empty-",
        "MiniGrid-DoorKey-",
        "MiniGrid-MultiRoom-",
    ]
    .iter()
    .any(|p| env_id.starts_with(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference(name: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/reference/minigrid")
            .join(name)
    }

    /// Issue 16 #9: a trace naming an env we do not know was replayed from its recorded state
    /// and counted as passed.
    #[test]
    fn a_trace_of_an_unknown_env_is_malformed_not_passed() {
        let src = std::fs::read_to_string(reference("empty8-route-seed1310.json")).unwrap();
        let mut doc: serde_json::Value = serde_json::from_str(&src).unwrap();
        assert!(Trace::parse(&src, Path::new("t.json")).is_ok());
        doc["env_id"] = "MiniGrid-Bogus-v9".into();
        let e = Trace::parse(&doc.to_string(), Path::new("t.json"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("t.json: unknown env_id \"MiniGrid-Bogus-v9\""),
            "{e}"
        );
        // A known id whose size is not the trace's is malformed too.
        doc["env_id"] = "MiniGrid-Empty-6x6-v0".into();
        let e = Trace::parse(&doc.to_string(), Path::new("t.json"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("MiniGrid-Empty-6x6-v0 is 6x6, but the trace is 8x8"),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("bogus.json");
        doc["env_id"] = "MiniGrid-Bogus-v9".into();
        std::fs::write(&f, doc.to_string()).unwrap();
        assert!(check_file(&f, true).is_err());
        assert_eq!(
            check_file(&reference("empty8-route-seed1310.json"), true).unwrap(),
            None
        );
    }

    /// Issue 16 #9: an empty folder gave "0 passed, 0 failed" with no reason, and `/dev/null`
    /// was "no such file".
    #[test]
    fn trace_files_refuses_paths_that_check_nothing() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("notes.txt"), "x").unwrap();
        let e = trace_files(&[dir.path().to_path_buf()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no trace files (*.json): nothing to check"),
            "{e}"
        );
        if Path::new("/dev/null").exists() {
            let e = trace_files(&[PathBuf::from("/dev/null")])
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("/dev/null: not a trace file or a folder"),
                "{e}"
            );
        }
        let e = trace_files(&[dir.path().join("missing")])
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("missing: no such file or folder"), "{e}");
        assert!(trace_files(&[]).is_err());
        let one = reference("empty8-route-seed1310.json");
        assert_eq!(trace_files(std::slice::from_ref(&one)).unwrap(), vec![one]);
        let all = trace_files(&[reference("")]).unwrap();
        assert_eq!(all.len(), 65);
        assert!(all.windows(2).all(|w| w[0] < w[1]));
    }

    /// Parser fuzzing: a real trace with one field set to an edge value is `Ok` (a pass or a
    /// mismatch) or an error naming the file, from parsing through replay and `check_reset`,
    /// never a panic.
    #[test]
    fn mutated_traces_never_panic() {
        let src = std::fs::read_to_string(reference("doorkey-scripted-v0-seed1510.json")).unwrap();
        let good: serde_json::Value = serde_json::from_str(&src).unwrap();
        let edges = [
            serde_json::json!(-1),
            serde_json::json!(0),
            serde_json::json!(1),
            serde_json::json!(255),
            serde_json::json!(1_000_000),
            serde_json::json!([]),
            serde_json::json!([0, 0]),
            serde_json::json!(null),
        ];
        let fields = [
            "/seed",
            "/width",
            "/height",
            "/max_steps",
            "/agent_view_size",
            "/agent_pos",
            "/agent_pos/0",
            "/agent_dir",
            "/grid",
            "/grid/0",
            "/grid/1/1",
            "/grid/1/1/0",
            "/grid/1/1/2",
            "/initial_obs",
            "/initial_obs/3/6/0",
            "/steps/0/action",
            "/steps/0/agent_dir",
            "/steps/0/carrying",
            "/steps/0/grid_diff",
            "/steps/0/obs/0",
            "/num_steps",
            "/dir_to_vec",
            "/object_to_idx/wall",
        ];
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("m.json");
        for field in fields {
            for v in &edges {
                let mut doc = good.clone();
                *doc.pointer_mut(field).unwrap() = v.clone();
                std::fs::write(&f, doc.to_string()).unwrap();
                let got = std::panic::catch_unwind(|| check_file(&f, true));
                match got {
                    Err(_) => panic!("{field} = {v} panicked"),
                    Ok(Err(e)) => assert!(e.to_string().contains("m.json"), "{field} = {v}: {e}"),
                    Ok(Ok(_)) => {}
                }
            }
        }
    }
}
