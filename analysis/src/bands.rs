//! Stability as a design engineer reads it: every speed band in which the model is
//! unstable, with the crossing that opens it and the one that closes it, each located to
//! rounding level, and the class of the mode that goes unstable.
//!
//! A root crosses the imaginary axis when the number of roots in the right half plane
//! changes. The scan counts them on a speed grid, bisects each change of the count down
//! to a bracket, then polishes the crossing on a smooth function that is zero exactly
//! there (Newton's method on its exact derivative where it has one): Re λ of the crossing root for an oscillatory (Hopf) crossing, and det K(V) for
//! a real root through zero (λ = 0 is a root of det(λ²M + λC + K) exactly when
//! det K = 0). No threshold moves a crossing: a root is "rigid" only when the model has
//! it at every speed scanned (a free rigid-body motion), and then it is left out; a root
//! on the axis at every speed scanned (an undamped mode the speed does not move: the
//! friction car's pitch without its friction elements) is left out of locating crossings,
//! where it would outrank the root that crosses on one side of it.

use super::modes::{self, ModeLabel};
use super::sensitivity;
use super::stability::{self, SpeedFamily};
use super::{AnalysisError, Checked, Complex, System};
use crate::roots;
pub use crate::scan::ScanSpec;
use nalgebra::DVector;
use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

/// A root's real part at or below this fraction of the largest |λ| counts as on the axis
/// (rounding level of a dense eigen-solver), so an undamped mode does not flicker.
const NEUTRAL_TOL: f64 = 1e-11;

/// A root whose |Im λ| is at most this fraction of |λ| (or of the largest root) is real.
const REAL_TOL: f64 = 1e-9;

/// Largest number of polishing steps (Newton, Illinois where it has no derivative)
/// after the bisection.
const POLISH_STEPS: usize = 40;

/// How the root crosses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootKind {
    /// A complex pair (hunting, flutter, weave): oscillatory instability.
    Oscillatory,
    /// A real root through zero (capsize, divergence).
    Real,
}

/// Which way it crosses as speed increases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Into the right half plane.
    Destabilising,
    /// Back into the left half plane.
    Stabilising,
}

/// What kind of instability a band is, at its onset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandClass {
    /// An oscillatory mode whose kinetic energy is mostly (≥ 50 %) in the body
    /// coordinates the caller named: carbody hunting, controlled by damping.
    BodyHunting,
    /// An oscillatory mode mostly in the other coordinates (trucks, wheelsets): truck hunting.
    TruckHunting,
    /// Oscillatory, and the caller named no body coordinates.
    Oscillatory,
    /// A real root through zero: a divergence (capsize), not a hunting motion.
    Divergence,
}

impl BandClass {
    /// `body hunting`, `truck hunting`, `oscillatory`, `divergence`.
    pub fn name(self) -> &'static str {
        match self {
            BandClass::BodyHunting => "body hunting",
            BandClass::TruckHunting => "truck hunting",
            BandClass::Oscillatory => "oscillatory",
            BandClass::Divergence => "divergence",
        }
    }
}

/// A root on the imaginary axis at one speed.
#[derive(Debug, Clone)]
pub struct Crossing {
    /// Speed, m/s, polished to rounding level (see [`Crossing::bracket`]).
    pub speed: f64,
    /// The bisection bracket it was polished in, m/s.
    pub bracket: (f64, f64),
    /// Into or out of the right half plane.
    pub direction: Direction,
    /// Real root or complex pair.
    pub kind: RootKind,
    /// The crossing root at `speed` (Im λ ≥ 0; Re λ at rounding level).
    pub eigenvalue: Complex<f64>,
    /// Im λ / 2π, Hz (0 for a real root).
    pub frequency_hz: f64,
    /// Kinematic wavelength V / f, m (`None` for a real root).
    pub wavelength_m: Option<f64>,
    /// dRe λ / dV at the crossing, 1/(s·m/s), exact (the speed parameter's derivative
    /// matrices); positive for a destabilising crossing.
    pub slope: f64,
    /// The mode's dominant coordinates.
    pub label: ModeLabel,
    /// The mode's shape (coordinate part, unit kinetic norm), for a tool to name it.
    pub shape: DVector<Complex<f64>>,
    /// Share of the mode's kinetic energy in the body coordinates (0 when none named).
    pub body_share: f64,
    /// Roots in the right half plane just above this speed.
    pub unstable_after: usize,
}

