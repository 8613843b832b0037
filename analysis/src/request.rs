//! Analyses as a front end states them, by names and plain numbers, and the one set of
//! rules that turns them into the analysis: `eom` and the Python package translate their
//! arguments into these and render what comes back, so both refuse, default and compute
//! alike. A time response ([`TimeRequest`]: a drive by input name, an initial displacement
//! by coordinate name, a duration and a step) and the coordinate an amplitude is of
//! ([`crate::amplitude::reference_coordinate`]) are here; the optimiser's is
//! `optimize::Request`.

use crate::amplitude::AmplitudeLaw;
use crate::time::{self, DippedJoint, Drive, TimeHistory};
use crate::track::{self, WheelSpec};
use crate::{AnalysisError, ValidSet, short_number as short};
use nalgebra::DVector;

/// Most steps of one time response.
pub const MAX_STEPS: f64 = 1e7;

/// A duration is a whole number of steps when it is within this fraction of a step of one.
const WHOLE_STEPS: f64 = 1e-9;

/// The number of steps of `dt` in `duration`: at least one, at most [`MAX_STEPS`], and
/// the duration a whole number of them (a last step cut short, or one run past the end,
/// would end the response somewhere else than asked). Numbers in the messages are in
/// their shortest round-trip form (1e300, not 300 digits).
pub fn steps(duration: f64, dt: f64) -> Result<usize, AnalysisError> {
    if !(duration > 0.0 && dt > 0.0 && duration.is_finite() && dt.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!(
            "need a positive, finite duration and step (got {} s and {} s)",
            short(duration),
            short(dt)
        )));
    }
    let n = duration / dt;
    if n > MAX_STEPS {
        return Err(AnalysisError::TooLarge(format!(
            "{} s in steps of {} s is more than 1e7 steps: take a larger step or a shorter run",
            short(duration),
            short(dt)
        )));
    }
    let whole = n.round();
    if whole < 1.0 {
        return Err(AnalysisError::OutOfRange(format!(
            "the duration {} s is shorter than one step of {} s: take a step of at most {} s",
            short(duration),
            short(dt),
            short(duration)
        )));
    }
    if (n - whole).abs() > WHOLE_STEPS * n.max(1.0) {
        let more = n.ceil();
        return Err(AnalysisError::OutOfRange(format!(
            "the duration {} s is not a whole number of steps of {} s ({n:.6} steps): take a step of {} s ({more} steps) or a duration of {} s",
            short(duration),
            short(dt),
            duration / more,
            whole.max(1.0) * dt
        )));
    }
    Ok(whole as usize)
}

/// A drive by names: which input (default: the first), or the wheels of a joint.
#[derive(Debug, Clone, PartialEq)]
pub enum DriveSpec {
    /// A half-cosine step of `amplitude` over `rise` s in `input`.
    Step {
        /// The input, or None for the first.
        input: Option<String>,
        /// In the input's unit.
        amplitude: f64,
        /// Rise time, s.
        rise: f64,
    },
    /// A sine of `amplitude` at `frequency` Hz in `input`.
    Sine {
        /// The input, or None for the first.
        input: Option<String>,
        /// In the input's unit.
        amplitude: f64,
        /// Hz.
        frequency: f64,
    },
    /// A dipped joint passed at `joint.speed` under the wheels.
    Joint {
        /// The dip.
        joint: DippedJoint,
        /// The wheels, `INPUT@DISTANCE:RAIL`.
        wheels: Vec<WheelSpec>,
    },
    /// No input: the free motion from the initial displacement.
    Free,
}

impl DriveSpec {
    /// The drive for `set`'s model: its input found by name (or the first), the wheels
    /// resolved at the set's values; a size that is not positive and finite refused.
    pub fn resolve(&self, set: &ValidSet<'_>) -> Result<Drive, AnalysisError> {
        let sys = set.system();
        let input = |name: &Option<String>| match name {
            Some(n) => sys.input(n),
            None if sys.nu() > 0 => Ok(0),
            None => Err(AnalysisError::Unsupported("the model has no input to drive".into())),
        };
        let drive = match self {
            DriveSpec::Step { input: name, amplitude, rise } => Drive::Step { input: input(name)?, amplitude: *amplitude, rise: *rise },
            DriveSpec::Sine { input: name, amplitude, frequency } => {
                Drive::Sine { input: input(name)?, amplitude: *amplitude, frequency: *frequency }
            }
            DriveSpec::Joint { joint, wheels } => {
                if wheels.is_empty() {
                    return Err(AnalysisError::Unsupported("a joint needs the model's wheels (INPUT@DISTANCE:RAIL,…)".into()));
                }
                Drive::Joint { joint: *joint, wheels: track::wheels(wheels, &sys, set.model().param_names(), set.values())? }
            }
            DriveSpec::Free => Drive::Free,
        };
        drive.check()?;
        Ok(drive)
    }
}

