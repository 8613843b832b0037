//! `track`: response PSDs and RMS of every model output to an FRA track class at a speed
//! (vertical profile and cross-level under the model's wheels). A model's friction
//! elements are statistically linearised (c = sqrt(2/π)·F/σ_v, iterated to consistency).

use super::{Render, suffixed};
use crate::args::{WheelArgs, count, finite, track_class};
use crate::error::Res;
use crate::plot::{self, Chart, Series};
use crate::report::{Cell, Report, Table, mph};
use crate::session::Session;
use analysis::frf::log_sweep;
use analysis::request::TrackRequest;
use analysis::statistical::Linearised;
use analysis::track::{Output, RandomResponse, TrackClass};
use serde::Serialize;
use std::path::Path;

/// The track, the speed and the frequency grid.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// FRA track class, 1 (worst) to 6 (best).
    #[arg(long, default_value = "4", value_parser = track_class)]
    pub class: TrackClass,
    /// Speed, m/s.
    #[arg(long, default_value_t = 20.0, value_parser = finite, allow_negative_numbers = true)]
    pub speed: f64,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 0.2, value_parser = finite, allow_negative_numbers = true)]
    pub from: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 30.0, value_parser = finite, allow_negative_numbers = true)]
    pub to: f64,
    /// Number of frequencies.
    #[arg(long, default_value_t = 400, value_parser = count)]
    pub points: usize,
}

/// The response of every output.
#[derive(Debug)]
pub struct Track {
    title: String,
    class: TrackClass,
    speed: f64,
    outputs: Vec<Output>,
    response: RandomResponse,
    charts: &'static [(&'static str, &'static str, &'static str)],
    /// The friction elements' labels and their consistent equivalent dampers.
    friction: Option<(Vec<String>, Linearised)>,
}

/// The random response to the track class at the speed: the arguments as an
/// [`analysis::request::TrackRequest`].
pub fn run(s: &Session, a: &Args, wheels: &WheelArgs) -> Res<Track> {
    let request = TrackRequest {
        wheels: wheels.given()?.to_vec(),
        class: a.class,
        speed: a.speed,
        frequencies_hz: log_sweep(a.from, a.to, a.points)?,
    };
    let answer = request.run(&s.set)?;
    let friction = answer.friction.map(|lin| (s.set.friction().labels, lin));
    let title = format!(
        "{}: FRA class {} track at {} m/s ({:.1} mph), vertical profile and cross-level, {}–{} Hz",
        s.title,
        a.class.number(),
        a.speed,
        mph(a.speed),
        a.from,
        a.to
    );
    let title = match &friction {
        Some((labels, _)) => format!("{title}; {} friction element(s) statistically linearised", labels.len()),
        None => title,
    };
    Ok(Track {
        title,
        class: a.class,
        speed: a.speed,
        outputs: answer.outputs,
        response: answer.response,
        charts: s.track_charts,
        friction,
    })
}

