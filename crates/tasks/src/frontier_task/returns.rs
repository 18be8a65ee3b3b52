//! Cost-to-go labels for the frontier-selection policy: at a decision, what each candidate
//! would cost in low-level steps to the end of the episode if it were picked now and a base
//! policy (nearest-frontier) made every later decision. This is the expert's cost-to-go of
//! AggreVaTe (Ross & Bagnell 2014, "Reinforcement and imitation learning via interactive
//! no-regret learning"): a policy that picks the candidate with the lowest expected cost-to-go
//! under its observation is one step of policy improvement over the expert, and trained at the
//! learner's own states (DAgger-style aggregation) it is guaranteed to do at least as well as the
//! expert up to its regression error.
//!
//! The labels come from the simulator's true world (a copy of the task is stepped to the end),
//! which is what any RL return is; the learner sees only the observation, so regressing on
//! them estimates the expected cost-to-go given what is observed.
//!
//! [`ReturnSet`] keeps labelled decisions compactly (the snapshots of the imitation set) and
//! saves them as `.npz` (numpy reads it).

use std::path::Path;

use fnav_mapping::{Pose, TourPlanner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::snapshots::Snapshots;
use super::{FrontierObsLayout, FrontierTask};
use crate::error::{Error, Result};
use crate::npz::{Compression, NpzReader, NpzWriter};

/// Writes into `out` the cost-to-go of each of the first `min(task.count(), k_max)`
/// candidates of `task`'s current decision: a copy of the task picks candidate `k`, then `base`
/// picks until the episode ends (its return must be a candidate of the copy's decision). The
/// entry is the low-level steps from now to the end when the episode ends covered, and the
/// rest of the step budget (`max_steps - steps now`) otherwise, so an uncovered ending costs
/// what validation charges for it. `scratch` is the copy's storage (reused between calls).
///
/// # Panics
/// If `base` returns a candidate that does not exist.
pub fn returns_to_go(
    task: &FrontierTask,
    k_max: usize,
    base: &mut dyn FnMut(&FrontierTask) -> usize,
    scratch: &mut Option<FrontierTask>,
    out: &mut Vec<u32>,
) {
    out.clear();
    let now = task.steps();
    for k in 0..task.count().min(k_max) {
        let copy = rollout(task, k, u32::MAX, base, scratch);
        out.push(ending(copy, now));
    }
}

/// The label of a copy whose episode has ended: its low-level steps since `now` when it ended
/// covered, the rest of the step budget (`max_steps - now`) otherwise.
fn ending(copy: &FrontierTask, now: u32) -> u32 {
    if copy.covered() {
        copy.steps() - now
    } else {
        copy.config().max_steps.saturating_sub(now)
    }
}

/// `scratch` holding a copy of `task` (cloned into its storage when it has one).
fn copy_of<'a>(task: &FrontierTask, scratch: &'a mut Option<FrontierTask>) -> &'a mut FrontierTask {
    match scratch {
        Some(s) => {
            s.clone_from(task);
            s
        }
        None => scratch.insert(task.clone()),
    }
}

/// A randomised nearest-frontier: at each decision, with probability `eps` one of its three
/// cheapest candidates (uniformly), else its pick; its draws come from `seed` alone.
pub fn randomised_expert(seed: u64, eps: f64) -> impl FnMut(&FrontierTask) -> usize {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    move |c: &FrontierTask| {
        if rng.random::<f64>() < eps {
            rng.random_range(0..c.count().min(3))
        } else {
            0
        }
    }
}

