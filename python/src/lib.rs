//! `eom._native`: the Python package's Rust core (PyO3). A model is a bundled generated
//! kernel or a `.eom` file compiled at run time (`runtime::Runtime`), both seen through
//! `analysis::Parametric`, so every analysis is the one the `eom` and `freightcar` tools
//! run: each call validates its parameter set once (`analysis::ValidSet`) and computes on
//! it. Arrays cross as numpy arrays made from Rust buffers (no Python object per element);
//! records as tuples that `eom/__init__.py` turns into dataclasses. Errors are
//! `ValueError`s (`KeyError` for an unknown name) with the tools' messages.

use analysis::bands::{self, ScanSpec, StabilityMap};
use analysis::stability::SpeedFamily;
use analysis::time::{DippedJoint, Drive};
use analysis::track::{self, Output, TrackClass, TrackResponse, WheelSpec};
use analysis::{AnalysisError, Complex, Parametric, System, ValidSet, modes, parallel};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use runtime::Runtime;

/// A model: compiled from text (it can be exported), or a bundled kernel.
enum Inner {
    File(Box<Runtime>),
    Kernel(Box<dyn Parametric + Send>),
}

/// A model, its names, and its analyses at parameter values (an array of NP floats in the
/// order of `param_names`).
#[pyclass(module = "eom._native", frozen)]
struct NativeModel {
    inner: Inner,
    coords: Vec<(String, String)>,
    inputs: Vec<String>,
    outputs: Vec<(String, String)>,
}

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn analysis_error(e: AnalysisError) -> PyErr {
    match e {
        AnalysisError::UnknownName { .. } => PyKeyError::new_err(e.to_string()),
        e => value_error(e),
    }
}

type Arr1<'py> = Bound<'py, PyArray1<f64>>;
type Arr2<'py> = Bound<'py, PyArray2<f64>>;

/// A row-major nalgebra matrix as a numpy array.
fn array2<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Arr2<'py>> {
    let data: Vec<f64> = (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect();
    data.into_pyarray(py).reshape([m.nrows(), m.ncols()])
}

/// A row-major buffer as a numpy array of `shape` that owns it (no copy, no per-element objects).
fn owned_array<'py>(py: Python<'py>, buf: Vec<f64>, shape: [usize; 2]) -> PyResult<Arr2<'py>> {
    let a = numpy::ndarray::Array2::from_shape_vec(shape, buf).map_err(|e| value_error(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// [`owned_array`] in three dimensions.
fn owned_array3<'py>(py: Python<'py>, buf: Vec<f64>, shape: [usize; 3]) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let a = numpy::ndarray::Array3::from_shape_vec(shape, buf).map_err(|e| value_error(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// M, C, K, B0, B1 of many sets, stacked on a first axis.
type Stacked<'py> = (
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<f64>>,
    Bound<'py, PyArray3<f64>>,
);

/// Rows of equal length as a 2-D numpy array.
fn rows2<'py>(py: Python<'py>, rows: &[Vec<f64>], width: usize) -> PyResult<Arr2<'py>> {
    let data: Vec<f64> = rows.iter().flatten().copied().collect();
    data.into_pyarray(py).reshape([rows.len(), width])
}

/// A describing-function response: H (rows × frequencies), and per element and frequency
/// slipping (1/0), Δ's amplitude, the force's amplitude.
type DescribingOut<'py> = (Bound<'py, PyArray2<Complex<f64>>>, Arr2<'py>, Arr2<'py>, Arr2<'py>);

/// M, C, K, B0, B1 as numpy arrays.
type MatricesOut<'py> = (Arr2<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>);

fn matrices_out<'py>(py: Python<'py>, s: &System) -> PyResult<MatricesOut<'py>> {
    Ok((array2(py, &s.m)?, array2(py, &s.c)?, array2(py, &s.k)?, array2(py, &s.b0)?, array2(py, &s.b1)?))
}

/// A damped mode: (Re λ, Im λ, frequency Hz, damped frequency Hz, damping ratio, label).
type ModeRow = (f64, f64, f64, f64, f64, String);

/// One crossing of the imaginary axis: (speed, direction, kind, Re λ, Im λ, f Hz, body share, label).
type CrossingRow = (f64, String, String, f64, f64, f64, f64, String);

/// A band: (from, to or None, class, its onset mode's frequency in Hz).
type BandRow = (f64, Option<f64>, String, f64);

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

fn band_rows(map: &StabilityMap, v_min: f64) -> Vec<BandRow> {
    map.bands.iter().map(|b| (b.from(v_min), b.to(), b.class.name().to_string(), b.mode.frequency_hz)).collect()
}

/// A per-set result as Python reads it: (value, None) or (None, reason).
fn split<T>(r: Result<T, String>) -> (Option<T>, Option<String>) {
    match r {
        Ok(v) => (Some(v), None),
        Err(e) => (None, Some(e)),
    }
}

fn wheel_specs(wheels: &str) -> PyResult<Vec<WheelSpec>> {
    wheels.split(',').map(|w| WheelSpec::parse(w.trim())).collect::<Result<_, _>>().map_err(value_error)
}

