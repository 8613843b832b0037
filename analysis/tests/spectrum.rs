//! The state eigenvalues solved block by block equal those of the whole state matrix:
//! random systems made of decoupled blocks (each a random M = GGᵀ + I, a non-symmetric K
//! as creep gives, a C), their coordinates shuffled, against nalgebra's Schur
//! decomposition of the full 2N state matrix; and the blocks found are the ones planted.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::{Complex, System, spectrum};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// A system of blocks of the given sizes, entries from `draw` (in [-0.5, 0.5)), its
/// coordinates in the order `perm`; returns it and the planted blocks (sorted indices).
fn planted(sizes: &[usize], draw: &mut impl FnMut() -> f64, perm: &[usize]) -> (System, Vec<Vec<usize>>) {
    let n: usize = sizes.iter().sum();
    let (mut m, mut c, mut k) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let mut blocks = Vec::new();
    let mut at = 0;
    for &s in sizes {
        let rand = |draw: &mut dyn FnMut() -> f64| DMatrix::from_fn(s, s, |_, _| draw() + if draw() > 0.0 { 0.6 } else { -0.6 });
        let g = rand(draw);
        let mb = &g * g.transpose() + DMatrix::identity(s, s);
        let h = rand(draw);
        let kb = &h * h.transpose() * 50.0 + rand(draw) * 5.0;
        let d = rand(draw);
        let cb = &d * d.transpose();
        let idx: Vec<usize> = (at..at + s).map(|i| perm[i]).collect();
        for i in 0..s {
            for j in 0..s {
                m[(idx[i], idx[j])] = mb[(i, j)];
                c[(idx[i], idx[j])] = cb[(i, j)];
                k[(idx[i], idx[j])] = kb[(i, j)];
            }
        }
        let mut sorted = idx.clone();
        sorted.sort_unstable();
        blocks.push(sorted);
        at += s;
    }
    blocks.sort();
    let names = |p: &str| (0..n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
    let sys = System {
        m,
        c,
        k,
        b0: DMatrix::zeros(n, 0),
        b1: DMatrix::zeros(n, 0),
        coords: names("q"),
        coord_units: vec!["m".into(); n],
        inputs: vec![],
        input_units: vec![],
    };
    (sys, blocks)
}

/// The largest distance from a root of `a` to the nearest unused root of `b`, relative
/// to the largest root (each root of `b` used once).
fn spectra_distance(a: &[Complex<f64>], b: &[Complex<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().map(|l| l.norm()).fold(0.0, f64::max).max(1e-300);
    let mut free: Vec<Complex<f64>> = b.to_vec();
    let mut worst = 0.0f64;
    for l in a {
        let (i, d) = free.iter().enumerate().map(|(i, m)| (i, (l - m).norm())).min_by(|x, y| x.1.total_cmp(&y.1)).unwrap();
        worst = worst.max(d / scale);
        free.swap_remove(i);
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn block_eigenvalues_are_the_whole_state_matrixs(
        sizes in proptest::collection::vec(1usize..6, 1..5),
        seed in any::<u64>(),
        shuffle in any::<u64>(),
    ) {
        let mut state = seed | 1;
        let mut draw = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let n: usize = sizes.iter().sum();
        // A permutation from `shuffle` (Fisher–Yates on a second sequence).
        let mut perm: Vec<usize> = (0..n).collect();
        let mut s = shuffle | 1;
        for i in (1..n).rev() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            perm.swap(i, (s >> 33) as usize % (i + 1));
        }
        let (sys, planted_blocks) = planted(&sizes, &mut draw, &perm);
        prop_assert_eq!(spectrum::blocks(&sys), planted_blocks);
        let by_blocks = sys.state_eigenvalues().unwrap();
        let whole: Vec<Complex<f64>> = sys.state_matrix().unwrap().complex_eigenvalues().iter().copied().collect();
        let d = spectra_distance(&by_blocks, &whole);
        prop_assert!(d < 1e-9, "block roots {:?} vs whole {:?}: {:e}", by_blocks, whole, d);
    }
}
