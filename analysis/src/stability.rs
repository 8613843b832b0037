//! Stability versus forward speed (one parameter of the model, named by the caller): the
//! family of systems over speed and their eigenvalues. The bands are found in
//! [`crate::bands`], studies of many sets in [`crate::study`]; this module imports
//! neither, so the three do not form a circle.

use super::{AnalysisError, Checked, Complex, Parametric, System, ValidSet};
pub use crate::scan::{MAX_SCAN_STEPS, check_scan};

/// A validated parameter set of a model with one parameter, the speed, left free.
#[derive(Clone)]
pub struct SpeedFamily<'a> {
    model: &'a dyn Parametric,
    values: Vec<f64>,
    speed: usize,
    /// Whether M depends on the speed: if not, M was checked once, here.
    mass_varies: bool,
}

impl std::fmt::Debug for SpeedFamily<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpeedFamily").field("model", &self.model.name()).field("values", &self.values).field("speed", &self.speed).finish()
    }
}

impl<'a> SpeedFamily<'a> {
    /// `values` of `model` with the parameter `speed` (in m/s) free; the set is validated
    /// here with its own speed value, and at every speed the matrices are checked.
    pub fn new(model: &'a dyn Parametric, values: Vec<f64>, speed: &str) -> Result<SpeedFamily<'a>, AnalysisError> {
        speed_index(model, speed)?;
        SpeedFamily::of(ValidSet::new(model, values)?, speed)
    }

    /// The family of a set validated already, with the parameter `speed` free. M is
    /// checked (an eigenvalue solve) here, once, unless it depends on the speed; then at
    /// every speed.
    pub fn of(set: ValidSet<'a>, speed: &str) -> Result<SpeedFamily<'a>, AnalysisError> {
        let model = set.model();
        let index = speed_index(model, speed)?;
        let mass_varies = model.mass_params().contains(&index);
        if !mass_varies {
            set.system().check()?;
        }
        Ok(SpeedFamily { model, values: set.values().to_vec(), speed: index, mass_varies })
    }

    /// The parameter values (the speed's is the one given to [`SpeedFamily::new`]).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Index of the speed parameter.
    pub fn speed_index(&self) -> usize {
        self.speed
    }

    /// The model.
    pub fn model(&self) -> &'a dyn Parametric {
        self.model
    }

    /// The parameter values at speed `v`, m/s.
    pub fn values_at(&self, v: f64) -> Vec<f64> {
        let mut q = self.values.clone();
        q[self.speed] = v;
        q
    }

    /// The matrices at speed `v` ≥ 0, m/s, validated there: a model that divides by the
    /// speed (creep forces ∝ 1/V) names the problem at V = 0 instead of overflowing.
    pub fn at(&self, v: f64) -> Result<System, AnalysisError> {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(AnalysisError::OutOfRange(format!("speed must be finite and ≥ 0, got {v}")));
        }
        let q = self.values_at(v);
        if v == 0.0 {
            let name = &self.model.param_names()[self.speed];
            self.model.validate(&q).map_err(|e| AnalysisError::InvalidParams(format!("at {name} = 0: {e}")))?;
        }
        Ok(self.model.assemble_unchecked(&q))
    }

    /// [`SpeedFamily::at`], checked for the eigen-solvers: the entries at every speed, M
    /// only where it can differ from the M checked when the family was made.
    pub fn checked_at(&self, v: f64) -> Result<Checked, AnalysisError> {
        let sys = self.at(v)?;
        if self.mass_varies { sys.checked() } else { Checked::with_known_mass(sys) }
    }
}

/// The index of the speed parameter, or an error naming the model.
fn speed_index(model: &dyn Parametric, speed: &str) -> Result<usize, AnalysisError> {
    model.param(speed).map_err(|_| AnalysisError::Unsupported(format!("model `{}` has no speed parameter `{speed}`", model.name())))
}

/// State eigenvalues at speed `v`.
pub fn eigenvalues(f: &SpeedFamily<'_>, v: f64) -> Result<Vec<Complex<f64>>, AnalysisError> {
    f.checked_at(v)?.state_eigenvalues()
}
