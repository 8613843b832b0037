//! Limit cycles: the bifurcation diagram of a model with friction elements and
//! amplitude-dependent parameters ([`crate::amplitude`]) — limit-cycle amplitude versus
//! speed — and its lowest speed, the nonlinear critical speed.
//!
//! At an amplitude A of the reference combination r·q the model is harmonically
//! linearised ([`crate::quasi_linear`]: each friction element at its describing function
//! in the mode, each law's parameter at its table value for the amplitude of its
//! coordinate); a limit cycle of amplitude A is a speed where that system's least damped
//! consistent mode has σ = 0. The first amplitude is scanned over the whole speed range;
//! each later one is scanned with the least damped mode of the previous amplitude at each
//! grid speed followed into it (Newton's method on the harmonic balance,
//! [`quasi_linear::scan_from`]), and every zero of σ is polished to rounding level.
//! Consecutive points of one kind (an onset: σ rising through zero with speed, or an
//! end) of one mode (frequencies within a quarter) are joined into branches by the
//! nearest speed to the branch's prediction. A
//! point's stability is the sign of ∂σ/∂A at its speed (central differences of σ
//! re-solved by Newton at A(1 ± 1e-4)): growth that falls as the amplitude grows
//! returns a disturbed cycle to it (stable); growth that rises sends it away (unstable).
//!
//! A law's amplitude in a mode is that of its coordinate. A law of the reference's own
//! coordinate has its value fixed at each amplitude (set in the set, the balance the
//! quasi-linear one); a law of another coordinate (the aft truck's conicity of its own
//! lateral amplitude when the fore truck's is stated) is solved in the balance with the
//! mode, at that coordinate's amplitude in it ([`QuasiLinear::with_laws`]).

use super::amplitude::AmplitudeLaw;
use super::bands::{self, ScanSpec};
use super::quasi_linear::{self, QuasiLinear, QuasiMap, QuasiMode};
use super::stability::SpeedFamily;
use super::{AnalysisError, ValidSet};
use nalgebra::DVector;

/// Points at consecutive amplitudes whose frequencies differ by less than this share
/// (relative) can be one mode's branch.
const SAME_MODE: f64 = 0.25;

/// Relative step in amplitude of the stability derivative ∂σ/∂A.
const AMPLITUDE_STEP: f64 = 1e-4;

/// One limit cycle: a speed at which the oscillation of one amplitude neither grows nor
/// decays.
#[derive(Debug, Clone, PartialEq)]
pub struct CyclePoint {
    /// Amplitude of the reference, m or rad.
    pub amplitude: f64,
    /// Speed, m/s.
    pub speed: f64,
    /// Whether σ rises through zero here as the speed rises (an onset) or falls (an end).
    pub onset: bool,
    /// ∂σ/∂A at this speed, 1/s per unit of amplitude (NaN where the mode could not be
    /// followed to the neighbouring amplitudes).
    pub growth_slope: f64,
    /// Its mode (σ = 0 to rounding level).
    pub mode: QuasiMode,
}

impl CyclePoint {
    /// Stable: σ falls as the amplitude grows (∂σ/∂A < 0). None where ∂σ/∂A is unknown or
    /// zero (neutral: neither).
    pub fn stable(&self) -> Option<bool> {
        (self.growth_slope.is_finite() && self.growth_slope != 0.0).then_some(self.growth_slope < 0.0)
    }

    /// `stable` (∂σ/∂A < 0), `unstable` (> 0), `neutral` (= 0: the growth rate does not
    /// change with the amplitude here, as where a table is held constant) or `unknown`.
    pub fn stability(&self) -> &'static str {
        let s = self.growth_slope;
        if s < 0.0 {
            "stable"
        } else if s > 0.0 {
            "unstable"
        } else if s == 0.0 {
            "neutral"
        } else {
            "unknown"
        }
    }
}

