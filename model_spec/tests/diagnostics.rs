//! Snapshots of the diagnostics for distinct malformed models: what a user sees.
//! Each case is a small model with one kind of mistake (one case has several).

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

fn render(src: &str) -> String {
    match model_spec::compile("case.eom", src) {
        Ok(c) if c.warnings.diagnostics.is_empty() => panic!("expected diagnostics, the model compiled cleanly"),
        Ok(c) => c.warnings.render_plain(),
        Err(r) => {
            assert!(r.has_errors());
            r.render_plain()
        }
    }
}

macro_rules! case {
    ($name:ident, $src:expr) => {
        #[test]
        fn $name() {
            insta::assert_snapshot!(stringify!($name), render($src));
        }
    };
}

const HEAD: &str = "model m {\n    param m1: kg;\n    param J: kg*m^2;\n    param k: N/m;\n    coord x: m;\n    coord th: rad;\n    input u: m;\n    mass m1 on x;\n    mass J on th;\n";

fn with_head(body: &str) -> String {
    format!("{HEAD}{body}}}\n")
}

case!(unknown_name, &with_head("    spring k on x - uu;\n"));
case!(duplicate_name, &with_head("    param k: N/m;\n    spring k on x;\n"));
case!(nonlinear_product, &with_head("    spring k on x * th;\n"));
case!(unit_mismatch_mass, &with_head("    mass k on x;\n"));
case!(unit_mismatch_spring, &with_head("    spring k on th;\n"));
case!(unit_mismatch_damper, &with_head("    damper k on x;\n"));
case!(
    unit_mismatch_force,
    "model m {\n    param J: kg*m^2;\n    coord th: rad;\n    input F: N;\n    mass J on th;\n    force F along th;\n}\n"
);
case!(unit_mismatch_in_sum, &with_head("    spring k on x + th;\n"));
case!(
    coordinate_without_mass,
    "model m {\n    param m1: kg;\n    param k: N/m;\n    coord x: m;\n    coord y: m;\n    mass m1 on x;\n    spring k on x - y;\n}\n"
);
case!(sqrt_of_a_coordinate, &with_head("    spring k on sqrt(x*x);\n"));
case!(sqrt_of_an_odd_unit, &with_head("    spring k*sqrt(m1)/sqrt(m1) on x;\n"));
case!(sqrt_of_a_negative_number, &with_head("    spring k*sqrt(-4) on x;\n"));
case!(sqrt_with_two_arguments, &with_head("    spring k*sqrt(m1, m1) on x;\n"));
case!(division_by_zero, &with_head("    spring k/0 on x;\n"));
case!(unterminated_input, "model m {\n    param m1: kg;\n    coord x: m;\n    mass m1 on x;\n");
case!(unbalanced_brace, "model m {\n    param m1: kg;\n    coord x: m;\n    mass m1 on (x;\n}\n");
case!(stray_closing_brace, "model m {\n    param m1: kg;\n}\n}\n");
case!(rust_keyword_as_name, "model m {\n    param fn: kg;\n    coord x: m;\n}\n");
case!(dsl_keyword_as_name, "model m {\n    param on: kg;\n}\n");
case!(empty_model, "model empty {}\n");
case!(empty_file, "");
case!(missing_semicolon, "model m {\n    param m1: kg\n    coord x: m;\n    mass m1 on x;\n}\n");
case!(end_of_input_after_header, "// a model with no body\nmodel m\n");
case!(unknown_unit, "model m {\n    param k: kN/m;\n    coord x: m;\n}\n");
case!(let_used_before_definition, &with_head("    spring k on d;\n    let d = x - u;\n"));
case!(mass_on_input, &with_head("    mass m1 on x - u;\n"));
case!(coefficient_depends_on_coordinate, &with_head("    spring k*x on x;\n"));
const BODY: &str = "model m {\n    param m1: kg;\n    param J: kg*m^2;\n    param k: N/m;\n    param a: m;\n    input u: m;\n    body bar: mass m1, inertia (0, J, 0), free (z = z, pitch = th);\n    point p1 on bar at (a, 0, 0);\n";

