//! A safetensors weight file read with name, shape and dtype checks, shared by the checkpoint
//! loaders (CLIP text tower, diffusers UNet), so that a wrong or truncated file names the file and
//! the tensor at fault instead of giving silently wrong numbers.

use std::path::{Path, PathBuf};

use burn::prelude::*;
use burn::tensor::{bf16, f16};
use safetensors::{Dtype, SafeTensors};

use crate::{Error, Result};

/// The raw bytes of a safetensors file (parsed by [`SafetensorsBytes::parse`], which borrows
/// them).
pub(crate) struct SafetensorsBytes {
    path: PathBuf,
    bytes: Vec<u8>,
}

impl SafetensorsBytes {
    pub(crate) fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(Error::io(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            bytes,
        })
    }

    pub(crate) fn parse(&self) -> Result<SafetensorsFile<'_>> {
        let tensors = SafeTensors::deserialize(&self.bytes)
            .map_err(|e| Error::bad_file(&self.path, format!("not a safetensors file: {e}")))?;
        Ok(SafetensorsFile {
            path: &self.path,
            tensors,
        })
    }
}

/// Parsed tensors of one file; reads convert F32, F16 and BF16 to f32.
pub(crate) struct SafetensorsFile<'a> {
    path: &'a Path,
    tensors: SafeTensors<'a>,
}

impl SafetensorsFile<'_> {
    pub(crate) fn contains(&self, name: &str) -> bool {
        self.tensors.tensor(name).is_ok()
    }

    /// The names of all tensors in the file.
    pub(crate) fn names(&self) -> Vec<&str> {
        self.tensors.names()
    }

    /// A problem of this file as a whole.
    pub(crate) fn error(&self, problem: String) -> Error {
        Error::bad_file(self.path, problem)
    }

    /// The tensor `name`, which must have exactly `shape` (the checkpoint's layout).
    pub(crate) fn tensor<const D: usize>(
        &self,
        name: &str,
        shape: [usize; D],
        device: &Device,
    ) -> Result<Tensor<D>> {
        let view = self
            .tensors
            .tensor(name)
            .map_err(|_| Error::MissingTensor {
                path: self.path.to_path_buf(),
                tensors: vec![name.to_string()],
                context: format!("the model expects shape {shape:?}"),
            })?;
        if view.shape() != shape {
            return Err(Error::WeightShapeMismatch {
                path: self.path.to_path_buf(),
                tensor: name.to_string(),
                expected: shape.to_vec(),
                actual: view.shape().to_vec(),
                others: 0,
            });
        }
        let bytes = view.data();
        let values: Vec<f32> = match view.dtype() {
            Dtype::F32 => bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            Dtype::F16 => bytes
                .chunks_exact(2)
                .map(|b| f16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect(),
            Dtype::BF16 => bytes
                .chunks_exact(2)
                .map(|b| bf16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect(),
            other => {
                return Err(self.error(format!(
                    "tensor `{name}` has dtype {other:?}; only F32, F16 and BF16 are supported"
                )))
            }
        };
        Ok(Tensor::from_data(TensorData::new(values, shape), device))
    }
}