/// The bifurcation diagram over the amplitudes asked.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagram {
    /// The amplitudes, increasing.
    pub amplitudes: Vec<f64>,
    /// The quasi-linear map at each amplitude.
    pub maps: Vec<QuasiMap>,
    /// Branches: indices (amplitude, point) into `points`, by increasing amplitude.
    pub branches: Vec<Vec<usize>>,
    /// Every limit cycle found.
    pub points: Vec<CyclePoint>,
    /// The first onset of the linear model with every law at rest (friction omitted), m/s.
    pub linear_critical: Option<f64>,
    /// The laws solved with the mode (of a coordinate other than the reference), in the
    /// order of each point's `mode.laws`.
    pub in_mode: Vec<AmplitudeLaw>,
}

impl Diagram {
    /// The nonlinear critical speed: the lowest speed of any limit cycle found, and its
    /// point. (An oscillation of that amplitude is self-sustained there, below any speed
    /// at which the linear model is unstable if the branch bends back.)
    pub fn nonlinear_critical(&self) -> Option<&CyclePoint> {
        self.points.iter().min_by(|a, b| a.speed.total_cmp(&b.speed))
    }

    /// Each law solved with the mode at cycle `p`: the law, its coordinate's amplitude in
    /// the mode (the shape is scaled to the reference's amplitude) and the parameter's
    /// value there, in the order of [`Diagram::in_mode`].
    pub fn laws_in_mode<'d>(&'d self, p: &CyclePoint) -> Vec<(&'d AmplitudeLaw, f64, f64)> {
        self.in_mode.iter().zip(&p.mode.laws).map(|(l, &value)| (l, p.mode.shape[l.coord].norm(), value)).collect()
    }

    /// The seeds that could not be followed, by (amplitude, speed).
    pub fn unresolved(&self) -> Vec<(f64, f64, &str)> {
        self.maps.iter().flat_map(|m| m.unresolved.iter().map(move |(v, why)| (m.amplitude, *v, why.as_str()))).collect()
    }
}

/// What the diagram is asked: the set, its speed parameter, the reference combination
/// and its amplitudes (increasing, > 0), the laws, and the speed grid.
#[derive(Debug, Clone)]
pub struct DiagramSpec<'a> {
    /// The speed parameter's name.
    pub speed: &'a str,
    /// One weight per coordinate.
    pub reference: DVector<f64>,
    /// Amplitudes of the reference, increasing, > 0.
    pub amplitudes: Vec<f64>,
    /// The set's amplitude-dependent parameters.
    pub laws: &'a [AmplitudeLaw],
    /// The speed grid of each amplitude's scan.
    pub scan: ScanSpec,
}

/// Each law's amplitude per unit amplitude of the reference where its coordinate's weight
/// is the reference's only one (the law is then set in the set at each amplitude); None
/// for a law of another coordinate, solved in the balance at that coordinate's own
/// amplitude in the mode ([`QuasiLinear::with_laws`]).
fn law_ratios(reference: &DVector<f64>, laws: &[AmplitudeLaw]) -> Vec<Option<f64>> {
    laws.iter()
        .map(|law| {
            let own = reference.get(law.coord).copied().unwrap_or(0.0);
            let alone = reference.iter().enumerate().all(|(i, w)| i == law.coord || *w == 0.0);
            (own != 0.0 && alone).then(|| 1.0 / own.abs())
        })
        .collect()
}

/// The laws solved in the balance: those without a ratio.
fn in_balance(laws: &[AmplitudeLaw], ratios: &[Option<f64>]) -> Vec<AmplitudeLaw> {
    laws.iter().zip(ratios).filter(|(_, r)| r.is_none()).map(|(l, _)| l.clone()).collect()
}

/// The set harmonically linearised at amplitude `a` of `reference`, and the laws its
/// balance solves: each law of the reference's own coordinate at its value there, each
/// other law at its value at `a` (where the balance starts it) and returned for
/// [`QuasiLinear::with_laws`]; validated (a table value the model refuses is named with
/// its amplitude).
pub fn linearised_at<'m>(
    set: &ValidSet<'m>,
    laws: &[AmplitudeLaw],
    reference: &DVector<f64>,
    a: f64,
) -> Result<(ValidSet<'m>, Vec<AmplitudeLaw>), AnalysisError> {
    quasi_linear::check_amplitude(a)?;
    let ratios = law_ratios(reference, laws);
    Ok((set_at(set, laws, &ratios, a)?, in_balance(laws, &ratios)))
}

