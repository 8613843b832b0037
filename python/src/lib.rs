//! `eom._native`: the Python package's Rust core (PyO3). [`model`] holds the model and its
//! analyses, [`records`] what crosses back (named records and enumerations, which
//! `eom/__init__.py` reads by attribute), [`arrays`] the numpy buffers and errors. Errors
//! are `ValueError`s (`KeyError` for an unknown name) with the tools' messages.

mod arrays;
mod model;
mod records;

use pyo3::prelude::*;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::NativeModel>()?;
    m.add_class::<records::Direction>()?;
    m.add_class::<records::RootKind>()?;
    m.add_class::<records::BandClass>()?;
    m.add_class::<records::CycleKind>()?;
    m.add_class::<records::Bound>()?;
    m.add_class::<records::ConstraintState>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The most a model or parameter file may hold (the Python side reads no further).
    m.add("MAX_SOURCE_BYTES", model_spec::MAX_SOURCE_BYTES)?;
    let d = analysis::scan::ScanSpec::DEFAULT;
    m.add("SCAN_DEFAULTS", records::ScanDefaults { v_min: d.v_min, v_max: d.v_max, step: d.step, tol: d.tol })?;
    Ok(())
}