impl NativeModel {
    fn new(inner: Inner) -> NativeModel {
        let m = match &inner {
            Inner::File(r) => r.as_ref() as &dyn Parametric,
            Inner::Kernel(k) => k.as_ref(),
        };
        // Names and units from one assembly at NaN parameters (the structure does not
        // depend on the values).
        let nan = vec![f64::NAN; m.param_names().len()];
        let sys = m.assemble_unchecked(&nan);
        let outs = m.outputs_unchecked(&nan);
        let coords = sys.coords.iter().cloned().zip(sys.coord_units.iter().cloned()).collect();
        let outputs = outs.names.iter().cloned().zip(outs.units.iter().cloned()).collect();
        NativeModel { inner, coords, inputs: sys.inputs.clone(), outputs }
    }

    fn model(&self) -> &dyn Parametric {
        match &self.inner {
            Inner::File(r) => r.as_ref(),
            Inner::Kernel(k) => k.as_ref(),
        }
    }

    /// The values, validated once by the model's own rules.
    fn set(&self, values: PyReadonlyArray1<'_, f64>) -> PyResult<ValidSet<'_>> {
        ValidSet::new(self.model(), values.as_slice()?.to_vec()).map_err(analysis_error)
    }

    fn coord_indices(&self, names: &[String]) -> PyResult<Vec<usize>> {
        analysis::distinct("body", names).map_err(analysis_error)?;
        names
            .iter()
            .map(|n| self.coords.iter().position(|(c, _)| c == n).ok_or_else(|| PyKeyError::new_err(format!("no coordinate `{n}`"))))
            .collect()
    }

    fn speed(&self, given: Option<&str>) -> PyResult<String> {
        runtime::speed_param(self.model(), given).map_err(value_error)
    }

    /// The compiled model of a model from text, for export.
    fn compiled(&self) -> PyResult<&model_spec::Compiled> {
        match &self.inner {
            Inner::File(r) => Ok(r.compiled()),
            Inner::Kernel(k) => Err(value_error(format!(
                "the bundled kernel `{}` carries no model text to export: load its .eom file (Model.load) and export that",
                k.name()
            ))),
        }
    }

    /// The optional start values of an export with its laws (each at rest), validated.
    fn export_set(&self, values: Option<PyReadonlyArray1<'_, f64>>, laws: Option<Vec<LawRow>>) -> PyResult<(Option<Vec<f64>>, Vec<analysis::amplitude::AmplitudeLaw>)> {
        let Some(v) = values else {
            if laws.as_ref().is_some_and(|l| !l.is_empty()) {
                return Err(value_error("amplitude laws belong to a parameter set: give p too"));
            }
            return Ok((None, Vec::new()));
        };
        let mut v = v.as_slice()?.to_vec();
        let laws = self.laws(laws.unwrap_or_default(), &mut v)?;
        let set = ValidSet::new(self.model(), v).map_err(analysis_error)?;
        Ok((Some(set.values().to_vec()), laws))
    }

    /// The laws of `rows` for this model, each parameter's value in `values` set to its
    /// value at rest.
    fn laws(&self, rows: Vec<LawRow>, values: &mut [f64]) -> PyResult<Vec<analysis::amplitude::AmplitudeLaw>> {
        use analysis::amplitude::{AmplitudeLaw, Interpolation};
        rows.into_iter()
            .map(|(name, coord, table)| {
                let param = self.model().param(&name).map_err(analysis_error)?;
                let k = self.coord_indices(std::slice::from_ref(&coord))?[0];
                let law = AmplitudeLaw::new((param, &name), (k, &coord), table, Interpolation::Linear)
                    .map_err(|e| value_error(format!("the amplitude law of `{name}`: {e}")))?;
                values[param] = law.at_rest();
                Ok(law)
            })
            .collect()
    }
}

#[pymethods]
impl NativeModel {
    /// Compiles a `.eom` file at run time (a located error report on failure).
    #[staticmethod]
    fn load(path: &str) -> PyResult<NativeModel> {
        let rt = Runtime::load(std::path::Path::new(path)).map_err(|r| value_error(r.render_plain()))?;
        Ok(NativeModel::new(Inner::File(Box::new(rt))))
    }

    /// Compiles model text (`file_name` names it in error reports).
    #[staticmethod]
    fn from_text(file_name: &str, text: &str) -> PyResult<NativeModel> {
        let rt = Runtime::from_text(file_name, text).map_err(|r| value_error(r.render_plain()))?;
        Ok(NativeModel::new(Inner::File(Box::new(rt))))
    }

    /// A bundled generated kernel by name.
    #[staticmethod]
    fn bundled(name: &str) -> PyResult<NativeModel> {
        Ok(NativeModel::new(Inner::Kernel(runtime::bundled::find(name).map_err(PyKeyError::new_err)?)))
    }

    /// The names of the bundled models.
    #[staticmethod]
    fn bundled_names() -> Vec<&'static str> {
        runtime::bundled::NAMES.to_vec()
    }

    #[getter]
    fn name(&self) -> String {
        self.model().name().to_string()
    }

    #[getter]
    fn param_names(&self) -> Vec<String> {
        self.model().param_names().to_vec()
    }