/// Writes into `out` each of the first `min(task.count(), k_max)` candidates' mean
/// [`returns_to_go`] over `s_n` rollouts, rollout `s` finished by
/// [`randomised_expert`]`(seed_of(s), eps)`: nearest-frontier's cost-to-go with the chaos of
/// its continuation averaged. `q` is scratch.
#[allow(clippy::too_many_arguments)]
pub fn mean_returns_to_go(
    task: &FrontierTask,
    k_max: usize,
    s_n: usize,
    eps: f64,
    seed_of: impl Fn(usize) -> u64,
    scratch: &mut Option<FrontierTask>,
    q: &mut Vec<u32>,
    out: &mut Vec<f64>,
) {
    out.clear();
    out.resize(task.count().min(k_max), 0.0);
    for s in 0..s_n {
        let mut base = randomised_expert(seed_of(s), eps);
        returns_to_go(task, k_max, &mut base, scratch, q);
        for (m, &x) in out.iter_mut().zip(q.iter()) {
            *m += x as f64 / s_n as f64;
        }
    }
}

/// A copy of `task` (in `scratch`) that picks candidate `k`, then `base` until the episode
/// ends or `horizon` low-level steps from now have passed (at the end of the decision that
/// reaches them): the rollout of [`returns_to_go`] and [`truncated_returns_to_go`].
///
/// # Panics
/// If `base` returns a candidate that does not exist.
fn rollout<'a>(
    task: &FrontierTask,
    k: usize,
    horizon: u32,
    base: &mut dyn FnMut(&FrontierTask) -> usize,
    scratch: &'a mut Option<FrontierTask>,
) -> &'a mut FrontierTask {
    let now = task.steps();
    let copy = copy_of(task, scratch);
    let mut pick = k;
    while !copy.done() && copy.steps() - now < horizon {
        copy.step(pick)
            .expect("a candidate of the current decision");
        pick = if copy.done() { 0 } else { base(copy) };
    }
    copy
}

/// The full-knowledge oracle's tour of the rest of an episode on the true world
/// ([`TourPlanner`]): a privileged estimate of the cost-to-go after a truncated rollout
/// ([`truncated_returns_to_go`]). Unlike the rest of a nearest-frontier rollout, it does not
/// depend on the chaos of a long continuation, and unlike a count of unseen cells it sees how
/// they lie (a pocket left behind costs its way back).
#[derive(Clone, Debug)]
pub struct OracleTail {
    planner: TourPlanner,
    seen: Vec<u64>,
}

impl OracleTail {
    /// A tail for `task`'s current episode (its true grid, loaded once per episode).
    pub fn new(task: &FrontierTask) -> OracleTail {
        OracleTail::with(task, TourPlanner::new(task.config().view_size))
    }

    /// The same tail with [`TourPlanner::plain`], the planner without caches: the same
    /// costs, slower (the reference `examples/tail_cost.rs` measures against).
    pub fn plain(task: &FrontierTask) -> OracleTail {
        OracleTail::with(task, TourPlanner::plain(task.config().view_size))
    }

    fn with(task: &FrontierTask, mut planner: TourPlanner) -> OracleTail {
        let env = task.executor().env();
        planner.load(env.grid(), env.see_through_walls(), env.agent_pos());
        OracleTail {
            planner,
            seen: Vec::new(),
        }
    }

    /// The tail's scale for an episode: `steps` (a continuation's steps to cover the map from
    /// `start`, the episode's first state) over the oracle's tour from `start`, so that
    /// `scale * cost` estimates the continuation's rest in its own steps.
    pub fn scale(&mut self, start: &FrontierTask, steps: u32) -> f64 {
        steps as f64 / self.cost(start).max(1) as f64
    }

    /// Low-level steps of the oracle's tour from `task`'s pose over the reachable cells its
    /// map has not seen (0 when nothing is left).
    pub fn cost(&mut self, task: &FrontierTask) -> u32 {
        let (env, map) = (task.executor().env(), task.executor().map());
        self.seen.clear();
        self.seen.resize(self.planner.words(), 0);
        for r in 0..self.planner.reachable() {
            if map.is_seen(map.to_canvas(self.planner.cell_pos(r))) {
                self.seen[r / 64] |= 1 << (r % 64);
            }
        }
        let pose = Pose::new(env.agent_pos(), env.agent_dir());
        self.planner
            .plan(env.grid(), pose, &self.seen)
            .actions
            .len() as u32
    }
}

