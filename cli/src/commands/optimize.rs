//! `optimize` as a report and a plot: the optimum of a [`Problem`] from several starts,
//! the active bounds and constraints there, the exact sensitivities of the hunting speed
//! at the optimum, and optionally a Pareto trace against the last constraint's limit.

use crate::optimize::{self, Evaluation, Problem, Run};
use crate::plot::{self, Chart, Series, Shade};
use crate::report::{Cell, Report, Table, mph};
use analysis::AnalysisError;
use std::path::{Path, PathBuf};

/// A design variable is at a bound when within this fraction of the range (log range
/// for log variables) of it.
const AT_BOUND: f64 = 1e-3;

/// A constraint is active when its value is within this fraction of its limit's scale.
const ACTIVE: f64 = 1e-2;

/// |dRe λ/dV| below which an onset counts as a kink (1/s per m/s): the bundled car's
/// crossings have slopes of 0.08–0.26.
const KINK_SLOPE: f64 = 1e-3;

/// What `optimize` found.
#[derive(Debug)]
pub struct OptimizeResult {
    /// What is maximised, for the report (`truck hunting speed`).
    pub objective: String,
    /// The base design, evaluated.
    pub base: Evaluation,
    /// Every start's run (an error for a start whose evaluation failed).
    pub runs: Vec<Result<Run, String>>,
    /// Index of the best run in `runs`.
    pub best: usize,
    /// (limit, best run at that limit) of the Pareto trace, if asked for.
    pub pareto: Vec<(f64, Option<Run>)>,
    /// The variables: name, bounds.
    pub vars: Vec<optimize::Variable>,
    /// Constraint names, units, limits and senses.
    pub constraints: Vec<(String, String, f64, bool)>,
    /// Top of the speed scan, m/s.
    pub v_max: f64,
}

