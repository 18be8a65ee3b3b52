//! Property tests over random episodes on every layout family: invariants of MiniGrid's rules
//! and of the view, and determinism of seeding.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

use fnav_world::view::view_to_world;
use fnav_world::{Action, Cell, Env, make};
use proptest::prelude::*;

const IDS: [&str; 11] = [
    "MiniGrid-FourRooms-v0",
    "MiniGrid-Empty-8x8-v0",
    "MiniGrid-Empty-Random-6x6-v0",
    "MiniGrid-DoorKey-8x8-v0",
    "MiniGrid-MultiRoom-N4-S5-v0",
    "MiniGrid-MultiRoom-N2-S4-v0",
    "FrontierNav-Floorplan-32x32-v0",
    "FrontierNav-Floorplan-v0:width=20,height=14,closed_door_prob=0.3",
    "FrontierNav-Maze-31x31-v0",
    "FrontierNav-BraidMaze-31x31-v0:corridor_width=2",
    "FrontierNav-MultiRoom-N8-S10-v0",
];

/// Hash of a whole trajectory: every observation, pose, reward and flag.
fn trajectory_hash(id: &str, seed: u64, actions: &[u8]) -> u64 {
    let mut env = Env::new(make(id).unwrap(), 7).unwrap();
    env.reset(seed);
    let mut h = DefaultHasher::new();
    let mut obs = [0u8; 147];
    for &a in actions {
        let out = env.step(Action::ALL[a as usize % 7]);
        env.observe(&mut obs);
        (
            obs,
            env.agent_pos(),
            env.agent_dir(),
            out.reward.to_bits(),
            out.terminated,
            out.truncated,
        )
            .hash(&mut h);
        if out.done() {
            env.reset(seed + 1);
        }
    }
    h.finish()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn invariants_hold_along_random_episodes(
        layout_idx in 0usize..IDS.len(),
        seed in 0u64..1_000_000,
        actions in proptest::collection::vec(0u8..7, 1..400),
        stw in any::<bool>(),
    ) {
        let id = IDS[layout_idx];
        let mut env = Env::new(make(id).unwrap(), 7).unwrap();
        env.reset(seed);
        env.set_see_through_walls(stw);
        let max = env.max_steps();
        let mut obs = [0u8; 147];
        let mut steps_in_episode = 0u32;
        for &a in &actions {
            let before = (env.agent_pos(), env.agent_dir());
            let out = env.step(Action::ALL[a as usize]);
            steps_in_episode += 1;
            // Step counting and truncation.
            prop_assert_eq!(env.step_count(), steps_in_episode);
            prop_assert_eq!(out.truncated, steps_in_episode >= max);
            // The agent never stands on a cell it cannot occupy, and moves at most one cell.
            let c = env.grid().get(env.agent_pos());
            prop_assert!(c.can_overlap(), "{} agent on {:?}", id, c);
            let d = env.agent_pos() - before.0;
            prop_assert!(d.x.abs() + d.y.abs() <= 1);
            if a != 2 { prop_assert_eq!(env.agent_pos(), before.0); }
            if out.reward != 0.0 { prop_assert!(out.terminated && out.reward > 0.0 && out.reward <= 1.0); }
            // The view: agent cell shows what is carried (or empty), always visible.
            env.observe(&mut obs);
            let k = (3 * 7 + 6) * 3;
            let carried = env.carrying().unwrap_or(Cell::EMPTY).encode();
            prop_assert_eq!(&obs[k..k + 3], &carried[..]);
            prop_assert!(env.visibility()[3 * 7 + 6]);
            // Every visible cell but the agent's shows the true world cell (or a wall outside).
            for i in 0..7 {
                for j in 0..7 {
                    let m = env.visibility()[i * 7 + j];
                    let o = &obs[(i * 7 + j) * 3..(i * 7 + j) * 3 + 3];
                    if !m { prop_assert_eq!(o, &[0, 0, 0][..]); continue; }
                    if (i, j) == (3, 6) { continue; }
                    let w = view_to_world(env.agent_pos(), env.agent_dir(), 7, i, j);
                    prop_assert_eq!(o, &env.grid().get(w).encode()[..]);
                }
            }
            if stw { prop_assert!(env.visibility().iter().all(|&v| v)); }
            if out.done() {
                env.reset(seed.wrapping_add(1));
                env.set_see_through_walls(stw);
                steps_in_episode = 0;
            }
        }
    }
}

#[test]
fn same_seed_same_hash_different_seed_different_hash() {
    let actions: Vec<u8> = (0..600u32)
        .map(|t| ((t * 7919 + t / 3) % 7) as u8)
        .collect();
    for id in IDS {
        let a = trajectory_hash(id, 4242, &actions);
        assert_eq!(
            a,
            trajectory_hash(id, 4242, &actions),
            "{id} is not deterministic"
        );
        if id != "MiniGrid-Empty-8x8-v0" {
            // Empty-8x8 has a fixed start and layout: seeds change nothing there, as in MiniGrid.
            assert_ne!(
                a,
                trajectory_hash(id, 4243, &actions),
                "{id}: seed changed nothing"
            );
        }
    }
}

/// Layout hashes of consecutive seeds, generated on a rayon pool of `threads` threads.
fn layout_hashes(id: &str, threads: usize) -> Vec<u64> {
    use rayon::prelude::*;
    let layout = make(id).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        (100_000u64..100_048)
            .into_par_iter()
            .map(|seed| {
                let mut env = Env::new(layout.clone(), 7).unwrap();
                env.reset(seed);
                let mut h = DefaultHasher::new();
                (env.grid(), env.agent_pos(), env.agent_dir()).hash(&mut h);
                h.finish()
            })
            .collect()
    })
}

#[test]
fn procedural_layouts_do_not_depend_on_the_thread_count() {
    for id in fnav_world::layout::registered_ids()
        .iter()
        .filter(|id| !id.contains("-511x") && !id.contains("-512x"))
    {
        let one = layout_hashes(id, 1);
        assert_eq!(one, layout_hashes(id, 4), "{id}");
        let distinct: std::collections::HashSet<_> = one.iter().collect();
        assert_eq!(
            distinct.len(),
            one.len(),
            "{id}: every seed gives its own layout"
        );
    }
}
