//! The kernel's source, written in named stages, in this order: constants and index
//! modules ([`consts`]), `Params` ([`params`]), the storage types and sparsity patterns
//! ([`storage`]), `ParamError` and `Params::validate` ([`validate`]), the assembly
//! functions ([`assemble`]), the exact parameter derivatives ([`sensitivity`]) and the
//! steady load ([`load`]).
//!
//! The kernel contract (../shared/DESIGN.md): no dependency, `no_std`, every entry
//! of M, C, K, B0, B1 written, no allocation, a named error for bad parameters.
//!
//! Hygiene: a model's names appear in the emitted code only as fields (`p.k1`,
//! `self.k1`), as constants inside the modules `coord` and `input` (which hold nothing
//! else), and inside string literals and comments; never as local variables or items
//! beside the kernel's own, so no model name can shadow or be shadowed by the kernel's
//! names (`out`, `N`, `Some`, …). The kernel's temporaries start with `__`, which no
//! model name may. Paths into `core` are absolute (`::core::…`), so the items also
//! expand correctly into a user's module through `include_model!`.

mod assemble;
mod consts;
mod friction;
mod load;
mod outputs;
mod params;
mod sensitivity;
mod storage;
mod validate;

pub(crate) use assemble::store_floor;

use model_spec::{Compiled, Matrix};
use std::fmt::Write;

/// What `Params::validate` accepts is the language's rule (model_spec), shared with the
/// run-time evaluator of the `eom` tool.
pub use model_spec::{MASS_PIVOT_RTOL, REQUIRE_RTOL};

/// Models with at most this many coordinates get the [`Layout::Dense`] kernel by default.
/// At 64 coordinates and as many inputs the dense `Matrices` is 164 KB, which
/// `assemble_values` and `Params::validate` of that layout keep on the stack.
pub const DENSE_MAX_COORDS: usize = 64;

/// Which assembly function holds the model's expressions; the other one is derived
/// from it by a loop over the sparsity patterns. Both layouts emit the same items.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// `assemble` writes `out.k[coord::a][coord::b] = …`: entries addressed by name,
    /// the fastest dense assembly, and a review diff that shows only touched entries.
    Dense,
    /// `assemble_values` writes `out.k[s] = …` in pattern order: no N² memory is touched,
    /// for models of hundreds or thousands of coordinates.
    Sparse,
}

impl Layout {
    /// [`Layout::Dense`] up to [`DENSE_MAX_COORDS`] coordinates, else [`Layout::Sparse`].
    pub fn for_model(c: &Compiled) -> Layout {
        if c.model.coords.len() <= DENSE_MAX_COORDS { Layout::Dense } else { Layout::Sparse }
    }
}

/// Counts of what the kernel computes, for the one-line summary of `cargo xtask gen`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Coordinates.
    pub coords: usize,
    /// Parameters.
    pub params: usize,
    /// Inputs.
    pub inputs: usize,
    /// Non-zero entries of M, C, K, B0, B1.
    pub nonzeros: [usize; 5],
    /// Arithmetic operations in the assembly.
    pub ops: usize,
}

/// The fixed loops between dense `Matrices` and pattern-ordered `Values`, one per matrix,
/// as the scatter and gather functions of both layouts write them: `to_dense` copies
/// `{values}.m[s]` to `{dense}.m[i][j]`, else the reverse.
fn pattern_loops(dense: &str, values: &str, to_dense: bool) -> String {
    let mut out = String::new();
    for (field, label) in [("m", "M"), ("c", "C"), ("k", "K"), ("b0", "B0"), ("b1", "B1")] {
        let (d, v) = (format!("{dense}.{field}[i][j]"), format!("{values}.{field}[s]"));
        let (lhs, rhs) = if to_dense { (d, v) } else { (v, d) };
        out.push_str(&format!("    for (s, &(i, j)) in {label}_PATTERN.iter().enumerate() {{\n        {lhs} = {rhs};\n    }}\n"));
    }
    out
}