/// A time response as stated: the drive, the initial displacement by coordinate, the
/// duration and step, and which steps to keep.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeRequest {
    /// What drives it.
    pub drive: DriveSpec,
    /// `(coordinate, value)`: the displacement at t = 0 (each coordinate once; the others
    /// and every rate at rest).
    pub initial: Vec<(String, f64)>,
    /// Duration, s: a whole number of steps.
    pub duration: f64,
    /// Step, s.
    pub dt: f64,
    /// Keep every `every`-th step and the last.
    pub every: usize,
}

/// A time response with its inputs and the model's outputs at every kept step.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeResponse {
    /// t, q, q̇, q̈ at each kept step.
    pub history: TimeHistory,
    /// u at each kept step.
    pub inputs: Vec<Vec<f64>>,
    /// y = C_q q + C_v q̇ + C_a q̈ + D u at each kept step ([`crate::Outputs::at`]).
    pub outputs: Vec<DVector<f64>>,
}

impl TimeRequest {
    /// The response of `set` (its friction elements stick–slip exact, each of its `laws`
    /// by its instantaneous law).
    pub fn run(&self, set: &ValidSet<'_>, laws: &[AmplitudeLaw]) -> Result<TimeResponse, AnalysisError> {
        let steps = steps(self.duration, self.dt)?;
        let drive = self.drive.resolve(set)?;
        let q0 = self.initial_displacement(set)?;
        let grid = (self.dt, steps, self.every);
        let (history, inputs) = if laws.is_empty() {
            time::response_from(&set.checked()?, &set.friction(), &drive, Some(q0), grid)?
        } else {
            time::response_with_laws(set, laws, &drive, q0, grid)?
        };
        let outs = set.outputs();
        let outputs = history.q.iter().zip(&history.v).zip(&history.a).zip(&inputs).map(|(((q, v), a), u)| outs.at(q, v, a, u)).collect();
        Ok(TimeResponse { history, inputs, outputs })
    }

    /// q at t = 0: each named coordinate once, each value finite.
    fn initial_displacement(&self, set: &ValidSet<'_>) -> Result<DVector<f64>, AnalysisError> {
        let sys = set.system();
        let names: Vec<&str> = self.initial.iter().map(|(k, _)| k.as_str()).collect();
        crate::distinct("the initial displacement", &names)?;
        let mut q0 = DVector::zeros(sys.n());
        for (name, x) in &self.initial {
            if !x.is_finite() {
                return Err(AnalysisError::OutOfRange(format!("the initial displacement of `{name}` is {x}: give a finite number")));
            }
            q0[sys.coord(name)?] = *x;
        }
        Ok(q0)
    }
}

/// A random response of every model output to an FRA track class at one speed under the
/// model's wheels, as stated.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackRequest {
    /// The wheels, `INPUT@DISTANCE:RAIL`.
    pub wheels: Vec<WheelSpec>,
    /// The track class.
    pub class: track::TrackClass,
    /// Speed, m/s.
    pub speed: f64,
    /// The frequency grid, Hz.
    pub frequencies_hz: Vec<f64>,
}

/// What a track request gives: the outputs, their response, and with friction the
/// consistent equivalent dampers.
#[derive(Debug, Clone)]
pub struct TrackAnswer {
    /// The model's outputs as the track drives them.
    pub outputs: Vec<track::Output>,
    /// Their PSDs and RMS values.
    pub response: track::RandomResponse,
    /// The friction elements statistically linearised (None without friction elements).
    pub friction: Option<crate::statistical::Linearised>,
}

/// A root with Re λ above this share of the largest |λ| makes a system unstable (a
/// rigid-body zero, at rounding level of the largest root, does not).
const UNSTABLE_SHARE: f64 = 1e-9;

