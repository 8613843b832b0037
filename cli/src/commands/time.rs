//! `time`: the time response from rest (Newmark average acceleration) to a smooth step or
//! a sine in one input, or to a dipped rail joint under every wheel, with a column per
//! coordinate and per model output. A model's friction elements are simulated exactly
//! (stick–slip with located events).

use super::{Render, coord_indices};
use crate::args::{WheelArgs, finite};
use crate::error::Res;
use crate::plot::{self, Chart, Series};
use crate::report::{Cell, Report, Table, mph};
use crate::session::Session;
use analysis::request::{DriveSpec, TimeRequest};
use analysis::time::{DippedJoint, Drive};
use analysis::{Outputs, System};
use nalgebra::DVector;
use serde::Serialize;
use std::path::Path;

/// The drive's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Signal {
    /// A half-cosine step of --amplitude over --rise in one input.
    Step,
    /// A sine of --amplitude at --frequency in one input.
    Sine,
    /// A cosine dip of --depth over --length passed at --speed under every wheel (--wheels).
    Joint,
    /// No input: the free motion from --initial (e.g. onto a limit cycle).
    Free,
}

impl Signal {
    fn name(self) -> &'static str {
        match self {
            Signal::Step => "step",
            Signal::Sine => "sine",
            Signal::Joint => "joint",
            Signal::Free => "free motion",
        }
    }
}

/// The drive and the integration.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Signal shape.
    #[arg(long, value_enum, default_value_t = Signal::Step)]
    pub signal: Signal,
    /// Step, sine: the input driven (default: the first input).
    #[arg(long)]
    pub input: Option<String>,
    /// Step, sine: amplitude, in the input's unit.
    #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
    pub amplitude: f64,
    /// Step: rise time (half-cosine), s.
    #[arg(long, default_value_t = 0.01, value_parser = finite, allow_negative_numbers = true)]
    pub rise: f64,
    /// Sine: frequency, Hz.
    #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
    pub frequency: f64,
    /// Joint: speed, m/s.
    #[arg(long, default_value_t = 10.0, value_parser = finite, allow_negative_numbers = true)]
    pub speed: f64,
    /// Joint: dip depth, m.
    #[arg(long, default_value_t = 0.010, value_parser = finite, allow_negative_numbers = true)]
    pub depth: f64,
    /// Joint: dip length, m.
    #[arg(long, default_value_t = 2.0, value_parser = finite, allow_negative_numbers = true)]
    pub length: f64,
    /// Duration, s.
    #[arg(long, default_value_t = 2.0, value_parser = finite, allow_negative_numbers = true)]
    pub duration: f64,
    /// Time step, s.
    #[arg(long, default_value_t = 0.001, value_parser = finite, allow_negative_numbers = true)]
    pub dt: f64,
    /// Keep every N-th step (and the last): memory and output follow the kept steps, so
    /// a long run at a fine step need not be held whole (at most 2e7 values are kept).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub every: usize,
    /// An initial displacement `COORD=VALUE` (repeatable; the others start at rest).
    #[arg(long = "initial", value_name = "COORD=VALUE")]
    pub initial: Vec<String>,
    /// Coordinates to plot (comma-separated; default: the first six).
    #[arg(long, value_delimiter = ',', value_name = "COORDS")]
    pub show: Vec<String>,
}

/// A time history with what drove it.
#[derive(Debug)]
pub struct TimeResponse {
    title: String,
    sys: System,
    outs: Outputs,
    response: analysis::request::TimeResponse,
    shown: Vec<usize>,
}

/// The initial displacement of `--initial COORD=VALUE`, as (coordinate, value) pairs.
fn initial(given: &[String]) -> Res<Vec<(String, f64)>> {
    given
        .iter()
        .map(|g| {
            let (k, v) = g.split_once('=').ok_or_else(|| crate::error::Fail(format!("--initial {g}: write COORD=VALUE")))?;
            Ok((k.trim().to_string(), finite(v.trim()).map_err(|e| crate::error::Fail(format!("--initial {g}: {e}")))?))
        })
        .collect()
}

/// The drive of `a` by names.
fn drive(a: &Args, wheels: &WheelArgs) -> Res<DriveSpec> {
    Ok(match a.signal {
        Signal::Joint => {
            let joint = DippedJoint { depth: a.depth, length: a.length, speed: a.speed, start: 0.5, left: true, right: true };
            DriveSpec::Joint { joint, wheels: wheels.given()?.to_vec() }
        }
        Signal::Free => DriveSpec::Free,
        Signal::Sine => DriveSpec::Sine { input: a.input.clone(), amplitude: a.amplitude, frequency: a.frequency },
        Signal::Step => DriveSpec::Step { input: a.input.clone(), amplitude: a.amplitude, rise: a.rise },
    })
}

