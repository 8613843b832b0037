//! The commands, one per file: each has its clap `Args` and a `run(&Session, &Args)` that
//! computes a result type implementing [`Render`] — its tables (text, CSV and JSON come
//! from them through [`crate::report`]) and its plots. Nothing here formats a number or
//! prints; [`crate::app`] renders and writes.

pub mod check;
pub mod export;
pub mod frf;
pub mod matrices;
pub mod modes;
pub mod optimize;
pub mod speed_sweep;
pub mod stability;
pub mod statics;
pub mod study;
pub mod time;
pub mod track;

use crate::preset::ModeNamer;
use crate::report::{Cell, Report, Table};
use analysis::modes::ModeLabel;
use analysis::{Complex, Parametric, System};
use nalgebra::DVector;
use std::path::{Path, PathBuf};

/// What a command computed, ready for every output format.
pub trait Render {
    /// The result as tables (every format is rendered from them).
    fn report(&self) -> Report;
    /// Writes the command's plots under `prefix` (each chart as PREFIX[-suffix].svg and
    /// .png); returns the pairs written. Most commands draw one chart; some none.
    fn plot(&self, _prefix: &Path) -> Result<Vec<[PathBuf; 2]>, String> {
        Ok(Vec::new())
    }
}

/// A mode's description: the tool's name for it, else the analysis's ("rigid body"), then
/// the dominant coordinates.
pub(crate) fn describe(sys: &System, label: &ModeLabel, shape: &DVector<Complex<f64>>, namer: ModeNamer) -> String {
    let name = if label.name.is_empty() { namer(sys, shape).unwrap_or_default() } else { label.name.clone() };
    ModeLabel { name, dominant: label.dominant.clone() }.describe()
}

/// The parameter values with their units.
pub fn params_table(model: &dyn Parametric, values: &[f64]) -> Table {
    let mut t = Table::new("params", &[("name", ""), ("value", ""), ("unit", "")]);
    for ((n, u), v) in model.param_names().iter().zip(model.param_units()).zip(values) {
        t.row(vec![n.as_str().into(), Cell::Num(*v), u.as_str().into()]);
    }
    t
}

/// `PREFIX` with `-suffix` appended to the file name (`plots/stability-locus`).
pub fn suffixed(prefix: &Path, suffix: &str) -> PathBuf {
    let name = prefix.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    prefix.with_file_name(format!("{name}-{suffix}"))
}

/// Indices of named coordinates.
pub(crate) fn coord_indices(sys: &System, names: &[String]) -> crate::error::Res<Vec<usize>> {
    Ok(names.iter().map(|n| sys.coord(n.trim())).collect::<Result<_, _>>()?)
}

/// The speed parameter: the one named, or the model's only parameter in m/s
/// ([`runtime::speed_param`]).
pub(crate) fn speed_param(model: &dyn Parametric, given: Option<&str>) -> crate::error::Res<String> {
    runtime::speed_param(model, given).map_err(crate::error::Fail)
}
