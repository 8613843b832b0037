//! `static`: the static deflection under the model's steady loads (`load` statements),
//! K q = Q0.

use super::Render;
use crate::error::Res;
use crate::report::{Cell, Report, Table};
use crate::session::Session;
use serde::Serialize;

/// The load and the deflection per coordinate.
#[derive(Debug)]
pub struct Statics {
    title: String,
    rows: Vec<(String, f64, f64, String)>,
    /// Why the deflection is zero, when it is: no load declared, or a load zero here.
    note: Option<&'static str>,
}

/// Solves K q = Q0 at the session's set (a free motion that no load can hold is an error).
pub fn run(s: &Session) -> Res<Statics> {
    let sys = s.set.checked()?;
    let load = s.set.load();
    let q = sys.static_deflection(&load)?;
    let rows = (0..sys.n()).map(|i| (sys.coords[i].clone(), load[i], q[i], sys.coord_units[i].clone())).collect();
    let title = format!("{}: static deflection under the steady load (K q = Q0)", s.linear_title());
    let structural = s.model().load_unchecked(&vec![f64::NAN; s.set.values().len()]).iter().any(|x| *x != 0.0);
    let note = if !s.set.declares_load() {
        Some("the model declares no load: the deflection is zero")
    } else if !structural && load.iter().all(|x| *x == 0.0) {
        Some("the model's loads have no first-order part (their slope at q = 0 is zero): the deflection is zero")
    } else if load.iter().all(|x| *x == 0.0) {
        Some("the model's loads are zero for these parameter values: the deflection is zero")
    } else {
        None
    };
    Ok(Statics { title, rows, note })
}

impl Render for Statics {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct View<'a> {
            coords: Vec<&'a str>,
            coord_units: Vec<&'a str>,
            load: Vec<f64>,
            deflection: Vec<f64>,
            units: std::collections::BTreeMap<&'static str, &'static str>,
            note: Option<&'static str>,
        }
        crate::render::checked(&View {
            coords: self.rows.iter().map(|r| r.0.as_str()).collect(),
            coord_units: self.rows.iter().map(|r| r.3.as_str()).collect(),
            load: self.rows.iter().map(|r| r.1).collect(),
            deflection: self.rows.iter().map(|r| r.2).collect(),
            units: super::units([("load", "N or N*m (per coordinate)"), ("deflection", "coord_units")]),
            note: self.note,
        })
    }

    fn report(&self) -> Report {
        let mut t = Table::new("static", &[("coordinate", ""), ("load", "N or N*m"), ("deflection", ""), ("unit", "")]);
        for (c, l, q, u) in &self.rows {
            t.row(vec![c.as_str().into(), Cell::Num(*l), Cell::Num(*q), u.as_str().into()]);
        }
        let mut r = Report::new(self.title.clone());
        if let Some(note) = self.note {
            r.field("note", "", note);
        }
        r.tables.push(t);
        r
    }
}
