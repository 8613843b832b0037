//! Stage 2: `Params`, one `f64` field per model parameter, with conversion to and from
//! arrays in `PARAMS` order and access by name.

use crate::text::{doc, list, str_lit};
use model_spec::Compiled;
use std::fmt::Write;

pub(super) fn write(out: &mut String, c: &Compiled) {
    let params = &c.model.params;
    out.push_str("/// Parameter values, SI units.\n");
    out.push_str(
        "#[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq, ::core::default::Default)]\n",
    );
    out.push_str("#[allow(non_snake_case)]\npub struct Params {\n");
    for s in params {
        let mut lines = s.doc.clone();
        lines.push(format!("Unit: `{}`.", s.unit));
        doc(out, "    ", &lines);
        let _ = writeln!(out, "    pub {}: f64,", s.name);
    }
    out.push_str("}\n\nimpl Params {\n");
    out.push_str("    /// Values in the order of [`PARAMS`].\n    pub fn to_array(&self) -> [f64; NP] {\n");
    let fields: Vec<String> = params.iter().map(|s| format!("self.{}", s.name)).collect();
    list(out, "        ", "", &fields, "");
    out.push_str("    }\n\n");
    out.push_str("    /// From values in the order of [`PARAMS`]; `None` unless exactly [`NP`] are given.\n");
    out.push_str("    pub fn from_slice(v: &[f64]) -> ::core::option::Option<Params> {\n");
    out.push_str("        if v.len() != NP {\n            return ::core::option::Option::None;\n        }\n");
    out.push_str("        ::core::option::Option::Some(Params {\n");
    for (k, s) in params.iter().enumerate() {
        let _ = writeln!(out, "            {}: v[{k}],", s.name);
    }
    out.push_str("        })\n    }\n\n");
    out.push_str("    /// The value of a parameter by name.\n");
    out.push_str("    pub fn get(&self, name: &str) -> ::core::option::Option<f64> {\n        match name {\n");
    for s in params {
        let _ = writeln!(out, "            {} => ::core::option::Option::Some(self.{}),", str_lit(&s.name), s.name);
    }
    out.push_str("            _ => ::core::option::Option::None,\n        }\n    }\n\n");
    out.push_str("    /// Sets a parameter by name; `false` if there is no such parameter.\n");
    out.push_str("    pub fn set(&mut self, name: &str, value: f64) -> bool {\n        match name {\n");
    for s in params {
        let _ = writeln!(
            out,
            "            {} => {{\n                self.{} = value;\n                true\n            }}",
            str_lit(&s.name),
            s.name
        );
    }
    out.push_str("            _ => false,\n        }\n    }\n}\n\n");
}
