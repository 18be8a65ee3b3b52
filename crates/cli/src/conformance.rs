//! `frontier-nav conformance DIR...`: replay MiniGrid's own traces step by step.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use fnav_world::trace::{self, Trace};

/// Arguments of `conformance`.
#[derive(clap::Args)]
pub struct Args {
    /// Folders (or files) holding MiniGrid trace files (`*.json`).
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Also check that our `reset(seed)` reproduces each trace's layout (default: on).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    check_reset: bool,
}

/// Replays every trace; one line per failing case, then `conformance: N passed, M failed`.
/// Exit code 1 if any case failed or any file is malformed (every file is still checked).
pub fn run(args: Args) -> Result<ExitCode> {
    let mut files = Vec::new();
    for p in &args.paths {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x == "json"))
                .collect();
            found.sort();
            files.extend(found);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            bail!("{}: no such file or folder", p.display());
        }
    }
    let (mut passed, mut failed) = (0usize, 0usize);
    for f in &files {
        let name = f.display();
        let outcome = Trace::load(f).and_then(|t| {
            let m = trace::replay(&t)?;
            if m.is_none() && args.check_reset && trace::seed_compatible(&t.env_id) {
                return trace::check_reset(&t);
            }
            Ok(m)
        });
        match outcome {
            Ok(None) => passed += 1,
            Ok(Some(m)) => {
                failed += 1;
                println!("FAIL {name}: {m}");
            }
            Err(e) => {
                failed += 1;
                println!("FAIL {name}: malformed: {e}");
            }
        }
    }
    println!("conformance: {passed} passed, {failed} failed");
    Ok(if failed == 0 && passed > 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
