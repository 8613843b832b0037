//! Limit cycles (analysis::limit_cycle) against closed forms: a single wheelset whose
//! conicity is a table of its lateral amplitude. Harmonically linearised at amplitude A
//! it is the linear wheelset at λ(A), so each limit cycle's speed is the wheelset's
//! linear critical speed at that conicity, derived here from Routh–Hurwitz on its
//! characteristic quartic; stated in its yaw amplitude, the law solved with the mode.

use analysis::bands::ScanSpec;
use analysis::limit_cycle::{self, DiagramSpec};
use analysis::{Parametric, ValidSet};
use nalgebra::DVector;
use runtime::Runtime;

fn wheelset() -> (Runtime, runtime::params::ParamFile) {
    let root = xtask::workspace_root();
    let rt = Runtime::load(&root.join("tests/models/hunting_wheelset.eom")).unwrap_or_else(|e| panic!("{e:?}"));
    let file = runtime::params::load(&rt, &root.join("tests/models/hunting_wheelset.toml")).unwrap();
    (rt, file)
}

/// The critical speed of the wheelset m ÿ + (2f22/V) ẏ + k_y y − 2 f22 ψ = 0,
/// J ψ̈ + (2 f11 a0²/V) ψ̇ + k_ψ ψ + (2 f11 a0 λ/r0) y = 0. Its characteristic polynomial
/// is (m s² + α s/V + k_y)(J s² + β s/V + k_ψ) + 4 f11 f22 a0 λ/r0 with α = 2 f22,
/// β = 2 f11 a0², i.e. a4 s⁴ + a3 s³ + a2 s² + a1 s + a0 with a4 = mJ, a3 = P/V,
/// a2 = Q + αβ/V², a1 = R/V, a0 = k_y k_ψ + 4 f11 f22 a0 λ/r0, P = mβ + Jα,
/// Q = m k_ψ + J k_y, R = α k_ψ + β k_y. Routh–Hurwitz for a quartic with positive
/// coefficients: stable iff a3 a2 a1 − a4 a1² − a3² a0 > 0; times V² that is
/// P R Q + P R αβ/V² − mJ R² − P² a0, which falls through zero at
/// V² = P R αβ / (mJ R² + P² a0 − P R Q).
fn critical_speed(p: &[f64], lambda: f64) -> f64 {
    let [m, j, ky, kp, f11, f22, _, r0, a0] = [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8]];
    let (alpha, beta) = (2.0 * f22, 2.0 * f11 * a0 * a0);
    let (pp, q, r) = (m * beta + j * alpha, m * kp + j * ky, alpha * kp + beta * ky);
    let c0 = ky * kp + 4.0 * f11 * f22 * a0 * lambda / r0;
    (pp * r * alpha * beta / (m * j * r * r + pp * pp * c0 - pp * r * q)).sqrt()
}

const SCAN: ScanSpec = ScanSpec { v_min: 5.0, v_max: 150.0, step: 2.5, tol: 0.01 };

#[test]
fn each_limit_cycle_is_the_routh_hurwitz_critical_speed_at_its_conicity() {
    let (rt, file) = wheelset();
    assert_eq!(file.laws.len(), 1);
    let law = &file.laws[0];
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let amplitudes: Vec<f64> = law.points.iter().map(|p| p.0).filter(|a| *a > 0.0).collect();
    let spec = DiagramSpec { speed: "V", reference: DVector::from_vec(vec![1.0, 0.0]), amplitudes, laws: &file.laws, scan: SCAN };
    let d = limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    assert_eq!(d.points.len(), spec.amplitudes.len(), "one limit cycle per amplitude: {:?}", d.points);
    for point in &d.points {
        let exact = critical_speed(&file.values, law.value(point.amplitude));
        assert!((point.speed / exact - 1.0).abs() <= 1e-9, "A {}: {} m/s, Routh–Hurwitz {exact} m/s", point.amplitude, point.speed);
        assert!(point.onset && point.mode.eigenvalue.re.abs() <= 1e-9 * point.mode.eigenvalue.im);
    }
    // Conicity rising with amplitude lowers the critical speed: an unstable cycle; falling, stable.
    let stable: Vec<Option<bool>> = d.points.iter().map(|p| p.stable()).collect();
    assert_eq!(stable, [Some(false), Some(false), Some(true), Some(true)], "{:?}", d.points);
    assert_eq!(d.branches, vec![vec![0, 1, 2, 3]]);
    let linear = critical_speed(&file.values, law.at_rest());
    assert!((d.linear_critical.unwrap() / linear - 1.0).abs() <= 1e-9, "linear {:?} vs {linear}", d.linear_critical);
    let lowest = d.nonlinear_critical().unwrap();
    assert_eq!(lowest.amplitude, 0.004);
    assert!(lowest.speed < 0.6 * linear, "the branch bends back below the linear critical speed");
}

