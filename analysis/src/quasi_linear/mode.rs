//! What the quasi-linear analysis computes and where it linearises: a consistent mode
//! ([`QuasiMode`]) and the amplitude of a reference combination ([`AtAmplitude`]).

use crate::Complex;
use nalgebra::DVector;

/// A mode of the harmonically linearised system, consistent with its own dampers.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiMode {
    /// Its eigenvalue, Im λ > 0.
    pub eigenvalue: Complex<f64>,
    /// Coordinate shape, scaled so that the reference's amplitude is the stated one.
    pub shape: DVector<Complex<f64>>,
    /// Each friction element's equivalent damper.
    pub damping: Vec<f64>,
    /// Each element's relative amplitude X_e in this mode, m or rad.
    pub amplitude: Vec<f64>,
    /// Each element locked (its describing damper beyond the lock).
    pub locked: Vec<bool>,
    /// Each element's lock: its damper is c_f/(1 + (c_f/lock)⁴)^¼, c_f = 4F/(πωX).
    pub lock: Vec<f64>,
    /// Each law solved in the balance ([`QuasiLinear::with_laws`]): its parameter's value
    /// in this mode.
    pub laws: Vec<f64>,
}

impl QuasiMode {
    /// Its frequency Im λ / 2π, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.eigenvalue.im / (2.0 * std::f64::consts::PI)
    }
}

/// Where an analysis linearises friction: at `amplitude` of the combination `reference·q`,
/// each of `laws` at its table's value there.
#[derive(Debug, Clone, PartialEq)]
pub struct AtAmplitude {
    /// One weight per coordinate.
    pub reference: DVector<f64>,
    /// m or rad, > 0.
    pub amplitude: f64,
    /// The set's amplitude-dependent parameters.
    pub laws: Vec<crate::amplitude::AmplitudeLaw>,
}

/// The reference combination of one coordinate: weight 1 on coordinate `k` of `n`.
pub fn one_coordinate(n: usize, k: usize) -> DVector<f64> {
    DVector::from_fn(n, |i, _| if i == k { 1.0 } else { 0.0 })
}

/// The state (φ, λ) as 2N + 2 reals: Re φ, Im φ, σ, ω.
pub(super) fn pack(shape: &DVector<Complex<f64>>, lam: Complex<f64>) -> DVector<f64> {
    let n = shape.len();
    DVector::from_fn(2 * n + 2, |i, _| match i {
        i if i < n => shape[i].re,
        i if i < 2 * n => shape[i - n].im,
        i if i == 2 * n => lam.re,
        _ => lam.im,
    })
}

pub(super) fn unpack(z: &DVector<f64>) -> (DVector<Complex<f64>>, Complex<f64>) {
    let n = (z.len() - 2) / 2;
    (DVector::from_fn(n, |i, _| Complex::new(z[i], z[n + i])), Complex::new(z[2 * n], z[2 * n + 1]))
}

/// Σ w_i·x_i of real weights and a complex vector.
pub(super) fn along(w: &DVector<f64>, x: &DVector<Complex<f64>>) -> Complex<f64> {
    w.iter().zip(x.iter()).map(|(a, b)| b * *a).sum()
}
