//! numpy arrays made from Rust buffers (no Python object per element), and the errors
//! Python sees.

use analysis::{AnalysisError, System};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;

/// A `ValueError` with the tools' message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// An analysis error as Python sees it: `KeyError` for an unknown name, else `ValueError`.
pub fn analysis_error(e: AnalysisError) -> PyErr {
    match e {
        AnalysisError::UnknownName { .. } => PyKeyError::new_err(e.to_string()),
        e => value_error(e),
    }
}

/// A 1-D array.
pub type Arr1<'py> = Bound<'py, PyArray1<f64>>;
/// A 2-D array.
pub type Arr2<'py> = Bound<'py, PyArray2<f64>>;

/// A row-major nalgebra matrix as a numpy array.
pub fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Arr2<'py>> {
    let data: Vec<f64> = (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect();
    data.into_pyarray(py).reshape([m.nrows(), m.ncols()])
}

/// A row-major buffer as a numpy array of `shape` that owns it (no copy).
pub fn owned2<'py>(py: Python<'py>, buf: Vec<f64>, shape: [usize; 2]) -> PyResult<Arr2<'py>> {
    let a = numpy::ndarray::Array2::from_shape_vec(shape, buf).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// [`owned2`] in three dimensions.
pub fn owned3<'py>(py: Python<'py>, buf: Vec<f64>, shape: [usize; 3]) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let a = numpy::ndarray::Array3::from_shape_vec(shape, buf).map_err(value_error)?;
    Ok(a.into_pyarray(py))
}

/// Rows of equal length as a 2-D numpy array.
pub fn rows2<'py>(py: Python<'py>, rows: &[Vec<f64>], width: usize) -> PyResult<Arr2<'py>> {
    let data: Vec<f64> = rows.iter().flatten().copied().collect();
    data.into_pyarray(py).reshape([rows.len(), width])
}

/// M, C, K, B0, B1 of a system as a record of numpy arrays.
pub fn matrices(py: Python<'_>, s: &System) -> PyResult<crate::records::Matrices> {
    let on = |m: &nalgebra::DMatrix<f64>| -> PyResult<Py<PyAny>> { Ok(matrix(py, m)?.into_any().unbind()) };
    Ok(crate::records::Matrices { m: on(&s.m)?, c: on(&s.c)?, k: on(&s.k)?, b0: on(&s.b0)?, b1: on(&s.b1)? })
}
