//! `matrices`: the parameter set, then M, C, K, B0, B1 with row and column names.

use super::{Render, params_table};
use crate::error::Res;
use crate::report::{Cell, Report, Table};
use crate::session::Session;
use analysis::System;

/// The matrices at a parameter set.
#[derive(Debug)]
pub struct Matrices {
    title: String,
    params: Table,
    sys: System,
}

/// Assembles the matrices of the session's set.
pub fn run(s: &Session) -> Res<Matrices> {
    let title = format!("{}: M q̈ + C q̇ + K q = B0 u + B1 u̇ (SI units of each row and column)", s.model().name());
    Ok(Matrices { title, params: params_table(s.model(), s.set.values()), sys: s.set.system() })
}

impl Render for Matrices {
    fn report(&self) -> Report {
        let sys = &self.sys;
        let mut r = Report::new(self.title.clone());
        r.tables.push(self.params.clone());
        for (name, a, cols) in [
            ("M", &sys.m, &sys.coords),
            ("C", &sys.c, &sys.coords),
            ("K", &sys.k, &sys.coords),
            ("B0", &sys.b0, &sys.inputs),
            ("B1", &sys.b1, &sys.inputs),
        ] {
            let mut t = Table::new(name, &[("row", "")]);
            for c in cols {
                t.column(c.clone(), "SI");
            }
            for (i, row) in sys.coords.iter().enumerate() {
                let mut cells = vec![Cell::Text(row.clone())];
                cells.extend((0..a.ncols()).map(|j| Cell::Num(a[(i, j)])));
                t.row(cells);
            }
            r.tables.push(t);
        }
        r
    }
}
