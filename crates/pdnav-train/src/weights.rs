//! Module weights as safetensors files, with errors that say what does not fit.

use std::path::Path;

use burn::module::Module;
use burn::store::{ModuleSnapshot, SafetensorsStore};

use crate::{Error, Result};

/// Writes the weights of `module` to `path` (through a temporary file and a rename).
pub fn save_weights<M: Module>(module: &M, path: &Path) -> Result<()> {
    let mut store = SafetensorsStore::from_bytes(None);
    module
        .save_into(&mut store)
        .map_err(|e| Error::checkpoint(path, format!("cannot serialise the weights: {e}")))?;
    let bytes = store
        .get_bytes()
        .map_err(|e| Error::checkpoint(path, format!("cannot serialise the weights: {e}")))?;
    Ok(pdnav_core::io::atomic::write_file(path, &bytes)?)
}

/// Loads `path` into `module` (built from the checkpoint's configuration). Missing tensors,
/// shape mismatches and tensors the module does not have are all errors: the file belongs to
/// another model.
pub fn load_weights<M: Module>(mut module: M, path: &Path) -> Result<M> {
    if !path.is_file() {
        return Err(Error::checkpoint(path, "weights file not found"));
    }
    let mut store = SafetensorsStore::from_file(path).allow_partial(true);
    let result = module
        .load_from(&mut store)
        .map_err(|e| Error::checkpoint(path, format!("not a readable safetensors file: {e}")))?;
    if !result.errors.is_empty() {
        return Err(Error::checkpoint(
            path,
            format!(
                "{} tensors do not fit the model (first: {:?})",
                result.errors.len(),
                result.errors[0]
            ),
        ));
    }
    if !result.missing.is_empty() || !result.unused.is_empty() {
        return Err(Error::checkpoint(
            path,
            format!(
                "the file is of another model: {} of its parameters are missing (first {:?}), \
                 {} tensors are not the model's (first {:?})",
                result.missing.len(),
                result.missing.first().map(|m| &m.0),
                result.unused.len(),
                result.unused.first()
            ),
        ));
    }
    Ok(module)
}
