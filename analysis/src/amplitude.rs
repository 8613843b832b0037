//! Amplitude-dependent parameters: a parameter whose value depends on the amplitude of one
//! coordinate of the model, given as a table of (amplitude, value) pairs — the railway's
//! equivalent conicity versus wheelset lateral amplitude (UIC 519, EN 15302) is the case
//! in point.
//!
//! The table states the *equivalent* value at each amplitude: the value the harmonically
//! linearised model takes when that coordinate oscillates with that amplitude, as an
//! equivalent conicity is. Between points it is interpolated linearly, below the first held
//! at its value; beyond the last the instantaneous law (below) is held at its last value
//! and the equivalent value is that law's describing function, so that the harmonic
//! analyses and a time response extrapolate one and the same way.
//! A time-domain integration needs the *instantaneous* law g(|x|) whose describing
//! function is the table: for a term p·x, the first harmonic of g(|A sin θ|)·A sin θ is
//! A·(4/π)∫₀^{π/2} g(A sin θ) sin²θ dθ, so the table's p(A) = (4/π)∫₀^{π/2} g(A sin θ)
//! sin²θ dθ, an Abel equation in g; [`AmplitudeLaw::instantaneous`] solves it for a g
//! piecewise linear on the table's amplitudes (exact at every table amplitude).

use nalgebra::DVector;

/// How a table is read between its points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise linear in the amplitude; constant beyond the first and last point.
    Linear,
}

impl Interpolation {
    /// Its name as a parameter file writes it.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
        }
    }
}

/// A parameter's value as a function of the amplitude of one coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeLaw {
    /// The parameter's index.
    pub param: usize,
    /// The parameter's name.
    pub name: String,
    /// The coordinate whose amplitude it depends on.
    pub of: String,
    /// That coordinate's index.
    pub coord: usize,
    /// (amplitude ≥ 0, value), amplitudes strictly increasing, every number finite.
    pub points: Vec<(f64, f64)>,
    /// How the table is read between its points.
    pub interpolation: Interpolation,
}

/// Refuses an amplitude analysis of a set (`values` of `model`) on which nothing depends
/// on amplitude: no friction element and no amplitude law (`option`: the option that
/// asked, as its front end spells it).
pub fn require_dependence(
    model: &dyn crate::Parametric,
    values: &[f64],
    laws: &[AmplitudeLaw],
    option: &str,
) -> Result<(), crate::AnalysisError> {
    if model.friction_unchecked(values).is_empty() && laws.is_empty() {
        return Err(crate::AnalysisError::Unsupported(format!(
            "model `{}` with this set has neither friction elements nor amplitude-dependent parameters — nothing depends on amplitude, for {option} it has none: drop {option}, or give a parameter as a table of its amplitude",
            model.name()
        )));
    }
    Ok(())
}

/// Refuses a law on the speed parameter `speed` (index `index`) of a scan over speed: the
/// scan sets the speed at every grid point, so the law's table would be read and then
/// silently overridden.
pub fn refuse_law_on_speed(laws: &[AmplitudeLaw], index: usize, speed: &str) -> Result<(), crate::AnalysisError> {
    match laws.iter().find(|l| l.param == index) {
        Some(l) => Err(crate::AnalysisError::Unsupported(format!(
            "`{speed}` is the speed the scan varies, but the set gives it as a table of the amplitude of `{}`: give it as a number",
            l.of
        ))),
        None => Ok(()),
    }
}

/// The coordinate whose amplitude a request states: `of` if it names one, else the
/// coordinate of the set's amplitude laws when they are all of one. `option` is how the
/// caller spells the option in its messages (`--of`, `of`): with no `of`, laws of two or
/// more coordinates (each truck's conicity of its own lateral motion) or no laws at all
/// are refused, never silently read as the first law's.
pub fn reference_coordinate(
    sys: &crate::System,
    of: Option<&str>,
    laws: &[AmplitudeLaw],
    option: &str,
) -> Result<usize, crate::AnalysisError> {
    if let Some(of) = of {
        return sys.coord(of);
    }
    let mut coords: Vec<&str> = laws.iter().map(|l| l.of.as_str()).collect();
    coords.dedup();
    match coords[..] {
        [one] => sys.coord(one),
        [] => Err(crate::AnalysisError::Unsupported(format!(
            "the amplitudes need the coordinate they are of: name it with {option} (the set has no amplitude-dependent parameter whose coordinate would be the default)"
        ))),
        _ => {
            let mut all = coords.clone();
            all.sort_unstable();
            all.dedup();
            Err(crate::AnalysisError::Unsupported(format!(
                "the set's amplitude-dependent parameters are of {} coordinates ({}): name the one whose amplitudes these are with {option}",
                all.len(),
                all.join(", ")
            )))
        }
    }
}

