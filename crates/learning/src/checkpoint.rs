//! Checkpoints: one safetensors file holding a run's whole state, written atomically.
//!
//! Tensors: `policy.<path>` (the network), `adam.m.<path>` / `adam.v.<path>` (Adam's moments),
//! and `trainer.*` (the observation, episode-start flags, masks and LSTM state the next rollout
//! starts from), plus `env.state` (bytes) when the env can save itself. Metadata (strings): the
//! format tag, the PPO config as JSON, global step, update index, Adam's step, the trainer RNG's
//! ChaCha seed/stream/word position, and any caller extras (e.g. `policy_config`).
//!
//! A trainer resumed from a checkpoint continues exactly as the original would have, bit for
//! bit, when the env saves its state.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::tensor::Device;
use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::env::VecEnv;
use crate::optimizer::AdamState;
use crate::params::{NamedParam, load_named_params, named_params};
use crate::policy::Policy;
use crate::ppo::{PpoConfig, Trainer};
use crate::{Error, Result};

/// Format tag stored in every checkpoint's metadata.
pub const FORMAT: &str = "fnav-learning-checkpoint-v1";

/// The metadata of a checkpoint, readable without building a network.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckpointInfo {
    /// The PPO settings of the run.
    pub config: PpoConfig,
    /// Env steps taken when it was written.
    pub global_step: u64,
    /// Updates completed when it was written.
    pub update: u64,
    /// Caller extras (e.g. `policy_config`, the task's settings), as saved.
    pub extra: BTreeMap<String, String>,
}

impl CheckpointInfo {
    /// Decodes the JSON extra `key` of the checkpoint at `path` (e.g. `policy_config`); `kind`
    /// names the run that writes it (`train local`) for the missing-key error. Errors name the
    /// file and the key.
    pub fn extra_json<T: serde::de::DeserializeOwned>(
        &self,
        path: &Path,
        key: &str,
        kind: &str,
    ) -> Result<T> {
        let problem = |m: String| Error::Checkpoint {
            path: path.to_path_buf(),
            problem: m,
        };
        let json = self.extra.get(key).ok_or_else(|| {
            problem(format!(
                "metadata `{key}` is missing: not a `{kind}` checkpoint"
            ))
        })?;
        serde_json::from_str(json).map_err(|e| problem(format!("metadata `{key}`: {e}")))
    }
}

/// One tensor to write: name, dtype, shape and its little-endian bytes. Every safetensors
/// file of this crate is written from these through [`write_tensors`].
#[derive(Clone, Debug)]
pub struct Owned {
    /// Tensor name.
    pub name: String,
    /// Element type.
    pub dtype: Dtype,
    /// Shape.
    pub shape: Vec<usize>,
    /// Little-endian element bytes.
    pub bytes: Vec<u8>,
}

/// An f32 tensor.
pub fn f32s(name: String, shape: Vec<usize>, values: &[f32]) -> Owned {
    let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    Owned {
        name,
        dtype: Dtype::F32,
        shape,
        bytes,
    }
}

/// A bool tensor, stored as u8.
pub fn bools(name: String, values: &[bool]) -> Owned {
    Owned {
        name,
        dtype: Dtype::U8,
        shape: vec![values.len()],
        bytes: values.iter().map(|&b| b as u8).collect(),
    }
}

/// The values of an f32 tensor view, `None` for another dtype.
pub fn read_f32s(view: &TensorView<'_>) -> Option<Vec<f32>> {
    (view.dtype() == Dtype::F32).then(|| {
        view.data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    })
}

/// `safetensors::serialize` with the header's keys in sorted order. safetensors keeps the
/// metadata in a `HashMap`, whose iteration order changes from process to process: two runs
/// with the same seed wrote identical tensors and metadata under differently ordered headers.
/// Sorted, the same run gives the same file byte for byte. Every safetensors file this crate
/// writes goes through here.
pub fn serialize<S, V, I>(
    data: I,
    meta: Option<HashMap<String, String>>,
) -> std::result::Result<Vec<u8>, String>
where
    S: AsRef<str> + Ord + std::fmt::Display,
    V: safetensors::View,
    I: IntoIterator<Item = (S, V)>,
{
    let bytes = safetensors::serialize(data, &meta).map_err(|e| e.to_string())?;
    sort_header(&bytes)
}

