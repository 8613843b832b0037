//! A parameter set its model has accepted. Validation (the kernel's `Params::validate`:
//! finite values, divisors, relations, overflow, M positive definite) is done once, where
//! a set enters — a parameter file, a command line, a Python call — and the type carries
//! the fact: what takes a [`ValidSet`] never validates again.

use super::{AnalysisError, Checked, Outputs, Parametric, System};

/// Values of `model`'s parameters (in [`Parametric::param_names`] order) that
/// [`Parametric::validate`] accepted. Only [`ValidSet::new`] and [`ValidSet::with`] make
/// one, and both validate.
#[derive(Clone)]
pub struct ValidSet<'m> {
    model: &'m dyn Parametric,
    values: Vec<f64>,
}

impl std::fmt::Debug for ValidSet<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ValidSet").field("model", &self.model.name()).field("values", &self.values).finish()
    }
}

impl<'m> ValidSet<'m> {
    /// Validates `values` for `model`: the count, then the model's own rules.
    pub fn new(model: &'m dyn Parametric, values: Vec<f64>) -> Result<ValidSet<'m>, AnalysisError> {
        if values.len() != model.param_names().len() {
            return Err(AnalysisError::WrongLength(format!(
                "{} takes {} parameter values, got {}",
                model.name(),
                model.param_names().len(),
                values.len()
            )));
        }
        model.validate(&values).map_err(AnalysisError::InvalidParams)?;
        Ok(ValidSet { model, values })
    }

    /// The same set with parameters changed (`(index, value)`), validated again.
    pub fn with(&self, changes: &[(usize, f64)]) -> Result<ValidSet<'m>, AnalysisError> {
        let mut values = self.values.clone();
        for &(i, v) in changes {
            *values.get_mut(i).ok_or_else(|| AnalysisError::OutOfRange(format!("no parameter of index {i}")))? = v;
        }
        ValidSet::new(self.model, values)
    }

    /// The model.
    pub fn model(&self) -> &'m dyn Parametric {
        self.model
    }

    /// The values, in the model's parameter order.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The matrices (no validation: the set is valid).
    pub fn system(&self) -> System {
        self.model.assemble_unchecked(&self.values)
    }

    /// The matrices, checked for the eigen-solvers ([`System::check`]).
    pub fn checked(&self) -> Result<Checked, AnalysisError> {
        self.system().checked()
    }

    /// The output matrices of the model's `output`s.
    pub fn outputs(&self) -> Outputs {
        self.model.outputs_unchecked(&self.values)
    }

    /// The Coulomb friction elements.
    pub fn friction(&self) -> super::Friction {
        self.model.friction_unchecked(&self.values)
    }

    /// The steady load Q0.
    pub fn load(&self) -> Vec<f64> {
        self.model.load_unchecked(&self.values)
    }

    /// Does the model declare a load at all (whatever its value here)? [`Parametric::declares_load`].
    pub fn declares_load(&self) -> bool {
        self.model.declares_load()
    }
}
