//! The quasi-linear scan over speed at one amplitude ([`scan`], [`scan_from`]): the
//! largest growth rate at each grid speed, each change of sign polished, the bands where
//! an oscillation of the stated amplitude grows.

use super::mode::QuasiMode;
use super::model::QuasiLinear;
use crate::AnalysisError;
use crate::scan::ScanSpec;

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
    /// `(grid speed, why)` for each seed whose mode could not be followed to its friction.
    pub unresolved: Vec<(f64, String)>,
    /// The consistent modes at each grid speed, by decreasing growth rate.
    pub modes: Vec<Vec<QuasiMode>>,
}

impl QuasiMap {
    /// The lowest speed at which an oscillation of the stated amplitude grows.
    pub fn critical(&self) -> Option<f64> {
        self.bands.first().map(|b| b.onset.unwrap_or(self.speeds[0]))
    }
}

/// The growth rate over `spec`'s grid, each change of sign polished to rounding level.
pub fn scan(q: &QuasiLinear<'_>, spec: ScanSpec, progress: impl Fn(usize)) -> Result<QuasiMap, AnalysisError> {
    scan_from(q, spec, &[], progress)
}

/// [`scan`], with the modes `nearby[i]` (those of a neighbouring amplitude at the same
/// grid speed, [`QuasiMap::modes`]) followed into each grid speed i too: continuation in
/// amplitude as well as in speed.
pub fn scan_from(
    q: &QuasiLinear<'_>,
    spec: ScanSpec,
    nearby: &[Vec<QuasiMode>],
    progress: impl Fn(usize),
) -> Result<QuasiMap, AnalysisError> {
    let speeds = spec.grid()?;
    let mut all: Vec<Vec<QuasiMode>> = Vec::with_capacity(speeds.len());
    let mut unresolved = Vec::new();
    for (i, &v) in speeds.iter().enumerate() {
        let mut previous: Vec<QuasiMode> = all.last().cloned().unwrap_or_default();
        previous.extend(nearby.get(i).into_iter().flatten().cloned());
        let at = q.at_from(v, &previous)?;

        unresolved.extend(at.unresolved.into_iter().map(|why| (v, why)));
        all.push(at.modes);
        progress(i);
    }
    let top: Vec<Option<QuasiMode>> = all.iter().map(|m| m.first().cloned()).collect();
    let growth: Vec<f64> = top.iter().map(|m| m.as_ref().map_or(f64::NEG_INFINITY, |m| m.eigenvalue.re)).collect();
    let frequency_hz = top.iter().map(|m| m.as_ref().map_or(f64::NAN, QuasiMode::frequency_hz)).collect();
    // Between grid speeds, the modes of the lower one are followed too.
    let at_between =
        |v: f64, k: usize| -> Result<Option<QuasiMode>, AnalysisError> { Ok(q.at_from(v, &all[k - 1])?.modes.into_iter().next()) };
    let edge = |k: usize| -> Result<f64, AnalysisError> {
        let (a, b) = (speeds[k - 1], speeds[k]);
        let (ga, gb) = (growth[k - 1], growth[k]);
        if !(ga.is_finite() && gb.is_finite()) {
            return Ok(if ga.is_finite() { a } else { b });
        }
        let sigma = |v: f64| -> Result<f64, AnalysisError> { Ok(at_between(v, k)?.map_or(f64::NEG_INFINITY, |m| m.eigenvalue.re)) };
        crate::roots::illinois(sigma, (a, ga), (b, gb))
    };
    let mut bands = Vec::new();
    let mut open: Option<(Option<f64>, QuasiMode)> = None;
    for k in 0..speeds.len() {
        let up = growth[k] > 0.0;
        match (open.take(), up) {
            (None, true) => {
                let onset = if k == 0 { None } else { Some(edge(k)?) };
                let mode = match onset {
                    Some(v) => at_between(v, k)?.or_else(|| top[k].clone()),
                    None => top[k].clone(),
                };
                open = mode.map(|m| (onset, m));
            }
            (Some((onset, mode)), false) => {
                let end = edge(k)?;
                bands.push(QuasiBand { onset, end: Some(end), mode });
            }
            (still, _) => open = still,
        }
    }
    if let Some((onset, mode)) = open {
        bands.push(QuasiBand { onset, end: None, mode });
    }
    Ok(QuasiMap { amplitude: q.amplitude(), speeds, growth, frequency_hz, bands, unresolved, modes: all })
}
