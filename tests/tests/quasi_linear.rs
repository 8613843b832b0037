//! Stability harmonically linearised at an amplitude (analysis::quasi_linear) against the
//! closed form of one mass whose damping falls with speed and rises with friction, and the
//! consistency of every mode it reports on a model with relative friction.

use analysis::bands::ScanSpec;
use analysis::quasi_linear::{self, QuasiLinear};
use analysis::stability::SpeedFamily;
use analysis::{Complex, Parametric};
use nalgebra::DVector;
use runtime::Runtime;
use std::f64::consts::PI;

fn load(rel: &str) -> Runtime {
    Runtime::load(&xtask::workspace_root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e:?}"))
}

const M: f64 = 2.0;
const K: f64 = 800.0;
const C0: f64 = 4.0;
const A_COEF: f64 = 0.5;
const F: f64 = 0.5;

fn one_mass() -> (Runtime, Vec<f64>) {
    (load("tests/models/self_excited_friction.eom"), vec![M, K, C0, A_COEF, F, 10.0])
}

/// σ and ω of m λ² + c λ + k = 0 with c = c0 − aV + 4F/(π ω A), consistent in ω, by a
/// fixed point in ω written here from the formula alone.
fn closed_form(v: f64, amp: f64) -> (f64, f64) {
    let mut omega = (K / M).sqrt();
    for _ in 0..200 {
        let c = C0 - A_COEF * v + 4.0 * F / (PI * omega * amp);
        let sigma = -c / (2.0 * M);
        omega = (K / M - sigma * sigma).sqrt();
    }
    let c = C0 - A_COEF * v + 4.0 * F / (PI * omega * amp);
    (-c / (2.0 * M), omega)
}

#[test]
fn one_mass_grows_exactly_where_the_describing_function_says() {
    let (rt, values) = one_mass();
    let family = SpeedFamily::new(&rt, values, "V").unwrap();
    let wn = (K / M).sqrt();
    for amp in [0.005, 0.01, 0.05] {
        let q = QuasiLinear::new(&family, DVector::from_element(1, 1.0), amp).unwrap();
        for v in [0.0, 5.0, 12.0, 30.0] {
            let m = q.growth(v).unwrap().expect("an oscillatory mode");
            let (sigma, omega) = closed_form(v, amp);
            assert!((m.eigenvalue.re - sigma).abs() <= 1e-9 * omega, "A {amp}, V {v}: σ {} vs {sigma}", m.eigenvalue.re);
            assert!((m.eigenvalue.im - omega).abs() <= 1e-9 * omega, "A {amp}, V {v}: ω {} vs {omega}", m.eigenvalue.im);
            assert!((m.amplitude[0] - amp).abs() <= 1e-12 * amp);
        }
        let map = quasi_linear::scan(&q, ScanSpec { v_min: 0.0, v_max: 80.0, step: 2.0, tol: 0.01 }, |_| {}).unwrap();
        let exact = (C0 + 4.0 * F / (PI * wn * amp)) / A_COEF;
        assert_eq!(map.bands.len(), 1, "A {amp}: {:?}", map.bands);
        let onset = map.bands[0].onset.expect("stable at V = 0");
        assert!((onset / exact - 1.0).abs() <= 1e-9, "A {amp}: onset {onset} m/s, closed form {exact} m/s");
        assert_eq!(map.bands[0].end, None);
        assert_eq!(map.critical(), Some(onset));
    }
}

#[test]
fn a_larger_amplitude_grows_at_a_lower_speed_and_without_friction_at_the_linear_one() {
    let (rt, mut values) = one_mass();
    let spec = ScanSpec { v_min: 0.0, v_max: 80.0, step: 1.0, tol: 0.01 };
    let critical = |values: &[f64], amp: f64| {
        let family = SpeedFamily::new(&rt, values.to_vec(), "V").unwrap();
        let q = QuasiLinear::new(&family, DVector::from_element(1, 1.0), amp).unwrap();
        quasi_linear::scan(&q, spec, |_| {}).unwrap().critical().unwrap()
    };
    let (small, large) = (critical(&values, 0.002), critical(&values, 0.05));
    assert!(large < small, "{large} ≥ {small}");
    values[4] = 0.0;
    // Without friction the amplitude does not matter: the linear critical speed c0/a.
    for amp in [0.002, 0.05] {
        assert!((critical(&values, amp) / (C0 / A_COEF) - 1.0).abs() <= 1e-9);
    }
}

