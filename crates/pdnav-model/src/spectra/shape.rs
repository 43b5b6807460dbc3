//! Shape checks that turn a wrong tensor shape into a clear [`pdnav_core::Error`] instead of a panic deep
//! inside burn.

use pdnav_core::{Error, Result};

/// Checks `dims` against `expected`, where `None` accepts any size (the batch, typically).
pub(crate) fn check<const D: usize>(
    what: &str,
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
    Err(Error::invalid(format!(
        "{what}: expected shape ({}), got {dims:?}",
        want.join(", ")
    )))
}

/// Checks that two tensors that are compared element by element have the same shape.
pub(crate) fn check_same<const D: usize>(what: &str, a: [usize; D], b: [usize; D]) -> Result<()> {
    if a == b {
        Ok(())
    } else {
        Err(Error::invalid(format!(
            "{what}: shapes differ, {a:?} vs {b:?}"
        )))
    }
}
