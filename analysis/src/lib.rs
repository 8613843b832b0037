//! Numeric analysis over any generated kernel (the `kernels::Model` trait): modes,
//! frequency response, track input at speed, time response, hunting stability.
//!
//! Conventions: M q̈ + C q̇ + K q = B0 u + B1 u̇; frequencies in Hz at the interface,
//! rad/s inside; complex numbers are `nalgebra::Complex<f64>`.
//!
//! The analysis knows no particular model: a [`System`] carries the names and units of
//! its coordinates and inputs, and a [`Parametric`] model (a generated kernel through
//! [`Generated`], or a model compiled at run time) assembles one from parameter values.

pub mod amplitude;
pub mod bands;
pub mod frf;
pub mod friction;
pub mod harmonic;
pub mod limit_cycle;
pub mod modes;
pub mod parallel;
mod parametric;
pub mod quasi_linear;
pub mod sensitivity;
mod set;
pub mod spectrum;
pub mod stability;
pub mod statistical;
pub mod stick_slip;
pub mod study;
pub mod time;
pub mod track;

use kernels::Model;
use nalgebra::DMatrix;
use std::fmt;

pub use friction::Friction;
pub use nalgebra::Complex;
pub use parametric::{Generated, Parametric};
pub use set::ValidSet;

/// The five matrices of a model as dense nalgebra matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// Mass, N×N.
    pub m: DMatrix<f64>,
    /// Damping, N×N.
    pub c: DMatrix<f64>,
    /// Stiffness, N×N.
    pub k: DMatrix<f64>,
    /// Input matrix of u, N×NU.
    pub b0: DMatrix<f64>,
    /// Input matrix of u̇, N×NU.
    pub b1: DMatrix<f64>,
    /// Coordinate names.
    pub coords: Vec<String>,
    /// Coordinate units (`m`, `rad`).
    pub coord_units: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Input units.
    pub input_units: Vec<String>,
}

impl System {
    /// Assembles model `M` at `p` (validate `p` first).
    pub fn of<M: Model>(p: &M::Params) -> System {
        let mut out = M::Matrices::default();
        M::assemble(p, &mut out);
        System::from_matrices::<M>(&out)
    }

    /// Kernel `M`'s dense output (from `assemble` or `assemble_derivative`) with its names.
    pub fn from_matrices<M: Model>(out: &M::Matrices) -> System {
        let (n, nu) = (M::N, M::NU);
        let sq = |a: &[f64]| DMatrix::from_row_slice(n, n, a);
        let rect = |a: &[f64]| if nu == 0 { DMatrix::zeros(n, 0) } else { DMatrix::from_row_slice(n, nu, a) };
        let owned = |names: &[&str]| names.iter().map(|s| s.to_string()).collect();
        System {
            m: sq(M::m(out)),
            c: sq(M::c(out)),
            k: sq(M::k(out)),
            b0: rect(M::b0(out)),
            b1: rect(M::b1(out)),
            coords: owned(M::COORDS),
            coord_units: owned(M::COORD_UNITS),
            inputs: owned(M::INPUTS),
            input_units: owned(M::INPUT_UNITS),
        }
    }

    /// Number of coordinates.
    pub fn n(&self) -> usize {
        self.m.nrows()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b0.ncols()
    }

    /// Index of a coordinate by name.
    pub fn coord(&self, name: &str) -> Result<usize, AnalysisError> {
        self.coords.iter().position(|c| *c == name).ok_or_else(|| AnalysisError::UnknownName { kind: "coordinate", name: name.into() })
    }

    /// Index of an input by name.
    pub fn input(&self, name: &str) -> Result<usize, AnalysisError> {
        self.inputs.iter().position(|c| *c == name).ok_or_else(|| AnalysisError::UnknownName { kind: "input", name: name.into() })
    }

    /// Inputs an eigen-solver can work on: every entry finite and normal (or zero), and M
    /// symmetric positive definite with a reciprocal condition number λmin/λmax of at least
    /// [`MIN_MASS_RCOND`]. nalgebra's eigen-solvers do not return on NaN or infinite
    /// input, and a subnormal mass (5e-324) makes M⁻¹K infinite; a nearly singular M
    /// (one mass 1e-12 of the others) turns most modes into numerical noise.
    pub fn check(&self) -> Result<(), AnalysisError> {
        self.check_entries()?;
        self.check_mass()
    }

    /// [`System::check`], kept in the type: a [`Checked`] system is not checked again.
    pub fn checked(self) -> Result<Checked, AnalysisError> {
        self.check()?;
        Ok(Checked(self))
    }

    /// The first-order state matrix A of ẋ = A x, x = (q, q̇), with C and K as given,
    /// after [`System::check`]; an overflowing entry of A is an error.
    pub fn state_matrix(&self) -> Result<DMatrix<f64>, AnalysisError> {
        self.check()?;
        state_matrix(self)
    }

