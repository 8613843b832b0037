//! A tool over the one command tree: how its commands find their model and parameter
//! set, the defaults that differ from the commands' own, and what it knows of its model
//! that the model text does not say (names of modes). `eom` is [`Generic`]: any model
//! file, or a bundled kernel by name. `freightcar` (its own crate) is a preset of the
//! 13-DOF car with its bundled sets.

use crate::error::{Fail, Res};
use analysis::{Complex, Parametric, System};
use nalgebra::DVector;
use runtime::Runtime;
use runtime::params::{self, ParamFile};
use std::fmt::Debug;
use std::path::{Path, PathBuf};

/// Names a mode from its matrices and shape (e.g. the freight car's "lower sway"), or not.
pub type ModeNamer = fn(&System, &DVector<Complex<f64>>) -> Option<String>;

/// No mode names: the dominant coordinates say it.
pub fn no_names(_: &System, _: &DVector<Complex<f64>>) -> Option<String> {
    None
}

/// What a command needs of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// The model only (a parameter set if one is given): `check`, `export`.
    Model,
    /// The model and a complete parameter set.
    Analysis,
    /// A model and set to scan over speed (`stability`, `study`, `optimize`).
    Speed,
}

/// A model as a tool opened it: compiled from a file or a bundled kernel.
pub enum Loaded {
    /// A `.eom` file compiled at run time.
    File(Box<Runtime>),
    /// A generated kernel.
    Kernel(Box<dyn Parametric + Send>),
}

impl Debug for Loaded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if matches!(self, Loaded::File(_)) { "file" } else { "kernel" };
        f.debug_struct("Loaded").field("kind", &kind).field("model", &self.parametric().name()).finish()
    }
}

impl Loaded {
    /// The model as the analysis sees it.
    pub fn parametric(&self) -> &dyn Parametric {
        match self {
            Loaded::File(r) => r.as_ref(),
            Loaded::Kernel(k) => k.as_ref(),
        }
    }
}

/// What [`Preset::open`] found: the model, its parameter values (not yet validated: the
/// session validates once), and where they came from.
pub struct Opened {
    /// The model.
    pub model: Loaded,
    /// The parameter values; `None` only for [`Purpose::Model`] without a set.
    pub values: Option<Vec<f64>>,
    /// The set's name for titles (`[meta] name`, else where it came from).
    pub name: String,
    /// Where the set came from, for errors (`path`, `bundled loaded_100t.toml`).
    pub origin: String,
    /// Legal but worth a word (a negative stiffness), said on stderr.
    pub warnings: Vec<String>,
    /// A second model and its values that a track drives while `model` is scanned (the
    /// freight car under its creep model: an RMS constraint of `optimize` is on it).
    pub companion: Option<(Box<dyn Parametric + Send>, Vec<f64>)>,
    /// The set's amplitude-dependent parameters, but those a `--set` made constant.
    pub laws: Vec<analysis::amplitude::AmplitudeLaw>,
}

impl Debug for Opened {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Opened").field("model", &self.model).field("name", &self.name).field("origin", &self.origin).finish()
    }
}

/// A tool over the command tree.
pub trait Preset: 'static {
    /// The arguments that choose the model and its parameter set, on every command.
    type Set: clap::Args + Clone + Debug;
    /// The binary's name.
    const TOOL: &'static str;
    /// The first paragraph of `--help`.
    const ABOUT: &'static str;
    /// Where plots go when `--plot` is not given (`None`: nowhere).
    const PLOT_DIR: Option<&'static str> = None;
    /// Commands this tool does not offer: hidden from the help and refused.
    const WITHOUT: &'static [&'static str] = &[];
    /// Defaults that differ from the commands' own: (subcommand, argument, value).
    const DEFAULTS: &'static [(&'static str, &'static str, &'static str)] = &[];
    /// The model and its parameter values for a command.
    fn open(set: &Self::Set, purpose: Purpose) -> Res<Opened>;
    /// A name for a mode.
    fn mode_name() -> ModeNamer {
        no_names
    }
    /// Track charts by unit: (unit as written, file suffix, what is drawn); other units get
    /// a chart named by their dimension.
    fn track_charts() -> &'static [(&'static str, &'static str, &'static str)] {
        &[]
    }
}

/// The model and parameter arguments of `eom`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelSet {
    /// The model: a .eom file, or the name of a bundled model (freight_car_13dof, …).
    #[arg(value_name = "MODEL")]
    pub model: PathBuf,
    /// A TOML parameter set: every parameter of the model, optional [meta].
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Overrides one parameter, e.g. `--set k1=2e5` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
}

/// `eom`: any model file, or a bundled kernel by name.
#[derive(Debug)]
pub struct Generic;

impl Preset for Generic {
    type Set = ModelSet;
    const TOOL: &'static str = "eom";
    const ABOUT: &'static str = "Linear mechanical models written in the .eom language, analysed from the shell: matrices, modes, \
        frequency and time response, hunting stability, design studies and optimisation, and export to Rust, C and FMI.";