/// The set at amplitude `a` of the reference: each law's parameter at its value there (a
/// law of another coordinate at its value at `a`, the balance's start), validated.
fn set_at<'m>(set: &ValidSet<'m>, laws: &[AmplitudeLaw], ratios: &[Option<f64>], a: f64) -> Result<ValidSet<'m>, AnalysisError> {
    if laws.is_empty() {
        return Ok(set.clone());
    }
    let mut values = set.values().to_vec();
    for (law, ratio) in laws.iter().zip(ratios) {
        values[law.param] = law.value(a * ratio.unwrap_or(1.0));
    }
    ValidSet::new(set.model(), values).map_err(|e| AnalysisError::InvalidParams(format!("at amplitude {a}: {e}")))
}

/// The diagram of `set` as `spec` asks.
pub fn diagram(set: &ValidSet<'_>, spec: &DiagramSpec<'_>, progress: impl Fn(usize)) -> Result<Diagram, AnalysisError> {
    check_amplitudes(&spec.amplitudes)?;
    crate::amplitude::require_dependence(set.model(), set.values(), spec.laws, "the amplitudes")?;
    crate::amplitude::refuse_law_on_speed(spec.laws, set.model().param(spec.speed)?, spec.speed)?;
    let ratios = law_ratios(&spec.reference, spec.laws);
    let balance_laws = in_balance(spec.laws, &ratios);
    let mut maps = Vec::with_capacity(spec.amplitudes.len());
    let mut points = Vec::new();
    let mut previous: Vec<Vec<QuasiMode>> = Vec::new();
    for (i, &a) in spec.amplitudes.iter().enumerate() {
        let family = SpeedFamily::of(set_at(set, spec.laws, &ratios, a)?, spec.speed)?;
        let q = QuasiLinear::new(&family, spec.reference.clone(), a)?.with_laws(balance_laws.clone());
        let map = quasi_linear::scan_from(&q, spec.scan, &previous, |_| {})?;
        for band in &map.bands {
            for (speed, onset) in [(band.onset, true), (band.end, false)] {
                let Some(speed) = speed else { continue };
                let mode = q.follow(speed, &band.mode)?.unwrap_or_else(|| band.mode.clone());
                let growth_slope = slope(set, spec, &ratios, a, speed, &mode)?;
                points.push((i, CyclePoint { amplitude: a, speed, onset, growth_slope, mode }));
            }
        }
        // Only the least damped mode of each grid speed is carried into the next amplitude:
        // the balance has many consistent solutions (a mode in each of its elements'
        // stick/slip patterns), and carrying all of them multiplied them amplitude by
        // amplitude (hundreds per speed on the friction car).
        previous = map.modes.iter().map(|m| m.iter().take(1).cloned().collect()).collect();
        // The other modes of each grid speed are not kept: a diagram of many amplitudes
        // held them all (11.5 MB per amplitude on the friction car).
        let mut map = map;
        map.modes = Vec::new();
        maps.push(map);
        progress(i);
    }
    let branches = join(&points, &spec.amplitudes);
    let points: Vec<CyclePoint> = points.into_iter().map(|(_, p)| p).collect();
    let linear_critical = linear_critical(set, spec, &ratios)?;
    Ok(Diagram { amplitudes: spec.amplitudes.clone(), maps, branches, points, linear_critical, in_mode: balance_laws })
}

pub fn check_amplitudes(amplitudes: &[f64]) -> Result<(), AnalysisError> {
    if amplitudes.is_empty() || amplitudes.iter().any(|a| !(a.is_finite() && *a > 0.0)) {
        return Err(AnalysisError::OutOfRange(format!("amplitudes must be finite and > 0, got {amplitudes:?}")));
    }
    if amplitudes.windows(2).any(|w| w[1] <= w[0]) {
        return Err(AnalysisError::OutOfRange("amplitudes must increase".into()));
    }
    amplitudes.iter().try_for_each(|a| quasi_linear::check_amplitude(*a))
}

