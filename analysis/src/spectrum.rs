//! The state eigenvalues of a checked system, solved block by block where the model
//! decouples. A linear vehicle model often falls apart into independent subsystems (the
//! freight car's lateral–yaw–roll coordinates and its vertical–pitch ones: no entry of M,
//! C or K couples them), and the eigenvalues of a block-diagonal state matrix are those
//! of its blocks: the same roots, for the cube of each block's size instead of the
//! cube of the whole (the car's 20 + 6 instead of 26: half the work of every solve
//! of a band map). The blocks are read from the matrices themselves at each call (an
//! entry that vanishes only at this speed splits them only here, which is still exact).

use crate::{AnalysisError, Checked, Complex, System};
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
        return Ok(state_matrix_of(&sys.m, &sys.c, &sys.k)?.complex_eigenvalues().iter().copied().collect());
    }
    let mut out = Vec::with_capacity(2 * sys.n());
    for idx in &parts {
        let pick = |a: &DMatrix<f64>| DMatrix::from_fn(idx.len(), idx.len(), |i, j| a[(idx[i], idx[j])]);
        let a = state_matrix_of(&pick(&sys.m), &pick(&sys.c), &pick(&sys.k))?;
        out.extend(a.complex_eigenvalues().iter().copied());
    }
    Ok(out)
}

/// The state matrix and its eigenvalues are the spectrum's: they live here, beside the
/// block solve, so that `system` needs nothing of this module.
impl System {
    /// The first-order state matrix A of ẋ = A x, x = (q, q̇), with C and K as given,
    /// after [`System::check`]; an overflowing entry of A is an error.
    pub fn state_matrix(&self) -> Result<DMatrix<f64>, AnalysisError> {
        self.check()?;
        state_matrix_of(&self.m, &self.c, &self.k)
    }

    /// [`Checked::state_eigenvalues`] after [`System::check`].
    pub fn state_eigenvalues(&self) -> Result<Vec<Complex<f64>>, AnalysisError> {
        self.check()?;
        state_eigenvalues(self)
    }
}

impl Checked {
    /// [`System::state_matrix`] without checking again.
    pub fn state_matrix(&self) -> Result<DMatrix<f64>, AnalysisError> {
        state_matrix_of(&self.m, &self.c, &self.k)
    }

    /// The 2N eigenvalues of the state matrix, solved block by block where the model
    /// decouples ([`blocks`]): the roots of [`Checked::state_matrix`] for less work.
    pub fn state_eigenvalues(&self) -> Result<Vec<Complex<f64>>, AnalysisError> {
        state_eigenvalues(self)
    }
}

/// A of ẋ = A x for the matrices `m` (checked positive definite), `c` and `k`.
pub(crate) fn state_matrix_of(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>) -> Result<DMatrix<f64>, AnalysisError> {
    let n = m.nrows();
    let minv = m.clone().cholesky().ok_or(AnalysisError::MassNotPositiveDefinite)?.inverse();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&minv * c));
    if a.iter().any(|v| !v.is_finite()) {
        return Err(AnalysisError::NotFinite("the state matrix M⁻¹K, M⁻¹C overflows for these parameters".into()));
    }
    Ok(a)
}
