//! `stability` (linear): every unstable speed band of one parameter set — each crossing of the
//! imaginary axis located to rounding level, each band's onset, end, class and mode —
//! with plots of the largest Re λ (bands shaded) and of the root locus.

use crate::args::{GridArgs, ScanArgs};
use crate::commands::{Render, describe, speed_family, suffixed};
use crate::error::Res;
use crate::plot::{self, Chart, Series, Shade};
use crate::progress::Progress;
use crate::report::{Cell, Report, Table, mph};
use crate::session::Session;
use analysis::bands::{self, Band, BandClass, Crossing, Direction, RootKind, ScanSpec, StabilityMap};
use serde::Serialize;
use std::path::Path;

/// Damping ratio above which a root is left out of the root-locus plot.
pub const LOCUS_MAX_DAMPING: f64 = 0.5;

/// The bands and crossings of one parameter set over a speed range.
#[derive(Debug, Clone)]
pub struct StabilityResult {
    /// What the scan found.
    pub map: StabilityMap,
    /// The mode of each band at its onset, described (named by the tool).
    pub band_modes: Vec<String>,
    /// The mode of each crossing, described.
    pub crossing_modes: Vec<String>,
    title: String,
    model: String,
}

/// Scans the session's set.
pub fn run(s: &Session, scan: &ScanArgs, a: &GridArgs) -> Res<StabilityResult> {
    let (f, body) = speed_family(s, scan)?;
    let spec = ScanSpec { v_min: scan.vmin, v_max: scan.vmax, step: a.step, tol: a.tol };
    let bar = Progress::new(spec.grid()?.len());
    let map = bands::scan(&f, spec, &body, |i| bar.tick(i))?;
    let name = |c: &Crossing| -> Res<String> { Ok(describe(&f.at(c.speed)?, &c.label, &c.shape, s.mode_name)) };
    let band_modes = map.bands.iter().map(|b| name(&b.mode)).collect::<Res<_>>()?;
    let crossing_modes = map.crossings.iter().map(name).collect::<Res<_>>()?;
    let title = format!("{}: unstable bands from {} to {} m/s (grid {} m/s)", s.linear_title(), scan.vmin, scan.vmax, a.step);
    Ok(StabilityResult { map, band_modes, crossing_modes, title, model: s.model().name().to_string() })
}

/// `5.375` or `> 60` (unbounded within the scan).
fn band_end(b: &Band, v_max: f64) -> (Cell, Cell) {
    match b.to() {
        Some(v) => (Cell::Num(v), Cell::Num(mph(v))),
        None => (Cell::Empty(format!("> {v_max}")), Cell::Empty(format!("> {:.1}", mph(v_max)))),
    }
}

fn optional(x: Option<f64>) -> Cell {
    x.map_or(Cell::Empty(String::new()), Cell::Num)
}

fn direction(d: Direction) -> &'static str {
    match d {
        Direction::Destabilising => "destabilising",
        Direction::Stabilising => "stabilising",
    }
}

fn kind(k: RootKind) -> &'static str {
    match k {
        RootKind::Oscillatory => "oscillatory",
        RootKind::Real => "real",
    }
}

impl StabilityResult {
    fn v_min(&self) -> f64 {
        self.map.speeds[0]
    }

    fn v_max(&self) -> f64 {
        self.map.speeds[self.map.speeds.len() - 1]
    }

    /// Summary (the first onset, the first truck-hunting onset), the bands, every
    /// crossing, and the sweep of the largest Re λ.
    /// What the scan says in one sentence.
    fn verdict(&self) -> String {
        let (v0, v1) = (self.v_min(), self.v_max());
        let n = self.map.bands.len();
        match self.map.critical() {
            None => format!("stable from {v0} to {v1} m/s"),
            Some(b) if b.onset.is_none() => format!("unstable already at {v0} m/s, the lowest speed scanned; {n} unstable band(s)"),
            Some(_) => format!("{n} unstable band(s) from {v0} to {v1} m/s"),
        }
    }

