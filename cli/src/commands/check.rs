//! `check`: compile a model and say what it has — coordinates, inputs, parameters,
//! derived parameters, outputs, with their units — or where it is wrong; with a
//! parameter set, validate it too.

use super::Render;
use crate::error::{Fail, Res};
use crate::preset::{Loaded, Opened};
use crate::report::{Cell, Report, Table};
use analysis::ValidSet;
use serde::Serialize;

/// What `check` found.
#[derive(Debug)]
pub struct Summary {
    title: String,
    /// (kind, names and units).
    lists: Vec<(&'static str, Vec<(String, String)>)>,
    /// The parameter set's verdict, if one was given.
    set: Option<String>,
}

/// Lists the model; validates its set when one was given (an invalid set is an error).
pub fn run(opened: &Opened) -> Res<Summary> {
    let model = opened.model.parametric();
    let nan = vec![f64::NAN; model.param_names().len()];
    let sys = model.assemble_unchecked(&nan);
    let outs = model.outputs_unchecked(&nan);
    let pair = |a: &[String], b: &[String]| a.iter().cloned().zip(b.iter().cloned()).collect::<Vec<_>>();
    let mut lists = vec![
        ("coordinates", pair(&sys.coords, &sys.coord_units)),
        ("inputs", pair(&sys.inputs, &sys.input_units)),
        ("parameters", pair(model.param_names(), model.param_units())),
    ];
    let title = match &opened.model {
        Loaded::File(rt) => {
            let m = &rt.compiled().model;
            let derived = m.derived.iter().map(|d| (d.name.clone(), d.dim.written())).collect();
            lists.push(("derived_parameters", derived));
            format!("{}: model `{}` compiles", m.source.name(), m.name)
        }
        Loaded::Kernel(k) => format!("model `{}`: a bundled kernel", k.name()),
    };
    lists.push(("outputs", pair(&outs.names, &outs.units)));
    let set = match &opened.values {
        Some(v) => {
            ValidSet::new(model, v.clone()).map_err(|e| Fail(format!("{}: {e} [invalid]", opened.origin)))?;
            Some(format!("{} is a valid parameter set", opened.name))
        }
        None => None,
    };
    Ok(Summary { title, lists, set })
}

/// A declared symbol in JSON.
#[derive(Serialize)]
struct Symbol<'a> {
    kind: &'a str,
    name: &'a str,
    unit: &'a str,
}

impl Render for Summary {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(Serialize)]
        struct View<'a> {
            params: Option<&'a str>,
            symbols: Vec<Symbol<'a>>,
        }
        let symbols =
            self.lists.iter().flat_map(|(kind, items)| items.iter().map(move |(n, u)| Symbol { kind, name: n, unit: u })).collect();
        crate::render::checked(&View { params: self.set.as_deref(), symbols })
    }

    fn report(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        if let Some(s) = &self.set {
            r.field("params", "", s.as_str());
        }
        for (kind, items) in &self.lists {
            r.field(kind, "", Cell::Int(items.len() as i64));
        }
        let mut t = Table::new("symbols", &[("kind", ""), ("name", ""), ("unit", "")]);
        for (kind, items) in &self.lists {
            for (n, u) in items {
                t.row(vec![(*kind).into(), n.as_str().into(), u.as_str().into()]);
            }
        }
        r.tables.push(t);
        r
    }
}