/// Points per table interval at which the instantaneous law's describing function is
/// made equal to the table.
const SUBDIVISIONS: usize = 8;

/// Most points a table may hold (the instantaneous law's solve is cubic in them).
pub const MAX_POINTS: usize = 200;

impl AmplitudeLaw {
    /// A law, or why the table is not one (fewer than two points, an amplitude negative or
    /// not increasing, a number not finite, more than [`MAX_POINTS`]).
    pub fn new(
        (param, name): (usize, &str),
        (coord, of): (usize, &str),
        points: Vec<(f64, f64)>,
        interpolation: Interpolation,
    ) -> Result<AmplitudeLaw, String> {
        if points.len() < 2 || points.len() > MAX_POINTS {
            return Err(format!("a table needs 2 to {MAX_POINTS} (amplitude, value) pairs, found {}", points.len()));
        }
        if let Some((a, v)) = points.iter().find(|(a, v)| !(a.is_finite() && v.is_finite())) {
            return Err(format!("the pair ({a}, {v}) is not finite"));
        }
        if let Some((a, _)) = points.iter().find(|(a, _)| *a < 0.0) {
            return Err(format!("the amplitude {a} is negative: amplitudes are ≥ 0"));
        }
        if let Some(w) = points.windows(2).find(|w| w[1].0 <= w[0].0) {
            return Err(format!("amplitudes must increase strictly: {} follows {}", w[1].0, w[0].0));
        }
        Ok(AmplitudeLaw { param, name: name.into(), of: of.into(), coord, points, interpolation })
    }

    /// The equivalent value at amplitude `a` ≥ 0: the table (held at its first value below
    /// it); beyond its last amplitude, the describing function of the instantaneous law,
    /// which is held there — the one extrapolation a time response and the harmonic
    /// analyses share (holding the table's last value instead made a cycle of 12 mm in the
    /// diagram settle at 8.5 mm in the time domain).
    pub fn value(&self, a: f64) -> f64 {
        if a.is_nan() {
            return f64::NAN;
        }
        let last = self.points[self.points.len() - 1].0;
        if a <= last {
            return linear(&self.points, a);
        }
        let (knots, g): (Vec<f64>, Vec<f64>) = self.instantaneous().into_iter().unzip();
        describing(&knots, &g, a)
    }

    /// d(value)/d(amplitude) at `a` ≥ 0: the slope of the table's interval holding `a`
    /// (the interval above at a table point; zero below the table; beyond it the
    /// describing function's, by a central difference).
    pub fn slope(&self, a: f64) -> f64 {
        let points = &self.points;
        let last = points[points.len() - 1].0;
        if a >= last {
            let h = 1e-6 * a.max(last);
            return (self.value(a + h) - self.value((a - h).max(last))) / (a + h - (a - h).max(last));
        }
        if a < points[0].0 {
            return 0.0;
        }
        let k = points.partition_point(|p| p.0 <= a);
        let ((a0, v0), (a1, v1)) = (points[k - 1], points[k]);
        (v1 - v0) / (a1 - a0)
    }

    /// The value the linear analyses take: the law at zero amplitude.
    pub fn at_rest(&self) -> f64 {
        self.value(0.0)
    }

