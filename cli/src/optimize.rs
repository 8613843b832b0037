//! Truck design optimization: maximise the hunting speed over design variables with
//! bounds, subject to limits on other responses, by L-BFGS (argmin) on exact gradients.
//!
//! The objective is the onset speed of the first band that opens in the scan (with the
//! operating range held stable by a [`Damping`] constraint, that is the truck- or
//! body-hunting speed above it), from
//! [`bands::scan`]; its gradient is the crossing's implicit-function derivative
//! ([`sensitivity::crossing_gradient`]), one eigenvector solve per variable instead of
//! a rescan per variable. Bounds are removed by a change of variable (log-scale between
//! positive bounds), constraints by a smooth exterior quadratic penalty; several starts
//! run in parallel and the best feasible one wins.

use analysis::bands::{self, BandClass, ScanSpec, StabilityMap};
use analysis::sensitivity;
use analysis::stability::SpeedFamily;
use analysis::{AnalysisError, modes};
use argmin::core::{CostFunction, Error as ArgminError, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use std::sync::Mutex;

/// A design variable: a parameter and its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Parameter name.
    pub name: String,
    /// Its index in the model's parameters.
    pub index: usize,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Variable {
    /// Log-scale when both bounds are positive (stiffnesses and dampings span decades).
    fn log(&self) -> bool {
        self.lo > 0.0
    }

    /// The design value of the unbounded optimisation variable z, and dx/dz.
    fn design_of(&self, z: f64) -> (f64, f64) {
        let s = 1.0 / (1.0 + (-z).exp());
        let ds = s * (1.0 - s);
        if self.log() {
            let r = (self.hi / self.lo).ln();
            let x = self.lo * (r * s).exp();
            (x.clamp(self.lo, self.hi), x * r * ds)
        } else {
            (self.lo + (self.hi - self.lo) * s, (self.hi - self.lo) * ds)
        }
    }

    /// z of a design value strictly inside the bounds.
    fn unbounded_of(&self, x: f64) -> f64 {
        let s = if self.log() { (x / self.lo).ln() / (self.hi / self.lo).ln() } else { (x - self.lo) / (self.hi - self.lo) };
        let s = s.clamp(1e-6, 1.0 - 1e-6);
        (s / (1.0 - s)).ln()
    }
}

/// A response that must stay on one side of a limit, with its exact gradient.
pub trait Constraint: Sync {
    /// What it is, for reports (`carbody RMS vertical acc. on class 4 at 25 m/s`).
    fn name(&self) -> String;
    /// Its unit.
    fn unit(&self) -> String;
    /// The limit.
    fn limit(&self) -> f64;
    /// `true`: value ≥ limit required; `false`: value ≤ limit.
    fn at_least(&self) -> bool;
    /// Value and d(value)/d(parameter) for each parameter index in `vars`, at `values`.
    fn evaluate(&self, values: &[f64], vars: &[usize]) -> Result<(f64, Vec<f64>), AnalysisError>;
    /// A copy with another limit (for a Pareto trace).
    fn with_limit(&self, limit: f64) -> Box<dyn Constraint + '_>;
}

/// The least damping ratio over an operating speed range of every mode (`body` empty:
/// ≥ 0 means the model is stable at every operating speed), or of the body modes only
/// (kinetic energy ≥ 50 % in the `body` coordinates: a positive limit asks body hunting
/// for margin). Rigid-body zero roots are left out. Its gradient is the least damped
/// root's (Danskin: the minimum's derivative is the active member's).
#[derive(Debug, Clone)]
pub struct Damping<'a> {
    /// The model with its speed parameter.
    pub family: SpeedFamily<'a>,
    /// Body coordinate indices (empty: every mode counts).
    pub body: Vec<usize>,
    /// Operating speeds, m/s.
    pub speeds: Vec<f64>,
    /// Required least damping ratio.
    pub zeta: f64,
}

