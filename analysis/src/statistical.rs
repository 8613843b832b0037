//! Equivalent linearisation of Coulomb friction under broadband input: each element
//! becomes the viscous damper c = κ·F/σ_v, σ_v the RMS of its relative velocity Δ̇ in the
//! linearised system's response, iterated to consistency.
//!
//! For a Gaussian Δ̇ (random input: track irregularity, white noise) κ = sqrt(2/π), the
//! expected slope of F·sgn(v) (Caughey's statistical linearisation); for a periodic Δ̇
//! dominated by one harmonic (the joints of a speed sweep) κ = 2·sqrt(2)/π, the describing
//! function 4F/(πωX) written with σ_v = ωX/√2. An element whose consistent damper would
//! make its relative motion's time constant m_e/c shorter than a microsecond (m_e its
//! effective mass, 1/(∂Δ/∂q·M⁻¹·∂Δ/∂qᵀ)) is reported as locked and held by that damper —
//! rigid to within it — never by an infinite one.

use super::track::{self, Output, RandomResponse, TrackClass, TrackResponse, Wheel};
use super::{AnalysisError, Friction, System};

/// κ for a Gaussian relative velocity: sqrt(2/π).
pub const GAUSSIAN: f64 = 0.797_884_560_802_865_4;
/// κ for a sinusoidal relative velocity: 2·sqrt(2)/π.
pub const SINUSOIDAL: f64 = 0.900_316_316_157_106_1;
/// The damper that locks an element: c = LOCK_RATE · m_e (a time constant of 1 µs).
pub const LOCK_RATE: f64 = 1e6;
/// Most fixed-point iterations.
const MAX_ITERATIONS: usize = 2000;
/// Converged when no damper changes by more than this, relatively.
const TOLERANCE: f64 = 1e-10;

/// The consistent equivalent dampers of a model's friction elements.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearised {
    /// Each element's equivalent damper, N·s/m or N·m·s/rad.
    pub damping: Vec<f64>,
    /// Each element's RMS relative velocity in the linearised response, m/s or rad/s.
    pub sigma_v: Vec<f64>,
    /// Each element locked (its damper at the lock, σ_v at rounding level).
    pub locked: Vec<bool>,
    /// Fixed-point iterations taken.
    pub iterations: usize,
}

impl Friction {
    /// `sys` with each element replaced by a viscous damper `c[e]` on its Δ:
    /// C += c·dqᵀdq and B1 −= c·dqᵀdu (the damper pushes on the support's rate too).
    pub fn damped(&self, sys: &System, c: &[f64]) -> System {
        let mut out = sys.clone();
        for (e, &ce) in c.iter().enumerate() {
            let dq = self.dq.row(e).transpose();
            out.c += &dq * dq.transpose() * ce;
            out.b1 -= &dq * self.du.row(e) * ce;
        }
        out
    }

    /// Each element's effective mass 1/(∂Δ/∂q·M⁻¹·∂Δ/∂qᵀ) (M is positive definite).
    pub(crate) fn effective_masses(&self, sys: &System) -> Vec<f64> {
        let lu = sys.m.clone().lu();
        (0..self.len())
            .map(|e| {
                let g = self.dq.row(e).transpose();
                lu.solve(&g).map_or(f64::NAN, |x| 1.0 / g.dot(&x))
            })
            .collect()
    }

    /// Each element's relative velocity Δ̇ = ∂Δ/∂q·q̇ + ∂Δ/∂u·u̇ as a track output.
    pub fn rate_outputs(&self) -> Vec<Output> {
        (0..self.len())
            .map(|e| Output {
                name: format!("rate of {}", self.labels[e]),
                unit: "m/s or rad/s".into(),
                q: self.dq.row(e).iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(i, v)| (i, *v)).collect(),
                u: self.du.row(e).iter().enumerate().filter(|(_, v)| **v != 0.0).map(|(j, v)| (j, *v)).collect(),
                derivative: 1,
            })
            .collect()
    }
}

/// The dampers c = κ·F/σ_v(c) for every element, by secant-accelerated fixed-point
/// iteration on ln c;
/// `sigma(c)` gives each element's RMS relative velocity with dampers `c`.
pub fn equivalent_dampers(
    sys: &System,
    fr: &Friction,
    kappa: f64,
    mut sigma: impl FnMut(&[f64]) -> Result<Vec<f64>, AnalysisError>,
) -> Result<Linearised, AnalysisError> {
    let nf = fr.len();
    // An element of magnitude zero, or pushing on no coordinate, does nothing: no damper.
    let acting: Vec<bool> = fr.acting().iter().zip(&fr.magnitude).map(|(a, f)| *a && *f > 0.0).collect();
    let lock: Vec<f64> = fr.effective_masses(sys).iter().map(|m| LOCK_RATE * m).collect();
    if (0..nf).any(|e| acting[e] && !(lock[e].is_finite() && lock[e] > 0.0)) {
        return Err(AnalysisError::NotFinite("a friction element's effective mass is not finite: check M".into()));
    }
    let target = |s: &[f64], e: usize| match () {
        _ if !acting[e] => 0.0,
        _ if s[e] > 0.0 => (kappa * fr.magnitude[e] / s[e]).min(lock[e]),
        _ => lock[e],
    };
    // Start from the frictionless response's σ (the largest σ), or half-locked where it has none.
    let s0 = sigma(&vec![0.0; nf]).ok().filter(|s| s.iter().all(|x| x.is_finite()));
    let floor = |e: usize| if acting[e] { 1e-12 * lock[e] } else { 0.0 };
    let mut c: Vec<f64> = (0..nf).map(|e| s0.as_ref().map_or(1e-3 * lock[e], |s| target(s, e)).max(floor(e))).collect();
    // x = ln c, g(x) = ln(κF/σ_v): each element steps by the secant estimate of its own
    // slope g' (x ← x + (g − x)/(1 − g')), the multiplier kept within [1/2, 20]; the first
    // step, and any without a usable slope, is relaxed by half.
    let mut last: Option<(Vec<f64>, Vec<f64>)> = None;
    for it in 1..=MAX_ITERATIONS {
        let s = sigma(&c)?;
        let x: Vec<f64> = c.iter().map(|v| v.ln()).collect();
        let g: Vec<f64> = (0..nf).map(|e| target(&s, e).max(floor(e)).ln()).collect();
        let mut change: f64 = 0.0;
        for e in (0..nf).filter(|&e| acting[e]) {
            let slope = last.as_ref().and_then(|(lx, lg)| {
                let dx = x[e] - lx[e];
                (dx.abs() > 1e-14).then(|| (g[e] - lg[e]) / dx)
            });
            let gain = slope.map_or(0.5, |d| (1.0 / (1.0 - d)).clamp(0.5, 20.0));
            let next = (x[e] + gain * (g[e] - x[e])).exp();
            change = change.max((next / c[e] - 1.0).abs());
            c[e] = next;
        }
        last = Some((x, g));
        if change < TOLERANCE {
            let s = sigma(&c)?;
            let locked = (0..nf).map(|e| acting[e] && c[e] >= lock[e] * (1.0 - 1e-9)).collect();
            return Ok(Linearised { damping: c, sigma_v: s, locked, iterations: it });
        }
    }
    Err(AnalysisError::NoConvergence(format!(
        "the equivalent linearisation of {nf} friction element(s) did not converge in {MAX_ITERATIONS} iterations"
    )))
}

