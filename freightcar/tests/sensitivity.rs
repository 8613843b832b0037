//! Exact sensitivities against central differences: the generated derivative matrices
//! of every bundled kernel, and on the freight car the derivatives the analysis builds
//! on them — eigenvalues, crossing speeds, FRF magnitudes, RMS responses to a track class.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::bands::{self, Crossing, ScanSpec};
use analysis::sensitivity;
use analysis::stability::{self, SpeedFamily};
use analysis::track::{self, TrackClass, TrackResponse};
use analysis::{Complex, Generated, Parametric, System, ValidSet};
use kernels::Model;
use kernels::generated::{
    freight_car_13dof as car, freight_car_13dof_creep as creep, rigid_truck_creep as truck, single_truck_lateral as single,
    two_mass_chain as chain, wheelset_creep as ws,
};

fn loaded_car() -> Vec<f64> {
    Generated::<car::Kernel>::values(&freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap())
}

fn loaded_creep() -> Vec<f64> {
    let p = freightcar::data::layered::<car::Kernel, creep::Kernel>(
        (freightcar::data::LOADED_100T, "loaded"),
        (freightcar::data::CREEP_LOADED_100T, "creep"),
    )
    .unwrap();
    Generated::<creep::Kernel>::values(&p)
}

fn shifted(values: &[f64], k: usize, h: f64) -> Vec<f64> {
    let mut v = values.to_vec();
    v[k] += h;
    v
}

fn entries(s: &System) -> Vec<f64> {
    [&s.m, &s.c, &s.k, &s.b0, &s.b1].iter().flat_map(|m| m.iter().copied()).collect()
}

/// Every entry of ∂(M, C, K, B0, B1)/∂p of the compiled kernel against a central
/// difference of its `assemble`, for every parameter; and a parameter the kernel calls
/// insensitive has a zero difference.
fn matrices_match_differences<M: Model>(values: &[f64]) {
    let m = Generated::<M>::new();
    let sensitive = m.sensitive_params();
    for k in 0..values.len() {
        let h = 1e-6 * values[k].abs().max(1e-3);
        let (up, down) = (entries(&m.assemble_unchecked(&shifted(values, k, h))), entries(&m.assemble_unchecked(&shifted(values, k, -h))));
        let exact = entries(&m.derivative_unchecked(values, k));
        let base = entries(&m.assemble_unchecked(values));
        let scale = base.iter().fold(0.0f64, |a, v| a.max(v.abs())) / values[k].abs().max(1e-3);
        for (e, ((u, d), x)) in up.iter().zip(&down).zip(&exact).enumerate() {
            let fd = (u - d) / (2.0 * h);
            assert!((fd - x).abs() <= 1e-5 * (x.abs() + scale), "{} ∂[{e}]/∂{}: exact {x}, difference {fd}", M::NAME, M::PARAMS[k]);
        }
        if !sensitive.contains(&k) {
            assert!(exact.iter().all(|x| *x == 0.0), "{} calls {} insensitive", M::NAME, M::PARAMS[k]);
        }
    }
}

#[test]
fn generated_derivative_matrices_match_differences_on_every_bundled_model() {
    let ones = |n: usize| (0..n).map(|i| 0.7 + 0.13 * i as f64).collect::<Vec<f64>>();
    matrices_match_differences::<car::Kernel>(&loaded_car());
    matrices_match_differences::<creep::Kernel>(&loaded_creep());
    matrices_match_differences::<truck::Kernel>(&ones(truck::NP));
    matrices_match_differences::<single::Kernel>(&ones(single::NP));
    matrices_match_differences::<chain::Kernel>(&ones(chain::NP));
    matrices_match_differences::<ws::Kernel>(&ones(ws::NP));
}

/// The root nearest `lam` at `values`.
fn root_near(m: &dyn Parametric, values: &[f64], lam: Complex<f64>) -> Complex<f64> {
    // Unchecked: a difference of one parameter may break a model relation (m_c = m_f + m_a).
    let ev = m.assemble_unchecked(values).state_matrix().unwrap().complex_eigenvalues();
    ev.iter().copied().min_by(|a, b| (a - lam).norm().total_cmp(&(b - lam).norm())).unwrap()
}

