//! The eigen-solver of `analysis` chosen by measurement: the state matrix's eigenvalues
//! (no vectors, what a band map's count needs) by nalgebra's real Schur decomposition
//! (`complex_eigenvalues`, the one `analysis` uses) beside faer's (`Mat::eigenvalues`,
//! sequential), on state matrices A = [0 I; -M⁻¹K -M⁻¹C] of N = 13 to 200 coordinates
//! (M symmetric positive definite, K with a non-symmetric part as creep gives, C
//! symmetric), with the largest difference of the two spectra relative to the largest
//! root.
//!
//!     cargo run --release --manifest-path solvers/Cargo.toml
//!
//! (LAPACK through a crate, the third candidate, needs a system LAPACK or a Fortran
//! build that this project's machines do not have; `python/bench/bands.py` measures
//! LAPACK's `dgeev` through SciPy instead.)

use nalgebra::DMatrix;
use std::time::Instant;

/// A fixed pseudo-random sequence (no dependency), uniform in [-0.5, 0.5).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
}

/// A state matrix of `n` coordinates.
fn state(n: usize, seed: u64) -> DMatrix<f64> {
    let mut r = Lcg(seed);
    let g = DMatrix::from_fn(n, n, |_, _| r.next());
    let m = &g * g.transpose() * 0.1 + DMatrix::identity(n, n);
    let h = DMatrix::from_fn(n, n, |_, _| r.next());
    let k = (&h * h.transpose()) * 1e4 + DMatrix::from_fn(n, n, |_, _| 2e3 * r.next());
    let d = DMatrix::from_fn(n, n, |_, _| r.next());
    let c = (&d * d.transpose()) * 10.0;
    let minv = m.cholesky().unwrap().inverse();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &c));
    a
}

/// Seconds per call of `f`, over `reps` calls after one warm-up.
fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let _ = f();
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(f());
    }
    t.elapsed().as_secs_f64() / reps as f64
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    for &n in &[13usize, 25, 50, 100, 200] {
        let a = state(n, 7 + n as u64);
        let fa = faer::Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| a[(i, j)]);
        let reps = (2_000_000 / (n * n * n)).max(3);
        let tn = time(reps, || a.clone().complex_eigenvalues());
        let tf = time(reps, || fa.eigenvalues().unwrap());
        let mut en: Vec<(f64, f64)> = a.clone().complex_eigenvalues().iter().map(|z| (z.re, z.im)).collect();
        let mut ef: Vec<(f64, f64)> = fa.eigenvalues().unwrap().iter().map(|z| (z.re, z.im)).collect();
        let key = |p: &(f64, f64)| (p.0 * 1e6).round() as i64 * 1_000_000_000 + (p.1 * 1e3).round() as i64;
        en.sort_by_key(key);
        ef.sort_by_key(key);
        let scale = en.iter().map(|p| p.0.hypot(p.1)).fold(0.0, f64::max);
        let diff = en.iter().zip(&ef).map(|(x, y)| (x.0 - y.0).hypot(x.1 - y.1)).fold(0.0, f64::max) / scale;
        println!(
            "N={n:4} (state {:4}): nalgebra {:10.1} us  faer {:10.1} us  ratio {:.2}  max rel diff {diff:.1e}",
            2 * n,
            tn * 1e6,
            tf * 1e6,
            tn / tf
        );
    }
}
