//! [`TrainingRun`]: the run folder every trainer writes, and what every trainer does with it
//! (burn's examples: a learner built from a config with a checkpointer).
//!
//! Settings layer as everywhere: built-in defaults → the TOML file → command-line overrides
//! ([`RunOptions`]), then [`RunConfig::validate`]. The resolved config is saved as
//! `config.toml` beside the run's outputs before anything is trained. A folder that already
//! holds a run is refused unless the run is resumed; a resumed run reads its saved
//! `config.toml` ([`TrainingRun::open`]). Training metrics go to `metrics.jsonl`
//! ([`MetricsLog`]), the trainer's state to `last.safetensors`, the best validated policy to
//! `best.safetensors` ([`Best`] keeps its score), and progress to a bar on a terminal or to
//! lines on stderr otherwise.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use fnav_learning::metrics::MetricsLog;
use indicatif::{ProgressBar, ProgressStyle};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::ResultExt;
use crate::{Result, bail};

/// What the command line gives a trainer.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// The run config (TOML); without it, the built-in defaults.
    pub config: Option<PathBuf>,
    /// The run folder.
    pub out: PathBuf,
    /// Continue the run in `out`.
    pub resume: bool,
    /// Master seed override (not with `resume`).
    pub seed: Option<u64>,
    /// Training-step override (total, or this session's, as the trainer documents).
    pub total_steps: Option<u64>,
}

/// A trainer's config: a documented serde struct with defaults and a `validate()`.
pub trait RunConfig: Serialize + DeserializeOwned + Default {
    /// Checks every section; the message names the field.
    fn validate(&self) -> Result<()>;

    /// Fills fields derived from others after loading (e.g. a network's input shape from the
    /// task); the default does nothing.
    fn complete(&mut self) {}

    /// Reads a TOML file, completes and validates it; errors name the file.
    fn load(path: &Path) -> Result<Self> {
        let mut cfg: Self = read_toml(path)?;
        cfg.complete();
        cfg.validate()
            .with_context(|| format!("config {}", path.display()))?;
        Ok(cfg)
    }

    /// The built-in defaults, completed.
    fn completed_default() -> Self {
        let mut cfg = Self::default();
        cfg.complete();
        cfg
    }
}

/// Reads and parses a TOML file; the errors name the file (the caller validates).
pub fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("config {}", path.display()))
}

/// Checkpoint cadence of a PPO stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CheckpointConfig {
    /// Write last.safetensors every this many updates, and after the last one (default: 10).
    pub every_updates: u64,
}

impl Default for CheckpointConfig {
    fn default() -> Self {
        CheckpointConfig { every_updates: 10 }
    }
}

/// A run folder and the habits of every trainer; see the module docs.
#[derive(Clone, Debug)]
pub struct TrainingRun {
    dir: PathBuf,
    resume: bool,
    tty: bool,
}

impl TrainingRun {
    fn at(opts: &RunOptions) -> TrainingRun {
        TrainingRun {
            dir: opts.out.clone(),
            resume: opts.resume,
            tty: std::io::stderr().is_terminal(),
        }
    }

    /// Resolves the config of a run in `opts.out`: on `resume`, the saved `config.toml`
    /// (`--config` is then ignored with a note, `--seed` refused); else `opts.config` or the
    /// defaults. `held` names the files whose presence means the folder holds a run already,
    /// which only `resume` may continue. Writes nothing ([`create_dir`](Self::create_dir) and
    /// [`save_config`](Self::save_config) do, once the trainer has checked the rest).
    pub fn open<C: RunConfig>(opts: &RunOptions, held: &[&str]) -> Result<(TrainingRun, C)> {
        let run = TrainingRun::at(opts);
        let config_path = run.path("config.toml");
        let cfg = if opts.resume {
            if opts.seed.is_some() {
                bail!(
                    "--seed cannot change a resumed run (its seed is in {})",
                    config_path.display()
                );
            }
            if opts.config.is_some() {
                eprintln!(
                    "note: --resume uses {}; --config is ignored",
                    config_path.display()
                );
            }
            C::load(&config_path)?
        } else {
            match &opts.config {
                Some(p) => C::load(p)?,
                None => C::completed_default(),
            }
        };
        if !opts.resume && held.iter().any(|f| run.path(f).exists()) {
            bail!(
                "{} already holds a run; pass --resume to continue it or choose another --out",
                run.dir.display()
            );
        }
        Ok((run, cfg))
    }

    /// A run in `opts.out` whose config comes from `opts.config` (or the defaults) also on
    /// resume, as `train local` does (its `--total-steps` caps a session, so a resumed run
    /// may change its config file); `last.safetensors` marks a run.
    pub fn open_with_config<C: RunConfig>(opts: &RunOptions) -> Result<(TrainingRun, C)> {
        let run = TrainingRun::at(opts);
        let cfg = match &opts.config {
            Some(p) => C::load(p)?,
            None => C::completed_default(),
        };
        Ok((run, cfg))
    }

    /// Checks that `last.safetensors` exists exactly when resuming.
    pub fn check_last(&self) -> Result<()> {
        let last = self.last();
        if self.resume && !last.exists() {
            bail!("--resume: {} does not exist", last.display());
        }
        if !self.resume && last.exists() {
            bail!(
                "{} already holds a run (last.safetensors); pass --resume or pick another --out",
                self.dir.display()
            );
        }
        Ok(())
    }

