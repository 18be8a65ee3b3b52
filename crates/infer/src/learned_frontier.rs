//! The frontier-selection policy as a classical [`Explorer`]: `explore --explorer
//! learned-frontier`.
//!
//! At each decision the episode runner updates the frontiers with every target
//! ([`Explorer::needs_all_targets`]); [`FrontierScorer`] writes the task's map planes and
//! candidate rows (the planes of [`fnav_tasks::frontier_task::write_map_planes`], kept up to
//! date from the map's journal by [`fnav_tasks::frontier_task::MapPlanes`], and
//! [`fnav_tasks::frontier_task::write_candidates`], the very encodings the policy was trained
//! on), runs the policy's acting kernel ([`FrontierInference`]: the same
//! function as the network's `logits_any` at batch 1, hand-written) and takes the argmax
//! over the real candidates; the choice is that candidate's cluster, so the pose planner
//! executes it under the classical replan rules and budget
//! ([`fnav_mapping::EpisodeRunner::with_explorer`]). The map embedding pools over the canvas
//! and the scorer takes any number of candidates, so the same weights run on any layout.

use std::path::Path;

use fnav_mapping::{Choice, DecisionContext, Explorer, Frontiers, ObservedMap};
use fnav_tasks::frontier_task::{MapPlanes, RowLayout, RowWriter, UNSEEN_PLANES, write_candidates};

use crate::{Changes, Error, FrontierInference, Params, Result};

/// Scores the frontier clusters of a map with a frontier-selection policy (see the module
/// docs).
#[derive(Clone, Debug)]
pub struct FrontierScorer {
    kernel: FrontierInference,
    /// Further members of an ensemble ([`FrontierScorer::ensemble`]): each reads the
    /// prefix of the rows it was trained on; their logits are averaged with `kernel`'s.
    members: Vec<FrontierInference>,
    /// A member's rows cut to its width (scratch).
    narrow: Vec<f32>,
    /// A member's logits (scratch).
    member_logits: Vec<f32>,
    max_candidates: usize,
    /// The map planes, rewritten only where the map changed since the last decision; the
    /// kernel is told which cells those are, so a decision costs nothing proportional to
    /// the canvas.
    planes: MapPlanes,
    feats: Vec<f32>,
    mask: Vec<bool>,
    index: Vec<usize>,
    /// Writes the rows the policy reads (its width says which [`RowLayout`]).
    rows: RowWriter,
    logits: Vec<f32>,
    ranked: Vec<(f32, usize)>,
    /// Logit lead the best candidate needs over nearest-frontier's pick to be ranked above
    /// it ([`FrontierScorer::with_margin`]; 0: plain argmax).
    margin: f32,
}

impl FrontierScorer {
    /// A scorer of a frontier policy's weights ([`FrontierInference::from_params`], the
    /// unseen background skipped) scoring `max_candidates` rows per decision (the cheapest
    /// clusters, as in training).
    pub fn new(
        params: &Params,
        ignore_features: &[usize],
        max_candidates: usize,
    ) -> Result<FrontierScorer> {
        let kernel = FrontierInference::from_params(params, ignore_features, &UNSEEN_PLANES)?;
        FrontierScorer::with_kernel(kernel, max_candidates)
    }

    /// A scorer around `kernel`, `max_candidates` rows per decision. The rows are of the
    /// [`RowLayout`] of the policy's width (tour features, candidate view); a policy that
    /// reads another width is refused.
    pub fn with_kernel(kernel: FrontierInference, max_candidates: usize) -> Result<FrontierScorer> {
        let f = kernel.cand_features();
        let Some(layout) = RowLayout::of_width(f) else {
            return Err(Error::Mismatch(format!(
                "the frontier policy reads {f} features per candidate; the task writes {}",
                RowLayout::widths()
            )));
        };
        Ok(FrontierScorer {
            kernel,
            members: Vec::new(),
            narrow: Vec::new(),
            member_logits: Vec::new(),
            max_candidates,
            planes: MapPlanes::new(),
            feats: vec![0.0; max_candidates * f],
            mask: vec![false; max_candidates],
            index: Vec::with_capacity(max_candidates),
            rows: RowWriter::new(layout),
            logits: Vec::with_capacity(max_candidates),
            ranked: Vec::with_capacity(max_candidates),
            margin: 0.0,
        })
    }

