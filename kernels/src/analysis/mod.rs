//! Numeric analysis over any generated kernel (the [`Model`] trait): modes, frequency
//! response, track input at speed, time response. Behind the `analysis` feature.
//!
//! Conventions: M q̈ + C q̇ + K q = B0 u + B1 u̇; frequencies in Hz at the interface,
//! rad/s inside; complex numbers are `nalgebra::Complex<f64>`.

pub mod frf;
pub mod modes;
pub mod stability;
pub mod time;
pub mod track;

use crate::Model;
use nalgebra::DMatrix;
use std::fmt;

pub use nalgebra::Complex;

/// The five matrices of a model as dense nalgebra matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// Mass, N×N.
    pub m: DMatrix<f64>,
    /// Damping, N×N.
    pub c: DMatrix<f64>,
    /// Stiffness, N×N.
    pub k: DMatrix<f64>,
    /// Input matrix of u, N×NU.
    pub b0: DMatrix<f64>,
    /// Input matrix of u̇, N×NU.
    pub b1: DMatrix<f64>,
    /// Coordinate names.
    pub coords: Vec<&'static str>,
    /// Input names.
    pub inputs: Vec<&'static str>,
}

impl System {
    /// Assembles model `M` at `p` (validate `p` first).
    pub fn of<M: Model>(p: &M::Params) -> System {
        let mut out = M::Matrices::default();
        M::assemble(p, &mut out);
        let (n, nu) = (M::N, M::NU);
        let sq = |a: &[f64]| DMatrix::from_row_slice(n, n, a);
        let rect = |a: &[f64]| if nu == 0 { DMatrix::zeros(n, 0) } else { DMatrix::from_row_slice(n, nu, a) };
        System {
            m: sq(M::m(&out)),
            c: sq(M::c(&out)),
            k: sq(M::k(&out)),
            b0: rect(M::b0(&out)),
            b1: rect(M::b1(&out)),
            coords: M::COORDS.to_vec(),
            inputs: M::INPUTS.to_vec(),
        }
    }

    /// Number of coordinates.
    pub fn n(&self) -> usize {
        self.m.nrows()
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b0.ncols()
    }

    /// Index of a coordinate by name.
    pub fn coord(&self, name: &str) -> Result<usize, AnalysisError> {
        self.coords.iter().position(|c| *c == name).ok_or_else(|| AnalysisError::UnknownName { kind: "coordinate", name: name.into() })
    }

    /// Index of an input by name.
    pub fn input(&self, name: &str) -> Result<usize, AnalysisError> {
        self.inputs.iter().position(|c| *c == name).ok_or_else(|| AnalysisError::UnknownName { kind: "input", name: name.into() })
    }

    /// The first-order state matrix A of ẋ = A x, x = (q, q̇), with C and K as given.
    pub fn state_matrix(&self) -> Result<DMatrix<f64>, AnalysisError> {
        let n = self.n();
        let minv = self.m.clone().cholesky().ok_or(AnalysisError::MassNotPositiveDefinite)?.inverse();
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-&minv * &self.k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&minv * &self.c));
        Ok(a)
    }
}

/// Why an analysis could not be done.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalysisError {
    /// M is not symmetric positive definite.
    MassNotPositiveDefinite,
    /// Z(jω) is singular at this frequency (e.g. a rigid-body mode at ω = 0).
    Singular { frequency_hz: f64 },
    /// A coordinate or input name that the model does not have.
    UnknownName { kind: &'static str, name: String },
    /// A bad argument (range, count, speed …).
    BadArgument(String),
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::MassNotPositiveDefinite => write!(f, "the mass matrix is not positive definite"),
            AnalysisError::Singular { frequency_hz } => write!(f, "Z(jω) is singular at {frequency_hz} Hz"),
            AnalysisError::UnknownName { kind, name } => write!(f, "unknown {kind} `{name}`"),
            AnalysisError::BadArgument(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for AnalysisError {}
