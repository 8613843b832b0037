//! `study`: the unstable bands against one design parameter (or several set alike), each
//! set validated before any work starts, scanned in parallel on all cores.

use super::Render;
use crate::args::{ScanArgs, count, finite};
use crate::error::{Fail, Res};
use crate::plot::{self, Chart, Series};
use crate::progress::Progress;
use crate::report::{Cell, Report, Table, mph, significant};
use crate::session::Session;
use analysis::ValidSet;
use analysis::bands::{BandClass, StabilityMap};
use analysis::stability::{self, SpeedFamily};
use analysis::study::STUDY_STEP;
use serde::Serialize;
use std::path::Path;

/// The studied parameters and their values.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Parameters to vary together (comma-separated).
    #[arg(long, value_delimiter = ',', required = true)]
    pub param: Vec<String>,
    /// First value.
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub from: f64,
    /// Last value.
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub to: f64,
    /// Number of values.
    #[arg(long, default_value_t = 10, value_parser = count)]
    pub steps: usize,
}

/// A design study: the unstable bands of a parameter set with one design parameter (or
/// several set alike) at each of a range of values.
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
    title: String,
}

/// The study of the session's set.
pub fn run(s: &Session, scan: &ScanArgs, a: &Args) -> Res<StudyResult> {
    let speed = super::speed_param(s.model(), scan.speed.as_deref())?;
    let body = super::coord_indices(&s.set.system(), "--body", &scan.body)?;
    let names: Vec<&str> = a.param.iter().map(|s| s.trim()).filter(|n| !n.is_empty()).collect();
    analysis::distinct("--param", &names)?;
    super::entering_matrices(s.model(), "--param", &names)?;
    if a.from == a.to {
        crate::fail!("--from and --to must differ");
    }
    stability::check_scan(scan.vmin, scan.vmax, STUDY_STEP)?;
    // Evenly spaced, ascending; any sign (a product of inertia may be negative): the
    // model's validation decides which values are legal.
    let (lo, hi) = (a.from.min(a.to), a.from.max(a.to));
    let values: Vec<f64> = (0..a.steps).map(|i| lo + (hi - lo) * i as f64 / (a.steps - 1) as f64).collect();
    let families = study_families(&s.set, &names, &speed, &values)?;
    let bar = Progress::new(a.steps);
    let maps =
        analysis::study::study(&families, scan.vmin, scan.vmax, &body, |d| bar.tick(d)).into_iter().collect::<Result<Vec<_>, _>>()?;
    let unit = s.model().param_units()[s.model().param(names[0])?].clone();
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(a.steps);
    let title = format!("{}, {} values on {workers} threads", s.linear_title(), a.steps);
    Ok(StudyResult { label: names.join("+"), unit, values, maps, v_min: scan.vmin, v_max: scan.vmax, title })
}

/// One studied value in JSON: its first onset (null: stable to the top of the scan).
#[derive(Serialize)]
struct RowView<'a> {
    value: f64,
    critical_speed: Option<f64>,
    critical_speed_mph: Option<f64>,
    frequency: Option<f64>,
    class: Option<&'a str>,
    truck_hunting_speed: Option<f64>,
    bands: usize,
    status: String,
}

/// A band of one studied value.
#[derive(Serialize)]
struct BandView<'a> {
    value: f64,
    from: f64,
    to: Option<f64>,
    class: &'a str,
    frequency: f64,
    body_share: f64,
}

/// `study` in JSON: the studied parameter(s) by name as a value, never as a key.
#[derive(Serialize)]
struct View<'a> {
    parameter: &'a str,
    unit: &'a str,
    v_min: f64,
    v_max: f64,
    values: Vec<RowView<'a>>,
    bands: Vec<BandView<'a>>,
    units: std::collections::BTreeMap<&'static str, &'static str>,
}