    /// The typed view of the result (bands, crossings, the sweep as columns).
    fn view(&self) -> View<'_> {
        let (v0, v1) = (self.v_min(), self.v_max());
        let critical = self.map.critical();
        let bands = self
            .map
            .bands
            .iter()
            .zip(&self.band_modes)
            .map(|(b, mode)| BandView {
                from: b.onset.as_ref().map(|c| c.speed),
                from_mph: mph(b.from(v0)),
                to: b.to(),
                to_mph: b.to().map(mph),
                class: b.class.name(),
                parts: b.parts.iter().map(|(from, c)| PartView { from: *from, class: c.name() }).collect(),
                bounded: b.bounded(),
                frequency: b.mode.frequency_hz,
                wavelength: b.mode.wavelength_m,
                body_share: b.mode.body_share,
                mode,
            })
            .collect();
        let crossings = self
            .map
            .crossings
            .iter()
            .zip(&self.crossing_modes)
            .map(|(c, mode)| CrossingView {
                speed: c.speed,
                speed_mph: mph(c.speed),
                direction: direction(c.direction),
                root: kind(c.kind),
                frequency: c.frequency_hz,
                wavelength: c.wavelength_m,
                slope: c.slope.is_finite().then_some(c.slope),
                unstable_roots_after: c.unstable_after,
                mode,
            })
            .collect();
        let sweep = SweepView {
            speeds: &self.map.speeds,
            speeds_mph: self.map.speeds.iter().map(|v| mph(*v)).collect(),
            max_re: self.map.growth.iter().map(|l| l.is_finite().then_some(*l)).collect(),
            unstable_roots: &self.map.unstable,
        };
        View {
            verdict: self.verdict(),
            v_min: v0,
            v_max: v1,
            critical_speed: critical.map(|b| b.from(v0)),
            critical_speed_mph: critical.map(|b| mph(b.from(v0))),
            frequency: critical.map(|b| b.mode.frequency_hz),
            class: critical.map(|b| b.class.name()),
            mode: critical.map(|_| self.band_modes[0].as_str()),
            truck_hunting_speed: self.map.first(BandClass::TruckHunting).map(|b| b.from(v0)),
            bands,
            crossings,
            sweep,
            units: crate::commands::units([
                ("v_min", "m/s"),
                ("v_max", "m/s"),
                ("critical_speed", "m/s"),
                ("critical_speed_mph", "mph"),
                ("truck_hunting_speed", "m/s"),
                ("frequency", "Hz"),
                ("from", "m/s"),
                ("to", "m/s"),
                ("speed", "m/s"),
                ("speeds", "m/s"),
                ("wavelength", "m"),
                ("slope", "1/s per m/s"),
                ("max_re", "1/s"),
            ]),
        }
    }

    fn summary(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        let (v0, v1) = (self.v_min(), self.v_max());
        r.field("verdict", "", self.verdict());
        match self.map.critical() {
            None => {
                r.field("critical_speed", "m/s", Cell::Empty(format!("> {v1}")));
            }
            Some(b) => {
                r.field("critical_speed", "m/s", b.from(v0));
                r.field("critical_speed_mph", "mph", mph(b.from(v0)));
                r.field("frequency", "Hz", b.mode.frequency_hz);
                r.field("class", "", b.class_over_range());
                r.field("mode", "", self.band_modes[0].as_str());
            }
        }
        if let Some(t) = self.map.first(BandClass::TruckHunting) {
            r.field("truck_hunting_speed", "m/s", t.from(v0));
        }
        r.tables.push(self.bands_table());
        r.tables.push(self.crossings_table());
        let mut t = Table::new("sweep", &[("speed", "m/s"), ("speed_mph", "mph"), ("max_re", "1/s"), ("unstable_roots", "")]);
        for ((v, l), n) in self.map.speeds.iter().zip(&self.map.growth).zip(&self.map.unstable) {
            let l = if l.is_finite() { Cell::Num(*l) } else { Cell::Empty("no mode".into()) };
            t.row(vec![Cell::Num(*v), Cell::Num(mph(*v)), l, Cell::Int(*n as i64)]);
        }
        r.tables.push(t);
        r.text_rows = Some(30);
        for c in &self.map.crossings {
            if let Some(k) = self.map.speeds.iter().position(|v| *v >= c.speed) {
                r.keep.push((2, k));
            }
        }
        r
    }

    fn bands_table(&self) -> Table {
        let v0 = self.v_min();
        let mut t = Table::new(
            "bands",
            &[
                ("from", "m/s"),
                ("from_mph", "mph"),
                ("to", "m/s"),
                ("to_mph", "mph"),
                ("class", ""),
                ("bounded", ""),
                ("frequency", "Hz"),
                ("wavelength", "m"),
                ("body_share", ""),
                ("mode", ""),
            ],
        );
        for (b, name) in self.map.bands.iter().zip(&self.band_modes) {
            let (to, to_mph) = band_end(b, self.v_max());
            let from = match &b.onset {
                Some(c) => Cell::Num(c.speed),
                None => Cell::Empty(format!("≤ {v0}")),
            };
            t.row(vec![
                from,
                Cell::Num(mph(b.from(v0))),
                to,
                to_mph,
                b.class_over_range().into(),
                if b.bounded() { "yes" } else { "no" }.into(),
                Cell::Num(b.mode.frequency_hz),
                optional(b.mode.wavelength_m),
                Cell::Num(b.mode.body_share),
                name.as_str().into(),
            ]);
        }
        t
    }

    fn crossings_table(&self) -> Table {
        let mut t = Table::new(
            "crossings",
            &[
                ("speed", "m/s"),
                ("speed_mph", "mph"),
                ("direction", ""),
                ("root", ""),
                ("frequency", "Hz"),
                ("wavelength", "m"),
                ("slope", "1/s per m/s"),
                ("unstable_roots_after", ""),
                ("mode", ""),
            ],
        );
        for (c, name) in self.map.crossings.iter().zip(&self.crossing_modes) {
            t.row(vec![
                Cell::Num(c.speed),
                Cell::Num(mph(c.speed)),
                direction(c.direction).into(),
                kind(c.kind).into(),
                Cell::Num(c.frequency_hz),
                optional(c.wavelength_m),
                optional(c.slope.is_finite().then_some(c.slope)),
                Cell::Int(c.unstable_after as i64),
                name.as_str().into(),
            ]);
        }
        t
    }

    /// The largest Re λ against speed with the unstable bands shaded by class
    /// (`PREFIX.svg/png`).
    fn plot_growth(&self, prefix: &Path, title: &str) -> Result<plot::Drawn, String> {
        let shades: Vec<Shade> = self
            .map
            .bands
            .iter()
            .map(|b| Shade {
                name: format!("unstable: {}", b.class.name()),
                from: b.from(self.v_min()),
                to: b.to().unwrap_or(self.v_max()),
            })
            .collect();
        let chart = Chart { title, x_label: "speed (m/s)", y_label: "largest Re λ (1/s)", log_x: false, log_y: false };
        plot::speed_bands(prefix, &chart, &self.map.speeds, &[Series::new("largest Re λ", self.map.growth.clone())], &shades)
    }

    /// Root locus: Re λ against Im λ / 2π of the oscillatory roots with damping ratio
    /// below [`LOCUS_MAX_DAMPING`] (heavily damped roots, far to the left, would squeeze
    /// the stability boundary into a line), coloured by speed range, Re λ = 0 drawn,
    /// every destabilising crossing marked.
    fn plot_locus(&self, prefix: &Path, title: &str) -> Result<plot::Drawn, String> {
        let speeds = &self.map.speeds;
        let groups_n = 5.min(speeds.len());
        let groups: Vec<(String, Vec<(f64, f64)>)> = (0..groups_n)
            .map(|b| {
                let (lo, hi) = (b * speeds.len() / groups_n, (b + 1) * speeds.len() / groups_n);
                let pts = self.map.roots[lo..hi]
                    .iter()
                    .flat_map(|ev| ev.iter().filter(|l| l.im > 0.0 && -l.re < LOCUS_MAX_DAMPING * l.norm()))
                    .map(|l| (l.re, l.im / (2.0 * std::f64::consts::PI)))
                    .collect();
                let (a, z) = (speeds[lo], speeds[hi - 1]);
                (format!("V = {a:.3}–{z:.3} m/s ({:.1}–{:.1} mph)", mph(a), mph(z)), pts)
            })
            .collect();
        let marks: Vec<(String, (f64, f64))> = self
            .map
            .crossings
            .iter()
            .filter(|c| c.direction == Direction::Destabilising)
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

/// A band in JSON: `from` is null when the scan starts inside it, `to` when it does not close.
#[derive(Serialize)]
struct BandView<'a> {
    from: Option<f64>,
    from_mph: f64,
    to: Option<f64>,
    to_mph: Option<f64>,
    /// The class at the onset (or the lowest speed).
    class: &'a str,
    /// What the band is over its range, in order (more than one where its least stable
    /// root changes kind inside it).
    parts: Vec<PartView<'a>>,
    bounded: bool,
    frequency: f64,
    wavelength: Option<f64>,
    body_share: f64,
    mode: &'a str,
}

