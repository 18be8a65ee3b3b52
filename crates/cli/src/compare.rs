//! `frontier-nav compare`: two explorers on the same seeds, paired. It reads two
//! `explore --episodes-out` files and prints the ratio of their mean steps with a 95% paired
//! bootstrap interval, and how often each explorer is the shorter one.
//!
//! Why: the ratios in the README's tables ("0.989x nearest-frontier") are means over 30-1000
//! episodes whose lengths vary by 5-20% from map to map, and whether 0.989 differs from 1.0
//! depends on that spread. Resampling the *seeds* (one index drawn for both explorers) keeps
//! the pairing: each explorer's map-to-map spread cancels in the ratio, and only the
//! per-map differences remain.
//!
//! The ratio is `mean(other) / mean(base)` over all episodes. An uncovered episode counts the
//! steps it took, which is its budget, as the validation in `train frontier` counts it. The
//! interval is the 2.5 and 97.5 percentiles of the ratio over `--resamples` bootstrap draws of
//! the seeds, from a ChaCha8 stream seeded by `--seed`, so it is reproducible.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

/// Arguments of `compare`.
#[derive(clap::Args)]
#[command(
    after_help = "With --json, prints one object: {\"base\", \"other\" (the files), \"episodes\", \
    \"base_mean\", \"other_mean\", \"base_covered\", \"other_covered\", \"ratio\", \
    \"ratio_ci95\": [lo, hi], \"other_shorter\", \"equal\", \"other_longer\" (episode counts), \
    \"resamples\", \"seed\"}."
)]
pub struct Args {
    /// The reference explorer's `explore --episodes-out` file.
    base: PathBuf,
    /// The explorer compared with it, on the same seeds.
    other: PathBuf,
    /// Bootstrap resamples of the seeds (at least 100).
    #[arg(long, default_value_t = 10_000)]
    resamples: usize,
    /// Seed of the bootstrap's random stream.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// One episode of an `--episodes-out` file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    /// Low-level steps taken.
    pub steps: u32,
    /// Whether it ended covered.
    pub covered: bool,
}

/// The header line of an `--episodes-out` file.
pub const HEADER: &str = "seed,covered,steps,decisions,coverage";

/// The text of an `--episodes-out` file: [`HEADER`], then one line per episode.
pub fn episodes_csv(stats: &[fnav_mapping::EpisodeStats]) -> String {
    let mut out = String::with_capacity(32 * (stats.len() + 1));
    out.push_str(HEADER);
    out.push('\n');
    for s in stats {
        out.push_str(&format!(
            "{},{},{},{},{:.6}\n",
            s.seed, s.covered as u8, s.steps, s.decisions, s.coverage
        ));
    }
    out
}

/// Reads an `--episodes-out` file: seed -> episode. Errors name the file and the line.
pub fn read_episodes(path: &Path) -> Result<BTreeMap<u64, Episode>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some(HEADER) {
        bail!(
            "{}: the first line must be `{HEADER}` (an explore --episodes-out file)",
            path.display()
        );
    }
    let mut out = BTreeMap::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let n = i + 2;
        let f: Vec<&str> = line.trim().split(',').collect();
        if f.len() != 5 {
            bail!(
                "{} line {n}: {} fields, want 5 ({HEADER})",
                path.display(),
                f.len()
            );
        }
        let field = |k: usize, what: &str| -> Result<u64> {
            f[k].parse::<u64>().with_context(|| {
                format!(
                    "{} line {n}: {what} {:?} is not a count",
                    path.display(),
                    f[k]
                )
            })
        };
        let seed = field(0, "seed")?;
        let covered = match f[1] {
            "0" => false,
            "1" => true,
            v => bail!("{} line {n}: covered {v:?} must be 0 or 1", path.display()),
        };
        let steps = u32::try_from(field(2, "steps")?)
            .with_context(|| format!("{} line {n}: steps out of range", path.display()))?;
        if out.insert(seed, Episode { steps, covered }).is_some() {
            bail!("{} line {n}: seed {seed} appears twice", path.display());
        }
    }
    if out.is_empty() {
        bail!("{}: no episodes", path.display());
    }
    Ok(out)
}