impl Damping<'_> {
    /// The least damped mode over the speeds: (ζ, its root, its speed).
    fn least(&self, values: &[f64]) -> Result<(f64, analysis::Complex<f64>, f64), AnalysisError> {
        let model = self.family.model();
        let family = SpeedFamily::new(model, values.to_vec(), &model.param_names()[self.family.speed_index()])?;
        let mut best: Option<(f64, analysis::Complex<f64>, f64)> = None;
        for &v in &self.speeds {
            let sys = family.checked_at(v)?;
            let ev = sys.state_matrix()?.complex_eigenvalues();
            let scale = modes::root_scale(ev.as_slice());
            for lam in ev.iter().copied().filter(|l| l.im >= 0.0 && !modes::is_rigid(*l, scale)) {
                let zeta = -lam.re / lam.norm();
                if best.is_some_and(|b| zeta >= b.0) {
                    continue;
                }
                // Only a root that could become the minimum pays for its shape.
                let counts = self.body.is_empty() || {
                    let shares = modes::shares(&sys, &modes::mode_of(&sys, lam).shape);
                    lam.im > 0.0 && self.body.iter().filter_map(|&i| shares.get(i)).sum::<f64>() >= 0.5
                };
                if counts {
                    best = Some((zeta, lam, v));
                }
            }
        }
        best.ok_or_else(|| AnalysisError::BadArgument(format!("no {} in the operating range", self.what())))
    }

    fn what(&self) -> &'static str {
        if self.body.is_empty() { "mode" } else { "oscillatory body mode" }
    }
}