/// One matrix of the system as the kernel stores it.
struct Mat<'a> {
    poly: &'a Matrix,
    /// Field of `Matrices` and `Values` (`k`).
    field: &'static str,
    /// Name in messages and constants (`K`).
    label: &'static str,
    /// Written as symmetric pairs?
    symmetric: bool,
    /// Path of the column index module: `coord` or `input`.
    col_mod: &'static str,
    /// Row names (coordinates).
    rows: Vec<&'a str>,
    /// Column names (coordinates or inputs).
    cols: Vec<&'a str>,
    /// (row, column) of each non-zero entry, row-major, both triangles.
    pattern: Vec<(usize, usize)>,
}

fn mat<'a>(
    poly: &'a Matrix,
    field: &'static str,
    label: &'static str,
    symmetric: bool,
    (rows, col_mod, cols): (&[&'a str], &'static str, &[&'a str]),
) -> Mat<'a> {
    let pattern = poly.nonzero_entries().map(|(ij, _)| ij).collect();
    Mat { poly, field, label, symmetric: symmetric && poly.is_symmetric(), col_mod, rows: rows.to_vec(), cols: cols.to_vec(), pattern }
}

fn matrices(c: &Compiled) -> [Mat<'_>; 5] {
    let sys = &c.system;
    let coords: Vec<&str> = c.model.coords.iter().map(|s| s.name.as_str()).collect();
    let inputs: Vec<&str> = c.model.inputs.iter().map(|s| s.name.as_str()).collect();
    [
        mat(&sys.m, "m", "M", true, (&coords, "coord", &coords)),
        mat(&sys.c, "c", "C", true, (&coords, "coord", &coords)),
        mat(&sys.k, "k", "K", true, (&coords, "coord", &coords)),
        mat(&sys.b0, "b0", "B0", false, (&coords, "input", &inputs)),
        mat(&sys.b1, "b1", "B1", false, (&coords, "input", &inputs)),
    ]
}

/// `mod __math` (model_spec's core-only `sqrt`, `sin`, `cos`, verbatim) when a derived
/// parameter needs one of them: `core` has no such functions, and the kernel stays `no_std`
/// and free of dependencies.
fn math_module(out: &mut String, c: &Compiled) {
    if c.model.derived.iter().all(|d| d.func == model_spec::DerivedFunc::Inv) {
        return;
    }
    verbatim_module(
        out,
        "Square root, sine and cosine in `core` arithmetic, for the derived parameters\n/// (the text of model_spec/src/math.rs).",
        "__math",
        model_spec::MATH_SOURCE,
    );
}

/// `mod NAME { SOURCE }` with `doc`, the source indented but otherwise verbatim: the
/// kernel carries model_spec's own code, so kernel and run time compute (and say) the same.
pub(super) fn verbatim_module(out: &mut String, doc: &str, name: &str, source: &str) {
    let _ = writeln!(out, "/// {doc}\n#[allow(dead_code, clippy::all)]\nmod {name} {{");
    for line in source.lines() {
        if line.is_empty() {
            out.push('\n');
        } else {
            let _ = writeln!(out, "    {line}");
        }
    }
    out.push_str("}\n");
}

/// The kernel items for a compiled model as Rust source, and their statistics.
pub fn kernel_source(c: &Compiled, layout: Layout) -> (String, Stats) {
    let mats = matrices(c);
    let mut out = String::with_capacity(64 * 1024);
    let assembly = assemble::write(c, &mats, layout);
    consts::write(&mut out, c, assembly.ops);
    params::write(&mut out, c);
    storage::write(&mut out, &mats);
    validate::write(&mut out, c, &mats);
    out.push_str(&assembly.text);
    out.push('\n');
    sensitivity::write(&mut out, c, &mats, layout);
    load::write(&mut out, c);
    outputs::write(&mut out, c);
    friction::write(&mut out, c);
    math_module(&mut out, c);
    let stats = Stats {
        coords: c.model.coords.len(),
        params: c.model.params.len(),
        inputs: c.model.inputs.len(),
        nonzeros: [0, 1, 2, 3, 4].map(|k| mats[k].pattern.len()),
        ops: assembly.ops,
    };
    (out, stats)
}
