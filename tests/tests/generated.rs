//! The committed kernels: current (byte for byte; the committed kernel and listing are
//! the one review surface of an equation change), equal to the symbolic system, allocation-free, and the same code the proc-macro expands to.

use kernels::Model;
use kernels::generated::{
    freight_car_13dof as car, freight_car_13dof_creep as creep, rigid_truck_creep as rigid, single_truck_lateral as truck,
    two_mass_chain as chain, wheelset_creep as wheelset,
};
use model_spec::Compiled;
use proptest::prelude::*;
use tests::bundled;

fn root() -> std::path::PathBuf {
    xtask::workspace_root()
}
#[test]
fn committed_kernels_are_current() {
    // The same comparison as `cargo xtask check`.
    let synced = xtask::sync(&root(), xtask::Mode::Check).unwrap();
    assert!(synced.outputs.failures.is_empty(), "a bundled model fails to compile");
    assert!(!synced.outputs.models.is_empty());
    assert!(
        synced.is_current(),
        "stale generated files (run `cargo xtask gen`): {:?} {:?} {:?}",
        synced.differing,
        synced.orphans,
        synced.foreign
    );
}

#[test]
fn generation_is_deterministic() {
    let a = xtask::generate_all(&root()).unwrap();
    let b = xtask::generate_all(&root()).unwrap();
    for (x, y) in a.models.iter().zip(&b.models) {
        assert_eq!(x.files[0].1, y.files[0].1);
        assert_eq!(x.files[1].1, y.files[1].1);
    }
}

#[test]
fn editing_a_coefficient_makes_the_kernel_stale() {
    // The staleness check compares model-derived text: a changed coefficient changes the kernel.
    let path = root().join(xtask::MODELS_DIR).join("two_mass_chain.eom");
    let text = std::fs::read_to_string(&path).unwrap();
    let edited = text.replace("mass m2 on x2;", "mass 2*m2 on x2;");
    assert_ne!(text, edited);
    let a = codegen::generate(&model_spec::compile("x.eom", &text).unwrap(), "x.eom");
    let b = codegen::generate(&model_spec::compile("x.eom", &edited).unwrap(), "x.eom");
    assert_ne!(a.kernel, b.kernel);
    assert_ne!(a.listing, b.listing);
}

mod via_macro {
    macros::include_model!("../model_spec/models/two_mass_chain.eom");
}

#[test]
fn macro_expands_to_the_committed_items() {
    let (items, _) = codegen::items_source(bundled("two_mass_chain"));
    let committed = std::fs::read_to_string(root().join(xtask::GENERATED_DIR).join("two_mass_chain.rs")).unwrap();
    assert!(committed.ends_with(&items), "the file's items are what the macro expands to");
    let p = via_macro::Params { m1: 1.5, m2: 2.5, k1: 3.0, k2: 4.0, c1: 0.5, c2: 0.25 };
    let mut a = via_macro::Matrices::zeros();
    via_macro::assemble(&p, &mut a);
    let q = chain::Params::from_slice(&p.to_array()).unwrap();
    let mut b = chain::Matrices::zeros();
    chain::assemble(&q, &mut b);
    assert_eq!(a.k, b.k);
    assert_eq!(a.m, b.m);
    assert_eq!(via_macro::COORDS, chain::COORDS);
}

