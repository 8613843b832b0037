//! Harmonic linearisation of Coulomb friction (describing functions): the steady response
//! to u = A·sin ωt in one input, every friction element replaced by the viscous damper
//! that dissipates what it dissipates per cycle at its own relative amplitude X,
//! c_eq = 4F/(π ω X), solved self-consistently at each frequency.
//!
//! An element whose drive cannot overcome it sticks: it is a rigid connection (Δ = 0),
//! and stays stuck while the first harmonic of the force it must carry is at most that of a
//! slipping friction, 4F/π. The balance is solved in the elements' force phasors P (the
//! response is linear in them), as the projection equation P = Π(P − ρ·jΔ(P)) (ρ > 0 per
//! element) onto the disks |P_e| ≤ 4F/π, whose solutions are exactly the consistent states:
//! extragradient steps (which converge for a passive model), then Newton's method to 1e-13.
//! For one mass on a spring with friction the result is X = (F0/k)·sqrt(1 − (4F/(πF0))²)/|1 − r²|.

use super::frf::{self, Response};
use super::{AnalysisError, Complex, Friction, Outputs, System};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// What one friction element does at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElementState {
    /// Slipping at relative amplitude `amplitude` (of Δ) with equivalent damping `damping`.
    Slipping {
        /// The amplitude of Δ, m or rad.
        amplitude: f64,
        /// c_eq = 4F/(π ω X), N·s/m or N·m·s/rad.
        damping: f64,
    },
    /// Stuck: Δ does not move; `force` is the amplitude of the force it carries (≤ 4F/π).
    Stuck {
        /// |Λ|, N or N·m.
        force: f64,
    },
}

/// The harmonically linearised response: H = X/A per row and frequency, and each friction
/// element's state at each frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicResponse {
    /// The response per unit of the drive's amplitude, as [`frf::response`] gives it.
    pub response: Response,
    /// The driven input.
    pub input: String,
    /// The drive's amplitude, in the input's unit.
    pub amplitude: f64,
    /// Each friction element's label.
    pub labels: Vec<String>,
    /// `states[f][e]`: element e at frequency f.
    pub states: Vec<Vec<ElementState>>,
    /// 4F/π of each element: the first harmonic of its force while it slips.
    pub slipping_force: Vec<f64>,
}

impl HarmonicResponse {
    /// The amplitude of element e's force at frequency k: 4F/π slipping, |Λ| stuck.
    pub fn force(&self, k: usize, e: usize) -> f64 {
        match self.states[k][e] {
            ElementState::Slipping { .. } => self.slipping_force[e],
            ElementState::Stuck { force } => force,
        }
    }
}

/// Converged when every element's residual is below this, relative to its force scale
/// (its 4F/π, or the drive's stopping force where smaller).
const TOLERANCE: f64 = 1e-13;

/// The describing-function response to `amplitude`·sin ωt in `input` at each frequency
/// (Hz, positive), for the named rows (coordinates or outputs). A model without friction
/// gives the linear FRF.
pub fn response(
    sys: &System,
    outs: &Outputs,
    fr: &Friction,
    input: &str,
    amplitude: f64,
    rows: &[String],
    freqs: Vec<f64>,
) -> Result<HarmonicResponse, AnalysisError> {
    if !(amplitude > 0.0 && amplitude.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("the drive's amplitude must be positive and finite, got {amplitude}")));
    }
    if let Some(f) = freqs.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(AnalysisError::OutOfRange(format!(
            "a describing function needs positive, finite frequencies (friction has no first harmonic at rest), got {f} Hz"
        )));
    }
    crate::distinct("rows", rows)?;
    let col = sys.input(input)?;
    // The balance is solved for a unit drive against the magnitudes F/A (the response is
    // homogeneous: x(A, F) = A·x(1, F/A)), so that neither a drive of 1e308 overflows nor
    // one of 1e-12 drowns in the solver's tolerance; amplitudes and forces are scaled back.
    let mut unit = fr.clone();
    unit.magnitude.iter_mut().for_each(|f| *f /= amplitude);
    if unit.magnitude.iter().any(|f| !f.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!(
            "a drive of {amplitude:e} against friction magnitudes up to {:e}: their ratio leaves f64's range",
            fr.magnitude.iter().fold(0.0, |a: f64, b| a.max(*b))
        )));
    }
    let resolved = frf::resolve_rows(sys, outs, rows)?;
    let mut h: Vec<Vec<Complex<f64>>> = vec![Vec::with_capacity(freqs.len()); resolved.len()];
    let mut states = Vec::with_capacity(freqs.len());
    // Each frequency starts from the previous one's forces (continuation), and from none
    // if that fails.
    let mut previous: Option<Vec<Complex<f64>>> = None;
    for &f in &freqs {
        let omega = 2.0 * PI * f;
        let balance = ForcedBalance::new(sys, &unit, col, 1.0, omega)?;
        let point = match previous.as_deref().map(|start| balance.solve(Some(start), &unit)) {
            Some(Ok(p)) => p,
            _ => balance.solve(None, &unit)?,
        };
        previous = Some(point.force.clone());
        for (a, r) in resolved.iter().enumerate() {
            h[a].push(frf::row_value(r, outs, omega, col, &|i| point.x[i]));
        }
        states.push(scaled_back(point.states, amplitude, f)?);
    }
    let pairs = frf::pairs(sys, outs, &resolved, &[col]);
    let slipping_force = fr.magnitude.iter().map(|f| 4.0 * f / PI).collect();
    Ok(HarmonicResponse {
        response: Response { freqs, pairs, h },
        input: input.to_string(),
        amplitude,
        labels: fr.labels.clone(),
        states,
        slipping_force,
    })
}

