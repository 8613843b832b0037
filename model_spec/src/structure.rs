//! Properties of the derived system that no single element shows: a mass matrix that is
//! singular, or negative on its diagonal, for every parameter value.
//!
//! Singularity is decided exactly by evaluating M at random points modulo the prime
//! p = 2⁶¹ − 1 and eliminating there (sparse, so a 2,000-coordinate chain costs what its
//! band costs). If M is non-singular for some parameter values, its determinant is a
//! non-zero Laurent polynomial, and a random point is a root of it modulo p with
//! probability below deg/p (Schwartz–Zippel): full rank at one point proves generic full
//! rank, and rank deficiency at two independent points is reported as structural. The
//! points come from a fixed seed, so the verdict is a pure function of the model.

use crate::derive::System;
use crate::diag::Diagnostic;
use crate::elab::{ElementKind, Model};
use crate::poly::Poly;
use crate::rational::Rational;
use std::collections::{BTreeMap, BTreeSet};

/// The modulus, 2⁶¹ − 1 (prime).
const P: u64 = (1 << 61) - 1;

fn mul(a: u64, b: u64) -> u64 {
    ((u128::from(a) * u128::from(b)) % u128::from(P)) as u64
}

fn sub(a: u64, b: u64) -> u64 {
    if a >= b { a - b } else { a + P - b }
}

fn pow(mut b: u64, mut e: u64) -> u64 {
    let mut acc = 1;
    while e > 0 {
        if e & 1 == 1 {
            acc = mul(acc, b);
        }
        b = mul(b, b);
        e >>= 1;
    }
    acc
}

/// Inverse by Fermat; `None` for zero.
fn inv(a: u64) -> Option<u64> {
    (a != 0).then(|| pow(a, P - 2))
}

fn int_mod(n: i128) -> u64 {
    n.rem_euclid(i128::from(P)) as u64
}

fn rational_mod(q: Rational) -> Option<u64> {
    Some(mul(int_mod(q.numer()), inv(int_mod(q.denom()))?))
}

/// `p` at the point `vals` (indexed by symbol); `None` if a denominator vanishes mod P.
fn eval_mod(p: &Poly, vals: &[u64]) -> Option<u64> {
    let mut sum = 0u64;
    for (m, q) in p.terms() {
        let mut t = rational_mod(q)?;
        for &(s, e) in m.factors() {
            let v = vals[s as usize];
            let v = if e < 0 { inv(v)? } else { v };
            t = mul(t, pow(v, u64::from(e.unsigned_abs())));
        }
        sum = (sum + t) % P;
    }
    Some(sum)
}

/// A deterministic point with every coordinate in 1..P (splitmix64 from `seed`).
fn point(n: usize, seed: u64) -> Vec<u64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            1 + (z ^ (z >> 31)) % (P - 1)
        })
        .collect()
}

/// Coordinates that take part in a null vector of the sparse matrix `rows` (n columns);
/// empty when it has full rank. Gaussian elimination column by column, pivoting on the
/// shortest row, then back substitution for up to eight null vectors.
fn null_support(mut rows: Vec<BTreeMap<usize, u64>>, n: usize) -> Vec<usize> {
    let mut col_rows: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
    for (r, row) in rows.iter().enumerate() {
        for &c in row.keys() {
            col_rows[c].insert(r);
        }
    }
    let mut used = vec![false; rows.len()];
    let mut order: Vec<(usize, usize)> = Vec::new();
    let mut free = Vec::new();
    for c in 0..n {
        let Some(pr) = col_rows[c].iter().copied().filter(|&r| !used[r]).min_by_key(|&r| (rows[r].len(), r)) else {
            free.push(c);
            continue;
        };
        used[pr] = true;
        order.push((c, pr));
        let prow = rows[pr].clone();
        let Some(pinv) = prow.get(&c).copied().and_then(inv) else { continue };
        let targets: Vec<usize> = col_rows[c].iter().copied().filter(|&r| r != pr && !used[r]).collect();
        for r in targets {
            let f = mul(rows[r].get(&c).copied().unwrap_or(0), pinv);
            for (&j, &v) in &prow {
                let e = sub(rows[r].get(&j).copied().unwrap_or(0), mul(f, v));
                if e == 0 {
                    rows[r].remove(&j);
                    col_rows[j].remove(&r);
                } else {
                    rows[r].insert(j, e);
                    col_rows[j].insert(r);
                }
            }
        }
    }
    let mut support = BTreeSet::new();
    for &f in free.iter().take(8) {
        let mut x = vec![0u64; n];
        x[f] = 1;
        for &(c, pr) in order.iter().rev() {
            let row = &rows[pr];
            let s = row.iter().filter(|(j, _)| **j != c).fold(0, |acc, (&j, &v)| (acc + mul(v, x[j])) % P);
            x[c] = mul(sub(0, s), inv(row[&c]).unwrap_or(0));
        }
        support.extend((0..n).filter(|&j| x[j] != 0));
    }
    support.into_iter().collect()
}

/// The coordinates in a null vector of M at a random point, or `None` if M has full
/// rank there (or the point hit a vanishing denominator).
fn singular_at(sys: &System, params: usize, seed: u64) -> Option<Vec<usize>> {
    let vals = point(params, seed);
    let n = sys.m.rows();
    let mut rows = vec![BTreeMap::new(); n];
    for ((i, j), e) in sys.m.nonzero_entries() {
        let v = eval_mod(e, &vals)?;
        if v != 0 {
            rows[i].insert(j, v);
        }
    }
    let support = null_support(rows, n);
    (!support.is_empty()).then_some(support)
}