/// The paired comparison of `other` against `base` (same length, episode `i` of both on the
/// same seed).
#[derive(Clone, Debug, PartialEq)]
pub struct Paired {
    /// `mean(other) / mean(base)`.
    pub ratio: f64,
    /// 2.5 and 97.5 percentiles of the ratio over bootstrap resamples of the episodes.
    pub ci95: (f64, f64),
    /// Episodes where `other` took fewer, as many and more steps than `base`.
    pub shorter_equal_longer: (usize, usize, usize),
}

/// The paired ratio of means and its percentile bootstrap interval (`resamples` draws of
/// `base.len()` indices with replacement, the same indices for both).
///
/// # Panics
/// If the lengths differ, are zero, or `base` sums to zero.
pub fn paired(base: &[u32], other: &[u32], resamples: usize, seed: u64) -> Paired {
    assert!(!base.is_empty() && base.len() == other.len());
    let sum = |v: &[u32]| v.iter().map(|&x| x as f64).sum::<f64>();
    let ratio = sum(other) / sum(base);
    let n = base.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draws: Vec<f64> = (0..resamples)
        .map(|_| {
            let (mut a, mut b) = (0u64, 0u64);
            for _ in 0..n {
                let i = rng.random_range(0..n);
                a += base[i] as u64;
                b += other[i] as u64;
            }
            b as f64 / a as f64
        })
        .collect();
    draws.sort_by(f64::total_cmp);
    let at = |q: f64| draws[((q * (resamples - 1) as f64).round() as usize).min(resamples - 1)];
    let mut sel = (0, 0, 0);
    for (&a, &b) in base.iter().zip(other) {
        match b.cmp(&a) {
            std::cmp::Ordering::Less => sel.0 += 1,
            std::cmp::Ordering::Equal => sel.1 += 1,
            std::cmp::Ordering::Greater => sel.2 += 1,
        }
    }
    Paired {
        ratio,
        ci95: (at(0.025), at(0.975)),
        shorter_equal_longer: sel,
    }
}

