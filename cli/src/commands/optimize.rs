//! `optimize`: maximise the hunting speed (the first band that opens in the scan) over
//! design variables (L-BFGS on exact gradients, several starts in parallel), with every
//! mode stable over --operating, the body modes damped to --zeta there and, with
//! --rms-max, an output's RMS response to an FRA track class limited; --pareto traces
//! the optimum against the last constraint's limit. The report: the optimum, the active
//! bounds and constraints there, the exact sensitivities of the hunting speed, every run.

use crate::args::{AmplitudeArgs, ScanArgs, WheelArgs, finite, small_count, track_class};
use crate::commands::Render;
use crate::commands::speed_family;
use crate::error::{Fail, Res};
use crate::plot::{self, Chart, Series, Shade};
use crate::progress::Progress;
use crate::report::{Cell, Report, Table, mph};
use crate::session::Session;
use analysis::scan::ScanSpec;
use analysis::track::TrackClass;
use optimize::{Evaluation, Objective, Outcome, Problem, Request, RmsLimit, Run, Spelling, constraint_state};
use serde::Serialize;
use std::path::Path;

/// |dRe λ/dV| below which an onset counts as a kink (1/s per m/s): the bundled car's
/// crossings have slopes of 0.08–0.26.
const KINK_SLOPE: f64 = 1e-3;

/// The design problem.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Design variables, comma-separated: NAME (bounds ¼ and 4 × the base value) or NAME=LO:HI.
    #[arg(long, value_delimiter = ',', required = true)]
    pub vars: Vec<String>,
    /// Operating speeds, FROM:TO m/s: every mode must be stable there.
    #[arg(long)]
    pub operating: Option<String>,
    /// Least damping ratio of the body modes over the operating range (needs body coordinates).
    #[arg(long, default_value_t = 0.0, value_parser = finite, allow_negative_numbers = true)]
    pub zeta: f64,
    /// Speed step of the scans, m/s.
    #[arg(long, default_value_t = ScanSpec::DEFAULT.step, value_parser = finite, allow_negative_numbers = true)]
    pub step: f64,
    /// Number of starts (the base design and spread designs), run in parallel.
    #[arg(long, default_value_t = 8, value_parser = small_count)]
    pub starts: usize,
    /// Largest number of L-BFGS iterations per start.
    #[arg(long, default_value_t = 40, value_parser = small_count)]
    pub iters: usize,
    /// Also trace the optimum against N limits of the last constraint (a Pareto front).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=100))]
    pub pareto: u16,
    /// Upper limit of an output's RMS response on a track (no RMS constraint without it).
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub rms_max: Option<f64>,
    /// The output whose RMS is limited (an `output` of the model the track drives).
    #[arg(long, value_name = "OUTPUT")]
    pub rms_output: Option<String>,
    /// FRA track class of the RMS constraint (1 worst … 6 best).
    #[arg(long, default_value = "4", value_parser = track_class)]
    pub rms_class: TrackClass,
    /// Speed of the RMS constraint, m/s.
    #[arg(long, default_value_t = 25.0, value_parser = finite)]
    pub rms_speed: f64,
    /// The objective harmonically linearised at an amplitude, or over amplitudes.
    #[command(flatten)]
    pub amplitude: AmplitudeArgs,
}

/// What `--amplitude`, `--amplitudes` and `--of` ask to maximise.
fn objective(a: &AmplitudeArgs) -> Res<Objective> {
    Ok(match (a.amplitude, &a.amplitudes, &a.of) {
        (Some(amplitude), _, Some(of)) => Objective::AtAmplitude { of: of.clone(), amplitude },
        (None, Some(amps), of) => Objective::OverAmplitudes { of: of.clone(), amplitudes: amps.0.clone() },
        (None, None, Some(_)) => {
            crate::fail!("--of states whose amplitude --amplitude or --amplitudes gives: give one of them, or drop --of")
        }
        _ => Objective::Hunting,
    })
}

/// What `optimize` found, for the report and the plot.
#[derive(Debug)]
pub struct Optimum {
    o: Outcome,
    title: String,
    model: String,
}

