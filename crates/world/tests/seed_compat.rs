//! Differential test: `reset(seed)` reproduces MiniGrid 3.2.0's own resets (grid, pose, and the
//! generator state afterwards, so we consumed exactly MiniGrid's draws) for every layout family.
//! The fixtures were recorded from real MiniGrid by `tools/minigrid_resets.py`.

use fnav_world::np_rng::NpRandom;
use fnav_world::{Env, Grid, make};
use serde_json::Value;

#[test]
fn resets_match_minigrid_for_every_layout_family() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/minigrid_resets.json"
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert!(cases.len() >= 170);
    let mut failures = Vec::new();
    let mut families = std::collections::BTreeSet::new();
    for c in cases {
        let id = c["env_id"].as_str().unwrap();
        let seed = c["seed"].as_u64().unwrap();
        let (w, h) = (
            c["width"].as_u64().unwrap() as usize,
            c["height"].as_u64().unwrap() as usize,
        );
        let flat: Vec<u8> = c["grid"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as u8)
            .collect();
        let enc: Vec<Vec<[u8; 3]>> = (0..w)
            .map(|x| {
                (0..h)
                    .map(|y| {
                        let k = (x * h + y) * 3;
                        [flat[k], flat[k + 1], flat[k + 2]]
                    })
                    .collect()
            })
            .collect();
        let want = Grid::from_encoding(&enc).unwrap();
        let layout = make(id).unwrap();
        assert_eq!(
            layout.max_steps() as u64,
            c["max_steps"].as_u64().unwrap(),
            "{id} max_steps"
        );
        assert_eq!(
            layout.see_through_walls(),
            c["see_through_walls"].as_bool().unwrap(),
            "{id}"
        );
        let mut env = Env::new(layout.clone(), 7).unwrap();
        env.reset(seed);
        let pos = env.agent_pos();
        let pose_ok = [pos.x as i64, pos.y as i64]
            == [
                c["agent_pos"][0].as_i64().unwrap(),
                c["agent_pos"][1].as_i64().unwrap(),
            ]
            && env.agent_dir() as u64 == c["agent_dir"].as_u64().unwrap();
        // The generator state after generation: same draws consumed as MiniGrid.
        let mut rng = NpRandom::from_seed(seed);
        let mut g = Grid::new(1, 1).unwrap();
        layout.generate(&mut rng, &mut g);
        let (state, inc) = rng.bit_generator().state();
        let rng_ok = format!("{state:032x}") == c["rng_after"]["state"].as_str().unwrap()
            && format!("{inc:032x}") == c["rng_after"]["inc"].as_str().unwrap();
        if env.grid() != &want || !pose_ok || !rng_ok {
            failures.push(format!(
                "{id} seed {seed}: grid {} pose {pose_ok} rng {rng_ok}",
                env.grid() == &want
            ));
        }
        families.insert(id.split('-').nth(1).unwrap().to_string());
    }
    assert_eq!(families.len(), 4, "{families:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
