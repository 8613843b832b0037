//! The run-time model is the generated kernel: same verdicts on parameter sets (message
//! for message), same matrices, same derivatives (`eom modes` on a user's model giving
//! the modes of that model's generated kernel is in cli/tests/cli.rs).

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::{Generated, Parametric, System};
use kernels::generated as g;
use runtime::Runtime;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every bundled model: its file and its generated kernel.
fn bundled() -> Vec<(&'static str, Box<dyn Parametric>)> {
    vec![
        ("two_mass_chain", Box::new(Generated::<g::two_mass_chain::Kernel>::new())),
        ("single_truck_lateral", Box::new(Generated::<g::single_truck_lateral::Kernel>::new())),
        ("freight_car_13dof", Box::new(Generated::<g::freight_car_13dof::Kernel>::new())),
        ("freight_car_13dof_creep", Box::new(Generated::<g::freight_car_13dof_creep::Kernel>::new())),
        ("rigid_truck_creep", Box::new(Generated::<g::rigid_truck_creep::Kernel>::new())),
        ("wheelset_creep", Box::new(Generated::<g::wheelset_creep::Kernel>::new())),
    ]
}

fn close(a: &System, b: &System) -> Result<(), String> {
    for (name, x, y) in [("M", &a.m, &b.m), ("C", &a.c, &b.c), ("K", &a.k, &b.k), ("B0", &a.b0, &b.b0), ("B1", &a.b1, &b.b1)] {
        if x.shape() != y.shape() {
            return Err(format!("{name}: shapes {:?} vs {:?}", x.shape(), y.shape()));
        }
        let scale = x.iter().chain(y.iter()).fold(0.0f64, |s, v| s.max(v.abs()));
        for (i, (p, q)) in x.iter().zip(y.iter()).enumerate() {
            if (p - q).abs() > 1e-12 * scale.max(f64::MIN_POSITIVE) {
                return Err(format!("{name} entry {i}: {p} vs {q}"));
            }
        }
    }
    if (&a.coords, &a.inputs, &a.coord_units, &a.input_units) != (&b.coords, &b.inputs, &b.coord_units, &b.input_units) {
        return Err("names or units differ".into());
    }
    Ok(())
}

/// A small deterministic generator: values in [0.5, 2).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Parameter sets: `good` (a valid set, if known: as it is, and scaled, which breaks a
/// model's relations) and random moderate ones, each then with one value made zero,
/// negative, NaN, huge or subnormal.
fn sets(n: usize, seed: u64, good: Option<Vec<f64>>) -> Vec<Vec<f64>> {
    let mut r = Lcg(seed);
    let mut out = Vec::new();
    for k in 0..40 {
        let base: Vec<f64> = match (&good, k % 4) {
            (Some(g), 0) => g.clone(),
            (Some(g), 1) => g.iter().map(|x| x * (0.9 + 0.2 * r.next())).collect(),
            _ => (0..n).map(|_| 0.5 + 1.5 * r.next()).collect(),
        };
        out.push(base.clone());
        if n > 0 {
            let mut bad = base.clone();
            bad[k % n] = [0.0, -1.0, f64::NAN, 1e300, 5e-324][k % 5];
            out.push(bad);
        }
    }
    out
}

/// The bundled loaded car, or that car with its creep set, read as the tools read them.
fn bundled_values(name: &str, model: &dyn Parametric) -> Option<Vec<f64>> {
    let dir = root().join("freightcar/data");
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let car = Generated::<g::freight_car_13dof::Kernel>::new();
    match name {
        "freight_car_13dof" => Some(runtime::params::parse(model, &read("loaded_100t.toml"), "loaded").unwrap().values),
        "freight_car_13dof_creep" => {
            let (base, extra) = (read("loaded_100t.toml"), read("creep_loaded_100t.toml"));
            Some(runtime::params::parse_layered((&car, (&base, "loaded")), model, (&extra, "creep")).unwrap().values)
        }
        _ => None,
    }
}

#[test]
fn run_time_models_equal_every_bundled_kernel() {
    for (seed, (name, kernel)) in bundled().into_iter().enumerate() {
        let rt = Runtime::load(&root().join(format!("model_spec/models/{name}.eom"))).unwrap_or_else(|r| panic!("{}", r.render_plain()));
        assert_eq!(rt.param_names(), kernel.param_names(), "{name}");
        assert_eq!(rt.param_units(), kernel.param_units(), "{name}");
        assert_eq!(rt.sensitive_params(), kernel.sensitive_params(), "{name}");
        assert_eq!(rt.mass_params(), kernel.mass_params(), "{name}");
        let (mut accepted, mut rejected) = (0, 0);
        for v in sets(rt.param_names().len(), seed as u64 + 1, bundled_values(name, kernel.as_ref())) {
            let (a, b) = (rt.validate(&v), kernel.validate(&v));
            assert_eq!(a, b, "{name} at {v:?}: run-time and generated verdicts differ");
            if a.is_ok() {
                accepted += 1;
                close(&rt.assemble_unchecked(&v), &kernel.assemble_unchecked(&v)).unwrap_or_else(|e| panic!("{name} at {v:?}: {e}"));
                for k in 0..v.len() {
                    close(&rt.derivative_unchecked(&v, k), &kernel.derivative_unchecked(&v, k))
                        .unwrap_or_else(|e| panic!("{name} ∂/∂{} at {v:?}: {e}", rt.param_names()[k]));
                }
            } else {
                rejected += 1;
            }
        }
        assert!(accepted > 0 && rejected > 0, "{name}: {accepted} sets accepted, {rejected} rejected: both verdicts are exercised");
    }
}

/// `mass_params` is what a speed scan relies on to check M once: changing any other
/// parameter leaves M bit for bit the same, and changing one of them changes it.
#[test]
fn mass_params_are_exactly_the_parameters_m_depends_on() {
    for (seed, (name, kernel)) in bundled().into_iter().enumerate() {
        let mut r = Lcg(seed as u64 + 100);
        let n = kernel.param_names().len();
        let v: Vec<f64> = (0..n).map(|_| 0.5 + 1.5 * r.next()).collect();
        let m0 = kernel.assemble_unchecked(&v).m;
        let mass = kernel.mass_params();
        assert!(!mass.is_empty(), "{name}: M depends on some parameter");
        for k in 0..n {
            let mut w = v.clone();
            w[k] *= 1.37;
            let changed = kernel.assemble_unchecked(&w).m != m0;
            assert_eq!(
                changed,
                mass.contains(&k),
                "{name}: M {} with {}",
                if changed { "changes" } else { "does not change" },
                kernel.param_names()[k]
            );
        }
    }
}