/// ∂σ/∂A at (`speed`, `a`) of the mode `mode`: σ re-solved by Newton's method at
/// a(1 ± [`AMPLITUDE_STEP`]) with the laws there (NaN where it does not converge).
fn slope(
    set: &ValidSet<'_>,
    spec: &DiagramSpec<'_>,
    ratios: &[Option<f64>],
    a: f64,
    speed: f64,
    mode: &QuasiMode,
) -> Result<f64, AnalysisError> {
    let sigma = |b: f64| -> Result<Option<f64>, AnalysisError> {
        let family = SpeedFamily::of(set_at(set, spec.laws, ratios, b)?, spec.speed)?;
        let q = QuasiLinear::new(&family, spec.reference.clone(), b)?.with_laws(in_balance(spec.laws, ratios));
        Ok(q.follow(speed, mode)?.map(|m| m.eigenvalue.re))
    };
    let h = AMPLITUDE_STEP * a;
    Ok(match (sigma(a + h)?, sigma(a - h)?) {
        (Some(up), Some(down)) => (up - down) / (2.0 * h),
        _ => f64::NAN,
    })
}

/// Joins points of consecutive amplitudes into branches: each branch takes the point of
/// its kind at the next amplitude nearest its predicted speed (linear extrapolation of
/// its last two points) whose frequency is within [`SAME_MODE`] of its own; the points
/// no branch takes start new ones.
fn join(points: &[(usize, CyclePoint)], amplitudes: &[f64]) -> Vec<Vec<usize>> {
    let mut branches: Vec<Vec<usize>> = Vec::new();
    for (k, &a) in amplitudes.iter().enumerate() {
        let here: Vec<usize> = (0..points.len()).filter(|&j| points[j].0 == k).collect();
        let mut taken = vec![false; points.len()];
        for branch in branches.iter_mut() {
            let Some(&last) = branch.last() else { continue };
            if points[last].0 + 1 != k {
                continue;
            }
            let predicted = predict(points, branch, a);
            let near = |j: usize| (points[j].1.speed - predicted).abs();
            let best = here
                .iter()
                .copied()
                .filter(|&j| !taken[j] && points[j].1.onset == points[last].1.onset)
                .min_by(|&x, &y| near(x).total_cmp(&near(y)));
            let f_last = points[last].1.mode.frequency_hz();
            let same_mode = |j: usize| (points[j].1.mode.frequency_hz() - f_last).abs() <= SAME_MODE * f_last;
            if let Some(j) = best.filter(|&j| same_mode(j)) {
                taken[j] = true;
                branch.push(j);
            }
        }
        branches.extend(here.iter().filter(|&&j| !taken[j]).map(|&j| vec![j]));
    }
    branches
}

/// The branch's speed extrapolated linearly in amplitude to `a` (its last speed if it
/// has one point).
fn predict(points: &[(usize, CyclePoint)], branch: &[usize], a: f64) -> f64 {
    let last = &points[branch[branch.len() - 1]].1;
    match branch.len() {
        1 => last.speed,
        n => {
            let before = &points[branch[n - 2]].1;
            last.speed + (last.speed - before.speed) * (a - last.amplitude) / (last.amplitude - before.amplitude)
        }
    }
}

/// The first onset of the linear model with every law at rest.
fn linear_critical(set: &ValidSet<'_>, spec: &DiagramSpec<'_>, ratios: &[Option<f64>]) -> Result<Option<f64>, AnalysisError> {
    let rest = set_at(set, spec.laws, ratios, 0.0)?;
    let family = SpeedFamily::of(rest, spec.speed)?;
    let map = bands::scan(&family, spec.scan, &[], |_| {})?;
    Ok(map.critical().map(|b| b.from(spec.scan.v_min)))
}
