//! Stage 7: the steady load. `assemble_load` writes the generalized load Q0 of the model's
//! `load` statements (gravity's first-order part, constant forces), whose static
//! deflection solves K q = Q0; zero for a model without loads.

use crate::plan::{Plan, Printer};
use crate::text::statement;
use model_spec::{Compiled, Poly};
use std::fmt::Write;

pub(super) fn write(out: &mut String, c: &Compiled) {
    let names = c.model.symbol_labels();
    let entries: Vec<(usize, &Poly)> = c.model.load.iter().enumerate().filter(|(_, p)| !p.is_zero()).collect();
    let mut plan = Plan::new(&names, entries.iter().map(|e| e.1)).with_derived(c.model.params.len(), &c.model.derived);
    let writes: Vec<_> = entries
        .iter()
        .map(|&(i, p)| {
            let coord = &c.model.coords[i].name;
            (format!("out[coord::{coord}]"), plan.entry(p, &format!("__q0_{coord}")))
        })
        .collect();
    let temps = plan.temps().to_vec();
    let access = |x: u32| format!("p.{}", names[x as usize]);
    let pr = Printer { param: &access, temps: &temps };
    out.push_str(
        "/// The steady generalized load Q0 of the model's `load` statements (a force per\n\
         /// translation, a moment per rotation), zero elsewhere: the static deflection under\n\
         /// it solves K q = Q0. Zero for a model without loads. Call [`Params::validate`] first.\n\
         #[allow(non_snake_case, unused_variables, clippy::all)]\n\
         pub fn assemble_load(p: &Params, out: &mut [f64; N]) {\n    *out = [0.0; N];\n",
    );
    for (k, e) in plan.lets() {
        statement(out, "    ", &format!("let {}", temps[*k]), e, &pr, None);
    }
    for (lhs, e) in &writes {
        statement(out, "    ", lhs, e, &pr, None);
    }
    let _ = writeln!(out, "}}\n");
}
