//! Models as the analysis sees them: named parameters in, a checked [`System`] out.
//!
//! A study or a speed scan assembles the same model at many parameter values; the
//! analysis does that through this trait, so it runs the same on a generated kernel
//! ([`Generated`]) and on a model compiled from a `.eom` file at run time (the `eom`
//! tool), and knows nothing of any particular model.

use super::{AnalysisError, Friction, Outputs, System};
use kernels::Model;
use nalgebra::DMatrix;
use std::marker::PhantomData;

/// A model that assembles its matrices from parameter values given in the order of
/// [`Parametric::param_names`].
pub trait Parametric: Sync {
    /// The model's name.
    fn name(&self) -> &str;
    /// Parameter names, in the order of every `values` slice.
    fn param_names(&self) -> &[String];
    /// Parameter units as written in the model (`kg`, `N*m/rad`).
    fn param_units(&self) -> &[String];
    /// The model's own check of a parameter set (finite values, non-zero divisors,
    /// relations, M positive definite); the message names the culprit.
    fn validate(&self, values: &[f64]) -> Result<(), String>;
    /// The matrices at `values` (as many as [`Parametric::param_names`]), without
    /// [`Parametric::validate`]: for callers that validated a set once and assemble it
    /// many times with one parameter changed, e.g. the speed. Callers check the result
    /// with [`System::check`], as every analysis does.
    fn assemble_unchecked(&self, values: &[f64]) -> System;
    /// ∂M/∂p, ∂C/∂p, ∂K/∂p, ∂B0/∂p, ∂B1/∂p (as a [`System`] with the model's names) for
    /// the parameter of index `param` at `values`, exact (differentiated symbolically);
    /// like [`Parametric::assemble_unchecked`], without validation, and NaN for a bad index.
    fn derivative_unchecked(&self, values: &[f64], param: usize) -> System;
    /// M, C, K, B0, B1 at `values` as row-major buffers (N×N, N×NU), without validation
    /// and without a [`System`]'s names: for callers that hand the matrices on as they are
    /// (the Python boundary builds its arrays on these buffers, no copy).
    fn matrices_unchecked(&self, values: &[f64]) -> [Vec<f64>; 5] {
        let s = self.assemble_unchecked(values);
        let rows = |m: &DMatrix<f64>| (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect();
        [rows(&s.m), rows(&s.c), rows(&s.k), rows(&s.b0), rows(&s.b1)]
    }
    /// Indices of the parameters that enter the matrices: every other derivative is zero.
    fn sensitive_params(&self) -> Vec<usize>;
    /// Indices of the parameters that enter M: for any other, M is the same at every value
    /// (a speed scan checks M once when the speed is not among them).
    fn mass_params(&self) -> Vec<usize>;
    /// The steady load Q0 at `values` (one value per coordinate; zero without `load`
    /// statements), without validation: the static deflection solves K q = Q0.
    fn load_unchecked(&self, values: &[f64]) -> Vec<f64>;
    /// The matrices of the model's `output`s at `values`, without validation.
    fn outputs_unchecked(&self, values: &[f64]) -> Outputs;
    /// Does the model declare a load at all (whatever its value at a set)? A kernel tells
    /// by the load's structure: at all-NaN parameters an entry that has terms is NaN, one
    /// that has none stays 0; a model compiled at run time knows its statements (a load
    /// whose first-order part vanishes is still declared).
    fn declares_load(&self) -> bool {
        self.load_unchecked(&vec![f64::NAN; self.param_names().len()]).iter().any(|x| *x != 0.0)
    }
    /// The model's Coulomb friction elements at `values` (none for most models), without
    /// validation.
    fn friction_unchecked(&self, values: &[f64]) -> Friction;

    /// Index of a parameter by name.
    fn param(&self, name: &str) -> Result<usize, AnalysisError> {
        self.param_names().iter().position(|p| p == name).ok_or_else(|| AnalysisError::UnknownName { kind: "parameter", name: name.into() })
    }

    /// Validates, then assembles: the matrices of a parameter set, or why there are none.
    fn system(&self, values: &[f64]) -> Result<System, AnalysisError> {
        if values.len() != self.param_names().len() {
            return Err(AnalysisError::WrongLength(format!(
                "{} takes {} parameter values, got {}",
                self.name(),
                self.param_names().len(),
                values.len()
            )));
        }
        self.validate(values).map_err(AnalysisError::InvalidParams)?;
        Ok(self.assemble_unchecked(values))
    }
}

/// A generated kernel `M` as a [`Parametric`] model.
#[derive(Debug, Clone)]
pub struct Generated<M> {
    names: Vec<String>,
    units: Vec<String>,
    model: PhantomData<fn() -> M>,
}

impl<M: Model> Generated<M> {
    /// The kernel's names and units, owned once.
    pub fn new() -> Generated<M> {
        let owned = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
        Generated { names: owned(M::PARAMS), units: owned(M::PARAM_UNITS), model: PhantomData }
    }