/// A chart's file suffix and subject for outputs of `unit`: the tool's own name for it,
/// else one from the unit's dimension.
pub(crate) fn chart_for(unit: &str, charts: &[(&'static str, &'static str, &'static str)]) -> (String, String) {
    let dim = runtime::dim(unit);
    if let Some((_, suffix, what)) = charts.iter().find(|(u, _, _)| runtime::dim(u) == dim) {
        return (suffix.to_string(), what.to_string());
    }
    let named = match dim.map(|d| (d.mass, d.length, d.time)) {
        Some((0, 1, 0)) => "displacement",
        Some((0, 1, -1)) => "velocity",
        Some((0, 1, -2)) => "acceleration",
        Some((0, 0, 0)) => "angle",
        Some((0, 0, -1)) => "angular-velocity",
        Some((0, 0, -2)) => "angular-acceleration",
        _ => "response",
    };
    (format!("{named}-{}", unit.replace(['/', '*', '^'], "_")), named.replace('-', " "))
}

impl Render for Track {
    fn title(&self) -> String {
        self.title.clone()
    }

    /// The class, the speed, the frequencies, and per output its RMS and PSD.
    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct Out<'a> {
            name: &'a str,
            unit: &'a str,
            rms: f64,
            psd: &'a [f64],
        }
        #[derive(Serialize)]
        struct Element<'a> {
            label: &'a str,
            equivalent_damping: f64,
            rms_rate: f64,
            locked: bool,
        }
        #[derive(Serialize)]
        struct View<'a> {
            class: u8,
            speed: f64,
            frequencies: &'a [f64],
            outputs: Vec<Out<'a>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            friction: Option<Vec<Element<'a>>>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
        }
        let friction = self.friction.as_ref().map(|(labels, lin)| {
            (0..labels.len())
                .map(|e| Element { label: &labels[e], equivalent_damping: lin.damping[e], rms_rate: lin.sigma_v[e], locked: lin.locked[e] })
                .collect()
        });
        let outputs = self
            .outputs
            .iter()
            .zip(&self.response.rms)
            .zip(&self.response.psd)
            .map(|((o, rms), psd)| Out { name: &o.name, unit: &o.unit, rms: *rms, psd })
            .collect();
        let units = super::units([
            ("speed", "m/s"),
            ("frequencies", "Hz"),
            ("rms", "unit"),
            ("psd", "(unit)²/Hz"),
            ("equivalent_damping", "N*s/m or N*m*s/rad"),
            ("rms_rate", "m/s or rad/s"),
        ]);
        crate::render::checked(&View {
            class: self.class.number(),
            speed: self.speed,
            frequencies: &self.response.frequencies_hz,
            outputs,
            friction,
            units,
        })
    }

    fn report(&self) -> Report {
        let mut rep = Report::new(self.title.clone());
        let mut rms = Table::new("rms", &[("output", ""), ("rms", ""), ("unit", "")]);
        for (o, v) in self.outputs.iter().zip(&self.response.rms) {
            rms.row(vec![o.name.as_str().into(), Cell::Num(*v), o.unit.as_str().into()]);
        }
        let mut psd = Table::new("psd", &[("frequency", "Hz")]);
        psd.text_columns = Some(4);
        for o in &self.outputs {
            psd.column(format!("{} PSD", o.name), format!("({})²/Hz", o.unit));
        }
        for (k, f) in self.response.frequencies_hz.iter().enumerate() {
            let mut row = vec![Cell::Num(*f)];
            row.extend(self.response.psd.iter().map(|s| Cell::Num(s[k])));
            psd.row(row);
        }
        rep.tables.extend([rms, psd]);
        if let Some((labels, lin)) = &self.friction {
            let mut t = Table::new(
                "friction",
                &[("element", ""), ("equivalent damping", "N*s/m or N*m*s/rad"), ("rms rate", "m/s or rad/s"), ("locked", "")],
            );
            for (e, l) in labels.iter().enumerate() {
                let locked = if lin.locked[e] { "locked" } else { "" };
                t.row(vec![l.as_str().into(), Cell::Num(lin.damping[e]), Cell::Num(lin.sigma_v[e]), locked.into()]);
            }
            rep.tables.push(t);
        }
        rep.text_rows = Some(20);
        rep
    }

    /// One chart per unit (PSDs of different units share no axis): every output is drawn.
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let mut units: Vec<&str> = Vec::new();
        for o in &self.outputs {
            if !units.contains(&o.unit.as_str()) {
                units.push(&o.unit);
            }
        }
        let freqs = &self.response.frequencies_hz;
        units
            .iter()
            .map(|unit| {
                let (suffix, what) = chart_for(unit, self.charts);
                let series: Vec<Series> = self
                    .outputs
                    .iter()
                    .zip(&self.response.psd)
                    .filter(|(o, _)| o.unit == *unit)
                    .map(|(o, s)| Series::new(o.name.clone(), s.clone()))
                    .collect();
                let title =
                    format!("{what} PSD, FRA class {} track at {} m/s ({:.0} mph)", self.class.number(), self.speed, mph(self.speed));
                let y = format!("PSD (({unit})²/Hz)");
                let chart = Chart { title: &title, x_label: "frequency (Hz)", y_label: &y, log_x: true, log_y: true };
                plot::lines(&suffixed(prefix, &suffix), &chart, freqs, &series)
            })
            .collect()
    }
}
