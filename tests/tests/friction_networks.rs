//! Several friction elements on one motion in the exact stick–slip time response: wedges
//! on both sides of a bolster act on one motion, and redundant stuck constraints are the
//! normal case, not an error. Elements in parallel must act as one of their summed
//! magnitude; a loop of elements and many elements on few coordinates must run, stick
//! where their forces allow and come to rest inside the friction limits.

use analysis::request::{DriveSpec, TimeRequest};
use analysis::{Parametric, ValidSet};
use runtime::Runtime;

fn model(text: &str) -> Runtime {
    Runtime::from_text("t.eom", text).unwrap_or_else(|r| panic!("{}", r.render_plain()))
}

/// One mass on a spring driven by a sine force, with friction `frictions` (statements).
fn oscillator(frictions: &str, params: &str) -> Runtime {
    model(&format!(
        "model osc {{\n    param m: kg;\n    param k: N/m;\n{params}    coord x: m;\n    input f: N;\n    mass m on x;\n    spring k on x;\n{frictions}    force f along x;\n}}\n"
    ))
}

fn response(
    m: &Runtime,
    values: Vec<f64>,
    drive: DriveSpec,
    initial: Vec<(String, f64)>,
    duration: f64,
) -> analysis::request::TimeResponse {
    let set = ValidSet::new(m as &dyn Parametric, values).unwrap();
    TimeRequest { drive, initial, duration, dt: 1e-3, every: 1 }.run(&set, &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn two_elements_in_parallel_act_as_one_of_their_summed_magnitude() {
    let one = oscillator("    friction F on x;\n", "    param F: N;\n");
    let two = oscillator("    friction Fa on x;\n    friction Fb on x;\n", "    param Fa: N;\n    param Fb: N;\n");
    let three = oscillator(
        "    friction Fa on x;\n    friction Fb on x;\n    friction Fc on 2*x;\n",
        "    param Fa: N;\n    param Fb: N;\n    param Fc: N;\n",
    );
    // 60 N of drive against 30 + 15 N of friction (and 5 N·2 along 2x): it sticks and slips.
    let sine = DriveSpec::Sine { input: None, amplitude: 60.0, frequency: 1.2 };
    let a = response(&one, vec![1.5, 600.0, 45.0], sine.clone(), Vec::new(), 3.0);
    let b = response(&two, vec![1.5, 600.0, 30.0, 15.0], sine.clone(), Vec::new(), 3.0);
    let c = response(&three, vec![1.5, 600.0, 20.0, 15.0, 5.0], sine, Vec::new(), 3.0);
    let peak = a.history.q.iter().map(|q| q[0].abs()).fold(0.0, f64::max);
    let stuck = a.history.v.iter().filter(|v| v[0] == 0.0).count();
    assert!(peak > 0.01 && stuck > 100, "the single element sticks ({stuck} steps at rest) and slips (peak {peak} m)");
    for (name, other) in [("two in parallel", &b), ("three, one along 2x", &c)] {
        let worst = a.history.q.iter().zip(&other.history.q).map(|(x, y)| (x[0] - y[0]).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-9 * peak, "{name}: differs from one element of the summed magnitude by {worst:e} m (peak {peak:e} m)");
    }
}

#[test]
fn a_loop_of_elements_sticks_and_slips_and_rests_within_its_limits() {
    // Two masses with friction between them and from each to the ground: three elements on
    // two motions, dependent whenever all three stick.
    let m = model(
        "model loop2 {\n    param m1: kg;\n    param m2: kg;\n    param k1: N/m;\n    param k2: N/m;\n    param Fa: N;\n    param Fb: N;\n    param Fc: N;\n    coord x1: m;\n    coord x2: m;\n    mass m1 on x1;\n    mass m2 on x2;\n    spring k1 on x1;\n    spring k2 on x2 - x1;\n    friction Fa on x2 - x1;\n    friction Fb on x1;\n    friction Fc on x2;\n}\n",
    );
    let values = vec![1.0, 2.0, 400.0, 300.0, 8.0, 5.0, 6.0];
    let r = response(&m, values, DriveSpec::Free, vec![("x1".into(), 0.2), ("x2".into(), -0.1)], 6.0);
    let (q, v) = (r.history.q.last().unwrap(), r.history.v.last().unwrap());
    assert!(v.amax() <= 1e-12, "at rest at the end (to rounding, its three elements stuck): {v}");
    // At rest the springs' forces on each mass are held by the friction: at most Fb + Fa on
    // x1 and Fc + Fa on x2, and the relative spring force at most Fa + Fb + Fc across.
    let f1 = -400.0 * q[0] + 300.0 * (q[1] - q[0]);
    let f2 = -300.0 * (q[1] - q[0]);
    assert!(f1.abs() <= 13.0 * (1.0 + 1e-9) && f2.abs() <= 14.0 * (1.0 + 1e-9), "rest at {q}: forces {f1} and {f2} N");
    let moved = r.history.q.iter().filter(|q| (q[0] - 0.2).abs() > 1e-3).count();
    assert!(moved > 10, "it moved before resting");
}

#[test]
fn two_hundred_elements_on_ten_coordinates_run() {
    let mut text = String::from("model many {\n    param m: kg;\n    param k: N/m;\n    param F: N;\n");
    for i in 0..10 {
        text.push_str(&format!("    coord x{i}: m;\n    mass m on x{i};\n    spring k on x{i};\n"));
    }
    for e in 0..200 {
        let (i, j) = (e % 10, (e / 10 + e % 10 + 1) % 10);
        let delta = if i == j { format!("x{i}") } else { format!("x{i} - x{j}") };
        text.push_str(&format!("    friction F on {delta};\n"));
    }
    text.push_str("}\n");
    let m = model(&text);
    let initial: Vec<(String, f64)> = (0..10).map(|i| (format!("x{i}"), 0.01 * (i as f64 - 4.5))).collect();
    let r = response(&m, vec![1.0, 1e4, 0.5], DriveSpec::Free, initial, 0.1);
    assert!(r.history.q.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn random_splits_of_one_element_act_as_it() {
    // Seeded random splits of 45 N of friction on x into 2–5 elements on c·x (magnitude
    // F_e/|c_e| each, so that their forces on x sum to 45 N), coefficients of either sign:
    // each run equals the one element's under the same sticking and slipping drive.
    let one = oscillator("    friction F on x;\n", "    param F: N;\n");
    let sine = DriveSpec::Sine { input: None, amplitude: 60.0, frequency: 1.2 };
    let reference = response(&one, vec![1.5, 600.0, 45.0], sine.clone(), Vec::new(), 2.0);
    let peak = reference.history.q.iter().map(|q| q[0].abs()).fold(0.0, f64::max);
    let mut seed: u64 = 0x5eed_f41c;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..6 {
        let n = 2 + (next() * 4.0) as usize;
        let shares: Vec<f64> = (0..n).map(|_| 0.2 + next()).collect();
        let total: f64 = shares.iter().sum();
        let (mut frictions, mut params, mut values) = (String::new(), String::new(), vec![1.5, 600.0]);
        for (e, share) in shares.iter().enumerate() {
            let c = (0.5 + 2.0 * next()) * if next() < 0.5 { -1.0 } else { 1.0 };
            frictions.push_str(&format!("    friction F{e} on {c:?}*x;\n"));
            params.push_str(&format!("    param F{e}: N;\n"));
            values.push(45.0 * share / total / c.abs());
        }
        let split = oscillator(&frictions, &params);
        let r = response(&split, values, sine.clone(), Vec::new(), 2.0);
        let worst = reference.history.q.iter().zip(&r.history.q).map(|(x, y)| (x[0] - y[0]).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-9 * peak, "case {case}, {n} elements: {worst:e} m from the one element (peak {peak:e} m)");
    }
}