    /// A typed parameter set as values in [`Parametric::param_names`] order.
    pub fn values(p: &M::Params) -> Vec<f64> {
        M::PARAMS.iter().map(|n| M::get_param(p, n).unwrap_or(f64::NAN)).collect()
    }

    /// The typed parameter set of `values` (`None` when the count is wrong).
    pub fn params(values: &[f64]) -> Option<M::Params> {
        M::params_from_slice(values)
    }
}

impl<M: Model> Default for Generated<M> {
    fn default() -> Self {
        Generated::new()
    }
}

impl<M: Model> Parametric for Generated<M> {
    fn name(&self) -> &str {
        M::NAME
    }

    fn param_names(&self) -> &[String] {
        &self.names
    }

    fn param_units(&self) -> &[String] {
        &self.units
    }

    fn validate(&self, values: &[f64]) -> Result<(), String> {
        let p = M::params_from_slice(values).ok_or_else(|| format!("{} takes {} parameter values", M::NAME, M::PARAMS.len()))?;
        M::validate(&p).map_err(|e| e.to_string())
    }

    fn assemble_unchecked(&self, values: &[f64]) -> System {
        // A wrong count (a caller's bug) assembles NaN parameters, which System::check rejects.
        System::of::<M>(&M::params_from_slice(values).unwrap_or_else(|| nan_params::<M>()))
    }

    fn derivative_unchecked(&self, values: &[f64], param: usize) -> System {
        let p = M::params_from_slice(values).unwrap_or_else(|| nan_params::<M>());
        let mut out = M::Matrices::default();
        if !M::assemble_derivative(&p, param, &mut out) {
            return System::of::<M>(&nan_params::<M>());
        }
        System::from_matrices::<M>(&out)
    }

    fn matrices_unchecked(&self, values: &[f64]) -> [Vec<f64>; 5] {
        // The kernel's `Matrices` are row-major already: one assembly, five copies.
        let p = M::params_from_slice(values).unwrap_or_else(|| nan_params::<M>());
        let mut out = M::Matrices::default();
        M::assemble(&p, &mut out);
        [M::m(&out).to_vec(), M::c(&out).to_vec(), M::k(&out).to_vec(), M::b0(&out).to_vec(), M::b1(&out).to_vec()]
    }

    fn sensitive_params(&self) -> Vec<usize> {
        M::SENSITIVE_PARAMS.to_vec()
    }

    fn mass_params(&self) -> Vec<usize> {
        M::MASS_PARAMS.to_vec()
    }

    fn outputs_unchecked(&self, values: &[f64]) -> Outputs {
        let p = M::params_from_slice(values).unwrap_or_else(|| nan_params::<M>());
        let (ny, n, nu) = (M::OUTPUTS.len(), M::N, M::NU);
        let (mut cq, mut cv, mut ca, mut d) = (vec![0.0; ny * n], vec![0.0; ny * n], vec![0.0; ny * n], vec![0.0; ny * nu]);
        M::assemble_outputs(&p, &mut cq, &mut cv, &mut ca, &mut d);
        let owned = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
        Outputs {
            names: owned(M::OUTPUTS),
            units: owned(M::OUTPUT_UNITS),
            cq: DMatrix::from_row_slice(ny, n, &cq),
            cv: DMatrix::from_row_slice(ny, n, &cv),
            ca: DMatrix::from_row_slice(ny, n, &ca),
            d: DMatrix::from_row_slice(ny, nu, &d),
        }
    }

    fn friction_unchecked(&self, values: &[f64]) -> Friction {
        let p = M::params_from_slice(values).unwrap_or_else(|| nan_params::<M>());
        let (nf, n, nu) = (M::FRICTIONS.len(), M::N, M::NU);
        let (mut f, mut dq, mut du) = (vec![0.0; nf], vec![0.0; nf * n], vec![0.0; nf * nu]);
        M::assemble_friction(&p, &mut f, &mut dq, &mut du);
        Friction {
            labels: M::FRICTIONS.iter().map(|x| x.to_string()).collect(),
            magnitude: f,
            dq: DMatrix::from_row_slice(nf, n, &dq),
            du: DMatrix::from_row_slice(nf, nu, &du),
        }
    }

    fn load_unchecked(&self, values: &[f64]) -> Vec<f64> {
        let p = M::params_from_slice(values).unwrap_or_else(|| nan_params::<M>());
        let mut q0 = vec![0.0; M::N];
        M::assemble_load(&p, &mut q0);
        q0
    }
}

/// A parameter set with every value NaN.
fn nan_params<M: Model>() -> M::Params {
    let mut p = M::Params::default();
    for n in M::PARAMS {
        M::set_param(&mut p, n, f64::NAN);
    }
    p
}
