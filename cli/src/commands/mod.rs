//! The analyses every model offers from the shell — matrices, modes, frequency response,
//! time response, stability and design studies — computed on any [`Parametric`] model and
//! presented as [`Report`]s and plots. `eom` runs them on a `.eom` file compiled at run
//! time; `freightcar` on the generated 13-DOF kernels, with its mode names.

use crate::plot::{self, Chart, Series};
use crate::report::{Cell, Report, Table};

mod optimize;
mod stability;
use analysis::frf::FrfWorkspace;
use analysis::modes::{self, ModeLabel};
use analysis::time::TimeHistory;
use analysis::{AnalysisError, Checked, Complex, Outputs, Parametric, System};
use nalgebra::DVector;
pub use optimize::{OptimizeResult, pareto_limits};
pub use stability::{LOCUS_MAX_DAMPING, StabilityResult, StudyResult, locus_prefix};
use std::path::{Path, PathBuf};

/// Names a mode from its shape (e.g. the freight car's "lower sway"), or not.
pub type Namer<'a> = &'a dyn Fn(&System, &DVector<Complex<f64>>) -> Option<String>;

/// No mode names: the dominant coordinates say it.
pub fn no_names(_: &System, _: &DVector<Complex<f64>>) -> Option<String> {
    None
}

pub use crate::report::mph;

/// A mode's description: the namer's name, else the analysis's ("rigid body"), then
/// the dominant coordinates.
pub(crate) fn describe(sys: &System, label: &ModeLabel, shape: &DVector<Complex<f64>>, namer: Namer<'_>) -> String {
    let name = if label.name.is_empty() { namer(sys, shape).unwrap_or_default() } else { label.name.clone() };
    ModeLabel { name, dominant: label.dominant.clone() }.describe()
}

/// The steady load Q0 of the model's `load` statements and the static deflection
/// K q = Q0 under it, per coordinate.
pub fn statics(model: &dyn Parametric, values: &[f64], title: &str) -> Result<Report, AnalysisError> {
    let sys = model.system(values)?.checked()?;
    let load = model.load_unchecked(values);
    let q = sys.static_deflection(&load)?;
    let mut t = Table::new("static", &[("coordinate", ""), ("load", "N or N*m"), ("deflection", ""), ("unit", "")]);
    for i in 0..sys.n() {
        t.row(vec![sys.coords[i].as_str().into(), Cell::Num(load[i]), Cell::Num(q[i]), sys.coord_units[i].as_str().into()]);
    }
    let mut r = Report::new(format!("{title}: static deflection under the steady load (K q = Q0)"));
    if load.iter().all(|x| *x == 0.0) {
        r.field("note", "", "the model declares no load: the deflection is zero");
    }
    r.tables.push(t);
    Ok(r)
}

/// The parameter values with their units.
pub fn params_table(model: &dyn Parametric, values: &[f64]) -> Table {
    let mut t = Table::new("params", &[("name", ""), ("value", ""), ("unit", "")]);
    for ((n, u), v) in model.param_names().iter().zip(model.param_units()).zip(values) {
        t.row(vec![n.as_str().into(), Cell::Num(*v), u.as_str().into()]);
    }
    t
}

/// The parameter set, then M, C, K, B0, B1 as tables with row and column names.
pub fn matrices(model: &dyn Parametric, values: &[f64]) -> Result<Report, AnalysisError> {
    let sys = model.system(values)?;
    let mut r = Report::new(format!("{}: M q̈ + C q̇ + K q = B0 u + B1 u̇ (SI units of each row and column)", model.name()));
    r.tables.push(params_table(model, values));
    for (name, a, cols) in [
        ("M", &sys.m, &sys.coords),
        ("C", &sys.c, &sys.coords),
        ("K", &sys.k, &sys.coords),
        ("B0", &sys.b0, &sys.inputs),
        ("B1", &sys.b1, &sys.inputs),
    ] {
        let mut t = Table::new(name, &[("row", "")]);
        for c in cols {
            t.column(c.clone(), "SI");
        }
        for (i, row) in sys.coords.iter().enumerate() {
            let mut cells = vec![Cell::Text(row.clone())];
            cells.extend((0..a.ncols()).map(|j| Cell::Num(a[(i, j)])));
            t.row(cells);
        }
        r.tables.push(t);
    }
    Ok(r)
}

