//! `frf`: frequency responses H(jω) = Z⁻¹B of coordinates and model outputs to inputs,
//! with a Bode plot; with `--amplitude`, the describing-function response of a model with
//! friction elements to a sine of that amplitude, and each element's stick/slip state.

use super::Render;
use crate::args::{Scale, count, finite};
use crate::error::Res;
use crate::plot::{self, Series};
use crate::report::{Cell, Report, Table};
use crate::session::Session;
use analysis::frf::{self, Response, linear_sweep, log_sweep, unwrapped_phase_deg};
use analysis::harmonic::{self, ElementState};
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
    /// The amplitude of a sine in the one --input, in its unit: each friction element is
    /// replaced by its describing function (c_eq = 4F/(π ω X) at its own relative
    /// amplitude, stuck elements rigid) and H is the response per unit of it. Without it
    /// the linear FRF omits the friction elements.
    #[arg(long, value_parser = finite, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
}

/// A frequency response and what it is of.
#[derive(Debug)]
pub struct Frf {
    title: String,
    model: String,
    response: Response,
    /// The friction elements' states of a describing-function response.
    friction: Option<Friction>,
}

/// The friction elements in a describing-function response.
#[derive(Debug)]
struct Friction {
    amplitude: f64,
    input: String,
    labels: Vec<String>,
    /// `states[f][e]`.
    states: Vec<Vec<ElementState>>,
    /// 4F/π of each element: the force amplitude of a slipping one.
    slipping_force: Vec<f64>,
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
    let model = s.model().name().to_string();
    let fr = s.set.friction();
    let Some(amplitude) = a.amplitude else {
        let response = frf::response(&sys, &outs, &inputs, &rows, freqs)?;
        let title = match fr.len() {
            0 => s.title.clone(),
            _ => format!("{}; --amplitude gives the friction's describing function", s.linear_title()),
        };
        let title = match s.laws.len() {
            0 => title,
            n => format!("{title}; its {n} amplitude-dependent parameter(s) at rest"),
        };
        return Ok(Frf { title, model, response, friction: None });
    };
    let [input] = inputs.as_slice() else {
        crate::fail!("--amplitude drives one input with a sine; give one --input, not {}", inputs.len());
    };
    let h = harmonic::response(&sys, &outs, &fr, input, amplitude, &rows, freqs)?;
    let unit = sys.input(input).map(|j| sys.input_units[j].clone()).unwrap_or_default();
    // A forced response's laws would need the amplitude of their coordinates, which the
    // response is: they are not solved here, and the title says so.
    let laws = match s.laws.len() {
        0 => String::new(),
        n => format!(
            "; its {n} amplitude-dependent parameter(s) ({}) at rest, not at their tables' values (stability --amplitude and --amplitudes solve them)",
            s.laws.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", ")
        ),
    };
    let title = format!("{}: describing function at {amplitude} {unit} in {input}{laws}", s.title);
    let friction = Friction { amplitude, input: h.input, labels: h.labels, states: h.states, slipping_force: h.slipping_force };
    Ok(Frf { title, model, response: h.response, friction: Some(friction) })
}

impl Friction {
    /// Element e at frequency k: "slip" or "stick", Δ's amplitude, the force's amplitude
    /// (4F/π slipping, |Λ| stuck) and the equivalent damping (slipping only).
    fn at(&self, k: usize, e: usize) -> (&'static str, f64, f64, Option<f64>) {
        match self.states[k][e] {
            ElementState::Slipping { amplitude, damping } => ("slip", amplitude, self.slipping_force[e], Some(damping)),
            ElementState::Stuck { force } => ("stick", 0.0, force, None),
        }
    }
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
        struct Element<'a> {
            label: &'a str,
            state: Vec<&'static str>,
            relative_amplitude: Vec<f64>,
            force_amplitude: Vec<f64>,
            equivalent_damping: Vec<Option<f64>>,
        }
        #[derive(Serialize)]
        struct FrictionView<'a> {
            input: &'a str,
            amplitude: f64,
            elements: Vec<Element<'a>>,
        }
        #[derive(Serialize)]
        struct View<'a> {
            frequencies: &'a [f64],
            pairs: Vec<Pair<'a>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            friction: Option<FrictionView<'a>>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
        }
        let friction = self.friction.as_ref().map(|f| FrictionView {
            input: &f.input,
            amplitude: f.amplitude,
            elements: (0..f.labels.len())
                .map(|e| {
                    let at: Vec<_> = (0..f.states.len()).map(|k| f.at(k, e)).collect();
                    Element {
                        label: &f.labels[e],
                        state: at.iter().map(|a| a.0).collect(),
                        relative_amplitude: at.iter().map(|a| a.1).collect(),
                        force_amplitude: at.iter().map(|a| a.2).collect(),
                        equivalent_damping: at.iter().map(|a| a.3).collect(),
                    }
                })
                .collect(),
        });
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
            friction,
            units: super::units([
                ("frequencies", "Hz"),
                ("phase", "deg"),
                ("re", "unit"),
                ("im", "unit"),
                ("magnitude", "unit"),
                ("amplitude", "the input's unit"),
                ("relative_amplitude", "m or rad"),
                ("force_amplitude", "N or N*m"),
                ("equivalent_damping", "N*s/m or N*m*s/rad"),
            ]),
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
        if let Some(f) = &self.friction {
            rep.tables.push(f.table(&r.freqs));
        }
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

impl Friction {
    /// Each element's state, relative amplitude and force amplitude, by frequency.
    fn table(&self, freqs: &[f64]) -> Table {
        let mut t = Table::new("friction", &[("frequency", "Hz")]);
        for l in &self.labels {
            t.column(format!("{l}_state"), "");
            t.column(format!("{l}_amplitude"), "m or rad");
            t.column(format!("{l}_force"), "N or N*m");
        }
        for (k, f) in freqs.iter().enumerate() {
            let mut row = vec![Cell::Num(*f)];
            for e in 0..self.labels.len() {
                let (state, amplitude, force, _) = self.at(k, e);
                row.extend([Cell::Text(state.to_string()), Cell::Num(amplitude), Cell::Num(force)]);
            }
            t.row(row);
        }
        t
    }
}