/// The RMS limit of `--rms-max`, on the model the track drives.
fn rms_limit<'a>(s: &'a Session<'a>, a: &Args, wheels: &WheelArgs) -> Res<Option<RmsLimit<'a>>> {
    let Some(limit) = a.rms_max else { return Ok(None) };
    let specs = wheels.given()?.to_vec();
    let output = a.rms_output.as_deref().ok_or_else(|| Fail("--rms-max limits an output: name it with --rms-output OUTPUT".into()))?;
    Ok(Some(RmsLimit::new(output, limit, (a.rms_class, a.rms_speed), s.track(), specs)))
}

/// Runs the optimisation on the session's set: the arguments as an [`optimize::Request`],
/// whose rules decide what is refused.
pub fn run(s: &Session, scan: &ScanArgs, a: &Args, wheels: &WheelArgs) -> Res<Optimum> {
    let (family, body) = speed_family(s, scan)?;
    let operating = a.operating.as_deref().map(|r| optimize::parse_range(r).map_err(|e| Fail(format!("--operating {e}")))).transpose()?;
    let request = Request {
        family,
        laws: s.laws.clone(),
        vars: a.vars.clone(),
        scan: (scan.vmin, scan.vmax, a.step),
        body,
        operating,
        zeta: a.zeta,
        rms: rms_limit(s, a, wheels)?,
        objective: objective(&a.amplitude)?,
        spelling: Spelling::Cli,
    };
    let problem = request.problem()?;
    let title = title(s, &problem, a);
    let bar = Progress::new(a.starts * (1 + a.pareto as usize));
    let o = optimize::solve(&problem, (a.starts, a.iters as u64, a.pareto as usize), |d| bar.tick(d))?;
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(a.starts);
    let title = format!("{title}: {} over {}, {} starts on {workers} threads", o.objective, a.vars.join(", "), a.starts);
    Ok(Optimum { o, title, model: s.model().name().to_string() })
}

/// The report's title: the set, and how friction is treated by the objective.
fn title(s: &Session, problem: &Problem, a: &Args) -> String {
    let sys = s.set.system();
    if let Some(o) = &problem.over_amplitudes {
        return format!(
            "{} (the nonlinear critical speed over {} amplitudes of {} from {} to {}, harmonically linearised)",
            s.title,
            o.amplitudes.len(),
            sys.coords[o.reference.iamax()],
            o.amplitudes[0],
            o.amplitudes[o.amplitudes.len() - 1]
        );
    }
    match &problem.at_amplitude {
        Some(at) => format!(
            "{} (friction harmonically linearised at {} {} of {})",
            s.title,
            at.amplitude,
            sys.coord_units[at.reference.iamax()],
            a.amplitude.of.as_deref().unwrap_or("")
        ),
        None => s.linear_title(),
    }
}