/// A speed range in which the model is unstable.
#[derive(Debug, Clone)]
pub struct Band {
    /// Where it opens (`None`: already unstable at the lowest speed scanned).
    pub onset: Option<Crossing>,
    /// Where it closes (`None`: still unstable at the highest speed scanned).
    pub end: Option<Crossing>,
    /// The mode that goes unstable at the onset (or the least stable at the lowest speed).
    pub mode: Crossing,
    /// Its class: that of the mode at its onset (or at the lowest speed).
    pub class: BandClass,
    /// What it is over its range: `(from, class)` in order, the first from the band's
    /// start; more than one where the least stable root changes kind inside the band
    /// (the benchmark bicycle from 0.5 m/s: two real roots, a divergence, that merge
    /// into the weave pair, oscillatory, before the band closes at the weave speed).
    /// Part boundaries are at the scan's grid, not polished.
    pub parts: Vec<(f64, BandClass)>,
}

impl Band {
    /// Its class over its range: the class, or its parts (`divergence, then oscillatory
    /// from 1 m/s`).
    pub fn class_over_range(&self) -> String {
        let mut s = self.class.name().to_string();
        for (v, c) in self.parts.iter().skip(1) {
            // A grid speed, shown as the grid was given (0.7, not 0.7000000000000001).
            s.push_str(&format!(", then {} from {} m/s", c.name(), (v * 1e9).round() / 1e9));
        }
        s
    }

    /// Lowest speed of the band, m/s (the scan's lowest when it opens below it).
    pub fn from(&self, v_min: f64) -> f64 {
        self.onset.as_ref().map_or(v_min, |c| c.speed)
    }

    /// Highest speed, m/s (`None`: unbounded within the scan).
    pub fn to(&self) -> Option<f64> {
        self.end.as_ref().map(|c| c.speed)
    }

    /// Does the band close within the scan?
    pub fn bounded(&self) -> bool {
        self.end.is_some()
    }
}

/// Everything a speed scan found.
#[derive(Debug, Clone)]
pub struct StabilityMap {
    /// The grid, m/s.
    pub speeds: Vec<f64>,
    /// All 2N state eigenvalues at each grid speed.
    pub roots: Vec<Vec<Complex<f64>>>,
    /// Largest Re λ of the roots that move (rigid-body zeros left out), 1/s, per speed.
    pub growth: Vec<f64>,
    /// Number of roots in the right half plane, per speed.
    pub unstable: Vec<usize>,
    /// Zero roots present at every speed (free rigid-body motions), left out.
    pub rigid: usize,
    /// Roots (Im λ ≥ 0) on the imaginary axis, to rounding, at every speed (undamped
    /// modes the speed does not move): never unstable, left out of locating crossings.
    pub neutral: usize,
    /// Every crossing, by speed.
    pub crossings: Vec<Crossing>,
    /// The unstable bands, by speed.
    pub bands: Vec<Band>,
}

impl StabilityMap {
    /// The first onset of instability in the scan (the lowest speed when unstable there).
    pub fn critical(&self) -> Option<&Band> {
        self.bands.first()
    }

    /// The first band of a given class.
    pub fn first(&self, class: BandClass) -> Option<&Band> {
        self.bands.iter().find(|b| b.class == class)
    }
}

