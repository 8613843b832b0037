//! The search: L-BFGS (argmin, Moré–Thuente line search) from deterministic starts on all
//! cores, the best feasible run, and a Pareto trace against the last constraint's limit.

use crate::{Constraint, Evaluation, Problem, Variable};
use analysis::AnalysisError;
use argmin::core::{CostFunction, Error as ArgminError, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use std::sync::Mutex;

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
        .map_err(|e| AnalysisError::NoConvergence(e.to_string()))?;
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
        .map(|r| r.unwrap_or(Err(AnalysisError::WorkerLost("an optimisation"))))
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

/// What [`solve`] found.
#[derive(Debug)]
pub struct Outcome {
    /// What is maximised (`hunting speed (first onset of instability)`).
    pub objective: String,
    /// The base design, evaluated.
    pub base: Evaluation,
    /// Every start's run (an error for a start whose evaluation failed).
    pub runs: Vec<Result<Run, String>>,
    /// Index of the best run in `runs`.
    pub best: usize,
    /// (limit, best feasible run at that limit) of the Pareto trace, if asked for.
    pub pareto: Vec<(f64, Option<Run>)>,
    /// The variables.
    pub vars: Vec<Variable>,
    /// Each constraint's name, unit, limit and sense (`true`: value ≥ limit).
    pub constraints: Vec<(String, String, f64, bool)>,
    /// Top of the speed scan, m/s.
    pub v_max: f64,
}

impl Outcome {
    /// The best run.
    pub fn best_run(&self) -> Option<&Run> {
        self.runs.get(self.best).and_then(|r| r.as_ref().ok())
    }
}

/// `n` limits for the Pareto trace of a constraint with limit `limit`: from half to one
/// and a half times the limit (0 to 0.1 for a limit of zero, the usual damping-ratio
/// floor).
pub fn pareto_limits(limit: f64, n: usize) -> Vec<f64> {
    let (a, b) = if limit == 0.0 { (0.0, 0.1) } else { (0.5 * limit, 1.5 * limit) };
    let n = n.max(2);
    (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
}

/// Runs `starts` starts of at most `iters` L-BFGS iterations on `problem`, and when
/// `pareto` > 0 as many again at each of `pareto` limits of the last constraint;
/// `progress(done)` after each start.
pub fn solve(
    problem: &Problem<'_>,
    (starts, iters, pareto): (usize, u64, usize),
    progress: impl Fn(usize) + Sync,
) -> Result<Outcome, AnalysisError> {
    let names: Vec<&str> = problem.vars.iter().map(|v| v.name.as_str()).collect();
    analysis::distinct("optimization variables", &names)?;
    let base_design: Vec<f64> = problem.vars.iter().map(|v| problem.family.values()[v.index]).collect();
    let base = problem.evaluate(&base_design)?;
    let points = self::starts(problem, starts, 0x5eed);
    let runs = multistart(problem, &points, iters, &progress);
    let winner = best(&runs).ok_or_else(|| failed(&runs))?;
    let best = runs.iter().position(|r| r.as_ref().is_ok_and(|r| core::ptr::eq(r, winner))).unwrap_or(0);
    let mut trace = Vec::new();
    if pareto > 0
        && let Some(last) = problem.constraints.last()
    {
        for limit in pareto_limits(last.limit(), pareto) {
            let mut constraints: Vec<Box<dyn Constraint + '_>> = Vec::new();
            for c in &problem.constraints[..problem.constraints.len() - 1] {
                constraints.push(c.with_limit(c.limit()));
            }
            constraints.push(last.with_limit(limit));
            let p = Problem {
                family: problem.family.clone(),
                vars: problem.vars.clone(),
                scan: problem.scan,
                body: problem.body.clone(),
                constraints,
                at_amplitude: problem.at_amplitude.clone(),
                over_amplitudes: problem.over_amplitudes.clone(),
            };
            let runs = multistart(&p, &points, iters, &progress);
            let b = self::best(&runs).filter(|r| r.end.feasible()).cloned();
            trace.push((limit, b));
        }
    }
    let constraints = problem.constraints.iter().map(|c| (c.name(), c.unit(), c.limit(), c.at_least())).collect();
    Ok(Outcome {
        objective: match (&problem.at_amplitude, &problem.over_amplitudes) {
            (_, Some(over)) => format!(
                "nonlinear critical speed (the lowest onset over {} amplitudes from {} to {}, harmonically linearised)",
                over.amplitudes.len(),
                over.amplitudes.first().unwrap_or(&f64::NAN),
                over.amplitudes.last().unwrap_or(&f64::NAN)
            ),
            (None, None) => "hunting speed (first onset of instability)".to_string(),
            (Some(at), None) => format!("onset of growth at amplitude {} (friction harmonically linearised)", at.amplitude),
        },
        base,
        runs: runs.into_iter().map(|r| r.map_err(|e| e.to_string())).collect(),
        best,
        pareto: trace,
        vars: problem.vars.clone(),
        constraints,
        v_max: problem.scan.v_max,
    })
}

fn failed(runs: &[Result<Run, AnalysisError>]) -> AnalysisError {
    runs.iter().find_map(|r| r.as_ref().err().cloned()).unwrap_or_else(|| AnalysisError::OutOfRange("no start was run".into()))
}
