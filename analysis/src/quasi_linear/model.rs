//! The model harmonically linearised at an amplitude ([`QuasiLinear`]): a speed family
//! whose friction elements are dampers at their describing functions in the mode, its
//! consistent modes at one speed (each oscillatory seed followed to the full friction),
//! and the implicit derivative of an onset.

use super::balance::{Balance, LawTerm, law_terms};
use super::mode::{QuasiMode, along, pack, unpack};
use super::solver::Solve;
use crate::amplitude::AmplitudeLaw;
use crate::stability::SpeedFamily;
use crate::{AnalysisError, Complex, Friction, System, modes};
use nalgebra::DVector;

/// The amplitudes the harmonic balance can represent (m or rad): within them its terms
/// (amplitudes squared, times stiffnesses and damper rates) stay in f64's normal range.
pub const MIN_AMPLITUDE: f64 = 1e-100;
/// See [`MIN_AMPLITUDE`].
pub const MAX_AMPLITUDE: f64 = 1e100;

/// A mode that moves its reference less than this, relative to its largest component,
/// does not oscillate "at an amplitude of the reference" and is left out.
const REFERENCE_SHARE: f64 = 1e-6;
/// Consistent modes closer than this (relative to |λ|) are one mode found from two seeds.
const SAME_ROOT: f64 = 1e-6;

/// An amplitude the harmonic balance can take: finite, > 0, within [`MIN_AMPLITUDE`] to
/// [`MAX_AMPLITUDE`].
pub fn check_amplitude(amplitude: f64) -> Result<(), AnalysisError> {
    if !(amplitude > 0.0 && amplitude.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("the amplitude must be finite and > 0, got {amplitude}")));
    }
    if !(MIN_AMPLITUDE..=MAX_AMPLITUDE).contains(&amplitude) {
        return Err(AnalysisError::OutOfRange(format!(
            "the amplitude {amplitude:e} is outside {MIN_AMPLITUDE:e} to {MAX_AMPLITUDE:e}: the harmonic balance squares amplitudes and multiplies them by the stiffnesses, and beyond these its terms under- or overflow (an answer there would be the rounding's)"
        )));
    }
    Ok(())
}

/// A speed family with friction, linearised at amplitude `amplitude` of `reference·q`.
#[derive(Debug)]
pub struct QuasiLinear<'a> {
    family: &'a SpeedFamily<'a>,
    reference: DVector<f64>,
    amplitude: f64,
    /// The amplitude laws solved in the balance, each at its own coordinate's amplitude.
    laws: Vec<AmplitudeLaw>,
}

