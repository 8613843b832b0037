//! Stability of a model with friction, harmonically linearised at a stated amplitude: the
//! report's "quasi-linear" analysis ("non-linear frictional damping approximated by
//! frequency and amplitude dependent coefficients").
//!
//! An oscillation q = Re(φ·e^{λt}), λ = σ + jω, whose reference combination r·q has
//! amplitude A moves each friction element's Δ with amplitude X_e = A·|∂Δ_e/∂q·φ| / |r·φ|;
//! the element becomes the viscous damper c_e = 4F_e/(π ω X_e) (its describing function),
//! and the mode is that of the damped system. The mode and its dampers are solved together
//! by the fixed point of [`crate::statistical::equivalent_dampers`] (κ = 2√2/π with
//! σ_v = ωX/√2 is the same damper), starting from each oscillatory mode of the system
//! without friction that moves the reference, and following that root. The growth rate
//! at (V, A) is the largest σ of the consistent modes; where it is positive the
//! oscillation of amplitude A grows, where negative it decays; its zeros are the speeds of
//! the limit cycles of amplitude A. An element whose damper would exceed the lock of
//! [`crate::statistical::LOCK_RATE`] is locked (rigid to within a 1 µs time constant).

use super::bands::ScanSpec;
use super::stability::SpeedFamily;
use super::statistical::{self, SINUSOIDAL};
use super::{AnalysisError, Complex, Friction, System, modes};
use nalgebra::DVector;

/// A mode that moves its reference less than this, relative to its largest component,
/// does not oscillate "at an amplitude of the reference" and is left out.
const REFERENCE_SHARE: f64 = 1e-6;
/// Consistent modes closer than this (relative to |λ|) are one mode found from two seeds.
const SAME_ROOT: f64 = 1e-6;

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
    /// Each element locked (its damper at the lock).
    pub locked: Vec<bool>,
}

impl QuasiMode {
    /// Its frequency Im λ / 2π, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.eigenvalue.im / (2.0 * std::f64::consts::PI)
    }
}

/// A speed family with friction, linearised at amplitude `amplitude` of `reference·q`.
#[derive(Debug)]
pub struct QuasiLinear<'a> {
    family: &'a SpeedFamily<'a>,
    reference: DVector<f64>,
    amplitude: f64,
}

impl<'a> QuasiLinear<'a> {
    /// The family linearised at `amplitude` (m or rad, > 0) of the combination
    /// `reference` (one weight per coordinate, not all zero).
    pub fn new(family: &'a SpeedFamily<'a>, reference: DVector<f64>, amplitude: f64) -> Result<QuasiLinear<'a>, AnalysisError> {
        if !(amplitude > 0.0 && amplitude.is_finite()) {
            return Err(AnalysisError::BadArgument(format!("the amplitude must be finite and > 0, got {amplitude}")));
        }
        let n = family.model().friction_unchecked(family.values()).dq.ncols();
        if reference.len() != n || reference.iter().all(|w| *w == 0.0) || reference.iter().any(|w| !w.is_finite()) {
            return Err(AnalysisError::BadArgument(format!("the reference needs {n} finite weights, not all zero")));
        }
        Ok(QuasiLinear { family, reference, amplitude })
    }

    /// The stated amplitude.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The friction elements at speed `v` (their magnitudes may depend on the set).
    fn friction_at(&self, v: f64) -> Friction {
        self.family.model().friction_unchecked(&self.family.values_at(v))
    }

    /// Every consistent mode at speed `v` (distinct, by decreasing growth rate).
    pub fn modes(&self, v: f64) -> Result<Vec<QuasiMode>, AnalysisError> {
        let sys = self.family.checked_at(v)?.into_inner();
        let fr = self.friction_at(v);
        let ev = sys.state_matrix()?.complex_eigenvalues();
        let scale = modes::root_scale(ev.as_slice());
        let mut found: Vec<QuasiMode> = Vec::new();
        for &seed in ev.iter().filter(|l| l.im > 0.0 && !modes::is_rigid(**l, scale)) {
            if !self.moves_reference(&modes::mode_of(&sys, seed).shape) {
                continue;
            }
            let Some(m) = self.consistent(&sys, &fr, seed)? else { continue };
            if !found.iter().any(|f| (f.eigenvalue - m.eigenvalue).norm() <= SAME_ROOT * m.eigenvalue.norm()) {
                found.push(m);
            }
        }
        found.sort_by(|a, b| b.eigenvalue.re.total_cmp(&a.eigenvalue.re));
        Ok(found)
    }

    /// The largest growth rate σ at speed `v` and its mode (None: no oscillatory mode
    /// moves the reference).
    pub fn growth(&self, v: f64) -> Result<Option<QuasiMode>, AnalysisError> {
        Ok(self.modes(v)?.into_iter().next())
    }

    fn moves_reference(&self, shape: &DVector<Complex<f64>>) -> bool {
        let big = shape.iter().map(|c| c.norm()).fold(0.0, f64::max);
        let weight = self.reference.iter().map(|w| w.abs()).fold(0.0, f64::max);
        self.reference_amplitude(shape) > REFERENCE_SHARE * big * weight
    }

    fn reference_amplitude(&self, shape: &DVector<Complex<f64>>) -> f64 {
        self.reference.iter().zip(shape.iter()).map(|(w, c)| c * *w).sum::<Complex<f64>>().norm()
    }

    /// The root followed from `seed` with its dampers made consistent, or None if it stops
    /// oscillating on the way (an overdamped root is no hunting).
    fn consistent(&self, sys: &System, fr: &Friction, seed: Complex<f64>) -> Result<Option<QuasiMode>, AnalysisError> {
        let mut root = seed;
        let mut lost = false;
        let lin = statistical::equivalent_dampers(sys, fr, SINUSOIDAL, |c| {
            let damped = fr.damped(sys, c);
            let Some(next) = nearest_oscillatory(&damped, root)? else {
                lost = true;
                return Err(AnalysisError::BadArgument("the mode stopped oscillating".into()));
            };
            root = next;
            let (_, x) = self.scaled(&damped, fr, root);
            Ok(x.iter().map(|xe| root.im * xe / std::f64::consts::SQRT_2).collect())
        });
        let lin = match lin {
            Err(_) if lost => return Ok(None),
            other => other?,
        };
        let damped = fr.damped(sys, &lin.damping);
        let Some(root) = nearest_oscillatory(&damped, root)? else { return Ok(None) };
        let (shape, amplitude) = self.scaled(&damped, fr, root);
        Ok(Some(QuasiMode { eigenvalue: root, shape, damping: lin.damping, amplitude, locked: lin.locked }))
    }

    /// The shape of `root` in `damped` scaled to the stated amplitude of the reference, and
    /// each element's relative amplitude in it.
    fn scaled(&self, damped: &System, fr: &Friction, root: Complex<f64>) -> (DVector<Complex<f64>>, Vec<f64>) {
        let shape = modes::mode_of(damped, root).shape;
        let at_reference = self.reference_amplitude(&shape);
        let shape = if at_reference > 0.0 { shape * Complex::new(self.amplitude / at_reference, 0.0) } else { shape * Complex::new(f64::INFINITY, 0.0) };
        let x = (0..fr.len()).map(|e| fr.dq.row(e).iter().zip(shape.iter()).map(|(d, c)| c * *d).sum::<Complex<f64>>().norm()).collect();
        (shape, x)
    }
}