impl Optimum {
    /// Summary, design table (bounds, base, optimum, active bound, sensitivities), the
    /// constraints (limit, base, optimum, active), the runs and the Pareto trace.
    fn summary(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        let Some(best) = self.o.best_run() else {
            r.field("verdict", "", "no start could be evaluated");
            return r;
        };
        let e = &best.end;
        let speed_cell = |e: &Evaluation| if e.found { Cell::Num(e.speed) } else { Cell::Empty(format!("> {}", self.o.v_max)) };
        r.field("objective", "", self.o.objective.as_str());
        r.field("base_speed", "m/s", speed_cell(&self.o.base));
        r.field("optimum_speed", "m/s", speed_cell(e));
        r.field(
            "optimum_speed_mph",
            "mph",
            if e.found { Cell::Num(mph(e.speed)) } else { Cell::Empty(format!("> {:.1}", mph(self.o.v_max))) },
        );
        if let Some(c) = e.class {
            r.field("optimum_band", "", c.name());
        }
        if e.onset_slope.is_finite() {
            r.field("onset_slope", "1/s per m/s", e.onset_slope);
        }
        let feasible = e.feasible();
        r.field("feasible", "", if feasible { "yes" } else { "no: a constraint is violated at the best design found" });
        r.field("evaluations", "", Cell::Int(self.o.runs.iter().flatten().map(|r| r.evaluations as i64).sum()));
        if let Some(note) = kink_note(e) {
            r.field("note", "", note);
        }
        r.tables.push(self.design_table(best));
        r.tables.push(self.constraint_table(e));
        r.tables.push(self.runs_table());
        if !self.o.pareto.is_empty() {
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
        for (k, v) in self.o.vars.iter().enumerate() {
            let x = best.end.design[k];
            let bound = v.at_bound(x).map_or("", optimize::Bound::name);
            let sens = Sensitivity::at(&best.end, x, best.end.speed_gradient[k]);
            t.row(vec![
                v.name.as_str().into(),
                Cell::Num(v.lo),
                Cell::Num(v.hi),
                Cell::Num(self.o.base.design[k]),
                Cell::Num(x),
                bound.into(),
                sens.cell(sens.per_unit),
                sens.cell(sens.per_10_percent),
            ]);
        }
        t
    }

    fn constraint_table(&self, e: &Evaluation) -> Table {
        let mut t = Table::new(
            "constraints",
            &[("constraint", ""), ("unit", ""), ("sense", ""), ("limit", ""), ("base", ""), ("optimum", ""), ("active", "")],
        );
        for (((c, (v, _)), (b, _)), violation) in
            self.o.constraints.iter().zip(&e.constraints).zip(&self.o.base.constraints).zip(&e.violations)
        {
            let (name, unit, limit, at_least) = c;
            let active = constraint_state(*limit, *v, *violation).unwrap_or("");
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
        for (k, r) in self.o.runs.iter().enumerate() {
            t.row(match r {
                Ok(r) => {
                    let ok = r.end.feasible();
                    vec![
                        Cell::Int(k as i64),
                        if r.end.found { Cell::Num(r.end.speed) } else { Cell::Empty(format!("> {}", self.o.v_max)) },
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
        let (name, unit, _, _) = self.o.constraints.last().cloned().unwrap_or_default();
        let mut t = Table::new("pareto", &[("limit", unit.as_str()), ("value", unit.as_str()), ("speed", "m/s"), ("constraint", "")]);
        for (limit, run) in &self.o.pareto {
            t.row(match run {
                Some(r) => {
                    let v = r.end.constraints.last().map_or(f64::NAN, |c| c.0);
                    let speed = if r.end.found { Cell::Num(r.end.speed) } else { Cell::Empty(format!("> {}", self.o.v_max)) };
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
    fn chart(&self, prefix: &Path, title: &str) -> Result<plot::Drawn, String> {
        let best = self.o.best_run().ok_or("no run to plot")?;
        if self.o.pareto.is_empty() {
            let m = &best.end.map;
            let v0 = m.speeds[0];
            let shades: Vec<Shade> = m
                .bands
                .iter()
                .map(|b| Shade {
                    name: format!("optimum unstable: {}", b.class.name()),
                    from: b.from(v0),
                    to: b.to().unwrap_or(self.o.v_max),
                })
                .collect();
            let base = if self.o.base.map.speeds == m.speeds { self.o.base.map.growth.clone() } else { vec![f64::NAN; m.speeds.len()] };
            let series = [Series::new("largest Re λ, base design", base), Series::new("largest Re λ, optimum", m.growth.clone())];
            let chart = Chart { title, x_label: "speed (m/s)", y_label: "largest Re λ (1/s)", log_x: false, log_y: false };
            return plot::speed_bands(prefix, &chart, &m.speeds, &series, &shades);
        }
        let (name, unit, _, _) = self.o.constraints.last().cloned().unwrap_or_default();
        let pts: Vec<(f64, f64)> = self
            .o
            .pareto
            .iter()
            .filter_map(|(_, r)| r.as_ref())
            .map(|r| (r.end.constraints.last().map_or(f64::NAN, |c| c.0), r.end.speed))
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        let x_label = if unit.is_empty() { name.clone() } else { format!("{name} ({unit})") };
        let title = format!("{title}: Pareto trace");
        let chart = Chart { title: &title, x_label: &x_label, y_label: &format!("{} (m/s)", self.o.objective), log_x: false, log_y: false };
        let label = format!("optimum at each limit ({} m/s: stable to the top of the scan)", self.o.v_max);
        plot::points(prefix, &chart, &x, &[Series::new(label, y)])
    }
}

/// A design variable in JSON.
#[derive(Serialize)]
struct VariableView<'a> {
    variable: &'a str,
    lower: f64,
    upper: f64,
    base: f64,
    optimum: f64,
    at_bound: Option<&'a str>,
    /// None where the hunting speed is not differentiable (at a kink).
    d_speed_d_variable: Option<f64>,
    speed_per_10_percent: Option<f64>,
}

/// A constraint in JSON (`at_least`: the value must be at least the limit).
#[derive(Serialize)]
struct ConstraintView<'a> {
    constraint: &'a str,
    unit: &'a str,
    at_least: bool,
    limit: f64,
    base: f64,
    optimum: f64,
    state: Option<&'a str>,
}

/// A start's run in JSON (`speed` null: stable to the top of the scan, or not evaluated).
#[derive(Serialize)]
struct RunView<'a> {
    start: usize,
    speed: Option<f64>,
    feasible: bool,
    iterations: u64,
    evaluations: usize,
    stop: &'a str,
}

/// A point of the Pareto trace (`value`, `speed` null: no feasible design at the limit).
#[derive(Serialize)]
struct ParetoView {
    limit: f64,
    value: Option<f64>,
    speed: Option<f64>,
}

/// `optimize` in JSON.
#[derive(Serialize)]
struct View<'a> {
    objective: &'a str,
    v_max: f64,
    base_speed: Option<f64>,
    optimum_speed: Option<f64>,
    optimum_speed_mph: Option<f64>,
    optimum_band: Option<&'a str>,
    onset_slope: Option<f64>,
    feasible: bool,
    evaluations: usize,
    note: Option<&'a str>,
    design: Vec<VariableView<'a>>,
    constraints: Vec<ConstraintView<'a>>,
    runs: Vec<RunView<'a>>,
    pareto: Vec<ParetoView>,
    pareto_constraint: Option<&'a str>,
    units: std::collections::BTreeMap<&'static str, &'static str>,
}

/// Is the onset at a kink: its root barely crossing the axis, so that the hunting speed
/// is not differentiable there (a linear prediction would read 3×10⁵ m/s per 10 %)?
fn at_kink(onset_slope: f64) -> bool {
    onset_slope.is_finite() && onset_slope.abs() < KINK_SLOPE
}

/// The hunting speed's sensitivity to one variable at value `x`: per unit and per 10 %
/// of it, or neither where the speed is not differentiable.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sensitivity {
    per_unit: Option<f64>,
    per_10_percent: Option<f64>,
}

impl Sensitivity {
    fn at(e: &Evaluation, x: f64, gradient: f64) -> Sensitivity {
        Sensitivity::of(e.onset_slope, x, gradient)
    }

    fn of(onset_slope: f64, x: f64, gradient: f64) -> Sensitivity {
        if at_kink(onset_slope) {
            Sensitivity { per_unit: None, per_10_percent: None }
        } else {
            Sensitivity { per_unit: Some(gradient), per_10_percent: Some(0.1 * x * gradient) }
        }
    }

    /// A table cell: the number, or why there is none.
    fn cell(&self, v: Option<f64>) -> Cell {
        v.map_or_else(|| Cell::Empty("not differentiable here".into()), Cell::Num)
    }
}

/// The note on an onset at a kink, when it is one.
fn kink_note(e: &Evaluation) -> Option<&'static str> {
    at_kink(e.onset_slope).then_some(
        "the onset root barely crosses the axis (|dRe λ/dV| small): the optimum sits at a kink, and the sensitivities hold on one side of it only",
    )
}

impl Optimum {
    fn view(&self) -> Result<View<'_>, String> {
        let best = self.o.best_run().ok_or("no start could be evaluated")?;
        let e = &best.end;
        let found = |e: &Evaluation| e.found.then_some(e.speed);
        let design = self
            .o
            .vars
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let x = e.design[k];
                let sens = Sensitivity::at(e, x, e.speed_gradient[k]);
                let bound = v.at_bound(x).map(optimize::Bound::name);
                VariableView {
                    variable: &v.name,
                    lower: v.lo,
                    upper: v.hi,
                    base: self.o.base.design[k],
                    optimum: x,
                    at_bound: bound,
                    d_speed_d_variable: sens.per_unit,
                    speed_per_10_percent: sens.per_10_percent,
                }
            })
            .collect();
        let constraints = self
            .o
            .constraints
            .iter()
            .zip(&e.constraints)
            .zip(&self.o.base.constraints)
            .zip(&e.violations)
            .map(|((((name, unit, limit, at_least), (v, _)), (b, _)), violation)| ConstraintView {
                constraint: name,
                unit,
                at_least: *at_least,
                limit: *limit,
                base: *b,
                optimum: *v,
                state: constraint_state(*limit, *v, *violation),
            })
            .collect();
        let runs = self
            .o
            .runs
            .iter()
            .enumerate()
            .map(|(k, r)| match r {
                Ok(r) => RunView {
                    start: k,
                    speed: found(&r.end),
                    feasible: r.end.feasible(),
                    iterations: r.iterations,
                    evaluations: r.evaluations,
                    stop: &r.stop,
                },
                Err(e) => RunView { start: k, speed: None, feasible: false, iterations: 0, evaluations: 0, stop: e },
            })
            .collect();
        let pareto = self
            .o
            .pareto
            .iter()
            .map(|(limit, run)| ParetoView {
                limit: *limit,
                value: run.as_ref().and_then(|r| r.end.constraints.last().map(|c| c.0)),
                speed: run.as_ref().and_then(|r| found(&r.end)),
            })
            .collect();
        Ok(View {
            objective: &self.o.objective,
            v_max: self.o.v_max,
            base_speed: found(&self.o.base),
            optimum_speed: found(e),
            optimum_speed_mph: found(e).map(mph),
            optimum_band: e.class.map(|c| c.name()),
            onset_slope: e.onset_slope.is_finite().then_some(e.onset_slope),
            feasible: e.feasible(),
            evaluations: self.o.runs.iter().flatten().map(|r| r.evaluations).sum(),
            note: kink_note(e),
            design,
            constraints,
            runs,
            pareto,
            pareto_constraint: (!self.o.pareto.is_empty()).then(|| self.o.constraints.last().map(|c| c.0.as_str())).flatten(),
            units: super::units([
                ("v_max", "m/s"),
                ("base_speed", "m/s"),
                ("optimum_speed", "m/s"),
                ("optimum_speed_mph", "mph"),
                ("onset_slope", "1/s per m/s"),
                ("d_speed_d_variable", "m/s per unit"),
                ("speed_per_10_percent", "m/s"),
                ("speed", "m/s"),
            ]),
        })
    }
}

impl Render for Optimum {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        crate::render::checked(&self.view()?)
    }

    fn report(&self) -> Report {
        self.summary()
    }

    /// Without a Pareto trace, the largest Re λ at the base design and at the optimum; with
    /// one, the hunting speed against the last constraint's value.
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        Ok(vec![self.chart(prefix, &format!("{}: optimum", self.model))?])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_a_kink_the_sensitivities_are_not_numbers() {
        // The grazing onset the old polish reported: dRe λ/dV = 5.6e-6 gave 3e5 m/s per 10 %.
        let kink = Sensitivity::of(5.6e-6, 4.6e6, 0.65);
        assert_eq!(kink, Sensitivity { per_unit: None, per_10_percent: None });
        assert!(matches!(kink.cell(kink.per_10_percent), Cell::Empty(ref s) if s == "not differentiable here"));
        let smooth = Sensitivity::of(0.14, 4.6e6, 2.6e-5);
        assert_eq!(smooth.per_unit, Some(2.6e-5));
        assert!((smooth.per_10_percent.unwrap() - 11.96).abs() < 1e-9);
    }
}
