//! Prints a polar policy's proposals on one FourRooms seed, one line each: pose, action,
//! proposed cell, why it was wasted, coverage and the task's streak. This is how the two ways a
//! deterministic polar policy gets stuck were found (a wasted proposal repeated, and two used
//! proposals shuttling between seen cells).
//!
//! `cargo run --release -p fnav-learning --example polar_trace -- POLICY SEED [deterministic|sampled] [PROPOSALS]`

use std::path::Path;
use std::process::ExitCode;

use fnav_agents::global::load_polar_policy;
use fnav_learning::agent::{ActMode, Acted, Agent};
use fnav_tasks::global_task::GlobalTask;
use rand::SeedableRng;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("polar_trace: {e}");
            eprintln!("usage: polar_trace POLICY SEED [deterministic|sampled] [PROPOSALS]");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let [policy, seed, rest @ ..] = args else {
        return Err("POLICY and SEED are required".into());
    };
    let seed: u64 = seed.parse().map_err(|e| format!("SEED {seed:?}: {e}"))?;
    let mode = match rest.first().map(String::as_str) {
        None | Some("deterministic") => ActMode::Deterministic,
        Some("sampled") => ActMode::Sample,
        Some(m) => return Err(format!("unknown mode {m:?}").into()),
    };
    let proposals: u32 = match rest.get(1) {
        Some(n) => n.parse().map_err(|e| format!("PROPOSALS {n:?}: {e}"))?,
        None => 60,
    };
    let device = fnav_learning::default_device();
    let (net, cfg) = load_polar_policy(Path::new(policy), &device)?;
    let mut task = GlobalTask::new(cfg)?;
    task.reset(seed);
    let mut agent = Agent::new(&net, 1);
    let mut obs = vec![0.0; task.obs_layout().len()];
    let mut acted = Acted::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for n in 0..proposals {
        task.write_obs(&mut obs);
        agent.act(&obs, &[n == 0], None, mode, &mut rng, &mut acted);
        let (u, v) = (acted.continuous[0] as f64, acted.continuous[1] as f64);
        let pose = task.executor().map().agent();
        let out = task.step_polar(u, v);
        println!(
            "{n:4} at ({:2},{:2}) {:<5?} u {u:+.3} v {v:+.3} -> ({:2},{:2}) {:<13} coverage {:.3} streak {}",
            pose.pos.x,
            pose.pos.y,
            pose.dir,
            out.target.x,
            out.target.y,
            out.waste.map_or("used".to_string(), |w| format!("{w:?}")),
            task.executor().coverage().fraction(),
            task.waste_streak()
        );
        if out.covered || out.truncated {
            break;
        }
    }
    Ok(())
}
