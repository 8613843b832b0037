//! The model as Python holds it ([`NativeModel`]): a bundled kernel or a `.eom` file
//! compiled at run time, both seen through `analysis::Parametric`, and every analysis on
//! it. Each call validates its parameter set once (`analysis::ValidSet`), translates its
//! arguments into the library's request types where there is one (`optimize::Request`,
//! `analysis::request::TimeRequest`, `TrackRequest`, the `--of` rule), and returns a
//! record of [`crate::records`].

use crate::arrays::{self, Arr1, analysis_error, value_error};
use crate::records;
use analysis::bands::{self, ScanSpec};
use analysis::request::{DriveSpec, QuasiRequest, TimeRequest, TrackRequest};
use analysis::stability::SpeedFamily;
use analysis::time::DippedJoint;
use analysis::track::{TrackClass, WheelSpec};
use analysis::{Complex, Parametric, Spelling, ValidSet, modes, parallel};
use numpy::{IntoPyArray, PyArray3, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyKeyError;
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
pub struct NativeModel {
    inner: Inner,
    coords: Vec<(String, String)>,
    inputs: Vec<String>,
    outputs: Vec<(String, String)>,
}

/// A per-set result as Python reads it: (value, None) or (None, reason).
fn split<T>(r: Result<T, String>) -> (Option<T>, Option<String>) {
    match r {
        Ok(v) => (Some(v), None),
        Err(e) => (None, Some(e)),
    }
}

fn wheel_specs(wheels: &str) -> PyResult<Vec<WheelSpec>> {
    wheels.split(',').map(str::trim).filter(|w| !w.is_empty()).map(WheelSpec::parse).collect::<Result<_, _>>().map_err(value_error)
}

/// What the optimiser found, as a record: the design with its active bounds, the
/// constraints with their states, the optimum's full parameter array.
fn records_of_outcome(py: Python<'_>, o: &optimize::Outcome, base: &[f64]) -> PyResult<records::Optimum> {
    let best = o.best_run().ok_or_else(|| value_error("no start could be evaluated"))?;
    let e = &best.end;
    let found = |e: &optimize::Evaluation| e.found.then_some(e.speed);
    let design = o
        .vars
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let row = records::DesignVariable {
                name: v.name.clone(),
                lower: v.lo,
                upper: v.hi,
                base: o.base.design[k],
                optimum: e.design[k],
                d_speed: e.speed_gradient[k],
                at_bound: v.at_bound(e.design[k]).map(records::Bound::from),
            };
            Py::new(py, row)
        })
        .collect::<PyResult<_>>()?;
    let constraints = o
        .constraints
        .iter()
        .zip(&o.base.constraints)
        .zip(&e.constraints)
        .zip(&e.violations)
        .map(|((((name, unit, limit, at_least), b), v), violation)| {
            let row = records::ConstraintRow {
                name: name.clone(),
                unit: unit.clone(),
                limit: *limit,
                at_least: *at_least,
                base: b.0,
                optimum: v.0,
                state: records::ConstraintState::of(*limit, v.0, *violation),
            };
            Py::new(py, row)
        })
        .collect::<PyResult<_>>()?;
    let mut optimum = base.to_vec();
    for (v, x) in o.vars.iter().zip(&e.design) {
        optimum[v.index] = *x;
    }
    Ok(records::Optimum {
        objective: o.objective.clone(),
        base_speed: found(&o.base),
        optimum_speed: found(e),
        band: e.class.map(records::BandClass::from),
        feasible: e.feasible(),
        design,
        constraints,
        evaluations: o.runs.iter().flatten().map(|r| r.evaluations).sum(),
        params: optimum.into_pyarray(py).unbind(),
    })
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
    fn export_set(
        &self,
        values: Option<PyReadonlyArray1<'_, f64>>,
        laws: Option<Vec<LawRow>>,
    ) -> PyResult<(Option<Vec<f64>>, Vec<analysis::amplitude::AmplitudeLaw>)> {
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
        let f =
            runtime::params::parse_layered((base.model(), (base_text, base_origin)), self.model(), (text, origin)).map_err(value_error)?;
        Ok(f.values.into_pyarray(py))
    }

    /// `None` for a valid parameter set, else the reason.
    fn validate(&self, values: PyReadonlyArray1<'_, f64>) -> PyResult<Option<String>> {
        Ok(self.model().validate(values.as_slice()?).err())
    }

    /// M, C, K, B0, B1 after validation, on the kernel's own row-major buffers.
    fn matrices(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>) -> PyResult<records::Matrices> {
        let set = self.set(values)?;
        let [m, c, k, b0, b1] = self.model().matrices_unchecked(set.values());
        let (n, nu) = (self.coords.len(), self.inputs.len());
        let on = |buf: Vec<f64>, cols: usize| -> PyResult<Py<PyAny>> { Ok(arrays::owned2(py, buf, [n, cols])?.into_any().unbind()) };
        Ok(records::Matrices { m: on(m, n)?, c: on(c, n)?, k: on(k, n)?, b0: on(b0, nu)?, b1: on(b1, nu)? })
    }

    /// [`NativeModel::matrices`] of each row of `sets`, stacked: (S×N×N, …, S×N×NU); a
    /// `ValueError` names the first invalid row and why.
    fn matrices_many(&self, py: Python<'_>, sets: PyReadonlyArray2<'_, f64>) -> PyResult<records::Matrices> {
        let sets = sets.as_array();
        let (n, nu, count) = (self.coords.len(), self.inputs.len(), sets.nrows());
        let mut bufs: [Vec<f64>; 5] = std::array::from_fn(|k| Vec::with_capacity(count * n * if k < 3 { n } else { nu }));
        for (i, row) in sets.rows().into_iter().enumerate() {
            let set = match ValidSet::new(self.model(), row.to_vec()) {
                Ok(set) => set,
                Err(e) => return Err(value_error(format!("parameter set {i}: {e}"))),
            };
            for (buf, part) in bufs.iter_mut().zip(self.model().matrices_unchecked(set.values())) {
                buf.extend_from_slice(&part);
            }
        }
        let [m, c, k, b0, b1] = bufs;
        let on = |buf: Vec<f64>, cols: usize| -> PyResult<Py<PyAny>> { Ok(arrays::owned3(py, buf, [count, n, cols])?.into_any().unbind()) };
        Ok(records::Matrices { m: on(m, n)?, c: on(c, n)?, k: on(k, n)?, b0: on(b0, nu)?, b1: on(b1, nu)? })
    }

    /// ∂M/∂p, ∂C/∂p, ∂K/∂p, ∂B0/∂p, ∂B1/∂p of parameter `param`, exact.
    fn derivative(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>, param: &str) -> PyResult<records::Matrices> {
        let set = self.set(values)?;
        let k = self.model().param(param).map_err(analysis_error)?;
        arrays::matrices(py, &self.model().derivative_unchecked(set.values(), k))
    }

    /// The steady load Q0 and the static deflection K q = Q0.
    fn statics(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>) -> PyResult<records::Static> {
        let set = self.set(values)?;
        let load = set.load();
        let q = set.checked().and_then(|s| s.static_deflection(&load)).map_err(analysis_error)?;
        Ok(records::Static { load: load.into_pyarray(py).unbind(), deflection: q.as_slice().to_vec().into_pyarray(py).unbind() })
    }

    /// The damped modes.
    fn modes(&self, values: PyReadonlyArray1<'_, f64>) -> PyResult<Vec<records::Mode>> {
        let sys = self.set(values)?.checked().map_err(analysis_error)?;
        Ok(modes::damped(&sys).map_err(analysis_error)?.iter().map(records::Mode::from).collect())
    }

    /// Undamped modes: frequencies (Hz), M-normalised shapes as rows, labels.
    fn undamped_modes(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>) -> PyResult<records::UndampedModes> {
        let sys = self.set(values)?.checked().map_err(analysis_error)?;
        let m = modes::undamped(&sys).map_err(analysis_error)?;
        let shapes: Vec<Vec<f64>> = m.iter().map(|u| u.shape.as_slice().to_vec()).collect();
        let freqs: Vec<f64> = m.iter().map(|u| u.frequency_hz).collect();
        Ok(records::UndampedModes {
            frequency_hz: freqs.into_pyarray(py).unbind(),
            shapes: arrays::rows2(py, &shapes, sys.n())?.unbind(),
            labels: m.iter().map(|u| u.label.describe()).collect(),
        })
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

    /// The friction elements: labels, magnitudes F, ∂Δ/∂q (NF×N), ∂Δ/∂u (NF×NU).
    fn friction(&self, py: Python<'_>, values: PyReadonlyArray1<'_, f64>) -> PyResult<records::Friction> {
        let f = self.set(values)?.friction();
        Ok(records::Friction {
            labels: f.labels.clone(),
            magnitude: f.magnitude.clone().into_pyarray(py).unbind(),
            dq: arrays::matrix(py, &f.dq)?.unbind(),
            du: arrays::matrix(py, &f.du)?.unbind(),
        })
    }

    /// The describing-function response to `amplitude`·sin in `input`: H per unit
    /// amplitude (rows × frequencies, complex), and per element and frequency whether it
    /// slips, Δ's amplitude and the force's amplitude (NF × frequencies each).
    fn describing_frf(
        &self,
        py: Python<'_>,
        values: PyReadonlyArray1<'_, f64>,
        input: String,
        amplitude: f64,
        rows: Vec<String>,
        freqs: Vec<f64>,
    ) -> PyResult<records::DescribingResponse> {
        use analysis::harmonic::ElementState;
        let set = self.set(values)?;
        let fr = set.friction();
        let nf = freqs.len();
        let h =
            analysis::harmonic::response(&set.system(), &set.outputs(), &fr, &input, amplitude, &rows, freqs).map_err(analysis_error)?;
        let force: Vec<Vec<f64>> = (0..fr.len()).map(|e| (0..h.states.len()).map(|k| h.force(k, e)).collect()).collect();
        let per_element = |f: &dyn Fn(&ElementState) -> f64| {
            (0..fr.len()).map(|e| h.states.iter().map(|s| f(&s[e])).collect::<Vec<f64>>()).collect::<Vec<_>>()
        };
        let slipping: Vec<bool> =
            (0..fr.len()).flat_map(|e| h.states.iter().map(move |s| matches!(s[e], ElementState::Slipping { .. }))).collect();
        let relative = per_element(&|s| match s {
            ElementState::Slipping { amplitude, .. } => *amplitude,
            ElementState::Stuck { .. } => 0.0,
        });
        let data: Vec<Complex<f64>> = h.response.h.into_iter().flatten().collect();
        let slipping = numpy::ndarray::Array2::from_shape_vec([fr.len(), nf], slipping).map_err(value_error)?;
        Ok(records::DescribingResponse {
            h: data.into_pyarray(py).reshape([rows.len(), nf])?.into_any().unbind(),
            slipping: slipping.into_pyarray(py).unbind(),
            relative_amplitude: arrays::rows2(py, &relative, nf)?.unbind(),
            force_amplitude: arrays::rows2(py, &force, nf)?.unbind(),
        })
    }

    /// The time response ([`analysis::request::TimeRequest`]): the drive `signal` ("step"
    /// or "sine" in `input`, default the first; "joint" under `wheels`; "free"), from the
    /// displacement `initial` ((coordinate, value) pairs), each of `laws` by its
    /// instantaneous law, every `every`-th step and the last kept.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (values, signal, input, amplitude, rise, frequency, joint, wheels, duration, dt, every, initial=Vec::new(), laws=Vec::new()))]
    fn time(
        &self,
        py: Python<'_>,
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
    ) -> PyResult<records::TimeResponse> {
        let mut values = values.as_slice()?.to_vec();
        let laws = self.laws(laws, &mut values)?;
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        let drive = match signal {
            "step" => DriveSpec::Step { input, amplitude, rise },
            "sine" => DriveSpec::Sine { input, amplitude, frequency },
            "joint" => {
                let (speed, depth, length) = joint;
                let joint = DippedJoint { depth, length, speed, start: 0.5, left: true, right: true };
                DriveSpec::Joint { joint, wheels: wheel_specs(wheels.as_deref().unwrap_or(""))? }
            }
            "free" => DriveSpec::Free,
            other => return Err(value_error(format!("signal is \"step\", \"sine\", \"joint\" or \"free\", not {other:?}"))),
        };
        let r = TimeRequest { drive, initial, duration, dt, every }.run(&set, &laws).map_err(analysis_error)?;
        let (n, ny) = (self.coords.len(), self.outputs.len());
        let rows =
            |x: &[nalgebra::DVector<f64>], w: usize| arrays::rows2(py, &x.iter().map(|r| r.as_slice().to_vec()).collect::<Vec<_>>(), w);
        let h = &r.history;
        Ok(records::TimeResponse {
            t: h.t.clone().into_pyarray(py).unbind(),
            q: rows(&h.q, n)?.unbind(),
            v: rows(&h.v, n)?.unbind(),
            a: rows(&h.a, n)?.unbind(),
            outputs: rows(&r.outputs, ny)?.unbind(),
        })
    }

    /// The response of every output to an FRA track class ([`analysis::request::TrackRequest`]:
    /// friction elements statistically linearised, an unstable model refused).
    fn track(
        &self,
        py: Python<'_>,
        values: PyReadonlyArray1<'_, f64>,
        wheels: &str,
        class: u8,
        speed: f64,
        freqs: Vec<f64>,
    ) -> PyResult<records::TrackResponse> {
        let set = self.set(values)?;
        let class = TrackClass::new(class).map_err(analysis_error)?;
        let request = TrackRequest { wheels: wheel_specs(wheels)?, class, speed, frequencies_hz: freqs.clone() };
        let r = request.run(&set).map_err(analysis_error)?.response;
        Ok(records::TrackResponse { rms: r.rms.into_pyarray(py).unbind(), psd: arrays::rows2(py, &r.psd, freqs.len())?.unbind() })
    }

    /// The unstable bands over a speed range.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (values, speed, v_min, v_max, step, tol, body))]
    fn stability(
        &self,
        py: Python<'_>,
        values: PyReadonlyArray1<'_, f64>,
        speed: Option<&str>,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
        body: Vec<String>,
    ) -> PyResult<records::StabilityMap> {
        let speed = self.speed(speed)?;
        let fam = SpeedFamily::of(self.set(values)?, &speed).map_err(analysis_error)?;
        let body = self.coord_indices(&body)?;
        let map = bands::scan(&fam, ScanSpec { v_min, v_max, step, tol }, &body, |_| {}).map_err(analysis_error)?;
        Ok(records::StabilityMap {
            bands: records::Band::all(&map, v_min).into_iter().map(|b| Py::new(py, b)).collect::<PyResult<_>>()?,
            crossings: map.crossings.iter().map(|c| Py::new(py, records::Crossing::from(c))).collect::<PyResult<_>>()?,
            speeds: map.speeds.clone().into_pyarray(py).unbind(),
            growth: map.growth.clone().into_pyarray(py).unbind(),
        })
    }

    /// The bands where an oscillation of `amplitude` in coordinate `of` grows
    /// ([`analysis::request::QuasiRequest`]: friction at its describing functions, each of
    /// `laws` at its table's value).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (values, speed, of, amplitude, v_min, v_max, step, tol, laws=Vec::new()))]
    fn quasi_stability(
        &self,
        py: Python<'_>,
        values: PyReadonlyArray1<'_, f64>,
        speed: Option<&str>,
        of: &str,
        amplitude: f64,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
        laws: Vec<LawRow>,
    ) -> PyResult<records::QuasiMap> {
        let speed = self.speed(speed)?;
        let mut values = values.as_slice()?.to_vec();
        let laws = self.laws(laws, &mut values)?;
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        let fr = set.friction();
        let request =
            QuasiRequest { speed, of: of.to_string(), amplitude, scan: ScanSpec { v_min, v_max, step, tol }, spelling: Spelling::Python };
        let map = request.run(&set, &laws, |_| {}).map_err(analysis_error)?.map;
        let locked =
            |m: &analysis::quasi_linear::QuasiMode| fr.labels.iter().zip(&m.locked).filter(|(_, l)| **l).map(|(n, _)| n.clone()).collect();
        let bands = map
            .bands
            .iter()
            .map(|b| {
                Py::new(py, records::QuasiBand { start: b.onset, to: b.end, frequency_hz: b.mode.frequency_hz(), locked: locked(&b.mode) })
            })
            .collect::<PyResult<_>>()?;
        let unresolved = map
            .unresolved
            .iter()
            .map(|(v, why)| Py::new(py, records::Unresolved { amplitude, speed: *v, why: why.clone() }))
            .collect::<PyResult<_>>()?;
        Ok(records::QuasiMap {
            amplitude,
            of: of.to_string(),
            bands,
            speeds: map.speeds.clone().into_pyarray(py).unbind(),
            growth: map.growth.clone().into_pyarray(py).unbind(),
            unresolved,
        })
    }

    /// The amplitude laws of a TOML parameter file: (parameter, coordinate, table) each.
    fn laws_from_toml(&self, text: &str, origin: &str) -> PyResult<Vec<LawRow>> {
        let f = runtime::params::parse(self.model(), text, origin).map_err(value_error)?;
        Ok(law_rows(&f.laws))
    }

    /// [`NativeModel::laws_from_toml`] of a set layered on a base model's (as
    /// `values_from_toml_layered`).
    fn laws_from_toml_layered(
        &self,
        base: &NativeModel,
        base_text: &str,
        base_origin: &str,
        text: &str,
        origin: &str,
    ) -> PyResult<Vec<LawRow>> {
        let f =
            runtime::params::parse_layered((base.model(), (base_text, base_origin)), self.model(), (text, origin)).map_err(value_error)?;
        Ok(law_rows(&f.laws))
    }

    /// The bifurcation diagram at `amplitudes` of coordinate `of` (None: the laws' own,
    /// [`analysis::amplitude::reference_coordinate`]) with the laws `laws` ((parameter,
    /// coordinate, table) each).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (values, laws, of, amplitudes, speed, v_min, v_max, step, tol))]
    fn limit_cycles(
        &self,
        py: Python<'_>,
        values: PyReadonlyArray1<'_, f64>,
        laws: Vec<LawRow>,
        of: Option<&str>,
        amplitudes: Vec<f64>,
        speed: Option<&str>,
        v_min: f64,
        v_max: f64,
        step: f64,
        tol: f64,
    ) -> PyResult<records::LimitCycles> {
        use analysis::limit_cycle::{self, DiagramSpec};
        let speed = self.speed(speed)?;
        let mut values = values.as_slice()?.to_vec();
        let laws = self.laws(laws, &mut values)?;
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        analysis::amplitude::require_dependence(self.model(), set.values(), &laws, "amplitudes").map_err(analysis_error)?;
        let sys = set.system();
        let k = analysis::amplitude::reference_coordinate(&sys, of, &laws, "of").map_err(analysis_error)?;
        let reference = analysis::quasi_linear::one_coordinate(self.coords.len(), k);
        let spec = DiagramSpec {
            speed: &speed,
            reference,
            amplitudes: amplitudes.clone(),
            laws: &laws,
            scan: ScanSpec { v_min, v_max, step, tol },
        };
        let d = limit_cycle::diagram(&set, &spec, |_| {}).map_err(analysis_error)?;
        let mut cycles = Vec::new();
        for (b, branch) in d.branches.iter().enumerate() {
            for &i in branch {
                let p = &d.points[i];
                let laws_in_mode = d
                    .laws_in_mode(p)
                    .into_iter()
                    .map(|(l, amplitude, value)| Py::new(py, records::LawInMode { parameter: l.name.clone(), amplitude, value }))
                    .collect::<PyResult<_>>()?;
                let kind = if p.onset { records::CycleKind::Onset } else { records::CycleKind::End };
                cycles.push(Py::new(
                    py,
                    records::LimitCycle {
                        branch: b,
                        amplitude: p.amplitude,
                        speed: p.speed,
                        frequency: p.mode.frequency_hz(),
                        kind,
                        stable: p.stable(),
                        laws_in_mode,
                    },
                )?);
            }
        }
        let unresolved = d
            .unresolved()
            .into_iter()
            .map(|(amplitude, speed, why)| Py::new(py, records::Unresolved { amplitude, speed, why: why.to_string() }))
            .collect::<PyResult<_>>()?;
        Ok(records::LimitCycles { of: sys.coords[k].clone(), amplitudes, linear_critical: d.linear_critical, cycles, unresolved })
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
    ) -> PyResult<Vec<(Option<Vec<records::Band>>, Option<String>)>> {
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
                    Some(Ok(map)) => Ok(records::Band::all(&map, v_min)),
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

    /// Maximises the hunting speed (`eom optimize`): the arguments as an
    /// [`optimize::Request`], whose rules decide what is refused (as the command line's).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (values, vars, speed, v_min, v_max, step, operating, zeta, body, starts, iters, rms, at_amplitude=None, over_amplitudes=None))]
    fn optimize(
        &self,
        py: Python<'_>,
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
        at_amplitude: Option<(String, f64, Vec<LawRow>)>,
        over_amplitudes: Option<(Option<String>, Vec<f64>, Vec<LawRow>)>,
    ) -> PyResult<records::Optimum> {
        let speed = self.speed(speed)?;
        let mut values = values.as_slice()?.to_vec();
        let (objective, laws) = match (at_amplitude, over_amplitudes) {
            (Some(_), Some(_)) => return Err(value_error("give amplitude or amplitudes, not both")),
            (Some((of, amplitude, rows)), None) => (optimize::Objective::AtAmplitude { of, amplitude }, self.laws(rows, &mut values)?),
            (None, Some((of, amplitudes, rows))) => (optimize::Objective::OverAmplitudes { of, amplitudes }, self.laws(rows, &mut values)?),
            (None, None) => (optimize::Objective::Hunting, Vec::new()),
        };
        if !(1..=10_000).contains(&starts) || !(1..=10_000).contains(&iters) {
            return Err(value_error("starts and iters are whole numbers from 1 to 10000"));
        }
        let set = ValidSet::new(self.model(), values).map_err(analysis_error)?;
        let family = SpeedFamily::of(set.clone(), &speed).map_err(analysis_error)?;
        let rms = match rms {
            None => None,
            Some((output, limit, class, rms_speed, wheels)) => {
                let class = TrackClass::new(class).map_err(analysis_error)?;
                Some(optimize::RmsLimit::new(&output, limit, (class, rms_speed), &set, wheel_specs(&wheels)?))
            }
        };
        let request = optimize::Request {
            family,
            laws,
            vars,
            scan: (v_min, v_max, step),
            body: self.coord_indices(&body)?,
            operating,
            zeta,
            rms,
            objective,
            spelling: Spelling::Python,
        };
        let problem = request.problem().map_err(analysis_error)?;
        let o = optimize::solve(&problem, (starts, iters, 0), |_| {}).map_err(analysis_error)?;
        records_of_outcome(py, &o, set.values())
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
    fn export_c(
        &self,
        out: &str,
        values: Option<PyReadonlyArray1<'_, f64>>,
        set_name: &str,
        laws: Option<Vec<LawRow>>,
    ) -> PyResult<Vec<String>> {
        let c = self.compiled()?;
        let (values, laws) = self.export_set(values, laws)?;
        let g: Vec<Vec<(f64, f64)>> = laws.iter().map(|l| l.instantaneous()).collect();
        let rows = export_laws(&laws, &g);
        let defaults = values.as_deref().map(|v| export::c::Defaults { name: set_name, values: v, laws: &rows });
        let files =
            export::c::emit(c, c.model.source.name(), defaults, std::path::Path::new(out), &[std::path::Path::new(c.model.source.name())])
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
        let path = export::fmu::export_with_laws(
            c,
            source,
            (values.as_deref(), &rows),
            std::path::Path::new(out),
            &[std::path::Path::new(c.model.source.name())],
        )
        .map_err(value_error)?;
        Ok(path.display().to_string())
    }
}

/// An amplitude law across the boundary: (parameter, coordinate, [(amplitude, value)]).
pub type LawRow = (String, String, Vec<(f64, f64)>);

/// `laws` with their instantaneous laws `g` as the exports take them.
fn export_laws<'a>(laws: &'a [analysis::amplitude::AmplitudeLaw], g: &'a [Vec<(f64, f64)>]) -> Vec<export::c::Law<'a>> {
    laws.iter().zip(g).map(|(l, g)| export::c::Law { param: &l.name, coord: &l.of, table: &l.points, instantaneous: g }).collect()
}

fn law_rows(laws: &[analysis::amplitude::AmplitudeLaw]) -> Vec<LawRow> {
    laws.iter().map(|l| (l.name.clone(), l.of.clone(), l.points.clone())).collect()
}
