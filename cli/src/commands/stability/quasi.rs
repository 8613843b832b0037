//! `stability --amplitude A --of COORD`: the speed bands of a model with friction,
//! harmonically linearised at amplitude A of one coordinate ([`analysis::quasi_linear`]):
//! where an oscillation of that amplitude grows, each band's onset polished to rounding
//! level, its mode and what its friction elements do in it (equivalent damper, relative
//! amplitude, locked).

use crate::args::{GridArgs, ScanArgs};
use crate::commands::{Render, describe, speed_param};
use crate::error::Res;
use crate::plot::{self, Chart, Series, Shade};
use crate::progress::Progress;
use crate::report::{Cell, Num, Report, Table, mph};
use crate::session::Session;
use analysis::Spelling;
use analysis::bands::ScanSpec;
use analysis::quasi_linear::{QuasiBand, QuasiMap, QuasiMode};
use analysis::request::QuasiRequest;
use analysis::stability::SpeedFamily;
use serde::Serialize;
use std::path::Path;

/// The bands of one set at one amplitude.
#[derive(Debug, Clone)]
pub struct QuasiResult {
    map: QuasiMap,
    /// The reference coordinate and its unit.
    reference: (String, String),
    /// Each band's mode, described.
    band_modes: Vec<String>,
    /// The friction elements' labels.
    elements: Vec<String>,
    title: String,
    model: String,
}

/// Scans the session's set harmonically linearised at `--amplitude` of `--of`: the
/// arguments as an [`analysis::request::QuasiRequest`] (its laws at their tables' values).
pub fn run(s: &Session, scan: &ScanArgs, a: &GridArgs, amplitude: f64, of: &str) -> Res<QuasiResult> {
    let fr = s.set.friction();
    // The family is the request's (the set with its laws at the amplitude).
    let speed = speed_param(s.model(), scan.speed.as_deref())?;
    let spec = ScanSpec { v_min: scan.vmin, v_max: scan.vmax, step: a.step, tol: a.tol };
    let bar = Progress::new(spec.grid()?.len());
    let request = QuasiRequest { speed, of: of.to_string(), amplitude, scan: spec, spelling: Spelling::Cli };
    let answer = request.run(&s.set, &s.laws, |i| bar.tick(i))?;
    let map = answer.map;
    let band_modes = map.bands.iter().map(|b| mode_name(s, &answer.family, b, scan.vmin)).collect::<Res<_>>()?;
    let sys = s.set.system();
    let unit = sys.coord_units[sys.coord(of)?].clone();
    let laws = match s.laws.len() {
        0 => String::new(),
        n => format!(", {n} amplitude-dependent parameter(s) at their tables' values"),
    };
    let title = format!(
        "{}: harmonically linearised at {} {unit} of {of} ({} friction element(s) as their describing functions{laws}), from {} to {} m/s (grid {} m/s)",
        s.title,
        Num(amplitude),
        fr.len(),
        scan.vmin,
        scan.vmax,
        a.step
    );
    Ok(QuasiResult { map, reference: (of.to_string(), unit), band_modes, elements: fr.labels, title, model: s.model().name().to_string() })
}

/// The band's mode described by the tool's namer, in the damped system it belongs to (at
/// the band's onset, or at `v_min` where the scan starts inside it).
fn mode_name(s: &Session, f: &SpeedFamily, b: &QuasiBand, v_min: f64) -> Res<String> {
    let v = b.onset.unwrap_or(v_min);
    let fr = s.model().friction_unchecked(&f.values_at(v));
    let damped = fr.damped(&f.at(v)?, &b.mode.damping);
    let m = analysis::modes::mode_of(&damped, b.mode.eigenvalue);
    Ok(describe(&damped, &m.label, &m.shape, s.mode_name))
}

impl QuasiResult {
    fn v_min(&self) -> f64 {
        self.map.speeds[0]
    }

    fn v_max(&self) -> f64 {
        self.map.speeds[self.map.speeds.len() - 1]
    }

    fn verdict(&self) -> String {
        let caveat = match self.map.unresolved.len() {
            0 => String::new(),
            n => format!(" ({n} mode(s) could not be followed to their friction and are left out: see `unresolved`)"),
        };
        format!("{}{caveat}", self.finding())
    }