fn with_body(rest: &str) -> String {
    format!("{BODY}{rest}}}\n")
}

case!(point_on_unknown_body, &with_body("    point p2 on barr at (0, 0, 0);\n    spring k between p2 and ground along z;\n"));
case!(axis_not_a_unit_vector, &with_body("    spring k between p1 and ground along (1, 0, 1);\n"));
case!(coordinate_claimed_twice, &with_body("    coord z: m;\n    spring k between p1 and ground along z;\n"));
case!(free_rotation_without_inertia, "model m {\n    param m1: kg;\n    body b: mass m1, free (z = z, roll = r);\n}\n");
case!(link_to_unknown_end, &with_body("    spring k between p1 and rail along z;\n"));
case!(link_that_never_deflects, &with_body("    spring k between p1 and ground along y;\n"));
case!(body_without_free_motions, "model m {\n    param m1: kg;\n    body b: mass m1;\n}\n");
case!(motion_given_twice, &with_head("    body b: mass m1, free (y = q_b), moves (y = x);\n"));
case!(moves_an_input, &with_head("    body b: mass m1, moves (z = u);\n"));
case!(
    link_end_expression_of_the_wrong_unit,
    &with_head("    body b: mass m1, moves (z = x);\n    point p on b at (0, 0, 0);\n    spring k between p and (u/m1) along z;\n")
);
case!(point_named_like_an_input, &with_body("    point u on bar at (0, 0, 0);\n    spring k between u and ground along z;\n"));
case!(load_unit_mismatch, &with_head("    load k along x;\n"));
case!(load_that_depends_on_a_coordinate, &with_head("    load k*x along x;\n"));
case!(axis_word_unknown, &with_body("    spring k between p1 and ground along up;\n"));
case!(potential_off_equilibrium, &with_head("    param g: m/s^2;\n    potential m1*g*x;\n"));
case!(potential_not_an_energy, &with_head("    potential k*x;\n"));
case!(sine_of_a_length, &with_head("    spring J*k on sin(x);\n"));
case!(sine_of_a_parameter_part, &with_head("    param a: 1;\n    spring J*k*a on sin(a + th);\n"));
case!(constant_offset, &with_head("    param l: m;\n    spring k on x + l/2;\n"));
case!(force_magnitude_constant, &with_head("    param F0: N;\n    force F0 along x;\n"));
case!(der_outside_a_force_law, &with_head("    spring k on der(x);\n"));
case!(second_derivative_in_force_law, &with_head("    force -m1*der(der(x)) along x;\n"));
case!(unknown_component, &with_head("    component part(s) {\n        mass m1 on x;\n    }\n    use prat(1);\n"));
case!(component_argument_count, &with_head("    component part(s) {\n        mass m1 on x;\n    }\n    use part(1, 2);\n"));
case!(component_that_uses_itself, &with_head("    component part(s) {\n        use part(s);\n    }\n    use part(1);\n"));
case!(error_inside_a_component_instance, &with_head("    component part(s) {\n        spring k on x$s;\n    }\n    use part(_f);\n"));
case!(output_with_a_constant_part, &with_head("    param l: m;\n    output gap = x + l;\n"));
case!(third_derivative, &with_head("    output jerk = der(der(der(x)));\n"));
case!(acceleration_of_an_input, &with_head("    output a_u = der(der(u));\n"));
case!(output_unit_mismatch, &with_head("    output travel: m/s = x - u;\n"));
case!(force_law_unit_mismatch, &with_head("    param c: N*s/m;\n    force -c*x along x;\n"));
case!(require_unit_mismatch, &with_head("    require m1 == k;\n"));
case!(numeric_suffix, &with_head("    spring 2.0f64*k on x;\n"));
case!(missing_model_keyword, "param m1: kg;\n");
case!(negative_mass, "model m {\n    param m1: kg;\n    coord x: m;\n    mass -m1 on x;\n}\n");
case!(zero_coefficient, &with_head("    spring 0*k on x;\n"));
case!(
    singular_mass_matrix,
    "model m {\n    param m1: kg;\n    param k: N/m;\n    coord x: m;\n    coord y: m;\n    mass m1 on x + y;\n    spring k on x;\n    spring k on y;\n}\n"
);
case!(relation_forces_a_parameter_to_zero, &with_head("    require m1 == 2*m1;\n"));
case!(relation_never_holds, &with_head("    require 1/m1 == 2/m1;\n"));
case!(non_ascii_name, "model m {\n    param ψ_c: kg;\n    param e\u{301}: kg;\n    coord x: m;\n}\n");
case!(overlong_name, &format!("model m {{\n    param {}: kg;\n}}\n", "k".repeat(65)));
case!(
    unused_parameter_and_input_warn,
    "model m {\n    param m1: kg;\n    param spare: m;\n    coord x: m;\n    input u: m;\n    mass m1 on x;\n}\n"
);
case!(
    independent_errors_reported_together,
    &with_head("    spring k on x - uu;\n    damper k on x;\n    mass m1 on x*th;\n    spring q on x;\n")
);
case!(syntax_errors_reported_together, "model m {\n    param m1 kg;\n    coord x: m;\n    mass m1 x;\n    spring on on x;\n}\n");

