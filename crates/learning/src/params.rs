//! Named access to a module's float parameters, by their dotted path in the module tree
//! (`actor.0.weight`): the names checkpoints and optimiser state use, stable across runs
//! (unlike burn's random parameter ids).

use std::collections::BTreeMap;

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::{Tensor, TensorData};

/// One parameter's values, host side.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedParam {
    /// Dotted path in the module tree.
    pub name: String,
    /// Shape.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub values: Vec<f32>,
}

struct Collect {
    path: Vec<String>,
    out: Vec<NamedParam>,
}

impl ModuleVisitor for Collect {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let shape = t.dims().to_vec();
        let values = t
            .into_data()
            .convert::<f32>()
            .try_to_vec::<f32>()
            .unwrap_or_default();
        self.out.push(NamedParam {
            name: self.path.join("."),
            shape,
            values,
        });
    }
}

/// Every float parameter of `module`, in visiting order, with its path, shape and values.
pub fn named_params<M: Module>(module: &M) -> Vec<NamedParam> {
    let mut visitor = Collect {
        path: Vec::new(),
        out: Vec::new(),
    };
    module.visit(&mut visitor);
    visitor.out
}

struct Load<'a> {
    path: Vec<String>,
    values: &'a mut BTreeMap<String, NamedParam>,
    errors: Vec<String>,
}

impl ModuleMapper for Load<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let name = self.path.join(".");
        let (id, tensor, mapper) = param.consume();
        let Some(saved) = self.values.remove(&name) else {
            self.errors.push(format!("parameter `{name}` is missing"));
            return Param::from_mapped_value(id, tensor, mapper);
        };
        let dims = tensor.dims().to_vec();
        if saved.shape != dims {
            self.errors.push(format!(
                "parameter `{name}` has shape {:?} in the file but {dims:?} in the network",
                saved.shape
            ));
            return Param::from_mapped_value(id, tensor, mapper);
        }
        let require_grad = tensor.is_require_grad();
        let autodiff = tensor.is_autodiff();
        let device = tensor.device();
        let mut loaded = Tensor::<D>::from_data(TensorData::new(saved.values, dims), &device);
        if autodiff {
            loaded = loaded.autodiff();
        }
        if require_grad {
            loaded = loaded.require_grad();
        }
        Param::from_mapped_value(id, loaded, mapper)
    }
}

/// Replaces `module`'s parameters by `values` (by path). Fails, naming the parameters, when
/// one is missing, has another shape, or is left over (the file is for another network).
pub fn load_named_params<M: Module>(
    module: M,
    values: Vec<NamedParam>,
) -> std::result::Result<M, String> {
    // A network with NaN or infinite weights is no policy: it acts like a constant one and
    // evaluates as if it worked (issue 16), so loading refuses it.
    if let Some(p) = values
        .iter()
        .find(|p| p.values.iter().any(|v| !v.is_finite()))
    {
        let bad = p.values.iter().filter(|v| !v.is_finite()).count();
        return Err(format!(
            "parameter `{}` holds {bad} non-finite values (NaN or infinity): the weights are \
             corrupt or the training that wrote them diverged",
            p.name
        ));
    }
    let mut map: BTreeMap<String, NamedParam> =
        values.into_iter().map(|p| (p.name.clone(), p)).collect();
    let mut mapper = Load {
        path: Vec::new(),
        values: &mut map,
        errors: Vec::new(),
    };
    let module = module.map(&mut mapper);
    let mut errors = mapper.errors;
    for extra in map.keys() {
        errors.push(format!("parameter `{extra}` is not in the network"));
    }
    if errors.is_empty() {
        return Ok(module);
    }
    let more = errors.len().saturating_sub(3);
    errors.truncate(3);
    let tail = if more > 0 {
        format!("; and {more} more")
    } else {
        String::new()
    };
    Err(format!(
        "the network does not match the file: {}{tail}",
        errors.join("; ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::MlpPolicyConfig;

    /// Weights with a NaN or an infinity do not load: a corrupt or diverged file is refused,
    /// naming the parameter.
    #[test]
    fn non_finite_weights_are_refused() {
        let dev = crate::default_device();
        let net = MlpPolicyConfig {
            obs_dim: 3,
            ..Default::default()
        }
        .init(&dev, 1)
        .unwrap();
        let good = named_params(&net);
        assert!(load_named_params(net.clone(), good.clone()).is_ok());
        for bad_value in [f32::NAN, f32::INFINITY] {
            let mut bad = good.clone();
            bad[1].values[0] = bad_value;
            let e = load_named_params(net.clone(), bad).unwrap_err();
            assert!(e.contains(&good[1].name) && e.contains("non-finite"), "{e}");
        }
    }
}