    /// The same scorer, deferring to nearest-frontier unless the policy is sure: its best
    /// candidate is ranked first only when its logit leads nearest-frontier's pick's (the
    /// first candidate row) by at least `margin`; otherwise nearest-frontier's pick goes first
    /// and the rest keep their order. 0 is the plain argmax; a huge margin is
    /// nearest-frontier. Why: a policy fitted to cost-to-go has logits in units of expected
    /// steps, and where it is unsure (families it was not trained on) its small leads are
    /// mostly noise; the margin trades its gains for the heuristic's safety, chosen on
    /// validation seeds.
    ///
    /// # Panics
    /// If `margin` is negative or not finite.
    pub fn with_margin(mut self, margin: f32) -> FrontierScorer {
        assert!(margin.is_finite() && margin >= 0.0, "margin {margin}");
        self.margin = margin;
        self
    }

    /// An ensemble of frontier policies: every decision's logits are the mean of the members'
    /// logits (each member's rows are written once, in the widest member's layout, and every
    /// narrower member reads the prefix it was trained on: [`RowLayout::is_prefix_of`]).
    /// Why: the regression policies of `train frontier`'s improvement stage fit cost-to-go
    /// labels of single rollouts, and their logits are in units of expected steps; averaging
    /// several fits (bagging) keeps the deviations from nearest-frontier they agree on and
    /// averages away the noise each one memorised. The first member's `max_candidates` and
    /// margin are the ensemble's. A single member is that member. Errors when `members` is
    /// empty or a member's rows do not begin the widest member's.
    pub fn ensemble(members: Vec<FrontierScorer>) -> Result<FrontierScorer> {
        let Some(widest) = members
            .iter()
            .map(|m| m.rows.layout())
            .max_by_key(|l| l.width())
        else {
            return Err(Error::Mismatch(
                "an ensemble needs at least one policy".into(),
            ));
        };
        let mut kernels = Vec::new();
        let (mut max_candidates, mut margin) = (None, 0.0);
        for (i, m) in members.into_iter().enumerate() {
            let l = m.rows.layout();
            if !l.is_prefix_of(widest) {
                return Err(Error::Mismatch(format!(
                    "ensemble member {} reads {} features per candidate, which do not begin                      the {} of the widest member",
                    i + 1,
                    l.width(),
                    widest.width()
                )));
            }
            if max_candidates.is_none() {
                max_candidates = Some(m.max_candidates);
                margin = m.margin;
            }
            kernels.push(m.kernel);
            kernels.extend(m.members);
        }
        // The widest member writes the rows and runs first.
        let first = kernels
            .iter()
            .position(|k| k.cand_features() == widest.width())
            .expect("the widest layout is a member's");
        let kernel = kernels.remove(first);
        let mut s = FrontierScorer::with_kernel(kernel, max_candidates.expect("one member"))?;
        s.members = kernels;
        s.margin = margin;
        Ok(s)
    }

    /// Number of policies whose logits are averaged (1 for a single policy).
    pub fn ensemble_size(&self) -> usize {
        1 + self.members.len()
    }

    /// Loads a frontier-policy file ([`FrontierInference::load`]); errors name the file.
    pub fn load(path: &Path) -> Result<FrontierScorer> {
        let (kernel, k) = FrontierInference::load(path, &UNSEEN_PLANES)?;
        FrontierScorer::with_kernel(kernel, k)
    }

    /// [`FrontierScorer::load`] of `spec`, or of each of `A+B+...` as an
    /// [`FrontierScorer::ensemble`]; errors name the file.
    pub fn load_spec(spec: &str) -> Result<FrontierScorer> {
        if !spec.contains('+') {
            return FrontierScorer::load(Path::new(spec));
        }
        let members = spec
            .split('+')
            .map(|p| FrontierScorer::load(Path::new(p)))
            .collect::<Result<Vec<_>>>()?;
        FrontierScorer::ensemble(members).map_err(|e| Error::Mismatch(format!("{spec}: {e}")))
    }

