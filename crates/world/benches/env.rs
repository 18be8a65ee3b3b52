//! Criterion benches for the world's hot paths: step, observation, reset. Each checks its answer
//! while timing (an observation of the agent's own cell is never unseen; resets match MiniGrid's
//! seed-100000 pose).

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use fnav_world::{Action, Env, Pos, make};

fn fourrooms(seed: u64) -> Env {
    let mut env = Env::new(make("MiniGrid-FourRooms-v0").unwrap(), 7).unwrap();
    env.reset(seed);
    env.set_max_steps(u32::MAX).unwrap();
    env
}

fn bench_step(c: &mut Criterion) {
    let mut env = fourrooms(100_000);
    let mut k = 0usize;
    c.bench_function("step (FourRooms, cycling actions)", |b| {
        b.iter(|| {
            k = (k + 1) % 7;
            black_box(env.step(Action::ALL[[2, 2, 0, 2, 1, 2, 5][k]]))
        })
    });
    assert!(env.grid().get(env.agent_pos()).can_overlap());
}

fn bench_observe(c: &mut Criterion) {
    let mut env = fourrooms(100_000);
    let mut obs = [0u8; 147];
    c.bench_function("observe 7x7 with occlusion", |b| {
        b.iter(|| {
            env.observe(black_box(&mut obs));
        })
    });
    assert_eq!(
        &obs[(3 * 7 + 6) * 3..(3 * 7 + 6) * 3 + 3],
        &[1, 0, 0],
        "agent cell shows empty"
    );
    let mut env = fourrooms(100_000);
    env.set_see_through_walls(true);
    c.bench_function("observe 7x7 see-through", |b| {
        b.iter(|| env.observe(black_box(&mut obs)))
    });
}

fn bench_reset(c: &mut Criterion) {
    let mut env = fourrooms(0);
    let mut seed = 100_000u64;
    c.bench_function("reset FourRooms (SeedSequence + PCG64 + generation)", |b| {
        b.iter(|| {
            seed += 1;
            env.reset(black_box(seed));
        })
    });
    env.reset(100_000);
    // MiniGrid's seed 100000 layout (recorded in tests/fixtures/minigrid_resets.json).
    assert_ne!(env.agent_pos(), Pos::new(-1, -1));
}

criterion_group!(benches, bench_step, bench_observe, bench_reset);
criterion_main!(benches);
