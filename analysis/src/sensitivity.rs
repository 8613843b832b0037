//! Derivatives of what the analysis computes with respect to the model's parameters,
//! built on the exact derivative matrices every kernel generates
//! ([`Parametric::derivative_unchecked`]): eigenvalues (left and right null vectors of
//! Z(λ) = λ²M + λC + K), the speeds at which roots cross the imaginary axis (implicit
//! function theorem on Re λ(V, p) = 0), frequency-response magnitudes, and RMS
//! responses to a track class. Each is one linear solve per parameter, not a repeated
//! analysis: the point of exact sensitivities for an optimizer.

use super::stability::SpeedFamily;
use super::track::{self, Output, TrackClass, Wheel};
use super::{AnalysisError, Checkable, Complex, Parametric, System};
use nalgebra::{DMatrix, DVector};

type C = Complex<f64>;

fn complex(a: &DMatrix<f64>) -> DMatrix<C> {
    a.map(|v| C::new(v, 0.0))
}

/// Z(λ) = λ²M + λC + K.
fn z_of(sys: &System, lam: C) -> DMatrix<C> {
    complex(&sys.m) * (lam * lam) + complex(&sys.c) * lam + complex(&sys.k)
}

/// A null vector of `z` (nearly singular) by inverse iteration with a tiny shift of the
/// diagonal: three steps make the error (shift/gap)³.
fn null_vector(z: &DMatrix<C>) -> Result<DVector<C>, AnalysisError> {
    let n = z.nrows();
    let mut x = DVector::from_fn(n, |i, _| C::new(1.0 + 0.37 * i as f64, 0.21 * i as f64 - 0.5));
    let scale = z.iter().map(|v| v.norm()).fold(0.0, f64::max);
    if scale == 0.0 {
        // Z(λ) vanishes (one coordinate exactly at its root): every vector is null.
        let norm = x.norm();
        return Ok(x / C::new(norm, 0.0));
    }
    let shifted = z + DMatrix::<C>::identity(n, n) * C::new(1e-10 * scale, 1e-10 * scale);
    let lu = shifted.lu();
    for _ in 0..3 {
        let y = lu.solve(&x).ok_or_else(|| AnalysisError::SingularSystem("Z(λ) could not be factorised for the eigenvector".into()))?;
        let norm = y.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(AnalysisError::NoConvergence("the eigenvector iteration did not converge".into()));
        }
        x = y / C::new(norm, 0.0);
    }
    Ok(x)
}

/// Right and left null vectors of Z(λ): Z x = 0 and yᵀ Z = 0 (transpose, not conjugate).
pub fn null_vectors(sys: &System, lam: C) -> Result<(DVector<C>, DVector<C>), AnalysisError> {
    let z = z_of(sys, lam);
    Ok((null_vector(&z)?, null_vector(&z.transpose())?))
}

/// dλ/dp = −yᵀ(λ² ∂M + λ ∂C + ∂K) x / yᵀ(2λM + C) x for the derivative matrices `d`
/// of one parameter, at a simple eigenvalue `lam` of `sys` with null vectors `(x, y)`.
pub fn eigenvalue_derivative(sys: &System, lam: C, (x, y): (&DVector<C>, &DVector<C>), d: &System) -> Result<C, AnalysisError> {
    let num = y.transpose() * (z_of(d, lam) * x);
    let den = y.transpose() * ((complex(&sys.m) * (lam * 2.0) + complex(&sys.c)) * x);
    let (num, den) = (num[(0, 0)], den[(0, 0)]);
    if den.norm() <= 1e-14 * (y.norm() * x.norm() * (sys.m.norm() * lam.norm() + sys.c.norm())).max(f64::MIN_POSITIVE) {
        return Err(AnalysisError::Degenerate(format!("λ = {lam} is a multiple (defective) eigenvalue: its derivative is not defined")));
    }
    Ok(-num / den)
}

/// dλ/dp of the eigenvalue `lam` of `model` at `values` for each parameter index in `params`.
pub fn eigenvalue_gradient(model: &dyn Parametric, values: &[f64], lam: C, params: &[usize]) -> Result<Vec<C>, AnalysisError> {
    let sys = model.system(values)?.checked()?;
    gradient_at(model, values, &sys, lam, params)
}

/// [`eigenvalue_gradient`] for matrices `sys` already assembled and checked at `values`,
/// e.g. by a speed scan that validated its set once.
pub fn gradient_at(
    model: &dyn Parametric,
    values: &[f64],
    sys: &impl Checkable,
    lam: C,
    params: &[usize],
) -> Result<Vec<C>, AnalysisError> {
    let sys = sys.ensure_checked()?;
    let (x, y) = null_vectors(sys, lam)?;
    params.iter().map(|&k| eigenvalue_derivative(sys, lam, (&x, &y), &model.derivative_unchecked(values, k))).collect()
}

/// dV*/dp of a crossing speed V* (a band's onset or end, with its root `lam` on the
/// axis) for each parameter in `params`: Re λ(V*, p) = 0 gives
/// dV*/dp = −Re(∂λ/∂p) / Re(∂λ/∂V), with ∂λ/∂V the derivative with respect to the speed
/// parameter itself (exact too). An error when the root touches the axis without
/// crossing it (Re ∂λ/∂V = 0).
pub fn crossing_gradient(f: &SpeedFamily<'_>, (speed, lam): (f64, C), params: &[usize]) -> Result<Vec<f64>, AnalysisError> {
    let values = f.values_at(speed);
    let sys = f.checked_at(speed)?;
    let mut all = vec![f.speed_index()];
    all.extend_from_slice(params);
    let d = gradient_at(f.model(), &values, &sys, lam, &all)?;
    let dv = d[0].re;
    if dv.abs() <= f64::EPSILON * lam.norm().max(1.0) {
        return Err(AnalysisError::Degenerate(format!("the root at {speed} m/s touches the axis without crossing it")));
    }
    Ok(d[1..].iter().map(|x| -x.re / dv).collect())
}