    /// [`FrontierScorer::load`] of a file's bytes; `source` names it in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<FrontierScorer> {
        let (kernel, k) = FrontierInference::from_bytes(bytes, source, &UNSEEN_PLANES)?;
        FrontierScorer::with_kernel(kernel, k)
    }

    /// Candidate clusters of `frontiers` (updated on `map` with every target) ranked by the
    /// policy, best first: `(logit, cluster index)`. Empty when no cluster is reachable.
    pub fn rank(&mut self, map: &ObservedMap, frontiers: &Frontiers) -> &[(f32, usize)] {
        self.ranked.clear();
        let count = write_candidates(
            map,
            frontiers,
            self.max_candidates,
            &mut self.feats,
            &mut self.mask,
            &mut self.index,
            &mut self.rows,
        );
        if count == 0 {
            return &self.ranked;
        }
        let changes = if self.planes.update(map) {
            Changes::Listed(self.planes.changed())
        } else {
            Changes::All
        };
        self.kernel.logits_with(
            self.planes.planes(),
            self.planes.side(),
            changes,
            &self.feats,
            &mut self.logits,
        );
        if !self.members.is_empty() {
            let wide = self.kernel.cand_features();
            let rows = self.feats.len() / wide;
            for m in &mut self.members {
                let w = m.cand_features();
                let cands: &[f32] = if w == wide {
                    &self.feats
                } else {
                    self.narrow.clear();
                    for r in self.feats.chunks_exact(wide) {
                        self.narrow.extend_from_slice(&r[..w]);
                    }
                    &self.narrow
                };
                m.logits_with(
                    self.planes.planes(),
                    self.planes.side(),
                    changes,
                    cands,
                    &mut self.member_logits,
                );
                debug_assert_eq!(self.member_logits.len(), rows);
                for (a, b) in self.logits.iter_mut().zip(&self.member_logits) {
                    *a += b;
                }
            }
            let n = self.ensemble_size() as f32;
            for a in &mut self.logits {
                *a /= n;
            }
        }
        // The kernel wrote one logit per row; the first `count` rows are the real ones.
        let logits = &self.logits;
        self.ranked.extend((0..count).map(|j| (logits[j], j)));
        // Best logit first; ties keep the candidate order (nearest-frontier's).
        self.ranked
            .sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        if self.margin > 0.0 && self.ranked[0].1 != 0 && self.ranked[0].0 - logits[0] < self.margin
        {
            // Nearest-frontier's pick (row 0) to the front, the others in their order.
            let at = self
                .ranked
                .iter()
                .position(|r| r.1 == 0)
                .expect("row 0 is real");
            self.ranked[..=at].rotate_right(1);
        }
        for r in &mut self.ranked {
            r.1 = self.index[r.1];
        }
        &self.ranked
    }

    /// The argmax cluster, `None` when no cluster is reachable.
    pub fn pick(&mut self, map: &ObservedMap, frontiers: &Frontiers) -> Option<usize> {
        self.rank(map, frontiers).first().map(|r| r.1)
    }
}

/// The frontier-selection policy as an [`Explorer`] (see the module docs).
#[derive(Clone, Debug)]
pub struct LearnedFrontier {
    scorer: FrontierScorer,
}

impl LearnedFrontier {
    /// An explorer with `scorer`'s policy.
    pub fn new(scorer: FrontierScorer) -> LearnedFrontier {
        LearnedFrontier { scorer }
    }

    /// Loads a frontier-policy file; errors name the file.
    pub fn load(path: &Path) -> Result<LearnedFrontier> {
        Ok(LearnedFrontier::new(FrontierScorer::load(path)?))
    }
}

impl Explorer for LearnedFrontier {
    fn name(&self) -> &'static str {
        "learned-frontier"
    }

    fn choose(&mut self, ctx: &DecisionContext<'_>) -> Choice {
        self.scorer
            .pick(ctx.map, ctx.frontiers)
            .map_or(Choice::Stop, Choice::Cluster)
    }
}
