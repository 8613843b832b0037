//! `include_model!` expands a model with hostile names into a module that compiles and
//! computes the model's equations (the macro shares the generator with `cargo xtask gen`).

mod hostile {
    macros::include_model!("models/hostile.eom");
}
// A user's kernel gets the `Model` trait, and every analysis with it.
kernels::impl_model!(hostile);

#[test]
fn hostile_model_through_the_macro_equals_its_equations() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/hostile.eom")).unwrap();
    let c = model_spec::compile("hostile.eom", &text).unwrap();
    let mut v = tests::differential::Values::new(7);
    let values: Vec<f64> = (0..hostile::NP).map(|_| v.param()).collect();
    let p = hostile::Params::from_slice(&values).unwrap();
    let mut out = hostile::Matrices::zeros();
    hostile::assemble(&p, &mut out);
    let got = [out.m.as_flattened(), out.c.as_flattened(), out.k.as_flattened(), out.b0.as_flattened(), out.b1.as_flattened()];
    let sys = [&c.system.m, &c.system.c, &c.system.k, &c.system.b0, &c.system.b1];
    for (g, s) in got.iter().zip(sys) {
        for (e, &x) in g.iter().enumerate() {
            let poly = s.get(e / s.cols(), e % s.cols());
            assert!((x - poly.eval(&values)).abs() <= 1e-12 * poly.eval_abs(&values), "entry {e}: {x} vs {}", poly.eval(&values));
        }
    }
    assert_eq!(hostile::COORDS, ["p", "Matrices", "assemble"]);
    // Through the trait: the same matrices, and the analysis accepts it.
    use kernels::Model;
    assert_eq!(<hostile::Kernel as Model>::COORDS, hostile::COORDS);
    let sys = analysis::System::of::<hostile::Kernel>(&p);
    assert_eq!(sys.m.as_slice().len(), hostile::N * hostile::N);
    assert_eq!(sys.m[(0, 0)], out.m[0][0]);
    // The field names are the model's, whatever they shadow in Rust.
    assert_eq!(p.get("None"), Some(p.None));
    assert_eq!(hostile::Params { out: 1.0, ..p }.out, 1.0);
}

mod inertia {
    macros::include_model!("models/products_of_inertia.eom");
}

/// Only M positive definite is required: a negative product of inertia and a zero
/// inertia parameter are valid; an indefinite M is named at the coordinate where LDLᵀ fails.
#[test]
fn validate_requires_positive_definite_mass_not_positive_parameters() {
    let p = inertia::Params { I_xx: 9.2, I_zz: 2.8, I_xz: -0.6, J_extra: 0.0, k_phi: 1.0, k_delta: 1.0 };
    assert_eq!(p.validate(), Ok(()));
    let mut m = inertia::Matrices::zeros();
    inertia::assemble(&p, &mut m);
    assert_eq!(m.m, [[9.2, -0.6], [-0.6, 2.8]]);
    // |I_xz| beyond √(I_xx·I_zz) ≈ 5.08: M indefinite, found at the second pivot.
    let bad = inertia::Params { I_xz: -6.0, ..p };
    assert!(matches!(bad.validate(), Err(inertia::ParamError::MassNotPositiveDefinite { coordinate: "delta", pivot }) if pivot < 0.0));
    let singular = inertia::Params { I_xz: (9.2f64 * 2.8).sqrt(), ..p };
    assert!(matches!(singular.validate(), Err(inertia::ParamError::MassNotPositiveDefinite { coordinate: "delta", .. })));
}