/// Undamped and damped modes.
pub fn modes(sys: &Checked, title: &str, namer: Namer<'_>) -> Result<Report, AnalysisError> {
    let und = modes::undamped(sys)?;
    let dam = modes::damped(sys)?;
    let mut r = Report::new(title);
    let mut u = Table::new("undamped", &[("mode", ""), ("frequency", "Hz"), ("description", "")]);
    for (i, m) in und.iter().enumerate() {
        let shape = m.shape.map(|v| Complex::new(v, 0.0));
        u.row(vec![Cell::Int(i as i64 + 1), m.frequency_hz.into(), describe(sys, &m.label, &shape, namer).into()]);
    }
    let mut d = Table::new(
        "damped",
        &[
            ("mode", ""),
            ("re", "1/s"),
            ("im", "1/s"),
            ("frequency", "Hz"),
            ("damped_frequency", "Hz"),
            ("damping_ratio", ""),
            ("description", ""),
        ],
    );
    for (i, m) in dam.iter().enumerate() {
        d.row(vec![
            Cell::Int(i as i64 + 1),
            m.eigenvalue.re.into(),
            m.eigenvalue.im.into(),
            m.frequency_hz.into(),
            m.damped_frequency_hz.into(),
            m.damping_ratio.into(),
            describe(sys, &m.label, &m.shape, namer).into(),
        ]);
    }
    r.tables.extend([u, d]);
    Ok(r)
}

/// Frequency responses of output coordinates to inputs over a frequency grid.
#[derive(Debug, Clone)]
pub struct FrfResult {
    /// Frequencies, Hz.
    pub freqs: Vec<f64>,
    /// `(output, input, unit of output per unit of input)`, output-major.
    pub pairs: Vec<(String, String, String)>,
    /// H at each frequency, per pair.
    pub h: Vec<Vec<Complex<f64>>>,
}

/// A row of a frequency response.
enum Row {
    /// A coordinate.
    Coord(usize),
    /// A model output.
    Output(usize),
}

/// Unwrapped phase in degrees: no jumps of 360° between neighbouring frequencies.
pub fn unwrapped_phase_deg(h: &[Complex<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(h.len());
    let mut offset = 0.0;
    let mut last: Option<f64> = None;
    for c in h {
        let p = c.arg().to_degrees();
        if let Some(prev) = last {
            let q = p + offset;
            offset += -360.0 * ((q - prev) / 360.0).round();
        }
        let q = p + offset;
        out.push(q);
        last = Some(q);
    }
    out
}

impl FrfResult {
    /// Solves Z(jω) H = B at each frequency for the named inputs and coordinates.
    pub fn compute(sys: &System, inputs: &[String], outputs: &[String], freqs: Vec<f64>) -> Result<FrfResult, AnalysisError> {
        FrfResult::compute_with(sys, &Outputs::default(), inputs, outputs, freqs)
    }

    /// The same for rows that are coordinates or the model's `output`s: an output's
    /// response is Σᵢ (C_q + jω C_v − ω² C_a)ᵢ Hᵢ + D.
    pub fn compute_with(
        sys: &System,
        outs: &Outputs,
        inputs: &[String],
        names: &[String],
        freqs: Vec<f64>,
    ) -> Result<FrfResult, AnalysisError> {
        if let Some(f) = freqs.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
            return Err(AnalysisError::BadArgument(format!("frequencies must be finite and not negative, got {f} Hz")));
        }
        let cols: Vec<usize> = inputs.iter().map(|i| sys.input(i)).collect::<Result<_, _>>()?;
        let rows: Vec<Row> = names
            .iter()
            .map(|o| match (sys.coord(o), outs.index(o)) {
                (Ok(i), _) => Ok(Row::Coord(i)),
                (Err(_), Some(k)) => Ok(Row::Output(k)),
                (Err(e), None) => Err(if outs.names.is_empty() {
                    e
                } else {
                    AnalysisError::UnknownName { kind: "coordinate or output", name: o.clone() }
                }),
            })
            .collect::<Result<_, _>>()?;
        let mut ws = FrfWorkspace::for_inputs(sys, &cols);
        let mut h: Vec<Vec<Complex<f64>>> = vec![Vec::with_capacity(freqs.len()); cols.len() * rows.len()];
        for &f in &freqs {
            let omega = 2.0 * std::f64::consts::PI * f;
            let frf = ws.solve(omega)?;
            for (a, r) in rows.iter().enumerate() {
                for (b, &col) in cols.iter().enumerate() {
                    let v = match *r {
                        Row::Coord(i) => frf.get(i, b),
                        Row::Output(k) => {
                            (0..sys.n())
                                .map(|i| {
                                    Complex::new(outs.cq[(k, i)] - omega * omega * outs.ca[(k, i)], omega * outs.cv[(k, i)]) * frf.get(i, b)
                                })
                                .sum::<Complex<f64>>()
                                + outs.d[(k, col)]
                        }
                    };
                    h[a * cols.len() + b].push(v);
                }
            }
        }
        let unit = |r: &Row| match *r {
            Row::Coord(i) => (sys.coords[i].clone(), sys.coord_units[i].clone()),
            Row::Output(k) => (outs.names[k].clone(), outs.units[k].clone()),
        };
        let pairs = rows
            .iter()
            .flat_map(|r| cols.iter().map(move |&c| (r, c)))
            .map(|(r, c)| {
                let (name, u) = unit(r);
                (name, sys.inputs[c].clone(), format!("{u}/{}", sys.input_units[c]))
            })
            .collect();
        Ok(FrfResult { freqs, pairs, h })
    }

    /// Re, Im, magnitude and unwrapped phase per pair, by frequency.
    pub fn report(&self, title: &str) -> Report {
        let mut t = Table::new("frf", &[("frequency", "Hz")]);
        for (o, i, u) in &self.pairs {
            t.column(format!("{o}/{i}_re"), u.clone());
            t.column(format!("{o}/{i}_im"), u.clone());
            t.column(format!("{o}/{i}_magnitude"), u.clone());
            t.column(format!("{o}/{i}_phase"), "deg");
        }
        let phases: Vec<Vec<f64>> = self.h.iter().map(|v| unwrapped_phase_deg(v)).collect();
        for (k, f) in self.freqs.iter().enumerate() {
            let mut row = vec![Cell::Num(*f)];
            for (v, ph) in self.h.iter().zip(&phases) {
                row.extend([v[k].re, v[k].im, v[k].norm(), ph[k]].map(Cell::Num));
            }
            t.row(row);
        }
        let mut r = Report::new(title);
        r.tables.push(t);
        r.text_rows = Some(40);
        r
    }

    /// A Bode plot: magnitude and unwrapped phase.
    pub fn plot(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
        let mag: Vec<Series> = self
            .pairs
            .iter()
            .zip(&self.h)
            .map(|((o, i, u), v)| Series::new(format!("{o} / {i} ({u})"), v.iter().map(|c| c.norm()).collect()))
            .collect();
        let phase: Vec<Series> =
            self.pairs.iter().zip(&self.h).map(|((o, i, _), v)| Series::new(format!("{o} / {i}"), unwrapped_phase_deg(v))).collect();
        let unit =
            if self.pairs.iter().all(|p| p.2 == self.pairs[0].2) { self.pairs[0].2.clone() } else { "output unit per input unit".into() };
        plot::bode(prefix, title, &unit, &self.freqs, &mag, &phase)
    }
}

