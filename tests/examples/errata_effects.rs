//! Numerical effect of each erratum of the report (docs/ERRATA.md):
//! `cargo run -p tests --example errata_effects`.
//!
//! For the bundled loaded car and an asymmetric variant of it, the damped eigenvalues of
//! the report's system Z(s) = M s² + C s + K (rows of tests/src/report.rs) with every
//! correction applied are compared with those of the same system with one correction
//! reverted; input-only errata are measured by a static response instead.

use kernels::generated::freight_car_13dof::{Kernel, Params};
use nalgebra::{Complex, DMatrix, DVector};
use tests::report::{self, Erratum, Form, N, NU, Row};

fn system(rows: &[Row], p: usize) -> DMatrix<f64> {
    DMatrix::from_fn(N, N, |i, j| rows[i].q[j][p])
}

/// Damped eigenvalues with positive imaginary part (oscillatory modes), sorted by frequency.
fn eigenvalues(rows: &[Row]) -> Vec<Complex<f64>> {
    let (k, c, m) = (system(rows, 0), system(rows, 1), system(rows, 2));
    let minv = m.try_inverse().expect("M regular");
    let mut a = DMatrix::zeros(2 * N, 2 * N);
    a.view_mut((0, N), (N, N)).copy_from(&DMatrix::identity(N, N));
    a.view_mut((N, 0), (N, N)).copy_from(&(-&minv * k));
    a.view_mut((N, N), (N, N)).copy_from(&(-&minv * c));
    let mut ev: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().filter(|l| l.im > 1e-6).collect();
    ev.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    ev
}

fn hz(l: Complex<f64>) -> f64 {
    l.norm() / (2.0 * std::f64::consts::PI)
}
fn zeta(l: Complex<f64>) -> f64 {
    -l.re / l.norm()
}

/// Largest change between paired eigenvalues: (mode frequency, Δf in Hz, Δζ).
fn largest_shift(a: &[Complex<f64>], b: &[Complex<f64>]) -> Option<(f64, f64, f64)> {
    if a.len() != b.len() {
        return None;
    }
    a.iter()
        .zip(b)
        .map(|(x, y)| (hz(*x), hz(*y) - hz(*x), zeta(*y) - zeta(*x)))
        .max_by(|p, q| (p.1.abs() + p.2.abs()).total_cmp(&(q.1.abs() + q.2.abs())))
}

/// Harmonic response amplitudes |q| = |Z(jω)⁻¹ B(jω) u| of the report system at `f` Hz
/// (K alone is singular: the car is free to translate and yaw as a whole).
fn harmonic_response(rows: &[Row], u: &[f64; NU], f: f64) -> Option<Vec<f64>> {
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
    let ev = |c: &[f64; 3]| Complex::new(c[0], 0.0) + s * c[1] + s * s * c[2];
    let z = DMatrix::from_fn(N, N, |i, j| ev(&rows[i].q[j]));
    let b = DMatrix::from_fn(N, NU, |i, j| ev(&rows[i].u[j]));
    let u = DVector::from_iterator(NU, u.iter().map(|x| Complex::new(*x, 0.0)));
    z.lu().solve(&(b * u)).map(|q| q.iter().map(|x| x.norm()).collect())
}

fn main() {
    let loaded = freightcar::data::params::<Kernel>(freightcar::data::LOADED_100T, "loaded_100t").expect("bundled data");
    let asym = Params {
        K_lf: 1.25 * loaded.K_lf,
        C_of: 0.5 * loaded.C_of,
        K_of: 0.8 * loaded.K_of,
        K_oa: 0.8 * loaded.K_oa,
        C_oa: 0.5 * loaded.C_oa,
        ..loaded
    };
    asym.validate().expect("valid variant");
    println!("Damped modes of the corrected report system (loaded_100t):");
    for l in eigenvalues(&report::rows(&loaded, Form::corrected())) {
        println!("  {:7.3} Hz  ζ = {:6.3}", hz(l), zeta(l));
    }
    println!();
    println!("asymmetric variant: K_lf ×1.25 (fore truck), K_of, K_oa ×0.8 and C_of, C_oa ×0.5 (left spring groups)");
    println!();
    for (name, p) in [("loaded_100t", loaded), ("asymmetric", asym)] {
        let base = eigenvalues(&report::rows(&p, Form::corrected()));
        for e in Erratum::ALL {
            let moved = eigenvalues(&report::rows(&p, Form::corrected().without(e)));
            match largest_shift(&base, &moved) {
                Some((f, df, dz)) if df.abs() > 1e-9 || dz.abs() > 1e-9 => {
                    println!("{name:12} {e:?}: largest eigenvalue change at the {f:.3} Hz mode: Δf = {df:+.3e} Hz, Δζ = {dz:+.3e}")
                }
                Some(_) => println!("{name:12} {e:?}: eigenvalues unchanged (< 1e-9)"),
                None => println!("{name:12} {e:?}: the number of oscillatory modes changes ({} → {})", base.len(), moved.len()),
            }
        }
    }
    println!();
    // Input-only effects, at 1 Hz: a 10 mm heave of all four fore wheels, and a 10 mm cross-level (left up) at the fore truck.
    let mut lift = [0.0; NU];
    let mut cross = [0.0; NU];
    for i in 1..=4 {
        lift[report::z(i)] = 0.01;
        cross[report::z(i)] = if i % 2 == 1 { 0.005 } else { -0.005 };
    }
    for ((label, u), (name, p)) in
        [("10 mm heave of the fore wheels at 1 Hz", &lift), ("10 mm cross-level at the fore truck at 1 Hz", &cross)]
            .into_iter()
            .flat_map(|x| [(x, ("loaded_100t", loaded)), (x, ("asymmetric", asym))])
    {
        let Some(good) = harmonic_response(&report::rows(&p, Form::corrected()), u, 1.0) else { continue };
        println!("{name}, {label}: corrected |z_f| = {:.3} mm, |θ_f| = {:.3} mrad", 1e3 * good[report::Z_F], 1e3 * good[report::THETA_F]);
        for e in [Erratum::Eq49Average, Erratum::Eq92Eq93Damping, Erratum::Eq95RollInputs] {
            if let Some(bad) = harmonic_response(&report::rows(&p, Form::corrected().without(e)), u, 1.0) {
                println!(
                    "  with {e:?} as printed: |z_f| = {:.3} mm, |θ_f| = {:.3} mrad",
                    1e3 * bad[report::Z_F],
                    1e3 * bad[report::THETA_F]
                );
            }
        }
    }
}
