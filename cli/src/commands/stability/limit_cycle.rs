//! `stability --amplitudes A1:A2:N [--of COORD]`: the bifurcation diagram of a model with
//! friction elements or amplitude-dependent parameters ([`analysis::limit_cycle`]) — the
//! limit cycles (speed, amplitude, stable or not) by branch, the linear critical speed
//! (the small-amplitude end) and the nonlinear critical speed (the lowest of any cycle).

use crate::args::{GridArgs, ScanArgs};
use crate::commands::Render;
use crate::error::Res;
use crate::plot::{self, Chart, Series};
use crate::progress::Progress;
use crate::report::{Cell, Num, Report, Table, mph};
use crate::session::Session;
use analysis::amplitude::AmplitudeLaw;
use analysis::bands::ScanSpec;
use analysis::limit_cycle::{self, CyclePoint, Diagram, DiagramSpec};
use serde::Serialize;
use std::path::Path;

/// The diagram of one set.
#[derive(Debug, Clone)]
pub struct DiagramResult {
    diagram: Diagram,
    /// The reference coordinate and its unit.
    reference: (String, String),
    /// The set's amplitude-dependent parameters.
    laws: Vec<AmplitudeLaw>,
    title: String,
    model: String,
}

/// The diagram of the session's set.
pub fn run(s: &Session, scan: &ScanArgs, a: &GridArgs, amplitudes: &[f64], of: Option<&str>) -> Res<DiagramResult> {
    // What a diagram needs before which coordinate it is of.
    analysis::amplitude::require_dependence(s.model(), s.set.values(), &s.laws, "--amplitudes")?;
    let sys = s.set.system();
    let k = analysis::amplitude::reference_coordinate(&sys, of, &s.laws, "--of")?;
    let of = sys.coords[k].clone();
    let speed = crate::commands::speed_param(s.model(), scan.speed.as_deref())?;
    let spec = DiagramSpec {
        speed: &speed,
        reference: analysis::quasi_linear::one_coordinate(sys.n(), k),
        amplitudes: amplitudes.to_vec(),
        laws: &s.laws,
        scan: ScanSpec { v_min: scan.vmin, v_max: scan.vmax, step: a.step, tol: a.tol },
    };
    let bar = Progress::new(amplitudes.len());
    let diagram = limit_cycle::diagram(&s.set, &spec, |i| bar.tick(i))?;
    let unit = sys.coord_units[k].clone();
    let laws = s.laws.clone();
    let title = format!(
        "{}: limit cycles at {} amplitudes of {of} from {} to {} {unit} ({} friction element(s), {} amplitude-dependent parameter(s)), {} to {} m/s (grid {} m/s)",
        s.title,
        amplitudes.len(),
        Num(amplitudes[0]),
        Num(amplitudes[amplitudes.len() - 1]),
        s.set.friction().len(),
        s.laws.len(),
        scan.vmin,
        scan.vmax,
        a.step
    );
    Ok(DiagramResult { diagram, reference: (of, unit), laws, title, model: s.model().name().to_string() })
}

fn stability(p: &CyclePoint) -> &'static str {
    p.stability()
}

impl DiagramResult {
    fn verdict(&self) -> String {
        let (of, unit) = &self.reference;
        let linear = match self.diagram.linear_critical {
            Some(v) => format!("the linear critical speed is {v:.4} m/s"),
            None => "the linear model is stable over the scan".into(),
        };
        let lowest = match self.diagram.nonlinear_critical() {
            Some(p) => {
                format!(
                    "the lowest limit cycle (the nonlinear critical speed) is at {:.4} m/s, {} {unit} of {of}",
                    p.speed,
                    Num(p.amplitude)
                )
            }
            None => "no limit cycle at the amplitudes asked".into(),
        };
        let caveat = match self.diagram.unresolved().len() {
            0 => String::new(),
            n => format!(" ({n} mode(s) could not be followed: see `unresolved`)"),
        };
        format!("{linear}; {lowest}{caveat}")
    }