#[test]
fn every_reported_mode_is_an_eigenmode_of_its_own_dampers() {
    let rt = load("tests/models/two_mass_friction.eom");
    let values = vec![10.0, 4.0, 4e4, 1e4, 60.0, 5.0, 40.0, 25.0, 0.0];
    let family = SpeedFamily::new(&rt, values, "V").unwrap();
    let reference = DVector::from_vec(vec![1.0, 0.0]);
    for amp in [0.001, 0.01] {
        let q = QuasiLinear::new(&family, reference.clone(), amp).unwrap();
        for v in [0.0, 10.0, 20.0, 40.0] {
            let at = q.at(v).unwrap();
            assert!(at.unresolved.is_empty(), "A {amp}, V {v}: {:?}", at.unresolved);
            let modes = at.modes;
            assert!(!modes.is_empty(), "A {amp}, V {v}");
            let set = family.values_at(v);
            let fr = rt.friction_unchecked(&set);
            for m in &modes {
                // The shape has the stated amplitude at the reference …
                assert!((m.shape[0].norm() / amp - 1.0).abs() < 1e-9);
                // … each damper is the describing function at its own amplitude, saturated at its lock …
                for e in 0..fr.len() {
                    let x = (m.shape[1] * fr.dq[(e, 1)] + m.shape[0] * fr.dq[(e, 0)]).norm();
                    assert!((m.amplitude[e] / x - 1.0).abs() < 1e-9);
                    let cf = 4.0 * fr.magnitude[e] / (PI * m.eigenvalue.im * x);
                    let c = cf / (1.0 + (cf / m.lock[e]).powi(4)).powf(0.25);
                    assert!((m.damping[e] / c - 1.0).abs() < 1e-8, "A {amp}, V {v}, element {e}: {} vs {c}", m.damping[e]);
                    assert_eq!(m.locked[e], cf >= m.lock[e]);
                }
                // … and λ, φ solve (λ²M + λC + K)φ = 0 with those dampers (to the inverse
                // iteration's accuracy, against a Z whose norm a locked element's damper sets).
                let damped = fr.damped(&rt.assemble_unchecked(&set), &m.damping);
                let l = m.eigenvalue;
                let z = damped.m.map(|x| Complex::new(x, 0.0)) * l * l
                    + damped.c.map(|x| Complex::new(x, 0.0)) * l
                    + damped.k.map(|x| Complex::new(x, 0.0));
                let r = (&z * &m.shape).norm() / (z.norm() * m.shape.norm());
                assert!(r < 1e-7, "A {amp}, V {v}: residual {r}");
            }
        }
    }
}

#[test]
fn bad_amplitudes_and_references_are_named() {
    let (rt, values) = one_mass();
    let family = SpeedFamily::new(&rt, values, "V").unwrap();
    for amp in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = QuasiLinear::new(&family, DVector::from_element(1, 1.0), amp).unwrap_err().to_string();
        assert!(e.contains("amplitude"), "{e}");
    }
    for r in [DVector::from_element(1, 0.0), DVector::from_element(2, 1.0), DVector::from_element(1, f64::NAN)] {
        let e = QuasiLinear::new(&family, r, 0.01).unwrap_err().to_string();
        assert!(e.contains("reference"), "{e}");
    }
}

#[test]
fn the_onset_gradient_is_the_closed_forms_derivative() {
    let (rt, values) = one_mass();
    let family = SpeedFamily::new(&rt, values, "V").unwrap();
    let amp = 0.01;
    let q = QuasiLinear::new(&family, DVector::from_element(1, 1.0), amp).unwrap();
    let map = quasi_linear::scan(&q, ScanSpec { v_min: 0.0, v_max: 80.0, step: 2.0, tol: 0.01 }, |_| {}).unwrap();
    let band = &map.bands[0];
    let onset = band.onset.unwrap();
    // V* = (c0 + 4F/(π ωn A))/a, ωn = sqrt(k/m): its derivatives in m, k, c0, a, F.
    let wn = (K / M).sqrt();
    let df = 4.0 / (PI * wn * amp * A_COEF);
    let dwn = -4.0 * F / (PI * wn * wn * amp * A_COEF);
    let exact = [dwn * (-0.5 * wn / M), dwn * (0.5 * wn / K), 1.0 / A_COEF, -onset / A_COEF, df];
    let g = q.onset_gradient(onset, &band.mode, &[0, 1, 2, 3, 4]).unwrap();
    for (k, (got, want)) in g.iter().zip(exact).enumerate() {
        assert!((got - want).abs() <= 1e-5 * want.abs(), "parameter {k}: {got} vs {want}");
    }
}
