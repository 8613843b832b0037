//! What crosses the boundary into Python: records with named fields (`#[pyclass]`, read
//! by attribute: `eom/__init__.py` builds its dataclasses from them by field name, never
//! by position) and enumerations as Python classes of their own. Each is made from the
//! analysis's own result here, once.

use analysis::bands::{self, BandClass as Class, Direction as Dir, RootKind as Kind};
use analysis::{Complex, modes};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

/// Which way a root crosses the imaginary axis as the speed rises.
#[pyclass(module = "eom._native", eq, eq_int, frozen, skip_from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Into the right half plane.
    Destabilising,
    /// Back into the left half plane.
    Stabilising,
}

/// How a root crosses: a complex pair, or a real root through zero.
#[pyclass(module = "eom._native", eq, eq_int, frozen, skip_from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootKind {
    /// A complex pair.
    Oscillatory,
    /// A real root through zero.
    Real,
}

/// What kind of instability a band is.
#[pyclass(module = "eom._native", eq, eq_int, frozen, skip_from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandClass {
    /// Mostly in the body coordinates named.
    BodyHunting,
    /// Mostly in the others.
    TruckHunting,
    /// Oscillatory, no body coordinates named.
    Oscillatory,
    /// A real root through zero.
    Divergence,
}

/// Whether a limit cycle is where the growth rate rises through zero with speed, or falls.
#[pyclass(module = "eom._native", eq, eq_int, frozen, skip_from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CycleKind {
    /// The growth rate rises through zero.
    Onset,
    /// It falls through zero.
    End,
}

/// Which bound a design variable sits at.
#[pyclass(module = "eom._native", eq, eq_int, frozen, skip_from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Its lower bound.
    Lower,
    /// Its upper bound.
    Upper,
}

/// A constraint's state at the optimum.
#[pyclass(module = "eom._native", eq, eq_int, frozen, skip_from_py_object)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintState {
    /// Beyond its limit.
    Violated,
    /// At its limit.
    Active,
    /// Neither.
    Inactive,
}

/// Every native enumeration answers `value`: the text the tools print for it, which the
/// Python enumerations take as their values.
macro_rules! values {
    ($($ty:ident { $($variant:ident => $text:literal),* $(,)? })*) => {$(
        #[pymethods]
        impl $ty {
            /// The name the tools print.
            #[getter]
            fn value(&self) -> &'static str {
                match self { $($ty::$variant => $text),* }
            }
        }
    )*};
}

values! {
    Direction { Destabilising => "destabilising", Stabilising => "stabilising" }
    RootKind { Oscillatory => "oscillatory", Real => "real" }
    BandClass { BodyHunting => "body hunting", TruckHunting => "truck hunting", Oscillatory => "oscillatory", Divergence => "divergence" }
    CycleKind { Onset => "onset", End => "end" }
    Bound { Lower => "lower", Upper => "upper" }
    ConstraintState { Violated => "violated", Active => "active", Inactive => "inactive" }
}

impl From<Class> for BandClass {
    fn from(c: Class) -> BandClass {
        match c {
            Class::BodyHunting => BandClass::BodyHunting,
            Class::TruckHunting => BandClass::TruckHunting,
            Class::Oscillatory => BandClass::Oscillatory,
            Class::Divergence => BandClass::Divergence,
        }
    }
}

impl From<optimize::Bound> for Bound {
    fn from(b: optimize::Bound) -> Bound {
        match b {
            optimize::Bound::Lower => Bound::Lower,
            optimize::Bound::Upper => Bound::Upper,
        }
    }
}

impl ConstraintState {
    /// The state of [`optimize::constraint_state`].
    pub fn of(limit: f64, value: f64, violation: f64) -> ConstraintState {
        match optimize::constraint_state(limit, value, violation) {
            Some("violated") => ConstraintState::Violated,
            Some(_) => ConstraintState::Active,
            None => ConstraintState::Inactive,
        }
    }
}

/// A damped mode.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Mode {
    pub eigenvalue: Complex<f64>,
    pub frequency_hz: f64,
    pub damped_frequency_hz: f64,
    pub damping_ratio: f64,
    pub label: String,
}

impl From<&modes::DampedMode> for Mode {
    fn from(d: &modes::DampedMode) -> Mode {
        Mode {
            eigenvalue: d.eigenvalue,
            frequency_hz: d.frequency_hz,
            damped_frequency_hz: d.damped_frequency_hz,
            damping_ratio: d.damping_ratio,
            label: d.label.describe(),
        }
    }
}

/// A root crossing the imaginary axis.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Crossing {
    pub speed: f64,
    pub direction: Direction,
    pub kind: RootKind,
    pub eigenvalue: Complex<f64>,
    pub frequency_hz: f64,
    pub body_share: f64,
    pub label: String,
}

impl From<&bands::Crossing> for Crossing {
    fn from(c: &bands::Crossing) -> Crossing {
        Crossing {
            speed: c.speed,
            direction: match c.direction {
                Dir::Destabilising => Direction::Destabilising,
                Dir::Stabilising => Direction::Stabilising,
            },
            kind: match c.kind {
                Kind::Oscillatory => RootKind::Oscillatory,
                Kind::Real => RootKind::Real,
            },
            eigenvalue: c.eigenvalue,
            frequency_hz: c.frequency_hz,
            body_share: c.body_share,
            label: c.label.describe(),
        }
    }
}

/// An unstable band (`to` None: it does not close in the scan).
#[pyclass(module = "eom._native", frozen, get_all, skip_from_py_object)]
#[derive(Debug, Clone)]
pub struct Band {
    pub start: f64,
    pub to: Option<f64>,
    pub cls: BandClass,
    pub frequency_hz: f64,
}