/// Rewrites a serialised safetensors buffer with its header keys sorted (tensor offsets are
/// relative to the data, so the data section is copied as is).
fn sort_header(bytes: &[u8]) -> std::result::Result<Vec<u8>, String> {
    #[derive(serde::Serialize, serde::Deserialize)]
    struct Header {
        #[serde(
            rename = "__metadata__",
            default,
            skip_serializing_if = "Option::is_none"
        )]
        meta: Option<BTreeMap<String, String>>,
        #[serde(flatten)]
        tensors: BTreeMap<String, serde_json::Value>,
    }
    let n = bytes
        .get(..8)
        .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")) as usize)
        .ok_or("buffer shorter than its header length")?;
    let json = bytes.get(8..8 + n).ok_or("header longer than the buffer")?;
    let header: Header = serde_json::from_slice(json).map_err(|e| e.to_string())?;
    let mut out = serde_json::to_vec(&header).map_err(|e| e.to_string())?;
    // safetensors pads the header with spaces so the data starts 8-byte aligned.
    while out.len() % 8 != 0 {
        out.push(b' ');
    }
    let mut all = Vec::with_capacity(8 + out.len() + bytes.len() - 8 - n);
    all.extend_from_slice(&(out.len() as u64).to_le_bytes());
    all.extend_from_slice(&out);
    all.extend_from_slice(&bytes[8 + n..]);
    Ok(all)
}

/// Serialises `tensors` with `meta` (header sorted, [`serialize`]) and writes the file to
/// `path` atomically; errors name the file.
pub fn write_tensors(path: &Path, tensors: &[Owned], meta: HashMap<String, String>) -> Result<()> {
    // Every safetensors file of the project is written here: a non-finite value (a diverged
    // update, a corrupt network) is refused before anything reaches the disk, so no checkpoint,
    // best policy or export can carry one (issue 16).
    if let Some(o) = tensors.iter().find(|o| {
        o.dtype == Dtype::F32
            && o.bytes
                .chunks_exact(4)
                .any(|c| !f32::from_le_bytes([c[0], c[1], c[2], c[3]]).is_finite())
    }) {
        return Err(Error::Diverged(format!(
            "{}: tensor `{}` holds non-finite values (NaN or infinity); nothing was written",
            path.display(),
            o.name
        )));
    }
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|o| {
            TensorView::new(o.dtype, o.shape.clone(), &o.bytes)
                .map(|v| (o.name.clone(), v))
                .map_err(|e| problem(path, format!("tensor `{}`: {e}", o.name)))
        })
        .collect::<Result<_>>()?;
    let bytes = serialize(views, Some(meta))
        .map_err(|e| problem(path, format!("cannot serialise: {e}")))?;
    write_atomically(path, &bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, synced, then
/// renamed over the target, so a crash never leaves a half-written checkpoint.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(io)?;
    fnav_base::write_atomic(path, bytes).map_err(io)
}

/// A [`Error::Checkpoint`] naming `path`.
pub fn problem(path: &Path, what: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.to_path_buf(),
        problem: what.into(),
    }
}

/// The bytes of `path`; the error names it.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The tensors and metadata of any safetensors file (`bytes` read from `path`).
pub fn read_safetensors<'a>(
    path: &Path,
    bytes: &'a [u8],
) -> Result<(SafeTensors<'a>, HashMap<String, String>)> {
    let tensors = SafeTensors::deserialize(bytes)
        .map_err(|e| problem(path, format!("not a readable safetensors file ({e})")))?;
    let (_, meta) = SafeTensors::read_metadata(bytes)
        .map_err(|e| problem(path, format!("unreadable header ({e})")))?;
    Ok((tensors, meta.metadata().clone().unwrap_or_default()))
}

/// Like [`read_safetensors`], for files of this crate's checkpoint [`FORMAT`] only.
pub fn parse<'a>(
    path: &Path,
    bytes: &'a [u8],
) -> Result<(SafeTensors<'a>, HashMap<String, String>)> {
    let (tensors, meta) = read_safetensors(path, bytes)?;
    match meta.get("format").map(String::as_str) {
        Some(FORMAT) => Ok((tensors, meta)),
        Some(other) => Err(problem(
            path,
            format!("format `{other}`, expected `{FORMAT}`"),
        )),
        None => Err(problem(
            path,
            "no format tag: not a frontier-nav training checkpoint",
        )),
    }
}

fn meta_u64(path: &Path, meta: &HashMap<String, String>, key: &str) -> Result<u64> {
    meta.get(key)
        .ok_or_else(|| problem(path, format!("metadata `{key}` is missing")))?
        .parse()
        .map_err(|_| problem(path, format!("metadata `{key}` is not an integer")))
}

