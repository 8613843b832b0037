//! Lagrangian derivation: exact symbolic M, C, K, B0, B1 from the elements.
//!
//! With T = Σ ½ m (L·q̇)², V = Σ ½ k (L·q + G·u)², D = Σ ½ c (L·q̇ + G·u̇)² and
//! virtual work Σ F·(L·δq), Lagrange's equations give M q̈ + C q̇ + K q = B0 u + B1 u̇:
//! a mass adds m L Lᵀ to M; a spring adds k L Lᵀ to K and −k L Gᵀ to B0; a damper
//! likewise to C and B1; a force F = f·u + s·u̇ + g·q + h·q̇ along L adds L fᵀ to B0,
//! L sᵀ to B1, −L gᵀ to K and −L hᵀ to C (which then need not be symmetric).

use crate::diag::Diagnostic;
use crate::elab::{ElementKind, Linear, Model};
use crate::poly::{AlgebraError, Poly};
use std::collections::BTreeMap;

/// A matrix of exact polynomials that stores only its non-zero entries (in row-major
/// order), so that a model of thousands of coordinates costs memory in its non-zeros,
/// not in N².
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: BTreeMap<(usize, usize), Poly>,
}

/// The value of every entry that is not stored.
static ZERO: Poly = Poly::zero();

impl Matrix {
    /// All zeros.
    pub fn zeros(rows: usize, cols: usize) -> Matrix {
        Matrix { rows, cols, data: BTreeMap::new() }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> &Poly {
        assert!(i < self.rows && j < self.cols, "entry ({i}, {j}) of a {}×{} matrix", self.rows, self.cols);
        self.data.get(&(i, j)).unwrap_or(&ZERO)
    }

    /// The entries that are not identically zero, row-major, as `((row, column), entry)`.
    pub fn nonzero_entries(&self) -> impl Iterator<Item = ((usize, usize), &Poly)> {
        self.data.iter().map(|(&ij, p)| (ij, p))
    }

    fn add_to(&mut self, i: usize, j: usize, p: &Poly) -> Result<(), AlgebraError> {
        let sum = self.get(i, j).add(p)?;
        if sum.is_zero() {
            self.data.remove(&(i, j));
        } else {
            self.data.insert((i, j), sum);
        }
        Ok(())
    }

    /// Is it equal to its transpose (structurally, which for canonical entries is exactly)?
    pub fn is_symmetric(&self) -> bool {
        self.rows == self.cols && self.data.iter().all(|(&(i, j), p)| self.data.get(&(j, i)) == Some(p))
    }

    /// Number of entries that are not identically zero.
    pub fn nonzeros(&self) -> usize {
        self.data.len()
    }

    /// ∂/∂s of every entry, exactly; only entries that depend on `s` are stored.
    pub fn derivative(&self, s: u32) -> Result<Matrix, AlgebraError> {
        let mut data = BTreeMap::new();
        for (&ij, p) in &self.data {
            let d = p.derivative(s)?;
            if !d.is_zero() {
                data.insert(ij, d);
            }
        }
        Ok(Matrix { rows: self.rows, cols: self.cols, data })
    }

    /// Numeric values, row-major (dense: N² values).
    pub fn eval(&self, params: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.rows * self.cols];
        for (&(i, j), p) in &self.data {
            out[i * self.cols + j] = p.eval(params);
        }
        out
    }
}

/// The symbolic equations of motion `M q̈ + C q̇ + K q = B0 u + B1 u̇`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct System {
    /// Mass matrix, N×N.
    pub m: Matrix,
    /// Damping matrix, N×N.
    pub c: Matrix,
    /// Stiffness matrix, N×N.
    pub k: Matrix,
    /// Input matrix of u, N×inputs.
    pub b0: Matrix,
    /// Input matrix of u̇, N×inputs.
    pub b1: Matrix,
}

impl System {
    /// ∂M/∂p, ∂C/∂p, ∂K/∂p, ∂B0/∂p, ∂B1/∂p for parameter (symbol) `s`, exactly.
    pub fn derivative(&self, s: u32) -> Result<System, AlgebraError> {
        let [m, c, k, b0, b1] = self.matrices().map(|x| x.derivative(s));
        Ok(System { m: m?, c: c?, k: k?, b0: b0?, b1: b1? })
    }

