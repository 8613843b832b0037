//! Verification of the analysis layer against closed forms and against each other.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::frf::{FrfWorkspace, log_sweep};
use analysis::track::{self, Output, RailJoints, TrackClass, TrackResponse};
use analysis::{Complex, System, modes, time};
use kernels::Model;
use kernels::generated::{freight_car_13dof as car, single_truck_lateral as truck, two_mass_chain as chain};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

fn loaded() -> car::Params {
    freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap()
}

fn undamped_car() -> car::Params {
    let mut p = loaded();
    for name in car::PARAMS.iter().filter(|n| n.starts_with("C_")) {
        p.set(name, 0.0);
    }
    p
}

fn chain_params() -> chain::Params {
    chain::Params { m1: 2.0, m2: 1.0, k1: 400.0, k2: 150.0, c1: 3.0, c2: 1.5 }
}

fn rel(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (a - b).norm() / a.norm().max(b.norm()).max(1e-300)
}

#[test]
fn undamped_frequencies_are_the_state_eigenvalues_without_damping() {
    let sys = System::of::<car::Kernel>(&undamped_car());
    let und = modes::undamped(&sys).unwrap();
    let damped = modes::damped(&sys).unwrap();
    let mut a: Vec<f64> = und.iter().map(|m| m.frequency_hz).filter(|f| *f > 1e-3).collect();
    let mut b: Vec<f64> = damped.iter().map(|m| m.damped_frequency_hz).filter(|f| *f > 1e-3).collect();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    assert_eq!(a.len(), b.len(), "{a:?} vs {b:?}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-6 * x, "{x} vs {y}");
    }
    for m in damped.iter().filter(|m| m.frequency_hz > 1e-3) {
        // (λ = 0: the free lateral/yaw rigid-body motions of the car, whose ζ is undefined.)
        assert!(m.damping_ratio.abs() < 1e-6, "no damping, ζ = {}", m.damping_ratio);
    }
    // M-normalised shapes.
    for m in &und {
        assert!((m.shape.dot(&(&sys.m * &m.shape)) - 1.0).abs() < 1e-9);
    }
}

#[test]
fn damped_mode_shapes_are_null_vectors_of_z() {
    let sys = System::of::<car::Kernel>(&loaded());
    for m in modes::damped(&sys).unwrap().iter().filter(|m| m.eigenvalue.norm() > 1e-6) {
        let l = m.eigenvalue;
        let z = DMatrix::from_fn(sys.n(), sys.n(), |i, j| l * l * sys.m[(i, j)] + l * sys.c[(i, j)] + Complex::new(sys.k[(i, j)], 0.0));
        let kz = sys.k.norm() * m.shape.norm();
        let r = (z * &m.shape).norm();
        assert!(r <= 1e-6 * kz, "residual {r} of {kz} at λ = {l}");
        let shares: f64 = m.label.dominant.iter().map(|(_, s)| s).sum();
        assert!(shares <= 1.0 + 1e-12 && !m.label.dominant.is_empty());
    }
}

#[test]
fn static_frf_is_k_inverse_b0() {
    for sys in
        [System::of::<chain::Kernel>(&chain_params()), System::of::<truck::Kernel>(&truck::Params::from_slice(&[2.0; truck::NP]).unwrap())]
    {
        let want = sys.k.clone().lu().solve(&sys.b0).unwrap();
        let mut ws = FrfWorkspace::new(&sys);
        let h = ws.solve(1e-9).unwrap();
        for i in 0..sys.n() {
            for j in 0..sys.nu() {
                let w = Complex::new(want[(i, j)], 0.0);
                assert!((h.get(i, j) - w).norm() <= 1e-8 * want.norm(), "{i},{j}: {} vs {}", h.get(i, j), w);
            }
        }
    }
}

#[test]
fn one_dof_closed_form() {
    let (m, c, k) = (3.0, 0.8, 120.0);
    let sys = System {
        m: DMatrix::from_element(1, 1, m),
        c: DMatrix::from_element(1, 1, c),
        k: DMatrix::from_element(1, 1, k),
        b0: DMatrix::from_element(1, 1, k),
        b1: DMatrix::from_element(1, 1, c),
        coords: vec!["x".into()],
        coord_units: vec!["m".into()],
        inputs: vec!["base".into()],
        input_units: vec!["m".into()],
    };
    let mut ws = FrfWorkspace::new(&sys);
    for f in log_sweep(0.01, 100.0, 50).unwrap() {
        let w = 2.0 * PI * f;
        let want = Complex::new(k, w * c) / Complex::new(k - m * w * w, w * c);
        assert!(rel(ws.solve(w).unwrap().get(0, 0), want) < 1e-12);
    }
    let d = modes::damped(&sys).unwrap();
    let wn = (k / m).sqrt();
    assert!((d[0].frequency_hz - wn / (2.0 * PI)).abs() < 1e-9);
    assert!((d[0].damping_ratio - c / (2.0 * (k * m).sqrt())).abs() < 1e-9);
}