/// Scans `spec`'s grid and returns every band and crossing; `body` are the indices of the
/// coordinates that make a mode "body" (empty: classify oscillatory/divergence only);
/// `progress(i)` after the i-th grid speed.
pub fn scan(f: &SpeedFamily<'_>, spec: ScanSpec, body: &[usize], progress: impl Fn(usize)) -> Result<StabilityMap, AnalysisError> {
    // A body coordinate given twice would count its energy share twice.
    crate::distinct("body coordinates (indices)", &body.iter().map(usize::to_string).collect::<Vec<_>>())?;
    let speeds = spec.grid()?;
    let mut roots = Vec::with_capacity(speeds.len());
    for (i, &v) in speeds.iter().enumerate() {
        roots.push(stability::eigenvalues(f, v)?);
        progress(i);
    }
    let rigid = roots.iter().map(|ev| rigid_count(ev)).min().unwrap_or(0);
    let unstable: Vec<usize> = roots.iter().map(|ev| unstable_count(ev, rigid)).collect();
    let growth: Vec<f64> = roots.iter().map(|ev| moving(ev, rigid).iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max)).collect();
    let neutral = roots.iter().map(|ev| neutral_count(&moving(ev, rigid))).min().unwrap_or(0);
    let probe = Probe::new(f, (rigid, neutral), body);
    for (&v, ev) in speeds.iter().zip(&roots) {
        probe.remember(v, moving(ev, rigid));
    }
    let mut crossings = Vec::new();
    for k in 1..speeds.len() {
        if unstable[k] != unstable[k - 1] {
            probe.locate_all((speeds[k - 1], unstable[k - 1]), (speeds[k], unstable[k]), spec.tol, &mut crossings)?;
        }
    }
    let mut bands = probe.bands(&speeds, &unstable, &crossings)?;
    probe.split_parts(&mut bands, &speeds, &roots)?;
    Ok(StabilityMap { speeds, roots, growth, unstable, rigid, neutral, crossings, bands })
}

/// Roots at rounding level of the largest: rigid-body zeros if present at every speed.
fn rigid_count(ev: &[Complex<f64>]) -> usize {
    let scale = modes::root_scale(ev);
    ev.iter().filter(|l| modes::is_rigid(**l, scale)).count()
}

/// The roots that move with speed: all but the `rigid` smallest in modulus.
fn moving(ev: &[Complex<f64>], rigid: usize) -> Vec<Complex<f64>> {
    let mut v = ev.to_vec();
    v.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    v.split_off(rigid.min(v.len()))
}

/// Roots of the upper half plane (Im λ ≥ 0) on the axis to rounding level (|Re λ| at most
/// [`NEUTRAL_TOL`] of the largest root).
fn neutral_count(moving: &[Complex<f64>]) -> usize {
    let eps = NEUTRAL_TOL * modes::root_scale(moving);
    moving.iter().filter(|l| l.im >= 0.0 && l.re.abs() <= eps).count()
}

/// Roots in the right half plane (each of a complex pair counts).
fn unstable_count(ev: &[Complex<f64>], rigid: usize) -> usize {
    let eps = NEUTRAL_TOL * modes::root_scale(ev);
    moving(ev, rigid).iter().filter(|l| l.re > eps).count()
}

/// A speed and the number of unstable roots there.
type Sample = (f64, usize);

/// What locating and describing a crossing needs, and the moving roots of every speed
/// solved so far: the polishing starts from the bracket's ends, which the bisection (or
/// the grid) solved already, and each speed is an eigenvalue problem (most of a scan's
/// time), so none is solved twice.
struct Probe<'a, 'f> {
    f: &'a SpeedFamily<'f>,
    rigid: usize,
    /// [`StabilityMap::neutral`].
    neutral: usize,
    body: &'a [usize],
    solved: RefCell<HashMap<u64, Rc<Vec<Complex<f64>>>>>,
}

impl<'a, 'f> Probe<'a, 'f> {
    fn new(f: &'a SpeedFamily<'f>, (rigid, neutral): (usize, usize), body: &'a [usize]) -> Self {
        Probe { f, rigid, neutral, body, solved: RefCell::new(HashMap::new()) }
    }

    /// Keeps the moving roots `roots` of speed `v`.
    fn remember(&self, v: f64, roots: Vec<Complex<f64>>) -> Rc<Vec<Complex<f64>>> {
        let roots = Rc::new(roots);
        self.solved.borrow_mut().insert(v.to_bits(), Rc::clone(&roots));
        roots
    }

    /// The moving roots at `v`, solved once.
    fn roots(&self, v: f64) -> Result<Rc<Vec<Complex<f64>>>, AnalysisError> {
        if let Some(r) = self.solved.borrow().get(&v.to_bits()) {
            return Ok(Rc::clone(r));
        }
        Ok(self.remember(v, moving(&stability::eigenvalues(self.f, v)?, self.rigid)))
    }