    /// Creates the folder.
    pub fn create_dir(&self) -> Result<()> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("creating {}", self.dir.display()))
    }

    /// Writes the resolved config as `config.toml` (atomically).
    pub fn save_config<C: RunConfig>(&self, cfg: &C) -> Result<()> {
        write_toml(&self.path("config.toml"), cfg)
    }

    /// Whether the run resumes.
    pub fn resuming(&self) -> bool {
        self.resume
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A file of the run.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// `last.safetensors`: the trainer's whole state.
    pub fn last(&self) -> PathBuf {
        self.path("last.safetensors")
    }

    /// `best.safetensors`: the best validated policy.
    pub fn best(&self) -> PathBuf {
        self.path("best.safetensors")
    }

    /// The metrics log `metrics.jsonl` (appended to on resume).
    pub fn metrics(&self) -> Result<MetricsLog> {
        Ok(MetricsLog::open(self.path("metrics.jsonl"))?)
    }

    /// The metrics log of a PPO run resumed at update `update` (`None`: a fresh run): lines
    /// logged after that checkpoint by the interrupted session are dropped first
    /// ([`MetricsLog::open_resumed`]), so no update appears twice.
    pub fn metrics_resumed(&self, update: Option<u64>) -> Result<MetricsLog> {
        let path = self.path("metrics.jsonl");
        Ok(match update {
            Some(u) => MetricsLog::open_resumed(path, u)?,
            None => MetricsLog::open(path)?,
        })
    }

    /// A progress bar of `len` units at `pos` drawn with `template` on a terminal, hidden
    /// otherwise.
    pub fn progress(&self, len: u64, pos: u64, template: &str) -> ProgressBar {
        let bar = if self.tty {
            ProgressBar::new(len)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_position(pos);
        bar
    }

    /// Whether progress is drawn as a bar (stderr is a terminal).
    pub fn tty(&self) -> bool {
        self.tty
    }

    /// Prints a line above the bar on a terminal, to stderr otherwise.
    pub fn say(&self, bar: &ProgressBar, msg: impl AsRef<str>) {
        if self.tty {
            bar.println(msg.as_ref());
        } else {
            eprintln!("{}", msg.as_ref());
        }
    }
}

/// Writes `value` as TOML to `path` atomically.
pub fn write_toml<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = toml::to_string_pretty(value).context("encoding the resolved config")?;
    write_atomic(path, text.as_bytes())
}

/// Writes bytes atomically ([`fnav_base::write_atomic`]); the error names the file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    fnav_base::write_atomic(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// The best validation score so far (larger is better for `S`'s order); see
/// [`Best::improves`].
#[derive(Clone, Debug, PartialEq)]
pub struct Best<S> {
    /// The best score, if any validation ran.
    pub score: Option<S>,
}

impl<S: PartialOrd + Clone> Best<S> {
    /// No score yet (or `score` from a resumed run).
    pub fn new(score: Option<S>) -> Self {
        Best { score }
    }

    /// Whether `score` beats the best so far; if so it becomes the best.
    pub fn improves(&mut self, score: &S) -> bool {
        let better = self.score.as_ref().is_none_or(|b| score > b);
        if better {
            self.score = Some(score.clone());
        }
        better
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Cfg {
        rate: f64,
        seed: u64,
    }

    impl RunConfig for Cfg {
        fn validate(&self) -> Result<()> {
            if self.rate < 0.0 {
                bail!("rate must be >= 0");
            }
            Ok(())
        }
    }

    #[test]
    fn a_run_folder_is_refused_twice_and_resumes_from_its_saved_config() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run");
        let given = dir.path().join("given.toml");
        std::fs::write(&given, "rate = 0.5\nseed = 3\n").unwrap();
        let opts = RunOptions {
            config: Some(given.clone()),
            out: out.clone(),
            ..RunOptions::default()
        };
        let (run, cfg) = TrainingRun::open::<Cfg>(&opts, &["config.toml"]).unwrap();
        run.create_dir().unwrap();
        run.save_config(&cfg).unwrap();
        let again = TrainingRun::open::<Cfg>(&opts, &["config.toml"]).unwrap_err();
        assert!(again.to_string().contains("already holds a run"), "{again}");
        // The resumed run reads the saved file, not a changed --config.
        std::fs::write(&given, "rate = 9.0\n").unwrap();
        let resume = RunOptions {
            resume: true,
            ..opts.clone()
        };
        let (_, back) = TrainingRun::open::<Cfg>(&resume, &["config.toml"]).unwrap();
        assert_eq!(back, Cfg { rate: 0.5, seed: 3 });
        let seeded = RunOptions {
            seed: Some(1),
            ..resume
        };
        assert!(TrainingRun::open::<Cfg>(&seeded, &[]).is_err());
    }

    #[test]
    fn bad_config_files_name_the_file_and_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        for (text, needle) in [("rat = 1.0\n", "rat"), ("rate = -1.0\n", "rate must be")] {
            let p = dir.path().join("bad.toml");
            std::fs::write(&p, text).unwrap();
            let e = Cfg::load(&p).unwrap_err();
            let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
            assert!(
                chain.contains("bad.toml") && chain.contains(needle),
                "{chain}"
            );
        }
    }

    #[test]
    fn best_keeps_the_largest_score() {
        let mut b = Best::new(None);
        assert!(b.improves(&(3, 0.5)));
        assert!(!b.improves(&(2, 0.9)));
        assert!(b.improves(&(3, 0.6)));
        assert_eq!(b.score, Some((3, 0.6)));
    }
}