fn info_from(path: &Path, meta: &HashMap<String, String>) -> Result<CheckpointInfo> {
    let config_json = meta
        .get("ppo_config")
        .ok_or_else(|| problem(path, "metadata `ppo_config` is missing"))?;
    let config: PpoConfig = serde_json::from_str(config_json)
        .map_err(|e| problem(path, format!("metadata `ppo_config` is invalid: {e}")))?;
    let extra = meta
        .iter()
        .filter_map(|(k, v)| k.strip_prefix("extra.").map(|k| (k.to_string(), v.clone())))
        .collect();
    Ok(CheckpointInfo {
        config,
        global_step: meta_u64(path, meta, "global_step")?,
        update: meta_u64(path, meta, "update")?,
        extra,
    })
}

/// Reads a checkpoint's metadata (config, progress, extras) without loading tensors into a
/// network: enough to rebuild the network it was trained with.
pub fn read_info(path: impl AsRef<Path>) -> Result<CheckpointInfo> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let (_, meta) = parse(path, &bytes)?;
    info_from(path, &meta)
}

/// The f32 tensors whose names start with `prefix`, as parameters named without it.
pub fn prefixed_params(
    path: &Path,
    tensors: &SafeTensors<'_>,
    prefix: &str,
) -> Result<Vec<NamedParam>> {
    let mut out = Vec::new();
    for (name, view) in tensors.tensors() {
        let Some(param) = name.strip_prefix(prefix) else {
            continue;
        };
        let values =
            read_f32s(&view).ok_or_else(|| problem(path, format!("tensor `{name}` is not f32")))?;
        out.push(NamedParam {
            name: param.to_string(),
            shape: view.shape().to_vec(),
            values,
        });
    }
    Ok(out)
}

/// Loads only the network weights of a checkpoint into `policy` (built with the same shape),
/// e.g. for evaluation. Fails, naming the file, if the shapes differ.
pub fn load_policy<M: Module>(path: impl AsRef<Path>, policy: M) -> Result<M> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let (tensors, _) = parse(path, &bytes)?;
    let params = prefixed_params(path, &tensors, "policy.")?;
    if params.is_empty() {
        return Err(problem(path, "it holds no network parameters"));
    }
    load_named_params(policy, params).map_err(|e| problem(path, e))
}

impl<P: Policy, E: VecEnv> Trainer<P, E> {
    /// Writes the whole training state to `path` (atomically); `extra` entries are stored
    /// as metadata `extra.<key>` (e.g. the network's config, so it can be rebuilt).
    pub fn save_checkpoint(
        &self,
        path: impl AsRef<Path>,
        extra: &BTreeMap<String, String>,
    ) -> Result<()> {
        let path = path.as_ref();
        let mut owned = Vec::new();
        for p in named_params(&self.policy) {
            owned.push(f32s(format!("policy.{}", p.name), p.shape, &p.values));
        }
        let adam = self.optimizer.state();
        for (name, m, v) in &adam.moments {
            owned.push(f32s(format!("adam.m.{name}"), vec![m.len()], m));
            owned.push(f32s(format!("adam.v.{name}"), vec![v.len()], v));
        }
        owned.push(f32s(
            "trainer.obs".into(),
            vec![self.buffers.obs.len()],
            &self.buffers.obs,
        ));
        owned.push(bools("trainer.next_starts".into(), &self.next_starts));
        if !self.buffers.action_masks.is_empty() {
            owned.push(bools(
                "trainer.action_masks".into(),
                &self.buffers.action_masks,
            ));
        }
        if let Some((h, c)) = self.agent.state_host() {
            owned.push(f32s("trainer.lstm_h".into(), vec![h.len()], &h));
            owned.push(f32s("trainer.lstm_c".into(), vec![c.len()], &c));
        }
        if let Some(state) = self.env.save_state() {
            let n = state.len();
            owned.push(Owned {
                name: "env.state".into(),
                dtype: Dtype::U8,
                shape: vec![n],
                bytes: state,
            });
        }

        let mut meta = HashMap::new();
        meta.insert("format".to_string(), FORMAT.to_string());
        let config = serde_json::to_string(&self.config)
            .map_err(|e| problem(path, format!("cannot encode the config: {e}")))?;
        meta.insert("ppo_config".into(), config);
        meta.insert("global_step".into(), self.global_step.to_string());
        meta.insert("update".into(), self.update.to_string());
        meta.insert("adam_step".into(), adam.step.to_string());
        let seed: String = self
            .rng
            .get_seed()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        meta.insert("rng_seed".into(), seed);
        meta.insert("rng_stream".into(), self.rng.get_stream().to_string());
        meta.insert("rng_word_pos".into(), self.rng.get_word_pos().to_string());
        for (k, v) in extra {
            meta.insert(format!("extra.{k}"), v.clone());
        }

        write_tensors(path, &owned, meta)
    }