#[test]
fn two_dof_closed_form() {
    let p = chain_params();
    let sys = System::of::<chain::Kernel>(&p);
    let mut ws = FrfWorkspace::new(&sys);
    for f in log_sweep(0.05, 50.0, 40).unwrap() {
        let w = 2.0 * PI * f;
        let j = Complex::new(0.0, w);
        // Z = [[k1+k2 − m1ω² + jω(c1+c2), −(k2 + jωc2)], [−(k2 + jωc2), k2 − m2ω² + jωc2]]
        let z11 = Complex::new(p.k1 + p.k2 - p.m1 * w * w, 0.0) + j * (p.c1 + p.c2);
        let z12 = -(Complex::new(p.k2, 0.0) + j * p.c2);
        let z22 = Complex::new(p.k2 - p.m2 * w * w, 0.0) + j * p.c2;
        let det = z11 * z22 - z12 * z12;
        // Column u (base): B = [k1 + jωc1, 0]; column F: B = [0, 1].
        let bu = Complex::new(p.k1, 0.0) + j * p.c1;
        let h = ws.solve(w).unwrap();
        assert!(rel(h.get(0, 0), z22 * bu / det) < 1e-11);
        assert!(rel(h.get(1, 0), -z12 * bu / det) < 1e-11);
        assert!(rel(h.get(0, 1), -z12 / det) < 1e-11);
        assert!(rel(h.get(1, 1), z11 / det) < 1e-11);
    }
}

#[test]
fn direct_frf_equals_modal_superposition() {
    // Rayleigh damping C = αM + βK makes the undamped modes decouple the damped system.
    let mut sys = System::of::<car::Kernel>(&loaded());
    sys.c = &sys.m * 0.4 + &sys.k * 2e-3;
    let und = modes::undamped(&sys).unwrap();
    let mut ws = FrfWorkspace::new(&sys);
    for f in [0.37, 1.1, 2.9, 7.3, 13.0] {
        let w = 2.0 * PI * f;
        let b = DMatrix::from_fn(sys.n(), sys.nu(), |i, j| Complex::new(sys.b0[(i, j)], w * sys.b1[(i, j)]));
        let mut modal = DMatrix::from_element(sys.n(), sys.nu(), Complex::new(0.0, 0.0));
        for m in &und {
            let phi = m.shape.map(|v| Complex::new(v, 0.0));
            let wn2 = m.shape.dot(&(&sys.k * &m.shape));
            let cn = m.shape.dot(&(&sys.c * &m.shape));
            let d = Complex::new(wn2 - w * w, w * cn);
            modal += &phi * (phi.transpose() * &b) / d;
        }
        let h = ws.solve(w).unwrap();
        let scale = modal.norm();
        let diff: f64 = (0..sys.n())
            .flat_map(|i| (0..sys.nu()).map(move |j| (i, j)))
            .map(|(i, j)| (h.get(i, j) - modal[(i, j)]).norm_sqr())
            .sum::<f64>()
            .sqrt();
        assert!(diff <= 1e-8 * scale, "at {f} Hz: |direct − modal| = {diff} of {scale}");
    }
}

#[test]
fn time_integration_reaches_the_frf_steady_state() {
    let p = chain_params();
    let sys = System::of::<chain::Kernel>(&p);
    let (f, amp) = (1.7, 2.0);
    let w = 2.0 * PI * f;
    let h = FrfWorkspace::new(&sys).solve(w).unwrap().get(1, 1); // x2 per F
    let dt = 1e-3 / f;
    let steps = (40.0 / (f * dt)) as usize; // 40 periods: the transient has decayed
    let hist = time::newmark(&sys, dt, steps, DVector::zeros(2), DVector::zeros(2), |t, u, ud| {
        u[0] = 0.0;
        ud[0] = 0.0;
        u[1] = amp * (w * t).sin();
        ud[1] = amp * w * (w * t).cos();
    })
    .unwrap();
    // Fit x2 over the last period to a·sin + b·cos.
    let per = (1.0 / (f * dt)).round() as usize;
    let (mut s, mut c) = (0.0, 0.0);
    for k in (hist.t.len() - per)..hist.t.len() {
        let ph = w * hist.t[k];
        s += hist.q[k][1] * ph.sin();
        c += hist.q[k][1] * ph.cos();
    }
    let (a, b) = (2.0 * s / per as f64, 2.0 * c / per as f64);
    let got = Complex::new(a, b) / amp; // x = Im(H e^{jωt})·amp = amp(|H|sin(ωt+φ)) → H = a + j b
    assert!(rel(got, h) < 2e-3, "steady state {got} vs FRF {h}");
}

