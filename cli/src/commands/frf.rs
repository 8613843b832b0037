//! `frf`: frequency responses H(jω) = Z⁻¹B of coordinates and model outputs to inputs,
//! with a Bode plot.

use super::Render;
use crate::args::{Scale, count, finite};
use crate::error::Res;
use crate::plot::{self, Series};
use crate::report::{Cell, Report, Table};
use crate::session::Session;
use analysis::frf::{self, Response, linear_sweep, log_sweep, unwrapped_phase_deg};
use serde::Serialize;
use std::path::Path;

/// The frequency grid and the pairs responded.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Inputs (comma-separated; default: the first input).
    #[arg(long, value_delimiter = ',')]
    pub input: Vec<String>,
    /// Rows: coordinates or `output`s (comma-separated; default: all of both).
    #[arg(long, value_delimiter = ',')]
    pub output: Vec<String>,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 0.1, value_parser = finite, allow_negative_numbers = true)]
    pub from: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 50.0, value_parser = finite, allow_negative_numbers = true)]
    pub to: f64,
    /// Number of frequencies.
    #[arg(long, default_value_t = 200, value_parser = count)]
    pub points: usize,
    /// Frequency spacing.
    #[arg(long, value_enum, default_value_t = Scale::Log)]
    pub scale: Scale,
}

/// A frequency response and what it is of.
#[derive(Debug)]
pub struct Frf {
    title: String,
    model: String,
    response: Response,
}

/// Responds the chosen rows to the chosen inputs at the session's set.
pub fn run(s: &Session, a: &Args) -> Res<Frf> {
    let freqs = match a.scale {
        Scale::Log => log_sweep(a.from, a.to, a.points)?,
        Scale::Linear => linear_sweep(a.from, a.to, a.points)?,
    };
    let sys = s.set.system();
    let outs = s.set.outputs();
    analysis::distinct("--input", &a.input)?;
    analysis::distinct("--output", &a.output)?;
    let inputs = if a.input.is_empty() { sys.inputs.iter().take(1).cloned().collect() } else { a.input.clone() };
    if inputs.is_empty() {
        crate::fail!("model `{}` has no input to respond to", s.model().name());
    }
    let rows = if a.output.is_empty() { sys.coords.iter().chain(&outs.names).cloned().collect() } else { a.output.clone() };
    let response = frf::response(&sys, &outs, &inputs, &rows, freqs)?;
    Ok(Frf { title: s.title.clone(), model: s.model().name().to_string(), response })
}

impl Render for Frf {
    fn title(&self) -> String {
        self.title.clone()
    }

    /// The frequencies, and per (row, input) pair its unit and its Re, Im, magnitude and
    /// unwrapped phase at each frequency.
    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct Pair<'a> {
            row: &'a str,
            input: &'a str,
            unit: &'a str,
            re: Vec<f64>,
            im: Vec<f64>,
            magnitude: Vec<f64>,
            phase: Vec<f64>,
        }
        #[derive(Serialize)]
        struct View<'a> {
            frequencies: &'a [f64],
            pairs: Vec<Pair<'a>>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
        }
        let r = &self.response;
        let pairs = r
            .pairs
            .iter()
            .zip(&r.h)
            .map(|((o, i, u), h)| Pair {
                row: o,
                input: i,
                unit: u,
                re: h.iter().map(|c| c.re).collect(),
                im: h.iter().map(|c| c.im).collect(),
                magnitude: h.iter().map(|c| c.norm()).collect(),
                phase: unwrapped_phase_deg(h),
            })
            .collect();
        crate::render::checked(&View {
            frequencies: &r.freqs,
            pairs,
            units: super::units([("frequencies", "Hz"), ("phase", "deg"), ("re", "unit"), ("im", "unit"), ("magnitude", "unit")]),
        })
    }

    /// Re, Im, magnitude and unwrapped phase per pair, by frequency.
    fn report(&self) -> Report {
        let r = &self.response;
        let mut t = Table::new("frf", &[("frequency", "Hz")]);
        for (o, i, u) in &r.pairs {
            t.column(format!("{o}/{i}_re"), u.clone());
            t.column(format!("{o}/{i}_im"), u.clone());
            t.column(format!("{o}/{i}_magnitude"), u.clone());
            t.column(format!("{o}/{i}_phase"), "deg");
        }
        let phases: Vec<Vec<f64>> = r.h.iter().map(|v| unwrapped_phase_deg(v)).collect();
        for (k, f) in r.freqs.iter().enumerate() {
            let mut row = vec![Cell::Num(*f)];
            for (v, ph) in r.h.iter().zip(&phases) {
                row.extend([v[k].re, v[k].im, v[k].norm(), ph[k]].map(Cell::Num));
            }
            t.row(row);
        }
        let mut rep = Report::new(self.title.clone());
        rep.tables.push(t);
        rep.text_rows = Some(40);
        rep
    }

    /// A Bode plot: magnitude and unwrapped phase.
    fn plot(&self, prefix: &Path) -> Result<Vec<plot::Drawn>, String> {
        let r = &self.response;
        let mag: Vec<Series> = r
            .pairs
            .iter()
            .zip(&r.h)
            .map(|((o, i, u), v)| Series::new(format!("{o} / {i} ({u})"), v.iter().map(|c| c.norm()).collect()))
            .collect();
        let phase: Vec<Series> =
            r.pairs.iter().zip(&r.h).map(|((o, i, _), v)| Series::new(format!("{o} / {i}"), unwrapped_phase_deg(v))).collect();
        let unit = if r.pairs.iter().all(|p| p.2 == r.pairs[0].2) { r.pairs[0].2.clone() } else { "output unit per input unit".into() };
        Ok(vec![plot::bode(prefix, &format!("{}: frequency response", self.model), &unit, &r.freqs, &mag, &phase)?])
    }
}
