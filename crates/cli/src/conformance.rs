//! `frontier-nav conformance DIR...`: replay MiniGrid's own traces step by step.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use fnav_world::trace;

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
    // Missing paths, empty folders and non-files (`/dev/null`) are errors: nothing unchecked passes.
    let files = trace::trace_files(&args.paths)?;
    let (mut passed, mut failed) = (0usize, 0usize);
    for f in &files {
        let name = f.display();
        let outcome = trace::check_file(f, args.check_reset);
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
