//! Stage 8: the model's `output`s. `NY`, `OUTPUTS`, `OUTPUT_UNITS`, the index module
//! `output` (which holds only output names), and `assemble_outputs`, which writes the
//! matrices of y = C_q q + C_v q̇ + C_a q̈ + D u, entries addressed by name (an
//! acceleration output's q̈ follows from the equations of motion, which a caller solves).

use crate::plan::{Plan, Printer};
use crate::text::{doc, list, statement, str_lit};
use model_spec::{Compiled, Poly};
use std::fmt::Write;

pub(super) fn write(out: &mut String, c: &Compiled) {
    let model = &c.model;
    let outputs = &model.outputs;
    let _ = writeln!(out, "/// Number of outputs (`output` statements).\npub const NY: usize = {};", outputs.len());
    let names: Vec<String> = outputs.iter().map(|o| str_lit(&o.name)).collect();
    let units: Vec<String> = outputs.iter().map(|o| str_lit(&o.unit)).collect();
    out.push_str("/// Output names, in the order of the rows of the output matrices (see [`output`]).\n");
    list(out, "", "pub const OUTPUTS: [&str; NY] = ", &names, ";");
    out.push_str("/// Output units (SI).\n");
    list(out, "", "pub const OUTPUT_UNITS: [&str; NY] = ", &units, ";");
    out.push_str("/// Row of each output in the output matrices.\n#[allow(non_upper_case_globals)]\npub mod output {\n");
    for (k, o) in outputs.iter().enumerate() {
        let mut lines = o.doc.clone();
        lines.push(format!("Unit: `{}`.", o.unit));
        doc(out, "    ", &lines);
        let _ = writeln!(out, "    pub const {}: ::core::primitive::usize = {k};", o.name);
    }
    out.push_str("}\n\n");
    let pnames = model.symbol_labels();
    // (matrix, output, column module, column name, coefficient)
    let mut entries: Vec<(&str, &str, &str, &str, &Poly)> = Vec::new();
    for o in outputs {
        for (i, p) in &o.cq {
            entries.push(("cq", &o.name, "coord", &model.coords[*i].name, p));
        }
        for (i, p) in &o.cv {
            entries.push(("cv", &o.name, "coord", &model.coords[*i].name, p));
        }
        for (i, p) in &o.ca {
            entries.push(("ca", &o.name, "coord", &model.coords[*i].name, p));
        }
        for (j, p) in &o.d {
            entries.push(("d", &o.name, "input", &model.inputs[*j].name, p));
        }
    }
    let mut plan = Plan::new(&pnames, entries.iter().map(|e| e.4)).with_derived(model.params.len(), &model.derived);
    let writes: Vec<_> = entries
        .iter()
        .map(|&(m, o, module, col, p)| (format!("{m}[output::{o}][{module}::{col}]"), plan.entry(p, &format!("__{m}_{o}_{col}"))))
        .collect();
    let temps = plan.temps().to_vec();
    let access = |x: u32| format!("p.{}", pnames[x as usize]);
    let pr = Printer { param: &access, temps: &temps };
    out.push_str(
        "/// The output matrices of y = C_q q + C_v q̇ + C_a q̈ + D u (one row per output): every\n\
         /// entry, zeros first. C_a holds the `der(der(…))` terms; q̈ is that of the equations of\n\
         /// motion, M⁻¹(B0 u + B1 u̇ − C q̇ − K q). Call [`Params::validate`] first.\n\
         #[allow(non_snake_case, unused_variables, clippy::all)]\n\
         pub fn assemble_outputs(\n    p: &Params,\n    cq: &mut [[f64; N]; NY],\n    cv: &mut [[f64; N]; NY],\n    ca: &mut [[f64; N]; NY],\n    d: &mut [[f64; NU]; NY],\n) {\n    \
         *cq = [[0.0; N]; NY];\n    *cv = [[0.0; N]; NY];\n    *ca = [[0.0; N]; NY];\n    *d = [[0.0; NU]; NY];\n",
    );
    for (k, e) in plan.lets() {
        statement(out, "    ", &format!("let {}", temps[*k]), e, &pr, None);
    }
    for (lhs, e) in &writes {
        statement(out, "    ", lhs, e, &pr, None);
    }
    let _ = writeln!(out, "}}\n");
}