    #[getter]
    fn param_units(&self) -> Vec<String> {
        self.model().param_units().to_vec()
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
    /// `param_names` order, validated. `origin` names the source in messages.
    fn values_from_toml<'py>(&self, py: Python<'py>, text: &str, origin: &str) -> PyResult<Arr1<'py>> {
        let f = runtime::params::parse(self.model(), text, origin).map_err(value_error)?;
        Ok(f.values.into_pyarray(py))
    }

    /// Parameter values layered on a base set of another model (the creep car's own
    /// parameters over the car's): the shared ones from `base_text`, the rest from `text`.
    fn values_from_toml_layered<'py>(
        &self,
        py: Python<'py>,
        base: &NativeModel,
        base_text: &str,
        base_origin: &str,
        text: &str,
        origin: &str,
    ) -> PyResult<Arr1<'py>> {
        let f = runtime::params::parse_layered((base.model(), (base_text, base_origin)), self.model(), (text, origin)).map_err(value_error)?;
        Ok(f.values.into_pyarray(py))
    }

    /// `None` for a valid parameter set, else the reason.
    fn validate(&self, values: PyReadonlyArray1<'_, f64>) -> PyResult<Option<String>> {
        Ok(self.model().validate(values.as_slice()?).err())
    }

    /// (M, C, K, B0, B1) after validation.
    fn matrices<'py>(&self, py: Python<'py>, values: PyReadonlyArray1<'_, f64>) -> PyResult<MatricesOut<'py>> {
        let set = self.set(values)?;
        let [m, c, k, b0, b1] = self.model().matrices_unchecked(set.values());
        let (n, nu) = (self.coords.len(), self.inputs.len());
        let on = |buf: Vec<f64>, cols: usize| owned_array(py, buf, [n, cols]);
        Ok((on(m, n)?, on(c, n)?, on(k, n)?, on(b0, nu)?, on(b1, nu)?))
    }

    /// [`NativeModel::matrices`] of each row of `sets`, stacked: (S×N×N, …, S×N×NU), or the
    /// first invalid row's index and why.
    #[allow(clippy::type_complexity)]
    fn matrices_many<'py>(&self, py: Python<'py>, sets: PyReadonlyArray2<'_, f64>) -> PyResult<(Stacked<'py>, Option<(usize, String)>)> {
        let sets = sets.as_array();
        let (n, nu, count) = (self.coords.len(), self.inputs.len(), sets.nrows());
        let mut bufs: [Vec<f64>; 5] = std::array::from_fn(|k| Vec::with_capacity(count * n * if k < 3 { n } else { nu }));
        for (i, row) in sets.rows().into_iter().enumerate() {
            let set = match ValidSet::new(self.model(), row.to_vec()) {
                Ok(set) => set,
                Err(e) => {
                    let empty = |cols: usize| owned_array3(py, Vec::new(), [0, n, cols]);
                    return Ok(((empty(n)?, empty(n)?, empty(n)?, empty(nu)?, empty(nu)?), Some((i, e.to_string()))));
                }
            };
            for (buf, part) in bufs.iter_mut().zip(self.model().matrices_unchecked(set.values())) {
                buf.extend_from_slice(&part);
            }
        }
        let [m, c, k, b0, b1] = bufs;
        let on = |buf: Vec<f64>, cols: usize| owned_array3(py, buf, [count, n, cols]);
        Ok(((on(m, n)?, on(c, n)?, on(k, n)?, on(b0, nu)?, on(b1, nu)?), None))
    }

    /// ∂M/∂p, ∂C/∂p, ∂K/∂p, ∂B0/∂p, ∂B1/∂p of parameter `param`, exact.
    fn derivative<'py>(&self, py: Python<'py>, values: PyReadonlyArray1<'_, f64>, param: &str) -> PyResult<MatricesOut<'py>> {
        let set = self.set(values)?;
        let k = self.model().param(param).map_err(analysis_error)?;
        matrices_out(py, &self.model().derivative_unchecked(set.values(), k))
    }

    /// The steady load Q0 and the static deflection K q = Q0.
    fn statics<'py>(&self, py: Python<'py>, values: PyReadonlyArray1<'_, f64>) -> PyResult<(Arr1<'py>, Arr1<'py>)> {
        let set = self.set(values)?;
        let load = set.load();
        let q = set.checked().and_then(|s| s.static_deflection(&load)).map_err(analysis_error)?;
        Ok((load.into_pyarray(py), q.as_slice().to_vec().into_pyarray(py)))
    }

    /// Damped modes: (Re λ, Im λ, frequency Hz, damped frequency Hz, damping ratio, label).
    fn modes(&self, values: PyReadonlyArray1<'_, f64>) -> PyResult<Vec<ModeRow>> {
        let sys = self.set(values)?.checked().map_err(analysis_error)?;
        let m = modes::damped(&sys).map_err(analysis_error)?;
        Ok(m.iter().map(|d| (d.eigenvalue.re, d.eigenvalue.im, d.frequency_hz, d.damped_frequency_hz, d.damping_ratio, d.label.describe())).collect())
    }

    /// Undamped modes: (frequencies Hz, M-normalised shapes as rows, labels).
    fn undamped_modes<'py>(&self, py: Python<'py>, values: PyReadonlyArray1<'_, f64>) -> PyResult<(Arr1<'py>, Arr2<'py>, Vec<String>)> {
        let sys = self.set(values)?.checked().map_err(analysis_error)?;
        let m = modes::undamped(&sys).map_err(analysis_error)?;
        let shapes: Vec<Vec<f64>> = m.iter().map(|u| u.shape.as_slice().to_vec()).collect();
        let freqs: Vec<f64> = m.iter().map(|u| u.frequency_hz).collect();
        Ok((freqs.into_pyarray(py), rows2(py, &shapes, sys.n())?, m.iter().map(|u| u.label.describe()).collect()))
    }

    /// H(j2πf) of every (row, input) pair: a complex array (rows, inputs, frequencies);
    /// rows are coordinates or outputs.
    fn frf<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        inputs: Vec<String>,
        rows: Vec<String>,
        freqs: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray3<Complex<f64>>>> {
        let set = self.set(values)?;
        let nf = freqs.len();
        let r = analysis::frf::response(&set.system(), &set.outputs(), &inputs, &rows, freqs).map_err(analysis_error)?;
        let data: Vec<Complex<f64>> = r.h.into_iter().flatten().collect();
        data.into_pyarray(py).reshape([rows.len(), inputs.len(), nf])
    }

    /// The friction elements: (labels, magnitudes F, ∂Δ/∂q as NF×N, ∂Δ/∂u as NF×NU).
    fn friction<'py>(&self, py: Python<'py>, values: PyReadonlyArray1<'_, f64>) -> PyResult<(Vec<String>, Arr1<'py>, Arr2<'py>, Arr2<'py>)> {
        let f = self.set(values)?.friction();
        Ok((f.labels.clone(), f.magnitude.clone().into_pyarray(py), array2(py, &f.dq)?, array2(py, &f.du)?))
    }

    /// The describing-function response to `amplitude`·sin in `input`: H per unit
    /// amplitude (rows × frequencies, complex), and per element and frequency whether it
    /// slips, Δ's amplitude and the force's amplitude (NF × frequencies each).
    fn describing_frf<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        input: String,
        amplitude: f64,
        rows: Vec<String>,
        freqs: Vec<f64>,
    ) -> PyResult<DescribingOut<'py>> {
        use analysis::harmonic::ElementState;
        let set = self.set(values)?;
        let fr = set.friction();
        let nf = freqs.len();
        let h = analysis::harmonic::response(&set.system(), &set.outputs(), &fr, &input, amplitude, &rows, freqs).map_err(analysis_error)?;
        let force: Vec<Vec<f64>> = (0..fr.len()).map(|e| (0..h.states.len()).map(|k| h.force(k, e)).collect()).collect();
        let per_element = |f: &dyn Fn(&ElementState, usize) -> f64| {
            (0..fr.len()).map(|e| h.states.iter().map(|s| f(&s[e], e)).collect::<Vec<f64>>()).collect::<Vec<_>>()
        };
        let slipping = per_element(&|s, _| f64::from(u8::from(matches!(s, ElementState::Slipping { .. }))));
        let relative = per_element(&|s, _| match s {
            ElementState::Slipping { amplitude, .. } => *amplitude,
            ElementState::Stuck { .. } => 0.0,
        });
        let data: Vec<Complex<f64>> = h.response.h.into_iter().flatten().collect();
        Ok((data.into_pyarray(py).reshape([rows.len(), nf])?, rows2(py, &slipping, nf)?, rows2(py, &relative, nf)?, rows2(py, &force, nf)?))
    }

    /// The time response from rest: (t, q, q̇, q̈, outputs y) as arrays (steps × coordinates,
    /// steps × outputs). `signal` is "step" or "sine" in `input`, "joint" under `wheels`,
    /// or "free" (no input); from the displacement `initial` ((coordinate, value) pairs),
    /// each of `laws` by its instantaneous law; every `every`-th step (and the last) is kept.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (values, signal, input, amplitude, rise, frequency, joint, wheels, duration, dt, every, initial=Vec::new(), laws=Vec::new()))]
    fn time<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        signal: &str,
        input: Option<String>,
        amplitude: f64,
        rise: f64,
        frequency: f64,
        joint: (f64, f64, f64),
        wheels: Option<String>,
        duration: f64,
        dt: f64,
        every: usize,
        initial: Vec<(String, f64)>,
        laws: Vec<LawRow>,
    ) -> PyResult<(Arr1<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>)> {
        let mut values = values.as_slice()?.to_vec();
        let laws = self.laws(laws, &mut values)?;
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        let sys = set.checked().map_err(analysis_error)?;
        let pick = |name: Option<String>| -> PyResult<usize> {
            match name {
                Some(n) => sys.input(&n).map_err(analysis_error),
                None if sys.nu() > 0 => Ok(0),
                None => Err(value_error("the model has no input to drive")),
            }
        };
        let drive = match signal {
            "step" => Drive::Step { input: pick(input)?, amplitude, rise },
            "sine" => Drive::Sine { input: pick(input)?, amplitude, frequency },
            "joint" => {
                let specs = wheel_specs(wheels.as_deref().ok_or_else(|| value_error("a joint needs the model's wheels: wheels=\"z1@0:left,…\""))?)?;
                let wheels = track::wheels(&specs, &sys, self.model().param_names(), set.values()).map_err(analysis_error)?;
                let (speed, depth, length) = joint;
                Drive::Joint { joint: DippedJoint { depth, length, speed, start: 0.5, left: true, right: true }, wheels }
            }
            "free" => Drive::Free,
            other => return Err(value_error(format!("signal is \"step\", \"sine\", \"joint\" or \"free\", not {other:?}"))),
        };
        let mut q0 = nalgebra::DVector::zeros(sys.n());
        for (name, x) in &initial {
            q0[self.coord_indices(std::slice::from_ref(name))?[0]] = *x;
        }
        if !(duration > 0.0 && dt > 0.0 && duration / dt <= 1e7) {
            return Err(value_error("need positive duration and dt and at most 1e7 steps"));
        }
        let steps = (duration / dt).round() as usize;
        let (hist, us) = if laws.is_empty() {
            analysis::time::response_from(&sys, &set.friction(), &drive, Some(q0), (dt, steps, every))
        } else {
            analysis::time::response_with_laws(&set, &laws, &drive, q0, (dt, steps, every))
        }
        .map_err(analysis_error)?;
        let outs = set.outputs();
        let y: Vec<Vec<f64>> = hist
            .q
            .iter()
            .zip(&hist.v)
            .zip(&hist.a)
            .zip(&us)
            .map(|(((q, v), a), u)| (&outs.cq * q + &outs.cv * v + &outs.ca * a + &outs.d * nalgebra::DVector::from_column_slice(u)).as_slice().to_vec())
            .collect();
        let n = sys.n();
        let rows = |x: &[nalgebra::DVector<f64>]| x.iter().map(|r| r.as_slice().to_vec()).collect::<Vec<_>>();
        Ok((
            hist.t.clone().into_pyarray(py),
            rows2(py, &rows(&hist.q), n)?,
            rows2(py, &rows(&hist.v), n)?,
            rows2(py, &rows(&hist.a), n)?,
            rows2(py, &y, outs.names.len())?,
        ))
    }

    /// The response of every output to an FRA track class: (rms per output, PSD outputs ×
    /// frequencies); friction elements statistically linearised.
    fn track<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        wheels: &str,
        class: u8,
        speed: f64,
        freqs: Vec<f64>,
    ) -> PyResult<(Arr1<'py>, Arr2<'py>)> {
        let set = self.set(values)?;
        let sys = set.system();
        let wheels = track::wheels(&wheel_specs(wheels)?, &sys, self.model().param_names(), set.values()).map_err(analysis_error)?;
        let outputs = Output::all_from_model(&set.outputs()).map_err(analysis_error)?;
        let class = TrackClass::new(class).map_err(analysis_error)?;
        let fr = set.friction();
        // Friction statistically linearised, as `eom track` does.
        let r = if fr.is_empty() {
            track::random_response(&mut TrackResponse::new(&sys, wheels, outputs), class, speed, &freqs)
        } else {
            analysis::statistical::track_response(&sys, &fr, &wheels, &outputs, class, speed, &freqs).map(|(r, _)| r)
        }
        .map_err(analysis_error)?;
        Ok((r.rms.into_pyarray(py), rows2(py, &r.psd, freqs.len())?))
    }

    /// The unstable bands over a speed range: (bands, crossings, speeds, growth).
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    #[pyo3(signature = (values, speed, v_min, v_max, step, tol, body))]
    fn stability<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        speed: Option<&str>,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
        body: Vec<String>,
    ) -> PyResult<(Vec<BandRow>, Vec<CrossingRow>, Arr1<'py>, Arr1<'py>)> {
        let speed = self.speed(speed)?;
        let fam = SpeedFamily::of(self.set(values)?, &speed).map_err(analysis_error)?;
        let body = self.coord_indices(&body)?;
        let map = bands::scan(&fam, ScanSpec { v_min, v_max, step, tol }, &body, |_| {}).map_err(analysis_error)?;
        Ok((band_rows(&map, v_min), map.crossings.iter().map(crossing).collect(), map.speeds.clone().into_pyarray(py), map.growth.clone().into_pyarray(py)))
    }

    /// The bands where an oscillation of `amplitude` in coordinate `of` grows, friction
    /// harmonically linearised: ([(from, to, frequency Hz, [locked element])], speeds,
    /// largest growth rates, [(speed, why)] of modes that could not be followed).
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn quasi_stability<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        speed: Option<&str>,
        of: &str,
        amplitude: f64,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
    ) -> PyResult<(Vec<(Option<f64>, Option<f64>, f64, Vec<String>)>, Arr1<'py>, Arr1<'py>, Vec<(f64, String)>)> {
        use analysis::quasi_linear::{self, QuasiLinear};
        let speed = self.speed(speed)?;
        let set = self.set(values)?;
        let fr = set.friction();
        if fr.is_empty() {
            return Err(value_error(format!("amplitude linearises friction elements; model `{}` has none", self.model().name())));
        }
        let k = self.coord_indices(&[of.to_string()])?[0];
        let fam = SpeedFamily::of(set, &speed).map_err(analysis_error)?;
        let reference = analysis::quasi_linear::one_coordinate(self.coords.len(), k);
        let q = QuasiLinear::new(&fam, reference, amplitude).map_err(analysis_error)?;
        let map = quasi_linear::scan(&q, ScanSpec { v_min, v_max, step, tol }, |_| {}).map_err(analysis_error)?;
        let locked = |m: &quasi_linear::QuasiMode| fr.labels.iter().zip(&m.locked).filter(|(_, l)| **l).map(|(n, _)| n.clone()).collect();
        let bands = map.bands.iter().map(|b| (b.onset, b.end, b.mode.frequency_hz(), locked(&b.mode))).collect();
        Ok((bands, map.speeds.clone().into_pyarray(py), map.growth.clone().into_pyarray(py), map.unresolved.clone()))
    }

    /// The amplitude laws of a TOML parameter file: (parameter, coordinate, table) each.
    fn laws_from_toml(&self, text: &str, origin: &str) -> PyResult<Vec<LawRow>> {
        let f = runtime::params::parse(self.model(), text, origin).map_err(value_error)?;
        Ok(law_rows(&f.laws))
    }

    /// [`NativeModel::laws_from_toml`] of a set layered on a base model's (as
    /// `values_from_toml_layered`).
    fn laws_from_toml_layered(&self, base: &NativeModel, base_text: &str, base_origin: &str, text: &str, origin: &str) -> PyResult<Vec<LawRow>> {
        let f = runtime::params::parse_layered((base.model(), (base_text, base_origin)), self.model(), (text, origin)).map_err(value_error)?;
        Ok(law_rows(&f.laws))
    }

    /// The bifurcation diagram at `amplitudes` of coordinate `of` with the laws `laws`
    /// ((parameter, coordinate, table) each): (linear critical speed, [(branch, amplitude,
    /// speed, frequency Hz, onset, stable, [(parameter, its coordinate's amplitude, its
    /// value)] of each law solved with the mode)], [(amplitude, speed, why)] unresolved).
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn limit_cycles(
        &self,
        values: PyReadonlyArray1<'_, f64>,
        laws: Vec<LawRow>,
        of: &str,
        amplitudes: Vec<f64>,
        speed: Option<&str>,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
    ) -> PyResult<(Option<f64>, Vec<CycleRow>, Vec<(f64, f64, String)>)> {
        use analysis::limit_cycle::{self, DiagramSpec};
        let speed = self.speed(speed)?;
        let mut values = values.as_slice()?.to_vec();
        let laws = self.laws(laws, &mut values)?;
        if laws.is_empty() && self.model().friction_unchecked(&values).is_empty() {
            return Err(value_error(format!("model `{}` has neither friction elements nor amplitude laws: nothing depends on amplitude", self.model().name())));
        }
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        let k = self.coord_indices(&[of.to_string()])?[0];
        let reference = analysis::quasi_linear::one_coordinate(self.coords.len(), k);
        let spec = DiagramSpec { speed: &speed, reference, amplitudes, laws: &laws, scan: ScanSpec { v_min, v_max, step, tol } };
        let d = limit_cycle::diagram(&set, &spec, |_| {}).map_err(analysis_error)?;
        let cycles = d
            .branches
            .iter()
            .enumerate()
            .flat_map(|(b, branch)| branch.iter().map(move |&i| (b, i)))
            .map(|(b, i)| {
                let p = &d.points[i];
                let in_mode = d.laws_in_mode(p).into_iter().map(|(l, amplitude, v)| (l.name.clone(), amplitude, v)).collect();
                (b, p.amplitude, p.speed, p.mode.frequency_hz(), p.onset, p.stable(), in_mode)
            })
            .collect();
        let unresolved = d.unresolved().into_iter().map(|(a, v, why)| (a, v, why.to_string())).collect();
        Ok((d.linear_critical, cycles, unresolved))
    }

    /// The bands of many parameter sets (rows of `sets`, in parallel on all cores): per set,
    /// (its bands, None) or (None, the reason it failed).
    #[allow(clippy::type_complexity)]
    fn study(
        &self,
        sets: PyReadonlyArray2<'_, f64>,
        speed: Option<&str>,
        v_min: f64,
        v_max: f64,
        body: Vec<String>,
    ) -> PyResult<Vec<(Option<Vec<BandRow>>, Option<String>)>> {
        let speed = self.speed(speed)?;
        let body = self.coord_indices(&body)?;
        let sets = sets.as_array();
        let fams: Vec<Result<SpeedFamily<'_>, String>> = sets
            .rows()
            .into_iter()
            .map(|row| ValidSet::new(self.model(), row.to_vec()).and_then(|s| SpeedFamily::of(s, &speed)).map_err(|e| e.to_string()))
            .collect();
        let ok: Vec<SpeedFamily<'_>> = fams.iter().filter_map(|f| f.as_ref().ok().cloned()).collect();
        let mut results = analysis::study::study(&ok, v_min, v_max, &body, |_| {}).into_iter();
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

    /// The least damping ratio of the damped modes of each row of `sets` (rigid-body roots
    /// left out), in parallel on all cores: (values, [(row, reason)] of the rows that failed;
    /// their values are 0 and must not be read). NaN never leaves.
    fn least_damping<'py>(&self, py: Python<'py>, sets: PyReadonlyArray2<'_, f64>) -> PyResult<(Arr1<'py>, Vec<(usize, String)>)> {
        let rows: Vec<Vec<f64>> = sets.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
        let results = parallel::map(
            &rows,
            |v| {
                let sys = ValidSet::new(self.model(), v.clone()).and_then(|s| s.checked()).map_err(|e| e.to_string())?;
                // Eigenvalues only: the shapes and labels of `modes::damped` are not reported here.
                modes::least_damping(&sys).map_err(|e| e.to_string())?.ok_or_else(|| "no mode that moves".to_string())
            },
            |_| {},
        );
        let mut values = Vec::with_capacity(rows.len());
        let mut errors = Vec::new();
        for (i, r) in results.into_iter().enumerate() {
            match r.unwrap_or_else(|| Err("a worker did not finish".into())) {
                Ok(z) => values.push(z),
                Err(e) => {
                    values.push(0.0);
                    errors.push((i, e));
                }
            }
        }
        Ok((values.into_pyarray(py), errors))
    }

    /// Maximises the hunting speed (`eom optimize`): returns (objective, base speed or None,
    /// optimum speed or None, optimum band class, feasible, [(variable, lower, upper, base,
    /// optimum, d speed / d variable)], [(constraint, unit, limit, at least, base, optimum)],
    /// evaluations, the optimum's parameter values).
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    #[pyo3(signature = (values, vars, speed, v_min, v_max, step, operating, zeta, body, starts, iters, rms, at_amplitude=None, over_amplitudes=None))]
    fn optimize<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'_, f64>,
        vars: Vec<String>,
        speed: Option<&str>,
        v_min: f64,
        v_max: f64,
        step: f64,
        operating: Option<(f64, f64)>,
        zeta: f64,
        body: Vec<String>,
        starts: usize,
        iters: u64,
        rms: Option<(String, f64, u8, f64, String)>,
        at_amplitude: Option<(String, f64)>,
        over_amplitudes: Option<(String, Vec<f64>, Vec<LawRow>)>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let speed = self.speed(speed)?;
        let mut values = values.as_slice()?.to_vec();
        let over_amplitudes = match over_amplitudes {
            None => None,
            Some((of, amplitudes, rows)) => {
                let laws = self.laws(rows, &mut values)?;
                if laws.is_empty() && self.model().friction_unchecked(&values).is_empty() {
                    return Err(value_error(format!("model `{}` has neither friction elements nor amplitude laws: nothing depends on amplitude", self.model().name())));
                }
                let k = self.coord_indices(&[of])?[0];
                let reference = analysis::quasi_linear::one_coordinate(self.coords.len(), k);
                Some(optimize::OverAmplitudes { reference, amplitudes, laws })
            }
        };
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        let at_amplitude = match at_amplitude {
            None => None,
            Some(_) if set.friction().is_empty() => {
                return Err(value_error(format!("amplitude linearises friction elements; model `{}` has none", self.model().name())));
            }
            Some((of, amplitude)) => {
                let k = self.coord_indices(&[of])?[0];
                Some(analysis::quasi_linear::AtAmplitude { reference: analysis::quasi_linear::one_coordinate(self.coords.len(), k), amplitude })
            }
        };
        let family = SpeedFamily::of(set.clone(), &speed).map_err(analysis_error)?;
        let body = self.coord_indices(&body)?;
        let variables = vars.iter().map(|v| optimize::Variable::parse(v, self.model().param_names(), set.values())).collect::<Result<Vec<_>, _>>().map_err(value_error)?;
        if variables.iter().any(|v| v.name == speed) {
            return Err(value_error(format!("{speed} is the speed the scans vary; choose design parameters")));
        }
        if let Some(law) = over_amplitudes.iter().flat_map(|o| &o.laws).find(|l| variables.iter().any(|v| v.index == l.param)) {
            return Err(value_error(format!("{} is a table of the amplitude of {}: drop its law to vary it", law.name, law.of)));
        }
        if !(1..=10_000).contains(&starts) || !(1..=10_000).contains(&iters) {
            return Err(value_error("starts and iters are whole numbers from 1 to 10000"));
        }
        let scan = ScanSpec { v_min, v_max, step, tol: analysis::study::STUDY_TOL };
        scan.grid().map_err(analysis_error)?;
        let specs;
        let layout;
        let mut constraints: Vec<Box<dyn optimize::Constraint + '_>> = Vec::new();
        if let Some((lo, hi)) = operating {
            if !(lo >= 0.0 && hi > lo && hi - lo <= 500.0) {
                return Err(value_error("operating is (from, to) m/s with 0 <= from < to and a span of at most 500 m/s"));
            }
            let speeds = optimize::speeds(lo, hi, 1.0);
            constraints.push(Box::new(optimize::Damping { family: family.clone(), body: Vec::new(), speeds: speeds.clone(), zeta: 0.0 }));
            if zeta != 0.0 {
                if body.is_empty() {
                    return Err(value_error("zeta limits the body modes: name them with body=[…]"));
                }
                constraints.push(Box::new(optimize::Damping { family: family.clone(), body: body.clone(), speeds, zeta }));
            }
        } else if zeta != 0.0 {
            return Err(value_error("zeta needs an operating range"));
        }
        if let Some((output, limit, class, rms_speed, wheels)) = &rms {
            if !(*limit > 0.0 && limit.is_finite()) {
                return Err(value_error(format!("an RMS limit must be positive, got {limit}")));
            }
            specs = wheel_specs(wheels)?;
            let names = self.model().param_names().to_vec();
            layout = move |sys: &System, v: &[f64]| track::wheels(&specs, sys, &names, v);
            let class = TrackClass::new(*class).map_err(analysis_error)?;
            constraints.push(Box::new(
                optimize::TrackRms::new(self.model(), (self.model(), &set, &layout), output, (class, *rms_speed), *limit).map_err(analysis_error)?,
            ));
        }
        let problem = optimize::Problem { family, vars: variables, scan, body, constraints, at_amplitude, over_amplitudes };
        let o = optimize::solve(&problem, (starts, iters, 0), |_| {}).map_err(analysis_error)?;
        let best = o.best_run().ok_or_else(|| value_error("no start could be evaluated"))?;
        let e = &best.end;
        let found = |e: &optimize::Evaluation| e.found.then_some(e.speed);
        let design: Vec<(String, f64, f64, f64, f64, f64)> =
            o.vars.iter().enumerate().map(|(k, v)| (v.name.clone(), v.lo, v.hi, o.base.design[k], e.design[k], e.speed_gradient[k])).collect();
        let cons: Vec<(String, String, f64, bool, f64, f64)> = o
            .constraints
            .iter()
            .zip(&o.base.constraints)
            .zip(&e.constraints)
            .map(|(((n, u, l, at_least), b), v)| (n.clone(), u.clone(), *l, *at_least, b.0, v.0))
            .collect();
        let mut optimum = set.values().to_vec();
        for (v, x) in o.vars.iter().zip(&e.design) {
            optimum[v.index] = *x;
        }
        let evaluations: usize = o.runs.iter().flatten().map(|r| r.evaluations).sum();
        (o.objective.clone(), found(&o.base), found(e), e.class.map(|c| c.name().to_string()), e.feasible(), design, cons, evaluations, optimum.into_pyarray(py))
            .into_pyobject(py)
    }

    /// Writes the Rust kernel and its listing (`out` and `out` with `.equations.md`).
    fn export_rust(&self, out: &str) -> PyResult<Vec<String>> {
        let c = self.compiled()?;
        let k = export::rust::files(c, c.model.source.name(), std::path::Path::new(out));
        export::rust::write(&k, &[std::path::Path::new(c.model.source.name())]).map_err(value_error)?;
        Ok(k.files.iter().map(|(p, _)| p.display().to_string()).collect())
    }

    /// Writes the C header (the values, if given, as its defaults, with the amplitude
    /// laws `laws`) and libraries into `out`.
    #[pyo3(signature = (out, values, set_name, laws=None))]
    fn export_c(&self, out: &str, values: Option<PyReadonlyArray1<'_, f64>>, set_name: &str, laws: Option<Vec<LawRow>>) -> PyResult<Vec<String>> {
        let c = self.compiled()?;
        let (values, laws) = self.export_set(values, laws)?;
        let g: Vec<Vec<(f64, f64)>> = laws.iter().map(|l| l.instantaneous()).collect();
        let rows = export_laws(&laws, &g);
        let defaults = values.as_deref().map(|v| export::c::Defaults { name: set_name, values: v, laws: &rows });
        let files = export::c::emit(c, c.model.source.name(), defaults, std::path::Path::new(out), &[std::path::Path::new(c.model.source.name())])
            .map_err(value_error)?;
        Ok(files.iter().map(|p| p.display().to_string()).collect())
    }

    /// Writes an FMI 2.0 FMU to `out` (the values, if given, as its start values; each
    /// of `laws` followed by its instantaneous law in the simulation).
    #[pyo3(signature = (out, values, laws=None))]
    fn export_fmu(&self, out: &str, values: Option<PyReadonlyArray1<'_, f64>>, laws: Option<Vec<LawRow>>) -> PyResult<String> {
        let c = self.compiled()?;
        let (values, laws) = self.export_set(values, laws)?;
        if let Some(v) = &values {
            let set = ValidSet::new(self.model(), v.clone()).map_err(analysis_error)?;
            analysis::amplitude::fit_first_order_states(&set, &laws).map_err(value_error)?;
        }
        let g: Vec<Vec<(f64, f64)>> = laws.iter().map(|l| l.instantaneous()).collect();
        let rows = export_laws(&laws, &g);
        let source = (c.model.source.text(), c.model.source.name());
        let path = export::fmu::export_with_laws(c, source, (values.as_deref(), &rows), std::path::Path::new(out), &[std::path::Path::new(c.model.source.name())])
            .map_err(value_error)?;
        Ok(path.display().to_string())
    }
}