    fn count(&self, v: f64) -> Result<usize, AnalysisError> {
        Ok(unstable_count(&self.roots(v)?, 0))
    }

    /// Every change of the count between `a` and `b`: bisect to the first, then go on
    /// from just after it (two crossings in one grid step are both found when they
    /// change the count at different speeds).
    fn locate_all(&self, mut a: Sample, b: Sample, tol: f64, out: &mut Vec<Crossing>) -> Result<(), AnalysisError> {
        let reach = b.0 - a.0;
        for _ in 0..64 {
            if a.1 == b.1 {
                return Ok(());
            }
            let (lo, hi) = self.bisect(a, b, tol)?;
            out.push(self.polish(lo, hi, reach)?);
            a = hi;
        }
        Ok(())
    }

    /// Narrows `a..b` (different counts) to a bracket no wider than `tol` around the
    /// first speed at which the count leaves `a.1`.
    fn bisect(&self, mut a: Sample, mut b: Sample, tol: f64) -> Result<(Sample, Sample), AnalysisError> {
        while b.0 - a.0 > tol {
            let mid = 0.5 * (a.0 + b.0);
            let c = self.count(mid)?;
            if c == a.1 { a = (mid, c) } else { b = (mid, c) }
        }
        Ok((a, b))
    }

    /// The crossing in the bracket `lo..hi`: which root, which way, then its speed
    /// polished on a function that is zero exactly there (Newton's method on Re λ with its
    /// exact dRe λ/dV, kept in the bracket; Illinois on det K, which has no derivative). The
    /// root is found by rank, not by tracking: the count changes where the r-th largest
    /// Re λ (upper half plane) changes sign, r the count before a destabilising crossing
    /// plus one, or the count before a stabilising one. That order statistic is
    /// continuous in the speed, where a root tracked by distance can jump to a
    /// neighbour where two modes veer (the polish then found another crossing 0.2 m/s
    /// away, or none).
    fn polish(&self, lo: Sample, hi: Sample, reach: f64) -> Result<Crossing, AnalysisError> {
        let direction = if hi.1 > lo.1 { Direction::Destabilising } else { Direction::Stabilising };
        let before = self.upper_unstable(lo.0)?;
        let rank = if direction == Direction::Destabilising { before } else { before.saturating_sub(1) };
        let near = self.ranked(hi.0, rank)?;
        let scale = modes::root_scale(&self.roots(hi.0)?);
        let kind = if near.im.abs() <= REAL_TOL * near.norm().max(REAL_TOL * scale) { RootKind::Real } else { RootKind::Oscillatory };
        // Re λ with its exact derivative (Newton), or det K without one (Illinois).
        let re = |v: f64| Ok(self.ranked(v, rank)?.re);
        let slope = |v: f64| self.slope(v, kind, self.ranked(v, rank)?);
        let det = |v: f64| stiffness_det(&self.f.at(v)?);
        let speed = match kind {
            RootKind::Real if self.rigid == 0 => polish_speed(Residual { value: &det, slope: None }, (lo.0, hi.0), reach)?,
            _ => polish_speed(Residual { value: &re, slope: Some(&slope) }, (lo.0, hi.0), reach)?,
        };
        let mut c = self.crossing(speed, (lo.0, hi.0), direction, kind, self.ranked(speed, rank)?)?;
        c.unstable_after = hi.1;
        Ok(c)
    }

    /// The moving roots at `v` in the upper half plane (Im ≥ 0: a pair once, a real
    /// root once) but the [`StabilityMap::neutral`] nearest the axis, by Re λ, largest
    /// first.
    fn upper_by_re(&self, v: f64) -> Result<(Vec<Complex<f64>>, f64), AnalysisError> {
        let roots = self.roots(v)?;
        let eps = NEUTRAL_TOL * modes::root_scale(&roots);
        let mut upper: Vec<Complex<f64>> = roots.iter().copied().filter(|l| l.im >= 0.0).collect();
        upper.sort_by(|a, b| a.re.abs().total_cmp(&b.re.abs()));
        upper.drain(..self.neutral.min(upper.len()));
        upper.sort_by(|a, b| b.re.total_cmp(&a.re));
        Ok((upper, eps))
    }

