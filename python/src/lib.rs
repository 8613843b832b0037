//! `eom._native`: the Python package's Rust core (PyO3). A model is a bundled generated
//! kernel or a `.eom` file compiled at run time (`cli::runtime::Runtime`), both seen
//! through `analysis::Parametric`, so every analysis is the one the `eom` and
//! `freightcar` tools run. Results cross as plain lists; `eom/__init__.py` turns them into
//! numpy arrays and typed records. Errors are `ValueError`s with the tools' messages.

use cli::commands::FrfResult;
use analysis::{AnalysisError, Generated, Parametric, bands, modes, parallel, stability};
use kernels::generated as g;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;

type Shared = Box<dyn Parametric + Send>;

/// A model: its names, and its analyses at parameter values (a list of NP floats in the
/// order of `param_names`).
#[pyclass(module = "eom._native", frozen)]
struct NativeModel {
    inner: Shared,
    coords: Vec<(String, String)>,
    inputs: Vec<String>,
    outputs: Vec<(String, String)>,
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn analysis(e: AnalysisError) -> PyErr {
    value_error(e)
}

/// The bundled kernels by name.
const BUNDLED: [&str; 6] =
    ["freight_car_13dof", "freight_car_13dof_creep", "rigid_truck_creep", "single_truck_lateral", "two_mass_chain", "wheelset_creep"];

fn bundled(name: &str) -> Option<Shared> {
    Some(match name {
        "freight_car_13dof" => Box::new(Generated::<g::freight_car_13dof::Kernel>::new()),
        "freight_car_13dof_creep" => Box::new(Generated::<g::freight_car_13dof_creep::Kernel>::new()),
        "rigid_truck_creep" => Box::new(Generated::<g::rigid_truck_creep::Kernel>::new()),
        "single_truck_lateral" => Box::new(Generated::<g::single_truck_lateral::Kernel>::new()),
        "two_mass_chain" => Box::new(Generated::<g::two_mass_chain::Kernel>::new()),
        "wheelset_creep" => Box::new(Generated::<g::wheelset_creep::Kernel>::new()),
        _ => return None,
    })
}

impl NativeModel {
    fn new(inner: Shared) -> PyResult<NativeModel> {
        // Names and units of coordinates, inputs and outputs from one assembly at NaN
        // parameters (the structure does not depend on the values).
        let nan = vec![f64::NAN; inner.param_names().len()];
        let sys = inner.assemble_unchecked(&nan);
        let outs = inner.outputs_unchecked(&nan);
        let coords = sys.coords.iter().cloned().zip(sys.coord_units.iter().cloned()).collect();
        let outputs = outs.names.iter().cloned().zip(outs.units.iter().cloned()).collect();
        Ok(NativeModel { inner, coords, inputs: sys.inputs.clone(), outputs })
    }

    /// The values, checked by the model's own `validate`.
    fn checked<'v>(&self, values: &'v [f64]) -> PyResult<&'v [f64]> {
        self.inner.validate(values).map_err(value_error)?;
        Ok(values)
    }

    fn speed_family(&self, values: &[f64], speed: &str) -> PyResult<stability::SpeedFamily<'_>> {
        stability::SpeedFamily::new(self.inner.as_ref(), values.to_vec(), speed).map_err(analysis)
    }

    fn coord_indices(&self, names: &[String]) -> PyResult<Vec<usize>> {
        names
            .iter()
            .map(|n| self.coords.iter().position(|(c, _)| c == n).ok_or_else(|| PyKeyError::new_err(format!("no coordinate `{n}`"))))
            .collect()
    }
}

/// A damped mode: (Re λ, Im λ, frequency Hz, damped frequency Hz, damping ratio, label).
type ModeRow = (f64, f64, f64, f64, f64, String);

/// One crossing of the imaginary axis, as a Python dict-ready tuple.
type CrossingRow = (f64, String, String, f64, f64, f64, f64, String);

fn crossing(c: &bands::Crossing) -> CrossingRow {
    (
        c.speed,
        format!("{:?}", c.direction).to_lowercase(),
        format!("{:?}", c.kind).to_lowercase(),
        c.eigenvalue.re,
        c.eigenvalue.im,
        c.frequency_hz,
        c.body_share,
        c.label.describe(),
    )
}

/// A band: (from, to or None, class, its onset mode's frequency in Hz).
type BandRow = (f64, Option<f64>, String, f64);