/// The wheelset's diagram in its yaw amplitude B, the conicity a law of its lateral
/// amplitude: the law is solved with the mode (limit_cycle, quasi_linear::with_laws). At
/// the Routh–Hurwitz boundary s = jω with ω² = a1/a3 = R/P (P, R as in
/// [`critical_speed`], independent of λ), and the lateral row gives |y/ψ| =
/// 2 f22 / |k_y − mω² + jαω/V|; so each cycle is the fixed point X = B·|y/ψ|(λ(X), V),
/// V = V_c(λ(X)). Checked to 1e-9: the speed, the mode's lateral amplitude and the
/// law's value in the mode.
#[test]
fn a_law_of_another_coordinate_is_solved_with_the_mode() {
    let (rt, file) = wheelset();
    let law = &file.laws[0];
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let p = &file.values;
    let (m, ky, f11, f22, a0) = (p[0], p[2], p[4], p[5], p[8]);
    let (alpha, beta) = (2.0 * f22, 2.0 * f11 * a0 * a0);
    let omega = ((alpha * p[3] + beta * ky) / (m * beta + p[1] * alpha)).sqrt();
    let ratio = |v: f64| 2.0 * f22 / nalgebra::Complex::new(ky - m * omega * omega, alpha * omega / v).norm();
    let spec = DiagramSpec {
        speed: "V",
        reference: DVector::from_vec(vec![0.0, 1.0]),
        amplitudes: vec![0.001, 0.002, 0.003, 0.004, 0.005],
        laws: &file.laws,
        scan: SCAN,
    };
    let d = limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    assert_eq!(d.points.len(), spec.amplitudes.len(), "one limit cycle per amplitude: {:?}", d.points);
    for point in &d.points {
        let x = point.mode.shape[0].norm();
        let lambda = law.value(x);
        assert!((point.mode.shape[1].norm() / point.amplitude - 1.0).abs() <= 1e-12, "the yaw amplitude is the stated one");
        assert!(
            (point.mode.laws[0] / lambda - 1.0).abs() <= 1e-9,
            "B {}: λ {} in the mode, λ(X) {lambda}",
            point.amplitude,
            point.mode.laws[0]
        );
        let exact = critical_speed(p, lambda);
        assert!((point.speed / exact - 1.0).abs() <= 1e-9, "B {}: {} m/s, Routh–Hurwitz at λ(X) {exact} m/s", point.amplitude, point.speed);
        let closed = point.amplitude * ratio(exact);
        assert!((x / closed - 1.0).abs() <= 1e-9, "B {}: X {x} m, closed form {closed} m", point.amplitude);
        assert!((point.mode.frequency_hz() * 2.0 * std::f64::consts::PI / omega - 1.0).abs() <= 1e-9);
    }
    assert!(d.points.windows(2).any(|w| w[0].speed != w[1].speed), "the laws moved the speeds: {:?}", d.points);
}

