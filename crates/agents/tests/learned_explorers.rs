//! The learned explorers' parts built from burn networks in memory (random or zero weights,
//! which only burn initialises): the local driver's sampling and rescue, and an untrained
//! frontier proposer in the hierarchical explorer. The driver and the explorer are
//! `fnav-infer`'s; their tests on the shipped weights live there.

use std::path::Path;

use fnav_agents::explore::{
    FrontierProposer, HierarchicalConfig, HierarchicalExplorer, Proposer, frontier_goal,
};
use fnav_agents::frontier::learned::scorer;
use fnav_agents::local::{DriveEnd, DriveLimits, LocalDriver, driver_of, load_driver};
use fnav_learning::checkpoint;
use fnav_learning::nets::ConvLstmPolicyConfig;
use fnav_mapping::{Executor, PosePlanner, RunEpisode};
use fnav_tasks::local_task::LocalTaskConfig;
use fnav_world::{Action, make};

fn text_exec(text: &str) -> Executor {
    let state = fnav_world::textmap::parse(text, Path::new("test.txt")).unwrap();
    let layout: std::sync::Arc<dyn fnav_world::Layout> =
        std::sync::Arc::new(fnav_world::layout::FixedLayout::new(state));
    Executor::new(layout, 7).unwrap()
}

const OPEN: DriveLimits = DriveLimits {
    max_steps: 2000,
    coverage_threshold: 1.1,
    on_change: false,
};

fn explorer(p: Box<dyn Proposer>, cfg: HierarchicalConfig) -> HierarchicalExplorer {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/local_policy.safetensors");
    let driver = load_driver(&path, &fnav_learning::default_device()).unwrap();
    HierarchicalExplorer::new(make("MiniGrid-FourRooms-v0").unwrap(), cfg, driver, p).unwrap()
}

#[test]
fn sampled_drives_are_seeded_and_argmax_comes_back_when_sampling_is_off() {
    // A freshly initialised network of the shipped shape: its action distribution is wide,
    // so different seeds must give different drives (the shipped policy is so sure of
    // itself that its samples are nearly always its argmax).
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/local_policy.safetensors");
    let info = checkpoint::read_info(&path).unwrap();
    let net_cfg: ConvLstmPolicyConfig = info
        .extra_json(&path, "policy_config", "train local")
        .unwrap();
    let task: LocalTaskConfig = info
        .extra_json(&path, "task_config", "train local")
        .unwrap();
    let net = net_cfg.init(&fnav_learning::default_device(), 3).unwrap();
    let mut d = driver_of(&net, task).unwrap();
    let limits = DriveLimits {
        max_steps: 2000,
        coverage_threshold: 1.0,
        on_change: false,
    };
    // The actions of one drive from seed 100000's start to its nearest frontier goal.
    let run = |d: &mut LocalDriver, sampling: Option<u64>| -> Vec<Action> {
        let mut exec = Executor::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
        exec.reset(100_000);
        let mut fr = fnav_mapping::Frontiers::new();
        let mut pl = PosePlanner::new();
        fr.update(exec.map(), &mut pl);
        let goal = frontier_goal(exec.map(), &fr, &pl, &[]).unwrap();
        d.set_sampling(sampling);
        let mut acts = Vec::new();
        d.drive(&mut exec, goal, &limits, &mut |_, rep| {
            acts.push(rep.action.unwrap())
        });
        acts
    };
    let argmax = run(&mut d, None);
    let a = run(&mut d, Some(1));
    assert_eq!(a, run(&mut d, Some(1)), "same seed, same sampled drive");
    let others: Vec<Vec<Action>> = (2..8).map(|s| run(&mut d, Some(s))).collect();
    assert!(
        others.iter().any(|o| *o != a),
        "different seeds never changed a sampled drive"
    );
    assert_eq!(
        argmax,
        run(&mut d, None),
        "argmax after sampling is argmax again"
    );
}

/// A policy that spins is rescued: a zero-weight network's logits tie, so its argmax is
/// always `left` and without the rescue it spins until the budget ends. With it, after the
/// third left (right -> up -> left -> down) the planner turns once more (left: facing the
/// goal again) and steps forward onto it: 5 actions, 3 of them the policy's.
#[test]
fn a_spinning_policy_is_rescued_by_the_planner() {
    let (net_cfg, task) = {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/local_any.safetensors");
        let info = checkpoint::read_info(&path).unwrap();
        let n: ConvLstmPolicyConfig = info
            .extra_json(&path, "policy_config", "train local")
            .unwrap();
        let t: LocalTaskConfig = info
            .extra_json(&path, "task_config", "train local")
            .unwrap();
        (n, t)
    };
    let zero = net_cfg
        .init_for_load(&fnav_learning::default_device())
        .unwrap();
    let mut d = driver_of(&zero, task).unwrap();
    let mut exec = text_exec("#######\n#>....#\n#######\n");
    exec.reset(0);
    let goal = exec.map().agent().pos + fnav_world::Dir::Right.vec();
    let mut actions = Vec::new();
    let out = d.drive(&mut exec, goal, &OPEN, &mut |_, rep| {
        actions.push(rep.action.unwrap())
    });
    use Action::{Forward, Left};
    assert_eq!(actions, [Left, Left, Left, Left, Forward], "{out:?}");
    assert_eq!(out.end, DriveEnd::Reached);
    assert_eq!((out.rescues, out.policy_actions), (2, 3));
}