    fn finding(&self) -> String {
        let (v0, v1, a, (of, unit)) = (self.v_min(), self.v_max(), Num(self.map.amplitude), &self.reference);
        match self.map.bands.first() {
            None => format!("an oscillation of {a} {unit} in {of} decays from {v0} to {v1} m/s"),
            Some(b) if b.onset.is_none() => {
                format!("an oscillation of {a} {unit} in {of} grows already at {v0} m/s, the lowest speed scanned")
            }
            Some(_) => format!("an oscillation of {a} {unit} in {of} grows in {} band(s) from {v0} to {v1} m/s", self.map.bands.len()),
        }
    }

    fn locked(&self, m: &QuasiMode) -> String {
        let names: Vec<&str> = self.elements.iter().zip(&m.locked).filter(|(_, l)| **l).map(|(n, _)| n.as_str()).collect();
        if names.is_empty() { "none".into() } else { names.join(", ") }
    }

    fn view(&self) -> View<'_> {
        let bands = self
            .map
            .bands
            .iter()
            .zip(&self.band_modes)
            .map(|(b, mode)| BandView {
                from: b.onset,
                from_mph: mph(b.onset.unwrap_or(self.v_min())),
                to: b.end,
                to_mph: b.end.map(mph),
                frequency: b.mode.frequency_hz(),
                mode,
                elements: self.elements_view(&b.mode),
            })
            .collect();
        View {
            verdict: self.verdict(),
            amplitude: self.map.amplitude,
            reference: &self.reference.0,
            reference_unit: &self.reference.1,
            v_min: self.v_min(),
            v_max: self.v_max(),
            critical_speed: self.map.critical(),
            critical_speed_mph: self.map.critical().map(mph),
            bands,
            unresolved: self.map.unresolved.iter().map(|(speed, why)| UnresolvedView { speed: *speed, why }).collect(),
            sweep: SweepView {
                speeds: &self.map.speeds,
                speeds_mph: self.map.speeds.iter().map(|v| mph(*v)).collect(),
                growth: self.map.growth.iter().map(|g| g.is_finite().then_some(*g)).collect(),
                frequency: self.map.frequency_hz.iter().map(|f| f.is_finite().then_some(*f)).collect(),
            },
            units: crate::commands::units([
                ("amplitude", "m or rad (the reference's unit)"),
                ("v_min", "m/s"),
                ("v_max", "m/s"),
                ("critical_speed", "m/s"),
                ("critical_speed_mph", "mph"),
                ("from", "m/s"),
                ("to", "m/s"),
                ("speeds", "m/s"),
                ("frequency", "Hz"),
                ("growth", "1/s"),
                ("relative_amplitude", "m or rad"),
                ("damping", "N*s/m or N*m*s/rad"),
            ]),
        }
    }

    fn elements_view(&self, m: &QuasiMode) -> Vec<ElementView<'_>> {
        (0..self.elements.len())
            .map(|e| ElementView {
                element: &self.elements[e],
                relative_amplitude: m.amplitude[e],
                damping: m.damping[e],
                locked: m.locked[e],
            })
            .collect()
    }

    fn summary(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        r.field("verdict", "", self.verdict());
        r.field("amplitude", &self.reference.1, self.map.amplitude);
        r.field("reference", "", self.reference.0.as_str());
        match (self.map.critical(), self.map.bands.first()) {
            (Some(v), Some(b)) => {
                r.field("critical_speed", "m/s", v);
                r.field("critical_speed_mph", "mph", mph(v));
                r.field("frequency", "Hz", b.mode.frequency_hz());
                r.field("mode", "", self.band_modes[0].as_str());
                r.field("locked", "", self.locked(&b.mode));
            }
            _ => r.field("critical_speed", "m/s", Cell::Empty(format!("> {}", self.v_max()))),
        }
        r.tables.push(self.bands_table());
        if let Some(b) = self.map.bands.first() {
            r.tables.push(self.elements_table(&b.mode));
        }
        if !self.map.unresolved.is_empty() {
            let mut t = Table::new("unresolved", &[("speed", "m/s"), ("why", "")]);
            for (v, why) in &self.map.unresolved {
                t.row(vec![Cell::Num(*v), why.as_str().into()]);
            }
            r.tables.push(t);
        }
        let mut t = Table::new("sweep", &[("speed", "m/s"), ("speed_mph", "mph"), ("growth", "1/s"), ("frequency", "Hz")]);
        for ((v, g), f) in self.map.speeds.iter().zip(&self.map.growth).zip(&self.map.frequency_hz) {
            let g = if g.is_finite() { Cell::Num(*g) } else { Cell::Empty("no mode".into()) };
            let f = if f.is_finite() { Cell::Num(*f) } else { Cell::Empty(String::new()) };
            t.row(vec![Cell::Num(*v), Cell::Num(mph(*v)), g, f]);
        }
        r.tables.push(t);
        r.text_rows = Some(30);
        r
    }

    fn bands_table(&self) -> Table {
        let mut t = Table::new(
            "bands",
            &[("from", "m/s"), ("from_mph", "mph"), ("to", "m/s"), ("to_mph", "mph"), ("frequency", "Hz"), ("locked", ""), ("mode", "")],
        );
        for (b, name) in self.map.bands.iter().zip(&self.band_modes) {
            let from = b.onset.map_or(Cell::Empty(format!("≤ {}", self.v_min())), Cell::Num);
            let (to, to_mph) = match b.end {
                Some(v) => (Cell::Num(v), Cell::Num(mph(v))),
                None => (Cell::Empty(format!("> {}", self.v_max())), Cell::Empty(format!("> {:.1}", mph(self.v_max())))),
            };
            t.row(vec![
                from,
                Cell::Num(mph(b.onset.unwrap_or(self.v_min()))),
                to,
                to_mph,
                Cell::Num(b.mode.frequency_hz()),
                self.locked(&b.mode).into(),
                name.as_str().into(),
            ]);
        }
        t
    }

    /// What each friction element does in the first band's mode at its onset.
    fn elements_table(&self, m: &QuasiMode) -> Table {
        let mut t = Table::new(
            "elements_at_onset",
            &[("element", ""), ("relative_amplitude", "m or rad"), ("damping", "N*s/m or N*m*s/rad"), ("locked", "")],
        );
        for e in self.elements_view(m) {
            t.row(vec![
                e.element.into(),
                Cell::Num(e.relative_amplitude),
                Cell::Num(e.damping),
                if e.locked { "yes" } else { "no" }.into(),
            ]);
        }
        t
    }
}