/// The track response with friction: the outputs' RMS and PSDs of the statistically
/// linearised model (κ = sqrt(2/π)), and the consistent dampers.
pub fn track_response(
    sys: &System,
    fr: &Friction,
    wheels: &[Wheel],
    outputs: &[Output],
    class: TrackClass,
    speed: f64,
    frequencies_hz: &[f64],
) -> Result<(RandomResponse, Linearised), AnalysisError> {
    let rates = fr.rate_outputs();
    let lin = equivalent_dampers(sys, fr, GAUSSIAN, |c| {
        let mut tr = TrackResponse::new(&fr.damped(sys, c), wheels.to_vec(), rates.clone());
        Ok(track::random_response(&mut tr, class, speed, frequencies_hz)?.rms)
    })?;
    let mut tr = TrackResponse::new(&fr.damped(sys, &lin.damping), wheels.to_vec(), outputs.to_vec());
    Ok((track::random_response(&mut tr, class, speed, frequencies_hz)?, lin))
}

/// The RMS of `outputs` under one random input `col` of one-sided PSD `psd[k]` (unit²/Hz)
/// at `frequencies_hz[k]` (trapezoids over the grid), with friction statistically
/// linearised (κ = sqrt(2/π)); and the consistent dampers.
pub fn input_response(
    sys: &System,
    fr: &Friction,
    col: usize,
    psd: &[f64],
    outputs: &[Output],
    frequencies_hz: &[f64],
) -> Result<(Vec<f64>, Linearised), AnalysisError> {
    if psd.len() != frequencies_hz.len() || psd.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
        return Err(AnalysisError::OutOfRange("a PSD needs one finite, non-negative value per frequency".into()));
    }
    let rms = |s: &System, outs: &[Output]| -> Result<Vec<f64>, AnalysisError> {
        let wheel = [Wheel { input: col, behind: 0.0, rail: track::Rail::Left }];
        let one = [super::Complex::new(1.0, 0.0)];
        let mut ws = super::frf::FrfWorkspace::for_inputs(s, &[col]);
        let mut power = vec![Vec::with_capacity(frequencies_hz.len()); outs.len()];
        for (&f, &sf) in frequencies_hz.iter().zip(psd) {
            let omega = 2.0 * std::f64::consts::PI * f;
            let h = ws.solve(omega)?;
            for (o, p) in outs.iter().zip(power.iter_mut()) {
                p.push(track::output_amplitude(o, &wheel, &one, omega, |i, j| h.get(i, j), true).norm_sqr() * sf);
            }
        }
        Ok(power.iter().map(|p| track::rms_of_psd(frequencies_hz, p)).collect())
    };
    let rates = fr.rate_outputs();
    let lin = equivalent_dampers(sys, fr, GAUSSIAN, |c| rms(&fr.damped(sys, c), &rates))?;
    Ok((rms(&fr.damped(sys, &lin.damping), outputs)?, lin))
}

/// The steady response to rail joints at `speed` with friction linearised on the RMS of
/// each element's periodic relative velocity (κ = 2·sqrt(2)/π, the describing function of
/// a dominant harmonic), and the consistent dampers.
pub fn joint_response(
    sys: &System,
    fr: &Friction,
    wheels: &[Wheel],
    outputs: &[Output],
    joints: &track::RailJoints,
    speed: f64,
) -> Result<(track::PeriodicResponse, Linearised), AnalysisError> {
    let rates = fr.rate_outputs();
    // The profile's harmonics once, not at every iteration.
    let coeffs = joints.coefficients();
    let lin = equivalent_dampers(sys, fr, SINUSOIDAL, |c| {
        let mut tr = TrackResponse::new(&fr.damped(sys, c), wheels.to_vec(), rates.clone());
        Ok(track::joint_response_with(&mut tr, joints, &coeffs, speed)?.rms)
    })?;
    let mut tr = TrackResponse::new(&fr.damped(sys, &lin.damping), wheels.to_vec(), outputs.to_vec());
    Ok((track::joint_response_with(&mut tr, joints, &coeffs, speed)?, lin))
}
