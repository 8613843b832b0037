//! Models as a tool meets them at run time, each seen by the analysis as a
//! [`analysis::Parametric`] model:
//!
//! - [`Runtime`]: a `.eom` file compiled when the tool runs (the generator's own front
//!   end), evaluated from its exact matrices and checked by the generated kernel's rules
//!   message for message — no Rust toolchain needed;
//! - [`bundled`]: the kernels generated into `kernels::generated`, by name;
//! - [`params`]: parameter sets as TOML files, with named errors, validated once.

pub mod bundled;
pub mod laws;
mod model;
pub mod params;

pub use model::Runtime;

/// The dimension of a unit as a model or kernel writes it (`m/s`, `N*m/rad`): units are
/// compared as dimensions, never as spellings.
pub fn dim(unit: &str) -> Option<model_spec::Dim> {
    model_spec::unit_dim(unit).ok()
}

/// A speed: m/s.
pub const SPEED: model_spec::Dim = model_spec::Dim::new(0, 1, -1);

/// The speed parameter of a scan: the one named (it must exist), or the model's only
/// parameter whose unit is a speed (compared as a dimension: `m/s` and `m*s^-1` alike).
pub fn speed_param(model: &dyn analysis::Parametric, given: Option<&str>) -> Result<String, String> {
    if let Some(name) = given {
        let i = model.param(name).map_err(|e| e.to_string())?;
        let unit = &model.param_units()[i];
        // The scan, its plots and its mph columns read the speed as m/s.
        if dim(unit) != Some(SPEED) {
            return Err(format!(
                "--speed-param {name}: `{name}` is in {}, not a speed in m/s; the scan reads the speed as m/s: name a parameter in m/s",
                if unit.is_empty() { "no unit" } else { unit.as_str() }
            ));
        }
        return Ok(name.to_string());
    }
    let speeds: Vec<&String> =
        model.param_names().iter().zip(model.param_units()).filter(|(_, u)| dim(u) == Some(SPEED)).map(|(n, _)| n).collect();
    match speeds.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(format!("model `{}` has no parameter in m/s to scan as the speed: name it with --speed-param PARAM", model.name())),
        many => Err(format!(
            "model `{}` has several parameters in m/s ({}): name the speed with --speed-param PARAM",
            model.name(),
            many.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
        )),
    }
}