/// A part of a band: from which grid speed it is of which class.
#[derive(Serialize)]
struct PartView<'a> {
    from: f64,
    class: &'a str,
}

/// A crossing in JSON.
#[derive(Serialize)]
struct CrossingView<'a> {
    speed: f64,
    speed_mph: f64,
    direction: &'a str,
    root: &'a str,
    frequency: f64,
    wavelength: Option<f64>,
    slope: Option<f64>,
    unstable_roots_after: usize,
    mode: &'a str,
}

/// The grid as columns: the largest Re λ (null where no root moves) and the number of
/// unstable roots at each speed.
#[derive(Serialize)]
struct SweepView<'a> {
    speeds: &'a [f64],
    speeds_mph: Vec<f64>,
    max_re: Vec<Option<f64>>,
    unstable_roots: &'a [usize],
}

/// `stability` in JSON.
#[derive(Serialize)]
struct View<'a> {
    verdict: String,
    v_min: f64,
    v_max: f64,
    critical_speed: Option<f64>,
    critical_speed_mph: Option<f64>,
    frequency: Option<f64>,
    class: Option<&'a str>,
    mode: Option<&'a str>,
    truck_hunting_speed: Option<f64>,
    bands: Vec<BandView<'a>>,
    crossings: Vec<CrossingView<'a>>,
    sweep: SweepView<'a>,
    units: std::collections::BTreeMap<&'static str, &'static str>,
}

impl Render for StabilityResult {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        crate::render::checked(&self.view())
    }

    /// Summary (the first onset, the first truck-hunting onset), the bands, every crossing,
    /// and the sweep of the largest Re λ.
    fn report(&self) -> Report {
        self.summary()
    }

    /// The largest Re λ with the bands shaded (PREFIX), and the root locus (PREFIX-locus).
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        Ok(vec![
            self.plot_growth(prefix, &format!("{}: largest Re λ and unstable bands", self.model))?,
            self.plot_locus(&suffixed(prefix, "locus"), &format!("{}: root locus", self.model))?,
        ])
    }
}