impl Band {
    /// The bands of `map`, a band open at the lowest speed starting at `v_min`.
    pub fn all(map: &bands::StabilityMap, v_min: f64) -> Vec<Band> {
        map.bands
            .iter()
            .map(|b| Band { start: b.from(v_min), to: b.to(), cls: b.class.into(), frequency_hz: b.mode.frequency_hz })
            .collect()
    }
}

/// A speed scan.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct StabilityMap {
    pub bands: Vec<Py<Band>>,
    pub crossings: Vec<Py<Crossing>>,
    pub speeds: Py<PyArray1<f64>>,
    pub growth: Py<PyArray1<f64>>,
}

/// A band where an oscillation of the stated amplitude grows.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct QuasiBand {
    pub start: Option<f64>,
    pub to: Option<f64>,
    pub frequency_hz: f64,
    pub locked: Vec<String>,
}

/// A mode that could not be followed: at which speed (and amplitude), and why.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Unresolved {
    pub amplitude: f64,
    pub speed: f64,
    pub why: String,
}

/// The quasi-linear scan at one amplitude.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct QuasiMap {
    pub amplitude: f64,
    pub of: String,
    pub bands: Vec<Py<QuasiBand>>,
    pub speeds: Py<PyArray1<f64>>,
    pub growth: Py<PyArray1<f64>>,
    pub unresolved: Vec<Py<Unresolved>>,
}

/// A law solved with a cycle's mode: its parameter, its coordinate's amplitude in the mode
/// and its value there.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct LawInMode {
    pub parameter: String,
    pub amplitude: f64,
    pub value: f64,
}

/// One limit cycle.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct LimitCycle {
    pub branch: usize,
    pub amplitude: f64,
    pub speed: f64,
    pub frequency: f64,
    pub kind: CycleKind,
    pub stable: Option<bool>,
    pub laws_in_mode: Vec<Py<LawInMode>>,
}

/// The bifurcation diagram.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct LimitCycles {
    pub of: String,
    pub amplitudes: Vec<f64>,
    pub linear_critical: Option<f64>,
    pub cycles: Vec<Py<LimitCycle>>,
    pub unresolved: Vec<Py<Unresolved>>,
}

/// A design variable at the optimum.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct DesignVariable {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    pub base: f64,
    pub optimum: f64,
    pub d_speed: f64,
    pub at_bound: Option<Bound>,
}

/// A constraint at the base design and the optimum.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct ConstraintRow {
    pub name: String,
    pub unit: String,
    pub limit: f64,
    pub at_least: bool,
    pub base: f64,
    pub optimum: f64,
    pub state: ConstraintState,
}

/// What the optimiser found.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Optimum {
    pub objective: String,
    pub base_speed: Option<f64>,
    pub optimum_speed: Option<f64>,
    pub band: Option<BandClass>,
    pub feasible: bool,
    pub design: Vec<Py<DesignVariable>>,
    pub constraints: Vec<Py<ConstraintRow>>,
    pub evaluations: usize,
    pub params: Py<PyArray1<f64>>,
}

/// A time response.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct TimeResponse {
    pub t: Py<PyArray1<f64>>,
    pub q: Py<PyArray2<f64>>,
    pub v: Py<PyArray2<f64>>,
    pub a: Py<PyArray2<f64>>,
    pub outputs: Py<PyArray2<f64>>,
}

/// The scan every front end takes when not told otherwise ([`analysis::scan::ScanSpec::DEFAULT`]).
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct ScanDefaults {
    pub v_min: f64,
    pub v_max: f64,
    pub step: f64,
    pub tol: f64,
}

/// M, C, K, B0, B1 as numpy arrays (N×N and N×NU, or stacked S×N×N and S×N×NU).
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Matrices {
    #[pyo3(name = "M")]
    pub m: Py<PyAny>,
    #[pyo3(name = "C")]
    pub c: Py<PyAny>,
    #[pyo3(name = "K")]
    pub k: Py<PyAny>,
    #[pyo3(name = "B0")]
    pub b0: Py<PyAny>,
    #[pyo3(name = "B1")]
    pub b1: Py<PyAny>,
}

/// The undamped modes: frequencies, M-normalised shapes (one row per mode) and labels.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct UndampedModes {
    pub frequency_hz: Py<PyArray1<f64>>,
    pub shapes: Py<PyArray2<f64>>,
    pub labels: Vec<String>,
}

/// The steady load and the static deflection.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Static {
    pub load: Py<PyArray1<f64>>,
    pub deflection: Py<PyArray1<f64>>,
}

/// The friction elements.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct Friction {
    pub labels: Vec<String>,
    pub magnitude: Py<PyArray1<f64>>,
    pub dq: Py<PyArray2<f64>>,
    pub du: Py<PyArray2<f64>>,
}

/// A describing-function response: H per unit amplitude (rows × frequencies), and per
/// element (rows) and frequency whether it slips, Δ's amplitude and the force's.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct DescribingResponse {
    pub h: Py<PyAny>,
    pub slipping: Py<PyArray2<bool>>,
    pub relative_amplitude: Py<PyArray2<f64>>,
    pub force_amplitude: Py<PyArray2<f64>>,
}

/// A random track response: RMS per output, PSD per output and frequency.
#[pyclass(module = "eom._native", frozen, get_all)]
#[derive(Debug)]
pub struct TrackResponse {
    pub rms: Py<PyArray1<f64>>,
    pub psd: Py<PyArray2<f64>>,
}
