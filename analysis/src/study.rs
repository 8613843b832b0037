//! Studies: the unstable bands of many parameter sets, each scanned over the same speed
//! range, in parallel on all cores.

use super::AnalysisError;
use super::bands::{self, ScanSpec, StabilityMap};
use super::stability::SpeedFamily;

/// The speed step of [`study`]'s scans, m/s.
pub const STUDY_STEP: f64 = 0.5;

/// The bisection bracket of [`study`]'s crossings before polishing, m/s.
pub const STUDY_TOL: f64 = 0.01;

/// The outcome for one parameter set of a study.
pub type StudyResult = Result<StabilityMap, AnalysisError>;

/// The unstable bands of many parameter sets over `v_min..v_max` (grid [`STUDY_STEP`],
/// crossings bracketed to [`STUDY_TOL`] and polished), in parallel on all cores (one
/// worker per core pulls the next set, [`crate::parallel::map`]); `progress(done)` after each set.
pub fn study(sets: &[SpeedFamily<'_>], v_min: f64, v_max: f64, body: &[usize], progress: impl Fn(usize) + Sync) -> Vec<StudyResult> {
    let spec = ScanSpec { v_min, v_max, step: STUDY_STEP, tol: STUDY_TOL };
    crate::parallel::map(sets, |f| bands::scan(f, spec, body, |_| {}), progress)
        .into_iter()
        .map(|r| r.unwrap_or(Err(AnalysisError::WorkerLost("a study"))))
        .collect()
}
