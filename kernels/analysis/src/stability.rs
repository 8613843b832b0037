//! Hunting stability of models with creep forces: eigenvalues versus forward speed (one
//! parameter of the model, named by the caller), and the critical speed — the lowest
//! speed at which a damped eigenvalue enters the right half plane — found by a grid scan
//! and bisection.

use super::modes::{self, ModeLabel};
use super::{AnalysisError, Complex, Parametric, System};
use nalgebra::DVector;

/// A validated parameter set of a model with one parameter, the speed, left free.
#[derive(Clone)]
pub struct SpeedFamily<'a> {
    model: &'a dyn Parametric,
    values: Vec<f64>,
    speed: usize,
}

impl std::fmt::Debug for SpeedFamily<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpeedFamily").field("model", &self.model.name()).field("values", &self.values).field("speed", &self.speed).finish()
    }
}

impl<'a> SpeedFamily<'a> {
    /// `values` of `model` with the parameter `speed` (in m/s) free; the set is validated
    /// here with its own speed value, and at every speed the matrices are checked.
    pub fn new(model: &'a dyn Parametric, values: Vec<f64>, speed: &str) -> Result<SpeedFamily<'a>, AnalysisError> {
        let index = model
            .param(speed)
            .map_err(|_| AnalysisError::BadArgument(format!("model `{}` has no speed parameter `{speed}`", model.name())))?;
        if values.len() != model.param_names().len() {
            return Err(AnalysisError::BadArgument(format!(
                "{} takes {} parameter values, got {}",
                model.name(),
                model.param_names().len(),
                values.len()
            )));
        }
        model.validate(&values).map_err(AnalysisError::InvalidParams)?;
        Ok(SpeedFamily { model, values, speed: index })
    }

    /// The parameter values (the speed's is the one given to [`SpeedFamily::new`]).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The matrices at speed `v`, m/s.
    pub fn at(&self, v: f64) -> Result<System, AnalysisError> {
        if !(v > 0.0 && v.is_finite()) {
            return Err(AnalysisError::BadArgument(format!("speed must be positive, got {v}")));
        }
        let mut q = self.values.clone();
        q[self.speed] = v;
        Ok(self.model.assemble_unchecked(&q))
    }
}

/// State eigenvalues at speed `v`.
pub fn eigenvalues(f: &SpeedFamily<'_>, v: f64) -> Result<Vec<Complex<f64>>, AnalysisError> {
    Ok(f.at(v)?.state_matrix()?.complex_eigenvalues().iter().copied().collect())
}

/// The eigenvalue with the largest real part, ignoring roots at rounding level.
pub fn least_stable(ev: &[Complex<f64>]) -> Option<Complex<f64>> {
    let scale = ev.iter().map(|l| l.norm()).fold(0.0, f64::max);
    ev.iter().copied().filter(|l| !modes::is_rigid(*l, scale)).max_by(|a, b| a.re.total_cmp(&b.re))
}

/// The onset of instability.
#[derive(Debug, Clone)]
pub struct CriticalSpeed {
    /// Speed, m/s, within the requested tolerance.
    pub speed: f64,
    /// The eigenvalue crossing into the right half plane, at `speed`.
    pub eigenvalue: Complex<f64>,
    /// Its frequency, Hz.
    pub frequency_hz: f64,
    /// Its mode.
    pub label: ModeLabel,
    /// Its shape (coordinate part, unit kinetic norm), for a tool to name the mode.
    pub shape: DVector<Complex<f64>>,
}

/// Most speeds one scan evaluates (each is an eigenvalue problem): a bound on the time
/// any range can take.
pub const MAX_SCAN_STEPS: usize = 100_000;

/// The speed step of [`study`]'s scans, m/s.
pub const STUDY_STEP: f64 = 0.5;

/// A scan range that [`critical_speed`] accepts: 0 < v_min < v_max, finite, a positive
/// step, and at most [`MAX_SCAN_STEPS`] speeds.
pub fn check_scan(v_min: f64, v_max: f64, step: f64) -> Result<(), AnalysisError> {
    if !(v_min > 0.0 && v_max > v_min && v_max.is_finite() && step > 0.0) {
        return Err(AnalysisError::BadArgument(format!("need 0 < vmin < vmax and a positive step (got {v_min}, {v_max}, {step})")));
    }
    if (v_max - v_min) / step > MAX_SCAN_STEPS as f64 {
        return Err(AnalysisError::BadArgument(format!(
            "a scan from {v_min} to {v_max} m/s in steps of {step} m/s has more than {MAX_SCAN_STEPS} speeds: narrow the range or take larger steps"
        )));
    }
    Ok(())
}

/// Scans `v_min..=v_max` in steps of `step`, then bisects to `tol` m/s.
/// `None` when the model is stable over the whole range; `v_min` itself when it is
/// already unstable there.
pub fn critical_speed(f: &SpeedFamily<'_>, v_min: f64, v_max: f64, step: f64, tol: f64) -> Result<Option<CriticalSpeed>, AnalysisError> {
    check_scan(v_min, v_max, step)?;
    if tol.is_nan() || tol <= 0.0 {
        return Err(AnalysisError::BadArgument(format!("need a positive tolerance, got {tol}")));
    }
    if growth(f, v_min)? > 0.0 {
        return onset(f, v_min);
    }
    let mut lo = v_min;
    let steps = ((v_max - v_min) / step).ceil() as usize;
    for k in 1..=steps {
        let hi = (v_min + k as f64 * step).min(v_max);
        if growth(f, hi)? > 0.0 {
            return refine(f, lo, hi, tol);
        }
        lo = hi;
    }
    Ok(None)
}

/// Largest real part of the non-rigid roots at speed `v`.
fn growth(f: &SpeedFamily<'_>, v: f64) -> Result<f64, AnalysisError> {
    Ok(least_stable(&eigenvalues(f, v)?).map_or(f64::NEG_INFINITY, |l| l.re))
}

/// Bisects between a stable speed `lo` and an unstable speed `hi` down to `tol` m/s
/// (for callers that scanned the speeds themselves, e.g. while drawing a root locus).
pub fn refine(f: &SpeedFamily<'_>, mut lo: f64, mut hi: f64, tol: f64) -> Result<Option<CriticalSpeed>, AnalysisError> {
    if !(tol > 0.0 && lo < hi) {
        return Err(AnalysisError::BadArgument(format!("need lo < hi and a positive tolerance (got {lo}, {hi}, {tol})")));
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if growth(f, mid)? > 0.0 { hi = mid } else { lo = mid }
    }
    onset(f, hi)
}

/// The least stable mode at speed `v`, as the onset of instability.
pub fn onset(f: &SpeedFamily<'_>, v: f64) -> Result<Option<CriticalSpeed>, AnalysisError> {
    let sys = f.at(v)?;
    let damped = modes::damped(&sys)?;
    let Some(mode) = damped.into_iter().max_by(|a, b| a.eigenvalue.re.total_cmp(&b.eigenvalue.re)) else { return Ok(None) };
    Ok(Some(CriticalSpeed {
        speed: v,
        eigenvalue: mode.eigenvalue,
        frequency_hz: mode.damped_frequency_hz,
        label: mode.label,
        shape: mode.shape,
    }))
}

/// Eigenvalues (Im ≥ 0) at each speed: the root locus.
pub fn root_locus(f: &SpeedFamily<'_>, speeds: &[f64]) -> Result<Vec<Vec<Complex<f64>>>, AnalysisError> {
    speeds.iter().map(|&v| Ok(eigenvalues(f, v)?.into_iter().filter(|l| l.im >= 0.0).collect())).collect()
}

/// The outcome for one parameter set of a study.
pub type StudyResult = Result<Option<CriticalSpeed>, AnalysisError>;

/// Critical speeds of many parameter sets, in parallel on all cores (one worker per
/// core pulls the next set); `progress(done)` is called after each set, from the workers.
pub fn study(sets: &[SpeedFamily<'_>], v_min: f64, v_max: f64, progress: impl Fn(usize) + Sync) -> Vec<StudyResult> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(sets.len().max(1));
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<StudyResult>>> = sets.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= sets.len() {
                        break;
                    }
                    let r = critical_speed(&sets[i], v_min, v_max, STUDY_STEP, 0.05);
                    if let Ok(mut slot) = slots[i].lock() {
                        *slot = Some(r);
                    }
                    progress(done.fetch_add(1, Ordering::Relaxed));
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|s| s.into_inner().ok().flatten().unwrap_or_else(|| Err(AnalysisError::BadArgument("a study worker did not finish".into()))))
        .collect()
}
