//! Derived matrices against matrices known by hand: a two-mass chain, and the
//! single-truck lateral model of the report's §3.1 (eqs. 14–16, 19–25, 36–38).

use model_spec::{Compiled, Matrix, Poly};
use tests::bundled;
/// Checks every entry of `m` against `expected` (row-major, parameter expressions; "0" for zero).
fn assert_matrix(c: &Compiled, what: &str, m: &Matrix, expected: &[&[&str]]) {
    assert_eq!(m.rows(), expected.len(), "{what}: rows");
    let names = c.model.param_names();
    for (i, row) in expected.iter().enumerate() {
        assert_eq!(m.cols(), row.len(), "{what}: columns");
        for (j, text) in row.iter().enumerate() {
            let want: Poly = c.model.param_expr(text).unwrap_or_else(|r| panic!("{r}"));
            assert_eq!(m.get(i, j), &want, "{what}[{i}][{j}]: got {}, want {}", m.get(i, j).display(&names), text);
        }
    }
}

#[test]
fn two_mass_chain() {
    let c = bundled("two_mass_chain");
    assert!(c.warnings.diagnostics.is_empty(), "{}", c.warnings);
    assert_matrix(c, "M", &c.system.m, &[&["m1", "0"], &["0", "m2"]]);
    assert_matrix(c, "K", &c.system.k, &[&["k1 + k2", "-k2"], &["-k2", "k2"]]);
    assert_matrix(c, "C", &c.system.c, &[&["c1 + c2", "-c2"], &["-c2", "c2"]]);
    // inputs: u (base displacement), F (force on the upper mass)
    assert_matrix(c, "B0", &c.system.b0, &[&["k1", "0"], &["0", "1"]]);
    assert_matrix(c, "B1", &c.system.b1, &[&["c1", "0"], &["0", "0"]]);
}

#[test]
fn single_truck_reproduces_section_3_1() {
    let c = bundled("single_truck_lateral");
    assert!(c.warnings.diagnostics.is_empty(), "{}", c.warnings);
    let coords: Vec<&str> = c.model.coords.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(coords, ["y_s", "psi_s", "psi_b"]);
    // Eqs. (14) and (19): m_s (15), J_s (22), J_b (37), and the (m3 − m4)a/2 coupling.
    assert_matrix(
        c,
        "M",
        &c.system.m,
        &[
            &["m1 + m2 + m3 + m4", "(m3 - m4)*a/2", "0"],
            &["(m3 - m4)*a/2", "J1 + J2 + (m3 + m4)*a^2/4", "0"],
            &["0", "0", "J3 + J4 + J5 + (m1 + m2)*w^2/4"],
        ],
    );
    // Eqs. (16), (25), (38) with K_l = K1 + K2 (4b), K_b = K3 + K4 (24).
    assert_matrix(c, "K", &c.system.k, &[&["K1 + K2", "0", "0"], &["0", "K3 + K4", "-(K3 + K4)"], &["0", "-(K3 + K4)", "K3 + K4 + K_c"]]);
    assert_matrix(c, "C", &c.system.c, &[&["C1 + C2", "0", "0"], &["0", "C3 + C4", "-(C3 + C4)"], &["0", "-(C3 + C4)", "C3 + C4 + C_c"]]);
    // Inputs: y_b, psi_c, F9..F16. Right-hand sides of (16), (25), (38).
    assert_matrix(
        c,
        "B0",
        &c.system.b0,
        &[
            &["K1 + K2", "0", "1", "-1", "1", "-1", "0", "0", "0", "0"],
            &["0", "0", "a/2", "-a/2", "-a/2", "a/2", "0", "0", "0", "0"],
            &["0", "K_c", "0", "0", "0", "0", "-w/2", "w/2", "w/2", "-w/2"],
        ],
    );
    assert_matrix(
        c,
        "B1",
        &c.system.b1,
        &[&["C1 + C2", "0", "0", "0", "0", "0", "0", "0", "0", "0"], &["0"; 10], &["0", "C_c", "0", "0", "0", "0", "0", "0", "0", "0"]],
    );
}

#[test]
fn symmetric_wheelsets_decouple_lateral_and_yaw() {
    // With identical wheelsets (one mass for both) the coupling of (14)/(19) vanishes exactly, giving (16)/(25).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../model_spec/models/single_truck_lateral.eom");
    let text = std::fs::read_to_string(path).unwrap().replace("mass m4 on y_4;", "mass m3 on y_4;").replace("param m4: kg;", "");
    let c = model_spec::compile("symmetric.eom", &text).unwrap_or_else(|r| panic!("{r}"));
    assert!(c.system.m.get(0, 1).is_zero());
    assert_eq!(c.system.m.get(1, 1), &c.model.param_expr("J1 + J2 + m3*a^2/2").unwrap());
    assert!(c.system.m.is_symmetric() && c.system.k.is_symmetric() && c.system.c.is_symmetric());
}
