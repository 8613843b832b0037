//! Coulomb friction elements as the analyses see them, and their describing function.
//!
//! A model's `friction F on Δ;` statements stay outside M, C, K: element k adds the
//! generalized force −F_k·sgn(Δ̇_k)·∂Δ_k/∂q, Δ̇_k = dq_k·q̇ + du_k·u̇. The linear analyses
//! (modes, FRF, stability) see the model without them; harmonic linearisation replaces
//! each by the viscous damper that dissipates the same energy per cycle at its own
//! relative amplitude X: c_eq = 4F/(π ω X) (the first harmonic of F·sgn of a sine).

use nalgebra::DMatrix;

/// The friction elements of a model at one parameter set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Friction {
    /// Each element's label: its sliding combination (`z_b - z_s`, or its `let` name).
    pub labels: Vec<String>,
    /// Each element's magnitude F (N or N·m), never negative for a valid set.
    pub magnitude: Vec<f64>,
    /// ∂Δ/∂q, NF×N.
    pub dq: DMatrix<f64>,
    /// ∂Δ/∂u, NF×NU.
    pub du: DMatrix<f64>,
}

impl Friction {
    /// None, for a model of `n` coordinates and `nu` inputs.
    pub fn none(n: usize, nu: usize) -> Friction {
        Friction { labels: Vec::new(), magnitude: Vec::new(), dq: DMatrix::zeros(0, n), du: DMatrix::zeros(0, nu) }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.magnitude.len()
    }

    /// Has the model no friction element?
    pub fn is_empty(&self) -> bool {
        self.magnitude.is_empty()
    }

    /// The elements that act on the coordinates at this parameter set (∂Δ/∂q not all
    /// zero): one whose Δ holds coordinates only through coefficients that are zero here
    /// pushes on nothing, whatever it does.
    pub fn acting(&self) -> Vec<bool> {
        (0..self.len()).map(|e| self.dq.row(e).iter().any(|v| *v != 0.0)).collect()
    }

    /// Only the elements of `keep`.
    pub fn only(&self, keep: &[bool]) -> Friction {
        let rows: Vec<usize> = (0..self.len()).filter(|&e| keep[e]).collect();
        Friction {
            labels: rows.iter().map(|&e| self.labels[e].clone()).collect(),
            magnitude: rows.iter().map(|&e| self.magnitude[e]).collect(),
            dq: self.dq.select_rows(&rows),
            du: self.du.select_rows(&rows),
        }
    }

    /// The equivalent viscous damping of a friction of magnitude `f` sliding harmonically
    /// at relative amplitude `x` and circular frequency `omega`: the damper that
    /// dissipates the same energy per cycle (4·F·X) as the friction does.
    pub fn equivalent_damping(f: f64, omega: f64, x: f64) -> f64 {
        4.0 * f / (std::f64::consts::PI * omega * x)
    }
}