#[test]
fn staggered_joints_rock_a_symmetric_car_and_opposite_joints_do_not() {
    let p = loaded();
    let sys = System::of::<car::Kernel>(&p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a).unwrap();
    let roll =
        Output { name: "theta_f".into(), unit: "rad".into(), q: vec![(sys.coord("theta_f").unwrap(), 1.0)], u: vec![], derivative: 0 };
    let bounce = Output { name: "z_f".into(), unit: "m".into(), q: vec![(sys.coord("z_f").unwrap(), 1.0)], u: vec![], derivative: 0 };
    let mut tr = TrackResponse::new(&sys, wheels, vec![roll, bounce]);
    let stag = RailJoints::staggered_39ft();
    let opposite = RailJoints { staggered: false, ..stag };
    let r = track::joint_response(&mut tr, &stag, 8.0).unwrap();
    let o = track::joint_response(&mut tr, &opposite, 8.0).unwrap();
    assert!(r.rms[0] > 1e-4, "staggered joints roll the car: {}", r.rms[0]);
    assert!(o.rms[0] < 1e-9 * r.rms[0].max(1.0), "opposite joints on a symmetric car do not roll it: {}", o.rms[0]);
    assert!(o.rms[1] > 1e-5, "but they bounce it");
    assert!(r.peak[0] >= r.rms[0]);
}

#[test]
fn rougher_track_gives_larger_response() {
    let p = loaded();
    let sys = System::of::<car::Kernel>(&p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a).unwrap();
    let acc = Output { name: "z_f''".into(), unit: "m/s²".into(), q: vec![(sys.coord("z_f").unwrap(), 1.0)], u: vec![], derivative: 2 };
    let mut tr = TrackResponse::new(&sys, wheels, vec![acc]);
    let freqs = log_sweep(0.2, 20.0, 200).unwrap();
    let c1 = track::random_response(&mut tr, TrackClass::new(1).unwrap(), 20.0, &freqs).unwrap();
    let c6 = track::random_response(&mut tr, TrackClass::new(6).unwrap(), 20.0, &freqs).unwrap();
    // The vertical PSD scales with A_v, so the RMS scales with √A_v.
    let ratio = c1.rms[0] / c6.rms[0];
    let want = (TrackClass::new(1).unwrap().a_v() / TrackClass::new(6).unwrap().a_v()).sqrt();
    assert!((ratio - want).abs() < 1e-9 * want, "{ratio} vs {want}");
    assert!(TrackClass::new(7).is_err());
}

#[test]
fn generic_over_models() {
    fn count<M: Model>(p: &M::Params) -> usize {
        modes::damped(&System::of::<M>(p)).unwrap().len()
    }
    assert!(count::<chain::Kernel>(&chain_params()) >= 2);
    assert!(count::<car::Kernel>(&loaded()) >= 13);
}

/// Inputs on which nalgebra's eigen-solvers would not return, or would return noise, are
/// named errors before any solver runs: a subnormal mass (which `validate` accepts: it is
/// finite and M stays positive definite relative to its diagonal), a mass 1e-12 of the
/// others, and an infinite entry.
#[test]
fn hostile_masses_are_named_errors_not_hangs() {
    let mut p = loaded();
    p.m_s = 5e-324;
    assert!(p.validate().is_ok(), "validate accepts it: the guard must be the analysis'");
    let sys = System::of::<car::Kernel>(&p);
    for e in [modes::undamped(&sys).map(|_| ()), modes::damped(&sys).map(|_| ()), sys.state_matrix().map(|_| ())] {
        let e = e.unwrap_err().to_string();
        assert!(e.contains("M[y_sf, y_sf]") && e.contains("normal"), "{e}");
    }
    let t = time::newmark(&sys, 0.01, 3, DVector::zeros(sys.n()), DVector::zeros(sys.n()), |_, _, _| {});
    assert!(t.is_err());
    p.m_s = 1e-12;
    let e = modes::undamped(&System::of::<car::Kernel>(&p)).unwrap_err().to_string();
    assert!(e.contains("nearly singular"), "{e}");
    let mut sys = System::of::<car::Kernel>(&loaded());
    sys.k[(0, 0)] = f64::INFINITY;
    assert!(modes::damped(&sys).unwrap_err().to_string().contains("K[y_sf, y_sf]"));
    // The bundled car passes.
    assert!(System::of::<car::Kernel>(&loaded()).check().is_ok());
}

/// A time response that overflows is an error, never a history of NaN.
#[test]
fn an_overflowing_time_response_is_an_error() {
    let sys = System::of::<chain::Kernel>(&chain_params());
    let r = time::newmark(&sys, 0.01, 10, DVector::zeros(2), DVector::zeros(2), |_, u, _| u.fill(1e308));
    assert!(r.unwrap_err().to_string().contains("not finite"));
}
