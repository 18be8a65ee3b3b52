//! Pieces the label diagnostics (`label_noise`, `label_bias`) share.

use fnav_tasks::frontier_task::FrontierTask;

/// Pearson correlation of `a` and `b`.
pub fn corr(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Nearest-frontier's steps to finish `t`'s episode from where it is (on a copy).
pub fn nearest_frontier_steps(t: &FrontierTask) -> u32 {
    let mut nf = t.clone();
    while !nf.done() {
        nf.step(0).expect("a candidate");
    }
    nf.steps()
}
