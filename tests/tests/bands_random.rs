//! The band scan on models a user would write: random trucks of one to three wheelsets
//! under linear creep (each wheelset's lateral and yaw tied to a frame by random primary
//! springs, random masses, creep coefficients and conicity), some with a decoupled
//! undamped bounce (a root on the axis at every speed, in a block of its own). Every
//! crossing the scan reports must be its root's zero to 2e-9 m/s: the root nearest the
//! crossing's eigenvalue, solved afresh, has Re λ of opposite signs either side, in the
//! direction of the reported slope; and the count just above (past the count's neutral
//! band) is the one reported.

use analysis::Complex;
use analysis::bands::{self, ScanSpec};
use analysis::stability::{self, SpeedFamily};
use runtime::Runtime;

/// The text of a truck of `wheelsets` wheelsets (1–3), with a bounce `z` of its own if
/// `bounce`.
fn truck_text(wheelsets: usize, bounce: bool) -> String {
    let mut s = String::from(
        "model random_truck {\n    param m_w: kg; param J_w: kg*m^2; param m_f: kg; param J_f: kg*m^2;\n    \
         param f11: N; param f22: N; param lambda: 1; param r0: m; param a0: m; param V: m/s;\n    \
         param kx: N/m; param ky: N/m; param b: m; param m_z: kg; param k_z: N/m;\n    \
         coord y_f: m; coord psi_f: rad;\n    mass m_f on y_f; mass J_f on psi_f;\n",
    );
    for i in 1..=wheelsets {
        // Wheelsets at −b, 0, +b along the frame (one: at its centre).
        let x = if wheelsets == 1 { 0 } else { [-1, 1, 0][i - 1] };
        let arm = match x {
            0 => String::new(),
            1 => " - b*psi_f".into(),
            _ => " + b*psi_f".into(),
        };
        s.push_str(&format!(
            "    coord y{i}: m; coord psi{i}: rad;\n    mass m_w on y{i}; mass J_w on psi{i};\n    \
             force -2*f22/V*der(y{i}) + 2*f22*psi{i} along y{i};\n    \
             force -2*f11*a0^2/V*der(psi{i}) - 2*f11*a0*lambda/r0*y{i} along psi{i};\n    \
             spring ky on y{i} - y_f{arm};\n    spring kx*a0^2 on psi{i} - psi_f;\n"
        ));
    }
    if bounce {
        s.push_str("    coord z: m;\n    mass m_z on z;\n    spring k_z on z;\n");
    }
    s.push_str("}\n");
    s
}

/// A uniform number in `lo..hi` (log-uniform when `log`) from a fixed sequence.
struct Draw(u64);

impl Draw {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn log_within(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
}

/// Random parameter values in the model's order.
fn values(model: &Runtime, d: &mut Draw) -> Vec<f64> {
    use analysis::Parametric;
    model
        .param_names()
        .iter()
        .map(|name| match name.as_str() {
            "m_w" => d.within(800.0, 2500.0),
            "J_w" => d.within(500.0, 1500.0),
            "m_f" => d.within(1000.0, 6000.0),
            "J_f" => d.within(1000.0, 6000.0),
            "f11" | "f22" => d.log_within(1e5, 1e7),
            "lambda" => d.within(0.05, 0.4),
            "r0" => d.within(0.4, 0.5),
            "a0" => d.within(0.7, 0.8),
            "V" => 20.0,
            "kx" | "ky" => d.log_within(1e5, 1e7),
            "b" => d.within(0.8, 1.3),
            "m_z" => d.within(100.0, 2000.0),
            "k_z" => d.log_within(1e5, 1e7),
            other => panic!("no value for {other}"),
        })
        .collect()
}

#[test]
fn every_crossing_of_a_random_truck_is_its_roots_zero() {
    let mut d = Draw(0x5eed);
    let (mut crossed, mut cases) = (0, 0);
    for wheelsets in 1..=3 {
        for bounce in [false, true] {
            let model = Runtime::from_text("random_truck.eom", &truck_text(wheelsets, bounce)).expect("the truck compiles");
            for _ in 0..4 {
                let f = SpeedFamily::new(&model, values(&model, &mut d), "V").expect("a valid set");
                let map = bands::scan(&f, ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 }, &[], |_| {}).expect("the scan");
                assert_eq!(map.neutral, usize::from(bounce), "{wheelsets} wheelsets, bounce {bounce}: neutral roots");
                let re_near = |v: f64, lam: Complex<f64>| {
                    stability::eigenvalues(&f, v)
                        .unwrap()
                        .into_iter()
                        .min_by(|a, b| (a - lam).norm().total_cmp(&(b - lam).norm()))
                        .unwrap()
                        .re
                };
                let scale = |v: f64| stability::eigenvalues(&f, v).unwrap().iter().map(|l| l.norm()).fold(0.0, f64::max);
                let count = |v: f64| {
                    let ev = stability::eigenvalues(&f, v).unwrap();
                    ev.iter().filter(|l| l.re > 1e-11 * scale(v)).count()
                };
                for c in &map.crossings {
                    let h = 2e-9 * c.speed.max(1.0);
                    let (below, above) = (re_near(c.speed - h, c.eigenvalue), re_near(c.speed + h, c.eigenvalue));
                    assert!(below * above < 0.0, "{wheelsets} wheelsets at {} m/s: Re λ {below:e} below, {above:e} above", c.speed);
                    assert_eq!((above - below).signum(), c.slope.signum(), "{wheelsets} wheelsets at {} m/s", c.speed);
                    // Past the count's neutral band (Re λ within 1e-11 of the largest root).
                    let past = (1e-6f64).max(4e-11 * scale(c.speed) / c.slope.abs());
                    assert_eq!(count(c.speed + past), c.unstable_after, "{wheelsets} wheelsets: count above {} m/s", c.speed);
                }
                crossed += usize::from(!map.crossings.is_empty());
                cases += 1;
            }
        }
    }
    assert!(2 * crossed >= cases, "only {crossed} of {cases} random trucks cross below 60 m/s: the test would prove little");
}