/// The title's account of the drive, its input as the request resolved it.
fn drive_title(sys: &System, a: &Args, drive: &Drive) -> String {
    match drive {
        Drive::Joint { joint, .. } => format!(
            "dipped joint ({:.0} mm over {} m) passed at {} m/s ({:.1} mph)",
            joint.depth * 1e3,
            joint.length,
            joint.speed,
            mph(joint.speed)
        ),
        Drive::Free => "free motion".into(),
        Drive::Step { input, .. } | Drive::Sine { input, .. } => {
            format!("{} of {} {} in {}", a.signal.name(), a.amplitude, sys.input_units[*input], sys.inputs[*input])
        }
    }
}

/// Integrates from rest (or `--initial`): the arguments as an [`analysis::request::TimeRequest`].
pub fn run(s: &Session, a: &Args, wheels: &WheelArgs) -> Res<TimeResponse> {
    let sys = s.set.system();
    let spec = drive(a, wheels)?;
    let what = drive_title(&sys, a, &spec.resolve(&s.set)?);
    let request = TimeRequest { drive: spec, initial: initial(&a.initial)?, duration: a.duration, dt: a.dt, every: a.every };
    let response = request.run(&s.set, &s.laws)?;
    let shown = if a.show.is_empty() { (0..sys.n().min(6)).collect() } else { coord_indices(&sys, "--show", &a.show)? };
    let mut with = match s.set.friction().len() {
        0 => String::new(),
        n => format!(", {n} friction element(s) stick–slip exact"),
    };
    if !s.laws.is_empty() {
        with.push_str(&format!(", {} amplitude-dependent parameter(s) by their instantaneous laws", s.laws.len()));
    }
    if !a.initial.is_empty() {
        with.push_str(&format!(", from {}", a.initial.join(", ")));
    }
    Ok(TimeResponse { title: format!("{}: {what}{with}", s.title), outs: s.set.outputs(), sys, response, shown })
}

impl Render for TimeResponse {
    fn title(&self) -> String {
        self.title.clone()
    }

    /// The time array, then one column (an array over time) per coordinate and per output,
    /// their names and units beside them.
    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct View<'a> {
            t: &'a [f64],
            coords: &'a [String],
            coord_units: &'a [String],
            q: Vec<Vec<f64>>,
            outputs: &'a [String],
            output_units: &'a [String],
            y: Vec<Vec<f64>>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
        }
        let columns = |rows: &[DVector<f64>], n: usize| (0..n).map(|i| rows.iter().map(|r| r[i]).collect()).collect();
        let y = if self.outs.names.is_empty() { Vec::new() } else { columns(&self.response.outputs, self.outs.names.len()) };
        crate::render::checked(&View {
            t: &self.response.history.t,
            coords: &self.sys.coords,
            coord_units: &self.sys.coord_units,
            q: columns(&self.response.history.q, self.sys.n()),
            outputs: &self.outs.names,
            output_units: &self.outs.units,
            y,
            units: super::units([("t", "s"), ("q", "coord_units"), ("y", "output_units")]),
        })
    }

    /// t, every coordinate in its unit, and every output y = C_q q + C_v q̇ + C_a q̈ + D u(t)
    /// (q̈ the integrator's, which satisfies the equations of motion at each step).
    fn report(&self) -> Report {
        let (sys, outs, hist) = (&self.sys, &self.outs, &self.response.history);
        let mut t = Table::new("time", &[("t", "s")]);
        for (c, u) in sys.coords.iter().zip(&sys.coord_units) {
            t.column(c.clone(), u.clone());
        }
        for (c, u) in outs.names.iter().zip(&outs.units) {
            t.column(c.clone(), u.clone());
        }
        let ys = &self.response.outputs;
        for ((time, q), y) in hist.t.iter().zip(&hist.q).zip(ys) {
            let mut row = vec![Cell::Num(*time)];
            row.extend(q.iter().map(|x| Cell::Num(*x)));
            row.extend(y.iter().map(|x| Cell::Num(*x)));
            t.row(row);
        }
        let mut r = Report::new(self.title.clone());
        r.tables.push(t);
        r.text_rows = Some(40);
        r
    }

    /// The shown coordinates against time.
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let (sys, hist) = (&self.sys, &self.response.history);
        let series: Vec<Series> = self
            .shown
            .iter()
            .map(|&c| Series::new(format!("{} ({})", sys.coords[c], sys.coord_units[c]), hist.q.iter().map(|q| q[c]).collect()))
            .collect();
        let unit = self.shown.first().map_or(String::new(), |&c| sys.coord_units[c].clone());
        let y = if self.shown.iter().all(|&c| sys.coord_units[c] == unit) {
            format!("displacement ({unit})")
        } else {
            "displacement (SI)".into()
        };
        let chart = Chart { title: &self.title, x_label: "time (s)", y_label: &y, log_x: false, log_y: false };
        Ok(vec![plot::lines(prefix, &chart, &hist.t, &series)?])
    }
}
