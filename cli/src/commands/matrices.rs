//! `matrices`: the parameter set, then M, C, K, B0, B1 with row and column names.

use super::Render;
use crate::error::Res;
use crate::report::{Cell, Report, Table};
use crate::session::Session;
use analysis::System;
use serde::Serialize;

/// The matrices at a parameter set.
#[derive(Debug)]
pub struct Matrices {
    title: String,
    /// (name, value, unit) of every parameter.
    params: Vec<(String, f64, String)>,
    sys: System,
}

/// Assembles the matrices of the session's set.
pub fn run(s: &Session) -> Res<Matrices> {
    let title = format!("{}: M q̈ + C q̇ + K q = B0 u + B1 u̇ (SI units of each row and column)", s.model().name());
    let m = s.model();
    let params = m.param_names().iter().zip(s.set.values()).zip(m.param_units()).map(|((n, v), u)| (n.clone(), *v, u.clone())).collect();
    Ok(Matrices { title, params, sys: s.set.system() })
}

/// A parameter's value in JSON.
#[derive(Serialize)]
pub(crate) struct Param<'a> {
    pub(crate) name: &'a str,
    pub(crate) value: f64,
    pub(crate) unit: &'a str,
}

/// A matrix as rows.
fn rows(a: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..a.nrows()).map(|i| (0..a.ncols()).map(|j| a[(i, j)]).collect()).collect()
}

impl Render for Matrices {
    fn title(&self) -> String {
        self.title.clone()
    }

    /// The matrices as 2-D arrays (rows: coordinates; columns: coordinates or inputs), their
    /// row and column names beside them.
    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct View<'a> {
            params: Vec<Param<'a>>,
            coords: &'a [String],
            coord_units: &'a [String],
            inputs: &'a [String],
            input_units: &'a [String],
            #[serde(rename = "M")]
            m: Vec<Vec<f64>>,
            #[serde(rename = "C")]
            c: Vec<Vec<f64>>,
            #[serde(rename = "K")]
            k: Vec<Vec<f64>>,
            #[serde(rename = "B0")]
            b0: Vec<Vec<f64>>,
            #[serde(rename = "B1")]
            b1: Vec<Vec<f64>>,
        }
        let s = &self.sys;
        crate::render::checked(&View {
            params: self.params.iter().map(|(n, v, u)| Param { name: n, value: *v, unit: u }).collect(),
            coords: &s.coords,
            coord_units: &s.coord_units,
            inputs: &s.inputs,
            input_units: &s.input_units,
            m: rows(&s.m),
            c: rows(&s.c),
            k: rows(&s.k),
            b0: rows(&s.b0),
            b1: rows(&s.b1),
        })
    }

    fn report(&self) -> Report {
        let sys = &self.sys;
        let mut r = Report::new(self.title.clone());
        let mut params = Table::new("params", &[("name", ""), ("value", ""), ("unit", "")]);
        for (n, v, u) in &self.params {
            params.row(vec![n.as_str().into(), Cell::Num(*v), u.as_str().into()]);
        }
        r.tables.push(params);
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
