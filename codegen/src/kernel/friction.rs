//! Stage 9: Coulomb friction. `NF`, `FRICTIONS` and `assemble_friction`, which writes each
//! element's magnitude F and the rows ∂Δ/∂q, ∂Δ/∂u of its sliding combination, so that a
//! caller forms the generalized force −F·sgn(Δ̇)·∂Δ/∂q (Δ̇ = ∂Δ/∂q·q̇ + ∂Δ/∂u·u̇), or the
//! equivalent damping of a describing function, in any language the kernel reaches.

use crate::plan::{Plan, Printer};
use crate::text::{list, statement, str_lit};
use model_spec::{Compiled, Poly};
use std::fmt::Write;

pub(super) fn write(out: &mut String, c: &Compiled) {
    let model = &c.model;
    let frictions: Vec<&model_spec::Element> = model.frictions().collect();
    let _ = writeln!(out, "/// Number of Coulomb friction elements (`friction` statements).\npub const NF: usize = {};", frictions.len());
    let labels: Vec<String> = model.friction_labels().iter().map(|l| str_lit(l)).collect();
    out.push_str("/// Each friction element's sliding combination Δ: the `let` it acts on, or Δ as written.\n");
    list(out, "", "pub const FRICTIONS: [&str; NF] = ", &labels, ";");
    let pnames = model.symbol_labels();
    // (target, coefficient)
    let mut entries: Vec<(String, &Poly)> = Vec::new();
    for (k, e) in frictions.iter().enumerate() {
        entries.push((format!("f[{k}]"), &e.coef));
        for (i, p) in &e.delta.coords {
            entries.push((format!("dq[{k}][coord::{}]", model.coords[*i].name), p));
        }
        for (j, p) in &e.delta.inputs {
            entries.push((format!("du[{k}][input::{}]", model.inputs[*j].name), p));
        }
    }
    let mut plan = Plan::new(&pnames, entries.iter().map(|e| e.1)).with_derived(model.params.len(), &model.derived);
    let writes: Vec<_> = entries.iter().enumerate().map(|(n, (lhs, p))| (lhs.clone(), plan.entry(p, &format!("__f{n}")))).collect();
    let temps = plan.temps().to_vec();
    let access = |x: u32| format!("p.{}", pnames[x as usize]);
    let pr = Printer { param: &access, temps: &temps };
    out.push_str(
        "/// The Coulomb friction elements: magnitude F (never negative for a valid set) and the\n\
         /// rows ∂Δ/∂q, ∂Δ/∂u of each sliding combination, in the order of [`FRICTIONS`]. The\n\
         /// generalized force of element k is −F[k]·sgn(Δ̇)·∂Δ/∂q with Δ̇ = dq[k]·q̇ + du[k]·u̇; while\n\
         /// Δ̇ = 0 it holds any force of magnitude up to F[k]. Call [`Params::validate`] first.\n\
         #[allow(non_snake_case, unused_variables, clippy::all)]\n\
         pub fn assemble_friction(p: &Params, f: &mut [f64; NF], dq: &mut [[f64; N]; NF], du: &mut [[f64; NU]; NF]) {\n    \
         *f = [0.0; NF];\n    *dq = [[0.0; N]; NF];\n    *du = [[0.0; NU]; NF];\n",
    );
    for (k, e) in plan.lets() {
        statement(out, "    ", &format!("let {}", temps[*k]), e, &pr, None);
    }
    for (lhs, e) in &writes {
        statement(out, "    ", lhs, e, &pr, None);
    }
    let _ = writeln!(out, "}}\n");
}
