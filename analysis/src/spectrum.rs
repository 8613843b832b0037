//! The state eigenvalues of a checked system, solved block by block where the model
//! decouples. A linear vehicle model often falls apart into independent subsystems (the
//! freight car's lateral–yaw–roll coordinates and its vertical–pitch ones: no entry of M,
//! C or K couples them), and the eigenvalues of a block-diagonal state matrix are those
//! of its blocks: the same roots, for the cube of each block's size instead of the
//! cube of the whole (the car's 20 + 6 instead of 26: half the work of every solve
//! of a band map). The blocks are read from the matrices themselves at each call (an
//! entry that vanishes only at this speed splits them only here, which is still exact).

use super::{AnalysisError, Complex, System};
use nalgebra::DMatrix;

/// The coordinates of each decoupled block: the connected components of the graph with
/// an edge i–j wherever M, C or K has a non-zero at (i, j) or (j, i); each sorted, the
/// blocks by their first coordinate.
pub fn blocks(sys: &System) -> Vec<Vec<usize>> {
    let n = sys.n();
    let coupled = |i: usize, j: usize| [&sys.m, &sys.c, &sys.k].iter().any(|a| a[(i, j)] != 0.0 || a[(j, i)] != 0.0);
    let mut block_of = vec![usize::MAX; n];
    let mut out: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if block_of[start] != usize::MAX {
            continue;
        }
        let id = out.len();
        block_of[start] = id;
        let (mut members, mut stack) = (Vec::new(), vec![start]);
        while let Some(i) = stack.pop() {
            members.push(i);
            for (j, b) in block_of.iter_mut().enumerate() {
                if *b == usize::MAX && coupled(i, j) {
                    *b = id;
                    stack.push(j);
                }
            }
        }
        members.sort_unstable();
        out.push(members);
    }
    out
}

/// The 2N eigenvalues of the state matrix of a checked system, block by block (in the
/// order of [`blocks`]; each block's as its Schur decomposition gives them).
pub(crate) fn state_eigenvalues(sys: &System) -> Result<Vec<Complex<f64>>, AnalysisError> {
    let parts = blocks(sys);
    if parts.len() == 1 {
        return Ok(super::state_matrix_of(&sys.m, &sys.c, &sys.k)?.complex_eigenvalues().iter().copied().collect());
    }
    let mut out = Vec::with_capacity(2 * sys.n());
    for idx in &parts {
        let pick = |a: &DMatrix<f64>| DMatrix::from_fn(idx.len(), idx.len(), |i, j| a[(idx[i], idx[j])]);
        let a = super::state_matrix_of(&pick(&sys.m), &pick(&sys.c), &pick(&sys.k))?;
        out.extend(a.complex_eigenvalues().iter().copied());
    }
    Ok(out)
}
