//! Constraints: responses that must stay on one side of a limit, each with its exact
//! gradient — the least damping ratio over an operating range ([`Damping`]) and the RMS
//! response to a track class ([`TrackRms`]).

use analysis::stability::SpeedFamily;
use analysis::track::{self, Output, TrackClass, TrackResponse, Wheel};
use analysis::{AnalysisError, Complex, Parametric, System, ValidSet, frf, modes, sensitivity};

/// A response that must stay on one side of a limit, with its exact gradient.
pub trait Constraint: Sync {
    /// What it is, for reports (`carbody RMS vertical acc. on class 4 at 25 m/s`).
    fn name(&self) -> String;
    /// Its unit.
    fn unit(&self) -> String;
    /// The limit.
    fn limit(&self) -> f64;
    /// `true`: value ≥ limit required; `false`: value ≤ limit.
    fn at_least(&self) -> bool;
    /// Value and d(value)/d(parameter) for each parameter index in `vars`, at the design's
    /// validated set (validated once per design, for the objective and every constraint).
    fn evaluate(&self, set: &ValidSet<'_>, vars: &[usize]) -> Result<(f64, Vec<f64>), AnalysisError>;
    /// A copy with another limit (for a Pareto trace).
    fn with_limit(&self, limit: f64) -> Box<dyn Constraint + '_>;
}

/// The least damping ratio over an operating speed range of every mode (`body` empty:
/// ≥ 0 means the model is stable at every operating speed), or of the body modes only
/// (kinetic energy ≥ 50 % in the `body` coordinates: a positive limit asks body hunting
/// for margin). Rigid-body zero roots are left out. Its gradient is the least damped
/// root's (Danskin: the minimum's derivative is the active member's).
#[derive(Debug, Clone)]
pub struct Damping<'a> {
    /// The model with its speed parameter.
    pub family: SpeedFamily<'a>,
    /// Body coordinate indices (empty: every mode counts).
    pub body: Vec<usize>,
    /// Operating speeds, m/s.
    pub speeds: Vec<f64>,
    /// Required least damping ratio.
    pub zeta: f64,
}

impl Damping<'_> {
    /// The least damped mode over the speeds: (ζ, its root, its speed).
    fn least(&self, set: &ValidSet<'_>) -> Result<(f64, Complex<f64>, f64), AnalysisError> {
        let speed = &set.model().param_names()[self.family.speed_index()];
        let family = SpeedFamily::of(set.clone(), speed)?;
        let mut best: Option<(f64, Complex<f64>, f64)> = None;
        for &v in &self.speeds {
            let sys = family.checked_at(v)?;
            let ev = sys.state_eigenvalues()?;
            let scale = modes::root_scale(&ev);
            for lam in ev.iter().copied().filter(|l| l.im >= 0.0 && !modes::is_rigid(*l, scale)) {
                let zeta = -lam.re / lam.norm();
                if best.is_some_and(|b| zeta >= b.0) {
                    continue;
                }
                // Only a root that could become the minimum pays for its shape.
                let counts = self.body.is_empty() || {
                    let shares = modes::shares(&sys, &modes::mode_of(&sys, lam).shape);
                    lam.im > 0.0 && self.body.iter().filter_map(|&i| shares.get(i)).sum::<f64>() >= 0.5
                };
                if counts {
                    best = Some((zeta, lam, v));
                }
            }
        }
        best.ok_or_else(|| AnalysisError::Unsupported(format!("no {} in the operating range", self.what())))
    }

    fn what(&self) -> &'static str {
        if self.body.is_empty() { "mode" } else { "oscillatory body mode" }
    }
}

impl Constraint for Damping<'_> {
    fn name(&self) -> String {
        let (a, b) = (self.speeds[0], self.speeds[self.speeds.len() - 1]);
        let of = if self.body.is_empty() { "all modes" } else { "the body modes" };
        format!("least damping ratio of {of} from {a} to {b} m/s")
    }
    fn unit(&self) -> String {
        String::new()
    }
    fn limit(&self) -> f64 {
        self.zeta
    }
    fn at_least(&self) -> bool {
        true
    }
    fn evaluate(&self, set: &ValidSet<'_>, vars: &[usize]) -> Result<(f64, Vec<f64>), AnalysisError> {
        let (zeta, lam, v) = self.least(set)?;
        let mut at = set.values().to_vec();
        at[self.family.speed_index()] = v;
        let dl = sensitivity::eigenvalue_gradient(self.family.model(), &at, lam, vars)?;
        // ζ = −σ/|λ|: dζ = −(dσ |λ| − σ d|λ|)/|λ|², d|λ| = Re(λ̄ dλ)/|λ|.
        let r = lam.norm();
        let grad = dl.iter().map(|d| -(d.re * r - lam.re * (lam.conj() * d).re / r) / (r * r)).collect();
        Ok((zeta, grad))
    }
    fn with_limit(&self, limit: f64) -> Box<dyn Constraint + '_> {
        Box::new(Damping { zeta: limit, ..self.clone() })
    }
}

/// `A:B` as a speed range, m/s, with 0 ≤ A < B.
pub fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once(':').ok_or_else(|| format!("`{s}`: write FROM:TO in m/s"))?;
    let num = |x: &str| x.trim().parse::<f64>().map_err(|_| format!("`{x}` is not a number"));
    let (a, b) = (num(a)?, num(b)?);
    if !(a >= 0.0 && b > a && b.is_finite()) {
        return Err(format!("`{s}`: need 0 ≤ FROM < TO"));
    }
    Ok((a, b))
}