#[test]
fn eigenvalue_derivatives_match_differences() {
    let m = Generated::<creep::Kernel>::new();
    let mut values = loaded_creep();
    values[m.param("V").unwrap()] = 20.0;
    let ev = m.system(&values).unwrap().state_matrix().unwrap().complex_eigenvalues();
    // Three oscillatory roots: the least damped, a middle one and the fastest.
    let mut osc: Vec<Complex<f64>> = ev.iter().copied().filter(|l| l.im > 1e-6).collect();
    osc.sort_by(|a, b| (a.re / a.norm()).total_cmp(&(b.re / b.norm())));
    for lam in [osc[osc.len() - 1], osc[osc.len() / 2], osc[0]] {
        let params = m.sensitive_params();
        let exact = sensitivity::eigenvalue_gradient(&m, &values, lam, &params).unwrap();
        for (&k, d) in params.iter().zip(&exact) {
            let size = values[k].abs().max(1e-3);
            let h = 1e-6 * size;
            let fd = (root_near(&m, &shifted(&values, k, h), lam) - root_near(&m, &shifted(&values, k, -h), lam)) / (2.0 * h);
            let scale = lam.norm() / size;
            assert!(
                (fd - d).norm() <= 1e-4 * d.norm() + 1e-6 * scale,
                "dλ/d{} at λ = {lam}: exact {d}, difference {fd}",
                m.param_names()[k]
            );
        }
    }
}

/// The crossing of `map` nearest `c` in speed, in the same direction.
fn matching(map: &bands::StabilityMap, c: &Crossing) -> f64 {
    map.crossings
        .iter()
        .filter(|x| x.direction == c.direction)
        .map(|x| x.speed)
        .min_by(|a, b| (a - c.speed).abs().total_cmp(&(b - c.speed).abs()))
        .unwrap()
}

#[test]
fn crossing_speed_derivatives_match_differences_of_rescans() {
    let m = Generated::<creep::Kernel>::new();
    let values = loaded_creep();
    let spec = ScanSpec { v_min: 1.0, v_max: 45.0, step: 0.5, tol: 0.01 };
    let family = SpeedFamily::new(&m, values.clone(), "V").unwrap();
    let map = bands::scan(&family, spec, &[], |_| {}).unwrap();
    let names = ["K_cf", "C_lf", "K_bf", "J_c", "f11"];
    let params: Vec<usize> = names.iter().map(|n| m.param(n).unwrap()).collect();
    // The first onset (body hunting), its end, and the truck-hunting onset.
    let pick = [&map.crossings[0], &map.crossings[1], map.crossings.iter().rev().find(|c| c.speed > 30.0).unwrap()];
    for c in pick {
        let exact = sensitivity::crossing_gradient(&family, (c.speed, c.eigenvalue), &params).unwrap();
        for (&k, d) in params.iter().zip(&exact) {
            let h = 1e-4 * values[k].abs();
            // Rescanned near the crossing only.
            let near = ScanSpec { v_min: c.speed - 0.75, v_max: c.speed + 0.75, ..spec };
            let rescan = |v: Vec<f64>| matching(&bands::scan(&SpeedFamily::new(&m, v, "V").unwrap(), near, &[], |_| {}).unwrap(), c);
            let fd = (rescan(shifted(&values, k, h)) - rescan(shifted(&values, k, -h))) / (2.0 * h);
            let scale = c.speed / values[k].abs();
            assert!(
                (fd - d).abs() <= 1e-3 * (d.abs() + 1e-3 * scale),
                "dV/d{} of the crossing at {} m/s: exact {d}, difference {fd}",
                m.param_names()[k],
                c.speed
            );
        }
    }
}

#[test]
fn frf_magnitude_and_rms_derivatives_match_differences() {
    let m = Generated::<car::Kernel>::new();
    let values = loaded_car();
    let names = ["K_of", "C_of", "K_cf", "J_pf", "m_s"];
    let params: Vec<usize> = names.iter().map(|n| m.param(n).unwrap()).collect();
    let sys = m.system(&values).unwrap();
    let (zf, z1) = (sys.coord("z_f").unwrap(), sys.input("z1").unwrap());
    let omega = 2.0 * std::f64::consts::PI * 1.7;
    let exact = sensitivity::frf_magnitude_gradient(&m, &values, (zf, z1), omega, &params).unwrap();
    let mag =
        |v: &[f64]| sensitivity::frf_derivative(&m.assemble_unchecked(v), &m.derivative_unchecked(v, 0), omega).unwrap().0[(zf, z1)].norm();
    for (&k, d) in params.iter().zip(&exact) {
        let h = 1e-6 * values[k].abs();
        let fd = (mag(&shifted(&values, k, h)) - mag(&shifted(&values, k, -h))) / (2.0 * h);
        assert!(
            (fd - d).abs() <= 1e-5 * (d.abs() + mag(&values) / values[k].abs()),
            "d|H|/d{}: exact {d}, difference {fd}",
            m.param_names()[k]
        );
    }
    // RMS carbody responses on class-4 track at 20 m/s.
    let p = car::Params::from_slice(&values).unwrap();
    let wheels = freightcar::car::wheels(&sys, p.l, p.a).unwrap();
    let outputs = freightcar::car::standard_outputs(&values).unwrap();
    let class = TrackClass::new(4).unwrap();
    let freqs = analysis::frf::log_sweep(0.2, 20.0, 300).unwrap();
    let exact = sensitivity::rms_gradient(&m, &values, (&wheels, &outputs), (class, 20.0, &freqs), &params).unwrap();
    let rms = |v: &[f64]| {
        let mut tr = TrackResponse::new(&m.assemble_unchecked(v), wheels.clone(), outputs.clone());
        track::random_response(&mut tr, class, 20.0, &freqs).unwrap().rms
    };
    let base = rms(&values);
    for (row, &k) in exact.iter().zip(&params) {
        let h = 1e-6 * values[k].abs();
        let (up, down) = (rms(&shifted(&values, k, h)), rms(&shifted(&values, k, -h)));
        for (o, d) in row.iter().enumerate() {
            let fd = (up[o] - down[o]) / (2.0 * h);
            assert!(
                (fd - d).abs() <= 1e-5 * (d.abs() + base[o] / values[k].abs()),
                "dRMS({})/d{}: exact {d}, difference {fd}",
                outputs[o].name,
                m.param_names()[k]
            );
        }
    }
}