/// Errors for a mass matrix that cannot be positive definite for any parameter values.
pub fn check(model: &Model, sys: &System) -> Vec<Diagnostic> {
    // Derived parameters take independent random values: an identity between them
    // (sin² + cos² = 1) is not used, so only a singularity of every value is reported.
    let symbols = model.params.len() + model.derived.len();
    let mut diags = negative_diagonal(model, sys);
    if diags.is_empty()
        && let Some(support) = singular_at(sys, symbols, 0x5eed_0001)
        && singular_at(sys, symbols, 0x5eed_0002).is_some()
    {
        diags.push(singular(model, sys, &support));
    }
    diags
}

/// A diagonal entry M[i, i] whose every term is negative: negative for positive parameters
/// (a term with an odd power of a sine, cosine or reciprocal of a sum has no known sign).
fn negative_diagonal(model: &Model, sys: &System) -> Vec<Diagnostic> {
    let names = model.symbol_names();
    let np = model.params.len();
    let signed =
        |s: u32, e: i32| (s as usize) < np || e % 2 == 0 || model.derived[s as usize - np].func == crate::derived::DerivedFunc::Sqrt;
    (0..sys.m.rows())
        .filter(|&i| {
            let e = sys.m.get(i, i);
            !e.is_zero() && e.terms().all(|(m, q)| q.is_negative() && m.factors().iter().all(|&(s, e)| signed(s, e)))
        })
        .map(|i| {
            let c = &model.coords[i];
            let mut d = Diagnostic::error(
                c.span,
                format!(
                    "the mass matrix entry M[{0}, {0}] = {1} is negative for positive parameters",
                    c.name,
                    sys.m.get(i, i).display(&names)
                ),
            )
            .with_label("its kinetic energy would be negative")
            .with_help(format!("check the signs of the `mass` coefficients that reach `{}`", c.name));
            for e in masses_reaching(model, &[i]).take(3) {
                d = d.with_secondary(e, "reaches it");
            }
            d
        })
        .collect()
}

fn singular(model: &Model, sys: &System, support: &[usize]) -> Diagnostic {
    let names: Vec<&str> = support.iter().map(|&i| model.coords[i].name.as_str()).collect();
    let shown = if names.len() > 6 { format!("{}, …", names[..6].join(", ")) } else { names.join(", ") };
    let n = sys.m.rows();
    let mut d = Diagnostic::error(
        model.coords[support[0]].span,
        format!("the mass matrix is singular for every parameter value: a combination of {shown} moves without inertia"),
    )
    .with_label("in a motion without kinetic energy")
    .with_help(format!(
        "the `mass` elements give fewer than {n} independent inertias; add a mass on each free motion (e.g. on each coordinate) or remove a coordinate"
    ));
    for e in masses_reaching(model, support).take(3) {
        d = d.with_secondary(e, "a mass on these coordinates");
    }
    d
}

fn masses_reaching<'a>(model: &'a Model, coords: &'a [usize]) -> impl Iterator<Item = crate::diag::Span> + 'a {
    model
        .elements
        .iter()
        .filter(move |e| e.kind == ElementKind::Mass && e.delta.coords.iter().any(|(i, _)| coords.contains(i)))
        .map(|e| e.span)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sparse(dense: &[&[u64]]) -> Vec<BTreeMap<usize, u64>> {
        dense.iter().map(|r| r.iter().enumerate().filter(|(_, v)| **v != 0).map(|(j, v)| (j, *v)).collect()).collect()
    }

    #[test]
    fn modular_arithmetic() {
        assert_eq!(mul(inv(12345).unwrap(), 12345), 1);
        assert_eq!(rational_mod(Rational::new(-1, 2).unwrap()).map(|h| mul(h, 2)), Some(P - 1));
        assert_eq!(int_mod(-1), P - 1);
    }

    #[test]
    fn full_rank_and_null_vectors() {
        assert!(null_support(sparse(&[&[2, 1], &[1, 2]]), 2).is_empty());
        // [[1, 1], [1, 1]]: x − y is a null vector.
        assert_eq!(null_support(sparse(&[&[1, 1], &[1, 1]]), 2), vec![0, 1]);
        // A zero third coordinate: only it is in the null space.
        assert_eq!(null_support(sparse(&[&[1, 0, 0], &[0, 1, 0], &[0, 0, 0]]), 3), vec![2]);
        // Rank 2 of 3, null vector (1, −2, 1).
        assert_eq!(null_support(sparse(&[&[1, 2, 3], &[4, 5, 6], &[7, 8, 9]]), 3), vec![0, 1, 2]);
    }

    #[test]
    fn mass_matrix_verdicts() {
        let verdict = |body: &str| {
            let src = format!("model m {{ param m: kg; param m2: kg; coord x: m; coord y: m; {body} }}");
            match crate::compile("t.eom", &src) {
                Ok(_) => "ok".to_string(),
                Err(r) => r.errors().map(|d| d.message.clone()).collect::<Vec<_>>().join("; "),
            }
        };
        assert_eq!(verdict("mass m on x; mass m2 on y;"), "ok");
        assert!(verdict("mass m on x + y;").contains("singular for every parameter value: a combination of x, y"));
        assert!(verdict("mass m on x; mass m on y; mass -m on x;").contains("a combination of x moves"), "cancelled mass");
        assert!(verdict("mass -m on x; mass m2 on y;").contains("is negative for positive parameters"));
        // A compensating negative element is fine when the total is positive definite.
        assert_eq!(verdict("mass m + m2 on x; mass -m2 on x; mass m2 on y;"), "ok");
        // Products of inertia: M = [[m, m2], [m2, m]] is regular generically.
        assert_eq!(verdict("mass m - m2 on x; mass m - m2 on y; mass m2 on x + y;"), "ok");
    }
}
