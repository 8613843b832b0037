//! The generated 13-DOF kernel against the independent transcription of the report
//! (tests/src/report.rs), over plausible asymmetric parameter sets.
//!
//! - Horizontal plane and roll, (96)–(101), (56), (102), (70), (72): each report row is
//!   the Lagrange row of one coordinate; compared coefficient by coefficient.
//! - Vertical plane, (92), (93), (95): Newton-form moments and forces, compared with
//!   the exact combinations of Lagrange rows they are ([`report::vertical_combination`]),
//!   and through equal solutions of Z(s) q = B(s) u at random complex s.
//! - Each erratum: reverting only that correction breaks exactly the rows it names.

use kernels::generated::freight_car_13dof::{self as car, Matrices, Params};
use nalgebra::{Complex, DMatrix, DVector};
use proptest::prelude::*;
use tests::report::{self, Erratum, Form, HORIZONTAL, N, NU, Row, S};
use tests::{DRAWS, plausible};

fn matrices(p: &Params) -> Matrices {
    let mut m = Matrices::zeros();
    car::assemble(p, &mut m);
    m
}

/// Lagrange row `i` of the kernel in the report's row layout.
fn lagrange_row(m: &Matrices, i: usize) -> Row {
    let mut r = Row { eq: "L", q: [[0.0; 3]; N], u: [[0.0; 3]; NU] };
    for j in 0..N {
        r.q[j] = [m.k[i][j], m.c[i][j], m.m[i][j]];
    }
    for k in 0..NU {
        r.u[k] = [m.b0[i][k], m.b1[i][k], 0.0];
    }
    r
}

fn combine(rows: &[(f64, &Row)]) -> Row {
    let mut r = Row { eq: "combination", q: [[0.0; 3]; N], u: [[0.0; 3]; NU] };
    for (c, row) in rows {
        for j in 0..N {
            for p in 0..3 {
                r.q[j][p] += c * row.q[j][p];
            }
        }
        for k in 0..NU {
            for p in 0..3 {
                r.u[k][p] += c * row.u[k][p];
            }
        }
    }
    r
}

/// The kernel's counterpart of a report row.
fn expected(m: &Matrices, p: &Params, eq: &str) -> Row {
    if let Some((_, i)) = HORIZONTAL.iter().find(|(e, _)| *e == eq) {
        return lagrange_row(m, *i);
    }
    let c = report::vertical_combination(eq, p.l);
    let rows = [lagrange_row(m, report::Z_F), lagrange_row(m, report::Z_A), lagrange_row(m, report::ALPHA)];
    combine(&[(c[0], &rows[0]), (c[1], &rows[1]), (c[2], &rows[2])])
}

/// First differing coefficient, if any (1e-10 relative; an absolute floor of 1e-13 of the row's scale).
fn mismatch(a: &Row, b: &Row) -> Option<String> {
    let coeffs = |r: &Row| r.q.iter().chain(r.u.iter()).copied().collect::<Vec<S>>();
    let (ca, cb) = (coeffs(a), coeffs(b));
    for p in 0..3 {
        let scale = ca.iter().chain(&cb).map(|c| c[p].abs()).fold(0.0, f64::max);
        for (j, (x, y)) in ca.iter().zip(&cb).enumerate() {
            let (x, y) = (x[p], y[p]);
            if (x - y).abs() > 1e-10 * x.abs().max(y.abs()) + 1e-13 * scale {
                let what = if j < N { car::COORDS[j] } else { car::INPUTS[j - N] };
                return Some(format!("coefficient of s^{p}·{what}: report {x} vs kernel {y}"));
            }
        }
    }
    None
}

/// Report rows that disagree with the kernel for a form.
fn disagreeing(p: &Params, form: Form) -> Vec<(&'static str, String)> {
    let m = matrices(p);
    report::rows(p, form).into_iter().filter_map(|r| mismatch(&r, &expected(&m, p, r.eq)).map(|why| (r.eq, why))).collect()
}