/// The analysis's derivative of a speed family uses the speed parameter's own exact
/// derivative: on the free wheelset, whose roots are known in closed form only in the
/// limit, dλ/dV of every root matches a difference too.
#[test]
fn speed_derivative_of_the_wheelset_roots() {
    let m = Generated::<ws::Kernel>::new();
    let p = ws::Params { m_w: 1777.55, J_w: 1179.6, f11: 1e7, f22: 1e7, lambda: 0.2, r0: 0.4572, a0: 0.75, V: 20.0, W: 0.0 };
    let values = Generated::<ws::Kernel>::values(&p);
    let f = SpeedFamily::new(&m, values.clone(), "V").unwrap();
    let v = m.param("V").unwrap();
    for lam in stability::eigenvalues(&f, 20.0).unwrap() {
        let d = sensitivity::eigenvalue_gradient(&m, &values, lam, &[v]).unwrap()[0];
        let fd = (root_near(&m, &shifted(&values, v, 1e-5), lam) - root_near(&m, &shifted(&values, v, -1e-5), lam)) / 2e-5;
        assert!((fd - d).norm() <= 1e-5 * (d.norm() + lam.norm() / 20.0), "dλ/dV at {lam}: {d} vs {fd}");
    }
}

/// The optimisation constraints' gradients against differences of their values: the
/// least damping ratio over an operating range, of all modes and of the body modes (the active root's exact gradient)
/// and the carbody RMS on a track class, as the creep model's parameters move.
#[test]
fn optimisation_constraint_gradients_match_differences() {
    use optimize::{Constraint, Damping, TrackRms};
    let m = Generated::<creep::Kernel>::new();
    let values = loaded_creep();
    let family = SpeedFamily::new(&m, values.clone(), "V").unwrap();
    let body = freightcar::car::body_coords(&m.system(&values).unwrap()).unwrap();
    let speeds = optimize::speeds(2.0, 12.0, 1.0);
    let all = Damping { family: family.clone(), body: Vec::new(), speeds: speeds.clone(), zeta: 0.0 };
    let damping = Damping { family, body, speeds, zeta: 0.0 };
    let car_model = Generated::<car::Kernel>::new();
    let car_set = ValidSet::new(&car_model, loaded_car()).unwrap();
    let layout = freightcar::car::wheel_layout;
    let rms = TrackRms::new(&m, (&car_model, &car_set, &layout), "acc_centre", (TrackClass::new(4).unwrap(), 25.0), 1.0).unwrap();
    let vars: Vec<usize> = ["K_bf", "C_lf", "K_of", "C_of", "f11"].iter().map(|n| m.param(n).unwrap()).collect();
    let set = |v: Vec<f64>| ValidSet::new(&m, v).unwrap();
    for c in [&damping as &dyn Constraint, &all, &rms] {
        let (value, grad) = c.evaluate(&set(values.clone()), &vars).unwrap();
        for (&k, g) in vars.iter().zip(&grad) {
            let h = 1e-6 * values[k].abs();
            let fd = (c.evaluate(&set(shifted(&values, k, h)), &[]).unwrap().0 - c.evaluate(&set(shifted(&values, k, -h)), &[]).unwrap().0)
                / (2.0 * h);
            assert!(
                (fd - g).abs() <= 1e-4 * g.abs() + 1e-5 * value.abs().max(1e-3) / values[k].abs(),
                "{}: d/d{} exact {g}, difference {fd}",
                c.name(),
                m.param_names()[k]
            );
        }
    }
}