/// A law solved with the mode needs the matrices affine in its parameter: a law on the
/// contact half-spacing a0 (in a0² of the yaw damping) of the lateral amplitude, with the
/// yaw stated, is refused by name; and bad amplitude grids are refused.
#[test]
fn a_law_the_balance_cannot_solve_and_bad_amplitudes_are_refused() {
    let (rt, file) = wheelset();
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let a0 = analysis::amplitude::AmplitudeLaw::new(
        (rt.param("a0").unwrap(), "a0"),
        (0, "y"),
        vec![(0.0, 0.7), (0.01, 0.8)],
        analysis::amplitude::Interpolation::Linear,
    )
    .unwrap();
    let laws = [a0];
    let spec = DiagramSpec { speed: "V", reference: DVector::from_vec(vec![0.0, 1.0]), amplitudes: vec![0.001], laws: &laws, scan: SCAN };
    let e = limit_cycle::diagram(&set, &spec, |_| {}).unwrap_err().to_string();
    assert!(e.contains("`a0` (a law of `y`)") && e.contains("affine") && e.contains("--of y"), "{e}");
    for bad in [vec![], vec![0.0], vec![0.002, 0.001], vec![f64::NAN]] {
        let spec = DiagramSpec { amplitudes: bad.clone(), reference: DVector::from_vec(vec![1.0, 0.0]), laws: &file.laws, ..spec.clone() };
        assert!(limit_cycle::diagram(&set, &spec, |_| {}).is_err(), "{bad:?}");
    }
}

/// The largest |y| over the last `tail` seconds of a free response from `y0` at speed `v`,
/// the conicity by its instantaneous law.
fn settled_amplitude(rt: &Runtime, file: &runtime::params::ParamFile, v: f64, y0: f64, (duration, tail): (f64, f64)) -> f64 {
    let mut values = file.values.clone();
    values[rt.param("V").unwrap()] = v;
    let set = ValidSet::new(rt, values).unwrap();
    let dt = 2.5e-4;
    let steps = (duration / dt) as usize;
    let (hist, _) = analysis::time::response_with_laws(
        &set,
        &file.laws,
        &analysis::time::Drive::Free,
        DVector::from_vec(vec![y0, 0.0]),
        (dt, steps, 1),
    )
    .unwrap();
    hist.t.iter().zip(&hist.q).filter(|(t, _)| **t >= duration - tail).map(|(_, q)| q[0].abs()).fold(0.0, f64::max)
}

#[test]
fn the_time_response_settles_on_the_stable_limit_cycles() {
    let (rt, file) = wheelset();
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let spec = DiagramSpec {
        speed: "V",
        reference: DVector::from_vec(vec![1.0, 0.0]),
        amplitudes: vec![0.005, 0.006, 0.007],
        laws: &file.laws,
        scan: SCAN,
    };
    let d = limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    for p in &d.points {
        assert_eq!(p.stable(), Some(true), "{p:?}");
        // From above and from below the cycle (both inside its basin, above the unstable branch at 4 mm).
        for y0 in [1.3 * p.amplitude, 0.9 * p.amplitude] {
            let settled = settled_amplitude(&rt, &file, p.speed, y0, (60.0, 1.0));
            let error = settled / p.amplitude - 1.0;
            eprintln!(
                "V {:.3} m/s from {y0:.4} m: settled {settled:.5} m, harmonic balance {} m ({:+.1} %)",
                p.speed,
                p.amplitude,
                100.0 * error
            );
            assert!(error.abs() <= 0.10, "V {} m/s: time domain {settled} m, harmonic balance {} m", p.speed, p.amplitude);
        }
    }
}

