//! What every stage of the kernel shares: the [`Layout`] (which assembly function holds
//! the expressions), the five matrices as the kernel stores them ([`Mat`]: field, label,
//! row and column names, sparsity pattern) and the loops between the dense and the
//! pattern-ordered storage.

use model_spec::{Compiled, Matrix};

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

/// The fixed loops between dense `Matrices` and pattern-ordered `Values`, one per matrix,
/// as the scatter and gather functions of both layouts write them: `to_dense` copies
/// `{values}.m[s]` to `{dense}.m[i][j]`, else the reverse.
pub(super) fn pattern_loops(dense: &str, values: &str, to_dense: bool) -> String {
    let mut out = String::new();
    for (field, label) in [("m", "M"), ("c", "C"), ("k", "K"), ("b0", "B0"), ("b1", "B1")] {
        let (d, v) = (format!("{dense}.{field}[i][j]"), format!("{values}.{field}[s]"));
        let (lhs, rhs) = if to_dense { (d, v) } else { (v, d) };
        out.push_str(&format!("    for (s, &(i, j)) in {label}_PATTERN.iter().enumerate() {{\n        {lhs} = {rhs};\n    }}\n"));
    }
    out
}

/// One matrix of the system as the kernel stores it.
pub(super) struct Mat<'a> {
    pub(super) poly: &'a Matrix,
    /// Field of `Matrices` and `Values` (`k`).
    pub(super) field: &'static str,
    /// Name in messages and constants (`K`).
    pub(super) label: &'static str,
    /// Written as symmetric pairs?
    pub(super) symmetric: bool,
    /// Path of the column index module: `coord` or `input`.
    pub(super) col_mod: &'static str,
    /// Row names (coordinates).
    pub(super) rows: Vec<&'a str>,
    /// Column names (coordinates or inputs).
    pub(super) cols: Vec<&'a str>,
    /// (row, column) of each non-zero entry, row-major, both triangles.
    pub(super) pattern: Vec<(usize, usize)>,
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

pub(super) fn matrices(c: &Compiled) -> [Mat<'_>; 5] {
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
