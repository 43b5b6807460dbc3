//! Reading a loss tensor's value on the host, shared by the loop, its tasks and gradient clipping.

use burn::prelude::*;

use crate::{Error, Result};

/// The value of a one-element tensor.
pub fn scalar(t: &Tensor<1>) -> Result<f64> {
    t.clone()
        .try_into_scalar::<f32>()
        .map(f64::from)
        .map_err(|e| Error::invalid(format!("cannot read a loss value: {e:?}")))
}