    /// [`Checked::state_eigenvalues`] after [`System::check`].
    pub fn state_eigenvalues(&self) -> Result<Vec<Complex<f64>>, AnalysisError> {
        self.check()?;
        spectrum::state_eigenvalues(self)
    }

    /// The static deflection under a steady load Q0: the solution of K q = Q0 (after
    /// [`System::check`]). A K that is singular (a free rigid-body motion, which no steady
    /// load can hold) is an error.
    pub fn static_deflection(&self, load: &[f64]) -> Result<nalgebra::DVector<f64>, AnalysisError> {
        self.check()?;
        static_deflection(self, load)
    }

    /// Every entry of the five matrices finite and normal (or zero): O(N²), cheap.
    pub fn check_entries(&self) -> Result<(), AnalysisError> {
        for (name, a) in [("M", &self.m), ("C", &self.c), ("K", &self.k), ("B0", &self.b0), ("B1", &self.b1)] {
            for i in 0..a.nrows() {
                for j in 0..a.ncols() {
                    let v = a[(i, j)];
                    if !v.is_finite() || (v != 0.0 && !v.is_normal()) {
                        let col = if name.starts_with('B') { &self.inputs[j] } else { &self.coords[j] };
                        return Err(AnalysisError::BadEntry { matrix: name, row: self.coords[i].clone(), col: col.clone(), value: v });
                    }
                }
            }
        }
        Ok(())
    }

    /// M symmetric positive definite and not nearly singular (an eigenvalue solve of M:
    /// call it once per M, not once per speed). Its entries must be finite
    /// ([`System::check_entries`]) first.
    pub fn check_mass(&self) -> Result<(), AnalysisError> {
        let eig = self.m.clone().symmetric_eigenvalues();
        let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &l| (lo.min(l), hi.max(l.abs())));
        // A λmin at rounding level of λmax (either sign) is a conditioning problem (masses
        // 1e300 and 1e-300), a clearly negative one an indefinite M.
        if lo.is_nan() || hi <= 0.0 || lo < -MIN_MASS_RCOND * hi {
            return Err(AnalysisError::MassNotPositiveDefinite);
        }
        if lo / hi < MIN_MASS_RCOND {
            return Err(AnalysisError::IllConditionedMass { rcond: lo / hi });
        }
        Ok(())
    }
}

/// A [`System`] that has passed [`System::check`]: finite, normal entries and a well
/// conditioned positive definite M. Every analysis that needs the check accepts one
/// ([`Checkable`]) and does not check it again, so a system is checked once however many
/// analyses run on it, and a speed scan checks M once when M does not depend on the
/// speed ([`stability::SpeedFamily`]). It reads as the system it holds (`Deref`).
#[derive(Debug, Clone, PartialEq)]
pub struct Checked(System);

impl std::ops::Deref for Checked {
    type Target = System;
    fn deref(&self) -> &System {
        &self.0
    }
}

impl Checked {
    /// A system whose entries were checked here and whose M is known to be the M of a
    /// system that passed [`System::check_mass`]: for a scan over a parameter M does not
    /// depend on.
    pub(crate) fn with_known_mass(sys: System) -> Result<Checked, AnalysisError> {
        sys.check_entries()?;
        Ok(Checked(sys))
    }

    /// The system itself.
    pub fn into_inner(self) -> System {
        self.0
    }

    /// [`System::state_matrix`] without checking again.
    pub fn state_matrix(&self) -> Result<DMatrix<f64>, AnalysisError> {
        state_matrix(self)
    }

    /// The 2N eigenvalues of the state matrix, solved block by block where the model
    /// decouples ([`spectrum::blocks`]): the roots of [`Checked::state_matrix`] for less work.
    pub fn state_eigenvalues(&self) -> Result<Vec<Complex<f64>>, AnalysisError> {
        spectrum::state_eigenvalues(self)
    }

    /// [`System::static_deflection`] without checking again.
    pub fn static_deflection(&self, load: &[f64]) -> Result<nalgebra::DVector<f64>, AnalysisError> {
        static_deflection(self, load)
    }
}

/// What an analysis that needs [`System::check`] runs on: a plain [`System`], checked on
/// the call, or a [`Checked`] one, as it is.
pub trait Checkable {
    /// The system, checked.
    fn ensure_checked(&self) -> Result<&System, AnalysisError>;
}

impl Checkable for System {
    fn ensure_checked(&self) -> Result<&System, AnalysisError> {
        self.check()?;
        Ok(self)
    }
}

impl Checkable for Checked {
    fn ensure_checked(&self) -> Result<&System, AnalysisError> {
        Ok(&self.0)
    }
}

/// A of ẋ = A x for a checked system.
fn state_matrix(sys: &System) -> Result<DMatrix<f64>, AnalysisError> {
    state_matrix_of(&sys.m, &sys.c, &sys.k)
}

