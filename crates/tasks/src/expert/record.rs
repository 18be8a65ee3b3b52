//! One expert episode as flat arrays, recorded from the episode runner's stream.
//!
//! [`Recorder`] is an [`EpisodeObserver`] that asks for every cluster's target
//! (`wants_all_targets`) and copies each decision's map snapshot, pose, choice and clusters,
//! and each step's action, into an [`EpisodeRecord`]; [`Collector`] owns a runner and a record
//! buffer per worker.

use fnav_mapping::{
    DecisionRecord, EpisodeObserver, EpisodeRunner, EpisodeStats, Executor, ObservedMap, Pose,
    StepRecord,
};
use fnav_world::Pos;

use crate::error::Result;
use crate::expert::ExpertConfig;

/// Canvas coordinates fit `i16` (canvases are at most `2 * 1024 + 2` cells wide).
#[inline]
fn pos2(p: Pos) -> [i16; 2] {
    [p.x as i16, p.y as i16]
}

#[inline]
fn pose3(p: Pose) -> [i16; 3] {
    [p.pos.x as i16, p.pos.y as i16, p.dir as i16]
}

/// Everything the dataset keeps of one episode (array meanings: [`crate::expert::SCHEMA`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeRecord {
    /// Env seed.
    pub seed: u64,
    /// Canvas side `C`.
    pub side: usize,
    /// World start pose `[x, y, heading]`.
    pub start: [i16; 3],
    /// Covered within the budget.
    pub covered: bool,
    /// Ended because no reachable frontier was left.
    pub stuck: bool,
    /// Low-level steps.
    pub steps: u32,
    /// Reachable cells of the true map.
    pub reachable: u32,
    /// Final coverage.
    pub coverage: f32,
    /// Final map, `C * C * 3` (MiniGrid encodings, `[x][y]`).
    pub final_cells: Vec<u8>,
    /// Final seen mask, `C * C`.
    pub final_mask: Vec<u8>,
    /// Per decision: steps before it.
    pub decision_step: Vec<i32>,
    /// Per decision: map encodings, `C * C * 3` each.
    pub cells: Vec<u8>,
    /// Per decision: seen mask, `C * C` each.
    pub mask: Vec<u8>,
    /// Per decision: seen cells.
    pub known_cells: Vec<i32>,
    /// Per decision: agent canvas pose.
    pub agent: Vec<[i16; 3]>,
    /// Per decision: chosen target cell.
    pub target: Vec<[i16; 2]>,
    /// Per decision: the reach pose planned to.
    pub reach: Vec<[i16; 3]>,
    /// Per decision: index of the chosen cluster among its clusters.
    pub chosen: Vec<i32>,
    /// Per decision: plan length in actions.
    pub plan_length: Vec<i32>,
    /// Per decision: number of clusters.
    pub cluster_count: Vec<i32>,
    /// Per cluster: size in cells.
    pub cluster_size: Vec<i32>,
    /// Per cluster: target cell, `[-1, -1]` when unreachable.
    pub cluster_target: Vec<[i16; 2]>,
    /// Per cluster: target cost, -1 when unreachable.
    pub cluster_target_cost: Vec<i32>,
    /// Per cluster: reach pose, `[-1, -1, -1]` when unreachable.
    pub cluster_reach: Vec<[i16; 3]>,
    /// Per cluster: reach cost, -1 when unreachable.
    pub cluster_reach_cost: Vec<i32>,
    /// Per step: action index.
    pub action: Vec<u8>,
    /// Per step: the episode's decision it executes (-1 for none).
    pub step_decision: Vec<i32>,
    /// Per step: agent canvas pose after it.
    pub step_agent: Vec<[i16; 3]>,
    /// Per step: coverage after it.
    pub step_coverage: Vec<f32>,
    /// Per step: cells first seen by its observation.
    pub step_newly_seen: Vec<u16>,
}

impl EpisodeRecord {
    /// Number of decisions.
    pub fn decisions(&self) -> usize {
        self.decision_step.len()
    }

    /// Number of clusters over all decisions.
    pub fn clusters(&self) -> usize {
        self.cluster_size.len()
    }

    fn clear(&mut self) {
        *self = EpisodeRecord {
            cells: std::mem::take(&mut self.cells),
            mask: std::mem::take(&mut self.mask),
            ..EpisodeRecord::default()
        };
        self.cells.clear();
        self.mask.clear();
    }

    fn push_map(cells_out: &mut Vec<u8>, mask_out: &mut Vec<u8>, map: &ObservedMap) {
        cells_out.extend(map.cells().iter().flatten());
        mask_out.extend(map.mask().iter().map(|&b| b as u8));
    }
}

/// The observer that fills an [`EpisodeRecord`].
#[derive(Debug)]
pub struct Recorder<'a> {
    /// The record being filled.
    pub rec: &'a mut EpisodeRecord,
}

