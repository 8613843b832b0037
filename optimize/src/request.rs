//! An optimisation as a front end states it — variables as `NAME` or `NAME=LO:HI`, an
//! operating range, an RMS limit on a track, an amplitude objective — turned into a
//! [`Problem`] by one set of rules ([`Request::problem`]). `eom optimize` and Python's
//! `Model.optimize` only translate their arguments into a [`Request`] and render the
//! [`crate::Outcome`]: what is refused, and why, is decided here once; a message names the
//! option as the front end spells it ([`Spelling`]).

use crate::{Constraint, Damping, OverAmplitudes, Problem, TrackRms, Variable, WheelLayout};
pub use analysis::Spelling;
use analysis::amplitude::{self, AmplitudeLaw};
use analysis::bands::ScanSpec;
use analysis::quasi_linear::{AtAmplitude, one_coordinate};
use analysis::stability::SpeedFamily;
use analysis::track::{self, TrackClass, WheelSpec};
use analysis::{AnalysisError, System, ValidSet};

/// Widest operating range accepted, m/s (checked every 1 m/s: every operating speed is an
/// eigenproblem per evaluation).
pub const MAX_OPERATING_SPAN: f64 = 500.0;

/// What is maximised.
#[derive(Debug, Clone, PartialEq)]
pub enum Objective {
    /// The first onset of instability of the linear model (friction omitted).
    Hunting,
    /// The onset of growth of an oscillation of `amplitude` of coordinate `of`, friction
    /// harmonically linearised (friction magnitudes are design variables like any other).
    AtAmplitude {
        /// The coordinate.
        of: String,
        /// Its amplitude, m or rad.
        amplitude: f64,
    },
    /// The nonlinear critical speed: the lowest first onset over `amplitudes` of `of`
    /// (default: the coordinate of the set's laws), each law at its value there.
    OverAmplitudes {
        /// The coordinate, or None for the laws' own.
        of: Option<String>,
        /// Increasing, > 0.
        amplitudes: Vec<f64>,
    },
}

/// An upper limit on one output's RMS response to an FRA track class at one speed, of the
/// model a track drives (the optimised one, or its companion).
pub struct RmsLimit<'a> {
    /// The output (among the track model's outputs).
    pub output: String,
    /// Upper limit, in the output's unit; must be positive.
    pub limit: f64,
    /// The track class.
    pub class: TrackClass,
    /// The speed, m/s.
    pub speed: f64,
    /// The validated set of the model the track drives.
    pub track: &'a ValidSet<'a>,
    /// The wheels of the track model, resolved at each design.
    layout: Box<WheelLayout<'static>>,
}

impl std::fmt::Debug for RmsLimit<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RmsLimit").field("output", &self.output).field("limit", &self.limit).field("speed", &self.speed).finish()
    }
}

impl<'a> RmsLimit<'a> {
    /// The limit on `output` of `track` on `class` at `speed`, the wheels `wheels`
    /// (`INPUT@DISTANCE:RAIL`, distances in the track model's parameters).
    pub fn new(
        output: &str,
        limit: f64,
        (class, speed): (TrackClass, f64),
        track: &'a ValidSet<'a>,
        wheels: Vec<WheelSpec>,
    ) -> RmsLimit<'a> {
        let names = track.model().param_names().to_vec();
        let layout: Box<WheelLayout<'static>> = Box::new(move |sys: &System, values: &[f64]| track::wheels(&wheels, sys, &names, values));
        RmsLimit { output: output.to_string(), limit, class, speed, track, layout }
    }
}

/// An optimisation as stated: the set (as a speed family) and what to vary, keep and maximise.
#[derive(Debug)]
pub struct Request<'a> {
    /// The validated base design, its speed parameter named.
    pub family: SpeedFamily<'a>,
    /// The set's amplitude-dependent parameters (none of them may be a variable).
    pub laws: Vec<AmplitudeLaw>,
    /// The design variables: `NAME` (¼ to 4 × the base value) or `NAME=LO:HI`.
    pub vars: Vec<String>,
    /// The scan of each evaluation: lowest and highest speed and grid step, m/s.
    pub scan: (f64, f64, f64),
    /// The body coordinates (for band classes and the body-damping constraint).
    pub body: Vec<usize>,
    /// Every mode stable over this range of speeds, m/s.
    pub operating: Option<(f64, f64)>,
    /// Least damping ratio of the body modes over the operating range (0: none asked).
    pub zeta: f64,
    /// An RMS limit on a track.
    pub rms: Option<RmsLimit<'a>>,
    /// What is maximised.
    pub objective: Objective,
    /// How messages name the options.
    pub spelling: Spelling,
}