fn band_rows(map: &bands::StabilityMap, v_min: f64) -> Vec<BandRow> {
    map.bands.iter().map(|b| (b.from(v_min), b.to(), b.class.name().to_string(), b.mode.frequency_hz)).collect()
}

#[pymethods]
impl NativeModel {
    /// Compiles a `.eom` file at run time (a located error report on failure).
    #[staticmethod]
    fn load(path: &str) -> PyResult<NativeModel> {
        let rt = cli::runtime::Runtime::load(std::path::Path::new(path)).map_err(|r| value_error(r.render_plain()))?;
        NativeModel::new(Box::new(rt))
    }

    /// Compiles model text (`file_name` names it in error reports).
    #[staticmethod]
    fn from_text(file_name: &str, text: &str) -> PyResult<NativeModel> {
        let c = model_spec::compile(file_name, text).map_err(|r| value_error(r.render_plain()))?;
        NativeModel::new(Box::new(cli::runtime::Runtime::from_compiled(c)))
    }

    /// A bundled generated kernel by name.
    #[staticmethod]
    fn bundled(name: &str) -> PyResult<NativeModel> {
        let inner = bundled(name)
            .ok_or_else(|| PyKeyError::new_err(format!("no bundled model `{name}`; the bundled ones are {}", BUNDLED.join(", "))))?;
        NativeModel::new(inner)
    }

    /// The names of the bundled models.
    #[staticmethod]
    fn bundled_names() -> Vec<&'static str> {
        BUNDLED.to_vec()
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    #[getter]
    fn param_names(&self) -> Vec<String> {
        self.inner.param_names().to_vec()
    }

    #[getter]
    fn param_units(&self) -> Vec<String> {
        self.inner.param_units().to_vec()
    }

