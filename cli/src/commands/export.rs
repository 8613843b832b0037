//! `export`: a model's kernel for other tools — the Rust kernel and its listing, a C header
//! with the kernel as static and shared libraries (and the parameter set as defaults), or
//! an FMI 2.0 FMU (the parameter set as start values) — written all or nothing, never
//! over the model, its parameter file or a file the export did not write.

use super::Render;
use crate::error::{Fail, Res};
use crate::preset::{Loaded, Opened};
use crate::report::{Report, Table};
use analysis::ValidSet;
use std::path::{Path, PathBuf};

/// What to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// The Rust kernel (--out FILE.rs) and its equation listing beside it.
    Rust,
    /// NAME.h, libNAME.a and the shared library in the directory --out (built by cargo).
    C,
    /// An FMI 2.0 FMU, Model Exchange and Co-Simulation (--out FILE.fmu; built by cargo).
    Fmu,
}

/// Where it goes.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Rust: the kernel file; C: a directory; FMU: the archive.
    #[arg(long, value_name = "PATH", value_parser = crate::args::non_empty_path)]
    pub out: PathBuf,
}

/// The files an export wrote.
#[derive(Debug)]
pub struct Exported {
    title: String,
    files: Vec<PathBuf>,
    changed: bool,
}

/// Each of the set's laws' instantaneous law.
fn instantaneous_laws(opened: &Opened) -> Vec<Vec<(f64, f64)>> {
    opened.laws.iter().map(|l| l.instantaneous()).collect()
}

/// The set's laws as the exports take them.
fn export_laws<'a>(opened: &'a Opened, instantaneous: &'a [Vec<(f64, f64)>]) -> Vec<export::c::Law<'a>> {
    opened
        .laws
        .iter()
        .zip(instantaneous)
        .map(|(l, g)| export::c::Law { param: &l.name, coord: &l.of, table: &l.points, instantaneous: g })
        .collect()
}

/// Exports the opened model (a `.eom` file) as `target`.
pub fn run(opened: &Opened, target: Target, a: &Args) -> Res<Exported> {
    let Loaded::File(rt) = &opened.model else {
        crate::fail!("a bundled kernel carries no model text to export: export its .eom file (model_spec/models/ in the repository)");
    };
    let c = rt.compiled();
    let shown = c.model.source.name().to_string();
    let model_path = PathBuf::from(&shown);
    let params_path = PathBuf::from(&opened.origin);
    let inputs: Vec<&Path> = [model_path.as_path(), params_path.as_path()].into_iter().filter(|p| p.is_file()).collect();
    let set = match &opened.values {
        Some(v) => Some(ValidSet::new(rt.as_ref(), v.clone()).map_err(|e| Fail(format!("{}: {e} [invalid]", opened.origin)))?),
        None => None,
    };
    let (files, changed) = match target {
        Target::Rust => {
            let k = export::rust::files(c, &shown, &a.out);
            let changed = export::rust::write(&k, &inputs)?;
            (k.files.into_iter().map(|(p, _)| p).collect(), changed)
        }
        Target::C => {
            let instantaneous = instantaneous_laws(opened);
            let laws = export_laws(opened, &instantaneous);
            let defaults = set.as_ref().map(|s| export::c::Defaults { name: &opened.name, values: s.values(), laws: &laws });
            (export::c::emit(c, &shown, defaults, &a.out, &inputs)?, true)
        }
        Target::Fmu => {
            if set.is_none() {
                eprintln!(
                    "eom: warning: no --params: every parameter of the FMU starts at 0, and its initialisation refuses them until they are set"
                );
            }
            let start = set.as_ref().map(|s| s.values());
            if let Some(s) = &set {
                analysis::amplitude::fit_first_order_states(s, &opened.laws).map_err(Fail)?;
            }
            let instantaneous = instantaneous_laws(opened);
            let laws = export_laws(opened, &instantaneous);
            (vec![export::fmu::export_with_laws(c, (c.model.source.text(), &shown), (start, &laws), &a.out, &inputs)?], true)
        }
    };
    Ok(Exported { title: format!("{}: exported as {target:?}", c.model.name).to_lowercase(), files, changed })
}

impl Render for Exported {
    fn title(&self) -> String {
        self.title.clone()
    }

    fn json(&self) -> Result<serde_json::Value, String> {
        #[derive(serde::Serialize)]
        struct View<'a> {
            status: &'a str,
            files: Vec<String>,
        }
        let status = if self.changed { "written" } else { "unchanged" };
        crate::render::checked(&View { status, files: self.files.iter().map(|f| f.display().to_string()).collect() })
    }

    fn report(&self) -> Report {
        let mut r = Report::new(self.title.clone());
        r.field("status", "", if self.changed { "written" } else { "unchanged" });
        let mut t = Table::new("files", &[("path", "")]);
        for f in &self.files {
            t.row(vec![f.display().to_string().into()]);
        }
        r.tables.push(t);
        r
    }
}
