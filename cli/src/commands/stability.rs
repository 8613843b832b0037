//! Stability versus speed as reports and plots: the unstable bands and every crossing of
//! one parameter set (`stability`), and the bands of many (`study`).

use super::{Namer, describe};
use crate::plot::{self, Chart, Series, Shade};
use crate::report::{Cell, Report, Table, mph};
use analysis::bands::{self, Band, BandClass, Crossing, Direction, RootKind, ScanSpec, StabilityMap};
use analysis::stability::{self, SpeedFamily};
use analysis::{AnalysisError, Parametric};
use std::path::{Path, PathBuf};

/// Damping ratio above which a root is left out of the root-locus plot.
pub const LOCUS_MAX_DAMPING: f64 = 0.5;

/// The bands and crossings of one parameter set over a speed range.
#[derive(Debug, Clone)]
pub struct StabilityResult {
    /// What the scan found.
    pub map: StabilityMap,
    /// The mode of each band at its onset, described (named by the tool's namer).
    pub band_modes: Vec<String>,
    /// The mode of each crossing, described.
    pub crossing_modes: Vec<String>,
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
    /// Scans `spec` on `f`; `body` names the coordinates that make a mode body hunting.
    pub fn compute(
        f: &SpeedFamily<'_>,
        spec: ScanSpec,
        body: &[usize],
        namer: Namer<'_>,
        progress: impl Fn(usize),
    ) -> Result<StabilityResult, AnalysisError> {
        let map = bands::scan(f, spec, body, progress)?;
        let name = |c: &Crossing| -> Result<String, AnalysisError> { Ok(describe(&f.at(c.speed)?, &c.label, &c.shape, namer)) };
        let band_modes = map.bands.iter().map(|b| name(&b.mode)).collect::<Result<_, _>>()?;
        let crossing_modes = map.crossings.iter().map(name).collect::<Result<_, _>>()?;
        Ok(StabilityResult { map, band_modes, crossing_modes })
    }

    fn v_min(&self) -> f64 {
        self.map.speeds[0]
    }

    fn v_max(&self) -> f64 {
        self.map.speeds[self.map.speeds.len() - 1]
    }

