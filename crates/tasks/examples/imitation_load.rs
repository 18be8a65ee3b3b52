//! Load time and memory of the imitation set on a real expert dataset (a measurement, not a
//! test): `FNAV_EXPERT_DIR=data/expert-2k cargo run --release -p fnav-tasks --example
//! imitation_load` after `frontier-nav generate expert --episodes 2000 --seed 0 --out
//! data/expert-2k`.

use std::path::Path;

use fnav_tasks::frontier_task::{ImitationSet, RowLayout};

fn main() {
    let dir = std::env::var("FNAV_EXPERT_DIR").unwrap_or_else(|_| "data/expert-2k".into());
    let dir = Path::new(&dir);
    let hwm = || {
        std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("VmHWM"))
                    .map(str::to_string)
            })
            .unwrap_or_default()
    };
    let t0 = std::time::Instant::now();
    let set = match ImitationSet::load(dir, 32, None, RowLayout::default()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let dt = t0.elapsed();
    let cands: usize = (0..set.len).map(|i| set.count(i)).sum();
    let agree0 = (0..set.len).filter(|&i| set.label(i) == 0).count();
    println!(
        "{}: {} decisions ({} dropped), {} candidates ({:.2}/decision), labels at 0: {}, \
         load {:.2} s, heap {:.1} MB ({:.0} B/decision), peak RSS {}",
        dir.display(),
        set.len,
        set.dropped(),
        cands,
        cands as f64 / set.len as f64,
        agree0,
        dt.as_secs_f64(),
        set.heap_bytes() as f64 / 1e6,
        set.heap_bytes() as f64 / set.len as f64,
        hwm()
    );
}
