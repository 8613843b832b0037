//! Hunting stability: kinematic wavelengths in the limit of large creep coefficients,
//! continuity of the root locus, and the critical-speed search.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::bands::{self, ScanSpec};
use analysis::stability::{self, SpeedFamily};
use analysis::{Complex, Generated};
use kernels::generated::{freight_car_13dof as base, freight_car_13dof_creep as creep, rigid_truck_creep as truck, wheelset_creep as ws};
use std::f64::consts::PI;

/// The slowest oscillatory root: the kinematic mode when creep dominates.
fn kinematic_wavelength(ev: &[Complex<f64>], v: f64) -> f64 {
    let root = ev.iter().filter(|l| l.im > 1e-9).min_by(|a, b| a.norm().total_cmp(&b.norm())).expect("an oscillatory root");
    2.0 * PI * v / root.im
}

#[test]
fn free_wheelset_approaches_klingel() {
    let (r0, a0, lambda, v): (f64, f64, f64, f64) = (0.4572, 0.75, 0.2, 20.0);
    let klingel = 2.0 * PI * (r0 * a0 / lambda).sqrt();
    let mut errors = Vec::new();
    for f in [1e6, 1e7, 1e8, 1e9] {
        let p = ws::Params { m_w: 1777.55, J_w: 1179.6, f11: f, f22: f, lambda, r0, a0, V: v, W: 0.0 };
        p.validate().unwrap();
        let m = Generated::<ws::Kernel>::new();
        let f = SpeedFamily::new(&m, Generated::<ws::Kernel>::values(&p), "V").unwrap();
        let l = kinematic_wavelength(&stability::eigenvalues(&f, v).unwrap(), v);
        errors.push((l - klingel).abs() / klingel);
    }
    assert!(errors.windows(2).all(|w| w[1] <= w[0] + 1e-12), "the error shrinks as creep grows: {errors:?}");
    assert!(errors[3] < 1e-3, "within 0.1 % at f = 1e9 N: {errors:?}");
}

#[test]
fn rigid_truck_kinematic_wavelength() {
    let (r0, a0, lambda, b, v): (f64, f64, f64, f64, f64) = (0.4572, 0.75, 0.2, 0.9145, 20.0);
    let want = 2.0 * PI * ((r0 * a0 / lambda) * (1.0 + b * b / (a0 * a0))).sqrt();
    let p = truck::Params { m_t: 5000.0, J_t: 4000.0, f11: 1e9, f22: 1e9, lambda, r0, a0, b_t: b, V: v };
    let m = Generated::<truck::Kernel>::new();
    let f = SpeedFamily::new(&m, Generated::<truck::Kernel>::values(&p), "V").unwrap();
    let l = kinematic_wavelength(&stability::eigenvalues(&f, v).unwrap(), v);
    assert!((l - want).abs() / want < 1e-3, "{l} vs {want}");
}

fn loaded_creep() -> Vec<f64> {
    let p = freightcar::data::layered::<base::Kernel, creep::Kernel>(
        (freightcar::data::LOADED_100T, "loaded_100t.toml"),
        (freightcar::data::CREEP_LOADED_100T, "creep_loaded_100t.toml"),
    )
    .unwrap();
    Generated::<creep::Kernel>::values(&p)
}

#[test]
fn root_locus_is_continuous() {
    let m = Generated::<creep::Kernel>::new();
    let p = SpeedFamily::new(&m, loaded_creep(), "V").unwrap();
    // A geometric grid (2 % steps): the creep-damped real roots move like 1/V.
    let speeds: Vec<f64> = (0..=160).map(|i| 2.0 * 1.02f64.powi(i)).collect();
    // All 2N roots (a real pair that meets and turns complex changes the count with Im ≥ 0).
    let locus: Vec<Vec<Complex<f64>>> = speeds.iter().map(|&v| stability::eigenvalues(&p, v).unwrap()).collect();
    for (k, pair) in locus.windows(2).enumerate() {
        let (a, b) = (&pair[0], &pair[1]);
        assert_eq!(a.len(), b.len());
        for l in b {
            let nearest = a.iter().map(|m| (l - m).norm()).fold(f64::INFINITY, f64::min);
            assert!(nearest <= 0.05 * l.norm() + 0.5, "root {l} at {} m/s jumped by {nearest}", speeds[k + 1]);
        }
    }
}