fn params() -> impl Strategy<Value = Params> {
    proptest::array::uniform::<_, DRAWS>(0.0f64..1.0).prop_filter_map("aft C.G. outside the section", |x| plausible(&x))
}

/// Z(s), B(s) of a set of rows at complex s.
fn z_b(rows: &[Row], s: Complex<f64>) -> (DMatrix<Complex<f64>>, DMatrix<Complex<f64>>) {
    let ev = |c: &S| Complex::new(c[0], 0.0) + s * c[1] + s * s * c[2];
    let z = DMatrix::from_fn(rows.len(), N, |i, j| ev(&rows[i].q[j]));
    let b = DMatrix::from_fn(rows.len(), NU, |i, k| ev(&rows[i].u[k]));
    (z, b)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn parameter_sets_are_valid(p in params()) {
        prop_assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn corrected_report_equals_kernel_row_by_row(p in params()) {
        let bad = disagreeing(&p, Form::corrected());
        prop_assert!(bad.is_empty(), "{:?}", bad);
    }

    #[test]
    fn solutions_agree_at_random_complex_s(p in params(), re in -30.0f64..5.0, im in 0.5f64..80.0, u in proptest::collection::vec(-1.0f64..1.0, NU)) {
        let s = Complex::new(re, im);
        let m = matrices(&p);
        let kernel: Vec<Row> = (0..N).map(|i| lagrange_row(&m, i)).collect();
        let (zk, bk) = z_b(&kernel, s);
        let (zr, br) = z_b(&report::rows(&p, Form::corrected()), s);
        let u = DVector::from_iterator(NU, u.into_iter().map(|x| Complex::new(x, 0.0)));
        let qk = zk.lu().solve(&(bk * &u)).expect("Z(s) of the kernel is regular");
        let qr = zr.lu().solve(&(br * &u)).expect("Z(s) of the report is regular");
        let scale = qk.norm();
        prop_assert!((&qk - &qr).norm() <= 1e-10 * scale, "|q_kernel − q_report| = {} of {}", (&qk - &qr).norm(), scale);
    }

    #[test]
    fn each_erratum_breaks_exactly_its_rows(p in params()) {
        for e in Erratum::ALL {
            let bad: Vec<&str> = disagreeing(&p, Form::corrected().without(e)).into_iter().map(|(eq, _)| eq).collect();
            let mut want: Vec<&str> = e.rows().to_vec();
            let mut got = bad.clone();
            want.sort_unstable();
            got.sort_unstable();
            prop_assert_eq!(got, want, "reverting {:?}", e);
        }
    }
}

#[test]
fn printed_form_disagrees_where_errata_say() {
    // Distinct draws (golden-ratio sequence) so fore ≠ aft and left ≠ right.
    let x: [f64; DRAWS] = std::array::from_fn(|i| (0.5 + 0.618_033_988_75 * i as f64).fract());
    let p = plausible(&x).unwrap();
    let bad: Vec<&str> = disagreeing(&p, Form::printed()).into_iter().map(|(eq, _)| eq).collect();
    let mut want: Vec<&str> = Erratum::ALL.iter().flat_map(|e| e.rows().iter().copied()).collect();
    want.sort_unstable();
    want.dedup();
    let mut got = bad;
    got.sort_unstable();
    assert_eq!(got, want);
}

#[test]
fn transcription_indices_follow_nomenclature() {
    assert_eq!(car::COORDS[report::PSI_C], "psi_c");
    assert_eq!(car::COORDS[report::ALPHA], "alpha");
    assert_eq!(car::INPUTS[report::z(8)], "z8");
    assert_eq!(car::INPUTS[report::f_lat(9, true)], "F9a");
    assert_eq!(car::INPUTS[report::f_lon(16, false)], "F16f");
    assert_eq!(car::INPUTS[report::f_lon(13, true)], "F13a");
}