/// Compares a kernel's matrices with the symbolic system evaluated entry by entry.
fn matches_symbolic<M: Model>(c: &Compiled, values: &[f64]) -> Result<(), TestCaseError> {
    let p = M::params_from_slice(values).unwrap();
    let mut out = M::Matrices::default();
    M::assemble(&p, &mut out);
    let names = c.model.param_names();
    for (label, sym, got) in [
        ("M", &c.system.m, M::m(&out)),
        ("C", &c.system.c, M::c(&out)),
        ("K", &c.system.k, M::k(&out)),
        ("B0", &c.system.b0, M::b0(&out)),
        ("B1", &c.system.b1, M::b1(&out)),
    ] {
        prop_assert_eq!(got.len(), sym.rows() * sym.cols());
        for i in 0..sym.rows() {
            for j in 0..sym.cols() {
                let e = sym.get(i, j);
                let (want, scale) = (e.eval(values), e.eval_abs(values));
                let g = got[i * sym.cols() + j];
                prop_assert!((g - want).abs() <= 1e-12 * scale, "{}[{}][{}] = {} vs {} ({})", label, i, j, g, want, e.display(&names));
            }
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn chain_kernel_equals_symbolic(v in proptest::collection::vec(0.01f64..1e4, chain::NP)) {
        matches_symbolic::<chain::Kernel>(bundled("two_mass_chain"), &v)?;
    }

    #[test]
    fn truck_kernel_equals_symbolic(v in proptest::collection::vec(0.01f64..1e4, truck::NP)) {
        matches_symbolic::<truck::Kernel>(bundled("single_truck_lateral"), &v)?;
    }

    #[test]
    fn freight_car_kernel_equals_symbolic(v in proptest::collection::vec(0.01f64..1e4, car::NP)) {
        matches_symbolic::<car::Kernel>(bundled("freight_car_13dof"), &v)?;
    }

    #[test]
    fn creep_car_kernel_equals_symbolic(v in proptest::collection::vec(0.01f64..1e4, creep::NP)) {
        matches_symbolic::<creep::Kernel>(bundled("freight_car_13dof_creep"), &v)?;
    }

    #[test]
    fn wheelset_kernel_equals_symbolic(v in proptest::collection::vec(0.01f64..1e4, wheelset::NP)) {
        matches_symbolic::<wheelset::Kernel>(bundled("wheelset_creep"), &v)?;
    }

    #[test]
    fn rigid_truck_kernel_equals_symbolic(v in proptest::collection::vec(0.01f64..1e4, rigid::NP)) {
        matches_symbolic::<rigid::Kernel>(bundled("rigid_truck_creep"), &v)?;
    }
}

#[test]
fn trait_exposes_names_in_model_order() {
    assert_eq!(<truck::Kernel as Model>::N, 3);
    assert_eq!(<truck::Kernel as Model>::COORDS, ["y_s", "psi_s", "psi_b"]);
    assert_eq!(<chain::Kernel as Model>::INPUTS, ["u", "F"]);
    assert_eq!(<chain::Kernel as Model>::NAME, "two_mass_chain");
}

#[test]
fn validate_names_the_bad_parameter() {
    let good = chain::Params { m1: 1.0, m2: 1.0, k1: 1.0, k2: 1.0, c1: 0.0, c2: 0.0 };
    assert_eq!(good.validate(), Ok(()));
    let nan = chain::Params { k2: f64::NAN, ..good };
    assert!(matches!(nan.validate(), Err(chain::ParamError::NotFinite { name: "k2", .. })));
    // A negative mass makes M indefinite: the error names the coordinate where LDLᵀ fails.
    let neg = chain::Params { m2: -1.0, ..good };
    let err = neg.validate().unwrap_err();
    assert_eq!(err, chain::ParamError::MassNotPositiveDefinite { coordinate: "x2", pivot: -1.0 });
    assert!(err.to_string().contains("`x2`"), "{err}");
    // Values whose products overflow are caught in the assembled matrices.
    let huge = chain::Params { k1: 1e308, k2: 1e308, ..good };
    assert_eq!(huge.validate(), Err(chain::ParamError::NotFiniteEntry { matrix: "K", row: "x1", col: "x1" }));
    let mut p = good;
    assert!(p.set("k1", 7.0) && p.get("k1") == Some(7.0));
    assert!(!p.set("nope", 1.0));
    assert!(chain::Params::from_slice(&[1.0]).is_none());
}

/// The benchmark floor of `assemble` stores at exactly the places `assemble` writes, in
/// the same order, after the same zero fill.
#[test]
fn the_store_floor_writes_where_assemble_writes() {
    for name in ["freight_car_13dof", "two_mass_chain", "single_truck_lateral"] {
        let path = root().join(xtask::MODELS_DIR).join(format!("{name}.eom"));
        let c = model_spec::compile_path(&path).unwrap();
        let kernel = codegen::generate(&c, "x.eom").kernel;
        let floor = codegen::store_floor_source(&c);
        let body = |text: &str, f: &str| -> Vec<String> {
            let start = text.find(&format!("pub fn {f}(")).unwrap();
            let end = start + text[start..].find("\n}\n").unwrap();
            text[start..end]
                .lines()
                .filter(|l| l.starts_with("    out.") || l.starts_with("    *out"))
                .map(|l| l.split(" = ").next().unwrap().to_string())
                .collect()
        };
        let (a, b) = (body(&kernel, "assemble"), body(&floor, "store_floor"));
        assert!(!a.is_empty());
        assert_eq!(a, b, "{name}");
    }
}

/// The benchmarks' ideal flat kernel of the car (SymPy's cse over the kernel's entries,
/// `tests/benches/ideal/`), compiled here too.
mod car_ideal {
    use kernels::generated::freight_car_13dof::{Params, Values};
    include!("../benches/ideal/freight_car_13dof.rs");
}

/// The ideal kernel the benchmarks measure `assemble_values` against computes the same
/// values (to 1e-12 relative to each entry's size): a peer that skipped work would make
/// the comparison meaningless.
#[test]
fn the_ideal_kernel_computes_the_cars_values() {
    use kernels::generated::freight_car_13dof as car;
    let loaded = freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap();
    let (mut ours, mut ideal) = (car::Values::default(), car::Values::default());
    car::assemble_values(&loaded, &mut ours);
    car_ideal::ideal(&loaded, &mut ideal);
    let pairs = [
        (&ours.m[..], &ideal.m[..]),
        (&ours.c[..], &ideal.c[..]),
        (&ours.k[..], &ideal.k[..]),
        (&ours.b0[..], &ideal.b0[..]),
        (&ours.b1[..], &ideal.b1[..]),
    ];
    for (k, (a, b)) in pairs.iter().enumerate() {
        let scale = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (e, (x, y)) in a.iter().zip(b.iter()).enumerate() {
            assert!((x - y).abs() <= 1e-12 * scale.max(x.abs()), "matrix {k} slot {e}: assemble_values {x}, ideal {y}");
        }
    }
}

/// `Parametric::matrices_unchecked` (the Python boundary's buffers) is `assemble_unchecked`
/// row-major, bit for bit: the kernel's override (one assembly, its row-major slices) and
/// the trait's default (the run-time model of the same file).
#[test]
fn the_row_major_buffers_are_the_assembled_matrices() {
    use analysis::Parametric;
    use kernels::generated::freight_car_13dof as car;
    let loaded = freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap();
    let values = loaded.to_array().to_vec();
    let kernel = analysis::Generated::<car::Kernel>::new();
    let file = runtime::Runtime::load(&root().join("model_spec/models/freight_car_13dof.eom")).unwrap();
    for model in [&kernel as &dyn Parametric, &file] {
        let s = model.assemble_unchecked(&values);
        let buffers = model.matrices_unchecked(&values);
        for (m, buf) in [&s.m, &s.c, &s.k, &s.b0, &s.b1].into_iter().zip(&buffers) {
            assert_eq!(buf.len(), m.nrows() * m.ncols());
            for (e, x) in buf.iter().enumerate() {
                assert_eq!(x.to_bits(), m[(e / m.ncols(), e % m.ncols())].to_bits(), "{} entry {e}", model.name());
            }
        }
    }
}
