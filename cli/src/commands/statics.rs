//! `static`: the static deflection under the model's steady loads (`load` statements),
//! K q = Q0.

use super::Render;
use crate::error::Res;
use crate::report::{Cell, Report, Table};
use crate::session::Session;

/// The load and the deflection per coordinate.
#[derive(Debug)]
pub struct Statics {
    title: String,
    rows: Vec<(String, f64, f64, String)>,
    no_load: bool,
}

/// Solves K q = Q0 at the session's set (a free motion that no load can hold is an error).
pub fn run(s: &Session) -> Res<Statics> {
    let sys = s.set.checked()?;
    let load = s.set.load();
    let q = sys.static_deflection(&load)?;
    let rows = (0..sys.n()).map(|i| (sys.coords[i].clone(), load[i], q[i], sys.coord_units[i].clone())).collect();
    let title = format!("{}: static deflection under the steady load (K q = Q0)", s.title);
    Ok(Statics { title, rows, no_load: load.iter().all(|x| *x == 0.0) })
}

impl Render for Statics {
    fn report(&self) -> Report {
        let mut t = Table::new("static", &[("coordinate", ""), ("load", "N or N*m"), ("deflection", ""), ("unit", "")]);
        for (c, l, q, u) in &self.rows {
            t.row(vec![c.as_str().into(), Cell::Num(*l), Cell::Num(*q), u.as_str().into()]);
        }
        let mut r = Report::new(self.title.clone());
        if self.no_load {
            r.field("note", "", "the model declares no load: the deflection is zero");
        }
        r.tables.push(t);
        r
    }
}
