//! Energy/Lagrangian consistency of the generated 13-DOF kernel: M symmetric positive
//! definite, K and C symmetric, ½q̇ᵀMq̇ = T, the quadratic form of K with its input terms
//! = V, ½q̇ᵀCq̇ = D (against model_spec's element-by-element evaluator), and a simulated
//! free response that conserves energy without damping and loses it at the rate 2D.

use kernels::generated::freight_car_13dof::{self as car, Matrices, N, NU, Params};
use model_spec::energy::{State, energies};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use tests::{DRAWS, bundled, plausible};
fn params() -> impl Strategy<Value = Params> {
    proptest::array::uniform::<_, DRAWS>(0.0f64..1.0).prop_filter_map("aft C.G. outside the section", |x| plausible(&x))
}

/// M, C, K of the kernel.
fn mats(p: &Params) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut m = Matrices::zeros();
    car::assemble(p, &mut m);
    let sq = |a: &[[f64; N]; N]| DMatrix::from_fn(N, N, |i, j| a[i][j]);
    (sq(&m.m), sq(&m.c), sq(&m.k))
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-10 * scale
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn mass_is_spd_and_stiffness_damping_symmetric(p in params()) {
        let (m, c, k) = mats(&p);
        prop_assert!(m == m.transpose() && c == c.transpose() && k == k.transpose(), "exact symmetry");
        prop_assert!(m.clone().cholesky().is_some(), "M is positive definite");
    }

    #[test]
    fn quadratic_forms_equal_element_energies(
        p in params(),
        q in proptest::collection::vec(-0.05f64..0.05, N),
        qd in proptest::collection::vec(-0.5f64..0.5, N),
        u in proptest::collection::vec(-0.01f64..0.01, NU),
        ud in proptest::collection::vec(-0.1f64..0.1, NU),
    ) {
        let mut mm = Matrices::zeros();
        car::assemble(&p, &mut mm);
        let values = p.to_array();
        let (qv, qdv) = (DVector::from_vec(q.clone()), DVector::from_vec(qd.clone()));
        let (m, c, k) = mats(&p);
        let b0 = DMatrix::from_fn(N, NU, |i, j| mm.b0[i][j]);
        let b1 = DMatrix::from_fn(N, NU, |i, j| mm.b1[i][j]);
        let zq = vec![0.0; N];
        let zu = vec![0.0; NU];
        let e = |q: &[f64], qd: &[f64], u: &[f64], ud: &[f64]| energies(&bundled("freight_car_13dof").model, &values, State { q, qd, u, ud });

        let t = 0.5 * qdv.dot(&(&m * &qdv));
        let d = 0.5 * qdv.dot(&(&c * &qdv));
        let full = e(&q, &qd, &u, &ud);
        prop_assert!(close(full.kinetic, t, t.abs()), "T {} vs {}", full.kinetic, t);
        // V(q, u) − V(0, u) = ½qᵀKq − qᵀB0ᵤu, where B0ᵤ are B0's spring columns (B0 minus the forces' power).
        let v_q = full.potential - e(&zq, &zq, &u, &zu).potential;
        let power = e(&zq, &q, &u, &zu).power; // Σ F(u)·(L·q): the force part of qᵀB0u
        let want = 0.5 * qv.dot(&(&k * &qv)) - (qv.dot(&(&b0 * DVector::from_vec(u.clone()))) - power);
        let scale = full.potential.abs() + e(&zq, &zq, &u, &zu).potential.abs() + 0.5 * qv.dot(&(&k * &qv)).abs();
        prop_assert!(close(v_q, want, scale), "V {} vs {}", v_q, want);
        // D(q̇, u̇) − D(0, u̇) = ½q̇ᵀCq̇ − q̇ᵀB1u̇.
        let d_q = full.dissipation - e(&zq, &zq, &zu, &ud).dissipation;
        let want_d = d - qdv.dot(&(&b1 * DVector::from_vec(ud.clone())));
        prop_assert!(close(d_q, want_d, full.dissipation.abs() + d.abs() + e(&zq, &zq, &zu, &ud).dissipation), "D {} vs {}", d_q, want_d);
    }
}