    #[getter]
    fn coords(&self) -> Vec<(String, String)> {
        self.coords.clone()
    }

    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }

    #[getter]
    fn outputs(&self) -> Vec<(String, String)> {
        self.outputs.clone()
    }

    /// Parameter values from TOML text (every parameter, named; `[meta]` allowed), in
    /// `param_names` order. `origin` names the source in messages.
    fn values_from_toml(&self, text: &str, origin: &str) -> PyResult<Vec<f64>> {
        let f = cli::paramfile::parse(self.inner.as_ref(), text, origin).map_err(value_error)?;
        Ok(f.values)
    }

    /// Parameter values layered on a base set of another model (the creep car's own
    /// parameters over the car's): the shared ones from `base_text`, the rest from `text`.
    fn values_from_toml_layered(
        &self,
        base: &NativeModel,
        base_text: &str,
        base_origin: &str,
        text: &str,
        origin: &str,
    ) -> PyResult<Vec<f64>> {
        let f = cli::paramfile::parse_layered((base.inner.as_ref(), (base_text, base_origin)), self.inner.as_ref(), (text, origin))
            .map_err(value_error)?;
        Ok(f.values)
    }

    /// `None` for a valid parameter set, else the reason.
    fn validate(&self, values: Vec<f64>) -> Option<String> {
        self.inner.validate(&values).err()
    }

    /// (M, C, K, B0, B1) row-major after validation.
    #[allow(clippy::type_complexity)]
    fn matrices(&self, values: Vec<f64>) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)> {
        let sys = self.inner.system(self.checked(&values)?).map_err(analysis)?;
        let rows =
            |m: &nalgebra::DMatrix<f64>| -> Vec<f64> { (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect() };
        Ok((rows(&sys.m), rows(&sys.c), rows(&sys.k), rows(&sys.b0), rows(&sys.b1)))
    }

    /// Damped modes: (Re λ, Im λ, frequency Hz, damped frequency Hz, damping ratio, label).
    fn modes(&self, values: Vec<f64>) -> PyResult<Vec<ModeRow>> {
        let sys = self.inner.system(self.checked(&values)?).map_err(analysis)?;
        let m = modes::damped(&sys).map_err(analysis)?;
        Ok(m.iter()
            .map(|d| (d.eigenvalue.re, d.eigenvalue.im, d.frequency_hz, d.damped_frequency_hz, d.damping_ratio, d.label.describe()))
            .collect())
    }

    /// H(jω) for every (row, input) pair at each frequency: rows are coordinates or
    /// outputs. Returns (pairs (row, input, unit), [[(re, im) per frequency] per pair]).
    #[allow(clippy::type_complexity)]
    fn frf(
        &self,
        values: Vec<f64>,
        inputs: Vec<String>,
        rows: Vec<String>,
        freqs: Vec<f64>,
    ) -> PyResult<(Vec<(String, String, String)>, Vec<Vec<(f64, f64)>>)> {
        let values = self.checked(&values)?;
        let sys = self.inner.system(values).map_err(analysis)?;
        let outs = self.inner.outputs_unchecked(values);
        let r = FrfResult::compute_with(&sys, &outs, &inputs, &rows, freqs).map_err(analysis)?;
        Ok((r.pairs, r.h.iter().map(|h| h.iter().map(|z| (z.re, z.im)).collect()).collect()))
    }

    /// The unstable bands over a speed range: (bands, crossings, speeds, growth).
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    #[pyo3(signature = (values, speed, v_min, v_max, step, tol, body))]
    fn stability(
        &self,
        values: Vec<f64>,
        speed: &str,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
        body: Vec<String>,
    ) -> PyResult<(Vec<BandRow>, Vec<CrossingRow>, Vec<f64>, Vec<f64>)> {
        let fam = self.speed_family(self.checked(&values)?, speed)?;
        let body = self.coord_indices(&body)?;
        let map = bands::scan(&fam, bands::ScanSpec { v_min, v_max, step, tol }, &body, |_| {}).map_err(analysis)?;
        Ok((band_rows(&map, v_min), map.crossings.iter().map(crossing).collect(), map.speeds.clone(), map.growth.clone()))
    }

    /// The bands of many parameter sets (in parallel on all cores): per set, (its bands,
    /// None) or (None, the reason it failed).
    #[allow(clippy::type_complexity)]
    fn study(
        &self,
        sets: Vec<Vec<f64>>,
        speed: &str,
        v_min: f64,
        v_max: f64,
        body: Vec<String>,
    ) -> PyResult<Vec<(Option<Vec<BandRow>>, Option<String>)>> {
        let body = self.coord_indices(&body)?;
        let fams: Vec<Result<stability::SpeedFamily<'_>, String>> = sets
            .iter()
            .map(|v| {
                self.inner
                    .validate(v)
                    .and_then(|()| stability::SpeedFamily::new(self.inner.as_ref(), v.clone(), speed).map_err(|e| e.to_string()))
            })
            .collect();
        let ok: Vec<stability::SpeedFamily<'_>> = fams.iter().filter_map(|f| f.as_ref().ok().cloned()).collect();
        let mut results = stability::study(&ok, v_min, v_max, &body, |_| {}).into_iter();
        Ok(fams
            .into_iter()
            .map(|f| match f {
                Ok(_) => match results.next() {
                    Some(Ok(map)) => Ok(band_rows(&map, v_min)),
                    Some(Err(e)) => Err(e.to_string()),
                    None => Err("the study lost a result".into()),
                },
                Err(e) => Err(e),
            })
            .map(split)
            .collect())
    }

    /// The least damping ratio of the damped modes of each parameter set (rigid-body
    /// roots left out), in parallel on all cores: a Monte Carlo's per-set quantity. NaN
    /// never leaves: an invalid set gives its reason instead.
    fn least_damping(&self, sets: Vec<Vec<f64>>) -> Vec<(Option<f64>, Option<String>)> {
        parallel::map(
            &sets,
            |v| {
                self.inner.validate(v)?;
                let sys = self.inner.system(v).map_err(|e| e.to_string())?;
                let m = modes::damped(&sys).map_err(|e| e.to_string())?;
                m.iter()
                    .filter(|d| d.label.name != "rigid body")
                    .map(|d| d.damping_ratio)
                    .fold(None, |acc: Option<f64>, z| Some(acc.map_or(z, |a| a.min(z))))
                    .ok_or_else(|| "no mode that moves".to_string())
            },
            |_| {},
        )
        .into_iter()
        .map(|r| split(r.unwrap_or_else(|| Err("a worker did not finish".into()))))
        .collect()
    }
}

/// A per-set result as Python reads it: (value, None) or (None, reason).
fn split<T>(r: Result<T, String>) -> (Option<T>, Option<String>) {
    match r {
        Ok(v) => (Some(v), None),
        Err(e) => (None, Some(e)),
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeModel>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
