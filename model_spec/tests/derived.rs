//! Derived parameters (`sin`, `cos`, `sqrt` of parameters, division by sums) against
//! the same quantities computed by hand: their matrices, their sharing, their units,
//! their sensitivities by the chain rule, and the expansion of a sine about a parameter angle.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use model_spec::{Compiled, DerivedFunc, compile};

fn compiled(text: &str) -> Compiled {
    compile("derived.eom", text).unwrap_or_else(|e| panic!("{}", e.render_plain()))
}

/// Every symbol's values for the parameters named in `values`.
fn symbols(c: &Compiled, values: &[(&str, f64)]) -> Vec<f64> {
    let v: Vec<f64> = c.model.params.iter().map(|p| values.iter().find(|(n, _)| *n == p.name).map(|x| x.1).expect("a value")).collect();
    c.model.symbol_values(&v)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-13 * a.abs().max(b.abs()).max(1.0)
}

/// A spring inclined at α in the x–y plane: K = k·[c², cs; cs, s²]; a reduced mass
/// m·M/(m + M); a damper of ratio ζ, c = 2ζ·√(k·m).
#[test]
fn an_inclined_spring_a_reduced_mass_and_a_damping_ratio() {
    let c = compiled(
        "model incline {
            param m: kg; param M: kg; param k: N/m; param alpha: rad; param zeta: 1;
            coord x: m; coord y: m;
            mass m*M/(m + M) on x;
            mass m on y;
            spring k on cos(alpha)*x + sin(alpha)*y;
            damper 2*zeta*sqrt(k*m) on y;
        }",
    );
    let (m, big, k, alpha, zeta) = (2.0, 5.0, 300.0, 0.35f64, 0.04);
    let v = symbols(&c, &[("m", m), ("M", big), ("k", k), ("alpha", alpha), ("zeta", zeta)]);
    let kk = c.system.k.eval(&v);
    let (s, co) = alpha.sin_cos();
    for (got, want) in kk.iter().zip([k * co * co, k * co * s, k * co * s, k * s * s]) {
        assert!(close(*got, want), "K: {got} vs {want}");
    }
    assert!(close(c.system.m.eval(&v)[0], m * big / (m + big)));
    assert!(close(c.system.c.eval(&v)[3], 2.0 * zeta * (k * m).sqrt()));
    let funcs: Vec<DerivedFunc> = c.model.derived.iter().map(|d| d.func).collect();
    // A sine and its cosine come as a pair (the derivative of each is the other).
    assert_eq!(funcs, [DerivedFunc::Inv, DerivedFunc::Sin, DerivedFunc::Cos, DerivedFunc::Sqrt]);
    // The damper's unit checks: √(N/m·kg) = kg/s, times ζ is N·s/m.
    assert_eq!(c.model.derived[3].dim.written(), "kg/s");
}

/// Equal arguments share one derived parameter: 1/(a + b), 2/(2a + 2b) and −1/(−a − b)
/// are one `inv(a + b)`; sin(−a) is −sin(a) and cos(−a) is cos(a); √(9/4) is folded to 3/2.
#[test]
fn equal_arguments_share_one_derived_parameter() {
    let c = compiled(
        "model share {
            param a: kg; param b: kg; param k: N/m; param t: rad;
            coord x: m;
            mass a*b/(a + b) + 2*a*b/(2*a + 2*b) - a*b/(-a - b) on x;
            spring k*(sin(t)^2 + sin(-t)^2 + cos(-t) + cos(t) + sqrt(9/4)) on x;
        }",
    );
    let names: Vec<&str> = c.model.derived.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["inv(a + b)", "sin(t)", "cos(t)"]);
    let v = symbols(&c, &[("a", 1.5), ("b", 2.5), ("k", 10.0), ("t", 0.7)]);
    assert!(close(c.system.m.eval(&v)[0], 3.0 * 1.5 * 2.5 / 4.0));
    let want = 10.0 * (2.0 * 0.7f64.sin().powi(2) + 2.0 * 0.7f64.cos() + 1.5);
    assert!(close(c.system.k.eval(&v)[0], want), "{} vs {want}", c.system.k.eval(&v)[0]);
}

/// A pendulum hanging at an angle α₀ held by a steady moment: sin and cos of α₀ + θ
/// expanded about θ = 0 give the stiffness m·g·l·cos α₀, and the origin is an
/// equilibrium once the load's first-order part cancels the potential's.
#[test]
fn a_sine_about_a_parameter_angle_expands_around_it() {
    let c = compiled(
        "model offset_pendulum {
            param m: kg; param l: m; param g: m/s^2; param a0: rad;
            coord th: rad;
            mass m*l^2 on th;
            potential -m*g*l*cos(a0 + th) - m*g*l*sin(a0)*th;
        }",
    );
    let v = symbols(&c, &[("m", 3.0), ("l", 0.8), ("g", 9.81), ("a0", 0.4)]);
    assert!(close(c.system.k.eval(&v)[0], 3.0 * 9.81 * 0.8 * 0.4f64.cos()));
    // Without the balancing moment the origin is not an equilibrium: an error naming ∂V/∂θ.
    let err = compile(
        "e.eom",
        "model e { param m: kg; param l: m; param g: m/s^2; param a0: rad; coord th: rad; mass m*l^2 on th; potential -m*g*l*cos(a0 + th); }",
    )
    .unwrap_err()
    .render_plain();
    assert!(err.contains("sin(a0)"), "{err}");
}