/// A time history as a table: t and every coordinate, in its unit.
pub fn time_report(sys: &System, hist: &TimeHistory, title: &str) -> Report {
    time_report_with(sys, hist, &Outputs::default(), &|_| Vec::new(), title)
}

/// [`time_report`] with the model's `output`s as further columns, y = C_q q + C_v q̇ +
/// C_a q̈ + D u(t) (q̈ the integrator's, which satisfies the equations of motion at each
/// step), `inputs(t)` giving u at each time.
pub fn time_report_with(sys: &System, hist: &TimeHistory, outs: &Outputs, inputs: &dyn Fn(f64) -> Vec<f64>, title: &str) -> Report {
    let mut t = Table::new("time", &[("t", "s")]);
    for (c, u) in sys.coords.iter().zip(&sys.coord_units) {
        t.column(c.clone(), u.clone());
    }
    for (c, u) in outs.names.iter().zip(&outs.units) {
        t.column(c.clone(), u.clone());
    }
    for (((time, q), v), a) in hist.t.iter().zip(&hist.q).zip(&hist.v).zip(&hist.a) {
        let mut row = vec![Cell::Num(*time)];
        row.extend(q.iter().map(|x| Cell::Num(*x)));
        if !outs.names.is_empty() {
            let u = DVector::from_vec(inputs(*time));
            let y = &outs.cq * q
                + &outs.cv * v
                + &outs.ca * a
                + if u.len() == outs.d.ncols() { &outs.d * u } else { DVector::zeros(outs.names.len()) };
            row.extend(y.iter().map(|x| Cell::Num(*x)));
        }
        t.row(row);
    }
    let mut r = Report::new(title);
    r.tables.push(t);
    r.text_rows = Some(40);
    r
}

/// Plots chosen coordinates of a time history.
pub fn time_plot(sys: &System, hist: &TimeHistory, coords: &[usize], prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
    let series: Vec<Series> = coords
        .iter()
        .map(|&c| Series::new(format!("{} ({})", sys.coords[c], sys.coord_units[c]), hist.q.iter().map(|q| q[c]).collect()))
        .collect();
    let unit = coords.first().map_or(String::new(), |&c| sys.coord_units[c].clone());
    let y = if coords.iter().all(|&c| sys.coord_units[c] == unit) { format!("displacement ({unit})") } else { "displacement (SI)".into() };
    plot::lines(prefix, &Chart { title, x_label: "time (s)", y_label: &y, log_x: false, log_y: false }, &hist.t, &series)
}