impl StudyResult {
    /// Why a set's row says what it says.
    fn status(&self, m: &StabilityMap) -> String {
        match m.critical() {
            Some(b) if b.onset.is_none() => format!("unstable already at {} m/s", self.v_min),
            Some(_) => "onset".into(),
            None => format!("stable up to {} m/s", self.v_max),
        }
    }

    fn view(&self) -> View<'_> {
        let values = self
            .values
            .iter()
            .zip(&self.maps)
            .map(|(x, m)| {
                let c = m.critical();
                RowView {
                    value: *x,
                    critical_speed: c.map(|b| b.from(self.v_min)),
                    critical_speed_mph: c.map(|b| mph(b.from(self.v_min))),
                    frequency: c.map(|b| b.mode.frequency_hz),
                    class: c.map(|b| b.class.name()),
                    truck_hunting_speed: m.first(BandClass::TruckHunting).map(|b| b.from(self.v_min)),
                    bands: m.bands.len(),
                    status: self.status(m),
                }
            })
            .collect();
        let bands = self
            .values
            .iter()
            .zip(&self.maps)
            .flat_map(|(x, m)| {
                m.bands.iter().map(move |b| BandView {
                    value: *x,
                    from: b.from(self.v_min),
                    to: b.to(),
                    class: b.class.name(),
                    frequency: b.mode.frequency_hz,
                    body_share: b.mode.body_share,
                })
            })
            .collect();
        let units = super::units([
            ("value", "unit"),
            ("v_min", "m/s"),
            ("v_max", "m/s"),
            ("critical_speed", "m/s"),
            ("critical_speed_mph", "mph"),
            ("truck_hunting_speed", "m/s"),
            ("from", "m/s"),
            ("to", "m/s"),
            ("frequency", "Hz"),
        ]);
        View { parameter: &self.label, unit: &self.unit, v_min: self.v_min, v_max: self.v_max, values, bands, units }
    }
}

impl Render for StudyResult {
    fn title(&self) -> String {
        format!("{}: unstable bands versus {}", self.title, self.label)
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        crate::render::checked(&self.view())
    }

    /// The first onset (critical speed), the first truck-hunting onset and the number of
    /// bands by studied value; then every band of every set.
    fn report(&self) -> Report {
        let title = &self.title;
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
            // The same bound in the mph column (it printed the m/s value there).
            let none_mph = || Cell::Empty(format!("> {}", significant(mph(self.v_max), 5)));
            let truck = m.first(BandClass::TruckHunting).map_or_else(none, |b| Cell::Num(b.from(self.v_min)));
            let n = Cell::Int(m.bands.len() as i64);
            t.row(match m.critical() {
                Some(b) => {
                    let v = b.from(self.v_min);
                    let status = self.status(m);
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
                    none_mph(),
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
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let title = &self.title;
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
        Ok(vec![plot::points(prefix, &chart, &self.values, &series)?])
    }
}

/// The sets of a study, `base` with each of `names` set to each of `values`, each
/// validated (once: [`ValidSet::with`]) before any work starts — a bad value is a named
/// error, not a gap — and each M checked once for its scan.
fn study_families<'a>(base: &ValidSet<'a>, names: &[&str], speed: &str, values: &[f64]) -> Res<Vec<SpeedFamily<'a>>> {
    let model = base.model();
    if names.is_empty() {
        crate::fail!("--param needs at least one parameter name");
    }
    if names.contains(&speed) {
        crate::fail!("--param {speed}: the speed is what the study scans (--vmin, --vmax); choose a design parameter");
    }
    let idx: Vec<usize> = names.iter().map(|n| model.param(n).map_err(|e| Fail(format!("{e} of {}", model.name())))).collect::<Res<_>>()?;
    values
        .iter()
        .map(|&x| {
            let changes: Vec<(usize, f64)> = idx.iter().map(|&i| (i, x)).collect();
            let family = base.with(&changes).and_then(|set| SpeedFamily::of(set, speed));
            family.map_err(|e| Fail(format!("{} = {x}: {e}", names.join("+"))))
        })
        .collect()
}