/// d/dp through derived parameters by the chain rule equals a central difference of the
/// entries, for every parameter (the random-model differential test does this for
/// generated models; here for each function on its own).
#[test]
fn sensitivities_follow_the_chain_rule() {
    let c = compiled(
        "model chain {
            param m: kg; param M: kg; param k: N/m; param t: rad;
            coord x: m;
            mass m + M*sin(t)^2 on x;
            spring k*cos(t*m/M)/(1 + sin(t)^2) + sqrt(k*k*m/M) on x;
        }",
    );
    let base = [("m", 2.0), ("M", 3.0), ("k", 40.0), ("t", 0.6)];
    for (s, sens) in c.sensitivities.iter().enumerate() {
        let at = |d: f64| {
            let mut v = base;
            v[s].1 += d;
            symbols(&c, &v)
        };
        let h = 1e-6 * base[s].1;
        for (mat, dmat) in c.system.matrices().into_iter().zip(sens.matrices()) {
            let fd: Vec<f64> = mat.eval(&at(h)).iter().zip(mat.eval(&at(-h))).map(|(a, b)| (a - b) / (2.0 * h)).collect();
            let exact = dmat.eval(&symbols(&c, &base));
            for (e, f) in exact.iter().zip(&fd) {
                assert!((e - f).abs() <= 1e-6 * e.abs().max(1.0), "∂/∂{}: exact {e}, central difference {f}", base[s].0);
            }
        }
    }
}

/// A parameter used only inside a derived parameter is used; an expression for a tool may
/// use the model's derived parameters but no new ones.
#[test]
fn parameters_inside_derived_ones_are_used_and_tools_see_only_the_models_own() {
    let c = compiled("model used { param m: kg; param k: N/m; param t: rad; coord x: m; mass m on x; spring k*cos(t) on x; }");
    assert!(c.warnings.diagnostics.is_empty(), "{}", c.warnings.render_plain());
    let p = c.model.param_expr("k*cos(t)").expect("the model computes cos(t)");
    assert_eq!(p, c.system.k.get(0, 0).clone());
    let err = c.model.param_expr("sqrt(k*m)").unwrap_err().render_plain();
    assert!(err.contains("is not a function of parameters that the model computes"), "{err}");
}

/// sin²u + cos²u = 1 is known to the algebra where a derived parameter's argument would
/// otherwise cancel in f64: 10⁻²⁰/(sin²a + cos²a − 1 + 10⁻²⁰) is 1 exactly (it came out
/// 50 % off, or refused a valid set), √(sin²a + cos²a) is 1, sin(cos²a + sin²a − 1) is 0.
#[test]
fn the_pythagorean_identity_decides_a_cancelling_argument() {
    let c = compiled(
        "model pythagoras {
            param k: N/m; param a: rad; param b: rad; param m: kg;
            coord x: m; coord y: m; coord z: m;
            spring k*1e-20/(sin(a)^2 + cos(a)^2 - 1 + 1e-20) on x;
            spring k*sqrt(sin(b)^2 + cos(b)^2) on y;
            spring k*(2 + sin(cos(a)^2 + sin(a)^2 - 1)) on z;
            mass m on x; mass m on y; mass m on z;
        }",
    );
    for a in [0.3, 1.1, -2.5, 1e3] {
        let v = symbols(&c, &[("k", 7.0), ("a", a), ("b", 0.7), ("m", 1.0)]);
        let kk = c.system.k.eval(&v);
        assert_eq!([kk[0], kk[4], kk[8]], [7.0, 7.0, 14.0], "a = {a}");
    }
    // None of the three needed a reciprocal, a root or a sine of its own.
    assert!(c.model.derived.iter().all(|d| d.func != DerivedFunc::Inv && d.func != DerivedFunc::Sqrt), "{:?}", c.model.derived);
}

/// The identity is used only where it shortens: cos⁴a stays cos⁴a (1 − 2 sin²a + sin⁴a
/// is longer), and an argument that is not an identity keeps its value.
#[test]
fn the_pythagorean_identity_only_shortens() {
    let c = compiled(
        "model longer {
            param k: N/m; param a: rad; param m: kg;
            coord x: m;
            spring k/(cos(a)^4 + 1) on x;
            mass m on x;
        }",
    );
    let inv = c.model.derived.iter().find(|d| d.func == DerivedFunc::Inv).expect("a reciprocal");
    assert_eq!(inv.arg.len(), 2, "{}", inv.name);
    let v = symbols(&c, &[("k", 3.0), ("a", 0.4), ("m", 1.0)]);
    assert!(close(c.system.k.eval(&v)[0], 3.0 / (0.4f64.cos().powi(4) + 1.0)));
}

/// A divisor that the identity makes zero is a located division by zero, not `inv(0)`
/// refusing every parameter set.
#[test]
fn a_divisor_that_is_zero_by_the_identity_is_a_located_error() {
    let text = "model z {\n    param k: N/m; param a: rad; param m: kg;\n    coord x: m;\n    spring k/(sin(a)^2 + cos(a)^2 - 1) on x;\n    mass m on x;\n}\n";
    let e = compile("z.eom", text).map(|_| ()).expect_err("refused").render_plain();
    assert!(e.contains("division by zero") && e.contains("z.eom:4:14") && e.contains("sin²u + cos²u = 1"), "{e}");
}

/// A parameter used only in an output (its acceleration part too) is used: no warning.
/// It was called unused ("remove it") when it scaled only `der(der(x))`.
#[test]
fn a_parameter_used_only_in_an_output_is_used() {
    let c = compiled(
        "model outp {
            param k: N/m; param m: kg; param s: 1; param r: 1; param t: 1;
            input u: m;
            coord x: m;
            spring k on x - u;
            mass m on x;
            output acc: m/s^2 = s*der(der(x));
            output vel: m/s = r*der(x);
            output rel: m = t*u;
        }",
    );
    assert!(c.warnings.diagnostics.is_empty(), "{}", c.warnings.render_plain());
}