#[test]
fn optimize_maximises_the_nonlinear_critical_speed_of_the_closed_form() {
    let (rt, file) = wheelset();
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let family = analysis::stability::SpeedFamily::of(set, "V").unwrap();
    let amplitudes = vec![0.002, 0.004, 0.006, 0.008];
    let vars = vec![optimize::Variable::parse("k_y=2e5:5e6", rt.param_names(), &file.values).unwrap()];
    let over =
        optimize::OverAmplitudes { reference: DVector::from_vec(vec![1.0, 0.0]), amplitudes: amplitudes.clone(), laws: file.laws.clone() };
    let problem =
        optimize::Problem { family, vars, scan: SCAN, body: vec![], constraints: vec![], at_amplitude: None, over_amplitudes: Some(over) };
    let o = optimize::solve(&problem, (2, 30, 0), |_| {}).unwrap();
    // The objective: the lowest closed-form critical speed over the amplitudes' conicities.
    let lowest = |k_y: f64| -> f64 {
        let mut p = file.values.clone();
        p[2] = k_y;
        amplitudes.iter().map(|a| critical_speed(&p, file.laws[0].value(*a))).fold(f64::INFINITY, f64::min)
    };
    assert!((o.base.speed / lowest(1e6) - 1.0).abs() <= 1e-9, "base {} vs {}", o.base.speed, lowest(1e6));
    let best = o.best_run().unwrap();
    let k_y = best.end.design[0];
    // It rises with k_y here: the optimum is the upper bound.
    assert!((k_y / 5e6 - 1.0).abs() <= 1e-5, "k_y {k_y}");
    assert!((best.end.speed / lowest(k_y) - 1.0).abs() <= 1e-9, "{} vs {}", best.end.speed, lowest(k_y));
    let h = 1e-3 * k_y;
    let exact = (lowest(k_y + h) - lowest(k_y - h)) / (2.0 * h);
    assert!((best.end.speed_gradient[0] / exact - 1.0).abs() <= 1e-5, "gradient {} vs {exact}", best.end.speed_gradient[0]);
}

/// With friction: one mass whose damping falls with speed, with Coulomb friction
/// (tests/models/self_excited_friction.eom). Its limit cycle of amplitude A at
/// V* = (c0 + 4F/(π ωn A))/a is unstable (the friction's equivalent damping falls as the
/// amplitude grows); the exact stick–slip time response at V* shows it: from 10 % above A
/// the oscillation grows, from 10 % below it decays.
#[test]
fn the_friction_limit_cycle_separates_growth_from_decay_in_the_time_domain() {
    let root = xtask::workspace_root();
    let rt = Runtime::load(&root.join("tests/models/self_excited_friction.eom")).unwrap();
    let file = runtime::params::load(&rt, &root.join("tests/models/self_excited_friction.toml")).unwrap();
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let spec = DiagramSpec {
        speed: "V",
        reference: DVector::from_vec(vec![1.0]),
        amplitudes: vec![0.005, 0.01, 0.02],
        laws: &[],
        scan: ScanSpec { v_min: 0.0, v_max: 80.0, step: 2.0, tol: 0.01 },
    };
    let d = limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    assert_eq!(d.points.len(), 3, "{:?}", d.points);
    let (m, k, c0, a, f) = (file.values[0], file.values[1], file.values[2], file.values[3], file.values[4]);
    let wn = (k / m).sqrt();
    for p in &d.points {
        let exact = (c0 + 4.0 * f / (std::f64::consts::PI * wn * p.amplitude)) / a;
        assert!((p.speed / exact - 1.0).abs() <= 1e-9, "{} vs {exact}", p.speed);
        assert_eq!(p.stable(), Some(false));
        let mut values = file.values.clone();
        values[rt.param("V").unwrap()] = p.speed;
        let set = ValidSet::new(&rt, values).unwrap();
        let sys = set.checked().unwrap();
        let last_peak = |x0: f64| -> f64 {
            let (dt, duration) = (1e-3, 3.0);
            let (h, _) = analysis::time::response_from(
                &sys,
                &set.friction(),
                &analysis::time::Drive::Free,
                Some(DVector::from_vec(vec![x0])),
                (dt, (duration / dt) as usize, 1),
            )
            .unwrap();
            h.t.iter().zip(&h.q).filter(|(t, _)| **t >= duration - 0.5).map(|(_, q)| q[0].abs()).fold(0.0, f64::max)
        };
        let (above, below) = (last_peak(1.1 * p.amplitude), last_peak(0.9 * p.amplitude));
        assert!(above > 1.1 * p.amplitude, "A {}: from 10 % above, {above} after 3 s (it should grow)", p.amplitude);
        assert!(below < 0.9 * p.amplitude, "A {}: from 10 % below, {below} after 3 s (it should decay)", p.amplitude);
    }
}

