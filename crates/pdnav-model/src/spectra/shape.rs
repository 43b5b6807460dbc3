//! Shape checks that turn a wrong tensor shape into an [`Error::ShapeMismatch`] naming the tensor,
//! instead of a panic deep inside burn.

use crate::{Error, Result};

/// Checks `dims` against `expected`, where `None` accepts any size (the batch, typically).
pub(crate) fn check<const D: usize>(
    tensor: &str,
    dims: [usize; D],
    expected: [Option<usize>; D],
) -> Result<()> {
    let fits = dims
        .iter()
        .zip(expected.iter())
        .all(|(d, e)| e.is_none_or(|e| e == *d));
    if fits {
        return Ok(());
    }
    let want: Vec<String> = expected
        .iter()
        .map(|e| e.map_or_else(|| "_".to_string(), |e| e.to_string()))
        .collect();
    Err(Error::ShapeMismatch {
        tensor: tensor.to_string(),
        expected: format!("({})", want.join(", ")),
        actual: dims.to_vec(),
    })
}

/// Checks that `tensor` has the shape of `other`, the tensor it is compared with element by
/// element.
pub(crate) fn check_same<const D: usize>(
    tensor: &str,
    dims: [usize; D],
    other: &str,
    other_dims: [usize; D],
) -> Result<()> {
    if dims == other_dims {
        Ok(())
    } else {
        Err(Error::ShapeMismatch {
            tensor: tensor.to_string(),
            expected: format!("{other_dims:?} (that of the {other})"),
            actual: dims.to_vec(),
        })
    }
}