/// Every `step` m/s from `a` to `b` (both included).
pub fn speeds(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step).ceil().max(1.0) as usize;
    (0..=n).map(|i| (a + step * i as f64).min(b)).collect()
}

/// Where the wheels of a track model are: the inputs that are wheels, on which rail, and
/// how far behind the leading axle, from the track model's matrices and parameter values.
pub type WheelLayout<'a> = dyn Fn(&System, &[f64]) -> Result<Vec<Wheel>, AnalysisError> + Sync + 'a;

/// The RMS of one output of a track model (a model whose inputs include its wheels) to an
/// FRA track class at one speed, as a constraint on another model's design: the track
/// model takes the parameters it shares by name from the design and keeps its own values
/// for the rest (e.g. the freight car responds on the track while its creep model is
/// optimised). Its exact gradient comes from [`sensitivity::rms_gradient`].
#[derive(Clone)]
pub struct TrackRms<'a> {
    /// The model the track drives.
    track: &'a dyn Parametric,
    /// Its wheels.
    wheels: &'a WheelLayout<'a>,
    /// The output's index among the track model's outputs, its name and unit.
    output: (usize, String, String),
    /// Track class and speed, m/s.
    class: TrackClass,
    speed: f64,
    /// Frequency grid, Hz.
    frequencies_hz: Vec<f64>,
    /// Upper limit, in the output's unit.
    limit: f64,
    /// For each track-model parameter, its index among the optimised model's (`None`: the
    /// track model's own, fixed at `fixed`).
    from: Vec<Option<usize>>,
    /// The track model's values for the parameters the optimised model lacks.
    fixed: Vec<f64>,
    /// The optimised model's parameter names (to map variables back).
    names: Vec<String>,
}

impl std::fmt::Debug for TrackRms<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrackRms").field("track", &self.track.name()).field("output", &self.output.1).field("limit", &self.limit).finish()
    }
}

impl<'a> TrackRms<'a> {
    /// A constraint on `optimised`'s design: `output` (a name among the track model's
    /// outputs) at most `limit` on `class` at `speed`; `track_values` is a validated set of
    /// the track model, whose parameters the design does not have stay at their values.
    pub fn new(
        optimised: &dyn Parametric,
        (track, track_values, wheels): (&'a dyn Parametric, &ValidSet<'_>, &'a WheelLayout<'a>),
        output: &str,
        (class, speed): (TrackClass, f64),
        limit: f64,
    ) -> Result<TrackRms<'a>, AnalysisError> {
        let outs = track_values.outputs();
        let k = outs.index(output).ok_or_else(|| {
            AnalysisError::Unsupported(format!(
                "`{output}` is not an output of `{}`; its outputs are {}",
                track.name(),
                outs.names.join(", ")
            ))
        })?;
        Output::from_model(&outs, k)?;
        let from = track.param_names().iter().map(|n| optimised.param(n).ok()).collect();
        let frequencies_hz = frf::log_sweep(0.2, 20.0, 200)?;
        Ok(TrackRms {
            track,
            wheels,
            output: (k, outs.names[k].clone(), outs.units[k].clone()),
            class,
            speed,
            frequencies_hz,
            limit,
            from,
            fixed: track_values.values().to_vec(),
            names: optimised.param_names().to_vec(),
        })
    }

    fn track_values(&self, values: &[f64]) -> Vec<f64> {
        self.from.iter().zip(&self.fixed).map(|(i, f)| i.map_or(*f, |i| values[i])).collect()
    }
}

impl Constraint for TrackRms<'_> {
    fn name(&self) -> String {
        format!("RMS {}, FRA class {} at {} m/s", self.output.1, self.class.number(), self.speed)
    }
    fn unit(&self) -> String {
        self.output.2.clone()
    }
    fn limit(&self) -> f64 {
        self.limit
    }
    fn at_least(&self) -> bool {
        false
    }
    fn evaluate(&self, set: &ValidSet<'_>, vars: &[usize]) -> Result<(f64, Vec<f64>), AnalysisError> {
        let v = self.track_values(set.values());
        let sys = self.track.assemble_unchecked(&v);
        let wheels = (self.wheels)(&sys, &v)?;
        let outputs = vec![Output::from_model(&self.track.outputs_unchecked(&v), self.output.0)?];
        let mut tr = TrackResponse::new(&sys, wheels.clone(), outputs.clone());
        let rms = track::random_response(&mut tr, self.class, self.speed, &self.frequencies_hz)?.rms[0];
        // Variables the track model does not have (creep coefficients) do not move it.
        let mapped: Vec<Option<usize>> = vars.iter().map(|&k| self.track.param(&self.names[k]).ok()).collect();
        let present: Vec<usize> = mapped.iter().flatten().copied().collect();
        let grads =
            sensitivity::rms_gradient(self.track, &v, (&wheels, &outputs), (self.class, self.speed, &self.frequencies_hz), &present)?;
        let mut it = grads.iter();
        let grad = mapped.iter().map(|m| if m.is_some() { it.next().map_or(0.0, |g| g[0]) } else { 0.0 }).collect();
        Ok((rms, grad))
    }
    fn with_limit(&self, limit: f64) -> Box<dyn Constraint + '_> {
        Box::new(TrackRms { limit, ..self.clone() })
    }
}