/// H(jω) = Z(jω)⁻¹(B0 + jωB1) and its derivative dH = Z⁻¹(∂B − ∂Z H) for the derivative
/// matrices `d` of one parameter (N × NU each).
pub fn frf_derivative(sys: &System, d: &System, omega: f64) -> Result<(DMatrix<C>, DMatrix<C>), AnalysisError> {
    let (h, mut dh) = frf_derivatives(sys, std::slice::from_ref(d), omega)?;
    Ok((h, dh.remove(0)))
}

/// H(jω) and dH for the derivative matrices of several parameters, with one
/// factorisation of Z(jω).
pub fn frf_derivatives(sys: &System, ds: &[System], omega: f64) -> Result<(DMatrix<C>, Vec<DMatrix<C>>), AnalysisError> {
    let jw = C::new(0.0, omega);
    let lu = z_of(sys, jw).lu();
    let singular = || AnalysisError::Singular { frequency_hz: omega / (2.0 * std::f64::consts::PI) };
    let h = lu.solve(&(complex(&sys.b0) + complex(&sys.b1) * jw)).ok_or_else(singular)?;
    let dh = ds
        .iter()
        .map(|d| lu.solve(&(complex(&d.b0) + complex(&d.b1) * jw - z_of(d, jw) * &h)).ok_or_else(singular))
        .collect::<Result<_, _>>()?;
    Ok((h, dh))
}

/// d|H(coordinate i, input j)|/dp at ω = Re(conj(H) dH) / |H| for each parameter in `params`.
pub fn frf_magnitude_gradient(
    model: &dyn Parametric,
    values: &[f64],
    (i, j): (usize, usize),
    omega: f64,
    params: &[usize],
) -> Result<Vec<f64>, AnalysisError> {
    let sys = model.system(values)?.checked()?;
    let ds: Vec<System> = params.iter().map(|&k| model.derivative_unchecked(values, k)).collect();
    let (h, dhs) = frf_derivatives(&sys, &ds, omega)?;
    let h = h[(i, j)];
    Ok(dhs.iter().map(|dh| if h.norm() > 0.0 { (h.conj() * dh[(i, j)]).re / h.norm() } else { 0.0 }).collect())
}

/// d RMS/dp of each output of [`track::random_response`] (same track class, speed and
/// frequency grid) for each parameter in `params` (rows: parameters, columns: outputs).
/// RMS² is the trapezoidal integral of Σ |y|² S over the grid, so
/// d RMS = ∫ Σ Re(ȳ dy) S / RMS, with dy from dH (an output's direct input terms do not
/// depend on the parameters).
pub fn rms_gradient(
    model: &dyn Parametric,
    values: &[f64],
    (wheels, outputs): (&[Wheel], &[Output]),
    (class, speed, frequencies_hz): (TrackClass, f64, &[f64]),
    params: &[usize],
) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let sys = model.system(values)?.checked()?;
    let derivs: Vec<System> = params.iter().map(|&k| model.derivative_unchecked(values, k)).collect();
    let no = outputs.len();
    // Per frequency: spectra weights, and y, dy per process (vertical, cross-level).
    let mut power = vec![Vec::with_capacity(frequencies_hz.len()); no];
    let mut dpower = vec![vec![Vec::with_capacity(frequencies_hz.len()); no]; params.len()];
    for &fq in frequencies_hz {
        let omega = 2.0 * std::f64::consts::PI * fq;
        let (sv, sc) = track::temporal_psd(class, omega, speed);
        let mut p = vec![0.0; no];
        let mut dp = vec![vec![0.0; no]; params.len()];
        let (h, dhs) = frf_derivatives(&sys, &derivs, omega)?;
        for ((left, right), s) in [((1.0, 1.0), sv), ((0.5, -0.5), sc)] {
            let drive = track::wheel_drive(wheels, omega, speed, C::new(left, 0.0), C::new(right, 0.0));
            for (o, out) in outputs.iter().enumerate() {
                let y = track::output_amplitude(out, wheels, &drive, omega, |i, j| h[(i, wheels[j].input)], true);
                p[o] += y.norm_sqr() * s;
                for (k, dh) in dhs.iter().enumerate() {
                    let dy = track::output_amplitude(out, wheels, &drive, omega, |i, j| dh[(i, wheels[j].input)], false);
                    dp[k][o] += 2.0 * (y.conj() * dy).re * s;
                }
            }
        }
        for o in 0..no {
            power[o].push(p[o]);
            for k in 0..params.len() {
                dpower[k][o].push(dp[k][o]);
            }
        }
    }
    let trapz = |s: &[f64]| frequencies_hz.windows(2).zip(s.windows(2)).map(|(f, p)| 0.5 * (p[0] + p[1]) * (f[1] - f[0])).sum::<f64>();
    let rms: Vec<f64> = power.iter().map(|s| trapz(s).sqrt()).collect();
    Ok(dpower.iter().map(|per| per.iter().zip(&rms).map(|(s, r)| if *r > 0.0 { trapz(s) / (2.0 * r) } else { 0.0 }).collect()).collect())
}