/// Element states of the unit drive's balance as those of a drive of `amplitude`: sliding
/// amplitudes and holding forces scale with it (the equivalent dampers do not).
fn scaled_back(states: Vec<ElementState>, amplitude: f64, hz: f64) -> Result<Vec<ElementState>, AnalysisError> {
    let scaled: Vec<ElementState> = states
        .into_iter()
        .map(|s| match s {
            ElementState::Slipping { amplitude: x, damping } => ElementState::Slipping { amplitude: x * amplitude, damping },
            ElementState::Stuck { force } => ElementState::Stuck { force: force * amplitude },
        })
        .collect();
    let finite = scaled.iter().all(|s| match s {
        ElementState::Slipping { amplitude, .. } => amplitude.is_finite(),
        ElementState::Stuck { force } => force.is_finite(),
    });
    if finite {
        Ok(scaled)
    } else {
        Err(AnalysisError::NotFinite(format!(
            "the friction elements' amplitudes or forces under a drive of {amplitude:e} at {hz:e} Hz leave f64's range"
        )))
    }
}

/// The solution at one frequency.
struct Point {
    /// Coordinate amplitudes (complex: q = Re(X e^{jωt})).
    x: DVector<Complex<f64>>,
    /// Each element's force phasor.
    force: Vec<Complex<f64>>,
    states: Vec<ElementState>,
}

/// The harmonic balance of the forced response at one frequency (the free oscillation's is
/// `quasi_linear`'s), reduced to the elements: with each element's
/// force phasor P_e acting along ∂Δ_e/∂q, the response is X = X0 + W·P and the sliding
/// amplitudes Δ = Δ0 + G·P (G = ∂Δ/∂q·Z⁻¹·∂Δ/∂qᵀ). The friction law in first harmonics is
/// P_e = Π_e(P_e − ρ·jΔ_e): Π_e the projection onto the disk |P| ≤ 4F/π, jΔ_e the phase of
/// the sliding velocity. Its solutions are exactly the consistent states: an element that
/// slips (Δ_e ≠ 0) pushes with 4F/π against its velocity — the damper c_eq = 4F/(πωX) — and
/// one that sticks (Δ_e = 0) carries any force up to 4F/π.
struct ForcedBalance {
    omega: f64,
    x0: DVector<Complex<f64>>,
    w: DMatrix<Complex<f64>>,
    d0: DVector<Complex<f64>>,
    g: DMatrix<Complex<f64>>,
    /// 4F/π of each element.
    disk: Vec<f64>,
    /// The force each element's residual is measured against: its 4F/π, or the force that
    /// would stop the drive's sliding of it where that is smaller (a drive far below the
    /// friction is solved to its own size, not to the friction's).
    size: Vec<f64>,
    /// The step ρ_e of each element's projection, 1/|G_ee| (the solutions are the same for
    /// any ρ_e > 0; this scales each element's equation to order one).
    rho: Vec<f64>,
}

/// Semismooth Newton iterations at one frequency.
const MAX_NEWTON: usize = 100;
/// Projected (extragradient) iterations before and between Newton's.
const MAX_PROJECTED: usize = 20_000;

