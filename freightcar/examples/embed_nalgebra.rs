//! A kernel in your own Rust code with nalgebra and num-complex (as nalgebra re-exports
//! it): assemble the loaded freight car, copy M, C, K, B0 into `DMatrix`es, and solve
//! Z(jω) H = B0 for the frequency response of every coordinate to one input, by hand.
//! `kernels::analysis` does the same (and more) for any model; this shows the data path.
//!
//! `cargo run -p freightcar --example embed_nalgebra`

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use kernels::Model;
use kernels::generated::freight_car_13dof::{self as car, Kernel};
use nalgebra::{Complex, DMatrix};

fn main() {
    // Parameters: from the bundled file here; in your tool, `car::Params { m_s: …, … }` or
    // `Params::from_slice` in `car::PARAMS` order.
    let p = freightcar::data::params::<Kernel>(freightcar::data::LOADED_100T, "loaded").expect("bundled set");
    p.validate().expect("a valid parameter set");
    let mut m = car::Matrices::zeros();
    car::assemble(&p, &mut m);
    // Row-major slices through the trait, into nalgebra's column-major storage.
    let (n, nu) = (car::N, car::NU);
    let dense = |a: &[f64], cols: usize| DMatrix::from_row_slice(n, cols, a);
    let (mm, cm, km) = (dense(Kernel::m(&m), n), dense(Kernel::c(&m), n), dense(Kernel::k(&m), n));
    let (b0, b1) = (dense(Kernel::b0(&m), nu), dense(Kernel::b1(&m), nu));
    // Z(jω) = K − ω² M + jω C and B(jω) = B0 + jω B1 (u̇ = jω u); H = Z⁻¹ B.
    let f_hz = 2.0;
    let w = 2.0 * std::f64::consts::PI * f_hz;
    let z = DMatrix::from_fn(n, n, |i, j| Complex::new(km[(i, j)] - w * w * mm[(i, j)], w * cm[(i, j)]));
    let input = car::INPUTS.iter().position(|s| *s == "z1").expect("input z1");
    let b = DMatrix::from_fn(n, 1, |i, _| Complex::new(b0[(i, input)], w * b1[(i, input)]));
    let h = z.lu().solve(&b).expect("Z(jω) is regular at 2 Hz");
    println!("|H| from z1 (m) at {f_hz} Hz, in the units of each coordinate per m:");
    for (k, name) in car::COORDS.iter().enumerate() {
        println!("  {name:8} {:10.4e} ({})", h[k].norm(), car::COORD_UNITS[k]);
    }
    // The same column from the analysis layer.
    let sys = analysis::System::of::<Kernel>(&p);
    let mut ws = analysis::frf::FrfWorkspace::for_inputs(&sys, &[input]);
    let frf = ws.solve(w).expect("regular at 2 Hz");
    let diff = (0..n).map(|i| (frf.get(i, 0) - h[i]).norm() / h[i].norm().max(1e-300)).fold(0.0, f64::max);
    println!("analysis::frf gives the same column: largest relative difference {diff:.1e}");
    assert!(diff < 1e-9, "the two frequency responses differ");
}