/// The amplitude of the first harmonic of `y(t)` over the whole periods between its first
/// and last upward zero crossing after `from` (the period from those crossings), and its
/// frequency, Hz.
fn first_harmonic(t: &[f64], y: &[f64], from: f64) -> (f64, f64) {
    let up: Vec<f64> = (1..t.len())
        .filter(|&i| t[i - 1] >= from && y[i - 1] < 0.0 && y[i] >= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (-y[i - 1]) / (y[i] - y[i - 1]))
        .collect();
    let (t0, t1) = (up[0], up[up.len() - 1]);
    let periods = (up.len() - 1) as f64;
    let w = 2.0 * std::f64::consts::PI * periods / (t1 - t0);
    let (mut a, mut b) = (0.0, 0.0);
    for i in 1..t.len() {
        if t[i - 1] >= t0 && t[i] <= t1 {
            let (tm, ym, h) = (0.5 * (t[i] + t[i - 1]), 0.5 * (y[i] + y[i - 1]), t[i] - t[i - 1]);
            a += ym * (w * tm).cos() * h;
            b += ym * (w * tm).sin() * h;
        }
    }
    (2.0 / (t1 - t0) * a.hypot(b), w / (2.0 * std::f64::consts::PI))
}

/// The friction car (the creep model with its ten friction elements, constant conicity,
/// empty): each stable limit cycle of the fore truck's lateral amplitude found by the
/// diagram is where the exact stick–slip time response settles — from 20 % above it, the
/// first harmonic of y_sf over the last 10 s of 60 s is within 10 % of the cycle's
/// amplitude, at three speeds on the branch (7, 8, 9 mm: +3.0, +4.4, +8.2 % measured; at
/// 10 mm it is +11.9 %, the one harmonic's error growing with the amplitude). Release only
/// (`.ci/run`): about 20 s there, many minutes in a debug build.
#[test]
#[ignore = "release: cargo test --release -p tests --test limit_cycle -- --ignored (in .ci/run)"]
fn the_friction_cars_stable_cycles_are_where_the_time_response_settles() {
    friction_car_cycles_settle("freightcar/data/creep_empty_100t.toml", &[0.007, 0.008, 0.009]);
}

/// The empty friction car under the creep set `creep`: each stable cycle at `amplitudes`
/// of y_sf, against the first harmonic of the time response from 20 % above it.
fn friction_car_cycles_settle(creep_set: &str, amplitudes: &[f64]) {
    let root = xtask::workspace_root();
    let creep = Runtime::load(&root.join("freightcar/models/freight_car_13dof_creep_friction.eom")).unwrap();
    let file = empty_friction_car_set(&creep, &std::fs::read_to_string(root.join(creep_set)).unwrap());
    let sys = ValidSet::new(&creep, file.values.clone()).unwrap().system();
    let k = sys.coord("y_sf").unwrap();
    let d = friction_car_diagram(&creep, &file, amplitudes);
    for p in d.points.iter().filter(|p| p.stable() == Some(true)) {
        let mut values = file.values.clone();
        values[creep.param("V").unwrap()] = p.speed;
        let s = ValidSet::new(&creep, values).unwrap();
        let mut q0 = DVector::zeros(sys.n());
        q0[k] = 1.2 * p.amplitude;
        let (dt, duration) = (1e-3, 60.0);
        let free = analysis::time::Drive::Free;
        let (h, _) = if file.laws.is_empty() {
            analysis::time::response_from(&s.checked().unwrap(), &s.friction(), &free, Some(q0), (dt, (duration / dt) as usize, 5)).unwrap()
        } else {
            analysis::time::response_with_laws(&s, &file.laws, &free, q0, (dt, (duration / dt) as usize, 5)).unwrap()
        };
        let y: Vec<f64> = h.q.iter().map(|q| q[k]).collect();
        let (amplitude, hz) = first_harmonic(&h.t, &y, duration - 10.0);
        let error = amplitude / p.amplitude - 1.0;
        eprintln!(
            "{creep_set}: V {:.3} m/s: time domain {amplitude:.5} m at {hz:.3} Hz, harmonic balance {} m at {:.3} Hz ({:+.1} %)",
            p.speed,
            p.amplitude,
            p.mode.frequency_hz(),
            100.0 * error
        );
        assert!(error.abs() <= 0.10, "V {} m/s: time domain {amplitude} m, harmonic balance {} m", p.speed, p.amplitude);
    }
}

