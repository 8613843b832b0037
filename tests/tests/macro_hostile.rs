//! `include_model!` expands a model with hostile names into a module that compiles and
//! computes the model's equations (the macro shares the generator with `cargo xtask gen`).

mod hostile {
    eom_macros::include_model!("models/hostile.eom");
}

#[test]
fn hostile_model_through_the_macro_equals_its_equations() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/hostile.eom")).unwrap();
    let c = model_spec::compile("hostile.eom", &text).unwrap();
    let mut v = eom_tests::differential::Values::new(7);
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
    // The field names are the model's, whatever they shadow in Rust.
    assert_eq!(p.get("None"), Some(p.None));
    assert_eq!(hostile::Params { out: 1.0, ..p }.out, 1.0);
}