    fn view(&self) -> View<'_> {
        let point = |p: &CyclePoint| PointView {
            amplitude: p.amplitude,
            speed: p.speed,
            speed_mph: mph(p.speed),
            frequency: p.mode.frequency_hz(),
            kind: if p.onset { "onset" } else { "end" },
            stability: stability(p),
            growth_slope: p.growth_slope.is_finite().then_some(p.growth_slope),
            laws_in_mode: self
                .diagram
                .laws_in_mode(p)
                .into_iter()
                .map(|(l, amplitude, value)| InModeView { parameter: &l.name, of: &l.of, amplitude, value })
                .collect(),
        };
        let low = self.diagram.nonlinear_critical();
        View {
            verdict: self.verdict(),
            reference: &self.reference.0,
            reference_unit: &self.reference.1,
            amplitudes: &self.diagram.amplitudes,
            linear_critical_speed: self.diagram.linear_critical,
            nonlinear_critical_speed: low.map(|p| p.speed),
            nonlinear_critical_amplitude: low.map(|p| p.amplitude),
            branches: self
                .diagram
                .branches
                .iter()
                .map(|b| BranchView { points: b.iter().map(|&i| point(&self.diagram.points[i])).collect() })
                .collect(),
            laws: self
                .laws
                .iter()
                .map(|l| LawView { parameter: &l.name, of: &l.of, table: l.points.iter().map(|&(a, v)| [a, v]).collect() })
                .collect(),
            unresolved: self
                .diagram
                .unresolved()
                .into_iter()
                .map(|(amplitude, speed, why)| UnresolvedView { amplitude, speed, why })
                .collect(),
            units: crate::commands::units([
                ("amplitude", "the reference's unit (m or rad)"),
                ("speed", "m/s"),
                ("speed_mph", "mph"),
                ("frequency", "Hz"),
                ("growth_slope", "1/s per unit of amplitude"),
                ("linear_critical_speed", "m/s"),
                ("nonlinear_critical_speed", "m/s"),
            ]),
        }
    }

    fn summary(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        r.field("verdict", "", self.verdict());
        match self.diagram.linear_critical {
            Some(v) => r.field("linear_critical_speed", "m/s", v),
            None => r.field("linear_critical_speed", "m/s", Cell::Empty("none in the scan".into())),
        }
        if let Some(p) = self.diagram.nonlinear_critical() {
            r.field("nonlinear_critical_speed", "m/s", p.speed);
            r.field("nonlinear_critical_speed_mph", "mph", mph(p.speed));
            r.field("at_amplitude", &self.reference.1, p.amplitude);
        }
        let mut t = Table::new(
            "limit_cycles",
            &[
                ("branch", ""),
                ("amplitude", self.reference.1.as_str()),
                ("speed", "m/s"),
                ("speed_mph", "mph"),
                ("frequency", "Hz"),
                ("kind", ""),
                ("stability", ""),
            ],
        );
        for (b, branch) in self.diagram.branches.iter().enumerate() {
            for &i in branch {
                let p = &self.diagram.points[i];
                t.row(vec![
                    Cell::Num((b + 1) as f64),
                    Cell::Num(p.amplitude),
                    Cell::Num(p.speed),
                    Cell::Num(mph(p.speed)),
                    Cell::Num(p.mode.frequency_hz()),
                    if p.onset { "onset" } else { "end" }.into(),
                    stability(p).into(),
                ]);
            }
        }
        r.tables.push(t);
        let unresolved = self.diagram.unresolved();
        if !unresolved.is_empty() {
            let mut t = Table::new("unresolved", &[("amplitude", self.reference.1.as_str()), ("speed", "m/s"), ("why", "")]);
            for (a, v, why) in unresolved {
                t.row(vec![Cell::Num(a), Cell::Num(v), why.into()]);
            }
            r.tables.push(t);
        }
        r
    }
}

#[derive(Serialize)]
struct PointView<'a> {
    amplitude: f64,
    speed: f64,
    speed_mph: f64,
    frequency: f64,
    /// `onset`: the growth rate rises through zero with speed here; `end`: it falls.
    kind: &'static str,
    /// `stable` (∂σ/∂A < 0), `unstable`, or `unknown`.
    stability: &'static str,
    growth_slope: Option<f64>,
    /// Each law of a coordinate other than the reference, solved with the mode.
    laws_in_mode: Vec<InModeView<'a>>,
}

/// A law solved with a point's mode: its coordinate's amplitude in the mode and its value there.
#[derive(Serialize)]
struct InModeView<'a> {
    parameter: &'a str,
    of: &'a str,
    amplitude: f64,
    value: f64,
}

#[derive(Serialize)]
struct BranchView<'a> {
    points: Vec<PointView<'a>>,
}

#[derive(Serialize)]
struct LawView<'a> {
    parameter: &'a str,
    of: &'a str,
    table: Vec<[f64; 2]>,
}

#[derive(Serialize)]
struct UnresolvedView<'a> {
    amplitude: f64,
    speed: f64,
    why: &'a str,
}

/// `stability --amplitudes` in JSON.
#[derive(Serialize)]
struct View<'a> {
    verdict: String,
    reference: &'a str,
    reference_unit: &'a str,
    amplitudes: &'a [f64],
    linear_critical_speed: Option<f64>,
    nonlinear_critical_speed: Option<f64>,
    nonlinear_critical_amplitude: Option<f64>,
    branches: Vec<BranchView<'a>>,
    laws: Vec<LawView<'a>>,
    unresolved: Vec<UnresolvedView<'a>>,
    units: std::collections::BTreeMap<&'static str, &'static str>,
}

impl Render for DiagramResult {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        crate::render::checked(&self.view())
    }

    /// The verdict, the critical speeds, and every limit cycle by branch.
    fn report(&self) -> Report {
        self.summary()
    }

    /// Limit-cycle amplitude against speed, stable and unstable cycles apart, the linear
    /// critical speed marked at zero amplitude.
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let mut x: Vec<f64> = self.diagram.points.iter().map(|p| p.speed).collect();
        x.extend(self.diagram.linear_critical);
        x.sort_by(f64::total_cmp);
        x.dedup();
        let series = |name: &str, keep: &dyn Fn(&CyclePoint) -> bool| {
            let y =
                x.iter().map(|v| self.diagram.points.iter().find(|p| p.speed == *v && keep(p)).map_or(f64::NAN, |p| p.amplitude)).collect();
            Series::new(name, y)
        };
        let mut all = vec![
            series("unstable limit cycles", &|p| p.stable() == Some(false)),
            series("stable limit cycles", &|p| p.stable() == Some(true)),
        ];
        if let Some(v) = self.diagram.linear_critical {
            all.push(Series::new("linear critical speed", x.iter().map(|s| if *s == v { 0.0 } else { f64::NAN }).collect()));
        }
        let (of, unit) = &self.reference;
        let title = format!("{}: limit cycles (amplitude of {of} against speed)", self.model);
        let y_label = format!("amplitude of {of} ({unit})");
        let chart = Chart { title: &title, x_label: "speed (m/s)", y_label: &y_label, log_x: false, log_y: false };
        Ok(vec![plot::diagram(prefix, &chart, &x, &all)?])
    }
}
