//! The analyses every model offers from the shell — matrices, modes, frequency response,
//! time response, stability and design studies — computed on any [`Parametric`] model and
//! presented as [`Report`]s and plots. `eom` runs them on a `.eom` file compiled at run
//! time; `freightcar` on the generated 13-DOF kernels, with its mode names.

use crate::plot::{self, Chart, Series};
use crate::report::{Cell, Report, Table};
use eom_analysis::frf::FrfWorkspace;
use eom_analysis::modes::{self, ModeLabel};
use eom_analysis::stability::{self, CriticalSpeed, SpeedFamily};
use eom_analysis::time::TimeHistory;
use eom_analysis::{AnalysisError, Complex, Parametric, System};
use nalgebra::DVector;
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
fn describe(sys: &System, label: &ModeLabel, shape: &DVector<Complex<f64>>, namer: Namer<'_>) -> String {
    let name = if label.name.is_empty() { namer(sys, shape).unwrap_or_default() } else { label.name.clone() };
    ModeLabel { name, dominant: label.dominant.clone() }.describe()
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
pub fn modes(sys: &System, title: &str, namer: Namer<'_>) -> Result<Report, AnalysisError> {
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
    /// Solves Z(jω) H = B at each frequency for the named inputs and outputs.
    pub fn compute(sys: &System, inputs: &[String], outputs: &[String], freqs: Vec<f64>) -> Result<FrfResult, AnalysisError> {
        let cols: Vec<usize> = inputs.iter().map(|i| sys.input(i)).collect::<Result<_, _>>()?;
        let rows: Vec<usize> = outputs.iter().map(|o| sys.coord(o)).collect::<Result<_, _>>()?;
        let mut ws = FrfWorkspace::for_inputs(sys, &cols);
        let mut h: Vec<Vec<Complex<f64>>> = vec![Vec::with_capacity(freqs.len()); cols.len() * rows.len()];
        for &f in &freqs {
            let frf = ws.solve(2.0 * std::f64::consts::PI * f)?;
            for (a, &r) in rows.iter().enumerate() {
                for b in 0..cols.len() {
                    h[a * cols.len() + b].push(frf.get(r, b));
                }
            }
        }
        let pairs = rows
            .iter()
            .flat_map(|&r| cols.iter().map(move |&c| (r, c)))
            .map(|(r, c)| (sys.coords[r].clone(), sys.inputs[c].clone(), format!("{}/{}", sys.coord_units[r], sys.input_units[c])))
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
    let mut t = Table::new("time", &[("t", "s")]);
    for (c, u) in sys.coords.iter().zip(&sys.coord_units) {
        t.column(c.clone(), u.clone());
    }
    for (time, q) in hist.t.iter().zip(&hist.q) {
        let mut row = vec![Cell::Num(*time)];
        row.extend(q.iter().map(|x| Cell::Num(*x)));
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

/// A root locus over speeds and the critical speed found on it.
#[derive(Debug, Clone)]
pub struct StabilityResult {
    /// Speeds, m/s.
    pub speeds: Vec<f64>,
    /// Eigenvalues at each speed.
    pub locus: Vec<Vec<Complex<f64>>>,
    /// Largest real part of the non-rigid roots at each speed, 1/s.
    pub least: Vec<f64>,
    /// The onset, if any in the range.
    pub critical: Option<CriticalSpeed>,
    /// The onset's mode, described (named by the tool's namer) at the critical speed.
    pub critical_mode: String,
}

/// The tolerance of the critical speed, m/s.
pub const CRITICAL_SPEED_TOL: f64 = 0.05;

/// Damping ratio above which a root is left out of the root-locus plot.
pub const LOCUS_MAX_DAMPING: f64 = 0.5;

/// Speeds from `v0` to `v1` in steps of `step` (the last one `v1`).
pub fn speed_grid(v0: f64, v1: f64, step: f64) -> Result<Vec<f64>, AnalysisError> {
    stability::check_scan(v0, v1, step)?;
    let n = ((v1 - v0) / step).ceil() as usize + 1;
    Ok((0..n).map(|i| (v0 + step * i as f64).min(v1)).collect())
}

impl StabilityResult {
    /// The root locus on `speeds` and, bisected from it to [`CRITICAL_SPEED_TOL`], the
    /// critical speed and its mode.
    pub fn compute(
        f: &SpeedFamily<'_>,
        speeds: Vec<f64>,
        namer: Namer<'_>,
        progress: impl Fn(usize),
    ) -> Result<StabilityResult, AnalysisError> {
        let mut locus = Vec::with_capacity(speeds.len());
        for (i, &v) in speeds.iter().enumerate() {
            locus.push(stability::eigenvalues(f, v)?);
            progress(i);
        }
        let least: Vec<f64> = locus.iter().map(|ev| stability::least_stable(ev).map_or(f64::NEG_INFINITY, |l| l.re)).collect();
        // The scan for the critical speed is the root locus itself; only the bisection is added.
        let critical = match least.iter().position(|r| *r > 0.0) {
            None => None,
            Some(0) => stability::onset(f, speeds[0])?,
            Some(k) => stability::refine(f, speeds[k - 1], speeds[k], CRITICAL_SPEED_TOL)?,
        };
        let critical_mode = match &critical {
            Some(c) => describe(&f.at(c.speed)?, &c.label, &c.shape, namer),
            None => String::new(),
        };
        Ok(StabilityResult { speeds, locus, least, critical, critical_mode })
    }

    /// Summary (critical speed in m/s and mph, its mode) and the sweep of the largest Re λ.
    pub fn report(&self, title: &str) -> Report {
        let mut r = Report::new(title);
        let v0 = self.speeds[0];
        match &self.critical {
            Some(c) => {
                if c.speed <= v0 {
                    r.field(
                        "verdict",
                        "",
                        format!("unstable already at {v0} m/s, the lowest speed scanned (lower --vmin to find the onset)"),
                    );
                } else {
                    r.field("verdict", "", "unstable above the critical speed");
                }
                r.field("critical_speed", "m/s", c.speed);
                r.field("critical_speed_mph", "mph", mph(c.speed));
                r.field("frequency", "Hz", c.frequency_hz);
                r.field("eigenvalue_re", "1/s", c.eigenvalue.re);
                r.field("eigenvalue_im", "1/s", c.eigenvalue.im);
                r.field("mode", "", self.critical_mode.as_str());
            }
            None => {
                let v1 = self.speeds[self.speeds.len() - 1];
                r.field("verdict", "", format!("stable from {v0} to {v1} m/s"));
                r.field("critical_speed", "m/s", Cell::Empty(format!("> {v1}")));
            }
        }
        let mut t = Table::new("sweep", &[("speed", "m/s"), ("speed_mph", "mph"), ("max_re", "1/s")]);
        for (v, l) in self.speeds.iter().zip(&self.least) {
            let l = if l.is_finite() { Cell::Num(*l) } else { Cell::Empty("no mode".into()) };
            t.row(vec![Cell::Num(*v), Cell::Num(mph(*v)), l]);
        }
        r.tables.push(t);
        r.text_rows = Some(30);
        if let Some(k) = self.critical.as_ref().and_then(|c| self.speeds.iter().position(|v| *v >= c.speed)) {
            r.keep.push((0, k));
        }
        r
    }

    /// Root locus: Re λ against Im λ / 2π of the oscillatory roots with damping ratio
    /// below [`LOCUS_MAX_DAMPING`] (heavily damped roots, far to the left, would squeeze the
    /// stability boundary into a line), coloured by speed band, Re λ = 0 drawn, the
    /// critical root marked.
    pub fn plot(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
        let bands = 5.min(self.speeds.len());
        let groups: Vec<(String, Vec<(f64, f64)>)> = (0..bands)
            .map(|b| {
                let (lo, hi) = (b * self.speeds.len() / bands, (b + 1) * self.speeds.len() / bands);
                let pts = self.locus[lo..hi]
                    .iter()
                    .flat_map(|ev| ev.iter().filter(|l| l.im > 0.0 && -l.re < LOCUS_MAX_DAMPING * l.norm()))
                    .map(|l| (l.re, l.im / (2.0 * std::f64::consts::PI)))
                    .collect();
                let (a, z) = (self.speeds[lo], self.speeds[hi - 1]);
                (format!("V = {a:.3}–{z:.3} m/s ({:.1}–{:.1} mph)", mph(a), mph(z)), pts)
            })
            .collect();
        let marks: Vec<(String, (f64, f64))> = self
            .critical
            .iter()
            .map(|c| (format!("onset at {:.2} m/s ({:.1} mph)", c.speed, mph(c.speed)), (c.eigenvalue.re, c.frequency_hz)))
            .collect();
        let title = format!("{title} (roots with ζ < {LOCUS_MAX_DAMPING})");
        plot::root_locus(
            prefix,
            &Chart { title: &title, x_label: "Re λ (1/s)", y_label: "Im λ / 2π (Hz)", log_x: false, log_y: false },
            &groups,
            &marks,
        )
    }
}

/// A design study: the critical speed of a parameter set with one design parameter (or
/// several set alike) at each of a range of values, computed on all cores.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// The studied parameter(s), `K_cf+K_ca`.
    pub label: String,
    /// Their unit.
    pub unit: String,
    /// The studied values.
    pub values: Vec<f64>,
    /// The onset at each value (`None`: stable up to `v_max`).
    pub critical: Vec<Option<CriticalSpeed>>,
    /// The speed scan, m/s.
    pub v_min: f64,
    /// The top of the speed scan, m/s.
    pub v_max: f64,
}

impl StudyResult {
    /// `base` with `names` set to `steps` values from `from` to `to`, every set validated
    /// before any work starts (a bad value is a named error, not a gap), each scanned over
    /// `v_min..v_max` for its critical speed; `progress(done)` after each set.
    pub fn compute(
        model: &dyn Parametric,
        base: &[f64],
        (names, speed): (&[String], &str),
        (from, to, steps): (f64, f64, usize),
        (v_min, v_max): (f64, f64),
        progress: impl Fn(usize) + Sync,
    ) -> Result<StudyResult, String> {
        let names: Vec<&str> = names.iter().map(|s| s.trim()).filter(|n| !n.is_empty()).collect();
        if from == to {
            return Err("--from and --to must differ".into());
        }
        stability::check_scan(v_min, v_max, stability::STUDY_STEP).map_err(|e| e.to_string())?;
        // Evenly spaced, ascending; any sign (a product of inertia may be negative): the
        // model's validation decides which values are legal.
        let (lo, hi) = (from.min(to), from.max(to));
        let values: Vec<f64> = (0..steps.max(2)).map(|i| lo + (hi - lo) * i as f64 / (steps.max(2) - 1) as f64).collect();
        let families = study_families(model, base, &names, speed, &values)?;
        let critical =
            stability::study(&families, v_min, v_max, progress).into_iter().collect::<Result<Vec<_>, _>>().map_err(|e| e.to_string())?;
        let unit = model.param_units()[model.param(names[0]).map_err(|e| e.to_string())?].clone();
        Ok(StudyResult { label: names.join("+"), unit, values, critical, v_min, v_max })
    }

    /// Critical speed (m/s and mph) and its frequency by studied value.
    pub fn report(&self, title: &str) -> Report {
        let mut t = Table::new(
            "study",
            &[(&self.label, &self.unit), ("critical_speed", "m/s"), ("critical_speed_mph", "mph"), ("frequency", "Hz"), ("status", "")],
        );
        for (x, c) in self.values.iter().zip(&self.critical) {
            let none = || Cell::Empty(format!("> {}", self.v_max));
            t.row(match c {
                // Unstable at the lowest speed scanned: the onset is at or below it.
                Some(c) => {
                    let status = if c.speed <= self.v_min { format!("unstable already at {} m/s", self.v_min) } else { "onset".into() };
                    vec![Cell::Num(*x), Cell::Num(c.speed), Cell::Num(mph(c.speed)), Cell::Num(c.frequency_hz), status.into()]
                }
                None => vec![Cell::Num(*x), none(), none(), Cell::Empty(String::new()), format!("stable up to {} m/s", self.v_max).into()],
            });
        }
        let mut r = Report::new(format!("{title}: critical speed versus {}", self.label));
        r.tables.push(t);
        r
    }

    /// Critical speed against the studied value, one marked series per kind of critical
    /// mode (its most energetic coordinate), so that a switch of the mode that goes
    /// unstable shows as a change of colour; stable sets are a series at the top.
    pub fn plot(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
        let kind = |c: &CriticalSpeed| c.label.dominant.first().map_or("?".to_string(), |d| d.0.clone());
        let mut kinds: Vec<String> = self.critical.iter().flatten().map(kind).collect();
        kinds.sort();
        kinds.dedup();
        let mut series: Vec<Series> = kinds
            .iter()
            .map(|k| {
                let y = self.critical.iter().map(|c| c.as_ref().filter(|c| kind(c) == *k).map_or(f64::NAN, |c| c.speed)).collect();
                Series::new(format!("critical speed, mode led by {k}"), y)
            })
            .collect();
        let stable = self.critical.iter().map(|c| if c.is_none() { self.v_max } else { f64::NAN }).collect();
        series.push(Series::new(format!("stable up to {} m/s", self.v_max), stable));
        let x_label = if self.unit.is_empty() { self.label.clone() } else { format!("{} ({})", self.label, self.unit) };
        let title = format!("{title}: critical speed versus {}", self.label);
        let chart = Chart { title: &title, x_label: &x_label, y_label: "critical speed (m/s)", log_x: false, log_y: false };
        plot::points(prefix, &chart, &self.values, &series)
    }
}

/// The sets of a study, `base` with each of `names` set to each of `values`, each
/// validated (by [`SpeedFamily::new`]) before any work starts: a bad value is a named
/// error, not a gap.
fn study_families<'a>(
    model: &'a dyn Parametric,
    base: &[f64],
    names: &[&str],
    speed: &str,
    values: &[f64],
) -> Result<Vec<SpeedFamily<'a>>, String> {
    if names.is_empty() {
        return Err("--param needs at least one parameter name".into());
    }
    if names.contains(&speed) {
        return Err(format!("--param {speed}: the speed is what the study scans (--vmin, --vmax); choose a design parameter"));
    }
    let idx: Vec<usize> = names.iter().map(|n| model.param(n).map_err(|e| format!("{e} of {}", model.name()))).collect::<Result<_, _>>()?;
    values
        .iter()
        .map(|&x| {
            let mut q = base.to_vec();
            for &i in &idx {
                q[i] = x;
            }
            SpeedFamily::new(model, q, speed).map_err(|e| format!("{} = {x}: {e}", names.join("+")))
        })
        .collect()
}
