//! The matrices of a model at one parameter set ([`System`]), the check an eigen-solver
//! needs before it runs ([`System::check`], kept in the type as [`Checked`]), and what
//! follows directly from the matrices: the state matrix and the static deflection.

use crate::error::{AnalysisError, MIN_MASS_RCOND};
use kernels::Model;
use nalgebra::DMatrix;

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

/// K q = Q0 for a checked system.
fn static_deflection(sys: &System, load: &[f64]) -> Result<nalgebra::DVector<f64>, AnalysisError> {
    if load.len() != sys.n() || load.iter().any(|x| !x.is_finite()) {
        return Err(AnalysisError::WrongLength(format!("a load of {} finite values is needed, got {load:?}", sys.n())));
    }
    if let Some(motion) = free_motion(sys) {
        return Err(AnalysisError::SingularStiffness { motion });
    }
    let q = sys.k.clone().lu().solve(&nalgebra::DVector::from_column_slice(load));
    match q {
        Some(q) if q.iter().all(|x| x.is_finite()) => Ok(q),
        Some(_) => Err(AnalysisError::Overflow("the static deflection K⁻¹Q0".into())),
        None => Err(AnalysisError::SingularStiffness { motion: "a combination of the coordinates".into() }),
    }
}

/// K's smallest singular value below this share of its largest: singular.
const SINGULAR_K: f64 = 1e-12;

/// The motion K does not resist, if any (its right singular vector of the smallest singular
/// value, where that is at rounding level of the largest), its coordinates of more than a
/// thousandth of the largest written out in their order, the largest scaled to 1.
fn free_motion(sys: &System) -> Option<String> {
    let n = sys.n();
    if n == 0 {
        return None;
    }
    let svd = sys.k.clone().svd(false, true);
    let (k, smallest) = svd.singular_values.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))?;
    if *smallest > SINGULAR_K * svd.singular_values.amax() {
        return None;
    }
    let v = svd.v_t.as_ref()?.row(k).transpose();
    let big = v.amax();
    let parts: Vec<(usize, f64)> = (0..n).map(|i| (i, v[i] / big)).filter(|(_, c)| c.abs() > 1e-3).collect();
    let sign = if parts.first().is_some_and(|p| p.1 < 0.0) { -1.0 } else { 1.0 };
    Some(
        parts
            .iter()
            .enumerate()
            .map(|(j, (i, c))| {
                let c = c * sign;
                let name = &sys.coords[*i];
                let magnitude = if (c.abs() - 1.0).abs() < 1e-9 { name.clone() } else { format!("{:.4}·{name}", c.abs()) };
                match (j, c < 0.0) {
                    (0, _) => magnitude,
                    (_, true) => format!("− {magnitude}"),
                    (_, false) => format!("+ {magnitude}"),
                }
            })
            .collect::<Vec<_>>()
            .join(" "),
    )
}
