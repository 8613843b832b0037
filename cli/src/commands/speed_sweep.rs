//! `speed-sweep`: the steady response to staggered rail joints against speed — the
//! rock-and-roll band, where the roll of the chosen coordinates peaks — with the peak and
//! RMS of every model output.

use super::Render;
use crate::args::{WheelArgs, count, finite};
use crate::error::Res;
use crate::plot::{self, Chart, Series};
use crate::progress::Progress;
use crate::report::{Cell, Report, Table, mph};
use crate::session::Session;
use analysis::frf::linear_sweep;
use analysis::statistical;
use analysis::track::{self, Output, PeriodicResponse, RailJoints, TrackResponse};
use serde::Serialize;
use std::path::Path;

/// The speeds, the joints and the roll coordinates.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Lowest speed, m/s.
    #[arg(long, default_value_t = 2.0, value_parser = finite, allow_negative_numbers = true)]
    pub from: f64,
    /// Highest speed, m/s.
    #[arg(long, default_value_t = 30.0, value_parser = finite, allow_negative_numbers = true)]
    pub to: f64,
    /// Number of speeds.
    #[arg(long, default_value_t = 141, value_parser = count)]
    pub steps: usize,
    /// Joint dip depth, m (default: the staggered 39-ft rail's).
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub depth: Option<f64>,
    /// Dip length, m.
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub dip: Option<f64>,
    /// Rail length, m.
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub rail: Option<f64>,
    /// Roll coordinates (in rad, comma-separated): the band is where their peak roll is at
    /// least half its largest.
    #[arg(long, value_delimiter = ',', value_name = "COORDS")]
    pub roll: Vec<String>,
}

/// The sweep.
#[derive(Debug)]
pub struct Sweep {
    title: String,
    joints: RailJoints,
    speeds: Vec<f64>,
    /// The roll coordinates' outputs first, then the model's outputs.
    outputs: Vec<Output>,
    rolls: usize,
    results: Vec<PeriodicResponse>,
}

fn joints(a: &Args) -> Res<RailJoints> {
    let d = RailJoints::staggered_39ft();
    let j = RailJoints {
        depth: a.depth.unwrap_or(d.depth),
        dip_length: a.dip.unwrap_or(d.dip_length),
        rail_length: a.rail.unwrap_or(d.rail_length),
        ..d
    };
    if !(a.from > 0.0 && a.to > a.from) {
        crate::fail!("speeds need 0 < --from < --to, got {} and {}", a.from, a.to);
    }
    if !(j.depth > 0.0 && j.dip_length > 0.0 && j.rail_length > j.dip_length) {
        crate::fail!("need --depth > 0 and 0 < --dip < --rail");
    }
    Ok(j)
}

/// The steady responses at every speed.
pub fn run(s: &Session, a: &Args, wheels: &WheelArgs) -> Res<Sweep> {
    let joints = joints(a)?;
    analysis::distinct("--roll", &a.roll)?;
    if a.roll.is_empty() {
        crate::fail!("name the roll coordinates whose peak marks the band with --roll COORDS");
    }
    let sys = s.set.system();
    let wheels = wheels.resolve(&sys, s.model().param_names(), s.set.values())?;
    let mut outputs = Vec::new();
    for c in &a.roll {
        let i = sys.coord(c)?;
        if runtime::dim(&sys.coord_units[i]) != Some(model_spec::Dim::ONE) {
            crate::fail!("--roll {c}: `{c}` is in {}, not an angle", sys.coord_units[i]);
        }
        outputs.push(Output { name: format!("roll {c}"), unit: "rad".into(), q: vec![(i, 1.0)], u: vec![], derivative: 0 });
    }
    let rolls = outputs.len();
    outputs.extend(Output::all_from_model(&s.set.outputs())?);
    let speeds = linear_sweep(a.from, a.to, a.steps)?;
    let bar = Progress::new(speeds.len());
    let fr = s.set.friction();
    let results = if fr.is_empty() {
        let mut tr = TrackResponse::new(&sys, wheels, outputs.clone());
        track::speed_sweep(&mut tr, &joints, &speeds, |i| bar.tick(i))?
    } else {
        // Friction linearised at each speed on its own periodic sliding (describing function).
        let mut out = Vec::with_capacity(speeds.len());
        for (i, &v) in speeds.iter().enumerate() {
            out.push(statistical::joint_response(&sys, &fr, &wheels, &outputs, &joints, v)?.0);
            bar.tick(i);
        }
        out
    };
    let with = if fr.is_empty() { String::new() } else { format!("; {} friction element(s) linearised per speed", fr.len()) };
    let title = format!(
        "{}: staggered {:.1} m joints, {:.0} mm × {:.1} m cosine dips, {} speeds {}–{} m/s{with}",
        s.title,
        joints.rail_length,
        joints.depth * 1e3,
        joints.dip_length,
        speeds.len(),
        a.from,
        a.to
    );
    Ok(Sweep { title, joints, speeds, outputs, rolls, results })
}

