//! numpy conversion helpers: any array-like in, plain vectors out. Wrong shapes and dtypes
//! are `ModelError`s naming the argument; ranges are the core's to check.

use crate::errors::error_of_class;
use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;

fn model_error(msg: String) -> PyErr {
    error_of_class("ModelError", msg)
}

/// [`int_ids`] for a call's argument (a belief, a state list): errors are
/// `InvalidArgumentError`s rather than model errors.
pub fn arg_ids(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<i64>> {
    int_ids(obj, what).map_err(|e| {
        Python::attach(|py| error_of_class("InvalidArgumentError", e.value(py).to_string()))
    })
}

/// A state id argument below `n` (`InvalidArgumentError` otherwise, naming `context`).
pub fn state_arg(obj: &Bound<'_, PyAny>, n: usize, context: &str) -> PyResult<u32> {
    let q = natural(obj, &format!("{context}: state"))?;
    if q >= n as u64 {
        return Err(error_of_class(
            "InvalidArgumentError",
            format!("{context}: state {q} does not exist (the game has {n} states)"),
        ));
    }
    Ok(q as u32)
}

/// `numpy.asarray(obj)` with its dtype kind and shape.
fn as_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, String, Vec<usize>)> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    Ok((arr, kind, shape))
}

fn describe(arr: &Bound<'_, PyAny>, shape: &[usize]) -> String {
    let dtype = arr
        .getattr("dtype")
        .and_then(|d| d.str().map(|s| s.to_string()))
        .unwrap_or_else(|_| "?".into());
    format!("{dtype} of shape {shape:?}")
}