    /// The instantaneous law g(|x|), piecewise linear on the table's amplitudes (with 0
    /// added in front when the table starts later) each interval cut in [`SUBDIVISIONS`],
    /// whose describing function equals the table at every one of those amplitudes;
    /// constant beyond the last.
    pub fn instantaneous(&self) -> Vec<(f64, f64)> {
        let mut table: Vec<f64> = self.points.iter().map(|p| p.0).collect();
        if table[0] > 0.0 {
            table.insert(0, 0.0);
        }
        // Matched at SUBDIVISIONS points per table interval, so that between the table's
        // points too the describing function follows the table to a fraction of its change.
        let mut knots: Vec<f64> =
            table.windows(2).flat_map(|w| (0..SUBDIVISIONS).map(move |k| w[0] + (w[1] - w[0]) * k as f64 / SUBDIVISIONS as f64)).collect();
        knots.push(table[table.len() - 1]);
        // The describing function at knot i depends on g at knots 0..=i only: solve in order.
        let mut g: Vec<f64> = Vec::with_capacity(knots.len());
        for (i, &a) in knots.iter().enumerate() {
            let target = self.value(a);
            if i == 0 {
                g.push(target);
                continue;
            }
            let mut trial = g.clone();
            trial.push(0.0);
            let base = describing(&knots[..=i], &trial, a);
            trial[i] = 1.0;
            let unit = describing(&knots[..=i], &trial, a) - base;
            g.push((target - base) / unit);
        }
        knots.into_iter().zip(g).collect()
    }
}

