//! Components: a part written once and instantiated equals the same part written out by
//! hand, symbol for symbol and matrix for matrix; misuse is a located error.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use model_spec::compile;

const TRUCKS: &str = "model trucks {
    param m_c: kg;
    param J_c: kg*m^2;
    param l: m;
    body car: mass m_c, inertia (0, 0, J_c), free (y = y_c, yaw = psi_c);
    component truck(s, x) {
        /// the bolster of one truck
        param m_b$s: kg;
        param J_b$s: kg*m^2;
        param K_l$s: N/m;
        param K_c$s: N*m/rad;
        body bolster$s: mass m_b$s, inertia (0, 0, J_b$s), free (y = y_b$s, yaw = psi_b$s);
        point centre$s on car at ($x, 0, 0);
        point pin$s on bolster$s at (0, 0, 0);
        spring K_l$s between pin$s and centre$s along y;
        spring K_l$s between pin$s and ground along y;
        spring K_c$s on psi_b$s - psi_c;
    }
    param x_f: m;
    param x_a: m;
    use truck(f, x_f);
    use truck(a, x_a);
}";

const BY_HAND: &str = "model trucks {
    param m_c: kg;
    param J_c: kg*m^2;
    param l: m;
    body car: mass m_c, inertia (0, 0, J_c), free (y = y_c, yaw = psi_c);
    param m_bf: kg;
    param J_bf: kg*m^2;
    param K_lf: N/m;
    param K_cf: N*m/rad;
    param x_f: m;
    param x_a: m;
    body bolsterf: mass m_bf, inertia (0, 0, J_bf), free (y = y_bf, yaw = psi_bf);
    point centref on car at (x_f, 0, 0);
    point pinf on bolsterf at (0, 0, 0);
    spring K_lf between pinf and centref along y;
    spring K_lf between pinf and ground along y;
    spring K_cf on psi_bf - psi_c;
    param m_ba: kg;
    param J_ba: kg*m^2;
    param K_la: N/m;
    param K_ca: N*m/rad;
    body bolstera: mass m_ba, inertia (0, 0, J_ba), free (y = y_ba, yaw = psi_ba);
    point centrea on car at (x_a, 0, 0);
    point pina on bolstera at (0, 0, 0);
    spring K_la between pina and centrea along y;
    spring K_la between pina and ground along y;
    spring K_ca on psi_ba - psi_c;
}";

#[test]
fn an_instantiated_component_equals_the_part_written_out() {
    let a = compile("trucks.eom", TRUCKS).unwrap_or_else(|e| panic!("{}", e.render_plain()));
    let b = compile("by_hand.eom", BY_HAND).unwrap_or_else(|e| panic!("{}", e.render_plain()));
    let coords = |c: &model_spec::Compiled| c.model.coords.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
    assert_eq!(coords(&a), ["y_c", "psi_c", "y_bf", "psi_bf", "y_ba", "psi_ba"]);
    assert_eq!(coords(&a), coords(&b));
    // Parameters may come in another order (declarations move); match them by name.
    let mut pa: Vec<String> = a.model.params.iter().map(|s| s.name.clone()).collect();
    let mut pb: Vec<String> = b.model.params.iter().map(|s| s.name.clone()).collect();
    pa.sort();
    pb.sort();
    assert_eq!(pa, pb);
    let values = |c: &model_spec::Compiled| -> Vec<f64> {
        c.model.params.iter().map(|p| 1.0 + p.name.bytes().map(f64::from).sum::<f64>() / 1000.0).collect()
    };
    for (x, y) in [(&a.system.m, &b.system.m), (&a.system.k, &b.system.k)] {
        assert_eq!(x.eval(&values(&a)), y.eval(&values(&b)));
    }
    // The docs of the component's declarations carry over to each instance.
    assert_eq!(a.model.params.iter().find(|p| p.name == "m_ba").map(|p| p.doc.clone()), Some(vec!["the bolster of one truck".to_string()]));
}

fn error(text: &str) -> String {
    compile("c.eom", text).map(|_| String::new()).unwrap_or_else(|e| e.render_plain())
}

#[test]
fn misused_components_are_located_errors() {
    let head = "model m {\n    param m1: kg;\n    component part(s) {\n        coord x$s: m;\n        mass m1 on x$s;\n    }\n";
    let case = |rest: &str| error(&format!("{head}{rest}}}\n"));
    let e = case("    use prat(1);\n");
    assert!(e.contains("unknown component `prat`") && e.contains("the components are `part`"), "{e}");
    let e = case("    use part(1, 2);\n");
    assert!(e.contains("takes 1 argument(s), 2 given"), "{e}");
    let e = case("    use part(a + b);\n");
    assert!(e.contains("takes 1 argument(s), 3 given") || e.contains("cannot be spliced"), "{e}");
    let e = error("model m {\n    param m1: kg;\n    component p(s) {\n        coord x$t: m;\n    }\n    use p(1);\n}\n");
    assert!(e.contains("`t` is not a parameter of this component"), "{e}");
    // A component that uses itself stops at a bounded depth instead of recursing forever.
    let e = error("model m {\n    component p(s) {\n        use p(s);\n    }\n    use p(1);\n}\n");
    assert!(e.contains("nested more than"), "{e}");
    // Exponential expansion (each level uses the next ten times, seven deep: 10⁷ instances)
    // is refused promptly instead of exhausting memory.
    let mut src = String::from("model m {\n    param m1: kg;\n");
    for level in 0..7 {
        let uses: String = (0..10).map(|i| format!("use c{}({i});", level + 1)).collect();
        src.push_str(&format!("    component c{level}(s) {{ {uses} }}\n"));
    }
    src.push_str("    component c7(s) { coord x$s: m; mass m1 on x$s; }\n    use c0(1);\n}\n");
    let start = std::time::Instant::now();
    let e = error(&src);
    assert!(e.contains("expand to more than"), "{e}");
    assert!(start.elapsed() < std::time::Duration::from_secs(20), "took {:?}", start.elapsed());
    // Two instances with the same argument declare the same names twice.
    let e = case("    use part(1);\n    use part(1);\n");
    assert!(e.contains("declared twice"), "{e}");
    // And a clean one compiles.
    assert!(compile("c.eom", &format!("{head}    use part(1);\n    use part(2);\n}}\n")).is_ok());
}

/// Two parameters spliced into one name (`y_w$t$a`: truck, axle) make one name; an
/// expression splice after a spliced name is its own token. Before, only the first was
/// spliced and the parser stopped at the second ("expected `:`").
#[test]
fn two_splices_make_one_name() {
    let text = "model axles {
        param m: kg;
        param k: N/m;
        param d: m;
        component wheel(t, a, x) {
            coord y_w$t$a: m;
            mass m on y_w$t$a;
            spring k*$x/d on y_w$t$a;
        }
        use wheel(f, 1, d);
        use wheel(f, 2, 2*d);
        use wheel(r, 1, 3*d);
    }";
    let c = compile("axles.eom", text).unwrap_or_else(|e| panic!("{}", e.render_plain()));
    let coords: Vec<&str> = c.model.coords.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(coords, ["y_wf1", "y_wf2", "y_wr1"]);
    let values: Vec<f64> = c.model.params.iter().map(|p| if p.name == "k" { 10.0 } else { 1.0 }).collect();
    assert_eq!(c.system.k.eval(&values), [10.0, 0.0, 0.0, 0.0, 20.0, 0.0, 0.0, 0.0, 30.0]);
}