impl Constraint for Damping<'_> {
    fn name(&self) -> String {
        let (a, b) = (self.speeds[0], self.speeds[self.speeds.len() - 1]);
        let of = if self.body.is_empty() { "all modes" } else { "the body modes" };
        format!("least damping ratio of {of} from {a} to {b} m/s")
    }
    fn unit(&self) -> String {
        String::new()
    }
    fn limit(&self) -> f64 {
        self.zeta
    }
    fn at_least(&self) -> bool {
        true
    }
    fn evaluate(&self, values: &[f64], vars: &[usize]) -> Result<(f64, Vec<f64>), AnalysisError> {
        let (zeta, lam, v) = self.least(values)?;
        let mut at = values.to_vec();
        at[self.family.speed_index()] = v;
        let dl = sensitivity::eigenvalue_gradient(self.family.model(), &at, lam, vars)?;
        // ζ = −σ/|λ|: dζ = −(dσ |λ| − σ d|λ|)/|λ|², d|λ| = Re(λ̄ dλ)/|λ|.
        let r = lam.norm();
        let grad = dl.iter().map(|d| -(d.re * r - lam.re * (lam.conj() * d).re / r) / (r * r)).collect();
        Ok((zeta, grad))
    }
    fn with_limit(&self, limit: f64) -> Box<dyn Constraint + '_> {
        Box::new(Damping { zeta: limit, ..self.clone() })
    }
}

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

    /// The objective, constraints and their gradients at a design.
    pub fn evaluate(&self, design: &[f64]) -> Result<Evaluation, AnalysisError> {
        let values = self.values(design);
        let speed_name = &self.family.model().param_names()[self.family.speed_index()];
        let family = SpeedFamily::new(self.family.model(), values.clone(), speed_name)?;
        let map = bands::scan(&family, self.scan, &self.body, |_| {})?;
        let idx: Vec<usize> = self.vars.iter().map(|v| v.index).collect();
        // The first band that opens inside the scan: the speed at which the model loses
        // stability (a model unstable from the lowest speed, such as a bicycle below its
        // weave speed, is judged by where it loses stability again). Not "the first
        // truck-hunting band": a design could then trade truck hunting for an unbounded
        // body-hunting band and look better.
        let band = map.bands.iter().find(|b| b.onset.is_some());
        let class = band.map(|b| b.class);
        let (speed, found, speed_gradient, onset_slope) = match band.and_then(|b| b.onset.as_ref()) {
            Some(c) => (c.speed, true, sensitivity::crossing_gradient(&family, (c.speed, c.eigenvalue), &idx)?, c.slope),
            None => (self.scan.v_max, false, vec![0.0; idx.len()], f64::NAN),
        };
        let constraints: Vec<(f64, Vec<f64>)> = self.constraints.iter().map(|c| c.evaluate(&values, &idx)).collect::<Result<_, _>>()?;
        let violations = constraints.iter().zip(&self.constraints).map(|((v, _), c)| violation(c.as_ref(), *v)).collect();
        Ok(Evaluation { design: design.to_vec(), speed, found, class, speed_gradient, onset_slope, constraints, violations, map })
    }

    /// Cost (to minimise) and its gradient in z.
    fn cost(&self, z: &[f64]) -> Result<(f64, Vec<f64>), AnalysisError> {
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

/// z, the cost there and its gradient.
type Point = (Vec<f64>, f64, Vec<f64>);

/// argmin's view of the problem; cost and gradient are computed together and the last
/// pair kept, since L-BFGS asks for both at the same point.
struct Adapter<'p, 'a> {
    problem: &'p Problem<'a>,
    /// The cost is divided by this (the start's largest gradient component, at least 1),
    /// so that L-BFGS's first step, −∇cost, moves z by at most 1: a larger step would
    /// throw every variable onto a bound, where the change of variable flattens the cost.
    scale: f64,
    last: Mutex<Option<Point>>,
    /// Outside the adapter, which the executor owns and does not give back on an error.
    evaluations: &'p Mutex<usize>,
}

impl Adapter<'_, '_> {
    fn both(&self, z: &[f64]) -> Result<(f64, Vec<f64>), ArgminError> {
        if let Ok(last) = self.last.lock()
            && let Some((lz, c, g)) = last.as_ref()
            && lz.as_slice() == z
        {
            return Ok((*c, g.clone()));
        }
        if let Ok(mut n) = self.evaluations.lock() {
            *n += 1;
        }
        let (c, g) = self.problem.cost(z).map_err(|e| ArgminError::msg(e.to_string()))?;
        let (c, g) = (c / self.scale, g.iter().map(|x| x / self.scale).collect::<Vec<f64>>());
        if !c.is_finite() || g.iter().any(|x| !x.is_finite()) {
            return Err(ArgminError::msg("the cost or its gradient is not finite"));
        }
        if let Ok(mut last) = self.last.lock() {
            *last = Some((z.to_vec(), c, g.clone()));
        }
        Ok((c, g))
    }
}

impl CostFunction for Adapter<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, z: &Self::Param) -> Result<f64, ArgminError> {
        Ok(self.both(z)?.0)
    }
}

impl Gradient for Adapter<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, z: &Self::Param) -> Result<Vec<f64>, ArgminError> {
        Ok(self.both(z)?.1)
    }
}

/// One start's outcome.
#[derive(Debug, Clone)]
pub struct Run {
    /// The starting design.
    pub start: Vec<f64>,
    /// The design reached and everything at it.
    pub end: Evaluation,
    /// L-BFGS iterations.
    pub iterations: u64,
    /// Evaluations of the cost (each one band scan plus gradients).
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: String,
}

