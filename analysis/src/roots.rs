//! Scalar root finders on a function of speed (or any one parameter) known to change
//! sign in a bracket: the band scan's polishing and the quasi-linear scan's onsets.

use crate::AnalysisError;

/// Iterations of the bracketing root finders.
const POLISH_STEPS: usize = 40;

/// A zero of `g` between `a` and `b`, where it changes sign, by the Illinois variant of
/// regula falsi.
pub(crate) fn illinois(
    g: impl Fn(f64) -> Result<f64, AnalysisError>,
    (a, ga): (f64, f64),
    (b, gb): (f64, f64),
) -> Result<f64, AnalysisError> {
    if ga == 0.0 {
        return Ok(a);
    }
    if gb == 0.0 {
        return Ok(b);
    }
    let (mut a, mut b, mut ga, mut gb) = (a, b, ga, gb);
    let mut side = 0i8;
    for _ in 0..POLISH_STEPS {
        let c = (a * gb - b * ga) / (gb - ga);
        if !(c > a && c < b) || b - a <= 4.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
        let gc = g(c)?;
        if gc == 0.0 {
            return Ok(c);
        }
        if gc.signum() == gb.signum() {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    Ok(if ga.abs() < gb.abs() { a } else { b })
}
