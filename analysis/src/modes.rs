//! Modes: undamped natural frequencies and M-normalised shapes (Cholesky of M, then a
//! symmetric eigenproblem), and damped eigenvalues of the 2N state matrix with frequency,
//! damping ratio and shape; every mode is labelled by its dominant coordinates.

use super::{AnalysisError, Checkable, Complex, System};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Coordinates carrying a mode's kinetic energy, largest share first (shares ≥ 5 %).
/// A tool that knows its model names the mode from these and the shape (the freight
/// car's tool says "lower sway"); the analysis only says "rigid body".
#[derive(Debug, Clone, PartialEq)]
pub struct ModeLabel {
    /// "rigid body" for a root at rounding level, else "".
    pub name: String,
    /// `(coordinate, share of the kinetic energy)`.
    pub dominant: Vec<(String, f64)>,
}

impl ModeLabel {
    /// `y_c 61%, theta_f 19%, theta_a 18%`, after the name if there is one.
    pub fn describe(&self) -> String {
        let coords: Vec<String> = self.dominant.iter().map(|(c, s)| format!("{c} {:.0}%", 100.0 * s)).collect();
        if self.name.is_empty() { coords.join(", ") } else { format!("{}: {}", self.name, coords.join(", ")) }
    }
}

/// An undamped natural mode.
#[derive(Debug, Clone)]
pub struct UndampedMode {
    /// Natural frequency, Hz (negative for a negative stiffness eigenvalue: unstable).
    pub frequency_hz: f64,
    /// Shape with φᵀMφ = 1.
    pub shape: DVector<f64>,
    /// Dominant coordinates.
    pub label: ModeLabel,
}

/// A damped mode (one of each complex-conjugate pair, or a real root).
#[derive(Debug, Clone)]
pub struct DampedMode {
    /// Eigenvalue λ of the state matrix (imaginary part ≥ 0).
    pub eigenvalue: Complex<f64>,
    /// |λ| / 2π, Hz.
    pub frequency_hz: f64,
    /// Im λ / 2π, Hz.
    pub damped_frequency_hz: f64,
    /// −Re λ / |λ|.
    pub damping_ratio: f64,
    /// Coordinate part of the eigenvector, scaled to unit kinetic norm.
    pub shape: DVector<Complex<f64>>,
    /// Dominant coordinates.
    pub label: ModeLabel,
}

/// Each coordinate's share of the kinetic energy x̄ᵢ (M x)ᵢ of a shape (sums to 1).
pub fn shares(sys: &System, x: &DVector<Complex<f64>>) -> Vec<f64> {
    let mx = sys.m.map(|v| Complex::new(v, 0.0)) * x;
    let e: Vec<f64> = x.iter().zip(mx.iter()).map(|(a, b)| (a.conj() * b).re.max(0.0)).collect();
    let total: f64 = e.iter().sum();
    if total > 0.0 { e.iter().map(|v| v / total).collect() } else { vec![0.0; e.len()] }
}

fn label(sys: &System, x: &DVector<Complex<f64>>) -> ModeLabel {
    let s = shares(sys, x);
    let mut dominant: Vec<(String, f64)> = sys.coords.iter().cloned().zip(s.iter().copied()).filter(|(_, v)| *v >= 0.05).collect();
    // Largest first; shares equal to 1e-9 (a symmetric pitch: 50 % and 50 %, equal but
    // for rounding) keep the coordinates' order, so rounding does not reorder the label.
    dominant.sort_by_key(|(_, v)| std::cmp::Reverse((v * 1e9).round() as i64));
    ModeLabel { name: String::new(), dominant }
}

/// Undamped modes, lowest first.
pub fn undamped(sys: &impl Checkable) -> Result<Vec<UndampedMode>, AnalysisError> {
    let sys = sys.ensure_checked()?;
    let chol = sys.m.clone().cholesky().ok_or(AnalysisError::MassNotPositiveDefinite)?;
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or(AnalysisError::MassNotPositiveDefinite)?;
    let a = &linv * &sys.k * linv.transpose();
    let a = (&a + a.transpose()) * 0.5; // exact symmetry against rounding
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let lt_inv = linv.transpose();
    let scale = eig.eigenvalues.iter().map(|l| l.abs()).fold(0.0, f64::max);
    Ok(order
        .into_iter()
        .map(|i| {
            let lam = eig.eigenvalues[i];
            // ω² at rounding level of the largest: a rigid-body mode.
            let rigid = lam.abs() <= RIGID_OMEGA2_TOL * scale;
            let lam = if rigid { 0.0 } else { lam };
            let shape: DVector<f64> = &lt_inv * eig.eigenvectors.column(i);
            let x = shape.map(|v| Complex::new(v, 0.0));
            let label = if rigid { rigid_label(sys, &x) } else { label(sys, &x) };
            UndampedMode { frequency_hz: lam.signum() * lam.abs().sqrt() / (2.0 * std::f64::consts::PI), label, shape }
        })
        .collect())
}