/// `n` limits for the Pareto trace of a constraint with limit `limit` and value `base`
/// at the base design: from half to one and a half times the limit (0 to 0.1 for a
/// limit of zero, the usual damping-ratio floor).
pub fn pareto_limits(limit: f64, n: usize) -> Vec<f64> {
    let (a, b) = if limit == 0.0 { (0.0, 0.1) } else { (0.5 * limit, 1.5 * limit) };
    let n = n.max(2);
    (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
}

impl OptimizeResult {
    /// Runs `starts` starts of at most `iters` L-BFGS iterations on `problem`, and when
    /// `pareto` > 0 as many again at each of `pareto` limits of the last constraint;
    /// `progress(done)` after each start.
    pub fn compute(
        problem: &Problem<'_>,
        (starts, iters, pareto): (usize, u64, usize),
        progress: impl Fn(usize) + Sync,
    ) -> Result<OptimizeResult, AnalysisError> {
        let base_design: Vec<f64> = problem.vars.iter().map(|v| problem.family.values()[v.index]).collect();
        let base = problem.evaluate(&base_design)?;
        let points = optimize::starts(problem, starts, 0x5eed);
        let runs = optimize::multistart(problem, &points, iters, &progress);
        let best = optimize::best(&runs).ok_or_else(|| failed(&runs))?;
        let best = runs.iter().position(|r| r.as_ref().is_ok_and(|r| std::ptr::eq(r, best))).unwrap_or(0);
        let mut trace = Vec::new();
        if pareto > 0
            && let Some(last) = problem.constraints.last()
        {
            for limit in pareto_limits(last.limit(), pareto) {
                let mut constraints: Vec<Box<dyn optimize::Constraint + '_>> = Vec::new();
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
                };
                let runs = optimize::multistart(&p, &points, iters, &progress);
                let b = optimize::best(&runs).filter(|r| r.end.feasible()).cloned();
                trace.push((limit, b));
            }
        }
        let constraints = problem.constraints.iter().map(|c| (c.name(), c.unit(), c.limit(), c.at_least())).collect();
        let objective = "hunting speed (first onset of instability)".to_string();
        Ok(OptimizeResult {
            objective,
            base,
            runs: runs.into_iter().map(|r| r.map_err(|e| e.to_string())).collect(),
            best,
            pareto: trace,
            vars: problem.vars.clone(),
            constraints,
            v_max: problem.scan.v_max,
        })
    }

    fn best_run(&self) -> Option<&Run> {
        self.runs.get(self.best).and_then(|r| r.as_ref().ok())
    }

    /// Summary, design table (bounds, base, optimum, active bound, sensitivities), the
    /// constraints (limit, base, optimum, active), the runs and the Pareto trace.
    pub fn report(&self, title: &str) -> Report {
        let mut r = Report::new(title);
        let Some(best) = self.best_run() else {
            r.field("verdict", "", "no start could be evaluated");
            return r;
        };
        let e = &best.end;
        let speed_cell = |e: &Evaluation| if e.found { Cell::Num(e.speed) } else { Cell::Empty(format!("> {}", self.v_max)) };
        r.field("objective", "", self.objective.as_str());
        r.field("base_speed", "m/s", speed_cell(&self.base));
        r.field("optimum_speed", "m/s", speed_cell(e));
        r.field(
            "optimum_speed_mph",
            "mph",
            if e.found { Cell::Num(mph(e.speed)) } else { Cell::Empty(format!("> {:.1}", mph(self.v_max))) },
        );
        if let Some(c) = e.class {
            r.field("optimum_band", "", c.name());
        }
        if e.onset_slope.is_finite() {
            r.field("onset_slope", "1/s per m/s", e.onset_slope);
        }
        let feasible = e.feasible();
        r.field("feasible", "", if feasible { "yes" } else { "no: a constraint is violated at the best design found" });
        r.field("evaluations", "", Cell::Int(self.runs.iter().flatten().map(|r| r.evaluations as i64).sum()));
        if e.onset_slope.is_finite() && e.onset_slope.abs() < KINK_SLOPE {
            r.field(
                "note",
                "",
                "the onset root barely crosses the axis (|dRe λ/dV| small): the optimum sits at a kink, and the sensitivities hold on one side of it only",
            );
        }
        r.tables.push(self.design_table(best));
        r.tables.push(self.constraint_table(e));
        r.tables.push(self.runs_table());
        if !self.pareto.is_empty() {
            r.tables.push(self.pareto_table());
        }
        r
    }

    fn design_table(&self, best: &Run) -> Table {
        let mut t = Table::new(
            "design",
            &[
                ("variable", ""),
                ("lower", ""),
                ("upper", ""),
                ("base", ""),
                ("optimum", ""),
                ("at_bound", ""),
                ("d_speed_d_variable", "m/s per unit"),
                ("speed_per_10_percent", "m/s"),
            ],
        );
        for (k, v) in self.vars.iter().enumerate() {
            let x = best.end.design[k];
            let bound = at_bound(v, x);
            let g = best.end.speed_gradient[k];
            t.row(vec![
                v.name.as_str().into(),
                Cell::Num(v.lo),
                Cell::Num(v.hi),
                Cell::Num(self.base.design[k]),
                Cell::Num(x),
                bound.into(),
                Cell::Num(g),
                Cell::Num(0.1 * x * g),
            ]);
        }
        t
    }

    fn constraint_table(&self, e: &Evaluation) -> Table {
        let mut t = Table::new(
            "constraints",
            &[("constraint", ""), ("unit", ""), ("sense", ""), ("limit", ""), ("base", ""), ("optimum", ""), ("active", "")],
        );
        for (((c, (v, _)), (b, _)), violation) in self.constraints.iter().zip(&e.constraints).zip(&self.base.constraints).zip(&e.violations)
        {
            let (name, unit, limit, at_least) = c;
            let active = if *violation > optimize::FEASIBLE {
                "violated"
            } else if (v - limit).abs() <= ACTIVE * limit.abs().max(1e-3) {
                "active"
            } else {
                ""
            };
            t.row(vec![
                name.as_str().into(),
                unit.as_str().into(),
                if *at_least { "≥" } else { "≤" }.into(),
                Cell::Num(*limit),
                Cell::Num(*b),
                Cell::Num(*v),
                active.into(),
            ]);
        }
        t
    }

    fn runs_table(&self) -> Table {
        let mut t =
            Table::new("runs", &[("start", ""), ("speed", "m/s"), ("feasible", ""), ("iterations", ""), ("evaluations", ""), ("stop", "")]);
        for (k, r) in self.runs.iter().enumerate() {
            t.row(match r {
                Ok(r) => {
                    let ok = r.end.feasible();
                    vec![
                        Cell::Int(k as i64),
                        if r.end.found { Cell::Num(r.end.speed) } else { Cell::Empty(format!("> {}", self.v_max)) },
                        if ok { "yes" } else { "no" }.into(),
                        Cell::Int(r.iterations as i64),
                        Cell::Int(r.evaluations as i64),
                        r.stop.as_str().into(),
                    ]
                }
                Err(e) => vec![Cell::Int(k as i64), Cell::Empty(String::new()), "".into(), Cell::Int(0), Cell::Int(0), e.as_str().into()],
            });
        }
        t
    }

    fn pareto_table(&self) -> Table {
        let (name, unit, _, _) = self.constraints.last().cloned().unwrap_or_default();
        let mut t = Table::new("pareto", &[("limit", unit.as_str()), ("value", unit.as_str()), ("speed", "m/s"), ("constraint", "")]);
        for (limit, run) in &self.pareto {
            t.row(match run {
                Some(r) => {
                    let v = r.end.constraints.last().map_or(f64::NAN, |c| c.0);
                    let speed = if r.end.found { Cell::Num(r.end.speed) } else { Cell::Empty(format!("> {}", self.v_max)) };
                    vec![Cell::Num(*limit), Cell::Num(v), speed, name.as_str().into()]
                }
                None => vec![Cell::Num(*limit), Cell::Empty("infeasible".into()), Cell::Empty(String::new()), name.as_str().into()],
            });
        }
        t
    }

    /// Without a Pareto trace: the largest Re λ against speed at the base design and at
    /// the optimum, the optimum's unstable bands shaded. With one: the hunting speed
    /// against the last constraint's value at each limit.
    pub fn plot(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
        let best = self.best_run().ok_or("no run to plot")?;
        if self.pareto.is_empty() {
            let m = &best.end.map;
            let v0 = m.speeds[0];
            let shades: Vec<Shade> = m
                .bands
                .iter()
                .map(|b| Shade {
                    name: format!("optimum unstable: {}", b.class.name()),
                    from: b.from(v0),
                    to: b.to().unwrap_or(self.v_max),
                })
                .collect();
            let base = if self.base.map.speeds == m.speeds { self.base.map.growth.clone() } else { vec![f64::NAN; m.speeds.len()] };
            let series = [Series::new("largest Re λ, base design", base), Series::new("largest Re λ, optimum", m.growth.clone())];
            let chart = Chart { title, x_label: "speed (m/s)", y_label: "largest Re λ (1/s)", log_x: false, log_y: false };
            return plot::speed_bands(prefix, &chart, &m.speeds, &series, &shades);
        }
        let (name, unit, _, _) = self.constraints.last().cloned().unwrap_or_default();
        let pts: Vec<(f64, f64)> = self
            .pareto
            .iter()
            .filter_map(|(_, r)| r.as_ref())
            .map(|r| (r.end.constraints.last().map_or(f64::NAN, |c| c.0), r.end.speed))
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let x_label = if unit.is_empty() { name.clone() } else { format!("{name} ({unit})") };
        let title = format!("{title}: Pareto trace");
        let chart = Chart { title: &title, x_label: &x_label, y_label: &format!("{} (m/s)", self.objective), log_x: false, log_y: false };
        let label = format!("optimum at each limit ({} m/s: stable to the top of the scan)", self.v_max);
        plot::points(prefix, &chart, &x, &[Series::new(label, y)])
    }
}

fn at_bound(v: &optimize::Variable, x: f64) -> &'static str {
    let frac = if v.lo > 0.0 { (x / v.lo).ln() / (v.hi / v.lo).ln() } else { (x - v.lo) / (v.hi - v.lo) };
    if frac <= AT_BOUND {
        "lower"
    } else if frac >= 1.0 - AT_BOUND {
        "upper"
    } else {
        ""
    }
}

fn failed(runs: &[Result<Run, AnalysisError>]) -> AnalysisError {
    runs.iter().find_map(|r| r.as_ref().err().cloned()).unwrap_or_else(|| AnalysisError::BadArgument("no start was run".into()))
}
