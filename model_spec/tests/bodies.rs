//! Bodies, points and links against kinematics written another way: a link's stiffness
//! matrix is k·JᵀJ with J = (n, r × n) over (x, y, z, roll, pitch, yaw), since
//! n·(θ × r) = θ·(r × n); and a body's M holds its mass on each free translation and its
//! principal inertias on its free rotations.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use model_spec::compile;

/// Values of the parameters in declaration order.
fn eval(c: &model_spec::Compiled, m: &model_spec::Matrix, values: &[(&str, f64)]) -> Vec<f64> {
    let v: Vec<f64> = c.model.params.iter().map(|p| values.iter().find(|(n, _)| *n == p.name).map(|x| x.1).expect("a value")).collect();
    m.eval(&v)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// One body free in all six motions, one point at (rx, ry, rz), a spring to ground along
/// each of several axes: K equals k·JᵀJ for every axis, and M is diag(m, m, m, Jx, Jy, Jz).
#[test]
fn a_link_on_a_free_body_is_k_jt_j() {
    let (m, jx, jy, jz, k, r) = (3.0, 0.4, 0.7, 1.1, 250.0, [0.3, -0.45, 0.8]);
    for (axis, n) in [
        ("x", [1.0, 0.0, 0.0]),
        ("y", [0.0, 1.0, 0.0]),
        ("z", [0.0, 0.0, 1.0]),
        ("(0.6, 0, 0.8)", [0.6, 0.0, 0.8]),
        ("(0, -0.8, 0.6)", [0.0, -0.8, 0.6]),
        ("(2/3, 1/3, -2/3)", [2.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0]),
    ] {
        let text = format!(
            "model free_body {{
                param m: kg; param Jx: kg*m^2; param Jy: kg*m^2; param Jz: kg*m^2; param k: N/m;
                param rx: m; param ry: m; param rz: m;
                body b: mass m, inertia (Jx, Jy, Jz), free (x = x, y = y, z = z, roll = phi, pitch = theta, yaw = psi);
                point p on b at (rx, ry, rz);
                spring k between p and ground along {axis};
            }}"
        );
        let c = compile("free_body.eom", &text).unwrap_or_else(|e| panic!("{}", e.render_plain()));
        let names: Vec<&str> = c.model.coords.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["x", "y", "z", "phi", "theta", "psi"]);
        let values = [("m", m), ("Jx", jx), ("Jy", jy), ("Jz", jz), ("k", k), ("rx", r[0]), ("ry", r[1]), ("rz", r[2])];
        let rn = cross(r, n);
        let j = [n[0], n[1], n[2], rn[0], rn[1], rn[2]];
        let kk = eval(&c, &c.system.k, &values);
        for a in 0..6 {
            for b in 0..6 {
                let want = k * j[a] * j[b];
                assert!((kk[a * 6 + b] - want).abs() < 1e-12 * k, "along {axis}: K[{a}][{b}] = {}, k·JᵀJ = {want}", kk[a * 6 + b]);
            }
        }
        let mm = eval(&c, &c.system.m, &values);
        let diag = [m, m, m, jx, jy, jz];
        for a in 0..6 {
            for b in 0..6 {
                assert_eq!(mm[a * 6 + b], if a == b { diag[a] } else { 0.0 }, "M[{a}][{b}]");
            }
        }
    }
}

/// Two bodies linked point to point, and a point driven by an input: Δ = n·(u_a − u_b)
/// and, with an input end, Δ = n·u_a − u. A bar in bounce and pitch on two inputs gives
/// the textbook K and B0.
#[test]
fn bounce_and_pitch_of_a_bar_on_two_inputs() {
    let text = "model bar {
        param m: kg; param J: kg*m^2; param k1: N/m; param k2: N/m; param a: m; param b: m;
        input z1: m; input z2: m;
        body bar: mass m, inertia (0, J, 0), free (z = z, pitch = theta);
        point front on bar at (a, 0, 0);
        point rear on bar at (-b, 0, 0);
        spring k1 between front and z1 along z;
        spring k2 between rear and z2 along z;
    }";
    let c = compile("bar.eom", text).unwrap_or_else(|e| panic!("{}", e.render_plain()));
    let (k1, k2, a, b) = (2e4, 3e4, 1.2, 1.5);
    let v = [("m", 1000.0), ("J", 800.0), ("k1", k1), ("k2", k2), ("a", a), ("b", b)];
    // The front point moves down by θ·a when the bar pitches nose down (right-handed y).
    assert_eq!(eval(&c, &c.system.k, &v), vec![k1 + k2, -k1 * a + k2 * b, -k1 * a + k2 * b, k1 * a * a + k2 * b * b]);
    assert_eq!(eval(&c, &c.system.b0, &v), vec![k1, k2, -k1 * a, k2 * b]);
}

/// Point to point between two bodies: the relative displacement, so a common translation
/// does not deflect the link.
#[test]
fn a_link_between_two_bodies_sees_only_their_relative_motion() {
    let text = "model pair {
        param m1: kg; param m2: kg; param J: kg*m^2; param k: N/m; param h: m;
        body lower: mass m1, free (y = y1);
        body upper: mass m2, inertia (J, 0, 0), free (y = y2, roll = phi);
        point p on lower at (0, 0, 0);
        point q on upper at (0, 0, -h);
        spring k between q and p along y;
    }";
    let c = compile("pair.eom", text).unwrap_or_else(|e| panic!("{}", e.render_plain()));
    let (k, h) = (5e3, 0.6);
    let v = [("m1", 10.0), ("m2", 20.0), ("J", 3.0), ("k", k), ("h", h)];
    // Coordinates in declaration order: y1, y2, phi. Δ = (y2 + h·φ) − y1.
    let kk = eval(&c, &c.system.k, &v);
    let j = [-1.0, 1.0, h];
    for a in 0..3 {
        for b in 0..3 {
            assert!((kk[a * 3 + b] - k * j[a] * j[b]).abs() < 1e-9, "K[{a}][{b}] = {}", kk[a * 3 + b]);
        }
    }
    let rigid = [1.0, 1.0, 0.0];
    let f: Vec<f64> = (0..3).map(|a| (0..3).map(|b| kk[a * 3 + b] * rigid[b]).sum()).collect();
    assert!(f.iter().all(|x| x.abs() < 1e-9), "a common translation loads the link: {f:?}");
}