#[test]
fn locations_name_file_line_and_column() {
    let src = with_head("    spring k on th;\n");
    let r = model_spec::compile("freight.eom", &src).unwrap_err();
    let d = r.errors().next().unwrap();
    assert_eq!(r.location(d), "freight.eom:10:12");
}

#[test]
fn one_token_unit_change_is_rejected_at_that_element() {
    let ok = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_mass_chain.eom")).unwrap();
    model_spec::compile("chain.eom", &ok).unwrap();
    // `k2` is N/m; make `c1` a stiffness unit by changing one token of its declaration: N*s/m → N*m/m.
    let bad = ok.replace("param c1: N*s/m;", "param c1: N*m/m;");
    let r = model_spec::compile("chain.eom", &bad).unwrap_err();
    let errors: Vec<_> = r.errors().collect();
    assert_eq!(errors.len(), 1, "{r}");
    let line = bad.lines().position(|l| l.contains("spring k1, damper c1 on x1 - u;")).unwrap() + 1;
    assert!(r.location(errors[0]).starts_with(&format!("chain.eom:{line}:")), "{r}");
    assert!(errors[0].message.contains("unit mismatch in damper"), "{r}");
}

// A point's offset is a length: a plain number is said at the offset (it was said at the
// link as a sum of a length and a number); 0 needs no unit.
case!(
    point_offset_plain_number,
    "model m {\n    param m1: kg;\n    param J: kg*m^2;\n    param k: N/m;\n    param a: m;\n    body car: mass m1, inertia (J, J, J), free (z = z_c, pitch = th);\n    point p on car at (1.5, 0, -2*3);\n    point q on car at (a, 0, 0);\n    spring k between p and ground along z;\n    spring k between q and ground along z;\n}\n"
);

// A sine of a number beyond the kernel's ±1e6 rad: said at the sine, not by refusing
// every parameter set later.
case!(sine_of_a_huge_number, &with_head("    spring k*(2 + sin(2000000)) on x;\n"));

#[test]
fn a_zero_adds_to_any_unit_and_a_first_power_is_the_term() {
    // `0` is unitless but exactly zero: it may be added to a length.
    model_spec::compile("z.eom", &with_head("    spring k on 0 + x;\n")).unwrap();
    model_spec::compile("z.eom", &with_head("    spring k on (x - u)^1;\n")).unwrap();
    // x² has no first-order part: the spring would vanish, which is refused.
    let r = model_spec::compile("z.eom", &with_head("    spring k on x^2;\n")).unwrap_err();
    assert!(r.render_plain().contains("vanishes when linearised"), "{}", r.render_plain());
    let r = model_spec::compile("z.eom", &with_head("    spring k on x^-1;\n")).unwrap_err();
    assert!(r.render_plain().contains("power -1 of a term that depends on"), "{}", r.render_plain());
}