/// Every crossing the scan reports is a real change of stability: just below it the
/// count of unstable roots is the one before, just above it the one after (1e-6 m/s away,
/// so the polished speed is right to that), and the bands alternate with stable ranges.
/// The polishing (Newton on the exact dRe λ/dV) puts every crossing of the loaded and the
/// empty car, and of the friction car without its friction elements (whose pitch is
/// undamped and on the axis at every speed), within 2e-9 m/s of its root's zero: the root
/// nearest the crossing's eigenvalue has Re λ of opposite signs 2e-9 m/s either side,
/// solved afresh, and the reported slope has that sign change's direction. (The pitch on
/// the axis outranked the root that crosses on one side of it: the friction car's
/// crossings were the pitch's, slope 1e-45, at speeds of the rounding's choosing.)
#[test]
fn every_crossing_is_its_roots_zero_to_two_nanometres_per_second() {
    let kernel = Generated::<creep::Kernel>::new();
    let empty = {
        let p = freightcar::data::layered::<base::Kernel, creep::Kernel>(
            (freightcar::data::EMPTY_100T, "empty_100t.toml"),
            (freightcar::data::CREEP_EMPTY_100T, "creep_empty_100t.toml"),
        )
        .unwrap();
        Generated::<creep::Kernel>::values(&p)
    };
    let friction = runtime::Runtime::from_text("creep_friction.eom", freightcar::data::CREEP_FRICTION_MODEL).unwrap();
    let friction_car = runtime::Runtime::from_text("friction.eom", freightcar::data::FRICTION_MODEL).unwrap();
    let friction_base = runtime::params::parse(&friction_car, freightcar::data::FRICTION_LOADED_100T, "friction_loaded_100t.toml").unwrap();
    let friction_set = runtime::params::read_layered(
        (&friction_car, &friction_base),
        &friction,
        (freightcar::data::CREEP_LOADED_100T, "creep_loaded_100t.toml"),
    )
    .unwrap();
    let cases: [(&str, &dyn analysis::Parametric, Vec<f64>); 3] =
        [("loaded", &kernel, loaded_creep()), ("empty", &kernel, empty), ("friction (elements omitted)", &friction, friction_set.values)];
    for (car, model, values) in cases {
        let f = SpeedFamily::new(model, values, "V").unwrap();
        let map = bands::scan(&f, ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 }, &[], |_| {}).unwrap();
        assert!(!map.crossings.is_empty(), "the {car} car crosses below 60 m/s");
        let re_near = |v: f64, lam: Complex<f64>| {
            stability::eigenvalues(&f, v).unwrap().into_iter().min_by(|a, b| (a - lam).norm().total_cmp(&(b - lam).norm())).unwrap().re
        };
        for c in &map.crossings {
            let (below, above) = (re_near(c.speed - 2e-9, c.eigenvalue), re_near(c.speed + 2e-9, c.eigenvalue));
            assert!(below * above < 0.0, "{car} car at {} m/s: Re λ {below:e} below, {above:e} above", c.speed);
            assert_eq!((above - below).signum(), c.slope.signum(), "{car} car at {} m/s: slope {}", c.speed, c.slope);
        }
    }
}

#[test]
fn every_crossing_of_the_loaded_car_is_bracketed_to_a_micrometre_per_second() {
    let m = Generated::<creep::Kernel>::new();
    let p = SpeedFamily::new(&m, loaded_creep(), "V").unwrap();
    let spec = ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 };
    let map = bands::scan(&p, spec, &[], |_| {}).unwrap();
    assert!(map.crossings.len() >= 3 && map.bands.len() >= 2, "{} crossings, {} bands", map.crossings.len(), map.bands.len());
    let unstable = |v: f64| {
        let ev = stability::eigenvalues(&p, v).unwrap();
        let scale = ev.iter().map(|l| l.norm()).fold(0.0, f64::max);
        ev.iter().filter(|l| l.re > 1e-11 * scale).count()
    };
    let mut before = map.unstable[0];
    for c in &map.crossings {
        assert!(c.bracket.0 <= c.speed && c.speed <= c.bracket.1 && c.bracket.1 - c.bracket.0 <= 0.01);
        assert_eq!(unstable(c.speed - 1e-6), before, "count just below the crossing at {} m/s", c.speed);
        assert_eq!(unstable(c.speed + 1e-6), c.unstable_after, "count just above the crossing at {} m/s", c.speed);
        assert!(c.eigenvalue.re.abs() < 1e-9, "Re λ = {} at the crossing", c.eigenvalue.re);
        assert!(c.frequency_hz > 0.0 && !c.label.dominant.is_empty());
        before = c.unstable_after;
    }
    for w in map.bands.windows(2) {
        assert!(w[0].to().expect("an inner band closes") < w[1].from(1.0));
    }
}

#[test]
fn a_model_without_the_speed_parameter_is_named() {
    let m = Generated::<base::Kernel>::new();
    let p = freightcar::data::params::<base::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap();
    let e = SpeedFamily::new(&m, Generated::<base::Kernel>::values(&p), "V").unwrap_err();
    assert!(e.to_string().contains("no speed parameter `V`"), "{e}");
}