    /// Rebuilds a trainer from a checkpoint: `policy` must be a network of the saved shape
    /// (its weights are replaced) and `env` a fresh env of the same kind. Fails with a clear
    /// error, naming the file, if the file is missing, corrupt or for another network or env.
    pub fn resume(path: impl AsRef<Path>, policy: P, env: E, device: Device) -> Result<Self> {
        let path: PathBuf = path.as_ref().to_path_buf();
        let path = path.as_path();
        let bytes = read_file(path)?;
        let (tensors, meta) = parse(path, &bytes)?;
        let CheckpointInfo {
            config,
            global_step,
            update,
            ..
        } = info_from(path, &meta)?;

        let params = prefixed_params(path, &tensors, "policy.")?;
        let policy = load_named_params(policy, params).map_err(|e| problem(path, e))?;
        let mut trainer = Trainer::new(config, policy, env, device.clone())?;

        // Adam: moments by parameter path, and the step count.
        let m = prefixed_params(path, &tensors, "adam.m.")?;
        let mut v: BTreeMap<String, Vec<f32>> = prefixed_params(path, &tensors, "adam.v.")?
            .into_iter()
            .map(|p| (p.name, p.values))
            .collect();
        let mut moments = Vec::new();
        for p in m {
            let v = v
                .remove(&p.name)
                .ok_or_else(|| problem(path, format!("`adam.v.{}` is missing", p.name)))?;
            moments.push((p.name, p.values, v));
        }
        let step = meta_u64(path, &meta, "adam_step")?;
        trainer
            .optimizer
            .load_state(AdamState { step, moments }, &device);

        // Where the next rollout starts.
        let n = trainer.spec.num_envs;
        let f32_tensor = |name: &str, len: usize| -> Result<Vec<f32>> {
            let view = tensors
                .tensor(name)
                .map_err(|_| problem(path, format!("tensor `{name}` is missing")))?;
            let values =
                read_f32s(&view).ok_or_else(|| problem(path, format!("`{name}` is not f32")))?;
            if values.len() != len {
                return Err(problem(
                    path,
                    format!(
                        "`{name}` has {} values, this env/network needs {len}",
                        values.len()
                    ),
                ));
            }
            Ok(values)
        };
        let bool_tensor = |name: &str, len: usize| -> Result<Vec<bool>> {
            let view = tensors
                .tensor(name)
                .map_err(|_| problem(path, format!("tensor `{name}` is missing")))?;
            if view.dtype() != Dtype::U8 || view.data().len() != len {
                return Err(problem(path, format!("`{name}` does not match this env")));
            }
            Ok(view.data().iter().map(|&b| b != 0).collect())
        };
        match tensors.tensor("env.state") {
            Ok(state) => {
                trainer.env.load_state(state.data())?;
                trainer.buffers.obs = f32_tensor("trainer.obs", trainer.buffers.obs.len())?;
                trainer.next_starts = bool_tensor("trainer.next_starts", n)?;
                if !trainer.buffers.action_masks.is_empty() {
                    let len = trainer.buffers.action_masks.len();
                    trainer.buffers.action_masks = bool_tensor("trainer.action_masks", len)?;
                }
                if let Some(h) = trainer.policy.hidden_size() {
                    let hs = f32_tensor("trainer.lstm_h", n * h)?;
                    let cs = f32_tensor("trainer.lstm_c", n * h)?;
                    trainer.agent.set_state_host(hs, cs);
                }
            }
            Err(_) => {
                // The env could not save itself: start fresh episodes from a derived seed.
                let stream = crate::ppo::streams::ENV_RESEED ^ (update << 8);
                let seed = crate::ppo::derive_seed(trainer.config.seed, stream);
                trainer.env.reset(seed, &mut trainer.buffers)?;
                trainer.next_starts = vec![true; n];
            }
        }

        // The trainer's RNG, exactly where it was.
        let seed_hex = meta
            .get("rng_seed")
            .ok_or_else(|| problem(path, "metadata `rng_seed` is missing"))?;
        let mut seed = [0u8; 32];
        if seed_hex.len() != 64 {
            return Err(problem(path, "metadata `rng_seed` is not 32 hex bytes"));
        }
        for (i, byte) in seed.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&seed_hex[2 * i..2 * i + 2], 16)
                .map_err(|_| problem(path, "metadata `rng_seed` is not hex"))?;
        }
        let word_pos: u128 = meta
            .get("rng_word_pos")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| problem(path, "metadata `rng_word_pos` is missing or invalid"))?;
        let mut rng = <ChaCha8Rng as rand::SeedableRng>::from_seed(seed);
        rng.set_stream(meta_u64(path, &meta, "rng_stream")?);
        rng.set_word_pos(word_pos);
        trainer.rng = rng;
        trainer.global_step = global_step;
        trainer.update = update;
        Ok(trainer)
    }
}

