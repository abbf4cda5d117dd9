//! The checks every message's validation is made of: finiteness of floats, dimensions within
//! bounds, array lengths.

use crate::error::ValidationError;

/// Fails with [`ValidationError::NonFinite`] at the first NaN or infinity in `values`.
pub fn check_finite(field: &'static str, values: &[f32]) -> Result<(), ValidationError> {
    // Fast path: one pass with no branch per element; locate the culprit only on failure.
    if values.iter().fold(true, |ok, v| ok & v.is_finite()) {
        return Ok(());
    }
    match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(ValidationError::NonFinite {
            field,
            index,
            value,
        }),
        None => Ok(()),
    }
}

/// Fails with [`ValidationError::Dim`] unless `min <= value <= max`.
pub(crate) fn check_dim(
    field: &'static str,
    value: u32,
    min: u32,
    max: u32,
) -> Result<(), ValidationError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ValidationError::Dim {
            field,
            value,
            min,
            max,
        })
    }
}

/// Fails with [`ValidationError::Length`] unless `len == expected`.
pub(crate) fn check_len(field: &'static str, len: usize, expected: u64) -> Result<(), ValidationError> {
    let got = len as u64;
    if got == expected {
        Ok(())
    } else {
        Err(ValidationError::Length {
            field,
            got,
            expected,
        })
    }
}