impl Sweep {
    /// The largest peak roll of the roll coordinates at each speed, degrees.
    fn roll(&self) -> Vec<f64> {
        self.results.iter().map(|r| r.peak[..self.rolls].iter().copied().fold(0.0, f64::max).to_degrees()).collect()
    }
}

impl Sweep {
    /// The speed of the largest roll (its index), that roll, and the band where the roll is
    /// at least half of it.
    fn peak(&self) -> (usize, f64, (f64, f64)) {
        let roll = self.roll();
        let (imax, rmax) = roll.iter().copied().enumerate().fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a });
        let band: Vec<f64> = self.speeds.iter().zip(&roll).filter(|(_, r)| **r >= 0.5 * rmax).map(|(v, _)| *v).collect();
        let (v0, v1) = (self.speeds[0], self.speeds[self.speeds.len() - 1]);
        (imax, rmax, (band.first().copied().unwrap_or(v0), band.last().copied().unwrap_or(v1)))
    }
}

impl Render for Sweep {
    fn title(&self) -> String {
        self.title.clone()
    }

    /// The peak and band, the speeds with the peak roll at each, and per output (the roll
    /// coordinates first) its peak and RMS at each speed.
    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct Out<'a> {
            name: &'a str,
            unit: &'a str,
            peak: Vec<f64>,
            rms: Vec<f64>,
        }
        #[derive(Serialize)]
        struct View<'a> {
            peak_speed: f64,
            peak_speed_mph: f64,
            peak_roll: f64,
            band_from: f64,
            band_to: f64,
            speeds: &'a [f64],
            speeds_mph: Vec<f64>,
            roll: Vec<f64>,
            outputs: Vec<Out<'a>>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
        }
        let (imax, rmax, (b0, b1)) = self.peak();
        let outputs = self
            .outputs
            .iter()
            .enumerate()
            .map(|(k, o)| Out {
                name: &o.name,
                unit: &o.unit,
                peak: self.results.iter().map(|r| r.peak[k]).collect(),
                rms: self.results.iter().map(|r| r.rms[k]).collect(),
            })
            .collect();
        let units = super::units([
            ("peak_speed", "m/s"),
            ("peak_speed_mph", "mph"),
            ("peak_roll", "deg"),
            ("band_from", "m/s"),
            ("band_to", "m/s"),
            ("speeds", "m/s"),
            ("speeds_mph", "mph"),
            ("roll", "deg"),
        ]);
        crate::render::checked(&View {
            peak_speed: self.speeds[imax],
            peak_speed_mph: mph(self.speeds[imax]),
            peak_roll: rmax,
            band_from: b0,
            band_to: b1,
            speeds: &self.speeds,
            speeds_mph: self.speeds.iter().map(|v| mph(*v)).collect(),
            roll: self.roll(),
            outputs,
            units,
        })
    }

    fn report(&self) -> Report {
        let roll = self.roll();
        let (imax, rmax, (b0, b1)) = self.peak();
        let mut rep = Report::new(self.title.clone());
        rep.field("peak_speed", "m/s", self.speeds[imax]);
        rep.field("peak_speed_mph", "mph", mph(self.speeds[imax]));
        rep.field("peak_roll", "deg", rmax);
        rep.field("band_from", "m/s", b0);
        rep.field("band_to", "m/s", b1);
        let mut t = Table::new("sweep", &[("speed", "m/s"), ("speed_mph", "mph"), ("peak_roll", "deg")]);
        for o in &self.outputs {
            t.column(format!("{} peak", o.name), o.unit.clone());
            t.column(format!("{} rms", o.name), o.unit.clone());
        }
        t.text_columns = Some(3);
        for (r, d) in self.results.iter().zip(&roll) {
            let mut row = vec![Cell::Num(r.speed), Cell::Num(mph(r.speed)), Cell::Num(*d)];
            for (pk, rm) in r.peak.iter().zip(&r.rms) {
                row.extend([Cell::Num(*pk), Cell::Num(*rm)]);
            }
            t.row(row);
        }
        rep.tables.push(t);
        rep.text_rows = Some(30);
        rep.keep.push((0, imax));
        rep
    }

    /// The peak roll of each roll coordinate against speed (mph alongside).
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let series: Vec<Series> = (0..self.rolls)
            .map(|k| {
                let name = self.outputs[k].name.trim_start_matches("roll ").to_string();
                Series::new(format!("peak roll, {name} (deg)"), self.results.iter().map(|r| r.peak[k].to_degrees()).collect())
            })
            .collect();
        let title = format!(
            "staggered {:.0}-ft joints, {:.0} mm dips: carbody roll versus speed",
            self.joints.rail_length / 0.3048,
            self.joints.depth * 1e3
        );
        let chart =
            Chart { title: &title, x_label: "speed (m/s, mph in brackets)", y_label: "peak roll angle (deg)", log_x: false, log_y: false };
        Ok(vec![plot::speed_lines(prefix, &chart, &self.speeds, &series)?])
    }
}
