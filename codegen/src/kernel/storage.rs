//! Stage 4: where the kernel writes. `Matrices` holds M, C, K, B0, B1 dense; `Values`
//! holds only their non-zero entries, each matrix in the order of its `*_PATTERN`
//! (row-major (row, column) pairs, both triangles), ready for a sparse solver's
//! triplet or CSR input.

use super::shape::Mat;
use crate::text::list;
use std::fmt::Write;

const DERIVES: &str = "#[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]";

const MATRICES: &str = r#"/// M, C, K (N×N) and B0, B1 (N×NU) of  M q̈ + C q̇ + K q = B0 u + B1 u̇.
#[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
pub struct Matrices {
    /// Mass matrix.
    pub m: [[f64; N]; N],
    /// Damping matrix.
    pub c: [[f64; N]; N],
    /// Stiffness matrix.
    pub k: [[f64; N]; N],
    /// Input matrix of u.
    pub b0: [[f64; NU]; N],
    /// Input matrix of u̇.
    pub b1: [[f64; NU]; N],
}

impl Matrices {
    /// All zeros.
    pub const fn zeros() -> Matrices {
        Matrices { m: [[0.0; N]; N], c: [[0.0; N]; N], k: [[0.0; N]; N], b0: [[0.0; NU]; N], b1: [[0.0; NU]; N] }
    }
}

impl ::core::default::Default for Matrices {
    fn default() -> Matrices {
        Matrices::zeros()
    }
}

"#;

pub(super) fn write(out: &mut String, mats: &[Mat<'_>; 5]) {
    out.push_str(MATRICES);
    for m in mats {
        patterns(out, m);
    }
    out.push_str("/// The non-zero entries of M, C, K, B0, B1, each matrix in the order of its pattern:\n");
    out.push_str("/// `m[s]` is M at [`M_PATTERN`]`[s]`, and so on. A model of thousands of coordinates\n");
    out.push_str("/// is assembled into these ([`assemble_values`]) without touching N² memory.\n");
    let _ = writeln!(out, "{DERIVES}\npub struct Values {{");
    for m in mats {
        let _ = writeln!(out, "    /// Non-zero entries of {}.\n    pub {}: [f64; NNZ_{}],", m.label, m.field, m.label);
    }
    out.push_str("}\n\nimpl Values {\n    /// All zeros.\n    pub const fn zeros() -> Values {\n        Values {\n");
    for m in mats {
        let _ = writeln!(out, "            {}: [0.0; NNZ_{}],", m.field, m.label);
    }
    out.push_str("        }\n    }\n}\n\nimpl ::core::default::Default for Values {\n    fn default() -> Values {\n        Values::zeros()\n    }\n}\n\n");
}

/// `NNZ_K` and `K_PATTERN`, one `(coord::a, coord::b)` pair per line, so that a new
/// entry adds one line to a review diff.
fn patterns(out: &mut String, m: &Mat<'_>) {
    let (label, rows) = (m.label, "coord");
    let both = if m.col_mod == "coord" { " (both triangles)" } else { "" };
    let _ = writeln!(out, "/// Number of non-zero entries of {label}{both}.\npub const NNZ_{label}: usize = {};", m.pattern.len());
    let pairs: Vec<String> = m.pattern.iter().map(|&(i, j)| format!("({rows}::{}, {}::{})", m.rows[i], m.col_mod, m.cols[j])).collect();
    let _ = writeln!(out, "/// (row, column) of each entry of `Values::{}`, row-major.", m.field);
    list(out, "", &format!("pub const {label}_PATTERN: [(usize, usize); NNZ_{label}] = "), &pairs, ";\n");
}
