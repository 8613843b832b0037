//! Stability versus forward speed (one parameter of the model, named by the caller): the
//! family of systems over speed, eigenvalues, root loci, and studies of many parameter
//! sets on all cores. The bands themselves are found in [`crate::bands`].

use super::bands::{self, ScanSpec, StabilityMap};
use super::{AnalysisError, Complex, Parametric, System};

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

    /// Index of the speed parameter.
    pub fn speed_index(&self) -> usize {
        self.speed
    }

    /// The model.
    pub fn model(&self) -> &'a dyn Parametric {
        self.model
    }

    /// The parameter values at speed `v`, m/s.
    pub fn values_at(&self, v: f64) -> Vec<f64> {
        let mut q = self.values.clone();
        q[self.speed] = v;
        q
    }

    /// The matrices at speed `v` ≥ 0, m/s, validated there: a model that divides by the
    /// speed (creep forces ∝ 1/V) names the problem at V = 0 instead of overflowing.
    pub fn at(&self, v: f64) -> Result<System, AnalysisError> {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(AnalysisError::BadArgument(format!("speed must be finite and ≥ 0, got {v}")));
        }
        let q = self.values_at(v);
        if v == 0.0 {
            let name = &self.model.param_names()[self.speed];
            self.model.validate(&q).map_err(|e| AnalysisError::InvalidParams(format!("at {name} = 0: {e}")))?;
        }
        Ok(self.model.assemble_unchecked(&q))
    }
}

/// State eigenvalues at speed `v`.
pub fn eigenvalues(f: &SpeedFamily<'_>, v: f64) -> Result<Vec<Complex<f64>>, AnalysisError> {
    Ok(f.at(v)?.state_matrix()?.complex_eigenvalues().iter().copied().collect())
}

/// Most speeds one scan evaluates (each is an eigenvalue problem): a bound on the time
/// any range can take.
pub const MAX_SCAN_STEPS: usize = 100_000;

/// The speed step of [`study`]'s scans, m/s.
pub const STUDY_STEP: f64 = 0.5;

/// The bisection bracket of [`study`]'s crossings before polishing, m/s.
pub const STUDY_TOL: f64 = 0.01;

/// A scan range that [`bands::scan`] accepts: 0 ≤ v_min < v_max, finite, a positive
/// step, and at most [`MAX_SCAN_STEPS`] speeds.
pub fn check_scan(v_min: f64, v_max: f64, step: f64) -> Result<(), AnalysisError> {
    if !(v_min >= 0.0 && v_max > v_min && v_max.is_finite() && step > 0.0) {
        return Err(AnalysisError::BadArgument(format!("need 0 ≤ vmin < vmax and a positive step (got {v_min}, {v_max}, {step})")));
    }
    if (v_max - v_min) / step > MAX_SCAN_STEPS as f64 {
        return Err(AnalysisError::BadArgument(format!(
            "a scan from {v_min} to {v_max} m/s in steps of {step} m/s has more than {MAX_SCAN_STEPS} speeds: narrow the range or take larger steps"
        )));
    }
    Ok(())
}

/// The outcome for one parameter set of a study.
pub type StudyResult = Result<StabilityMap, AnalysisError>;

/// The unstable bands of many parameter sets over `v_min..v_max` (grid [`STUDY_STEP`],
/// crossings bracketed to [`STUDY_TOL`] and polished), in parallel on all cores (one
/// worker per core pulls the next set, [`crate::parallel::map`]); `progress(done)` after each set.
pub fn study(sets: &[SpeedFamily<'_>], v_min: f64, v_max: f64, body: &[usize], progress: impl Fn(usize) + Sync) -> Vec<StudyResult> {
    let spec = ScanSpec { v_min, v_max, step: STUDY_STEP, tol: STUDY_TOL };
    crate::parallel::map(sets, |f| bands::scan(f, spec, body, |_| {}), progress)
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(AnalysisError::BadArgument("a study worker did not finish".into()))))
        .collect()
}
