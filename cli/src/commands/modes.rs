//! `modes`: undamped and damped modes, labelled by their dominant coordinates (and named
//! by the tool where it knows its model).

use super::{Render, describe};
use crate::error::Res;
use crate::report::{Cell, Report, Table};
use crate::session::Session;
use analysis::Complex;
use analysis::modes::{self, DampedMode, UndampedMode};
use serde::Serialize;

/// The modes of a parameter set, each with its description.
#[derive(Debug)]
pub struct Modes {
    title: String,
    undamped: Vec<(UndampedMode, String)>,
    damped: Vec<(DampedMode, String)>,
}

/// Both kinds of modes, from one checked system.
pub fn run(s: &Session) -> Res<Modes> {
    let sys = s.set.checked()?;
    let undamped = modes::undamped(&sys)?
        .into_iter()
        .map(|m| {
            let d = describe(&sys, &m.label, &m.shape.map(|v| Complex::new(v, 0.0)), s.mode_name);
            (m, d)
        })
        .collect();
    let damped = modes::damped(&sys)?
        .into_iter()
        .map(|m| {
            let d = describe(&sys, &m.label, &m.shape, s.mode_name);
            (m, d)
        })
        .collect();
    Ok(Modes { title: s.linear_title(), undamped, damped })
}

impl Render for Modes {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct Undamped<'a> {
            mode: usize,
            frequency: f64,
            description: &'a str,
        }
        #[derive(Serialize)]
        struct Damped<'a> {
            mode: usize,
            re: f64,
            im: f64,
            frequency: f64,
            damped_frequency: f64,
            damping_ratio: f64,
            description: &'a str,
        }
        #[derive(Serialize)]
        struct View<'a> {
            undamped: Vec<Undamped<'a>>,
            damped: Vec<Damped<'a>>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
        }
        let undamped = self
            .undamped
            .iter()
            .enumerate()
            .map(|(i, (m, d))| Undamped { mode: i + 1, frequency: m.frequency_hz, description: d })
            .collect();
        let damped = self
            .damped
            .iter()
            .enumerate()
            .map(|(i, (m, d))| Damped {
                mode: i + 1,
                re: m.eigenvalue.re,
                im: m.eigenvalue.im,
                frequency: m.frequency_hz,
                damped_frequency: m.damped_frequency_hz,
                damping_ratio: m.damping_ratio,
                description: d,
            })
            .collect();
        let units = super::units([("frequency", "Hz"), ("damped_frequency", "Hz"), ("re", "1/s"), ("im", "1/s")]);
        crate::render::checked(&View { undamped, damped, units })
    }

    fn report(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        let mut u = Table::new("undamped", &[("mode", ""), ("frequency", "Hz"), ("description", "")]);
        for (i, (m, d)) in self.undamped.iter().enumerate() {
            u.row(vec![Cell::Int(i as i64 + 1), m.frequency_hz.into(), d.as_str().into()]);
        }
        let mut t = Table::new(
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
        for (i, (m, d)) in self.damped.iter().enumerate() {
            t.row(vec![
                Cell::Int(i as i64 + 1),
                m.eigenvalue.re.into(),
                m.eigenvalue.im.into(),
                m.frequency_hz.into(),
                m.damped_frequency_hz.into(),
                m.damping_ratio.into(),
                d.as_str().into(),
            ]);
        }
        r.tables.extend([u, t]);
        r
    }
}
