//! Stage 3: `ParamError` and `Params::validate`: finite values, non-zero divisors, the
//! model's `require` relations, finite assembled entries, and M positive definite by an
//! LDLᵀ factorisation over M's fill pattern, which the generator computes (so validating
//! a model of thousands of coordinates touches no N² memory either).

use super::shape::Mat;
use crate::plan::{Expr, Plan, Printer};
use crate::text::statement;
use crate::text::str_lit;
use model_spec::Compiled;
use std::fmt::Write;

const PARAM_ERROR: &str = r#"/// Why a parameter set was rejected.
#[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
pub enum ParamError {
    /// A value is NaN or infinite.
    NotFinite { name: &'static str, value: f64 },
    /// A parameter that divides terms of the equations is zero.
    ZeroDivisor { name: &'static str },
    /// A `require` relation of the model does not hold.
    Violated { relation: &'static str, lhs: f64, rhs: f64 },
    /// An entry of the assembled matrices overflowed (the values are too large).
    NotFiniteEntry { matrix: &'static str, row: &'static str, col: &'static str },
    /// The mass matrix is not positive definite; the LDLᵀ factorisation failed at `coordinate`.
    MassNotPositiveDefinite { coordinate: &'static str, pivot: f64 },
    /// A derived parameter (`sqrt`, `sin`, `cos` of parameters, `inv` of a sum) is not
    /// finite: a root of a negative, a reciprocal of zero, an angle beyond ±1e6 rad, or
    /// an overflow (`__domain::reason` says which the value shows).
    OutOfDomain { derived: &'static str, value: f64 },
    /// A Coulomb friction magnitude is negative (or NaN): friction opposes sliding by itself.
    NegativeFriction { friction: &'static str, value: f64 },
}

impl ::core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
        match self {
            ParamError::NotFinite { name, value } => ::core::write!(f, "parameter `{}` is not finite ({})", name, value),
            ParamError::ZeroDivisor { name } => {
                ::core::write!(f, "parameter `{}` divides terms of the equations and must not be zero", name)
            }
            ParamError::Violated { relation, lhs, rhs } => {
                ::core::write!(f, "relation `{}` does not hold: {} vs {}", relation, lhs, rhs)
            }
            ParamError::NotFiniteEntry { matrix, row, col } => {
                ::core::write!(f, "{}[{}, {}] is not finite for these values (overflow)", matrix, row, col)
            }
            ParamError::MassNotPositiveDefinite { coordinate, pivot } => ::core::write!(
                f,
                "the mass matrix is not positive definite: its LDLT pivot at `{}` is {}; check the masses and inertias acting on it",
                coordinate,
                pivot
            ),
            ParamError::OutOfDomain { derived, value } => ::core::write!(
                f,
                "`{}` is {} for these values: {}",
                derived,
                value,
                __domain::reason(derived, *value)
            ),
            ParamError::NegativeFriction { friction, value } => ::core::write!(
                f,
                "the friction on `{}` has magnitude {}: a Coulomb friction force is never negative",
                friction,
                value
            ),
        }
    }
}

"#;

const CLOSE_FN: &str = r#"/// |a − b| ≤ REQUIRE_RTOL·max(|a|, |b|), written without `f64::abs` (std-only before Rust 1.85 in core).
fn __close(a: f64, b: f64) -> bool {
    let d = if a > b { a - b } else { b - a };
    let s = if a < 0.0 { -a } else { a };
    let t = if b < 0.0 { -b } else { b };
    d <= REQUIRE_RTOL * if s > t { s } else { t }
}

"#;

/// The factorisation runs row by row ("up-looking"): L[k][j] = (M[k][j] − Σ L[k][l]·L[j][l]·D[l]) / D[j]
/// over the columns l the two rows share, then D[k] = M[k][k] − Σ L[k][j]²·D[j]. Its sums
/// are those of the dense factorisation in the same order, without its products by
/// structural zeros, so its verdict is the dense one.
const CHECK_VALUES: &str = r#"/// Every assembled value finite, and M positive definite by an LDLᵀ factorisation without
/// square roots (which `core` lacks), over the fill pattern of M (`__L_ROWS`).
#[allow(clippy::all)]
fn __check_values(v: &Values) -> ::core::result::Result<(), ParamError> {
    let blocks: [(&'static str, &[f64], &[(usize, usize)], &[&'static str]); 5] = [
        ("M", &v.m, &M_PATTERN, &COORDS),
        ("C", &v.c, &C_PATTERN, &COORDS),
        ("K", &v.k, &K_PATTERN, &COORDS),
        ("B0", &v.b0, &B0_PATTERN, &INPUTS),
        ("B1", &v.b1, &B1_PATTERN, &INPUTS),
    ];
    for (matrix, values, pattern, cols) in blocks {
        for (x, &(i, j)) in values.iter().zip(pattern.iter()) {
            if !x.is_finite() {
                return ::core::result::Result::Err(ParamError::NotFiniteEntry { matrix, row: COORDS[i], col: cols[j] });
            }
        }
    }
    // M[i][j] from the values (M_PATTERN is sorted), zero outside the pattern.
    let m_at = |i: usize, j: usize| match M_PATTERN.binary_search(&(i, j)) {
        ::core::result::Result::Ok(s) => v.m[s],
        ::core::result::Result::Err(_) => 0.0,
    };
    // Row k of L is l[start[k]..start[k + 1]], its columns __L_ROWS[k].
    let mut start = [0usize; N + 1];
    for k in 0..N {
        start[k + 1] = start[k] + __L_ROWS[k].len();
    }
    let mut l = [0.0f64; __NNZ_L];
    let mut d = [0.0f64; N];
    for k in 0..N {
        let row = __L_ROWS[k];
        for (a_end, &j) in row.iter().enumerate() {
            let mut x = m_at(k, j);
            let (mut a, mut b) = (0, 0);
            while a < a_end && b < __L_ROWS[j].len() {
                let (ca, cb) = (row[a], __L_ROWS[j][b]);
                if ca == cb {
                    x -= l[start[k] + a] * l[start[j] + b] * d[ca];
                    a += 1;
                    b += 1;
                } else if ca < cb {
                    a += 1;
                } else {
                    b += 1;
                }
            }
            l[start[k] + a_end] = x / d[j];
        }
        let diag = m_at(k, k);
        let mut dk = diag;
        for (a, &j) in row.iter().enumerate() {
            dk -= l[start[k] + a] * l[start[k] + a] * d[j];
        }
        let scale = if diag < 0.0 { -diag } else { diag };
        if !(dk > MASS_PIVOT_RTOL * scale) {
            return ::core::result::Result::Err(ParamError::MassNotPositiveDefinite { coordinate: COORDS[k], pivot: dk });
        }
        d[k] = dk;
    }
    ::core::result::Result::Ok(())
}

"#;

pub(super) fn write(out: &mut String, c: &Compiled, mats: &[Mat<'_>; 5]) {
    out.push_str(PARAM_ERROR);
    crate::text::verbatim_module(
        out,
        "Why a derived parameter is not finite (the text of model_spec/src/domain.rs).",
        "__domain",
        model_spec::DOMAIN_SOURCE,
    );
    out.push('\n');
    if !c.model.requires.is_empty() {
        out.push_str(CLOSE_FN);
    }
    fill_pattern(out, &mats[0]);
    out.push_str(CHECK_VALUES);
    validate_fn(out, c);
}

fn validate_fn(out: &mut String, c: &Compiled) {
    let model = &c.model;
    out.push_str("impl Params {\n");
    out.push_str("    /// Rejects non-finite values, zero divisors, violated relations, values for\n");
    out.push_str("    /// which an entry of the matrices overflows, and a mass matrix that is not\n");
    out.push_str("    /// positive definite. Assembles into a scratch [`Values`] on the stack.\n");
    out.push_str("    #[allow(non_snake_case, clippy::all)]\n");
    out.push_str("    pub fn validate(&self) -> ::core::result::Result<(), ParamError> {\n");
    for s in &model.params {
        let _ = writeln!(
            out,
            "        if !self.{f}.is_finite() {{\n            return ::core::result::Result::Err(ParamError::NotFinite {{ name: {n}, value: self.{f} }});\n        }}",
            f = s.name,
            n = str_lit(&s.name)
        );
    }
    let np = model.params.len();
    // Derived parameters, every one, in order (an argument's own are checked before it).
    let labels = model.symbol_labels();
    let mut plan = Plan::new(&labels, []).with_derived(np, &model.derived);
    let derived: Vec<Expr> = (0..model.derived.len()).map(|i| plan.symbol((np + i) as u32)).collect();
    let relations: Vec<(Expr, Expr)> = model.requires.iter().map(|r| (plan.entry(&r.lhs, "__lhs"), plan.entry(&r.rhs, "__rhs"))).collect();
    // Friction magnitudes that parameters can make negative (a constant one is checked by the front end).
    let labels_f = model.friction_labels();
    let frictions: Vec<(&String, Expr)> = model
        .frictions()
        .zip(&labels_f)
        .filter(|(e, _)| e.coef.as_constant().is_none())
        .map(|(e, l)| (l, plan.entry(&e.coef, "__friction")))
        .collect();
    let temps = plan.temps().to_vec();
    let access = |s: u32| format!("self.{}", model.params[s as usize].name);
    let pr = Printer { param: &access, temps: &temps };
    for (k, e) in plan.lets() {
        statement(out, "        ", &format!("let {}", temps[*k]), e, &pr, None);
    }
    for (d, e) in model.derived.iter().zip(&derived) {
        let _ = writeln!(
            out,
            "        if !{v}.is_finite() {{\n            return ::core::result::Result::Err(ParamError::OutOfDomain {{ derived: {n}, value: {v} }});\n        }}",
            v = e.text(&pr),
            n = str_lit(&d.name)
        );
    }
    let names = model.symbol_names();
    for i in c.divisors() {
        let v = if i < np { format!("self.{}", names[i]) } else { derived[i - np].text(&pr) };
        let _ = writeln!(
            out,
            "        if {v} == 0.0 {{\n            return ::core::result::Result::Err(ParamError::ZeroDivisor {{ name: {n} }});\n        }}",
            n = str_lit(&names[i])
        );
    }
    for (r, (lhs, rhs)) in model.requires.iter().zip(&relations) {
        let (lhs, rhs) = (lhs.text(&pr), rhs.text(&pr));
        let _ = writeln!(out, "        let (lhs, rhs) = ({lhs}, {rhs});");
        let _ = writeln!(
            out,
            "        if !__close(lhs, rhs) {{\n            return ::core::result::Result::Err(ParamError::Violated {{ relation: {}, lhs, rhs }});\n        }}",
            str_lit(&r.text)
        );
    }
    for (label, e) in &frictions {
        let _ = writeln!(
            out,
            "        if !({v} >= 0.0) {{\n            return ::core::result::Result::Err(ParamError::NegativeFriction {{ friction: {n}, value: {v} }});\n        }}",
            v = e.text(&pr),
            n = str_lit(label)
        );
    }
    out.push_str("        let mut x = Values::zeros();\n        assemble_values(self, &mut x);\n        __check_values(&x)\n    }\n}\n\n");
}

/// The rows of L in M = L D Lᵀ: for each row k, the columns j < k where L[k][j] can be
/// non-zero (M's own entries and the fill), ascending. Elimination tree and row
/// reaches as in Davis, *Direct Methods for Sparse Linear Systems* (2006), §4.1: linear
/// in the entries of L.
fn l_rows(n: usize, pattern: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut lower: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(i, j) in pattern {
        if j < i {
            lower[i].push(j);
        }
    }
    const NONE: usize = usize::MAX;
    let (mut parent, mut ancestor) = (vec![NONE; n], vec![NONE; n]);
    for (k, row) in lower.iter().enumerate() {
        for &start in row {
            let mut i = start;
            while i != NONE && i < k {
                let next = ancestor[i];
                ancestor[i] = k;
                if next == NONE {
                    parent[i] = k;
                }
                i = next;
            }
        }
    }
    let mut mark = vec![NONE; n];
    (0..n)
        .map(|k| {
            mark[k] = k;
            let mut row = Vec::new();
            for &start in &lower[k] {
                let mut i = start;
                while mark[i] != k {
                    row.push(i);
                    mark[i] = k;
                    i = parent[i];
                }
            }
            row.sort_unstable();
            row
        })
        .collect()
}

/// `__NNZ_L` and `__L_ROWS`, one row of L per line (named by its coordinate), so that
/// a change of M's structure changes the lines of the rows it changes.
fn fill_pattern(out: &mut String, m: &Mat<'_>) {
    let rows = l_rows(m.poly.rows(), &m.pattern);
    let nnz: usize = rows.iter().map(Vec::len).sum();
    out.push_str("/// Entries of L in M = L D Lᵀ (M's lower triangle and its fill).\n");
    let _ = writeln!(out, "const __NNZ_L: usize = {nnz};");
    out.push_str("/// The columns of each row of L, ascending (M's own entries and the fill).\n");
    let _ = writeln!(out, "const __L_ROWS: [&[usize]; N] = [");
    for (k, row) in rows.iter().enumerate() {
        let cols: Vec<String> = row.iter().map(usize::to_string).collect();
        let _ = writeln!(out, "    &[{}], // {}", cols.join(", "), crate::text::comment_text(m.rows[k]));
    }
    out.push_str("];\n\n");
}

#[cfg(test)]
mod tests {
    use super::l_rows;

    /// The fill by dense symbolic elimination: L[k][j] can be non-zero when M[k][j] is,
    /// or when rows k and j of L share a column l < j.
    fn dense_fill(n: usize, pattern: &[(usize, usize)]) -> Vec<Vec<usize>> {
        let mut nz = vec![vec![false; n]; n];
        for &(i, j) in pattern {
            nz[i][j] = true;
        }
        for k in 0..n {
            for j in 0..k {
                nz[k][j] = nz[k][j] || (0..j).any(|l| nz[k][l] && nz[j][l]);
            }
        }
        (0..n).map(|k| (0..k).filter(|&j| nz[k][j]).collect()).collect()
    }

    #[test]
    fn fill_equals_dense_symbolic_elimination() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for case in 0..300 {
            let n = 1 + case % 23;
            let density = 1 + next() % 4;
            let mut pattern = Vec::new();
            for i in 0..n {
                pattern.push((i, i));
                for j in 0..i {
                    if next() % 10 < density {
                        pattern.extend([(i, j), (j, i)]);
                    }
                }
            }
            pattern.sort_unstable();
            assert_eq!(l_rows(n, &pattern), dense_fill(n, &pattern), "case {case}: {pattern:?}");
        }
        // An arrow pointing up fills everything; pointing down, nothing.
        let up: Vec<(usize, usize)> = (0..5).flat_map(|i| [(i, 0), (0, i), (i, i)]).collect();
        assert_eq!(l_rows(5, &up)[4], vec![0, 1, 2, 3]);
        let down: Vec<(usize, usize)> = (0..5).flat_map(|i| [(i, 4), (4, i), (i, i)]).collect();
        assert_eq!(l_rows(5, &down)[3], Vec::<usize>::new());
        assert_eq!(l_rows(5, &down)[4], vec![0, 1, 2, 3]);
    }
}
