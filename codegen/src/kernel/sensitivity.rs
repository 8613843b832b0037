//! Stage 6: exact parameter sensitivities. The generator differentiates the exact
//! polynomials (model_spec's `Compiled::sensitivities`) and emits, for every parameter
//! that enters the matrices, one arm of a `match` that writes ∂/∂p of exactly the
//! entries depending on it. As with `assemble`, the [`Layout`] decides which of the two
//! entry points holds the arms: `assemble_derivative` (dense `Matrices`, entries by
//! name, so that adding an element changes only the lines of its entries) or
//! `assemble_derivative_values` (`Values`, by slot, no N² memory); the other one is a
//! fixed loop over the sparsity patterns. A caller that wants the Jacobian's non-zero
//! columns iterates the emitted `SENSITIVE_PARAMS`; every other derivative is zero.

use super::assemble::Target;
use super::shape::{Layout, Mat};
use crate::plan::{Plan, Printer};
use crate::text::{list, statement};
use model_spec::{Compiled, Poly};
use std::fmt::Write;

/// One arm: parameter index and its text.
struct Arm {
    param: usize,
    text: String,
    ops: usize,
}

pub(super) fn write(out: &mut String, c: &Compiled, mats: &[Mat<'_>; 5], layout: Layout) {
    let names = c.model.symbol_labels();
    let target = Target::new(mats, layout);
    let arms: Vec<Arm> = (0..c.model.params.len()).filter_map(|s| arm(c, mats, &target, &names, s)).collect();
    let ops: usize = arms.iter().map(|a| a.ops).sum();
    let _ = writeln!(
        out,
        "/// Number of parameters that enter M, C, K, B0 or B1: the non-zero columns of the\n\
         /// Jacobian of the matrices with respect to the parameters.\n\
         pub const NP_SENSITIVE: usize = {};",
        arms.len()
    );
    let idx: Vec<String> = arms.iter().map(|a| format!("{}", a.param)).collect();
    out.push_str("/// Indices (in [`Params::to_array`] order) of the parameters that enter the matrices;\n");
    out.push_str("/// [`assemble_derivative`] writes zeros for every other one.\n");
    list(out, "", "pub const SENSITIVE_PARAMS: [usize; NP_SENSITIVE] = ", &idx, ";\n");
    write_mass_params(out, c);
    let (holder, output, fill) = match layout {
        Layout::Dense => ("assemble_derivative", "Matrices", "dense [`Matrices`], entries by name"),
        Layout::Sparse => ("assemble_derivative_values", "Values", "the pattern order of [`Values`]"),
    };
    let _ = write!(
        out,
        "/// ∂M/∂p, ∂C/∂p, ∂K/∂p, ∂B0/∂p, ∂B1/∂p for the parameter of index `param` (in\n\
         /// [`Params::to_array`] order), differentiated exactly by the generator, into\n\
         /// {fill} (entries that do not depend on it are zero), without\n\
         /// allocating ({ops} arithmetic operations over all parameters). Returns `false`, and\n\
         /// writes zeros, for an index ≥ [`NP`]. Call [`Params::validate`] first.\n\
         #[allow(non_snake_case, unused_variables, clippy::all)]\n\
         pub fn {holder}(p: &Params, param: usize, out: &mut {output}) -> bool {{\n    *out = {output}::zeros();\n    match param {{\n"
    );
    for a in &arms {
        out.push_str(&a.text);
    }
    out.push_str("        _ => return param < NP,\n    }\n    true\n}\n\n");
    out.push_str(&match layout {
        Layout::Dense => gather(),
        Layout::Sparse => scatter(),
    });
}

/// `MASS_PARAMS`: the parameters M depends on (structurally: ∂M/∂p is not the zero
/// polynomial). A speed scan checks M once when the speed is not among them.
fn write_mass_params(out: &mut String, c: &Compiled) {
    let idx: Vec<String> = c.sensitivities.iter().enumerate().filter(|(_, d)| d.m.nonzeros() > 0).map(|(k, _)| k.to_string()).collect();
    let _ = writeln!(out, "/// Number of parameters that enter M.\npub const NP_MASS: usize = {};", idx.len());
    out.push_str("/// Indices (in [`Params::to_array`] order) of the parameters that enter M: M is the same\n");
    out.push_str("/// for every value of any other parameter (a speed scan checks it once).\n");
    list(out, "", "pub const MASS_PARAMS: [usize; NP_MASS] = ", &idx, ";\n");
}

/// `assemble_derivative_values` of the dense layout.
fn gather() -> String {
    format!(
        "/// [`assemble_derivative`] as the non-zero pattern of the matrices ([`Values`]; an\n\
         /// entry that does not depend on the parameter is a zero there): through a scratch\n\
         /// [`Matrices`] on the stack. Returns `false` for an index ≥ [`NP`].\n\
         #[allow(clippy::all)]\n\
         pub fn assemble_derivative_values(p: &Params, param: usize, out: &mut Values) -> bool {{\n    \
         let mut x = Matrices::zeros();\n    \
         let known = assemble_derivative(p, param, &mut x);\n{}    known\n}}\n",
        super::shape::pattern_loops("x", "out", false)
    )
}

/// `assemble_derivative` of the sparse layout.
fn scatter() -> String {
    format!(
        "/// [`assemble_derivative_values`] as dense [`Matrices`]: zeros, then the non-zero\n\
         /// pattern from a scratch [`Values`] on the stack. For a model this large, prefer\n\
         /// `assemble_derivative_values`. Returns `false` for an index ≥ [`NP`].\n\
         #[allow(clippy::all)]\n\
         pub fn assemble_derivative(p: &Params, param: usize, out: &mut Matrices) -> bool {{\n    \
         let mut v = Values::zeros();\n    \
         let known = assemble_derivative_values(p, param, &mut v);\n    \
         *out = Matrices::zeros();\n{}    known\n}}\n",
        super::shape::pattern_loops("out", "v", true)
    )
}

/// The arm of parameter `s`, or `None` when no entry depends on it.
fn arm(c: &Compiled, mats: &[Mat<'_>; 5], target: &Target<'_>, names: &[String], s: usize) -> Option<Arm> {
    let d = &c.sensitivities[s];
    let dm = d.matrices();
    // (matrix, slot, derivative) in pattern order.
    let entries: Vec<(usize, usize, &Poly)> = mats
        .iter()
        .enumerate()
        .flat_map(|(k, m)| m.pattern.iter().enumerate().map(move |(slot, &(i, j))| (k, slot, i, j)))
        .map(|(k, slot, i, j)| (k, slot, dm[k].get(i, j)))
        .filter(|(_, _, p)| !p.is_zero())
        .collect();
    if entries.is_empty() {
        return None;
    }
    let mut plan = Plan::new(names, entries.iter().map(|e| e.2)).with_derived(c.model.params.len(), &c.model.derived);
    let writes: Vec<_> = entries
        .iter()
        .map(|&(k, slot, p)| {
            let m = &mats[k];
            let (i, j) = m.pattern[slot];
            let e = plan.entry(p, &format!("__d_{}_{}_{}", m.field, m.rows[i], m.cols[j]));
            let (lhs, note) = target.at(k, i, j);
            (lhs, note.map(|n| format!("∂{n}")), e)
        })
        .collect();
    let temps = plan.temps().to_vec();
    let access = |x: u32| format!("p.{}", names[x as usize]);
    let pr = Printer { param: &access, temps: &temps };
    let mut text = format!("        {s} => {{\n            // ∂/∂{}\n", crate::text::comment_text(&names[s]));
    let mut ops = 0;
    for (k, e) in plan.lets() {
        ops += e.ops();
        statement(&mut text, "            ", &format!("let {}", temps[*k]), e, &pr, None);
    }
    for (lhs, note, e) in &writes {
        ops += e.ops();
        statement(&mut text, "            ", lhs, e, &pr, note.as_deref());
    }
    text.push_str("        }\n");
    Some(Arm { param: s, text, ops })
}