/// Newmark average acceleration (trapezoidal rule) for M q̈ + C q̇ + K q = 0.
/// Returns the energies ½vᵀMv + ½qᵀKq at each step and the dissipated work Δt·2D(v̄) per step.
fn free_response(
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
    q0: DVector<f64>,
    v0: DVector<f64>,
    dt: f64,
    steps: usize,
) -> (Vec<f64>, Vec<f64>) {
    let energy = |q: &DVector<f64>, v: &DVector<f64>| 0.5 * v.dot(&(m * v)) + 0.5 * q.dot(&(k * q));
    let lhs = (m + c * (dt / 2.0) + k * (dt * dt / 4.0)).lu();
    let (mut q, mut v) = (q0, v0);
    let mut a = m.clone().lu().solve(&(-(c * &v) - k * &q)).expect("M regular");
    let (mut es, mut ds) = (vec![energy(&q, &v)], Vec::new());
    for _ in 0..steps {
        let rhs = -(c * (&v + &a * (dt / 2.0))) - k * (&q + &v * dt + &a * (dt * dt / 4.0));
        let a1 = lhs.solve(&rhs).expect("Newmark matrix regular");
        let v1 = &v + (&a + &a1) * (dt / 2.0);
        let q1 = &q + (&v + &v1) * (dt / 2.0);
        let vbar = (&v + &v1) * 0.5;
        ds.push(dt * vbar.dot(&(c * &vbar))); // Δt · 2D(v̄)
        (q, v, a) = (q1, v1, a1);
        es.push(energy(&q, &v));
    }
    (es, ds)
}

fn sim_params(damped: bool) -> Params {
    let x: [f64; DRAWS] = std::array::from_fn(|i| (0.25 + 0.618_033_988_75 * i as f64).fract());
    let mut p = plausible(&x).expect("valid draws");
    // No drawbar load: K positive definite, so the free response stays bounded.
    p.D_f = 0.0;
    p.D_a = 0.0;
    if !damped {
        for name in car::PARAMS.iter().filter(|n| n.starts_with("C_")) {
            assert!(p.set(name, 0.0));
        }
    }
    p
}

#[test]
fn undamped_free_response_conserves_energy() {
    let p = sim_params(false);
    let (m, c, k) = mats(&p);
    assert_eq!(c.norm(), 0.0);
    let q0 = DVector::from_fn(N, |i, _| 0.01 * ((i as f64) * 0.7).sin());
    let v0 = DVector::from_fn(N, |i, _| 0.1 * ((i as f64) * 1.3).cos());
    let (es, _) = free_response(&m, &c, &k, q0, v0, 2e-3, 3000);
    let e0 = es[0];
    let drift = es.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max);
    assert!(drift <= 1e-10 * e0, "energy drift {drift} of {e0}");
}

#[test]
fn damped_free_response_loses_energy_at_rate_2d() {
    let p = sim_params(true);
    let (m, c, k) = mats(&p);
    let q0 = DVector::from_fn(N, |i, _| 0.01 * ((i as f64) * 0.7).sin());
    let v0 = DVector::from_fn(N, |i, _| 0.1 * ((i as f64) * 1.3).cos());
    let (es, ds) = free_response(&m, &c, &k, q0, v0, 1e-3, 3000);
    for (i, d) in ds.iter().enumerate() {
        let lost = es[i] - es[i + 1];
        assert!(*d >= 0.0, "dissipation is non-negative");
        assert!((lost - d).abs() <= 1e-9 * es[0], "step {i}: energy lost {lost} vs Δt·2D(v̄) {d}");
    }
    assert!(es[es.len() - 1] < 0.5 * es[0], "a damped car loses most of its energy in 3 s");
}
