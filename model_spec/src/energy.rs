//! Element-by-element numeric evaluation of T, V, D and the power of forces.
//!
//! This path never forms a matrix: it sums each element's energy from its own
//! coefficient and combination, so tests can check the derived (and generated)
//! matrices against it.

use crate::elab::{ElementKind, Model};

/// A state of the system and its inputs.
#[derive(Debug, Clone, Copy)]
pub struct State<'a> {
    /// Coordinates q.
    pub q: &'a [f64],
    /// Rates q̇.
    pub qd: &'a [f64],
    /// Inputs u.
    pub u: &'a [f64],
    /// Input rates u̇.
    pub ud: &'a [f64],
}

/// Energies of one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energies {
    /// Kinetic energy T = Σ ½ m (L·q̇)².
    pub kinetic: f64,
    /// Potential energy V = Σ ½ k (L·q + G·u)², input terms included.
    pub potential: f64,
    /// Rayleigh dissipation D = Σ ½ c (L·q̇ + G·u̇)².
    pub dissipation: f64,
    /// Power of the forces Σ F(q, q̇, u, u̇)·(L·q̇).
    pub power: f64,
    /// Power dissipated by Coulomb friction Σ F·|L·q̇ + G·u̇| (never negative).
    pub friction: f64,
}

/// Sums every element's contribution at `params` (indexed like `model.params`).
pub fn energies(model: &Model, params: &[f64], s: State<'_>) -> Energies {
    let params = &model.symbol_values(params);
    let mut out = Energies::default();
    let none: Vec<f64> = vec![0.0; model.inputs.len()];
    for e in &model.elements {
        let c = e.coef.eval(params);
        match &e.kind {
            ElementKind::Mass => out.kinetic += 0.5 * c * e.delta.eval(params, s.qd, &none).powi(2),
            ElementKind::Spring => out.potential += 0.5 * c * e.delta.eval(params, s.q, s.u).powi(2),
            ElementKind::Damper => out.dissipation += 0.5 * c * e.delta.eval(params, s.qd, s.ud).powi(2),
            ElementKind::Force(mag) => out.power += mag.eval_with_rates(params, s.q, s.qd, s.u, s.ud) * e.delta.eval(params, s.qd, &none),
            ElementKind::Friction => out.friction += c * e.delta.eval(params, s.qd, s.ud).abs(),
        }
    }
    out
}

/// Virtual work Σ F(state)·(L·δq) of the forces for a virtual displacement `dq`.
pub fn virtual_work(model: &Model, params: &[f64], s: State<'_>, dq: &[f64]) -> f64 {
    let params = &model.symbol_values(params);
    let none = vec![0.0; model.inputs.len()];
    model
        .elements
        .iter()
        .filter_map(|e| match &e.kind {
            ElementKind::Force(mag) => Some(mag.eval_with_rates(params, s.q, s.qd, s.u, s.ud) * e.delta.eval(params, dq, &none)),
            _ => None,
        })
        .sum()
}
