//! Parameter identities by module path, so that optimiser state survives a checkpoint.
//!
//! burn's optimisers key their state by [`ParamId`], which safetensors does not store: a model
//! loaded from `model.safetensors` gets fresh ids and the saved AdamW moments would no longer find
//! their parameters. Saving [`param_ids`] next to the optimiser record and applying them with
//! [`restore_param_ids`] after loading reconnects the two.

use std::collections::{BTreeMap, BTreeSet};

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::prelude::*;

use crate::{Error, Result};

/// Every tensor parameter's id, keyed by its module path (`"unet.conv_in.weight"`; enum variants
/// and vector indices are path segments too, e.g. `"text.Embedded.transformer.layers.0..."`).
pub fn param_ids<M: Module>(model: &M) -> BTreeMap<String, u64> {
    let mut collector = IdCollector::default();
    model.visit(&mut collector);
    collector.ids
}

/// The model with each tensor parameter's id replaced by the one `ids` holds for its path.
/// Values and gradient settings are kept. Fails, naming the paths, if the model has a parameter
/// `ids` does not list or `ids` lists a path the model does not have.
pub fn restore_param_ids<M: Module>(model: M, ids: &BTreeMap<String, u64>) -> Result<M> {
    let mut mapper = IdRestorer {
        ids,
        path: Vec::new(),
        seen: BTreeSet::new(),
        missing: Vec::new(),
    };
    let model = model.map(&mut mapper);
    if !mapper.missing.is_empty() {
        return Err(Error::invalid_input(format!(
            "restoring parameter ids: no id saved for {}",
            mapper.missing.join(", ")
        )));
    }
    let unknown: Vec<&str> = ids
        .keys()
        .filter(|k| !mapper.seen.contains(k.as_str()))
        .map(String::as_str)
        .collect();
    if !unknown.is_empty() {
        return Err(Error::invalid_input(format!(
            "restoring parameter ids: the model has no parameter {}",
            unknown.join(", ")
        )));
    }
    Ok(model)
}

#[derive(Default)]
struct IdCollector {
    path: Vec<String>,
    ids: BTreeMap<String, u64>,
}

impl IdCollector {
    fn record(&mut self, id: ParamId) {
        self.ids.insert(self.path.join("."), id.val());
    }
}

impl ModuleVisitor for IdCollector {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.record(param.id);
    }

    fn visit_int<const D: usize>(&mut self, param: &Param<Tensor<D, Int>>) {
        self.record(param.id);
    }

    fn visit_bool<const D: usize>(&mut self, param: &Param<Tensor<D, Bool>>) {
        self.record(param.id);
    }
}

struct IdRestorer<'a> {
    ids: &'a BTreeMap<String, u64>,
    path: Vec<String>,
    seen: BTreeSet<&'a str>,
    missing: Vec<String>,
}

impl IdRestorer<'_> {
    fn restore<T: burn::module::ParameterValue>(&mut self, param: Param<T>) -> Param<T> {
        let path = self.path.join(".");
        match self.ids.get_key_value(&path) {
            Some((key, &id)) => {
                self.seen.insert(key.as_str());
                let (_, value, mapper) = param.consume();
                Param::from_mapped_value(ParamId::from(id), value, mapper)
            }
            None => {
                self.missing.push(path);
                param
            }
        }
    }
}

impl ModuleMapper for IdRestorer<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        self.restore(param)
    }

    fn map_int<const D: usize>(&mut self, param: Param<Tensor<D, Int>>) -> Param<Tensor<D, Int>> {
        self.restore(param)
    }

    fn map_bool<const D: usize>(
        &mut self,
        param: Param<Tensor<D, Bool>>,
    ) -> Param<Tensor<D, Bool>> {
        self.restore(param)
    }
}