/// Integer ids (a 1-d integer array-like; empty is fine) as `i64`, out-of-range values kept
/// for the core to report. Values above `i64::MAX` are refused here.
pub fn int_ids(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<i64>> {
    let (arr, kind, shape) = as_array(obj)?;
    let size: usize = shape.iter().product();
    if size == 0 && shape.len() <= 1 {
        return Ok(Vec::new());
    }
    if shape.len() != 1 || !(kind == "i" || kind == "u") {
        return Err(model_error(format!(
            "{what}: expected a 1-d array of integer ids, got {}",
            describe(&arr, &shape)
        )));
    }
    if kind == "u" {
        let max: u64 = arr.call_method0("max")?.extract()?;
        if max > i64::MAX as u64 {
            return Err(model_error(format!("{what}: id {max} is too large")));
        }
    }
    let a = arr.call_method1("astype", ("int64",))?;
    let a: PyReadonlyArray1<'_, i64> = a.extract()?;
    Ok(a.as_array().to_vec())
}

/// A 1-d numpy integer array's values as `T` when every one fits, converted in one pass
/// (a plain copy when the dtype is `T`'s); `None` for anything else (another kind or shape,
/// a value out of range), for the caller's general path ([`int_ids`]) and its errors.
pub fn narrow<T>(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<T>>>
where
    T: numpy::Element + Copy + TryFrom<u64> + TryFrom<i64>,
{
    let Ok(arr) = obj.cast::<numpy::PyUntypedArray>() else {
        return Ok(None);
    };
    if arr.ndim() != 1 {
        return Ok(None);
    }
    if arr.len() == 0 {
        return Ok(Some(Vec::new()));
    }
    macro_rules! try_dtype {
        ($($t:ty),*) => {$(
            if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, $t>>() {
                let v = a.as_array();
                let mut out = Vec::with_capacity(v.len());
                for &x in v.iter() {
                    match narrow_one::<$t, T>(x) {
                        Some(y) => out.push(y),
                        None => return Ok(None),
                    }
                }
                return Ok(Some(out));
            }
        )*};
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, T>>() {
        return Ok(Some(a.as_array().to_vec()));
    }
    try_dtype!(u8, u16, u32, u64, i8, i16, i32, i64);
    Ok(None)
}

/// One value of an integer dtype as `T`, if it fits.
#[inline]
fn narrow_one<S, T>(x: S) -> Option<T>
where
    S: TryInto<i64> + TryInto<u64> + Copy,
    T: TryFrom<u64> + TryFrom<i64>,
{
    match TryInto::<u64>::try_into(x) {
        Ok(u) => T::try_from(u).ok(),
        Err(_) => TryInto::<i64>::try_into(x)
            .ok()
            .and_then(|i| T::try_from(i).ok()),
    }
}

/// Numbers (a 1-d real or integer array-like) as `f64`; NaN where none is given.
pub fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let (arr, kind, shape) = as_array(obj)?;
    let size: usize = shape.iter().product();
    if size == 0 && shape.len() <= 1 {
        return Ok(Vec::new());
    }
    if shape.len() != 1 || !(kind == "f" || kind == "i" || kind == "u") {
        return Err(model_error(format!(
            "{what}: expected a 1-d array of numbers, got {}",
            describe(&arr, &shape)
        )));
    }
    let a = arr.call_method1("astype", ("float64",))?;
    let a: PyReadonlyArray1<'_, f64> = a.extract()?;
    Ok(a.as_array().to_vec())
}

/// A 1-d bool array as flags, or None when `obj` is not a bool array.
pub fn bools(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<bool>>> {
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Ok(None);
    }
    let (arr, kind, shape) = as_array(obj)?;
    if kind != "b" {
        return Ok(None);
    }
    if shape.len() != 1 {
        return Err(model_error(format!(
            "expected a 1-d bool mask, got {}",
            describe(&arr, &shape)
        )));
    }
    let a: PyReadonlyArray1<'_, bool> = arr.extract()?;
    Ok(Some(a.as_array().to_vec()))
}

/// Action names (strings) or ids (integers).
pub fn names_or_ids(
    obj: &Bound<'_, PyAny>,
    what: &str,
) -> PyResult<std::result::Result<Vec<String>, Vec<i64>>> {
    let (arr, kind, shape) = as_array(obj)?;
    if matches!(kind.as_str(), "U" | "S" | "O") && shape.len() == 1 {
        let list = arr.call_method0("tolist")?;
        return match list.extract::<Vec<String>>() {
            Ok(v) => Ok(Ok(v)),
            Err(_) => Err(model_error(format!(
                "{what}: expected action names (strings) or action ids (integers)"
            ))),
        };
    }
    Ok(Err(int_ids(obj, what)?))
}

/// A 2-d bool table with `rows` rows, row-major, and its number of columns.
pub fn bool_table(obj: &Bound<'_, PyAny>, what: &str, rows: usize) -> PyResult<(Vec<bool>, usize)> {
    let (arr, kind, shape) = as_array(obj)?;
    if kind != "b" || shape.len() != 2 || shape[0] != rows {
        return Err(model_error(format!(
            "{what}: expected a bool table with {rows} rows, got {}",
            describe(&arr, &shape)
        )));
    }
    let flat = arr.call_method0("ravel")?;
    let a: PyReadonlyArray1<'_, bool> = flat.extract()?;
    let _ = a.len();
    Ok((a.as_array().to_vec(), shape[1]))
}

/// A non-negative integer argument (a count, a seed, a budget, an id) as `u64`: bools,
/// floats, negative and oversized values are `InvalidArgumentError`s naming the argument.
pub fn natural(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<u64> {
    let bad = |got: String| {
        error_of_class(
            "InvalidArgumentError",
            format!("{what}: expected a non-negative integer below 2**64, got {got}"),
        )
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad(obj.repr()?.to_string()));
    }
    let index = obj
        .call_method0("__index__")
        .map_err(|_| bad(obj.repr().map(|r| r.to_string()).unwrap_or_default()))?;
    let v: i128 = index.extract().map_err(|_| bad(index.to_string()))?;
    u64::try_from(v).map_err(|_| bad(v.to_string()))
}

/// [`natural`] that must also fit 32 bits (state ids, observations, sensor indices).
pub fn natural_u32(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<u32> {
    let v = natural(obj, what)?;
    u32::try_from(v).map_err(|_| {
        error_of_class(
            "InvalidArgumentError",
            format!("{what}: {v} is out of range (below 2**32 expected)"),
        )
    })
}