/// [`returns_to_go`] truncated: each copy stops after `horizon` low-level steps (at the end of
/// the decision that reaches it) or when the episode ends, and the entry is the steps taken
/// plus `tail(copy)` for a copy whose episode has not ended (an estimate of the rest, e.g.
/// [`OracleTail::cost`] scaled). `horizon` = `u32::MAX` with any tail is [`returns_to_go`]
/// for episodes that end covered.
pub fn truncated_returns_to_go(
    task: &FrontierTask,
    k_max: usize,
    horizon: u32,
    base: &mut dyn FnMut(&FrontierTask) -> usize,
    tail: &mut dyn FnMut(&FrontierTask) -> f64,
    scratch: &mut Option<FrontierTask>,
    out: &mut Vec<f64>,
) {
    out.clear();
    let now = task.steps();
    for k in 0..task.count().min(k_max) {
        let copy = rollout(task, k, horizon, base, scratch);
        let taken = (copy.steps() - now) as f64;
        out.push(if copy.done() {
            taken
        } else {
            taken + tail(copy)
        });
    }
}

/// [`returns_to_go`] with the continuations coupled: the reference is candidate 0 (the
/// expert's pick) followed by nearest-frontier to the end, and every other candidate's
/// continuation visits the reference's targets in the reference's order: the next target the
/// copy has not finished (seen, with no unseen neighbour) is picked where it is in a
/// candidate's cluster, and otherwise (not seen yet, or not among the candidates) the
/// candidate whose target is nearest to it; nearest-frontier decides once they are used up.
///
/// Why: on large maps two full rollouts that start from different picks diverge into
/// different tours, and most of the difference of their lengths is that divergence (the
/// `label_noise` example: 88% on Floorplan-64), not the pick. Coupled continuations keep the
/// reference's tour, so a label's difference from candidate 0's is what inserting that pick
/// first costs the same tour (common random numbers for a deterministic chaos). Candidate 0's
/// label is its full label. `order` is scratch (reused between calls).
pub fn coupled_returns_to_go(
    task: &FrontierTask,
    k_max: usize,
    scratch: &mut Option<FrontierTask>,
    order: &mut Vec<usize>,
    out: &mut Vec<u32>,
) {
    out.clear();
    order.clear();
    let now = task.steps();
    let copy = copy_of(task, scratch);
    // The reference: the canvas cell of every target it goes to.
    while !copy.done() {
        let c = copy.frontiers().clusters()[copy.cluster_index()[0]];
        let target = c.target.expect("candidates are reachable clusters");
        order.push(copy.executor().map().index(target).expect("a canvas cell"));
        copy.step(0).expect("a candidate of the current decision");
    }
    out.push(ending(copy, now));
    for k in 1..task.count().min(k_max) {
        copy.clone_from(task);
        copy.step(k).expect("a candidate of the current decision");
        let mut next = 0;
        while !copy.done() {
            let map = copy.executor().map();
            // Targets the copy has seen and finished are passed.
            while next < order.len() && {
                let p = map.pos(order[next]);
                map.is_seen(p) && !map.is_frontier(p)
            } {
                next += 1;
            }
            let pick = order.get(next).map_or(0, |&cell| {
                let (f, idx) = (copy.frontiers(), copy.cluster_index());
                let clusters = f.clusters();
                idx.iter()
                    .position(|&i| f.cluster_cells(i).binary_search(&(cell as u32)).is_ok())
                    .unwrap_or_else(|| {
                        // Not a candidate (or not seen yet): the candidate nearest to it.
                        let goal = map.pos(cell);
                        (0..idx.len())
                            .min_by_key(|&j| {
                                let t = clusters[idx[j]].target.expect("reachable");
                                ((t.x - goal.x).abs() + (t.y - goal.y).abs(), j)
                            })
                            .expect("a decision has candidates")
                    })
            });
            copy.step(pick)
                .expect("a candidate of the current decision");
        }
        out.push(ending(copy, now));
    }
}