/// An untrained frontier-selection proposer (arbitrary but valid picks) ends in budget and
/// never wastes a proposal: its goals are reachable frontier cells.
#[test]
fn an_untrained_frontier_proposer_ends_in_budget_without_waste() {
    let net = fnav_learning::nets::FrontierPolicyConfig::default()
        .init(&fnav_learning::default_device(), 11)
        .unwrap();
    let p = FrontierProposer::new(scorer(&net).unwrap());
    let mut cfg = HierarchicalConfig::default();
    cfg.explore.max_steps = 300;
    let mut h = explorer(Box::new(p), cfg);
    for seed in [100_000u64, 100_004] {
        let s = h.run(seed);
        let e = h.last_episode();
        assert!(
            s.steps <= 300 && (s.covered || s.steps == 300),
            "{s:?} {e:?}"
        );
        assert_eq!(e.wasted, 0, "{e:?}");
        assert!(s.decisions > 2);
    }
}

/// `FrontierScorer::with_margin` on an untrained policy (its picks differ from
/// nearest-frontier's) at every decision of lockstep FourRooms episodes: the margin-`m` pick is
/// the argmax when its logit leads nearest-frontier's pick's by at least `m` and
/// nearest-frontier's pick otherwise, where nearest-frontier's pick is the frontier task's
/// candidate 0 (the expert's choice, independent of the scorer); both cases occur.
#[test]
fn a_margin_defers_to_nearest_frontier_unless_the_policy_leads_by_it() {
    use fnav_learning::nets::FrontierPolicyConfig;
    use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig};
    let net = FrontierPolicyConfig {
        max_candidates: 8,
        ..Default::default()
    }
    .init(&fnav_learning::default_device(), 11)
    .unwrap();
    let plain = scorer(&net).unwrap();
    let m = 0.0005;
    let mut sure = plain.clone().with_margin(m);
    let mut plain = plain;
    let mut t = FrontierTask::new(FrontierTaskConfig {
        max_candidates: 8,
        ..Default::default()
    })
    .unwrap();
    let (mut kept, mut deferred) = (0, 0);
    for seed in 100000..100004 {
        t.reset(seed);
        while !t.done() {
            let nf = t.cluster_index()[0];
            let ranked = plain.rank(t.executor().map(), t.frontiers()).to_vec();
            let (best, lead) = (ranked[0].1, ranked[0].0);
            let nf_logit = ranked.iter().find(|r| r.1 == nf).unwrap().0;
            let got = sure.pick(t.executor().map(), t.frontiers()).unwrap();
            if best != nf && lead - nf_logit >= m {
                assert_eq!(got, best, "seed {seed}");
                kept += 1;
            } else {
                assert_eq!(got, nf, "seed {seed}");
                deferred += (best != nf) as usize;
            }
            let k = t.cluster_index().iter().position(|&c| c == best).unwrap();
            t.step(k).unwrap();
        }
    }
    assert!(kept > 5 && deferred > 5, "{kept} kept, {deferred} deferred");
}

/// `FrontierScorer::ensemble` of two untrained policies of different widths (the 16 features
/// and the candidate view's 258) at every decision of lockstep FourRooms episodes: every
/// candidate's ensemble logit is the mean of the two members' own logits (each member scored
/// alone, on rows its own width), so the narrower member reads exactly the prefix of the
/// widest member's rows; the ensemble's pick is the argmax of that mean and differs from
/// both members' picks at some decision. A member whose rows do not begin the widest one's
/// (the tour features' 20 against the view's 258) is refused.
#[test]
fn an_ensemble_scores_the_mean_of_its_members_logits() {
    use fnav_agents::frontier::learned::FrontierScorer;
    use fnav_learning::nets::FrontierPolicyConfig;
    use fnav_tasks::frontier_task::{FrontierTask, FrontierTaskConfig, RowLayout};
    let net = |cand_features: usize, seed: u64| {
        let n = FrontierPolicyConfig {
            max_candidates: 8,
            cand_features,
            ..Default::default()
        }
        .init(&fnav_learning::default_device(), seed)
        .unwrap();
        scorer(&n).unwrap()
    };
    let view = RowLayout::ALL
        .iter()
        .find(|l| l.view && !l.tour && !l.coarse)
        .unwrap();
    let tour = RowLayout::ALL.iter().find(|l| l.tour && !l.view).unwrap();
    let (mut narrow, mut wide) = (net(16, 21), net(view.width(), 22));
    let mut ens = FrontierScorer::ensemble(vec![narrow.clone(), wide.clone()]).unwrap();
    assert_eq!(ens.ensemble_size(), 2);
    let err = FrontierScorer::ensemble(vec![net(tour.width(), 23), wide.clone()])
        .expect_err("20 does not begin 258");
    assert!(err.to_string().contains("do not begin"), "{err}");
    let mut t = FrontierTask::new(FrontierTaskConfig {
        max_candidates: 8,
        candidate_view: true,
        ..Default::default()
    })
    .unwrap();
    let (mut checked, mut own_pick) = (0, 0);
    for seed in 100000..100008 {
        t.reset(seed);
        while !t.done() {
            let (m, f) = (t.executor().map(), t.frontiers());
            let a = narrow.rank(m, f).to_vec();
            let b = wide.rank(m, f).to_vec();
            let e = ens.rank(m, f).to_vec();
            assert_eq!(e.len(), a.len());
            for &(le, c) in &e {
                let la = a.iter().find(|r| r.1 == c).unwrap().0;
                let lb = b.iter().find(|r| r.1 == c).unwrap().0;
                let want = (la + lb) / 2.0;
                assert!(
                    (le - want).abs() <= 1e-5 * (1.0 + want.abs()),
                    "seed {seed}: {le} vs {want}"
                );
                checked += 1;
            }
            own_pick += (e[0].1 != a[0].1 && e[0].1 != b[0].1) as usize;
            let k = t.cluster_index().iter().position(|&c| c == e[0].1).unwrap();
            t.step(k).unwrap();
        }
    }
    assert!(
        checked > 100 && own_pick > 0,
        "{checked} logits, {own_pick} own picks"
    );
}
