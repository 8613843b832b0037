//! What a speed scan covers: the range, the grid step and the bisection bracket
//! ([`ScanSpec`], with the tools' defaults in [`ScanSpec::DEFAULT`]), and the bound on
//! its size. The linear band scan, the quasi-linear scan, the limit cycles, studies and
//! the optimiser all take it.

use crate::AnalysisError;

/// Where to scan and how finely: speeds `v_min..=v_max` (v_min ≥ 0) every `step`, each
/// change of the unstable count bisected to `tol` and then polished.
#[derive(Debug, Clone, Copy)]
pub struct ScanSpec {
    /// Lowest speed, m/s.
    pub v_min: f64,
    /// Highest speed, m/s.
    pub v_max: f64,
    /// Grid step, m/s: bands narrower than this may be missed.
    pub step: f64,
    /// Bisection bracket, m/s, before polishing.
    pub tol: f64,
}

impl ScanSpec {
    /// What `eom stability` and the Python package scan when not told otherwise: 1 to 60
    /// m/s every 0.5 m/s, each crossing bisected to 0.01 m/s before it is polished.
    pub const DEFAULT: ScanSpec = ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 };

    /// The grid of speeds (the last one `v_max`), after [`check_scan`].
    pub fn grid(&self) -> Result<Vec<f64>, AnalysisError> {
        check_scan(self.v_min, self.v_max, self.step)?;
        if !(self.tol > 0.0 && self.tol.is_finite()) {
            return Err(AnalysisError::OutOfRange(format!("need a positive tolerance, got {}", self.tol)));
        }
        let n = ((self.v_max - self.v_min) / self.step).ceil() as usize + 1;
        Ok((0..n).map(|i| (self.v_min + self.step * i as f64).min(self.v_max)).collect())
    }
}

/// Most speeds one scan evaluates (each is an eigenvalue problem): a bound on the time
/// any range can take.
pub const MAX_SCAN_STEPS: usize = 100_000;

/// A scan range that [`crate::bands::scan`] accepts: 0 ≤ v_min < v_max, finite, a positive
/// step, and at most [`MAX_SCAN_STEPS`] speeds.
pub fn check_scan(v_min: f64, v_max: f64, step: f64) -> Result<(), AnalysisError> {
    if !(v_min >= 0.0 && v_max > v_min && v_max.is_finite() && step > 0.0) {
        return Err(AnalysisError::OutOfRange(format!("need 0 ≤ vmin < vmax and a positive step (got {v_min}, {v_max}, {step})")));
    }
    if (v_max - v_min) / step > MAX_SCAN_STEPS as f64 {
        return Err(AnalysisError::TooLarge(format!(
            "a scan from {v_min} to {v_max} m/s in steps of {step} m/s has more than {MAX_SCAN_STEPS} speeds: narrow the range or take larger steps"
        )));
    }
    Ok(())
}