    /// How many of [`Self::upper_by_re`] are unstable (Re λ beyond rounding level).
    fn upper_unstable(&self, v: f64) -> Result<usize, AnalysisError> {
        let (upper, eps) = self.upper_by_re(v)?;
        Ok(upper.iter().filter(|l| l.re > eps).count())
    }

    /// The root of rank `rank` (0: largest Re λ) of [`Self::upper_by_re`] at `v`.
    fn ranked(&self, v: f64, rank: usize) -> Result<Complex<f64>, AnalysisError> {
        let (upper, _) = self.upper_by_re(v)?;
        upper.get(rank).copied().ok_or(AnalysisError::NoMovingRoot)
    }

    fn crossing(
        &self,
        v: f64,
        bracket: (f64, f64),
        direction: Direction,
        kind: RootKind,
        near: Complex<f64>,
    ) -> Result<Crossing, AnalysisError> {
        let lam = if kind == RootKind::Real { Complex::new(near.re, 0.0) } else { near };
        let slope = self.slope(v, kind, near)?;
        self.describe(&self.f.checked_at(v)?, v, bracket, direction, kind, lam, slope)
    }

    /// dRe λ/dV of the root `lam` at speed `v`, exactly, from the speed parameter's own
    /// derivative matrices (one pair of null vectors, one derivative assembly).
    fn slope(&self, v: f64, kind: RootKind, lam: Complex<f64>) -> Result<f64, AnalysisError> {
        let lam = if kind == RootKind::Real { Complex::new(lam.re, 0.0) } else { lam };
        let sys = self.f.checked_at(v)?;
        Ok(sensitivity::gradient_at(self.f.model(), &self.f.values_at(v), &sys, lam, &[self.f.speed_index()])?[0].re)
    }

    /// The mode of root `lam` of `sys` (the matrices at speed `v`): shape, label, body share.
    #[allow(clippy::too_many_arguments)]
    fn describe(
        &self,
        sys: &Checked,
        v: f64,
        bracket: (f64, f64),
        direction: Direction,
        kind: RootKind,
        lam: Complex<f64>,
        slope: f64,
    ) -> Result<Crossing, AnalysisError> {
        let mode = modes::mode_of(sys, lam);
        let shares = modes::shares(sys, &mode.shape);
        let body_share = self.body.iter().filter_map(|&i| shares.get(i)).sum();
        let frequency_hz = if kind == RootKind::Real { 0.0 } else { lam.im / (2.0 * std::f64::consts::PI) };
        Ok(Crossing {
            speed: v,
            bracket,
            direction,
            kind,
            eigenvalue: lam,
            frequency_hz,
            wavelength_m: (frequency_hz > 0.0).then(|| v / frequency_hz),
            slope,
            // A root on the axis is a moving root, even where it is zero (capsize).
            label: ModeLabel { name: String::new(), ..mode.label },
            shape: mode.shape,
            body_share,
            unstable_after: 0,
        })
    }

    /// Bands: maximal speed ranges with a positive unstable count.
    fn bands(&self, speeds: &[f64], unstable: &[usize], crossings: &[Crossing]) -> Result<Vec<Band>, AnalysisError> {
        let mut bands = Vec::new();
        let mut open: Option<(Option<Crossing>, Crossing)> = None;
        if unstable.first().is_some_and(|&n| n > 0) {
            let v = speeds[0];
            let lam = self.upper_by_re(v)?.0.first().copied();
            let lam = lam.ok_or(AnalysisError::NoMovingRoot)?;
            let kind = if lam.im.abs() <= REAL_TOL * lam.norm() { RootKind::Real } else { RootKind::Oscillatory };
            let mut mode = self.describe(&self.f.checked_at(v)?, v, (v, v), Direction::Destabilising, kind, lam, f64::NAN)?;
            mode.unstable_after = unstable[0];
            open = Some((None, mode));
        }
        // The count after each crossing decides whether a band opens or closes there.
        let mut count = unstable.first().copied().unwrap_or(0);
        for c in crossings {
            let after = c.unstable_after;
            if count == 0 && after > 0 {
                open = Some((Some(c.clone()), c.clone()));
            } else if count > 0
                && after == 0
                && let Some((onset, mode)) = open.take()
            {
                bands.push(self.band(onset, Some(c.clone()), mode));
            }
            count = after;
        }
        if let Some((onset, mode)) = open {
            bands.push(self.band(onset, None, mode));
        }
        Ok(bands)
    }