    fn open(set: &ModelSet, purpose: Purpose) -> Res<Opened> {
        let model = load_model(&set.model)?;
        // Read, not validated: the session validates the set once, with --set applied (a file
        // whose bad value a --set replaces is a valid set).
        let (file, origin) = match &set.params {
            Some(path) => {
                (Some(params::read_path(model.parametric(), path).map_err(tagged)?), with_overrides(&path.display().to_string(), &set.sets))
            }
            None => (None, "--set values".to_string()),
        };
        let shown = set.params.as_ref().map_or(origin.clone(), |p| p.display().to_string());
        let name = file.as_ref().map_or(shown.clone(), |f| if f.name.is_empty() { shown.clone() } else { f.name.clone() });
        let warnings = file.as_ref().map_or(Vec::new(), |f| f.warnings.clone());
        let laws = file.as_ref().map_or(Vec::new(), |f| laws_kept(model.parametric(), &f.laws, &set.sets));
        let values = values_with_overrides(model.parametric(), file.map(|f| f.values), &set.sets, purpose)?;
        Ok(Opened { model, values, name, origin, warnings, companion: None, laws })
    }
}

/// Where a set came from, with the `--set` overrides applied to it named: an invalid set's
/// message then says which values it was judged on.
pub fn with_overrides(origin: &str, sets: &[String]) -> String {
    if sets.is_empty() { origin.to_string() } else { format!("{origin} with --set {}", sets.join(", --set ")) }
}

/// `model`'s values with those `--set` overrides that name one of its parameters applied
/// (the others are another model's, e.g. the creep model's own).
pub fn overridden(model: &dyn Parametric, values: &[f64], sets: &[String]) -> Vec<f64> {
    let mut out = values.to_vec();
    for (k, v) in sets.iter().filter_map(|s| s.split_once('=')) {
        if let (Ok(i), Ok(x)) = (model.param(k.trim()), v.trim().parse::<f64>()) {
            out[i] = x;
        }
    }
    out
}

/// `laws` without those of the parameters `--set` gives a constant value.
pub fn laws_kept(
    model: &dyn Parametric,
    laws: &[analysis::amplitude::AmplitudeLaw],
    sets: &[String],
) -> Vec<analysis::amplitude::AmplitudeLaw> {
    let set_here = |law: &analysis::amplitude::AmplitudeLaw| {
        sets.iter().any(|s| s.split_once('=').is_some_and(|(k, _)| model.param(k.trim()).ok() == Some(law.param)))
    };
    laws.iter().filter(|l| !set_here(l)).cloned().collect()
}

/// A parameter-file error with its kind, as the tools print it: `path: … [unknown-key]`.
pub fn tagged(e: params::ParamFileError) -> Fail {
    Fail(format!("{e} [{}]", e.kind()))
}

/// A model file, or a bundled model by name (a bare name that is no file).
pub fn load_model(path: &Path) -> Res<Loaded> {
    let text = path.to_string_lossy();
    let bare = path.components().count() == 1 && path.extension().is_none();
    if bare && !path.exists() {
        return Ok(Loaded::Kernel(runtime::bundled::find(&text)?));
    }
    let rt = Runtime::load(path).map_err(|report| Fail(format!("the model does not compile:\n{}", report.render_plain())))?;
    if !rt.warnings().diagnostics.is_empty() {
        eprint!("{}", rt.warnings().render_plain());
    }
    Ok(Loaded::File(Box::new(rt)))
}

/// The file's values (or none) with `--set NAME=VALUE` applied; every parameter must have
/// a value unless only the model is needed.
pub fn values_with_overrides(model: &dyn Parametric, file: Option<Vec<f64>>, sets: &[String], purpose: Purpose) -> Res<Option<Vec<f64>>> {
    let names = model.param_names();
    if file.is_none() && sets.is_empty() && purpose == Purpose::Model {
        return Ok(None);
    }
    if file.is_none() && !names.is_empty() && names.len() != sets.len() && purpose != Purpose::Model {
        crate::fail!(
            "model `{}` has parameters ({}): give --params FILE (or every one with --set NAME=VALUE)",
            model.name(),
            names.join(", ")
        );
    }
    let mut values = file.unwrap_or_else(|| vec![f64::NAN; names.len()]);
    let given: Vec<&str> = sets.iter().map(|s| s.split_once('=').map_or(s.as_str(), |(k, _)| k).trim()).collect();
    analysis::distinct("--set", &given)?;
    for s in sets {
        let (k, v) = s.split_once('=').ok_or_else(|| Fail(format!("--set {s}: write NAME=VALUE")))?;
        let i = model.param(k.trim())?;
        values[i] = crate::args::finite(v.trim()).map_err(|e| Fail(format!("--set {s}: {e}")))?;
    }
    if let Some(n) = names.iter().zip(&values).find(|(_, v)| v.is_nan()).map(|(n, _)| n) {
        crate::fail!("parameter `{n}` has no value: give it with --set {n}=VALUE");
    }
    Ok(Some(values))
}

/// A parameter file of the user's own, or a bundled text, read for `model` (not
/// validated: the session validates once).
pub fn read_set(model: &dyn Parametric, path: Option<&Path>, bundled: (&str, &str)) -> Res<ParamFile> {
    match path {
        Some(p) => params::read_path(model, p).map_err(tagged),
        None => params::read(model, bundled.1, &format!("bundled {}", bundled.0)).map_err(tagged),
    }
}