/// Runs `compare`.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.resamples < 100 {
        bail!("--resamples {} must be at least 100", args.resamples);
    }
    let (a, b) = (read_episodes(&args.base)?, read_episodes(&args.other)?);
    if let Some(s) = a.keys().find(|s| !b.contains_key(s)) {
        bail!(
            "{} has seed {s} but {} does not: compare needs the same seeds",
            args.base.display(),
            args.other.display()
        );
    }
    if let Some(s) = b.keys().find(|s| !a.contains_key(s)) {
        bail!(
            "{} has seed {s} but {} does not: compare needs the same seeds",
            args.other.display(),
            args.base.display()
        );
    }
    let steps = |m: &BTreeMap<u64, Episode>| m.values().map(|e| e.steps).collect::<Vec<u32>>();
    let (sa, sb) = (steps(&a), steps(&b));
    if sa.iter().all(|&s| s == 0) {
        bail!("{}: every episode took 0 steps", args.base.display());
    }
    let p = paired(&sa, &sb, args.resamples, args.seed);
    let mean = |v: &[u32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let covered = |m: &BTreeMap<u64, Episode>| m.values().filter(|e| e.covered).count();
    let (s, e, l) = p.shorter_equal_longer;
    if args.json {
        println!(
            "{}",
            json!({
                "base": args.base.display().to_string(),
                "other": args.other.display().to_string(),
                "episodes": sa.len(),
                "base_mean": mean(&sa),
                "other_mean": mean(&sb),
                "base_covered": covered(&a),
                "other_covered": covered(&b),
                "ratio": p.ratio,
                "ratio_ci95": [p.ci95.0, p.ci95.1],
                "other_shorter": s,
                "equal": e,
                "other_longer": l,
                "resamples": args.resamples,
                "seed": args.seed,
            })
        );
    } else {
        println!(
            "{} episodes | base {:.1} steps ({} covered) | other {:.1} steps ({} covered) | \
             ratio {:.4} (95% paired bootstrap {:.4}-{:.4}) | other shorter on {s}, equal on \
             {e}, longer on {l}",
            sa.len(),
            mean(&sa),
            covered(&a),
            mean(&sb),
            covered(&b),
            p.ratio,
            p.ci95.0,
            p.ci95.1
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps of `n` maps: a map-to-map spread of about 20% around 1000.
    fn maps(n: usize, seed: u64) -> Vec<u32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| rng.random_range(800..1200)).collect()
    }

    #[test]
    fn the_same_explorer_is_ratio_one_with_no_spread() {
        let a = maps(50, 1);
        let p = paired(&a, &a, 500, 0);
        assert_eq!((p.ratio, p.ci95), (1.0, (1.0, 1.0)));
        assert_eq!(p.shorter_equal_longer, (0, 50, 0));
    }

    /// A constant per-map factor is recovered exactly, whatever the map-to-map spread: the
    /// pairing cancels it, which an unpaired interval would not.
    #[test]
    fn a_constant_factor_has_a_tight_interval_despite_the_spread() {
        let a: Vec<u32> = maps(40, 2).iter().map(|&x| x * 10).collect();
        let b: Vec<u32> = a.iter().map(|&x| x * 9 / 10).collect();
        let p = paired(&a, &b, 1000, 3);
        assert!((p.ratio - 0.9).abs() < 1e-12, "{p:?}");
        assert!(p.ci95.1 - p.ci95.0 < 1e-9, "{p:?}");
        assert_eq!(p.shorter_equal_longer, (40, 0, 0));
    }

    /// Per-map noise of 5% around a true factor of 0.97: the 95% interval holds 0.97 in about
    /// 95 of 100 independent experiments (at least 88, a loose binomial bound), and shrinks
    /// about as 1 / sqrt(n).
    #[test]
    fn the_interval_covers_the_true_factor_and_shrinks_with_episodes() {
        let trial = |n: usize, seed: u64| {
            let a = maps(n, seed);
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xabc);
            let b: Vec<u32> = a
                .iter()
                .map(|&x| (x as f64 * 0.97 * (1.0 + rng.random_range(-0.0866..0.0866))) as u32)
                .collect();
            paired(&a, &b, 400, seed)
        };
        let covered = (0..100)
            .filter(|&s| {
                let p = trial(60, s);
                p.ci95.0 <= 0.97 && 0.97 <= p.ci95.1
            })
            .count();
        assert!(covered >= 88, "{covered} of 100");
        let width = |n| {
            (0..10)
                .map(|s| {
                    let p = trial(n, 1000 + s);
                    p.ci95.1 - p.ci95.0
                })
                .sum::<f64>()
        };
        let (w1, w4) = (width(50), width(200));
        assert!(w4 < 0.65 * w1 && w4 > 0.35 * w1, "{w1} {w4}");
    }

    #[test]
    fn episode_files_round_trip_and_bad_ones_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let stats: Vec<fnav_mapping::EpisodeStats> = (0..3)
            .map(|i| fnav_mapping::EpisodeStats {
                seed: 100 + i,
                covered: i != 1,
                steps: 50 + i as u32,
                decisions: 7,
                coverage: 0.5,
                ..Default::default()
            })
            .collect();
        let path = dir.path().join("a.csv");
        std::fs::write(&path, episodes_csv(&stats)).unwrap();
        let back = read_episodes(&path).unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(
            back[&101],
            Episode {
                steps: 51,
                covered: false
            }
        );
        for (text, want) in [
            ("seed,steps\n", "first line"),
            (
                &format!("{HEADER}\n1,1,5,2,1.0\n1,1,6,2,1.0\n"),
                "line 3: seed 1 appears twice",
            ),
            (&format!("{HEADER}\n1,2,5,2,1.0\n"), "line 2: covered"),
            (&format!("{HEADER}\n1,1,x,2,1.0\n"), "line 2: steps"),
            (&format!("{HEADER}\n1,1,5\n"), "line 2: 3 fields"),
            (&format!("{HEADER}\n"), "no episodes"),
        ] {
            std::fs::write(&path, text).unwrap();
            let e = format!("{:#}", read_episodes(&path).unwrap_err());
            assert!(e.contains("a.csv") && e.contains(want), "{e}");
        }
    }
}