#[test]
fn a_suggestion_among_equally_close_names_is_the_first_in_order() {
    // Seven names one edit from `kz`; the suggestion must not depend on the map's order.
    let params: String = ["kg", "kf", "ke", "kd", "kb", "ka", "kc"].iter().map(|n| format!("    param {n}: N/m;\n")).collect();
    let src = format!("model m {{\n{params}    param m1: kg;\n    coord x: m;\n    mass m1 on x;\n    spring kz on x;\n}}\n");
    let src = &src;
    let r = model_spec::compile("s.eom", src).unwrap_err().render_plain();
    assert!(r.contains("did you mean `ka`?"), "{r}");
}

#[test]
fn force_magnitudes_without_a_linear_part_say_why() {
    let head = "model m {\n    param m1: kg;\n    param P: N;\n    coord x: m;\n    input F: N;\n    mass m1 on x;\n";
    let case = |body: &str| model_spec::compile("f.eom", &format!("{head}{body}}}\n")).unwrap_err().render_plain();
    assert!(case("    force F + P along x;\n").contains("has a constant part"));
    assert!(case("    force P along x;\n").contains("a constant force"));
    assert!(case("    force 0*F along x;\n").contains("identically zero"));
}

// Coulomb friction: its magnitude is a force for a sliding length (a moment for an
// angle), of parameters only, never a negative constant; its Δ must hold a coordinate.
case!(friction_of_the_wrong_unit, &with_head("    spring k on x;\n    friction k on x;\n"));
case!(
    friction_of_a_moment_on_a_length,
    "model m {\n    param m1: kg;\n    param k: N/m;\n    param T: N*m;\n    coord x: m;\n    mass m1 on x;\n    spring k on x;\n    friction T on x;\n}\n"
);
case!(friction_negative_constant, &with_head("    spring k on x;\n    friction -20 on x;\n"));
case!(
    friction_on_inputs_only,
    "model m {\n    param m1: kg;\n    param k: N/m;\n    param F: N;\n    coord x: m;\n    input u: m;\n    mass m1 on x;\n    spring k on x;\n    friction F on u;\n}\n"
);
case!(
    friction_of_a_coordinate,
    "model m {\n    param m1: kg;\n    param k: N/m;\n    coord x: m;\n    mass m1 on x;\n    spring k on x;\n    friction k*x on x;\n}\n"
);
case!(
    friction_without_on,
    "model m {\n    param m1: kg;\n    param F: N;\n    coord x: m;\n    mass m1 on x;\n    friction F along x;\n}\n"
);
case!(
    friction_identically_zero,
    "model m {\n    param m1: kg;\n    param k: N/m;\n    coord x: m;\n    mass m1 on x;\n    spring k on x;\n    friction 0 on x;\n}\n"
);

#[test]
fn friction_is_accepted_against_a_moving_support_and_on_angles() {
    // A force on a length, a moment on an angle, an input in Δ (friction against a moving
    // support), a product of parameters (µ·N): no diagnostics at all.
    let src = "model m {\n    param m1: kg;\n    param J: kg*m^2;\n    param k: N/m;\n    param mu: 1;\n    param N_w: N;\n    param T: N*m;\n    param kt: N*m/rad;\n    coord x: m;\n    coord th: rad;\n    input u: m;\n    mass m1 on x;\n    mass J on th;\n    spring k on x - u;\n    spring kt on th;\n    friction mu*N_w on x - u;\n    friction T on th;\n}\n";
    let c = model_spec::compile("f.eom", src).unwrap_or_else(|r| panic!("{}", r.render_plain()));
    assert!(c.warnings.diagnostics.is_empty(), "{}", c.warnings.render_plain());
    assert_eq!(c.model.friction_labels(), ["x - u", "th"]);
    // Friction is outside the linear matrices: C has no entry for it.
    assert_eq!(c.system.c.nonzeros(), 0);
}
