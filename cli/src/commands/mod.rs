//! The commands, one per file: each has its clap `Args` and a `run(&Session, &Args)` that
//! computes a result type implementing [`Render`] — its typed JSON (a
//! `#[derive(Serialize)]` view), its tables for text and CSV, and its plots. Nothing here
//! formats a number or prints; [`crate::render`] renders and [`crate::app`] writes.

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

use crate::args::ScanArgs;
use crate::error::Res;
use crate::preset::ModeNamer;
use crate::session::Session;
use analysis::modes::ModeLabel;
use analysis::stability::SpeedFamily;
use analysis::{Complex, Parametric, System};
use nalgebra::DVector;
use std::path::{Path, PathBuf};

pub use crate::render::Render;

/// A mode's description: the tool's name for it, else the analysis's ("rigid body"), then
/// the dominant coordinates.
pub(crate) fn describe(sys: &System, label: &ModeLabel, shape: &DVector<Complex<f64>>, namer: ModeNamer) -> String {
    let name = if label.name.is_empty() { namer(sys, shape).unwrap_or_default() } else { label.name.clone() };
    ModeLabel { name, dominant: label.dominant.clone() }.describe()
}

/// `PREFIX` with `-suffix` appended to the file name (`plots/stability-locus`).
pub fn suffixed(prefix: &Path, suffix: &str) -> PathBuf {
    let name = prefix.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    prefix.with_file_name(format!("{name}-{suffix}"))
}

/// A units map of a view's own field names.
pub(crate) fn units<const N: usize>(pairs: [(&'static str, &'static str); N]) -> std::collections::BTreeMap<&'static str, &'static str> {
    pairs.into_iter().collect()
}

/// Indices of named coordinates.
/// Indices of the coordinates `names` of the option `what` (each named once).
pub(crate) fn coord_indices(sys: &System, what: &str, names: &[String]) -> Res<Vec<usize>> {
    let names: Vec<&str> = names.iter().map(|n| n.trim()).collect();
    analysis::distinct(what, &names)?;
    Ok(names.iter().map(|n| sys.coord(n)).collect::<Result<_, _>>()?)
}

/// The speed parameter: the one named, or the model's only parameter in m/s
/// ([`runtime::speed_param`]).
pub(crate) fn speed_param(model: &dyn Parametric, given: Option<&str>) -> Res<String> {
    runtime::speed_param(model, given).map_err(crate::error::Fail)
}

/// The session's set as a speed family, and the indices of the body coordinates.
pub(crate) fn speed_family<'m>(s: &Session<'m>, scan: &ScanArgs) -> Res<(SpeedFamily<'m>, Vec<usize>)> {
    let speed = speed_param(s.model(), scan.speed.as_deref())?;
    let family = SpeedFamily::of(s.set.clone(), &speed)?;
    analysis::amplitude::refuse_law_on_speed(&s.laws, family.speed_index(), &speed)?;
    let body = coord_indices(&s.set.system(), "--body", &scan.body)?;
    Ok((family, body))
}

/// Refuses a parameter of `option` that enters none of the matrices: a linear speed scan
/// cannot see it (a friction magnitude acts only in the analyses that treat friction).
pub(crate) fn entering_matrices(model: &dyn Parametric, option: &str, names: &[&str]) -> Res<()> {
    let sensitive = model.sensitive_params();
    for name in names {
        let i = model.param(name)?;
        if !sensitive.contains(&i) {
            crate::fail!(
                "{option} {name}: `{name}` enters none of the model's matrices, so the linear scan cannot see it (a friction magnitude acts only in frf --amplitude, time, track, speed-sweep and stability --amplitude)"
            );
        }
    }
    Ok(())
}