    /// The total derivative d/dp for every parameter `0..params`, through the derived
    /// parameters (symbols `params..`, whose [`crate::derived::chains`] are `chains`) by
    /// the chain rule, visiting each entry once (an entry is differentiated only by the
    /// symbols it contains, so the cost is the size of the system, not its size times the
    /// number of parameters). An error names the symbol whose derivative overflowed.
    pub fn sensitivities(&self, params: usize, chains: &[Vec<(u32, Poly)>]) -> Result<Vec<System>, (u32, AlgebraError)> {
        let zero = |m: &Matrix| Matrix::zeros(m.rows, m.cols);
        let mut out: Vec<System> = (0..params)
            .map(|_| System { m: zero(&self.m), c: zero(&self.c), k: zero(&self.k), b0: zero(&self.b0), b1: zero(&self.b1) })
            .collect();
        for (which, mat) in self.matrices().into_iter().enumerate() {
            for (&ij, p) in &mat.data {
                for (s, d) in crate::derived::total_derivatives(p, params, chains)? {
                    out[s as usize].matrix_mut(which).data.insert(ij, d);
                }
            }
        }
        Ok(out)
    }

    /// The matrices in the kernel's order M, C, K, B0, B1.
    pub fn matrices(&self) -> [&Matrix; 5] {
        [&self.m, &self.c, &self.k, &self.b0, &self.b1]
    }

    fn matrix_mut(&mut self, which: usize) -> &mut Matrix {
        match which {
            0 => &mut self.m,
            1 => &mut self.c,
            2 => &mut self.k,
            3 => &mut self.b0,
            _ => &mut self.b1,
        }
    }
}

/// `target += s · a bᵀ` over the coordinate part of `a` and the coordinate (`b_inputs == false`)
/// or input part of `b`.
fn outer(target: &mut Matrix, s: &Poly, a: &Linear, b: &[(usize, Poly)]) -> Result<(), AlgebraError> {
    for (i, ai) in &a.coords {
        let sa = s.mul(ai)?;
        for (j, bj) in b {
            target.add_to(*i, *j, &sa.mul(bj)?)?;
        }
    }
    Ok(())
}

/// Derives the system; an exact-arithmetic failure is reported at the element.
pub fn derive(model: &Model) -> Result<System, Diagnostic> {
    let (n, nu) = (model.coords.len(), model.inputs.len());
    let mut sys = System {
        m: Matrix::zeros(n, n),
        c: Matrix::zeros(n, n),
        k: Matrix::zeros(n, n),
        b0: Matrix::zeros(n, nu),
        b1: Matrix::zeros(n, nu),
    };
    for e in &model.elements {
        let neg = e.coef.neg();
        let r = neg.and_then(|neg| match &e.kind {
            ElementKind::Mass => outer(&mut sys.m, &e.coef, &e.delta, &e.delta.coords),
            ElementKind::Spring => {
                outer(&mut sys.k, &e.coef, &e.delta, &e.delta.coords).and_then(|()| outer(&mut sys.b0, &neg, &e.delta, &e.delta.inputs))
            }
            ElementKind::Damper => {
                outer(&mut sys.c, &e.coef, &e.delta, &e.delta.coords).and_then(|()| outer(&mut sys.b1, &neg, &e.delta, &e.delta.inputs))
            }
            // A force law F = f·u + g·q + h·q̇ + s·u̇ along L: Q = L F, so K −= L gᵀ, C −= L hᵀ.
            ElementKind::Force(mag) => outer(&mut sys.b0, &e.coef, &e.delta, &mag.inputs)
                .and_then(|()| outer(&mut sys.b1, &e.coef, &e.delta, &mag.input_rates))
                .and_then(|()| outer(&mut sys.k, &neg, &e.delta, &mag.coords))
                .and_then(|()| outer(&mut sys.c, &neg, &e.delta, &mag.coord_rates)),
            // Coulomb friction is not linear: it stays an element (`Model::frictions`).
            ElementKind::Friction => Ok(()),
        });
        r.map_err(|err| {
            Diagnostic::error(e.span, format!("cannot derive this element's terms exactly: {err}"))
                .with_label("here")
                .with_help("simplify its coefficients, or introduce a parameter for part of them")
        })?;
    }
    Ok(sys)
}