    fn band(&self, onset: Option<Crossing>, end: Option<Crossing>, mode: Crossing) -> Band {
        let class = match (mode.kind, self.body.is_empty()) {
            (RootKind::Real, _) => BandClass::Divergence,
            (RootKind::Oscillatory, true) => BandClass::Oscillatory,
            (RootKind::Oscillatory, false) if mode.body_share >= 0.5 => BandClass::BodyHunting,
            (RootKind::Oscillatory, false) => BandClass::TruckHunting,
        };
        let parts = vec![(onset.as_ref().map_or(mode.speed, |c| c.speed), class)];
        Band { onset, end, mode, class, parts }
    }

    /// The class a band whose least stable mode is `mode` has.
    fn class_of(&self, mode: &Crossing) -> BandClass {
        self.band(None, None, mode.clone()).class
    }

    /// Splits each band into the parts over which its least stable root keeps its kind
    /// (real or oscillatory), from the scan's own roots; a part of the other kind than the
    /// band's mode is classed by the mode at its first grid speed.
    fn split_parts(&self, bands: &mut [Band], speeds: &[f64], roots: &[Vec<Complex<f64>>]) -> Result<(), AnalysisError> {
        for b in bands.iter_mut() {
            let (from, to) = (b.from(speeds[0]), b.to().unwrap_or(f64::INFINITY));
            let mut last = b.mode.kind;
            for (k, &v) in speeds.iter().enumerate().filter(|(_, v)| **v > from && **v < to) {
                let Some(lam) = moving(&roots[k], self.rigid).into_iter().filter(|l| l.im >= 0.0).max_by(|a, c| a.re.total_cmp(&c.re))
                else {
                    continue;
                };
                let kind = if lam.im.abs() <= REAL_TOL * lam.norm() { RootKind::Real } else { RootKind::Oscillatory };
                if kind == last {
                    continue;
                }
                last = kind;
                let class = if kind == b.mode.kind {
                    b.class
                } else {
                    self.class_of(&self.describe(&self.f.checked_at(v)?, v, (v, v), Direction::Destabilising, kind, lam, f64::NAN)?)
                };
                if b.parts.last().is_some_and(|p| p.1 != class) {
                    b.parts.push((v, class));
                }
            }
        }
        Ok(())
    }
}

/// det K with each row scaled to unit largest entry: the same zeros as det K, and no
/// overflow for a model of many stiff coordinates. Zero roots of det(λ²M + λC + K) are
/// exactly the zeros of det K.
fn stiffness_det(sys: &System) -> Result<f64, AnalysisError> {
    let mut k = sys.k.clone();
    for mut row in k.row_iter_mut() {
        let m = row.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if m > 0.0 {
            row /= m;
        }
    }
    Ok(k.lu().determinant())
}

/// A Newton step shorter than this fraction of the speed ends the polishing: Re λ is
/// known to about 1e-12 of the largest root, so a crossing's speed to about 1e-11 of
/// itself, and a step below that moves it within its own rounding.
const CONVERGED: f64 = 1e-11;

/// A function of the speed that is zero at the crossing, and its exact derivative in the
/// speed where one is known (computed only where Newton steps from it).
#[derive(Clone, Copy)]
struct Residual<'a> {
    value: &'a dyn Fn(f64) -> Result<f64, AnalysisError>,
    slope: Option<&'a dyn Fn(f64) -> Result<f64, AnalysisError>>,
}