impl EpisodeObserver for Recorder<'_> {
    fn on_reset(&mut self, exec: &Executor) {
        let env = exec.env();
        let p = Pose::new(env.agent_pos(), env.agent_dir());
        self.rec.start = pose3(p);
        self.rec.side = exec.map().side();
    }

    fn wants_all_targets(&self) -> bool {
        true
    }

    fn on_decision(&mut self, d: &DecisionRecord<'_>) {
        let r = &mut *self.rec;
        r.decision_step.push(d.step as i32);
        EpisodeRecord::push_map(&mut r.cells, &mut r.mask, d.map);
        r.known_cells.push(d.map.seen_count() as i32);
        r.agent.push(pose3(d.agent));
        r.target.push(pos2(d.target));
        r.reach.push(pose3(d.reach));
        r.chosen.push(d.chosen as i32);
        r.plan_length.push(d.plan.len() as i32);
        let clusters = d.frontiers.clusters();
        r.cluster_count.push(clusters.len() as i32);
        for c in clusters {
            r.cluster_size.push(c.size as i32);
            r.cluster_target.push(c.target.map_or([-1, -1], pos2));
            r.cluster_target_cost
                .push(c.target.map_or(-1, |_| c.target_cost as i32));
            r.cluster_reach.push(c.reach.map_or([-1, -1, -1], pose3));
            r.cluster_reach_cost
                .push(c.reach.map_or(-1, |_| c.reach_cost as i32));
        }
    }

    fn on_step(&mut self, _exec: &Executor, s: &StepRecord) {
        let r = &mut *self.rec;
        r.action.push(s.action as u8);
        r.step_decision.push(r.decision_step.len() as i32 - 1);
        r.step_agent.push(pose3(s.agent));
        r.step_coverage.push(s.coverage as f32);
        r.step_newly_seen
            .push(s.newly_seen.min(u16::MAX as u32) as u16);
    }
}

/// A worker's episode runner and scratch: runs the expert on a seed and returns its record.
#[derive(Debug)]
pub struct Collector {
    runner: EpisodeRunner,
    stats: EpisodeStats,
}

impl Collector {
    /// A collector for `config`'s env and explorer.
    pub fn new(config: &ExpertConfig) -> Result<Collector> {
        Ok(Collector {
            runner: EpisodeRunner::new(&config.env, config.explore.clone())?,
            stats: EpisodeStats::default(),
        })
    }

    /// Runs env seed `seed` and records it.
    pub fn run(&mut self, seed: u64) -> EpisodeRecord {
        let mut rec = EpisodeRecord::default();
        self.run_into(seed, &mut rec);
        rec
    }

    /// Runs env seed `seed` into `rec` (cleared first; its big buffers are reused).
    pub fn run_into(&mut self, seed: u64, rec: &mut EpisodeRecord) {
        rec.clear();
        self.runner
            .run_with(seed, &mut self.stats, &mut Recorder { rec: &mut *rec });
        let s = &self.stats;
        rec.seed = seed;
        rec.covered = s.covered;
        rec.stuck = s.stuck;
        rec.steps = s.steps;
        rec.reachable = s.reachable;
        rec.coverage = s.coverage as f32;
        let map = self.runner.executor().map();
        EpisodeRecord::push_map(&mut rec.final_cells, &mut rec.final_mask, map);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_is_consistent_with_the_runner() {
        let cfg = ExpertConfig::default();
        let mut c = Collector::new(&cfg).unwrap();
        let r = c.run(100000);
        assert!(r.covered);
        assert_eq!(r.side, 40);
        let d = r.decisions();
        assert!(d > 2);
        assert_eq!(r.cells.len(), d * 40 * 40 * 3);
        assert_eq!(r.mask.len(), d * 40 * 40);
        assert_eq!(r.action.len(), r.steps as usize);
        assert_eq!(
            r.cluster_count.iter().sum::<i32>() as usize,
            r.cluster_size.len()
        );
        // Every step belongs to a decision, in order; the first decision is at step 0.
        assert_eq!(r.decision_step[0], 0);
        assert!(r.step_decision.windows(2).all(|w| w[0] <= w[1]));
        assert!(r.step_decision.iter().all(|&k| k >= 0 && (k as usize) < d));
        // The chosen cluster's target is the recorded target, and the mask is cells != 0.
        let mut off = 0usize;
        for k in 0..d {
            let ch = off + r.chosen[k] as usize;
            assert_eq!(r.cluster_target[ch], r.target[k]);
            off += r.cluster_count[k] as usize;
            let m = &r.mask[k * 1600..(k + 1) * 1600];
            let cells = &r.cells[k * 4800..(k + 1) * 4800];
            assert!((0..1600).all(|i| (m[i] != 0) == (cells[i * 3] != 0)));
            assert_eq!(m.iter().map(|&b| b as i32).sum::<i32>(), r.known_cells[k]);
        }
        // Reusing the buffers gives the same record.
        let mut again = r.clone();
        c.run_into(100000, &mut again);
        assert_eq!(again, r);
    }
}