impl<'a> Request<'a> {
    /// The problem this request states, or the first rule it breaks, named.
    pub fn problem(&'a self) -> Result<Problem<'a>, AnalysisError> {
        let model = self.family.model();
        let opt = |key: &str| self.spelling.option(key);
        let vars = self
            .vars
            .iter()
            .map(|v| Variable::parse(v, model.param_names(), self.family.values()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(AnalysisError::OutOfRange)?;
        analysis::distinct(&opt("vars"), &vars.iter().map(|v| v.name.as_str()).collect::<Vec<_>>())?;
        let speed = &model.param_names()[self.family.speed_index()];
        amplitude::refuse_law_on_speed(&self.laws, self.family.speed_index(), speed)?;
        if vars.iter().any(|v| &v.name == speed) {
            return Err(AnalysisError::OutOfRange(format!(
                "{} {speed}: the speed is what the scans vary; choose design parameters",
                opt("vars")
            )));
        }
        if let Some(law) = self.laws.iter().find(|l| vars.iter().any(|v| v.index == l.param)) {
            return Err(AnalysisError::Unsupported(format!(
                "{} {}: its value is a table of the amplitude of {} in the set; give it as a number to vary it",
                opt("vars"),
                law.name,
                law.of
            )));
        }
        let (at_amplitude, over_amplitudes) = self.objective_terms()?;
        if at_amplitude.is_none() && over_amplitudes.is_none() {
            self.refuse_unseen(&vars)?;
        }
        let (v_min, v_max, step) = self.scan;
        let scan = ScanSpec { v_min, v_max, step, tol: analysis::study::STUDY_TOL };
        scan.grid()?;
        let mut constraints = self.operating_constraints()?;
        if let Some(rms) = &self.rms {
            constraints.push(Box::new(self.rms_constraint(rms)?));
        }
        Ok(Problem { family: self.family.clone(), vars, scan, body: self.body.clone(), constraints, at_amplitude, over_amplitudes })
    }

    /// The amplitude objective's terms: at one amplitude, or over several.
    fn objective_terms(&self) -> Result<(Option<AtAmplitude>, Option<OverAmplitudes>), AnalysisError> {
        let (model, values) = (self.family.model(), self.family.values());
        let sys = model.assemble_unchecked(values);
        let opt = |key: &str| self.spelling.option(key);
        match &self.objective {
            Objective::Hunting => Ok((None, None)),
            Objective::AtAmplitude { of, amplitude } => {
                amplitude::require_dependence(model, values, &self.laws, &opt("amplitude"))?;
                let k = sys.coord(of)?;
                let at = AtAmplitude { reference: one_coordinate(sys.n(), k), amplitude: *amplitude, laws: self.laws.clone() };
                Ok((Some(at), None))
            }
            Objective::OverAmplitudes { of, amplitudes } => {
                amplitude::require_dependence(model, values, &self.laws, &opt("amplitudes"))?;
                let k = amplitude::reference_coordinate(&sys, of.as_deref(), &self.laws, &opt("of"))?;
                let reference = one_coordinate(sys.n(), k);
                Ok((None, Some(OverAmplitudes { reference, amplitudes: amplitudes.clone(), laws: self.laws.clone() })))
            }
        }
    }

    /// Refuses a variable that enters none of the matrices: the linear scan cannot see it
    /// (a friction magnitude acts only in the analyses that treat friction).
    fn refuse_unseen(&self, vars: &[Variable]) -> Result<(), AnalysisError> {
        let sensitive = self.family.model().sensitive_params();
        match vars.iter().find(|v| !sensitive.contains(&v.index)) {
            Some(v) => Err(AnalysisError::Unsupported(format!(
                "{} {}: `{}` enters none of the model's matrices, so the linear scan cannot see it (a friction magnitude acts only in frf --amplitude, time, track, speed-sweep and stability --amplitude)",
                self.spelling.option("vars"),
                v.name,
                v.name
            ))),
            None => Ok(()),
        }
    }

    /// Every mode stable over the operating range, and with `zeta` the body modes damped
    /// to it there.
    fn operating_constraints(&self) -> Result<Vec<Box<dyn Constraint + 'a>>, AnalysisError> {
        let opt = |key: &str| self.spelling.option(key);
        let Some((lo, hi)) = self.operating else {
            if self.zeta != 0.0 {
                return Err(AnalysisError::OutOfRange(format!(
                    "{} needs an operating range: give {} FROM:TO",
                    opt("zeta"),
                    opt("operating")
                )));
            }
            return Ok(Vec::new());
        };
        if !(lo >= 0.0 && hi > lo && hi.is_finite()) {
            return Err(AnalysisError::OutOfRange(format!("{} {lo}:{hi}: need 0 ≤ FROM < TO", opt("operating"))));
        }
        if hi - lo > MAX_OPERATING_SPAN {
            return Err(AnalysisError::TooLarge(format!(
                "{} {lo}:{hi}: a range of more than {MAX_OPERATING_SPAN} m/s (every operating speed is an eigenproblem per evaluation); narrow it",
                opt("operating")
            )));
        }
        let speeds = crate::constraint::speeds(lo, hi, 1.0);
        let mut out: Vec<Box<dyn Constraint + 'a>> =
            vec![Box::new(Damping { family: self.family.clone(), body: Vec::new(), speeds: speeds.clone(), zeta: 0.0 })];
        if self.zeta != 0.0 {
            if self.body.is_empty() {
                return Err(AnalysisError::OutOfRange(format!(
                    "{} limits the body modes: name them with {} COORDS",
                    opt("zeta"),
                    opt("body")
                )));
            }
            out.push(Box::new(Damping { family: self.family.clone(), body: self.body.clone(), speeds, zeta: self.zeta }));
        }
        Ok(out)
    }

    /// The RMS constraint, its wheels resolved once at the track model's own values.
    fn rms_constraint(&'a self, rms: &'a RmsLimit<'a>) -> Result<TrackRms<'a>, AnalysisError> {
        if !(rms.limit > 0.0 && rms.limit.is_finite()) {
            return Err(AnalysisError::OutOfRange(format!(
                "{} {}: an RMS limit must be positive",
                self.spelling.option("rms_max"),
                rms.limit
            )));
        }
        (rms.layout)(&rms.track.system(), rms.track.values())?;
        TrackRms::new(self.family.model(), (rms.track.model(), rms.track, &*rms.layout), &rms.output, (rms.class, rms.speed), rms.limit)
    }
}

/// Where a design variable's value sits in its range: at its lower or upper bound (within
/// [`AT_BOUND`] of the range, in log for a log variable), or inside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// At the lower bound.
    Lower,
    /// At the upper bound.
    Upper,
}

impl Bound {
    /// `lower` or `upper`.
    pub fn name(self) -> &'static str {
        match self {
            Bound::Lower => "lower",
            Bound::Upper => "upper",
        }
    }
}

/// A design variable is at a bound when within this fraction of the range (log range for
/// log variables) of it.
pub const AT_BOUND: f64 = 1e-3;

impl Variable {
    /// The bound `x` sits at, if any.
    pub fn at_bound(&self, x: f64) -> Option<Bound> {
        let frac = if self.lo > 0.0 { (x / self.lo).ln() / (self.hi / self.lo).ln() } else { (x - self.lo) / (self.hi - self.lo) };
        if frac <= AT_BOUND {
            Some(Bound::Lower)
        } else if frac >= 1.0 - AT_BOUND {
            Some(Bound::Upper)
        } else {
            None
        }
    }
}

/// A constraint is active when its value is within this fraction of its limit's scale.
pub const ACTIVE: f64 = 1e-2;

/// A constraint's state at a design: violated, active (at its limit) or neither.
pub fn constraint_state(limit: f64, value: f64, violation: f64) -> Option<&'static str> {
    if violation > crate::FEASIBLE {
        Some("violated")
    } else if (value - limit).abs() <= ACTIVE * limit.abs().max(1e-3) {
        Some("active")
    } else {
        None
    }
}