impl Residual<'_> {
    /// The derivative at `v`, if known and finite and not zero (else none: no Newton step).
    fn slope_at(&self, v: f64) -> Result<Option<f64>, AnalysisError> {
        let Some(d) = self.slope else { return Ok(None) };
        // A derivative that cannot be had (a defective root) only means no Newton step.
        Ok(d(v).ok().filter(|d| d.is_finite() && *d != 0.0))
    }
}

/// The zero of `g` (Re λ of the crossing root, or det K) for a crossing the count put in
/// `lo..hi`. The count calls a root with |Re λ| at rounding level ([`NEUTRAL_TOL`])
/// neutral, so the zero may lie outside the bracket, by more than its width when the
/// bracket is narrow (`--tol 1e-12` put the capsize speed 1e-9 m/s off): look outward,
/// a growing distance each side, until g changes sign or `reach` (the scan's cell) is
/// passed, and polish the sign change nearest the bracket. Without any, the end with
/// the smaller |g|.
fn polish_speed(g: Residual<'_>, (lo, hi): (f64, f64), reach: f64) -> Result<f64, AnalysisError> {
    let changes = |a: f64, b: f64| a.is_finite() && b.is_finite() && (a == 0.0 || b == 0.0 || a.signum() != b.signum());
    let value = g.value;
    let (glo, ghi) = (value(lo)?, value(hi)?);
    if changes(glo, ghi) {
        return newton(g, (lo, glo), (hi, ghi));
    }
    let (mut left, mut right) = ((lo, glo), (hi, ghi));
    let mut w = (hi - lo).max(f64::EPSILON * hi.abs().max(1.0));
    while w <= reach {
        let l = ((lo - w).max(0.0), 0.0);
        let l = (l.0, if l.0 < left.0 { value(l.0)? } else { left.1 });
        let r = (hi + w, value(hi + w)?);
        let found_left = l.0 < left.0 && changes(l.1, left.1);
        let found_right = changes(right.1, r.1);
        match (found_left, found_right) {
            (true, false) => return newton(g, l, left),
            (false, true) => return newton(g, right, r),
            (true, true) => {
                let (a, b) = (newton(g, l, left)?, newton(g, right, r)?);
                return Ok(if lo - a <= b - hi { a } else { b });
            }
            (false, false) => (left, right, w) = (l, r, 4.0 * w),
        }
    }
    Ok(if glo.abs() <= ghi.abs() { lo } else { hi })
}

/// A zero of `g` between `a` and `b`, where it changes sign: Newton's method on the exact
/// derivative `g.slope` (a crossing's dRe λ/dV, converging in two or three eigenvalue
/// solves from a bisection bracket where regula falsi took a dozen), kept inside the
/// bracket, which every step narrows; a step that would leave it is a bisection instead.
/// Without a derivative (det K), [`roots::illinois`].
fn newton(g: Residual<'_>, (a, ga): (f64, f64), (b, gb): (f64, f64)) -> Result<f64, AnalysisError> {
    if g.slope.is_none() {
        return roots::illinois(g.value, (a, ga), (b, gb));
    }
    if ga == 0.0 {
        return Ok(a);
    }
    if gb == 0.0 {
        return Ok(b);
    }
    let (mut a, mut b, mut gb) = (a, b, gb);
    // Start from the end nearer the zero; its derivative is the one thing not yet known.
    let (mut x, mut gx) = if ga.abs() <= gb.abs() { (a, ga) } else { (b, gb) };
    let mut dx = g.slope_at(x)?;
    for _ in 0..POLISH_STEPS {
        if b - a <= 4.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
        let step = dx.map(|d| x - gx / d).filter(|c| *c > a && *c < b);
        if let Some(c) = step
            && (c - x).abs() <= CONVERGED * x.abs().max(1.0)
        {
            // Newton's step is at the eigen-solver's rounding: its next would be noise.
            return Ok(c);
        }
        let c = step.unwrap_or(0.5 * (a + b));
        let gc = (g.value)(c)?;
        if gc == 0.0 {
            return Ok(c);
        }
        if gc.signum() == gb.signum() {
            (b, gb) = (c, gc);
        } else {
            a = c;
        }
        (x, gx, dx) = (c, gc, g.slope_at(c)?);
    }
    Ok(x)
}
