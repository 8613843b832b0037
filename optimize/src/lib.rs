//! Truck design optimization: maximise the hunting speed over design variables with
//! bounds, subject to limits on other responses, by L-BFGS (argmin) on exact gradients.
//!
//! The objective is the onset speed of the first band that opens in the scan (with the
//! operating range held stable by a [`Damping`] constraint, that is the truck- or
//! body-hunting speed above it), from [`analysis::bands::scan`]; its gradient is the
//! crossing's implicit-function derivative ([`analysis::sensitivity::crossing_gradient`]),
//! one eigenvector solve per variable instead of a rescan per variable. Bounds are removed
//! by a change of variable (log-scale between positive bounds), constraints by a smooth
//! exterior quadratic penalty; several starts run in parallel and the best feasible one
//! wins ([`solve`]).
//!
//! Modules: [`variable`] (bounds and the change of variable), [`constraint`] (damping over
//! an operating range, RMS on a track class), [`problem`] (objective and penalty),
//! [`search`] (L-BFGS runs, starts, the best run, the Pareto trace).

pub mod constraint;
pub mod problem;
pub mod search;
pub mod variable;

pub use constraint::{Constraint, Damping, TrackRms, WheelLayout};
pub use problem::{Evaluation, FEASIBLE, OverAmplitudes, Problem};
pub use search::{Outcome, Run, best, multistart, pareto_limits, run, solve, starts};
pub use variable::Variable;

/// `A:B` as a speed range, m/s, with 0 ≤ A < B.
pub fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once(':').ok_or_else(|| format!("`{s}`: write FROM:TO in m/s"))?;
    let num = |x: &str| x.trim().parse::<f64>().map_err(|_| format!("`{x}` is not a number"));
    let (a, b) = (num(a)?, num(b)?);
    if !(a >= 0.0 && b > a && b.is_finite()) {
        return Err(format!("`{s}`: need 0 ≤ FROM < TO"));
    }
    Ok((a, b))
}

/// Every `step` m/s from `a` to `b` (both included).
pub fn speeds(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step).ceil().max(1.0) as usize;
    (0..=n).map(|i| (a + step * i as f64).min(b)).collect()
}