impl ForcedBalance {
    fn new(sys: &System, fr: &Friction, col: usize, amplitude: f64, omega: f64) -> Result<ForcedBalance, AnalysisError> {
        let (n, nf) = (sys.n(), fr.len());
        let hz = omega / (2.0 * PI);
        let z = DMatrix::from_fn(n, n, |i, j| Complex::new(sys.k[(i, j)] - omega * omega * sys.m[(i, j)], omega * sys.c[(i, j)]));
        // Right-hand sides: ∂Δ_e/∂qᵀ per element (forces P_e), then the drive (B0 + jωB1)·A.
        let rhs = DMatrix::from_fn(n, nf + 1, |i, k| {
            if k < nf { Complex::new(fr.dq[(k, i)], 0.0) } else { Complex::new(sys.b0[(i, col)], omega * sys.b1[(i, col)]) * amplitude }
        });
        if z.iter().chain(rhs.iter()).any(|v| !(v.re.is_finite() && v.im.is_finite())) {
            return Err(AnalysisError::Overflow(format!("Z(jω) at {hz:.6e} Hz")));
        }
        let sol = z.lu().solve(&rhs).filter(|s| s.iter().all(|v| v.re.is_finite() && v.im.is_finite()));
        let sol = sol.ok_or(AnalysisError::Singular { frequency_hz: hz })?;
        let (w, x0) = (sol.columns(0, nf).into_owned(), sol.column(nf).into_owned());
        let dq = fr.dq.map(|v| Complex::new(v, 0.0));
        let g = &dq * &w;
        let support = DVector::from_fn(nf, |e, _| Complex::new(fr.du[(e, col)] * amplitude, 0.0));
        let d0 = &dq * &x0 + support;
        let disk: Vec<f64> = fr.magnitude.iter().map(|f| 4.0 * f / PI).collect();
        let gmax = (0..nf).map(|e| g[(e, e)].norm()).fold(0.0, f64::max);
        let diag: Vec<f64> =
            (0..nf).map(|e| g[(e, e)].norm()).map(|d| if d > 1e-12 * gmax { 1.0 / d } else { 1.0 / gmax.max(f64::MIN_POSITIVE) }).collect();
        // Extragradient steps need ρ below 1/L, L the norm of the scaled operator: ρ_e =
        // θ·diag_e with θ = 0.9/‖D^½ G D^½‖.
        let scaled = DMatrix::from_fn(nf, nf, |i, j| g[(i, j)] * (diag[i] * diag[j]).sqrt());
        // (No elements, no operator: nalgebra has no SVD of an empty matrix.)
        let norm = if nf == 0 { 0.0 } else { scaled.singular_values().amax() };
        let theta = if norm > 0.0 && norm.is_finite() { 0.9 / norm } else { 1.0 };
        let rho = diag.iter().map(|d| d * theta).collect();
        // The force that stops element e's sliding under the drive alone: |Δ0_e|/|G_ee|.
        let stopping: Vec<f64> = (0..nf).map(|e| d0[e].norm() * diag[e]).collect();
        let drive = stopping.iter().fold(0.0, |a: f64, b| a.max(*b));
        let size = disk.iter().map(|m: &f64| m.min(drive).max(m * 1e-200).max(f64::MIN_POSITIVE)).collect();
        Ok(ForcedBalance { omega, x0, w, d0, g, disk, size, rho })
    }

    fn delta(&self, p: &DVector<Complex<f64>>) -> DVector<Complex<f64>> {
        &self.d0 + &self.g * p
    }

    /// Π(P − ρ·jΔ(P)), element by element.
    fn step(&self, p: &DVector<Complex<f64>>) -> DVector<Complex<f64>> {
        self.project(p, &self.delta(p))
    }

    /// Π(P − ρ·jΔ) for given sliding amplitudes Δ: each element's disk |P| ≤ 4F/π.
    fn project(&self, p: &DVector<Complex<f64>>, d: &DVector<Complex<f64>>) -> DVector<Complex<f64>> {
        DVector::from_fn(p.len(), |e, _| {
            let v = p[e] - Complex::new(0.0, self.rho[e]) * d[e];
            let r = v.norm();
            if r <= self.disk[e] { v } else { v * (self.disk[e] / r) }
        })
    }