/// A band in JSON: `from` is null when the scan starts inside it, `to` when it does not close.
#[derive(Serialize)]
struct BandView<'a> {
    from: Option<f64>,
    from_mph: f64,
    to: Option<f64>,
    to_mph: Option<f64>,
    frequency: f64,
    mode: &'a str,
    /// Each friction element in the band's mode at its onset.
    elements: Vec<ElementView<'a>>,
}

#[derive(Serialize)]
struct ElementView<'a> {
    element: &'a str,
    relative_amplitude: f64,
    damping: f64,
    locked: bool,
}

/// The grid as columns: the largest growth rate and its mode's frequency (null where no
/// oscillatory mode moves the reference).
#[derive(Serialize)]
struct SweepView<'a> {
    speeds: &'a [f64],
    speeds_mph: Vec<f64>,
    growth: Vec<Option<f64>>,
    frequency: Vec<Option<f64>>,
}

/// `stability --amplitude` in JSON.
#[derive(Serialize)]
struct View<'a> {
    verdict: String,
    amplitude: f64,
    reference: &'a str,
    reference_unit: &'a str,
    v_min: f64,
    v_max: f64,
    critical_speed: Option<f64>,
    critical_speed_mph: Option<f64>,
    bands: Vec<BandView<'a>>,
    /// Modes that could not be followed to their friction, left out of the growth rates.
    unresolved: Vec<UnresolvedView<'a>>,
    sweep: SweepView<'a>,
    units: std::collections::BTreeMap<&'static str, &'static str>,
}

#[derive(Serialize)]
struct UnresolvedView<'a> {
    speed: f64,
    why: &'a str,
}

impl Render for QuasiResult {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        crate::render::checked(&self.view())
    }

    /// Summary, the bands, the friction elements at the first onset, and the growth sweep.
    fn report(&self) -> Report {
        self.summary()
    }

    /// The largest growth rate against speed, the bands shaded.
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let shades: Vec<Shade> = self
            .map
            .bands
            .iter()
            .map(|b| Shade { name: "growing".into(), from: b.onset.unwrap_or(self.v_min()), to: b.end.unwrap_or(self.v_max()) })
            .collect();
        let (of, unit) = &self.reference;
        let title = format!("{}: growth at {} {unit} of {of}, friction harmonically linearised", self.model, self.map.amplitude);
        let chart = Chart { title: &title, x_label: "speed (m/s)", y_label: "largest growth rate (1/s)", log_x: false, log_y: false };
        Ok(vec![plot::speed_bands(
            prefix,
            &chart,
            &self.map.speeds,
            &[Series::new("largest growth rate", self.map.growth.iter().map(|g| if g.is_finite() { *g } else { f64::NAN }).collect())],
            &shades,
        )?])
    }
}