impl TrackRequest {
    /// The response of `set`'s outputs, its friction elements statistically linearised
    /// (c = sqrt(2/π)·F/σ_v, iterated to consistency). A system that is unstable as
    /// linearised has no steady random response and is refused, naming its root.
    pub fn run(&self, set: &ValidSet<'_>) -> Result<TrackAnswer, AnalysisError> {
        use track::{Output, TrackResponse};
        if self.wheels.is_empty() {
            return Err(AnalysisError::Unsupported(
                "a track response runs the model on its wheels: name them (INPUT@DISTANCE:RAIL,…)".into(),
            ));
        }
        let sys = set.system();
        let wheels = track::wheels(&self.wheels, &sys, set.model().param_names(), set.values())?;
        let outputs = Output::all_from_model(&set.outputs())?;
        if outputs.is_empty() {
            return Err(AnalysisError::Unsupported(format!(
                "model `{}` declares no output: a track response is of its `output` statements",
                set.model().name()
            )));
        }
        let fr = set.friction();
        let (response, friction, linearised) = if fr.is_empty() {
            let mut tr = TrackResponse::new(&sys, wheels, outputs.clone());
            (track::random_response(&mut tr, self.class, self.speed, &self.frequencies_hz)?, None, sys)
        } else {
            let (r, lin) = crate::statistical::track_response(&sys, &fr, &wheels, &outputs, self.class, self.speed, &self.frequencies_hz)?;
            let damped = fr.damped(&sys, &lin.damping);
            (r, Some(lin), damped)
        };
        refuse_unstable(&linearised, friction.is_some())?;
        Ok(TrackAnswer { outputs, response, friction })
    }
}

/// Refuses a system with a root in the right half plane: its response to a stationary
/// random input grows without bound, and a PSD computed from its FRF would be a number
/// with no meaning.
fn refuse_unstable(sys: &crate::System, with_friction: bool) -> Result<(), AnalysisError> {
    let roots = sys.state_eigenvalues()?;
    let scale = crate::modes::root_scale(&roots);
    let unstable = roots.iter().filter(|l| l.re > UNSTABLE_SHARE * scale && !crate::modes::is_rigid(**l, scale));
    if let Some(l) = unstable.max_by(|a, b| a.re.total_cmp(&b.re)) {
        let how = if with_friction { "with its friction elements statistically linearised, the model" } else { "the model" };
        return Err(AnalysisError::Unsupported(format!(
            "{how} is unstable (a root at Re λ = {:.4e} 1/s, {:.4} Hz): an unstable system has no steady response to a random track",
            l.re,
            l.im.abs() / (2.0 * std::f64::consts::PI)
        )));
    }
    Ok(())
}

/// Stability harmonically linearised at one amplitude of one coordinate, as stated: the
/// friction elements at their describing functions in the mode, and each amplitude law at
/// its table's value there (a law of that coordinate set in the set, a law of another
/// coordinate solved with the mode) — the laws are never left at rest.
#[derive(Debug, Clone)]
pub struct QuasiRequest {
    /// The speed parameter.
    pub speed: String,
    /// The coordinate whose amplitude is stated.
    pub of: String,
    /// Its amplitude, m or rad.
    pub amplitude: f64,
    /// The speed grid.
    pub scan: crate::scan::ScanSpec,
    /// How messages name the options.
    pub spelling: crate::Spelling,
}

/// What a quasi-linear request gives: the map, and the family it was scanned on (the set
/// with the laws of the reference's coordinate at the amplitude).
#[derive(Debug)]
pub struct QuasiAnswer<'m> {
    /// The growth rates and bands.
    pub map: crate::quasi_linear::QuasiMap,
    /// The family scanned.
    pub family: crate::stability::SpeedFamily<'m>,
    /// The laws solved with the mode (of coordinates other than the reference).
    pub in_balance: Vec<AmplitudeLaw>,
}

impl QuasiRequest {
    /// The scan of `set` with its `laws`; `progress(i)` after each grid speed.
    pub fn run<'m>(&self, set: &ValidSet<'m>, laws: &[AmplitudeLaw], progress: impl Fn(usize)) -> Result<QuasiAnswer<'m>, AnalysisError> {
        use crate::quasi_linear::{self, QuasiLinear};
        crate::amplitude::require_dependence(set.model(), set.values(), laws, &self.spelling.option("amplitude"))?;
        let sys = set.system();
        let reference = quasi_linear::one_coordinate(sys.n(), sys.coord(&self.of)?);
        let (at, in_balance) = crate::limit_cycle::linearised_at(set, laws, &reference, self.amplitude)?;
        let family = crate::stability::SpeedFamily::of(at, &self.speed)?;
        crate::amplitude::refuse_law_on_speed(laws, family.speed_index(), &self.speed)?;
        let map = {
            let q = QuasiLinear::new(&family, reference, self.amplitude)?.with_laws(in_balance.clone());
            quasi_linear::scan(&q, self.scan, progress)?
        };
        Ok(QuasiAnswer { map, family, in_balance })
    }
}