/// Runs L-BFGS from `start` (design values, inside the bounds) for at most `iters`.
pub fn run(problem: &Problem<'_>, start: &[f64], iters: u64) -> Result<Run, AnalysisError> {
    let z0: Vec<f64> = problem.vars.iter().zip(start).map(|(v, x)| v.unbounded_of(*x)).collect();
    let g0 = problem.cost(&z0).map(|(_, g)| g.iter().fold(0.0f64, |a, x| a.max(x.abs()))).unwrap_or(1.0);
    let scale = if g0.is_finite() { g0.max(1.0) } else { 1.0 };
    let evaluations = Mutex::new(1);
    let adapter = Adapter { problem, scale, last: Mutex::new(None), evaluations: &evaluations };
    let solver = LBFGS::new(MoreThuenteLineSearch::new(), 6)
        .with_tolerance_grad(1e-7)
        .and_then(|s| s.with_tolerance_cost(1e-9))
        .map_err(|e| AnalysisError::BadArgument(e.to_string()))?;
    let res = Executor::new(adapter, solver).configure(|s| s.param(z0.clone()).max_iters(iters)).run();
    let (z, iterations, stop) = match res {
        Ok(r) => {
            let st = r.state();
            let z = st.get_best_param().cloned().unwrap_or_else(|| z0.clone());
            let stop = st.get_termination_reason().map_or_else(|| "stopped".to_string(), |t| t.to_string());
            (z, st.get_iter(), stop)
        }
        // An error of the executor ends the run at its start; the start is still a design.
        Err(e) => (z0.clone(), 0, format!("failed: {e}")),
    };
    let evaluations = evaluations.lock().map_or(0, |n| *n);
    let design: Vec<f64> = problem.vars.iter().zip(&z).map(|(v, z)| v.design_of(*z).0).collect();
    Ok(Run { start: start.to_vec(), end: problem.evaluate(&design)?, iterations, evaluations, stop })
}

/// Deterministic starts: the base design (clamped into the bounds), then designs spread
/// over the box (log-uniform for log variables) by a fixed-seed generator.
pub fn starts(problem: &Problem<'_>, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let base: Vec<f64> = problem.vars.iter().map(|v| problem.family.values()[v.index].clamp(v.lo, v.hi)).collect();
    let mut state = seed;
    let mut unit = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = vec![base];
    while out.len() < n.max(1) {
        out.push(problem.vars.iter().map(|v| v.design_of(4.0 * unit() - 2.0).0).collect());
    }
    out
}

/// Every start, in parallel on all cores (one worker per core pulls the next start);
/// `progress(done)` after each. A start whose evaluation fails is reported as an error.
pub fn multistart(
    problem: &Problem<'_>,
    starts: &[Vec<f64>],
    iters: u64,
    progress: impl Fn(usize) + Sync,
) -> Vec<Result<Run, AnalysisError>> {
    analysis::parallel::map(starts, |s| run(problem, s, iters), progress)
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(AnalysisError::BadArgument("an optimisation worker did not finish".into()))))
        .collect()
}

/// The best run: feasible first ([`FEASIBLE`]), then the highest speed.
pub fn best(runs: &[Result<Run, AnalysisError>]) -> Option<&Run> {
    let key = |r: &Run| (r.end.feasible(), r.end.speed, -r.end.violation());
    runs.iter().flatten().max_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1)).then(ka.2.total_cmp(&kb.2))
    })
}

impl Variable {
    /// `NAME` (bounds a quarter and four times the base value, which must be positive)
    /// or `NAME=LO:HI`, for a parameter of `names` whose base values are `base`.
    pub fn parse(spec: &str, names: &[String], base: &[f64]) -> Result<Variable, String> {
        let (name, bounds) = match spec.split_once('=') {
            Some((n, b)) => (n.trim(), Some(b)),
            None => (spec.trim(), None),
        };
        let index = names.iter().position(|n| n == name).ok_or_else(|| format!("--vars {spec}: unknown parameter `{name}`"))?;
        let (lo, hi) = match bounds {
            Some(b) => {
                let (lo, hi) = b.split_once(':').ok_or_else(|| format!("--vars {spec}: write NAME=LO:HI"))?;
                let num = |s: &str| s.trim().parse::<f64>().map_err(|_| format!("--vars {spec}: `{s}` is not a number"));
                (num(lo)?, num(hi)?)
            }
            None if base[index] > 0.0 => (base[index] / 4.0, base[index] * 4.0),
            None => return Err(format!("--vars {spec}: the base value {} is not positive: give bounds, {name}=LO:HI", base[index])),
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!("--vars {spec}: need finite bounds LO < HI"));
        }
        Ok(Variable { name: name.to_string(), index, lo, hi })
    }
}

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
