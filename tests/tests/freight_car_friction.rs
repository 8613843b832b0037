//! The friction freight car (freightcar/models/freight_car_13dof_friction.eom): the 13-DOF
//! car's linear system, exactly, plus the dry friction of its trucks; and its describing-
//! function FRFs against the steady state of the nonlinear (stick–slip) time response.

use analysis::time::{self, Drive};
use analysis::{Parametric, ValidSet, harmonic};
use model_spec::compile_path;
use runtime::Runtime;

fn root(rel: &str) -> std::path::PathBuf {
    xtask::workspace_root().join(rel)
}

#[test]
fn the_friction_car_is_the_thirteen_dof_car_plus_ten_friction_elements() {
    let car = compile_path(&root("model_spec/models/freight_car_13dof.eom")).unwrap();
    let fr = compile_path(&root("freightcar/models/freight_car_13dof_friction.eom")).unwrap_or_else(|r| panic!("{}", r.render_plain()));
    // The friction parameters come after the car's, so every polynomial means the same.
    let names = |m: &model_spec::Model| m.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fr.model)[..car.model.params.len()], names(&car.model)[..]);
    for (k, (x, y)) in car.system.matrices().into_iter().zip(fr.system.matrices()).enumerate() {
        assert_eq!(x, y, "{} differs", ["M", "C", "K", "B0", "B1"][k]);
    }
    assert_eq!(fr.model.frictions().count(), 10);
    assert_eq!(fr.model.friction_labels()[..5], ["wedges_left_f", "wedges_right_f", "wedges_lateral_f", "warp_f", "centre_plate_f"]);
}

/// The steady amplitude (half the range over the last half second) of z_f and θ_f under
/// a sine of `amp` m at `hz` in z1, by the stick–slip time response, and by the
/// describing function.
fn amplitudes(set: &ValidSet, amp: f64, hz: f64) -> ([f64; 2], [f64; 2]) {
    let sys = set.checked().unwrap();
    let (zf, th) = (sys.coord("z_f").unwrap(), sys.coord("theta_f").unwrap());
    let z1 = sys.input("z1").unwrap();
    let (dt, duration) = (1e-3, 40.0);
    let drive = Drive::Sine { input: z1, amplitude: amp, frequency: hz };
    let (hist, _) = time::response_with_friction(&sys, &set.friction(), &drive, dt, (duration / dt) as usize, 1).unwrap();
    let last = |i: usize| {
        let xs: Vec<f64> = hist.t.iter().zip(&hist.q).filter(|(t, _)| **t >= duration - 4.0).map(|(_, q)| q[i]).collect();
        (xs.iter().cloned().fold(f64::MIN, f64::max) - xs.iter().cloned().fold(f64::MAX, f64::min)) / 2.0
    };
    let h = harmonic::response(&sys, &set.outputs(), &set.friction(), "z1", amp, &["z_f".into(), "theta_f".into()], vec![hz]).unwrap();
    ([last(zf), last(th)], [h.response.h[0][0].norm() * amp, h.response.h[1][0].norm() * amp])
}

#[test]
fn describing_functions_of_the_loaded_friction_car_are_within_ten_percent_of_the_time_response() {
    let rt = Runtime::load(&root("freightcar/models/freight_car_13dof_friction.eom")).unwrap();
    let text = std::fs::read_to_string(root("freightcar/data/friction_loaded_100t.toml")).unwrap();
    let values = runtime::params::parse(&rt, &text, "friction_loaded_100t.toml").unwrap().values;
    let set = ValidSet::new(&rt, values).unwrap();
    assert_eq!(rt.param_names().len(), 57);
    // Rail dips of 15, 20 and 30 mm under the leading left wheel at 2 Hz (bounce): the
    // wedges slide through most of each cycle, where a describing function holds.
    // Measured: within 3.5 % for z_f and θ_f. (At 2–10 mm they stick for part of each cycle
    // and the describing function is up to 50 % off: README, "Friction".)
    for amp in [0.015, 0.02, 0.03] {
        let (time, df) = amplitudes(&set, amp, 2.0);
        for (k, name) in ["z_f", "theta_f"].iter().enumerate() {
            assert!((df[k] / time[k] - 1.0).abs() < 0.10, "{amp} m, {name}: describing function {}, time response {}", df[k], time[k]);
        }
    }
}

#[test]
fn the_creep_friction_car_is_the_creep_car_plus_the_same_ten_elements() {
    let creep = compile_path(&root("model_spec/models/freight_car_13dof_creep.eom")).unwrap();
    let cf =
        compile_path(&root("freightcar/models/freight_car_13dof_creep_friction.eom")).unwrap_or_else(|r| panic!("{}", r.render_plain()));
    let names = |m: &model_spec::Model| m.params.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&cf.model)[..creep.model.params.len()], names(&creep.model)[..]);
    for (k, (x, y)) in creep.system.matrices().into_iter().zip(cf.system.matrices()).enumerate() {
        assert_eq!(x, y, "{} differs", ["M", "C", "K", "B0", "B1"][k]);
    }
    // The elements push on the coordinates exactly as the friction car's do.
    let (car, cfr) = (
        Runtime::load(&root("freightcar/models/freight_car_13dof_friction.eom")).unwrap(),
        Runtime::load(&root("freightcar/models/freight_car_13dof_creep_friction.eom")).unwrap(),
    );
    let text = std::fs::read_to_string(root("freightcar/data/friction_loaded_100t.toml")).unwrap();
    let base = runtime::params::parse(&car, &text, "friction_loaded_100t.toml").unwrap();
    let creep_text = std::fs::read_to_string(root("freightcar/data/creep_loaded_100t.toml")).unwrap();
    let layered = runtime::params::read_layered((&car, &base), &cfr, (&creep_text, "creep_loaded_100t.toml")).unwrap();
    let (a, b) = (car.friction_unchecked(&base.values), cfr.friction_unchecked(&layered.values));
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.magnitude, b.magnitude);
    for e in 0..a.len() {
        assert!((a.dq.row(e) - b.dq.row(e)).norm() <= 1e-12 * a.dq.row(e).norm(), "{}", a.labels[e]);
    }
}