/// The piecewise-linear table `points` at `a`, constant outside.
pub fn linear(points: &[(f64, f64)], a: f64) -> f64 {
    if a.is_nan() {
        return f64::NAN;
    }
    let (first, last) = (points[0], points[points.len() - 1]);
    if a <= first.0 {
        return first.1;
    }
    if a >= last.0 {
        return last.1;
    }
    let k = points.partition_point(|p| p.0 <= a);
    let ((a0, v0), (a1, v1)) = (points[k - 1], points[k]);
    v0 + (v1 - v0) * (a - a0) / (a1 - a0)
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
const GAUSS: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// (4/π)∫₀^{π/2} g(a sin θ) sin²θ dθ for g piecewise linear on `knots` with values `g`
/// (constant beyond the last knot): integrated exactly piece by piece in θ (between
/// the angles where a sin θ meets a knot, the integrand is smooth: 8-point Gauss is
/// within 1e-12 relative there).
pub fn describing(knots: &[f64], g: &[f64], a: f64) -> f64 {
    let table: Vec<(f64, f64)> = knots.iter().copied().zip(g.iter().copied()).collect();
    if a <= 0.0 {
        return linear(&table, 0.0);
    }
    let mut angles: Vec<f64> = knots.iter().filter(|&&k| k > 0.0 && k < a).map(|k| (k / a).asin()).collect();
    angles.insert(0, 0.0);
    angles.push(std::f64::consts::FRAC_PI_2);
    let mut sum = 0.0;
    for w in angles.windows(2) {
        let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
        for (x, weight) in GAUSS {
            let t = mid + half * x;
            sum += weight * half * linear(&table, a * t.sin()) * t.sin().powi(2);
        }
    }
    sum * 4.0 / std::f64::consts::PI
}

/// A law as an integrator uses it: (parameter, coordinate, instantaneous law).
pub type Instantaneous = (usize, usize, Vec<(f64, f64)>);

/// `values` with each law's parameter at its instantaneous value for the displacement
/// `q` (the integrators' use).
pub fn values_instantaneous(values: &[f64], laws: &[Instantaneous], q: &DVector<f64>) -> Vec<f64> {
    let mut out = values.to_vec();
    for (param, coord, g) in laws {
        out[*param] = linear(g, q[*coord].abs());
    }
    out
}

/// Whether `laws` can follow their instantaneous laws in a first-order simulation with the
/// states q and s = q̇ − M⁻¹B1 u (an FMU's): not if a law's parameter enters M or B1 (the
/// state s would change its meaning with q), nor with friction elements (their stepping
/// keeps the matrices). The error names the parameter and the fix.
pub fn fit_first_order_states(set: &crate::ValidSet<'_>, laws: &[AmplitudeLaw]) -> Result<(), String> {
    if let Some(law) = laws.first()
        && !set.friction().is_empty()
    {
        return Err(format!(
            "a simulation with both friction elements and amplitude laws is not implemented: give `{}` as a number (--set {}=VALUE)",
            law.name, law.name
        ));
    }
    for law in laws {
        let d = set.model().derivative_unchecked(set.values(), law.param);
        if d.m.iter().chain(d.b1.iter()).any(|x| *x != 0.0) {
            return Err(format!(
                "`{}` enters M or B1, so it cannot follow its amplitude law in the states q, q̇ − M⁻¹B1·u: give it as a number (--set {}=VALUE)",
                law.name, law.name
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(points: Vec<(f64, f64)>) -> AmplitudeLaw {
        AmplitudeLaw::new((0, "lambda"), (0, "y"), points, Interpolation::Linear).unwrap()
    }

    #[test]
    fn the_slope_is_the_tables_difference_quotient() {
        let l = law(vec![(0.001, 0.05), (0.003, 0.3), (0.006, 0.12)]);
        for a in [0.0, 0.0015, 0.002, 0.0049, 0.007] {
            let h = 1e-7;
            let quotient = (l.value(a + h) - l.value(a - h)) / (2.0 * h);
            assert!((l.slope(a) - quotient).abs() <= 1e-6 * quotient.abs().max(1.0), "at {a}: {} vs {quotient}", l.slope(a));
        }
    }

    #[test]
    fn a_constant_law_is_its_own_describing_function() {
        let g = law(vec![(0.0, 0.2), (0.01, 0.2)]).instantaneous();
        assert!(g.iter().all(|(_, v)| (v - 0.2).abs() < 1e-14), "{g:?}");
    }

    #[test]
    fn the_instantaneous_law_reproduces_the_table() {
        let l = law(vec![(0.001, 0.05), (0.003, 0.3), (0.006, 0.12), (0.01, 0.1)]);
        let g = l.instantaneous();
        let (knots, values): (Vec<f64>, Vec<f64>) = g.iter().copied().unzip();
        for &(a, v) in &l.points {
            assert!((describing(&knots, &values, a) - v).abs() < 1e-12, "at {a}");
        }
    }

    #[test]
    fn beyond_the_table_the_equivalent_value_is_the_time_domain_laws() {
        // The diagram held the table at its last value beyond it while the time domain's
        // law drifted from it (a cycle of 12 mm settled at 8.5 mm): both now take the
        // describing function of the instantaneous law, held beyond the table.
        let l = law(vec![(0.0, 0.1), (0.002, 0.12), (0.004, 0.3), (0.006, 0.25), (0.008, 0.15)]);
        let (knots, values): (Vec<f64>, Vec<f64>) = l.instantaneous().into_iter().unzip();
        for a in [0.009, 0.012, 0.016, 0.032] {
            assert_eq!(l.value(a), describing(&knots, &values, a), "at {a}");
        }
        assert!((l.value(0.012) - 0.15).abs() > 1e-3, "it is not the held table: {}", l.value(0.012));
        assert_eq!(l.value(0.008), 0.15);
        let h = 1e-7;
        let quotient = (l.value(0.012 + h) - l.value(0.012 - h)) / (2.0 * h);
        assert!((l.slope(0.012) - quotient).abs() <= 1e-5 * quotient.abs().max(1.0), "{} vs {quotient}", l.slope(0.012));
    }

    #[test]
    fn a_linear_instantaneous_law_has_the_closed_form_describing_function() {
        // g(x) = x: (4/π)∫ A sin³θ dθ = (8/3π)·A.
        let (knots, values) = (vec![0.0, 1.0], vec![0.0, 1.0]);
        let a = 0.7;
        let d = describing(&knots, &values, a) - 8.0 * a / (3.0 * std::f64::consts::PI);
        assert!(d.abs() < 1e-12, "{d}");
    }

    #[test]
    fn a_nan_amplitude_is_nan_not_a_panic() {
        let l = law(vec![(0.0, 0.1), (0.008, 0.15)]);
        assert!(l.value(f64::NAN).is_nan() && linear(&l.points, f64::NAN).is_nan());
    }

    #[test]
    fn bad_tables_are_named() {
        let bad = |p: Vec<(f64, f64)>| AmplitudeLaw::new((0, "l"), (0, "y"), p, Interpolation::Linear).unwrap_err();
        assert!(bad(vec![(0.0, 1.0)]).contains("2 to"));
        assert!(bad(vec![(0.0, 1.0), (0.0, 2.0)]).contains("increase strictly"));
        assert!(bad(vec![(-1.0, 1.0), (0.0, 2.0)]).contains("negative"));
        assert!(bad(vec![(0.0, f64::NAN), (1.0, 2.0)]).contains("not finite"));
    }
}