/// An amplitude law across the boundary: (parameter, coordinate, [(amplitude, value)]).
type LawRow = (String, String, Vec<(f64, f64)>);

/// A limit cycle across the boundary: (branch, amplitude, speed, frequency Hz, onset,
/// stable, [(parameter, its coordinate's amplitude, its value)] of the laws solved with the mode).
type CycleRow = (usize, f64, f64, f64, bool, Option<bool>, Vec<(String, f64, f64)>);

/// `laws` with their instantaneous laws `g` as the exports take them.
fn export_laws<'a>(laws: &'a [analysis::amplitude::AmplitudeLaw], g: &'a [Vec<(f64, f64)>]) -> Vec<export::c::Law<'a>> {
    laws.iter().zip(g).map(|(l, g)| export::c::Law { param: &l.name, coord: &l.of, table: &l.points, instantaneous: g }).collect()
}

fn law_rows(laws: &[analysis::amplitude::AmplitudeLaw]) -> Vec<LawRow> {
    laws.iter().map(|l| (l.name.clone(), l.of.clone(), l.points.clone())).collect()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeModel>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The most a model or parameter file may hold (the Python side reads no further).
    m.add("MAX_SOURCE_BYTES", model_spec::MAX_SOURCE_BYTES)?;
    Ok(())
}
