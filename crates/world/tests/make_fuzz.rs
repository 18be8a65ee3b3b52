//! Fuzzing `make`: ids and `key=value` parameters built from edge values, for every family. Any
//! id is `Ok` or an error naming it, and every id that `make` accepts resets without a panic
//! (layouts draw with `NpRandom::integers`, which panics on an empty range). Set
//! `FNAV_FUZZ_CASES` for more cases (default 3000).

use std::panic::{AssertUnwindSafe, catch_unwind};

use fnav_base::fuzz::{Mix, cases};
use fnav_world::{Env, make};

const NUMBERS: [&str; 24] = [
    "0", "1", "2", "3", "4", "5", "6", "7", "8", "9", "10", "11", "12", "13", "15", "16", "24",
    "31", "33", "-1", "0.0", "0.5", "1.0", "none",
];
const PROBS: [&str; 8] = ["0", "0.0", "0.3", "1", "1.0", "-0.1", "1.5", "nan"];

fn case(m: &mut Mix) -> String {
    let side = |m: &mut Mix| m.pick(&NUMBERS);
    match m.next_u64() % 8 {
        0 => format!("MiniGrid-Empty-{0}x{0}-v0", side(m)),
        1 => format!("MiniGrid-Empty-Random-{0}x{0}-v0", side(m)),
        2 => format!("MiniGrid-DoorKey-{0}x{0}-v0", side(m)),
        3 => format!("MiniGrid-MultiRoom-N{}-S{}-v0", side(m), side(m)),
        family => {
            let (base, keys): (String, &[&str]) = match family {
                4 => (
                    format!("FrontierNav-Floorplan-{}x{}-v0", side(m), side(m)),
                    &[
                        "width",
                        "height",
                        "min_room_size",
                        "max_room_size",
                        "corridor_prob",
                        "corridor_width",
                        "loop_prob",
                        "closed_door_prob",
                        "max_steps",
                    ],
                ),
                5 => (
                    format!(
                        "FrontierNav-{}-{}x{}-v0",
                        m.pick(&["Maze", "BraidMaze"]),
                        side(m),
                        side(m)
                    ),
                    &["width", "height", "corridor_width", "braid", "max_steps"],
                ),
                6 => (
                    format!("FrontierNav-MultiRoom-N{}-S{}-v0", side(m), side(m)),
                    &[
                        "width",
                        "height",
                        "min_rooms",
                        "max_rooms",
                        "min_room_size",
                        "max_room_size",
                        "max_attempts",
                        "fill_outside",
                        "max_steps",
                    ],
                ),
                _ => (
                    format!(
                        "FrontierNav-{}-v0",
                        m.pick(&["Floorplan", "Maze", "BraidMaze", "MultiRoom"])
                    ),
                    &[
                        "width",
                        "height",
                        "corridor_width",
                        "min_room_size",
                        "max_rooms",
                    ],
                ),
            };
            let n = m.next_u64() % 4;
            let pairs: Vec<String> = (0..n)
                .map(|_| {
                    let key = m.pick(keys);
                    let value = match key {
                        "width" | "height" => {
                            m.pick(&["8", "9", "12", "16", "21", "33", "64", "100", "5", "0"])
                        }
                        k if k.ends_with("prob") || k == "braid" => m.pick(&PROBS),
                        "fill_outside" => m.pick(&["true", "false", "1"]),
                        "max_attempts" => m.pick(&["0", "1", "2", "50"]),
                        _ => m.pick(&NUMBERS),
                    };
                    format!("{key}={value}")
                })
                .collect();
            if pairs.is_empty() {
                base
            } else {
                format!("{base}:{}", pairs.join(","))
            }
        }
    }
}

#[test]
fn make_never_panics_and_accepted_ids_reset() {
    let cases = cases(3000);
    let mut m = Mix(16);
    let (mut accepted, mut failures) = (0, Vec::new());
    for _ in 0..cases {
        let id = case(&mut m);
        if std::env::var("FNAV_FUZZ_TRACE").is_ok() {
            eprintln!("{id}");
        }
        let outcome = catch_unwind(AssertUnwindSafe(|| match make(&id) {
            Err(e) => {
                assert!(e.to_string().contains(&id) || id.contains(':'), "{id}: {e}");
                false
            }
            Ok(layout) => {
                let mut env = Env::new(layout, 7).unwrap();
                for seed in 0..3 {
                    env.reset(seed);
                }
                true
            }
        }));
        match outcome {
            Ok(true) => accepted += 1,
            Ok(false) => {}
            Err(_) => failures.push(id),
        }
    }
    assert!(
        failures.is_empty(),
        "panicked on {} ids: {failures:#?}",
        failures.len()
    );
    assert!(
        accepted > cases / 10,
        "only {accepted} of {cases} ids accepted"
    );
}