/// Copies checkpoint `src` to `dst` with only the network (`policy.*` tensors) and the
/// metadata: what evaluation and shipping need (about a third of the size: no Adam moments, no
/// trainer state). The result loads with [`load_policy`] and [`read_info`], not with
/// [`Trainer::resume`](crate::ppo::Trainer::resume).
pub fn export_policy(src: &Path, dst: &Path) -> Result<()> {
    read_info(src)?;
    let bytes = read_file(src)?;
    let (tensors, meta) = read_safetensors(src, &bytes)?;
    let bad = |e: String| problem(src, e);
    let views: Vec<(String, TensorView<'_>)> = tensors
        .tensors()
        .into_iter()
        .filter(|(name, _)| name.starts_with("policy."))
        .collect();
    let out = serialize(views, Some(meta)).map_err(bad)?;
    write_atomically(dst, &out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tensor with a NaN or an infinity is never written, and no file appears.
    #[test]
    fn non_finite_tensors_are_not_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.safetensors");
        let ok = vec![f32s("a".into(), vec![2], &[1.0, 2.0])];
        write_tensors(&path, &ok, HashMap::new()).unwrap();
        std::fs::remove_file(&path).unwrap();
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let t = vec![ok[0].clone(), f32s("b".into(), vec![2], &[0.5, bad])];
            let e = write_tensors(&path, &t, HashMap::new())
                .unwrap_err()
                .to_string();
            assert!(e.contains("`b`") && e.contains("non-finite"), "{e}");
            assert!(!path.exists());
        }
    }

    #[test]
    fn serialized_headers_are_sorted_so_equal_content_gives_equal_bytes() {
        let data: Vec<f32> = (0..12).map(|i| i as f32 * 0.5).collect();
        let raw: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let file = |keys: &[usize]| {
            // Each HashMap has its own random iteration order.
            let meta: HashMap<String, String> = keys
                .iter()
                .map(|k| (format!("key{k}"), format!("value {k}")))
                .collect();
            let views = vec![
                (
                    "b",
                    TensorView::new(Dtype::F32, vec![3, 2], &raw[..24]).unwrap(),
                ),
                (
                    "a",
                    TensorView::new(Dtype::F32, vec![6], &raw[24..]).unwrap(),
                ),
            ];
            serialize(views, Some(meta)).unwrap()
        };
        let keys: Vec<usize> = (0..40).collect();
        let reversed: Vec<usize> = keys.iter().rev().copied().collect();
        let first = file(&keys);
        for _ in 0..5 {
            assert_eq!(file(&reversed), first);
        }
        // Still a valid file: same tensors, same metadata, data 8-byte aligned.
        let n = u64::from_le_bytes(first[..8].try_into().unwrap()) as usize;
        assert_eq!(n % 8, 0);
        let (_, meta) = SafeTensors::read_metadata(&first).unwrap();
        let meta = meta.metadata().clone().unwrap();
        let tensors = SafeTensors::deserialize(&first).unwrap();
        assert_eq!(meta.len(), 40);
        assert_eq!(meta["key7"], "value 7");
        assert_eq!(tensors.tensor("b").unwrap().data(), &raw[..24]);
        assert_eq!(tensors.tensor("a").unwrap().shape(), &[6]);
        assert_eq!(tensors.tensor("a").unwrap().data(), &raw[24..]);
        // Without metadata too.
        let plain = serialize(
            vec![("x", TensorView::new(Dtype::F32, vec![12], &raw).unwrap())],
            None,
        )
        .unwrap();
        assert_eq!(
            SafeTensors::deserialize(&plain)
                .unwrap()
                .tensor("x")
                .unwrap()
                .data(),
            &raw[..]
        );
    }
}
