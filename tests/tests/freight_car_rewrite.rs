//! The bundled freight car, written with bodies, points, links and a truck component,
//! is the same model as the element-by-element transcription it replaced
//! (`tests/models/freight_car_13dof_elementwise.eom`, each Δ written by hand from the
//! report): equal names in the same order, and exactly equal symbolic M, C, K, B0, B1,
//! sensitivities, outputs and loads (canonical polynomials compared as values, not numbers).

use model_spec::{Compiled, compile_path};

fn compiled(rel: &str) -> Compiled {
    let path = xtask::workspace_root().join(rel);
    compile_path(&path).unwrap_or_else(|r| panic!("{rel}:\n{}", r.render_plain()))
}

#[test]
fn the_body_model_equals_the_elementwise_transcription_exactly() {
    let bodies = compiled("model_spec/models/freight_car_13dof.eom");
    let by_hand = compiled("tests/models/freight_car_13dof_elementwise.eom");
    let (a, b) = (&bodies.model, &by_hand.model);
    let names = |s: &[model_spec::Symbol]| s.iter().map(|x| (x.name.clone(), x.unit.clone())).collect::<Vec<_>>();
    assert_eq!(names(&a.params), names(&b.params), "parameters");
    assert_eq!(names(&a.coords), names(&b.coords), "coordinates");
    assert_eq!(names(&a.inputs), names(&b.inputs), "inputs");
    for (k, (x, y)) in bodies.system.matrices().into_iter().zip(by_hand.system.matrices()).enumerate() {
        assert_eq!(x, y, "{} differs", ["M", "C", "K", "B0", "B1"][k]);
    }
    assert_eq!(bodies.sensitivities.len(), by_hand.sensitivities.len());
    for (p, (x, y)) in bodies.sensitivities.iter().zip(&by_hand.sensitivities).enumerate() {
        assert_eq!(x, y, "∂/∂{}", a.params[p].name);
    }
    assert_eq!(a.load, b.load, "steady load");
    let rows = |m: &model_spec::Model| {
        m.outputs
            .iter()
            .map(|o| (o.name.clone(), o.unit.clone(), o.cq.clone(), o.cv.clone(), o.ca.clone(), o.d.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(rows(a), rows(b), "outputs");
    assert_eq!(a.requires.len(), b.requires.len());
    for (x, y) in a.requires.iter().zip(&b.requires) {
        assert_eq!((&x.lhs, &x.rhs), (&y.lhs, &y.rhs), "relation {}", x.text);
    }
    // Shorter to read: the geometry is in point offsets, the two trucks are one component.
    let lines = |rel: &str| {
        std::fs::read_to_string(xtask::workspace_root().join(rel))
            .unwrap()
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with("//"))
            .count()
    };
    let (n_bodies, n_hand) = (lines("model_spec/models/freight_car_13dof.eom"), lines("tests/models/freight_car_13dof_elementwise.eom"));
    assert!(n_bodies < n_hand, "{n_bodies} statement lines with bodies, {n_hand} by hand");
}