/// A null vector of Z(λ) = λ²M + λC + K by two steps of shifted inverse iteration.
fn shape_at(sys: &System, lam: Complex<f64>) -> DVector<Complex<f64>> {
    let n = sys.n();
    let shift = lam + Complex::new(1e-9 * lam.norm().max(1.0), 1e-9 * lam.norm().max(1.0));
    let z = DMatrix::from_fn(n, n, |i, j| shift * shift * sys.m[(i, j)] + shift * sys.c[(i, j)] + Complex::new(sys.k[(i, j)], 0.0));
    let lu = z.lu();
    let mut x = DVector::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.05 * i as f64));
    for _ in 0..2 {
        if let Some(y) = lu.solve(&x) {
            let norm = y.norm();
            if norm > 0.0 && norm.is_finite() {
                x = y / Complex::new(norm, 0.0);
            }
        }
    }
    // Unit kinetic norm, largest component real and positive.
    let mx = sys.m.map(|v| Complex::new(v, 0.0)) * &x;
    let kin = x.dotc(&mx).re.max(f64::MIN_POSITIVE).sqrt();
    let big = x.iter().copied().max_by(|a, b| a.norm().total_cmp(&b.norm())).unwrap_or(Complex::new(1.0, 0.0));
    let phase = if big.norm() > 0.0 { big.conj() / big.norm() } else { Complex::new(1.0, 0.0) };
    x.map(|v| v * phase / kin)
}

/// Damped modes: eigenvalues of the state matrix with Im λ ≥ 0, by increasing |λ|.
pub fn damped(sys: &impl Checkable) -> Result<Vec<DampedMode>, AnalysisError> {
    let sys = sys.ensure_checked()?;
    let mut ev: Vec<Complex<f64>> =
        super::spectrum::state_eigenvalues(sys)?.into_iter().filter(|l| l.im >= -1e-12 * l.norm().max(1.0)).collect();
    ev.sort_by(|x, y| x.norm().total_cmp(&y.norm()).then(x.im.total_cmp(&y.im)));
    let scale = root_scale(&ev);
    Ok(ev
        .into_iter()
        .map(|lam| {
            // Roots at rounding level of the largest are the zero roots of rigid-body motion.
            if is_rigid(lam, scale) {
                let m = mode_of(sys, Complex::new(0.0, 0.0));
                DampedMode { label: rigid_label(sys, &m.shape), ..m }
            } else {
                mode_of(sys, Complex::new(lam.re, lam.im.max(0.0)))
            }
        })
        .collect())
}

/// The least damping ratio of the damped modes of `sys` that are not rigid-body roots,
/// from the eigenvalues alone (None: every root is rigid). The same number, bit for bit,
/// as the least `damping_ratio` of [`damped`]'s modes not labelled "rigid body", without
/// their shapes and labels (a Monte Carlo's per-set quantity).
pub fn least_damping(sys: &impl Checkable) -> Result<Option<f64>, AnalysisError> {
    let sys = sys.ensure_checked()?;
    let ev: Vec<Complex<f64>> =
        super::spectrum::state_eigenvalues(sys)?.into_iter().filter(|l| l.im >= -1e-12 * l.norm().max(1.0)).collect();
    let scale = root_scale(&ev);
    Ok(ev
        .into_iter()
        .filter(|&lam| !is_rigid(lam, scale))
        .map(|lam| {
            let r = Complex::new(lam.re, lam.im.max(0.0)).norm();
            if r > 0.0 { -lam.re / r } else { 0.0 }
        })
        .fold(None, |acc: Option<f64>, z| Some(acc.map_or(z, |a| a.min(z)))))
}

/// The damped mode of one eigenvalue λ of `sys` (already computed, Im λ ≥ 0): its shape
/// by inverse iteration, frequency, damping ratio and label, without another eigenproblem.
pub fn mode_of(sys: &System, lam: Complex<f64>) -> DampedMode {
    let shape = shape_at(sys, lam);
    let r = lam.norm();
    DampedMode {
        eigenvalue: lam,
        frequency_hz: r / (2.0 * std::f64::consts::PI),
        damped_frequency_hz: lam.im / (2.0 * std::f64::consts::PI),
        damping_ratio: if r > 0.0 { -lam.re / r } else { 0.0 },
        label: label(sys, &shape),
        shape,
    }
}

/// The size of the largest root, the scale of every rounding-level test on roots.
pub fn root_scale(ev: &[Complex<f64>]) -> f64 {
    ev.iter().map(|l| l.norm()).fold(0.0, f64::max)
}

/// Relative size below which a state eigenvalue λ is a rigid-body zero.
const RIGID_TOL: f64 = 1e-7;

/// Is λ a rigid-body zero root, i.e. at rounding level of the largest root `scale`?
pub fn is_rigid(lam: Complex<f64>, scale: f64) -> bool {
    lam.norm() <= RIGID_TOL * scale
}
/// Relative size below which an undamped ω² is a rigid-body zero.
const RIGID_OMEGA2_TOL: f64 = 1e-10;

fn rigid_label(sys: &System, x: &DVector<Complex<f64>>) -> ModeLabel {
    ModeLabel { name: "rigid body".into(), ..label(sys, x) }
}
