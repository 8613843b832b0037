//! The element-wise evaluator (model_spec::energy) agrees with the derived matrices:
//! ½q̇ᵀMq̇ = T, ½qᵀKq = V(q, 0), ½q̇ᵀCq̇ = D(q̇, 0), and the input couplings B0, B1 are
//! the bilinear parts of V, D plus the power of the forces. Two paths, one answer.

use model_spec::Compiled;
use model_spec::energy::{State, energies};
use proptest::prelude::*;
use tests::bundled;
fn quad(m: &[f64], n: usize, x: &[f64], y: &[f64]) -> f64 {
    (0..n).map(|i| (0..n).map(|j| x[i] * m[i * n + j] * y[j]).sum::<f64>()).sum()
}

fn bilinear(b: &[f64], cols: usize, x: &[f64], u: &[f64]) -> f64 {
    x.iter().enumerate().map(|(i, xi)| (0..cols).map(|j| xi * b[i * cols + j] * u[j]).sum::<f64>()).sum()
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-10 * scale.max(1e-300)
}

fn check(c: &Compiled, p: &[f64], q: &[f64], qd: &[f64], u: &[f64], ud: &[f64]) -> Result<(), TestCaseError> {
    let (n, nu) = (c.model.coords.len(), c.model.inputs.len());
    let zeros = vec![0.0; nu];
    let zq = vec![0.0; n];
    let (m, k, cm, b0, b1) = (c.system.m.eval(p), c.system.k.eval(p), c.system.c.eval(p), c.system.b0.eval(p), c.system.b1.eval(p));
    let e = |q: &[f64], qd: &[f64], u: &[f64], ud: &[f64]| energies(&c.model, p, State { q, qd, u, ud });
    let free = e(q, qd, &zeros, &zeros);
    let t = 0.5 * quad(&m, n, qd, qd);
    let v = 0.5 * quad(&k, n, q, q);
    let d = 0.5 * quad(&cm, n, qd, qd);
    prop_assert!(close(free.kinetic, t, t.abs()), "T {} vs {}", free.kinetic, t);
    prop_assert!(close(free.potential, v, v.abs()), "V {} vs {}", free.potential, v);
    prop_assert!(close(free.dissipation, d, d.abs()), "D {} vs {}", free.dissipation, d);
    // Input couplings: qᵀB0u = −(V(q,u) − V(q,0) − V(0,u)) + P(q̇ = q, u); same for B1 with D.
    let full = e(q, q, u, ud);
    let v_cross = full.potential - e(q, &zq, &zeros, &zeros).potential - e(&zq, &zq, u, &zeros).potential;
    let want0 = bilinear(&b0, nu, q, u);
    let scale0 = full.potential.abs() + full.power.abs() + want0.abs();
    prop_assert!(close(-v_cross + full.power, want0, scale0), "B0: {} vs {}", -v_cross + full.power, want0);
    let dd = e(&zq, qd, &zeros, ud).dissipation - e(&zq, qd, &zeros, &zeros).dissipation - e(&zq, &zq, &zeros, ud).dissipation;
    let want1 = bilinear(&b1, nu, qd, ud);
    prop_assert!(close(-dd, want1, want1.abs() + dd.abs() + d.abs()), "B1: {} vs {}", -dd, want1);
    Ok(())
}

fn vec_of(n: usize, lo: f64, hi: f64) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(lo..hi, n)
}

proptest! {
    #[test]
    fn chain_energies_match_matrices(p in vec_of(6, 0.5, 5.0), q in vec_of(2, -1.0, 1.0), qd in vec_of(2, -1.0, 1.0), u in vec_of(2, -1.0, 1.0), ud in vec_of(2, -1.0, 1.0)) {
        check(bundled("two_mass_chain"), &p, &q, &qd, &u, &ud)?;
    }

    #[test]
    fn truck_energies_match_matrices(p in vec_of(21, 0.5, 5.0), q in vec_of(3, -1.0, 1.0), qd in vec_of(3, -1.0, 1.0), u in vec_of(10, -1.0, 1.0), ud in vec_of(10, -1.0, 1.0)) {
        check(bundled("single_truck_lateral"), &p, &q, &qd, &u, &ud)?;
    }
}
