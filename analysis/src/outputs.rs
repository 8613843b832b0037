//! The responses a model declares with `output` statements, as matrices.

use nalgebra::{DMatrix, DVector};

/// The output matrices of a model's `output` statements: y = C_q q + C_v q̇ + C_a q̈ + D u,
/// q̈ that of the equations of motion (accelerations of points, of spring ends …).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Outputs {
    /// Output names.
    pub names: Vec<String>,
    /// Their units (SI).
    pub units: Vec<String>,
    /// C_q, NY×N.
    pub cq: DMatrix<f64>,
    /// C_v, NY×N.
    pub cv: DMatrix<f64>,
    /// C_a, NY×N.
    pub ca: DMatrix<f64>,
    /// D, NY×NU.
    pub d: DMatrix<f64>,
}

impl Outputs {
    /// Index of an output by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// y = C_q q + C_v q̇ + C_a q̈ + D u at one state (q̈ that of the equations of motion).
    pub fn at(&self, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>, u: &[f64]) -> DVector<f64> {
        &self.cq * q + &self.cv * v + &self.ca * a + &self.d * DVector::from_column_slice(u)
    }
}