impl<'a> QuasiLinear<'a> {
    /// The family linearised at `amplitude` (m or rad, > 0) of the combination
    /// `reference` (one weight per coordinate, not all zero).
    pub fn new(family: &'a SpeedFamily<'a>, reference: DVector<f64>, amplitude: f64) -> Result<QuasiLinear<'a>, AnalysisError> {
        check_amplitude(amplitude)?;
        let n = family.model().friction_unchecked(family.values()).dq.ncols();
        if reference.len() != n || reference.iter().all(|w| *w == 0.0) || reference.iter().any(|w| !w.is_finite()) {
            return Err(AnalysisError::OutOfRange(format!("the reference needs {n} finite weights, not all zero")));
        }
        Ok(QuasiLinear { family, reference, amplitude, laws: Vec::new() })
    }

    /// With `laws` solved in the balance: each parameter at its table's value at its own
    /// coordinate's amplitude in the mode (where that coordinate is the reference alone,
    /// setting the parameter in the set at the reference's amplitude is the same and
    /// cheaper). The family's value of each is where the seeds start.
    pub fn with_laws(mut self, laws: Vec<AmplitudeLaw>) -> QuasiLinear<'a> {
        self.laws = laws;
        self
    }

    /// The system, its friction and the balance's law terms at parameter values `values`
    /// (the speed among them): what every balance at that speed shares, made once.
    fn at_values(&self, values: &[f64]) -> Result<Here, AnalysisError> {
        let model = self.family.model();
        let sys = model.assemble_unchecked(values);
        sys.check_entries()?;
        Ok(Here { fr: model.friction_unchecked(values), terms: law_terms(model, values, &self.laws)?, sys })
    }

    /// [`QuasiLinear::at_values`] at speed `v` (the system checked as the family checks it).
    fn at_speed(&self, v: f64) -> Result<Here, AnalysisError> {
        let values = self.family.values_at(v);
        let sys = self.family.checked_at(v)?.into_inner();
        Ok(Here { fr: self.friction_at(v), terms: law_terms(self.family.model(), &values, &self.laws)?, sys })
    }

    /// The balance at `here`, its rate `rate` (|λ| of the mode it starts from).
    fn balance(&self, here: &Here, rate: f64) -> Result<Balance<'_>, AnalysisError> {
        Balance::new(&here.sys, &here.fr, &self.reference, self.amplitude, rate, here.terms.clone())
    }

    /// The stated amplitude.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The friction elements at speed `v` (their magnitudes may depend on the set).
    fn friction_at(&self, v: f64) -> Friction {
        self.family.model().friction_unchecked(&self.family.values_at(v))
    }

    /// Every consistent mode at speed `v` (distinct, by decreasing growth rate), and the
    /// seeds whose mode could not be followed to its friction.
    pub fn at(&self, v: f64) -> Result<AtSpeed, AnalysisError> {
        self.at_from(v, &[])
    }

    /// [`QuasiLinear::at`], each of `previous` (the modes at a nearby speed) also followed
    /// to `v` by Newton's method from where it was: a mode stays found across speeds even
    /// where its own seed at `v` does not reach it.
    pub fn at_from(&self, v: f64, previous: &[QuasiMode]) -> Result<AtSpeed, AnalysisError> {
        let here = self.at_speed(v)?;
        let sys = &here.sys;
        let mut out = AtSpeed { modes: Vec::new(), unresolved: Vec::new() };
        for p in previous {
            let balance = self.balance(&here, p.eigenvalue.norm())?;
            if let Some((z, _)) = balance.newton(&pack(&p.shape, p.eigenvalue), 1.0) {
                out.add(balance.mode(&z));
            }
        }
        let ev = sys.state_eigenvalues()?;
        let scale = modes::root_scale(&ev);
        for &seed in ev.iter().filter(|l| l.im > 0.0 && !modes::is_rigid(**l, scale)) {
            if !self.moves_reference(&modes::mode_of(sys, seed).shape) {
                continue;
            }
            match self.consistent(&here, seed)? {
                Followed::Mode(m) => out.add(m),
                Followed::Lost => {}
                Followed::Unresolved(why) => out.unresolved.push(why),
            }
        }
        out.modes.sort_by(|a, b| b.eigenvalue.re.total_cmp(&a.eigenvalue.re));
        Ok(out)
    }

    /// The largest growth rate σ at speed `v` and its mode (None: no oscillatory mode
    /// moves the reference).
    pub fn growth(&self, v: f64) -> Result<Option<QuasiMode>, AnalysisError> {
        Ok(self.at(v)?.modes.into_iter().next())
    }

    /// The consistent mode at speed `v` followed by Newton's method from `near` (a mode of
    /// a nearby speed, amplitude or design, its shape rescaled to this amplitude), or None
    /// where Newton's method does not converge from there.
    pub fn follow(&self, v: f64, near: &QuasiMode) -> Result<Option<QuasiMode>, AnalysisError> {
        let balance = self.balance(&self.at_speed(v)?, near.eigenvalue.norm())?;
        let at_reference = along(&self.reference, &near.shape);
        if at_reference.norm() == 0.0 {
            return Ok(None);
        }
        let start = pack(&(&near.shape * (Complex::new(self.amplitude, 0.0) / at_reference)), near.eigenvalue);
        Ok(balance.newton(&start, 1.0).map(|(z, _)| balance.mode(&z)))
    }

    /// The growth rate σ at parameter values `values` (the speed among them) of the
    /// consistent mode followed from `near` by Newton's method.
    fn growth_of(&self, values: &[f64], near: &QuasiMode) -> Result<f64, AnalysisError> {
        let balance = self.balance(&self.at_values(values)?, near.eigenvalue.norm())?;
        let (z, _) = balance
            .newton(&pack(&near.shape, near.eigenvalue), 1.0)
            .ok_or_else(|| AnalysisError::NoConvergence("the onset's mode could not be followed to a neighbouring design".into()))?;
        Ok(unpack(&z).1.re)
    }

    /// d(onset speed)/d(parameter) for each of `params` at an onset `onset` (m/s) whose
    /// mode is `mode`: −(∂σ/∂p)/(∂σ/∂V), the implicit function of σ(V, p) = 0, each
    /// partial derivative by central differences of σ re-solved by Newton's method.
    pub fn onset_gradient(&self, onset: f64, mode: &QuasiMode, params: &[usize]) -> Result<Vec<f64>, AnalysisError> {
        let base = self.family.values_at(onset);
        let sigma_along = |i: usize, h: f64| -> Result<f64, AnalysisError> {
            let (mut up, mut down) = (base.clone(), base.clone());
            up[i] += h;
            down[i] -= h;
            Ok((self.growth_of(&up, mode)? - self.growth_of(&down, mode)?) / (2.0 * h))
        };
        let by_speed = sigma_along(self.family.speed_index(), 1e-6 * onset.max(1.0))?;
        if !(by_speed.is_finite() && by_speed != 0.0) {
            return Err(AnalysisError::Degenerate(format!("the growth rate does not change with speed at the onset {onset} m/s")));
        }
        params.iter().map(|&i| Ok(-sigma_along(i, 1e-6 * base[i].abs().max(1e-9))? / by_speed)).collect()
    }

    fn moves_reference(&self, shape: &DVector<Complex<f64>>) -> bool {
        let big = shape.iter().map(|c| c.norm()).fold(0.0, f64::max);
        let weight = self.reference.iter().map(|w| w.abs()).fold(0.0, f64::max);
        self.reference_amplitude(shape) > REFERENCE_SHARE * big * weight
    }

    fn reference_amplitude(&self, shape: &DVector<Complex<f64>>) -> f64 {
        along(&self.reference, shape).norm()
    }

    /// The root followed from `seed` with its dampers made consistent, or None if it stops
    /// oscillating on the way (an overdamped root is no hunting): continuation in the
    /// friction magnitudes from zero (where the seed is exact) to their values, and of the
    /// balance's laws from the set's values to their tables', each step solved by Newton's
    /// method on the balance (λ²M + λ(C + Σ c_e g_e g_eᵀ) + K)φ = 0, r·φ = A, with
    /// c_e = 4F_e/(π ω X_e) at the state's own X_e.
    fn consistent(&self, here: &Here, seed: Complex<f64>) -> Result<Followed, AnalysisError> {
        let balance = self.balance(here, seed.norm())?;
        let shape = modes::mode_of(&here.sys, seed).shape;
        let at_reference = along(&self.reference, &shape);
        let start = pack(&(shape * (Complex::new(self.amplitude, 0.0) / at_reference)), seed);
        let z = match balance.follow(start, seed.norm()) {
            Ok(Some(z)) => z,
            Ok(None) => return Ok(Followed::Lost),
            Err(why) => return Ok(Followed::Unresolved(format!("the mode of {:.4} Hz: {why}", seed.im / (2.0 * std::f64::consts::PI)))),
        };
        Ok(Followed::Mode(balance.mode(&z)))
    }
}

/// What every balance at one speed (or design) shares: the system, its friction elements
/// and the balance's law terms.
struct Here {
    sys: System,
    fr: Friction,
    terms: Vec<LawTerm>,
}

/// What following one seed to its friction gave.
enum Followed {
    Mode(QuasiMode),
    /// It stopped oscillating, or returned to no friction: no consistent mode from it.
    Lost,
    /// The continuation failed; why.
    Unresolved(String),
}

/// The consistent modes at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct AtSpeed {
    /// Distinct, by decreasing growth rate.
    pub modes: Vec<QuasiMode>,
    /// Each seed whose mode could not be followed to its friction, and why: the largest
    /// growth rate is that of the modes that could.
    pub unresolved: Vec<String>,
}

impl AtSpeed {
    /// `m`, unless it is one found already.
    fn add(&mut self, m: QuasiMode) {
        if !self.modes.iter().any(|f| (f.eigenvalue - m.eigenvalue).norm() <= SAME_ROOT * m.eigenvalue.norm()) {
            self.modes.push(m);
        }
    }
}