/// A of ẋ = A x for the matrices `m` (checked positive definite), `c` and `k`.
fn state_matrix_of(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = m.nrows();
    let minv = m.clone().cholesky().ok_or(AnalysisError::MassNotPositiveDefinite)?.inverse();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * c));
    if a.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::BadArgument("the state matrix M⁻¹K, M⁻¹C overflows for these parameters".into()));
    }
    Ok(a)
}

/// A frequency for a message: 4 decimals in the everyday range, else scientific
/// (never the 23 digits `{}` gives 7.66e22).
fn hz(f: f64) -> String {
    if f == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&f.abs()) {
        let s = format!("{f:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{f:.4e}")
    }
}

/// K q = Q0 for a checked system.
fn static_deflection(sys: &System, load: &[f64]) -> Result<nalgebra::DVector<f64>, AnalysisError> {
    if load.len() != sys.n() || load.iter().any(|x| !x.is_finite()) {
        return Err(AnalysisError::BadArgument(format!("a load of {} finite values is needed, got {load:?}", sys.n())));
    }
    let q = sys.k.clone().lu().solve(&nalgebra::DVector::from_column_slice(load));
    match q {
        Some(q) if q.iter().all(|x| x.is_finite()) => Ok(q),
        Some(_) => Err(AnalysisError::Overflow("the static deflection K⁻¹Q0".into())),
        None => Err(AnalysisError::SingularStiffness),
    }
}

/// The output matrices of a model's `output` statements: y = C_q q + C_v q̇ + C_a q̈ + D u,
/// q̈ that of the equations of motion (accelerations of points, of spring ends …).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outputs {
    /// Output names.
    pub names: Vec<String>,
    /// Their units (SI).
    pub units: Vec<String>,
    /// C_q, NY×N.
    pub cq: DMatrix<f64>,
    /// C_v, NY×N.
    pub cv: DMatrix<f64>,
    /// C_a, NY×N.
    pub ca: DMatrix<f64>,
    /// D, NY×NU.
    pub d: DMatrix<f64>,
}

impl Outputs {
    /// Index of an output by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

/// Refuses a list of names that gives one twice: a coordinate named twice as a body
/// coordinate would count its energy share twice, a variable named twice would be two
/// optima of one parameter. `what` names the list in the message (`--body`, `vars`).
pub fn distinct<S: AsRef<str>>(what: &str, names: &[S]) -> Result<(), AnalysisError> {
    for (i, a) in names.iter().enumerate() {
        if names[..i].iter().any(|b| b.as_ref() == a.as_ref()) {
            return Err(AnalysisError::BadArgument(format!("{what}: `{}` is given twice; name each once", a.as_ref())));
        }
    }
    Ok(())
}

/// Smallest accepted λmin/λmax of M in [`System::check`].
pub const MIN_MASS_RCOND: f64 = 1e-12;

/// Why an analysis could not be done.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalysisError {
    /// M is not symmetric positive definite.
    MassNotPositiveDefinite,
    /// M is positive definite but so badly conditioned that its modes are noise.
    IllConditionedMass { rcond: f64 },
    /// An entry of the matrices is NaN, infinite or subnormal.
    BadEntry { matrix: &'static str, row: String, col: String, value: f64 },
    /// Z(jω) is singular at this frequency (e.g. a rigid-body mode at ω = 0).
    Singular { frequency_hz: f64 },
    /// A computation left f64's range (what overflowed), which is not a singularity.
    Overflow(String),
    /// K is singular: a motion without stiffness has no unique static deflection.
    SingularStiffness,
    /// A coordinate or input name that the model does not have.
    UnknownName { kind: &'static str, name: String },
    /// A bad argument (range, count, speed …).
    BadArgument(String),
    /// The model rejected the parameter values (its `validate`).
    InvalidParams(String),
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::MassNotPositiveDefinite => write!(f, "the mass matrix is not positive definite"),
            AnalysisError::IllConditionedMass { rcond } => write!(
                f,
                "the mass matrix is nearly singular (λmin/λmax = {rcond:.3e} < {MIN_MASS_RCOND:e}): check for a mass or inertia that is tiny next to the others"
            ),
            AnalysisError::BadEntry { matrix, row, col, value } => {
                write!(f, "{matrix}[{row}, {col}] = {value:e} is not a finite, normal number: check the parameters that enter it")
            }
            AnalysisError::Singular { frequency_hz } => write!(f, "Z(jω) is singular at {} Hz", hz(*frequency_hz)),
            AnalysisError::SingularStiffness => write!(
                f,
                "K is singular for these parameters: a motion without stiffness (free, or a rigid-body mode) has no unique static deflection; hold it with a spring, or compute modes or a time response instead"
            ),
            AnalysisError::Overflow(what) => {
                write!(f, "{what} overflows for these parameters (a value beyond f64): check the parameters' magnitudes and units")
            }
            AnalysisError::UnknownName { kind, name } => write!(f, "unknown {kind} `{name}`"),
            AnalysisError::BadArgument(s) | AnalysisError::InvalidParams(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for AnalysisError {}