/// The empty friction car with each truck's conicity a table of its own lateral amplitude
/// (the worn table; the bundled model's one λ split here into `lambda` for the fore
/// truck and `lambda_a` for the aft, by rewriting its text): the aft truck's law is
/// solved with the mode (the diagram states y_sf). Each stable cycle's law value is the
/// table at y_sa's amplitude in its mode (to 1e-9), and the stick–slip time response
/// started on its mode shape 20 % above settles with both trucks hunting (y_sa within
/// 15 % of y_sf: +2.5, +2.1, +10.4 % measured) at an amplitude *above* the balance's:
/// +23.9 / +10.7 / +7.8 % at 7, 9,
/// 10 mm measured, the harmonic balance's one harmonic being coarse on this steep table
/// (the constant-conicity car is within +3 to +8 %, above). Asserted: 0 to +30 %.
/// Release only (`.ci/run`).
#[test]
#[ignore = "release: cargo test --release -p tests --test limit_cycle -- --ignored (in .ci/run)"]
fn each_trucks_conicity_of_its_own_amplitude_in_the_friction_car() {
    let root = xtask::workspace_root();
    let text = std::fs::read_to_string(root.join("freightcar/models/freight_car_13dof_creep_friction.eom")).unwrap();
    let per_truck = per_truck_conicity(&text);
    let creep = Runtime::from_text("per_truck.eom", &per_truck).unwrap_or_else(|e| panic!("{}", e.render_plain()));
    let worn = std::fs::read_to_string(root.join("freightcar/data/creep_empty_100t_worn_table.toml")).unwrap();
    let fore = &worn[worn.find("[lambda]").unwrap()..worn.find("[meta]").unwrap()];
    let aft = fore.replace("[lambda]", "[lambda_a]").replace("of = \"y_sf\"", "of = \"y_sa\"");
    let both = worn.replace("[meta]", &format!("{aft}[meta]"));
    let file = empty_friction_car_set(&creep, &both);
    assert_eq!(file.laws.iter().map(|l| l.of.as_str()).collect::<Vec<_>>(), ["y_sf", "y_sa"]);
    let sys = ValidSet::new(&creep, file.values.clone()).unwrap().system();
    let (k, ka) = (sys.coord("y_sf").unwrap(), sys.coord("y_sa").unwrap());
    let d = friction_car_diagram(&creep, &file, &[0.007, 0.009, 0.010]);
    assert_eq!(d.in_mode.iter().map(|l| l.name.as_str()).collect::<Vec<_>>(), ["lambda_a"]);
    for p in d.points.iter().filter(|p| p.stable() == Some(true)) {
        let in_mode = file.laws[1].value(p.mode.shape[ka].norm());
        assert!(
            (p.mode.laws[0] / in_mode - 1.0).abs() <= 1e-9,
            "λ_a {} in the mode, the table at y_sa's amplitude {in_mode}",
            p.mode.laws[0]
        );
        let mut values = file.values.clone();
        values[creep.param("V").unwrap()] = p.speed;
        let s = ValidSet::new(&creep, values).unwrap();
        let q0 = p.mode.shape.map(|c| 1.2 * c.re);
        let (dt, duration) = (1e-3, 60.0);
        let (h, _) =
            analysis::time::response_with_laws(&s, &file.laws, &analysis::time::Drive::Free, q0, (dt, (duration / dt) as usize, 5))
                .unwrap();
        let along = |c: usize| -> Vec<f64> { h.q.iter().map(|q| q[c]).collect() };
        let (fore, hz) = first_harmonic(&h.t, &along(k), duration - 10.0);
        let (aft, _) = first_harmonic(&h.t, &along(ka), duration - 10.0);
        let error = fore / p.amplitude - 1.0;
        eprintln!(
            "per-truck worn conicity: V {:.3} m/s: time domain y_sf {fore:.5} m, y_sa {aft:.5} m at {hz:.3} Hz; harmonic balance {} m at {:.3} Hz ({:+.1} %)",
            p.speed,
            p.amplitude,
            p.mode.frequency_hz(),
            100.0 * error
        );
        assert!((0.0..=0.30).contains(&error), "V {} m/s: time domain {fore} m, harmonic balance {} m", p.speed, p.amplitude);
        assert!((aft / fore - 1.0).abs() <= 0.15, "both trucks hunt: y_sf {fore} m, y_sa {aft} m");
    }
}