/// Decisions with the cost-to-go of each candidate (see the module docs), in one observation
/// layout (one env or size per set).
#[derive(Clone, Debug)]
pub struct ReturnSet {
    snaps: Snapshots,
    seeds: Vec<u64>,
    returns: Vec<u32>,
}

impl ReturnSet {
    /// An empty set for observations of `layout`.
    pub fn new(layout: FrontierObsLayout) -> ReturnSet {
        ReturnSet {
            snaps: Snapshots::new(layout),
            seeds: Vec::new(),
            returns: Vec::new(),
        }
    }

    /// The observation layout.
    pub fn layout(&self) -> FrontierObsLayout {
        self.snaps.layout
    }

    /// Number of decisions.
    pub fn len(&self) -> usize {
        self.seeds.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty()
    }

    /// Adds `task`'s current decision with the cost-to-go of its first `returns.len()`
    /// candidates (at least one); the decision keeps those candidates only. Errors when the
    /// task's layout is not the set's or `returns` is empty or longer than the candidates.
    pub fn push(&mut self, task: &FrontierTask, returns: &[u32]) -> Result<()> {
        if task.layout() != self.layout() {
            return Err(Error::Config(format!(
                "return set: the task's layout {:?} is not the set's {:?}",
                task.layout(),
                self.layout()
            )));
        }
        if returns.is_empty() || returns.len() > task.count() {
            return Err(Error::Config(format!(
                "return set: {} returns for a decision with {} candidates",
                returns.len(),
                task.count()
            )));
        }
        let map = task.executor().map();
        let rows = &task.feats[..returns.len() * task.layout().cand_features];
        self.snaps.push(map, map.agent().pos, rows);
        self.seeds.push(task.executor().seed());
        self.returns.extend_from_slice(returns);
        Ok(())
    }

    /// Appends every decision of `other` (same layout).
    pub fn extend(&mut self, other: &ReturnSet) -> Result<()> {
        if other.layout() != self.layout() {
            return Err(Error::Config(format!(
                "return set: cannot join layouts {:?} and {:?}",
                other.layout(),
                self.layout()
            )));
        }
        self.snaps.extend(&other.snaps);
        self.seeds.extend_from_slice(&other.seeds);
        self.returns.extend_from_slice(&other.returns);
        Ok(())
    }

    /// The env seed of decision `i`'s episode.
    pub fn episode(&self, i: usize) -> u64 {
        self.seeds[i]
    }

    /// The cost-to-go of decision `i`'s candidates, in candidate order.
    pub fn returns(&self, i: usize) -> &[u32] {
        let r0 = self.snaps.first_row(i);
        &self.returns[r0..r0 + self.snaps.count(i)]
    }

    /// Writes decision `i`'s observation and mask as the live task wrote them, with only the
    /// labelled candidates (later rows zero and masked).
    ///
    /// # Panics
    /// If `i >= len` or the buffers are shorter than the layout says.
    pub fn write_obs(&self, i: usize, obs: &mut [f32], mask: &mut [bool]) {
        self.snaps.write_obs(i, obs, mask)
    }

    /// Bytes of heap held, for memory reports.
    pub fn heap_bytes(&self) -> usize {
        self.snaps.heap_bytes() + self.seeds.capacity() * 8 + self.returns.capacity() * 4
    }

