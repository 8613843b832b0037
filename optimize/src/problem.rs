//! The design problem and its cost: the hunting speed, its exact gradient, and a
//! quadratic penalty on the constraints' violations.

use crate::{Constraint, Variable};
use analysis::amplitude::AmplitudeLaw;
use analysis::bands::{self, BandClass, ScanSpec, StabilityMap};
use analysis::limit_cycle;
use analysis::quasi_linear::{self, AtAmplitude, QuasiLinear};
use analysis::stability::SpeedFamily;
use analysis::{AnalysisError, ValidSet, sensitivity};

/// The problem: the model's speed family at the base design, the variables, the scan
/// and the class of band whose onset is maximised.
pub struct Problem<'a> {
    /// The model and its base parameter values, speed parameter named.
    pub family: SpeedFamily<'a>,
    /// Design variables.
    pub vars: Vec<Variable>,
    /// The speed scan.
    pub scan: ScanSpec,
    /// Body coordinates (for the class of the bands in reports; may be empty).
    pub body: Vec<usize>,
    /// Constraints.
    pub constraints: Vec<Box<dyn Constraint + 'a>>,
    /// Maximise instead the onset of growth of an oscillation at this amplitude, the
    /// model's friction harmonically linearised ([`analysis::quasi_linear`]) and its laws
    /// at their tables' values there; friction magnitudes are then design variables like
    /// any other parameter.
    pub at_amplitude: Option<AtAmplitude>,
    /// Maximise instead the nonlinear critical speed: the lowest first onset over several
    /// amplitudes, with amplitude-dependent parameters ([`analysis::limit_cycle`]).
    pub over_amplitudes: Option<OverAmplitudes>,
}

/// The nonlinear critical speed as an objective: the lowest first onset of growth over
/// `amplitudes` of `reference`, each law's parameter at its value there. Its gradient is
/// the onset gradient at the amplitude that gives the lowest (the derivative of a minimum
/// over a finite set, away from ties).
#[derive(Debug, Clone)]
pub struct OverAmplitudes {
    /// One weight per coordinate (the laws' coordinate).
    pub reference: nalgebra::DVector<f64>,
    /// Increasing, > 0.
    pub amplitudes: Vec<f64>,
    /// The set's amplitude-dependent parameters (none of them a design variable).
    pub laws: Vec<AmplitudeLaw>,
}

impl std::fmt::Debug for Problem<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self.constraints.iter().map(|c| c.name()).collect();
        f.debug_struct("Problem")
            .field("family", &self.family)
            .field("vars", &self.vars)
            .field("scan", &self.scan)
            .field("constraints", &names)
            .finish()
    }
}

/// The objective at one design: the hunting speed and the map it came from.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Design values of the variables.
    pub design: Vec<f64>,
    /// The maximised onset speed, m/s (the top of the scan when there is none).
    pub speed: f64,
    /// Whether a band opens in the scan (`false`: stable to the top of the scan).
    pub found: bool,
    /// The class of that band.
    pub class: Option<BandClass>,
    /// d speed / d variable.
    pub speed_gradient: Vec<f64>,
    /// dRe λ/dV of the onset root (near zero: the root touches the axis, the onset is at
    /// a kink and `speed_gradient` holds only on one side of it).
    pub onset_slope: f64,
    /// Each constraint's value and gradient.
    pub constraints: Vec<(f64, Vec<f64>)>,
    /// Each constraint's violation relative to its limit's scale (0 when satisfied).
    pub violations: Vec<f64>,
    /// The bands at this design.
    pub map: StabilityMap,
}

impl Evaluation {
    /// Largest constraint violation, relative to each limit's scale (0 when feasible).
    pub fn violation(&self) -> f64 {
        self.violations.iter().copied().fold(0.0, f64::max)
    }

    /// Every constraint satisfied to [`FEASIBLE`]?
    pub fn feasible(&self) -> bool {
        self.violation() <= FEASIBLE
    }
}

fn scale(c: &dyn Constraint) -> f64 {
    c.limit().abs().max(if c.unit().is_empty() { 0.01 } else { 1e-9 })
}

fn violation(c: &dyn Constraint, v: f64) -> f64 {
    let g = if c.at_least() { c.limit() - v } else { v - c.limit() };
    (g / scale(c)).max(0.0)
}

/// Largest relative violation that still counts as satisfied.
pub const FEASIBLE: f64 = 1e-3;

/// Weight of the squared relative violations against the speed (relative to the top of
/// the scan): a violation of 1 % costs as much as 1 % of the speed range.
const PENALTY: f64 = 100.0;

