//! numpy conversion helpers.

use numpy::{Element, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A contiguous 1-d array as a slice.
pub fn slice<'a, T: Element>(a: &'a PyReadonlyArray1<'_, T>, what: &str) -> PyResult<&'a [T]> {
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{what}: expected a contiguous 1-d array")))
}

/// A contiguous 2-d array as (rows, cols, row-major slice).
pub fn matrix<'a, T: Element>(
    a: &'a PyReadonlyArray2<'_, T>,
    what: &str,
) -> PyResult<(usize, usize, &'a [T])> {
    let shape = a.shape();
    let s = a
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{what}: expected a C-contiguous 2-d array")))?;
    Ok((shape[0], shape[1], s))
}
