//! Property tests over random-action episodes on every layout: the observed map never lies and
//! coverage never decreases.

use fnav_mapping::observed_map::EMPTY_ENCODING;
use fnav_mapping::{Coverage, Executor};
use fnav_world::{Action, Pos, make};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LAYOUTS: [&str; 4] = [
    "MiniGrid-FourRooms-v0",
    "MiniGrid-Empty-8x8-v0",
    "MiniGrid-DoorKey-8x8-v0",
    "MiniGrid-MultiRoom-N4-S5-v0",
];

/// Every seen canvas cell equals the true world cell it maps to (cells outside the world read
/// as walls, as the view shows them); the start cell reads empty.
fn check_map(ex: &Executor, id: &str) {
    let m = ex.map();
    let g = ex.env().grid();
    let start = m.centre();
    for x in 0..m.side() as i32 {
        for y in 0..m.side() as i32 {
            let p = Pos::new(x, y);
            if !m.is_seen(p) {
                continue;
            }
            let truth = g.get(m.to_world(p)).encode();
            if p == start && m.cell(p) == EMPTY_ENCODING {
                continue;
            }
            assert_eq!(m.cell(p), truth, "{id} seed {} canvas {p:?}", ex.seed());
        }
    }
    ex.check_pose().unwrap();
}

#[test]
fn seen_cells_equal_true_cells_and_coverage_never_decreases() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut naive = Coverage::new();
    for id in LAYOUTS {
        let mut ex = Executor::new(make(id).unwrap(), 7).unwrap();
        for ep in 0..12u64 {
            ex.reset(1000 + ep);
            assert_eq!(ex.map().cell(ex.map().centre()), EMPTY_ENCODING);
            naive.reset(ex.env().grid(), ex.env().agent_pos());
            let mut last = ex.coverage().fraction();
            for t in 0..300 {
                // All seven actions, forward more often so the agent travels.
                let a = match rng.random_range(0..10) {
                    0..=3 => Action::Forward,
                    k => Action::ALL[k - 3],
                };
                ex.step(a);
                let now = ex.coverage().fraction();
                assert!(now >= last, "{id}: coverage fell {last} -> {now}");
                last = now;
                if t % 10 == 0 {
                    check_map(ex_ref(&ex), id);
                    assert_eq!(naive.recount(ex.map()), ex.coverage().seen_cells(), "{id}");
                }
            }
            check_map(&ex, id);
        }
    }
}

fn ex_ref(e: &Executor) -> &Executor {
    e
}

#[test]
fn see_through_views_record_outside_cells_as_walls() {
    let mut ex = Executor::new(make("MiniGrid-Empty-8x8-v0").unwrap(), 7).unwrap();
    ex.reset(0);
    let m = ex.map();
    let outside = (0..m.side() as i32)
        .flat_map(|x| (0..m.side() as i32).map(move |y| Pos::new(x, y)))
        .filter(|&p| m.is_seen(p) && !ex.env().grid().contains(m.to_world(p)))
        .count();
    assert!(outside > 0, "Empty-8x8 sees through walls, past the border");
    check_map(&ex, "MiniGrid-Empty-8x8-v0");
}