    /// The residual P − Π(P − ρ·jΔ(P)) as 2·NF reals, relative to the disks.
    fn residual(&self, p: &DVector<Complex<f64>>) -> DVector<f64> {
        let f = p - self.step(p);
        DVector::from_fn(2 * p.len(), |k, _| {
            let (e, im) = (k / 2, k % 2 == 1);
            (if im { f[e].im } else { f[e].re }) / self.size[e]
        })
    }

    /// Extragradient steps (Korpelevich), which converge for the monotone (passive) case.
    fn projected(&self, mut p: DVector<Complex<f64>>, steps: usize, tol: f64) -> DVector<Complex<f64>> {
        for _ in 0..steps {
            // The extragradient: project from P along the rate at the half step.
            let next = self.project(&p, &self.delta(&self.step(&p)));
            let moved = (&next - &p).iter().zip(&self.size).map(|(v, m)| v.norm() / m).fold(0.0, f64::max);
            p = next;
            if moved < tol {
                break;
            }
        }
        p
    }

    /// Newton's method on the residual (Jacobian by differences; the residual is piecewise
    /// smooth), with a backtracking line search; `None` when it stalls.
    fn newton(&self, mut p: DVector<Complex<f64>>) -> Option<DVector<Complex<f64>>> {
        let nf = p.len();
        let mut r = self.residual(&p);
        for _ in 0..MAX_NEWTON {
            if r.amax() < TOLERANCE {
                return Some(p);
            }
            let mut j = DMatrix::<f64>::zeros(2 * nf, 2 * nf);
            for c in 0..2 * nf {
                let (e, im) = (c / 2, c % 2 == 1);
                let h = 1e-7 * self.size[e];
                let mut moved = p.clone();
                moved[e] += if im { Complex::new(0.0, h) } else { Complex::new(h, 0.0) };
                let rm = self.residual(&moved);
                j.set_column(c, &((rm - &r) / h));
            }
            let d = j.lu().solve(&(-&r))?;
            let mut t = 1.0;
            loop {
                let trial = DVector::from_fn(nf, |e, _| p[e] + Complex::new(d[2 * e], d[2 * e + 1]) * t);
                let rt = self.residual(&trial);
                if rt.norm() < r.norm() {
                    (p, r) = (trial, rt);
                    break;
                }
                t *= 0.5;
                if t < 1e-6 {
                    return None;
                }
            }
        }
        (r.amax() < TOLERANCE).then_some(p)
    }

    /// The consistent states from the force phasors `start` (none stuck at zero force
    /// where none is given): projected steps, then Newton, alternating until converged.
    fn solve(&self, start: Option<&[Complex<f64>]>, fr: &Friction) -> Result<Point, AnalysisError> {
        let nf = self.disk.len();
        if nf == 0 {
            return Ok(self.point(DVector::zeros(0), fr));
        }
        let mut p = DVector::from_fn(nf, |e, _| start.map_or(Complex::new(0.0, 0.0), |s| s[e]));
        for _ in 0..4 {
            p = self.projected(p, MAX_PROJECTED / 4, 1e-6);
            if let Some(done) = self.newton(p.clone()) {
                return Ok(self.point(done, fr));
            }
        }
        // Newton stalled every time: the projected steps alone, to the tolerance.
        p = self.projected(p, MAX_PROJECTED, TOLERANCE * 1e-2);
        if self.residual(&p).amax() < 1e3 * TOLERANCE {
            return Ok(self.point(p, fr));
        }
        Err(AnalysisError::NoConvergence(format!(
            "the describing function did not converge at {:.6e} Hz (the friction elements' harmonic balance)",
            self.omega / (2.0 * PI)
        )))
    }

    fn point(&self, p: DVector<Complex<f64>>, fr: &Friction) -> Point {
        let x = &self.x0 + &self.w * &p;
        let d = self.delta(&p);
        let scale = d.iter().map(|v| v.norm()).fold(0.0, f64::max).max(x.iter().map(|v| v.norm()).fold(0.0, f64::max));
        let states = (0..p.len())
            .map(|e| {
                let amplitude = d[e].norm();
                // Sliding with the full 4F/π, or at rest within rounding: stuck.
                if amplitude > 1e-10 * scale && p[e].norm() >= self.disk[e] * (1.0 - 1e-9) {
                    ElementState::Slipping { amplitude, damping: Friction::equivalent_damping(fr.magnitude[e], self.omega, amplitude) }
                } else {
                    ElementState::Stuck { force: p[e].norm() }
                }
            })
            .collect();
        Point { x, force: p.iter().copied().collect(), states }
    }
}