    /// Writes the set to `path` as `.npz` (snapshots plus `episode_seed [D]` and
    /// `returns [rows]`, each candidate row's cost-to-go), atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut w = NpzWriter::new(Vec::new(), Compression::Deflate(1));
        self.snaps.save(&mut w)?;
        w.add("episode_seed", &[self.seeds.len()], &self.seeds)?;
        w.add("returns", &[self.returns.len()], &self.returns)?;
        let bytes = w.finish()?;
        fnav_base::write_atomic(path, &bytes).map_err(|e| Error::io(path, e))
    }

    /// Reads a set written by [`ReturnSet::save`]; errors name the file and the problem.
    pub fn load(path: &Path) -> Result<ReturnSet> {
        let what = path.display().to_string();
        let mut r = NpzReader::open(path)?;
        let snaps = Snapshots::load(&mut r, &what)?;
        let seeds = r.read::<u64>("episode_seed")?.data;
        let returns = r.read::<u32>("returns")?.data;
        if seeds.len() != snaps.len() || returns.len() != snaps.rows() {
            return Err(Error::Format(format!(
                "{what}: {} seeds and {} returns for {} decisions of {} candidate rows",
                seeds.len(),
                returns.len(),
                snaps.len(),
                snaps.rows()
            )));
        }
        if (0..snaps.len()).any(|i| snaps.count(i) == 0) {
            return Err(Error::Format(format!(
                "{what}: a decision has no candidate"
            )));
        }
        Ok(ReturnSet {
            snaps,
            seeds,
            returns,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frontier_task::FrontierTaskConfig;
    use fnav_mapping::Replan;

    fn task(replan: Replan) -> FrontierTask {
        FrontierTask::new(FrontierTaskConfig {
            replan,
            max_candidates: 6,
            ..Default::default()
        })
        .unwrap()
    }

    /// Coupled labels against a hand replay from a fresh task: candidate 0's label is its
    /// full label; every other candidate's continuation goes, decision by decision, to the
    /// first reference target (the targets of nearest-frontier's own rollout, in order) that it
    /// has not seen with all its neighbours, in the candidate whose cluster holds it, or else
    /// in the candidate whose target is nearest to it. On Floorplan-16 the coupling changes
    /// labels (the continuations would otherwise leave the reference's tour).
    #[test]
    fn coupled_labels_follow_the_reference_tour() {
        let cfg = FrontierTaskConfig {
            env: "FrontierNav-Floorplan-16x16-v0".into(),
            replan: Replan::OnChange,
            max_candidates: 6,
            ..Default::default()
        };
        let fresh = |seed: u64, picks: &[u32]| {
            let mut f = FrontierTask::new(cfg.clone()).unwrap();
            f.replay(seed, picks).unwrap();
            f
        };
        let (mut scratch, mut order, mut out, mut full) =
            (None, Vec::new(), Vec::new(), Vec::new());
        let (mut checked, mut differs) = (0, 0);
        for seed in 100000..100006 {
            let mut t = FrontierTask::new(cfg.clone()).unwrap();
            t.reset(seed);
            let mut d = 0usize;
            while !t.done() {
                if d.is_multiple_of(2) {
                    coupled_returns_to_go(&t, 6, &mut scratch, &mut order, &mut out);
                    returns_to_go(&t, 6, &mut |_| 0, &mut scratch, &mut full);
                    assert_eq!(out.len(), full.len());
                    assert_eq!(out[0], full[0], "seed {seed} decision {d}");
                    let picks = t.episode_log().1.to_vec();
                    // The reference's targets, world cells.
                    let mut targets = Vec::new();
                    let mut r = fresh(seed, &picks);
                    while !r.done() {
                        let c = r.frontiers().clusters()[r.cluster_index()[0]];
                        targets.push(c.target.unwrap());
                        r.step(0).unwrap();
                    }
                    for (k, &q) in out.iter().enumerate().skip(1) {
                        let mut f = fresh(seed, &picks);
                        let now = f.steps();
                        f.step(k).unwrap();
                        let mut next = 0;
                        while !f.done() {
                            let map = f.executor().map();
                            while next < targets.len()
                                && map.is_seen(targets[next])
                                && !map.is_frontier(targets[next])
                            {
                                next += 1;
                            }
                            let mut pick = 0;
                            if let Some(&goal) = targets.get(next) {
                                let held: Vec<usize> = (0..f.count())
                                    .filter(|&j| {
                                        let i = f.cluster_index()[j];
                                        f.frontiers()
                                            .cluster_cells(i)
                                            .iter()
                                            .any(|&c| map.pos(c as usize) == goal)
                                    })
                                    .collect();
                                pick = match held.first() {
                                    Some(&j) => j,
                                    None => {
                                        let dist = |j: usize| {
                                            let c = f.frontiers().clusters()[f.cluster_index()[j]];
                                            let p = c.target.unwrap();
                                            (p.x - goal.x).abs() + (p.y - goal.y).abs()
                                        };
                                        let best = (0..f.count()).map(dist).min().unwrap();
                                        (0..f.count()).find(|&j| dist(j) == best).unwrap()
                                    }
                                };
                            }
                            f.step(pick).unwrap();
                        }
                        assert!(f.covered());
                        assert_eq!(q, f.steps() - now, "seed {seed} decision {d} k {k}");
                        differs += (q != full[k]) as usize;
                        checked += 1;
                    }
                }
                t.step((d * 5 + 1) % t.count()).unwrap();
                d += 1;
            }
        }
        assert!(
            checked > 40 && differs > 5,
            "{checked} checked, {differs} differ"
        );
    }

    /// Each cost-to-go equals an independent replay: the episode's picks so far, then `k`,
    /// then always 0, from a fresh task; the candidate-0 entry is nearest-frontier's own
    /// remaining steps.
    #[test]
    fn returns_are_the_steps_a_replay_takes() {
        for replan in [Replan::Commit, Replan::OnChange] {
            let mut t = task(replan);
            let mut scratch = None;
            let mut out = Vec::new();
            let mut checked = 0;
            for seed in [100000, 100001] {
                t.reset(seed);
                let mut d = 0usize;
                while !t.done() {
                    if d.is_multiple_of(3) {
                        returns_to_go(&t, 4, &mut |_| 0, &mut scratch, &mut out);
                        assert_eq!(out.len(), t.count().min(4));
                        let (_, picks) = t.episode_log();
                        let picks = picks.to_vec();
                        for (k, &r) in out.iter().enumerate() {
                            let mut fresh = task(replan);
                            fresh.replay(seed, &picks).unwrap();
                            let now = fresh.steps();
                            fresh.step(k).unwrap();
                            while !fresh.done() {
                                fresh.step(0).unwrap();
                            }
                            assert!(fresh.covered());
                            assert_eq!(r, fresh.steps() - now, "seed {seed} decision {d} k {k}");
                            checked += 1;
                        }
                    }
                    // Vary the picks so the states are not only nearest-frontier's.
                    let k = (d * 7 + 3) % t.count();
                    t.step(k).unwrap();
                    d += 1;
                }
            }
            assert!(checked > 20, "{checked}");
        }
    }

    /// Truncated returns: past the episode's end they are the full ones; with a horizon each
    /// entry is an independent replay's steps up to the first decision end at or past it,
    /// plus the tail of that replay's state (here its decision count times 1000, so a wrong
    /// cut shows); an episode that ends inside the horizon gets no tail.
    #[test]
    fn truncated_returns_stop_at_the_horizon_and_add_the_tail() {
        let mut t = task(Replan::OnChange);
        let (mut scratch, mut full, mut cut) = (None, Vec::new(), Vec::new());
        let (mut checked, mut ended) = (0, 0);
        let mut tail = |c: &FrontierTask| 1000.0 * c.decisions() as f64;
        for seed in [100000, 100001] {
            t.reset(seed);
            let mut d = 0usize;
            while !t.done() {
                returns_to_go(&t, 4, &mut |_| 0, &mut scratch, &mut full);
                truncated_returns_to_go(
                    &t,
                    4,
                    u32::MAX,
                    &mut |_| 0,
                    &mut tail,
                    &mut scratch,
                    &mut cut,
                );
                let want: Vec<f64> = full.iter().map(|&x| x as f64).collect();
                assert_eq!(cut, want, "seed {seed} decision {d}");
                let h = 12;
                truncated_returns_to_go(&t, 4, h, &mut |_| 0, &mut tail, &mut scratch, &mut cut);
                let picks = t.episode_log().1.to_vec();
                for (k, &r) in cut.iter().enumerate() {
                    let mut fresh = task(Replan::OnChange);
                    fresh.replay(seed, &picks).unwrap();
                    let now = fresh.steps();
                    fresh.step(k).unwrap();
                    while !fresh.done() && fresh.steps() - now < h {
                        fresh.step(0).unwrap();
                    }
                    let taken = (fresh.steps() - now) as f64;
                    let want = if fresh.done() {
                        ended += 1;
                        taken
                    } else {
                        taken + 1000.0 * fresh.decisions() as f64
                    };
                    assert_eq!(r, want, "seed {seed} decision {d} k {k}");
                    checked += 1;
                }
                t.step((d * 5 + 1) % t.count()).unwrap();
                d += 1;
            }
        }
        assert!(
            checked > 40 && ended > 0,
            "{checked} checked, {ended} ended"
        );
    }

    /// The oracle tail at the start of an episode is the length of the tour that the oracle
    /// explorer walks in commit mode (one plan, executed exactly); along a nearest-frontier
    /// episode it is positive while cells are unseen, and 0 once the map is covered.
    #[test]
    fn the_oracle_tail_is_the_oracle_explorers_tour() {
        use fnav_mapping::{EpisodeRunner, ExploreConfig, ExplorerKind};
        let mut t = task(Replan::OnChange);
        let mut oracle = EpisodeRunner::new(
            "MiniGrid-FourRooms-v0",
            ExploreConfig {
                explorer: ExplorerKind::Oracle,
                replan: Replan::Commit,
                ..ExploreConfig::default()
            },
        )
        .unwrap();
        for seed in 100000..100010 {
            t.reset(seed);
            let mut tail = OracleTail::new(&t);
            let run = oracle.run(seed);
            assert!(run.covered);
            assert_eq!(tail.cost(&t), run.steps, "seed {seed}");
            while !t.done() {
                assert!(tail.cost(&t) > 0, "seed {seed}: cells unseen, empty tour");
                t.step(0).unwrap();
            }
            assert!(t.covered());
            assert_eq!(tail.cost(&t), 0, "seed {seed}: covered, non-empty tour");
        }
    }

    /// The planner's caches (the undo log of simulated toggles, the door-opening cache, the
    /// lazy set cover and the tracked greedy gains) change nothing: along nearest-frontier
    /// episodes, which open doors in the world between plans, one cached planner per episode
    /// plans exactly the plain planner's tours, on maps without doors, with closed doors and
    /// with a locked one.
    #[test]
    fn the_planners_caches_plan_the_plain_planners_tours() {
        let mut plans = 0;
        for (env, seeds, every) in [
            ("MiniGrid-FourRooms-v0", 0..6u64, 2),
            ("MiniGrid-MultiRoom-N6-v0", 0..12, 1),
            ("MiniGrid-DoorKey-8x8-v0", 0..12, 1),
            ("FrontierNav-Floorplan-24x24-v0", 0..4, 3),
            ("FrontierNav-BraidMaze-15x15-v0", 0..4, 3),
        ] {
            let mut t = FrontierTask::new(FrontierTaskConfig {
                env: env.into(),
                replan: Replan::OnChange,
                max_steps: 20_000,
                ..Default::default()
            })
            .unwrap();
            for seed in seeds {
                t.reset(seed);
                let view = t.config().view_size;
                let (mut cached, mut plain) = (TourPlanner::new(view), TourPlanner::plain(view));
                let e = t.executor().env();
                for p in [&mut cached, &mut plain] {
                    p.load(e.grid(), e.see_through_walls(), e.agent_pos());
                }
                while !t.done() {
                    if t.decisions().is_multiple_of(every) {
                        let (e, map) = (t.executor().env(), t.executor().map());
                        let mut seen = vec![0u64; cached.words()];
                        for r in 0..cached.reachable() {
                            if map.is_seen(map.to_canvas(cached.cell_pos(r))) {
                                seen[r / 64] |= 1 << (r % 64);
                            }
                        }
                        let pose = Pose::new(e.agent_pos(), e.agent_dir());
                        let want = plain.plan(e.grid(), pose, &seen).clone();
                        let got = cached.plan(e.grid(), pose, &seen);
                        assert!(
                            *got == want,
                            "{env} seed {seed} decision {}: {} steps, plain {}",
                            t.decisions(),
                            got.actions.len(),
                            want.actions.len()
                        );
                        plans += 1;
                    }
                    t.step(0).unwrap();
                }
            }
        }
        assert!(plans > 300, "{plans} plans compared");
    }

    /// Pushed decisions write back the live observation (restricted to the labelled rows),
    /// keep their returns, and survive save/load and joining; bad files are named.
    #[test]
    fn the_set_keeps_observations_and_returns_and_round_trips() {
        let mut t = task(Replan::OnChange);
        let l = t.layout();
        let (mut set, mut other) = (ReturnSet::new(l), ReturnSet::new(l));
        let mut live = Vec::new();
        let mut obs = vec![0.0; l.obs_dim()];
        let mut mask = vec![false; l.max_candidates];
        let mut scratch = None;
        let mut out = Vec::new();
        for seed in [100002, 100003] {
            t.reset(seed);
            let mut d = 0;
            while !t.done() {
                returns_to_go(&t, 3, &mut |_| 0, &mut scratch, &mut out);
                let n = t.write_obs(&mut obs, &mut mask);
                let keep = out.len();
                assert_eq!(keep, n.min(3));
                obs[l.map_len() + keep * l.cand_features..].fill(0.0);
                for (k, m) in mask.iter_mut().enumerate() {
                    *m = k < keep;
                }
                let target = if d % 2 == 0 { &mut set } else { &mut other };
                target.push(&t, &out).unwrap();
                live.push((d % 2, obs.clone(), mask.clone(), out.clone(), seed));
                t.step(d % n).unwrap();
                d += 1;
            }
        }
        assert!(set.push(&t, &[]).is_err());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.npz");
        set.save(&path).unwrap();
        let back = ReturnSet::load(&path).unwrap();
        let mut joined = back.clone();
        joined.extend(&other).unwrap();
        let order: Vec<_> = live
            .iter()
            .filter(|x| x.0 == 0)
            .chain(live.iter().filter(|x| x.0 == 1))
            .collect();
        assert_eq!(joined.len(), order.len());
        let (mut o2, mut m2) = (vec![0.0; l.obs_dim()], vec![false; l.max_candidates]);
        for (i, (_, o, m, r, seed)) in order.into_iter().enumerate() {
            joined.write_obs(i, &mut o2, &mut m2);
            assert_eq!((&o2, &m2), (o, m), "decision {i}");
            assert_eq!(joined.returns(i), &r[..]);
            assert_eq!(joined.episode(i), *seed);
        }
        // A truncated file and one with inconsistent arrays are refused by name.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = ReturnSet::load(&path).unwrap_err().to_string();
        assert!(e.contains("r.npz"), "{e}");
        let mut w = NpzWriter::new(Vec::new(), Compression::Stored);
        set.snaps.save(&mut w).unwrap();
        w.add("episode_seed", &[1], &[5u64]).unwrap();
        w.add("returns", &[1], &[5u32]).unwrap();
        std::fs::write(&path, w.finish().unwrap()).unwrap();
        let e = ReturnSet::load(&path).unwrap_err().to_string();
        assert!(e.contains("r.npz") && e.contains("seeds"), "{e}");
    }
}
