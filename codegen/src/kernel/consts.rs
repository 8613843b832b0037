//! Stage 1: the model's constants (names, units, sizes, tolerances), the `Kernel` marker
//! and the index modules `coord` and `input`, through which every entry is addressed by
//! name (`out.k[coord::z_f][coord::z_f]`) rather than by position along `COORDS`.

use crate::text::{doc, list, str_lit};
use model_spec::{Compiled, Symbol};
use model_spec::{MASS_PIVOT_RTOL, REQUIRE_RTOL};
use std::fmt::Write;

const DERIVES: &str = "#[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq, ::core::cmp::Eq, ::core::default::Default)]";

pub(super) fn write(out: &mut String, c: &Compiled, ops: usize) {
    let model = &c.model;
    let float = |x: f64| proc_macro2::Literal::f64_unsuffixed(x).to_string();
    let _ = writeln!(out, "/// Model name.\npub const MODEL: &str = {};", str_lit(&model.name));
    let _ = writeln!(out, "/// Number of generalized coordinates.\npub const N: usize = {};", model.coords.len());
    let _ = writeln!(out, "/// Number of inputs.\npub const NU: usize = {};", model.inputs.len());
    let _ = writeln!(out, "/// Number of parameters.\npub const NP: usize = {};", model.params.len());
    let strs = |out: &mut String, doc_line: &str, name: &str, len: &str, items: Vec<String>| {
        let _ = writeln!(out, "/// {doc_line}");
        list(out, "", &format!("pub const {name}: [&str; {len}] = "), &items, ";");
    };
    let names = |s: &[Symbol]| s.iter().map(|x| str_lit(&x.name)).collect::<Vec<_>>();
    let units = |s: &[Symbol]| s.iter().map(|x| str_lit(&x.unit)).collect::<Vec<_>>();
    strs(out, "Coordinate names, in the order of the rows and columns of M, C, K (see [`coord`]).", "COORDS", "N", names(&model.coords));
    strs(out, "Coordinate units.", "COORD_UNITS", "N", units(&model.coords));
    strs(out, "Input names, in the order of the columns of B0, B1 (see [`input`]).", "INPUTS", "NU", names(&model.inputs));
    strs(out, "Input units.", "INPUT_UNITS", "NU", units(&model.inputs));
    strs(out, "Parameter names, in the order of [`Params::to_array`].", "PARAMS", "NP", names(&model.params));
    strs(out, "Parameter units.", "PARAM_UNITS", "NP", units(&model.params));
    let docs = model.params.iter().map(|s| str_lit(&s.doc.join(" "))).collect();
    strs(out, "Parameter documentation.", "PARAM_DOCS", "NP", docs);
    let _ = writeln!(out, "/// Arithmetic operations performed by one assembly ([`assemble`] or [`assemble_values`]).");
    let _ = writeln!(out, "pub const ASSEMBLE_OPS: usize = {ops};");
    let _ = writeln!(out, "/// Relative tolerance of the parameter relations checked by [`Params::validate`].");
    let _ = writeln!(out, "pub const REQUIRE_RTOL: f64 = {};", float(REQUIRE_RTOL));
    let _ = writeln!(out, "/// Smallest LDLᵀ pivot of M, relative to its diagonal entry, that [`Params::validate`] accepts.");
    let _ = writeln!(out, "pub const MASS_PIVOT_RTOL: f64 = {};\n", float(MASS_PIVOT_RTOL));
    out.push_str("/// Marker type of this model (the `kernels::Model` trait is implemented on it).\n");
    if !model.doc.is_empty() {
        out.push_str("///\n");
        doc(out, "", &model.doc);
    }
    let _ = writeln!(out, "{DERIVES}\npub struct Kernel;\n");
    index_module(out, "coord", "Row and column of each coordinate in M, C, K (its row in B0, B1).", &model.coords);
    index_module(out, "input", "Column of each input in B0, B1.", &model.inputs);
}

/// `pub mod coord { pub const z_f: usize = 10; … }`: the module holds only the model's
/// names, so none of them can clash with an item of the kernel or of `core`.
fn index_module(out: &mut String, name: &str, what: &str, symbols: &[Symbol]) {
    let _ = writeln!(out, "/// {what}\n#[allow(non_upper_case_globals)]\npub mod {name} {{");
    for (k, s) in symbols.iter().enumerate() {
        let mut lines = s.doc.clone();
        lines.push(format!("Unit: `{}`.", s.unit));
        doc(out, "    ", &lines);
        let _ = writeln!(out, "    pub const {}: ::core::primitive::usize = {k};", s.name);
    }
    out.push_str("}\n\n");
}