/// The empty friction car's set (friction_empty_100t.toml) under the creep set `creep_text`,
/// for the creep friction model `creep`.
fn empty_friction_car_set(creep: &Runtime, creep_text: &str) -> runtime::params::ParamFile {
    let root = xtask::workspace_root();
    let car = Runtime::load(&root.join("freightcar/models/freight_car_13dof_friction.eom")).unwrap();
    let base =
        runtime::params::parse(&car, &std::fs::read_to_string(root.join("freightcar/data/friction_empty_100t.toml")).unwrap(), "car")
            .unwrap();
    runtime::params::read_layered((&car, &base), creep, (creep_text, "creep")).unwrap()
}

/// The friction car's diagram at `amplitudes` of y_sf over 1–40 m/s, with at least three
/// stable cycles.
fn friction_car_diagram(creep: &Runtime, file: &runtime::params::ParamFile, amplitudes: &[f64]) -> limit_cycle::Diagram {
    let set = ValidSet::new(creep, file.values.clone()).unwrap();
    let sys = set.system();
    let spec = DiagramSpec {
        speed: "V",
        reference: analysis::quasi_linear::one_coordinate(sys.n(), sys.coord("y_sf").unwrap()),
        amplitudes: amplitudes.to_vec(),
        laws: &file.laws,
        scan: ScanSpec { v_min: 1.0, v_max: 40.0, step: 0.5, tol: 0.01 },
    };
    let d = limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    let stable = d.points.iter().filter(|p| p.stable() == Some(true)).count();
    assert!(stable >= 3, "three stable cycles: {:?}", d.points.iter().map(|p| (p.amplitude, p.speed, p.stable())).collect::<Vec<_>>());
    d
}

