//! Named weights, the kernels' one input: each a shape and row-major `f32` values under its
//! path in the network (`convs.0.weight`, `lstm_input.bias`, ...), as burn's module tree
//! names them and as the safetensors files store them (behind a `policy.` prefix). They come
//! from a trained network in memory (`fnav-agents` converts burn modules) or straight from a
//! file ([`Params::read`]).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use safetensors::{Dtype, SafeTensors};

use crate::dense::Dense;

/// What can go wrong reading weights; every message names the file (or says it is in memory).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file cannot be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Settings that cannot work (a task config the policy's network cannot read).
    #[error("invalid config: {0}")]
    Config(String),
    /// A policy that does not fit the task or layout it is given.
    #[error("environment/policy mismatch: {0}")]
    Mismatch(String),
    /// The weights or their description are not what the kernel needs.
    #[error("{where_}: {problem}")]
    Weights {
        /// The file, or `weights in memory`.
        where_: String,
        /// What is wrong.
        problem: String,
    },
}

/// The crate's result.
pub type Result<T> = std::result::Result<T, Error>;

/// One tensor: its shape and values.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Shape.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub values: Vec<f32>,
}

/// A network's weights by path, and where they came from (for error messages).
#[derive(Clone, Debug, Default)]
pub struct Params {
    /// By path.
    pub map: BTreeMap<String, Param>,
    /// The file, or `weights in memory`.
    pub source: String,
}

impl Params {
    /// Weights in memory (e.g. converted from a burn module).
    pub fn in_memory(map: BTreeMap<String, Param>) -> Params {
        Params {
            map,
            source: "weights in memory".into(),
        }
    }

    /// An error about these weights.
    pub fn error(&self, problem: impl Into<String>) -> Error {
        Error::Weights {
            where_: self.source.clone(),
            problem: problem.into(),
        }
    }

    /// Reads the `f32` tensors under `prefix` (stripped) of a safetensors file, and its
    /// metadata. Refuses unreadable files, other dtypes and non-finite weights.
    pub fn read(path: &Path, prefix: &str) -> Result<(Params, HashMap<String, String>)> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Params::from_bytes(&bytes, &path.display().to_string(), prefix)
    }

    /// [`Params::read`] of a file's bytes; `source` names it in errors.
    pub fn from_bytes(
        bytes: &[u8],
        source: &str,
        prefix: &str,
    ) -> Result<(Params, HashMap<String, String>)> {
        let bad = |problem: String| Error::Weights {
            where_: source.to_string(),
            problem,
        };
        let (_, header) = SafeTensors::read_metadata(bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| bad(format!("not a safetensors file: {e}")))?;
        let mut map = BTreeMap::new();
        for (name, view) in st.tensors() {
            let Some(path_in_net) = name.strip_prefix(prefix) else {
                continue;
            };
            if view.dtype() != Dtype::F32 {
                return Err(bad(format!("tensor {name} is {:?}, not F32", view.dtype())));
            }
            let values: Vec<f32> = view
                .data()
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect();
            if values.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("tensor {name} holds NaN or infinity")));
            }
            map.insert(
                path_in_net.to_string(),
                Param {
                    shape: view.shape().to_vec(),
                    values,
                },
            );
        }
        if map.is_empty() {
            return Err(bad(format!("it holds no `{prefix}` tensors")));
        }
        let params = Params {
            map,
            source: source.to_string(),
        };
        Ok((params, meta))
    }

    /// The dense layer `name` (`name.weight` `[d_in, d_out]`, optional `name.bias` `[d_out]`);
    /// `d_in` must be `want_in` when given.
    pub(crate) fn dense(&self, name: &str, want_in: Option<usize>) -> Result<Dense> {
        let w = self
            .map
            .get(&format!("{name}.weight"))
            .ok_or_else(|| self.error(format!("parameter `{name}.weight` is missing")))?;
        let [d_in, d_out] = w.shape[..] else {
            return Err(self.error(format!("`{name}.weight` has shape {:?}, not 2-d", w.shape)));
        };
        if want_in.is_some_and(|want| want != d_in) || d_out == 0 {
            return Err(self.error(format!(
                "`{name}.weight` has shape {:?}, expected [{}, _]",
                w.shape,
                want_in.unwrap_or(d_in)
            )));
        }
        let b = match self.map.get(&format!("{name}.bias")) {
            None => vec![0.0; d_out],
            Some(b) if b.shape == [d_out] => b.values.clone(),
            Some(b) => {
                return Err(self.error(format!(
                    "`{name}.bias` has shape {:?}, expected [{d_out}]",
                    b.shape
                )));
            }
        };
        if w.values.len() != d_in * d_out {
            return Err(self.error(format!("`{name}.weight` holds the wrong number of values")));
        }
        Ok(Dense::new(w.values.clone(), b, d_out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn param(shape: &[usize], v: f32) -> Param {
        Param {
            shape: shape.to_vec(),
            values: vec![v; shape.iter().product()],
        }
    }

    /// Garbage, missing tensors and wrong shapes are errors that name the source; a good
    /// layer reads its weights and bias.
    #[test]
    fn bad_weights_are_errors_naming_their_source() {
        let e = Params::from_bytes(b"not a safetensors file", "w.safetensors", "policy.")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("w.safetensors: not a safetensors file"),
            "{e}"
        );
        let e = Params::read(Path::new("/no/such/file.safetensors"), "policy.")
            .unwrap_err()
            .to_string();
        assert!(e.contains("/no/such/file.safetensors"), "{e}");
        let mut map = BTreeMap::new();
        map.insert("fc.weight".to_string(), param(&[3, 2], 0.5));
        map.insert("fc.bias".to_string(), param(&[2], 1.0));
        map.insert("odd.weight".to_string(), param(&[3], 0.5));
        let p = Params::in_memory(map);
        let d = p.dense("fc", Some(3)).unwrap();
        let mut out = [0.0; 2];
        d.forward(
            &[1.0, 0.0, 2.0],
            &mut out,
            &mut crate::dense::Scratch::default(),
        );
        assert_eq!(out, [2.5, 2.5]);
        for (name, want_in, needle) in [
            ("fc", Some(4), "expected [4, _]"),
            ("odd", None, "not 2-d"),
            ("none", None, "`none.weight` is missing"),
        ] {
            let e = p.dense(name, want_in).map(|_| ()).unwrap_err().to_string();
            assert!(
                e.starts_with("weights in memory: ") && e.contains(needle),
                "{e}"
            );
        }
    }
}
