//! With force laws, K and C lose their symmetry; the power balance still holds element
//! by element: q̇ᵀ(K q + C q̇) = q̇ᵀK_s q + 2D − P, where q̇ᵀK_s q comes from the springs'
//! energy by polarisation and P is the power of the creep forces (model_spec's evaluator).

use kernels::generated::freight_car_13dof_creep::{self as creep, Matrices, N, NU};
use model_spec::energy::{State, energies};
use proptest::prelude::*;
use tests::{DRAWS, bundled, plausible};
/// A creep-model parameter set: the plausible car plus creep values.
fn creep_params(x: &[f64; DRAWS], f: f64, v: f64) -> Option<creep::Params> {
    let base = plausible(x)?;
    let mut p = creep::Params::default();
    for name in creep::PARAMS {
        if let Some(val) = base.get(name) {
            p.set(name, val);
        }
    }
    (p.f11, p.f22, p.lambda, p.r0, p.a0, p.V, p.W, p.k_g) = (f, 0.9 * f, 0.15, 0.457, 0.75, v, 1.5e5, 1.0);
    p.validate().ok().map(|()| p)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn power_balance_with_creep_forces(
        x in proptest::array::uniform::<_, DRAWS>(0.0f64..1.0),
        f in 1e6f64..2e7,
        v in 1.0f64..60.0,
        q in proptest::collection::vec(-0.05f64..0.05, N),
        qd in proptest::collection::vec(-0.5f64..0.5, N),
    ) {
        let p = creep_params(&x, f, v);
        prop_assume!(p.is_some(), "draws outside the plausible set are replaced, not counted");
        let Some(p) = p else { return Ok(()) };
        let mut m = Matrices::zeros();
        creep::assemble(&p, &mut m);
        let c = bundled("freight_car_13dof_creep");
        let values = p.to_array();
        let (zq, zu) = (vec![0.0; N], vec![0.0; NU]);
        let e = |q: &[f64], qd: &[f64]| energies(&c.model, &values, State { q, qd, u: &zu, ud: &zu });
        let lhs: f64 = (0..N).map(|i| qd[i] * (0..N).map(|j| m.k[i][j] * q[j] + m.c[i][j] * qd[j]).sum::<f64>()).sum();
        let sum: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + b).collect();
        let ks = e(&sum, &zq).potential - e(&q, &zq).potential - e(&qd, &zq).potential;
        let full = e(&q, &qd);
        let rhs = ks + 2.0 * full.dissipation - full.power;
        let scale = ks.abs() + 2.0 * full.dissipation + full.power.abs();
        prop_assert!((lhs - rhs).abs() <= 1e-9 * scale, "{} vs {}", lhs, rhs);
        // The creep forces make K non-symmetric: their power is not a potential's rate.
        prop_assert!((0..N).any(|i| (0..N).any(|j| m.k[i][j] != m.k[j][i])));
    }
}
