//! Fuzzing the config and weight-file loaders: every shipped `configs/*.toml` and every shipped
//! `assets/*.safetensors` is mutated (`fnav_base::fuzz`; for configs also lines dropped or
//! repeated, values replaced by edge values, keys misspelt; for weights half the mutations
//! land in the JSON header, where sizes and offsets live) and loaded with the loader its command
//! uses (frontier files also with `fnav-infer`'s burn-free loader, the Python package's). Each
//! load must return `Ok` or an error that names the file: never a panic, never an abort. A weight file that loads must hold only finite weights (the loaders refuse NaN and
//! infinity). Set `FNAV_FUZZ_CASES` for more cases (default 200 per file).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use fnav_agents::RunConfig;
use fnav_agents::frontier::FrontierTrainConfig;
use fnav_agents::global::GlobalTrainConfig;
use fnav_agents::global::eval::load_global_policy;
use fnav_agents::local::{TrainLocalConfig, load_local_policy};
use fnav_base::fuzz::{Mix, cases, mutate_bytes};
use fnav_learning::nets::FrontierPolicy;
use fnav_learning::params::named_params;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

/// A line-level mutation of a TOML text.
fn mutate_toml(text: &str, m: &mut Mix) -> Vec<u8> {
    const EDGE: [&str; 14] = [
        "0",
        "-1",
        "18446744073709551615",
        "18446744073709551616",
        "1e309",
        "nan",
        "-inf",
        "1e-45",
        "\"\"",
        "[]",
        "true",
        "{}",
        "4294967296",
        "\"MiniGrid-Bogus-v9\"",
    ];
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return Vec::new();
    }
    let i = m.below(lines.len());
    match m.next_u64() % 5 {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        2 | 3 => {
            // A value replaced (the most common real mistake), or a key misspelt.
            let assigns: Vec<usize> = (0..lines.len())
                .filter(|&j| lines[j].contains(" = "))
                .collect();
            if let Some(&j) = assigns.get(m.below(assigns.len())) {
                let (key, _) = lines[j].split_once(" = ").unwrap();
                lines[j] = if m.next_u64().is_multiple_of(4) {
                    format!("{key}x = 1")
                } else {
                    format!("{key} = {}", EDGE[m.below(EDGE.len())])
                };
            }
        }
        _ => {
            let mut b = lines.join("\n").into_bytes();
            mutate_bytes(&mut b, m);
            return b;
        }
    }
    lines.join("\n").into_bytes()
}

/// Runs `load` on `path` under `catch_unwind`: a panic fails, an error must name `path`.
/// Returns whether it loaded.
fn check<T>(path: &Path, what: &str, load: impl FnOnce(&Path) -> fnav_agents::Result<T>) -> bool {
    match catch_unwind(AssertUnwindSafe(|| load(path))) {
        Err(_) => panic!("{what}: the loader panicked"),
        Ok(Err(e)) => {
            let mut msg = e.to_string();
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                msg += &format!(": {s}");
                source = s.source();
            }
            let name = path.display().to_string();
            assert!(
                msg.contains(&name),
                "{what}: the error names no file: {msg}"
            );
            false
        }
        Ok(Ok(_)) => true,
    }
}

#[test]
fn mutated_configs_load_or_name_the_file() {
    let t = tempfile::tempdir().unwrap();
    let configs = shipped("configs", "toml");
    assert!(configs.len() >= 10);
    let (mut loaded, mut refused) = (0, 0);
    for (f, cfg) in configs.iter().enumerate() {
        let name = cfg.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(cfg).unwrap();
        let target = t.path().join(&name);
        let mut m = Mix(100 + f as u64);
        for case in 0..cases(200) {
            std::fs::write(&target, mutate_toml(&text, &mut m)).unwrap();
            let what = format!("{name} case {case}");
            let ok = if name.starts_with("global_") {
                check(&target, &what, |p| GlobalTrainConfig::load(p).map(|_| ()))
            } else if name.starts_with("local_") {
                check(&target, &what, |p| TrainLocalConfig::load(p).map(|_| ()))
            } else {
                check(&target, &what, |p| FrontierTrainConfig::load(p).map(|_| ()))
            };
            if ok { loaded += 1 } else { refused += 1 }
        }
    }
    // Both outcomes happen: a loader that refused (or accepted) everything would pass the loop.
    assert!(
        loaded > 0 && refused > loaded / 4,
        "{loaded} loaded, {refused} refused"
    );
}

/// Every float of a loaded network is finite.
fn finite<M: fnav_learning::burn::module::Module>(net: &M) -> bool {
    named_params(net)
        .iter()
        .all(|p| p.values.iter().all(|v| v.is_finite()))
}

#[test]
fn mutated_weight_files_load_or_name_the_file() {
    let t = tempfile::tempdir().unwrap();
    let device = fnav_learning::default_device();
    let assets = shipped("assets", "safetensors");
    assert!(assets.len() >= 4);
    let (mut loaded, mut refused) = (0, 0);
    for (f, asset) in assets.iter().enumerate() {
        let name = asset.file_name().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(asset).unwrap();
        let header = 8 + u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let target = t.path().join(&name);
        let mut m = Mix(200 + f as u64);
        for case in 0..cases(200) {
            let mut b = if m.next_u64().is_multiple_of(2) {
                let mut head = bytes[..header].to_vec();
                mutate_bytes(&mut head, &mut m);
                head.extend_from_slice(&bytes[header..]);
                head
            } else {
                let mut b = bytes.clone();
                mutate_bytes(&mut b, &mut m);
                b
            };
            if m.next_u64().is_multiple_of(8) {
                // Weights overwritten with NaN or infinity, header intact.
                let i = header + m.below(bytes.len() - header - 4);
                let v = if m.next_u64().is_multiple_of(2) {
                    f32::NAN
                } else {
                    f32::INFINITY
                };
                b = bytes.clone();
                b[i & !3..(i & !3) + 4].copy_from_slice(&v.to_le_bytes());
            }
            std::fs::write(&target, &b).unwrap();
            let what = format!("{name} case {case}");
            let ok = if name.starts_with("frontier") {
                // The burn-free loader (the Python package's) on the same bytes: it accepts
                // what burn's accepts.
                let direct = check(&target, &what, |p| {
                    fnav_infer::FrontierScorer::load(p)
                        .map_err(|e| fnav_agents::Error::Msg(e.to_string()))?;
                    Ok(())
                });
                let burn = check(&target, &what, |p| {
                    let net = FrontierPolicy::load(p, &device)?;
                    assert!(finite(&net), "{what}: non-finite weights loaded");
                    Ok(())
                });
                assert!(
                    !burn || direct,
                    "{what}: burn loads it, fnav-infer does not"
                );
                burn
            } else if name.starts_with("local") {
                check(&target, &what, |p| {
                    let (net, _) = load_local_policy(p, &device)?;
                    assert!(finite(&net), "{what}: non-finite weights loaded");
                    Ok(())
                })
            } else {
                check(&target, &what, |p| {
                    let (net, _) = load_global_policy(p, &device)?;
                    assert!(finite(&net), "{what}: non-finite weights loaded");
                    Ok(())
                })
            };
            if ok { loaded += 1 } else { refused += 1 }
        }
    }
    assert!(
        loaded > 0 && refused > 0,
        "{loaded} loaded, {refused} refused"
    );
}