impl Problem<'_> {
    /// The parameter values of a design.
    fn values(&self, design: &[f64]) -> Vec<f64> {
        let mut v = self.family.values().to_vec();
        for (x, var) in design.iter().zip(&self.vars) {
            v[var.index] = *x;
        }
        v
    }

    /// The objective, constraints and their gradients at a design (its parameter set
    /// validated once, here, for the scan and every constraint).
    pub fn evaluate(&self, design: &[f64]) -> Result<Evaluation, AnalysisError> {
        let set = ValidSet::new(self.family.model(), self.values(design))?;
        let speed_name = &self.family.model().param_names()[self.family.speed_index()];
        let family = SpeedFamily::of(set.clone(), speed_name)?;
        let map = bands::scan(&family, self.scan, &self.body, |_| {})?;
        let idx: Vec<usize> = self.vars.iter().map(|v| v.index).collect();
        // The first band that opens inside the scan: the speed at which the model loses
        // stability (a model unstable from the lowest speed, such as a bicycle below its
        // weave speed, is judged by where it loses stability again). Not "the first
        // truck-hunting band": a design could then trade truck hunting for an unbounded
        // body-hunting band and look better.
        let band = map.bands.iter().find(|b| b.onset.is_some());
        let class = band.map(|b| b.class);
        let (speed, found, speed_gradient, onset_slope) =
            match (&self.over_amplitudes, &self.at_amplitude, band.and_then(|b| b.onset.as_ref())) {
                (Some(over), _, _) => self.lowest_onset(&set, over, &idx)?,
                // The onset at one amplitude is the lowest over that one (its laws there).
                (None, Some(at), _) => {
                    let over = OverAmplitudes { reference: at.reference.clone(), amplitudes: vec![at.amplitude], laws: at.laws.clone() };
                    self.lowest_onset(&set, &over, &idx)?
                }
                (None, None, Some(c)) => (c.speed, true, sensitivity::crossing_gradient(&family, (c.speed, c.eigenvalue), &idx)?, c.slope),
                (None, None, None) => (self.scan.v_max, false, vec![0.0; idx.len()], f64::NAN),
            };
        let class = if self.at_amplitude.is_some() || self.over_amplitudes.is_some() { None } else { class };
        let constraints: Vec<(f64, Vec<f64>)> = self.constraints.iter().map(|c| c.evaluate(&set, &idx)).collect::<Result<_, _>>()?;
        let violations = constraints.iter().zip(&self.constraints).map(|((v, _), c)| violation(c.as_ref(), *v)).collect();
        Ok(Evaluation { design: design.to_vec(), speed, found, class, speed_gradient, onset_slope, constraints, violations, map })
    }

    /// The lowest first onset over the amplitudes (the nonlinear critical speed), its
    /// gradient at the amplitude that gives it, and (NaN) slope.
    fn lowest_onset(&self, set: &ValidSet<'_>, over: &OverAmplitudes, idx: &[usize]) -> Result<(f64, bool, Vec<f64>, f64), AnalysisError> {
        limit_cycle::check_amplitudes(&over.amplitudes)?;
        let speed_name = &self.family.model().param_names()[self.family.speed_index()];
        let mut lowest: Option<(f64, Vec<f64>)> = None;
        for &a in &over.amplitudes {
            let (at, balance_laws) = limit_cycle::linearised_at(set, &over.laws, &over.reference, a)?;
            let family = SpeedFamily::of(at, speed_name)?;
            let q = QuasiLinear::new(&family, over.reference.clone(), a)?.with_laws(balance_laws);
            let map = quasi_linear::scan(&q, self.scan, |_| {})?;
            if let Some((v, mode)) = map.bands.iter().find_map(|b| b.onset.map(|v| (v, &b.mode)))
                && lowest.as_ref().is_none_or(|(w, _)| v < *w)
            {
                lowest = Some((v, q.onset_gradient(v, mode, idx)?));
            }
        }
        Ok(match lowest {
            Some((v, g)) => (v, true, g, f64::NAN),
            None => (self.scan.v_max, false, vec![0.0; idx.len()], f64::NAN),
        })
    }

    /// Cost (to minimise) and its gradient in z.
    pub(crate) fn cost(&self, z: &[f64]) -> Result<(f64, Vec<f64>), AnalysisError> {
        let (design, dxdz): (Vec<f64>, Vec<f64>) = self.vars.iter().zip(z).map(|(v, z)| v.design_of(*z)).unzip();
        let e = self.evaluate(&design)?;
        let top = self.scan.v_max;
        let mut cost = -e.speed / top;
        let mut grad: Vec<f64> = e.speed_gradient.iter().map(|g| -g / top).collect();
        for ((v, g), c) in e.constraints.iter().zip(&self.constraints) {
            let s = violation(c.as_ref(), *v);
            if s > 0.0 {
                cost += PENALTY * s * s;
                let sign = if c.at_least() { -1.0 } else { 1.0 };
                for (acc, gi) in grad.iter_mut().zip(g) {
                    *acc += PENALTY * 2.0 * s * sign * gi / scale(c.as_ref());
                }
            }
        }
        Ok((cost, grad.iter().zip(&dxdz).map(|(g, d)| g * d).collect()))
    }
}