    /// Summary (the first onset, the first truck-hunting onset), the bands, every
    /// crossing, and the sweep of the largest Re λ.
    pub fn report(&self, title: &str) -> Report {
        let mut r = Report::new(title);
        let (v0, v1) = (self.v_min(), self.v_max());
        match self.map.critical() {
            None => {
                r.field("verdict", "", format!("stable from {v0} to {v1} m/s"));
                r.field("critical_speed", "m/s", Cell::Empty(format!("> {v1}")));
            }
            Some(b) => {
                let n = self.map.bands.len();
                let verdict = match &b.onset {
                    None => format!("unstable already at {v0} m/s, the lowest speed scanned; {n} unstable band(s)"),
                    Some(_) => format!("{n} unstable band(s) from {v0} to {v1} m/s"),
                };
                r.field("verdict", "", verdict);
                r.field("critical_speed", "m/s", b.from(v0));
                r.field("critical_speed_mph", "mph", mph(b.from(v0)));
                r.field("frequency", "Hz", b.mode.frequency_hz);
                r.field("class", "", b.class.name());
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
                b.class.name().into(),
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
    pub fn plot_growth(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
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
    pub fn plot_locus(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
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

/// `PREFIX` with `-locus` appended to the file name (`plots/stability-locus`).
pub fn locus_prefix(prefix: &Path) -> PathBuf {
    let name = prefix.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    prefix.with_file_name(format!("{name}-locus"))
}

/// A design study: the unstable bands of a parameter set with one design parameter (or
/// several set alike) at each of a range of values, computed on all cores.
#[derive(Debug, Clone)]
pub struct StudyResult {
    /// The studied parameter(s), `K_cf+K_ca`.
    pub label: String,
    /// Their unit.
    pub unit: String,
    /// The studied values.
    pub values: Vec<f64>,
    /// The bands at each value.
    pub maps: Vec<StabilityMap>,
    /// The speed scan, m/s.
    pub v_min: f64,
    /// The top of the speed scan, m/s.
    pub v_max: f64,
}

impl StudyResult {
    /// `base` with `names` set to `steps` values from `from` to `to`, every set validated
    /// before any work starts (a bad value is a named error, not a gap), each scanned over
    /// `v_min..v_max` for its bands; `body` as in [`StabilityResult::compute`];
    /// `progress(done)` after each set.
    pub fn compute(
        model: &dyn Parametric,
        base: &[f64],
        (names, speed, body): (&[String], &str, &[usize]),
        (from, to, steps): (f64, f64, usize),
        (v_min, v_max): (f64, f64),
        progress: impl Fn(usize) + Sync,
    ) -> Result<StudyResult, String> {
        let names: Vec<&str> = names.iter().map(|s| s.trim()).filter(|n| !n.is_empty()).collect();
        if from == to {
            return Err("--from and --to must differ".into());
        }
        stability::check_scan(v_min, v_max, analysis::study::STUDY_STEP).map_err(|e| e.to_string())?;
        // Evenly spaced, ascending; any sign (a product of inertia may be negative): the
        // model's validation decides which values are legal.
        let (lo, hi) = (from.min(to), from.max(to));
        let values: Vec<f64> = (0..steps.max(2)).map(|i| lo + (hi - lo) * i as f64 / (steps.max(2) - 1) as f64).collect();
        let families = study_families(model, base, &names, speed, &values)?;
        let maps = analysis::study::study(&families, v_min, v_max, body, progress)
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())?;
        let unit = model.param_units()[model.param(names[0]).map_err(|e| e.to_string())?].clone();
        Ok(StudyResult { label: names.join("+"), unit, values, maps, v_min, v_max })
    }

    /// The first onset (critical speed), the first truck-hunting onset and the number of
    /// bands by studied value; then every band of every set.
    pub fn report(&self, title: &str) -> Report {
        let mut t = Table::new(
            "study",
            &[
                (&self.label, &self.unit),
                ("critical_speed", "m/s"),
                ("critical_speed_mph", "mph"),
                ("frequency", "Hz"),
                ("class", ""),
                ("truck_hunting_speed", "m/s"),
                ("bands", ""),
                ("status", ""),
            ],
        );
        let mut all = Table::new(
            "bands",
            &[(&self.label, &self.unit), ("from", "m/s"), ("to", "m/s"), ("class", ""), ("frequency", "Hz"), ("body_share", "")],
        );
        for (x, m) in self.values.iter().zip(&self.maps) {
            let none = || Cell::Empty(format!("> {}", self.v_max));
            let truck = m.first(BandClass::TruckHunting).map_or_else(none, |b| Cell::Num(b.from(self.v_min)));
            let n = Cell::Int(m.bands.len() as i64);
            t.row(match m.critical() {
                Some(b) => {
                    let v = b.from(self.v_min);
                    let status = if b.onset.is_none() { format!("unstable already at {} m/s", self.v_min) } else { "onset".into() };
                    vec![
                        Cell::Num(*x),
                        Cell::Num(v),
                        Cell::Num(mph(v)),
                        Cell::Num(b.mode.frequency_hz),
                        b.class.name().into(),
                        truck,
                        n,
                        status.into(),
                    ]
                }
                None => vec![
                    Cell::Num(*x),
                    none(),
                    none(),
                    Cell::Empty(String::new()),
                    Cell::Empty(String::new()),
                    truck,
                    n,
                    format!("stable up to {} m/s", self.v_max).into(),
                ],
            });
            for b in &m.bands {
                let to = b.to().map_or_else(none, Cell::Num);
                all.row(vec![
                    Cell::Num(*x),
                    Cell::Num(b.from(self.v_min)),
                    to,
                    b.class.name().into(),
                    Cell::Num(b.mode.frequency_hz),
                    Cell::Num(b.mode.body_share),
                ]);
            }
        }
        let mut r = Report::new(format!("{title}: unstable bands versus {}", self.label));
        r.tables.push(t);
        r.tables.push(all);
        r
    }

    /// The onset of each band against the studied value, one marked series per class,
    /// so that a switch of the mode that goes unstable first shows as a change of
    /// colour; stable sets are a series at the top.
    pub fn plot(&self, prefix: &Path, title: &str) -> Result<[PathBuf; 2], String> {
        let mut classes: Vec<BandClass> = self.maps.iter().flat_map(|m| m.bands.iter().map(|b| b.class)).collect();
        classes.dedup();
        let mut seen = Vec::new();
        classes.retain(|c| {
            if seen.contains(c) {
                false
            } else {
                seen.push(*c);
                true
            }
        });
        let mut series: Vec<Series> = Vec::new();
        for class in classes {
            let depth = self.maps.iter().map(|m| m.bands.iter().filter(|b| b.class == class).count()).max().unwrap_or(0);
            for k in 0..depth {
                let y = self
                    .maps
                    .iter()
                    .map(|m| m.bands.iter().filter(|b| b.class == class).nth(k).map_or(f64::NAN, |b| b.from(self.v_min)))
                    .collect();
                let which = if depth > 1 { format!(" {}", k + 1) } else { String::new() };
                series.push(Series::new(format!("onset of {} band{which}", class.name()), y));
            }
        }
        let stable = self.maps.iter().map(|m| if m.bands.is_empty() { self.v_max } else { f64::NAN }).collect();
        series.push(Series::new(format!("stable up to {} m/s", self.v_max), stable));
        let x_label = if self.unit.is_empty() { self.label.clone() } else { format!("{} ({})", self.label, self.unit) };
        let title = format!("{title}: onsets of instability versus {}", self.label);
        let chart = Chart { title: &title, x_label: &x_label, y_label: "onset speed (m/s)", log_x: false, log_y: false };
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