/// The oscillatory root of `sys` nearest to `root` (None: every root is real).
fn nearest_oscillatory(sys: &System, root: Complex<f64>) -> Result<Option<Complex<f64>>, AnalysisError> {
    sys.check_entries()?;
    let ev = sys.state_matrix()?.complex_eigenvalues();
    let scale = modes::root_scale(ev.as_slice());
    let tiny = 1e-9 * scale;
    Ok(ev.iter().copied().filter(|l| l.im > tiny).min_by(|a, b| (a - root).norm().total_cmp(&(b - root).norm())))
}

/// One speed range where an oscillation of the stated amplitude grows.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiBand {
    /// Where the growth rate turns positive (None: already at the lowest speed scanned), m/s.
    pub onset: Option<f64>,
    /// Where it turns negative again (None: still growing at the highest speed), m/s.
    pub end: Option<f64>,
    /// The growing mode at the onset (or at the lowest speed).
    pub mode: QuasiMode,
}

/// The growth rates over a speed grid at one amplitude, and the bands where it is positive.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiMap {
    /// The stated amplitude.
    pub amplitude: f64,
    /// Grid speeds, m/s.
    pub speeds: Vec<f64>,
    /// The largest growth rate σ at each speed, 1/s (−∞ where no mode moves the reference).
    pub growth: Vec<f64>,
    /// The frequency of that mode, Hz (NaN where there is none).
    pub frequency_hz: Vec<f64>,
    /// Where σ > 0.
    pub bands: Vec<QuasiBand>,
}

impl QuasiMap {
    /// The lowest speed at which an oscillation of the stated amplitude grows.
    pub fn critical(&self) -> Option<f64> {
        self.bands.first().map(|b| b.onset.unwrap_or(self.speeds[0]))
    }
}

/// The growth rate over `spec`'s grid, each change of sign polished to rounding level.
pub fn scan(q: &QuasiLinear<'_>, spec: ScanSpec, progress: impl Fn(usize)) -> Result<QuasiMap, AnalysisError> {
    let speeds = spec.grid()?;
    let mut top = Vec::with_capacity(speeds.len());
    for (i, &v) in speeds.iter().enumerate() {
        top.push(q.growth(v)?);
        progress(i);
    }
    let growth: Vec<f64> = top.iter().map(|m| m.as_ref().map_or(f64::NEG_INFINITY, |m| m.eigenvalue.re)).collect();
    let frequency_hz = top.iter().map(|m| m.as_ref().map_or(f64::NAN, QuasiMode::frequency_hz)).collect();
    let sigma = |v: f64| -> Result<f64, AnalysisError> { Ok(q.growth(v)?.map_or(f64::NEG_INFINITY, |m| m.eigenvalue.re)) };
    let edge = |k: usize| -> Result<f64, AnalysisError> {
        let (a, b) = (speeds[k - 1], speeds[k]);
        let (ga, gb) = (growth[k - 1], growth[k]);
        if !(ga.is_finite() && gb.is_finite()) {
            return Ok(if ga.is_finite() { a } else { b });
        }
        super::bands::illinois(sigma, (a, ga), (b, gb))
    };
    let mut bands = Vec::new();
    let mut open: Option<(Option<f64>, QuasiMode)> = None;
    for k in 0..speeds.len() {
        let up = growth[k] > 0.0;
        match (&open, up) {
            (None, true) => {
                let onset = if k == 0 { None } else { Some(edge(k)?) };
                let mode = match onset {
                    Some(v) => q.growth(v)?.or_else(|| top[k].clone()),
                    None => top[k].clone(),
                };
                open = mode.map(|m| (onset, m));
            }
            (Some(_), false) => {
                let end = edge(k)?;
                let (onset, mode) = open.take().expect("open band");
                bands.push(QuasiBand { onset, end: Some(end), mode });
            }
            _ => {}
        }
    }
    if let Some((onset, mode)) = open {
        bands.push(QuasiBand { onset, end: None, mode });
    }
    Ok(QuasiMap { amplitude: q.amplitude, speeds, growth, frequency_hz, bands })
}