/// The creep friction model's text with the aft truck's conicity its own parameter
/// `lambda_a` (declared after `lambda`; the four creep statements of the aft wheelsets use it).
fn per_truck_conicity(text: &str) -> String {
    let declared =
        text.replacen("    param lambda: 1;\n", "    param lambda: 1;\n    /// the aft truck's conicity\n    param lambda_a: 1;\n", 1);
    let mut changed = 0;
    let lines: Vec<String> = declared
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("force") && (l.contains("y_lead_a") || l.contains("y_trail_a")) && l.contains("lambda") {
                changed += 1;
                l.replace("lambda", "lambda_a")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert_eq!(changed, 4, "the aft truck's four creep statements");
    lines.join("\n")
}

/// Friction and an amplitude law together: the closed-form mass with its stiffness a
/// table of its amplitude. Harmonically linearised, its cycle of amplitude A is at
/// V* = (c0 + 4F/(π ωn(A) A))/a with ωn(A) = sqrt(k(A)/m) (to 1e-9); the stick–slip time
/// response with k by its instantaneous law separates growth from decay there (10 % above
/// grows, 10 % below decays); and a law that holds k at its value changes nothing (the
/// run equals the one without it to 1e-9).
#[test]
fn friction_and_a_law_together_keep_the_closed_form() {
    let root = xtask::workspace_root();
    let rt = Runtime::load(&root.join("tests/models/self_excited_friction.eom")).unwrap();
    let file = runtime::params::load(&rt, &root.join("tests/models/self_excited_friction.toml")).unwrap();
    let (m, c0, a, f) = (file.values[0], file.values[2], file.values[3], file.values[4]);
    let law = |table: Vec<(f64, f64)>| {
        analysis::amplitude::AmplitudeLaw::new((1, "k"), (0, "x"), table, analysis::amplitude::Interpolation::Linear).unwrap()
    };
    let stiffening = law(vec![(0.0, 800.0), (0.01, 900.0), (0.03, 1400.0)]);
    let set = ValidSet::new(&rt, file.values.clone()).unwrap();
    let laws = [stiffening.clone()];
    let spec = DiagramSpec {
        speed: "V",
        reference: DVector::from_vec(vec![1.0]),
        amplitudes: vec![0.005, 0.01, 0.02],
        laws: &laws,
        scan: ScanSpec { v_min: 0.0, v_max: 80.0, step: 2.0, tol: 0.01 },
    };
    let d = limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    assert_eq!(d.points.len(), 3, "{:?}", d.points);
    let (dt, duration) = (1e-3, 3.0);
    for p in &d.points {
        let wn = (stiffening.value(p.amplitude) / m).sqrt();
        let exact = (c0 + 4.0 * f / (std::f64::consts::PI * wn * p.amplitude)) / a;
        assert!((p.speed / exact - 1.0).abs() <= 1e-9, "{} vs {exact}", p.speed);
        let mut values = file.values.clone();
        values[rt.param("V").unwrap()] = p.speed;
        let s = ValidSet::new(&rt, values).unwrap();
        let last_peak = |x0: f64| -> f64 {
            let (h, _) = analysis::time::response_with_laws(
                &s,
                &laws,
                &analysis::time::Drive::Free,
                DVector::from_vec(vec![x0]),
                (dt, (duration / dt) as usize, 1),
            )
            .unwrap();
            h.t.iter().zip(&h.q).filter(|(t, _)| **t >= duration - 0.5).map(|(_, q)| q[0].abs()).fold(0.0, f64::max)
        };
        let (above, below) = (last_peak(1.1 * p.amplitude), last_peak(0.9 * p.amplitude));
        assert!(above > 1.1 * p.amplitude && below < 0.9 * p.amplitude, "A {}: from above {above}, from below {below}", p.amplitude);
    }
    // A law at the set's own value: the same stick–slip run as without it (to the rounding
    // of the instantaneous law's solve, which holds the constant to about 1e-13).
    let flat = [law(vec![(0.0, file.values[1]), (0.01, file.values[1])])];
    let free = analysis::time::Drive::Free;
    let (with, _) = analysis::time::response_with_laws(&set, &flat, &free, DVector::from_vec(vec![0.01]), (dt, 2000, 1)).unwrap();
    let (without, _) =
        analysis::time::response_from(&set.checked().unwrap(), &set.friction(), &free, Some(DVector::from_vec(vec![0.01])), (dt, 2000, 1))
            .unwrap();
    let gap = with.q.iter().zip(&without.q).map(|(a, b)| (a[0] - b[0]).abs()).fold(0.0, f64::max);
    assert!(with.q.len() == without.q.len() && gap <= 1e-9 * 0.01, "the runs differ by {gap} m");
}
