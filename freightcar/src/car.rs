//! What the 13-DOF freight car adds to the generic analysis (`analysis` knows no
//! particular model): which inputs are its wheels and where they run, and the names of
//! its modes.

use analysis::track::{self, Output, Rail, TrackClass, TrackResponse, Wheel};
use analysis::{AnalysisError, Complex, Generated, Parametric, System, frf, modes, sensitivity};
use cli::optimize::Constraint;
use kernels::generated::freight_car_13dof as car;
use nalgebra::DVector;

/// The eight wheels z1…z8 of the freight car (NOMENCLATURE): 1-2 leading wheelset of the
/// fore truck, 3-4 a behind it, 5-6 ℓ behind, 7-8 ℓ + a behind; odd numbers on the left.
pub fn wheels(sys: &System, l: f64, a: f64) -> Result<Vec<Wheel>, AnalysisError> {
    let behind = [0.0, 0.0, a, a, l, l, l + a, l + a];
    (1..=8)
        .map(|i| {
            Ok(Wheel {
                input: sys.input(&format!("z{i}"))?,
                behind: behind[i - 1],
                rail: if i % 2 == 1 { Rail::Left } else { Rail::Right },
            })
        })
        .collect()
}

/// The carbody's coordinates (NOMENCLATURE): a mode with most of its kinetic energy in
/// them is body hunting when it goes unstable, else truck hunting.
pub const BODY: [&str; 7] = ["theta_f", "theta_a", "psi_c", "y_c", "z_f", "z_a", "alpha"];

/// Indices of [`BODY`] in `sys`.
pub fn body_coords(sys: &System) -> Result<Vec<usize>, AnalysisError> {
    BODY.iter().map(|c| sys.coord(c)).collect()
}

/// The freight car's name for a mode (`lower sway`, `bounce`, `truck yaw/warp` …): the
/// group of coordinates holding most of its kinetic energy, and their relative phases.
/// `None` for a model without the car's coordinates.
pub fn mode_name(sys: &System, x: &DVector<Complex<f64>>) -> Option<String> {
    let s = modes::shares(sys, x);
    let idx = |n: &str| sys.coords.iter().position(|c| *c == n);
    let share = |names: &[&str]| names.iter().filter_map(|n| idx(n)).map(|i| s[i]).sum::<f64>();
    let (yc, tf, ta, zf, za) = (idx("y_c")?, idx("theta_f")?, idx("theta_a")?, idx("z_f")?, idx("z_a")?);
    let same_sign = |a: Complex<f64>, b: Complex<f64>| (a * b.conj()).re > 0.0;
    let groups: [(&str, f64); 6] = [
        ("sway", share(&["y_c", "theta_f", "theta_a"])),
        ("carbody yaw", share(&["psi_c"])),
        ("vertical", share(&["z_f", "z_a"])),
        ("bending", share(&["alpha"])),
        ("truck lateral", share(&["y_sf", "y_sa"])),
        ("truck yaw/warp", share(&["psi_sf", "psi_sa", "psi_bf", "psi_ba"])),
    ];
    let &(group, _) = groups.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let name = match group {
        "sway" => {
            let roll = if s[tf] >= s[ta] { x[tf] } else { x[ta] };
            if s[yc] < 0.05 {
                if same_sign(x[tf], x[ta]) { "roll" } else { "carbody twist" }
            } else if same_sign(x[yc], roll) {
                // Top moves with the C.G.: the body rolls about a point below it.
                "upper sway"
            } else {
                "lower sway"
            }
        }
        "vertical" => {
            if same_sign(x[zf], x[za]) {
                "bounce"
            } else {
                "pitch"
            }
        }
        other => other,
    };
    Some(name.to_string())
}

/// Carbody accelerations and spring deflections of the freight car, the outputs of its
/// track responses: the track model's own `output` statements (accelerations over the
/// trucks and at the car centre, roll accelerations, spring-group deflections), at the
/// parameter values `values` of `freight_car_13dof`.
pub fn standard_outputs(values: &[f64]) -> Result<Vec<Output>, AnalysisError> {
    Output::all_from_model(&Generated::<car::Kernel>::new().outputs_unchecked(values))
}

/// Carbody RMS response (one of [`standard_outputs`]) to an FRA track class at one speed,
/// as an optimisation constraint on the creep model's parameter values: the track model
/// (`freight_car_13dof`) takes the values of the parameters it shares by name; its exact
/// gradient comes from [`sensitivity::rms_gradient`].
#[derive(Debug, Clone)]
pub struct CarbodyRms {
    /// The output's index in [`standard_outputs`].
    pub output: usize,
    /// Track class.
    pub class: TrackClass,
    /// Speed, m/s.
    pub speed: f64,
    /// Frequency grid, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Upper limit, in the output's unit.
    pub limit: f64,
    /// For each track-model parameter, its index among the optimised model's (`None`:
    /// the track model's own, e.g. the wheel spacing w, fixed at `fixed`).
    pub from: Vec<Option<usize>>,
    /// The track model's values for the parameters the optimised model lacks.
    pub fixed: Vec<f64>,
    /// The optimised model's parameter names (to map variables back).
    pub names: Vec<String>,
}

impl CarbodyRms {
    /// A constraint for `optimised` (e.g. the creep model): the track model takes the
    /// parameters it shares by name from the design, the others from `car` (its own
    /// parameter set).
    pub fn new(
        optimised: &dyn Parametric,
        car: Vec<f64>,
        output: usize,
        (class, speed): (TrackClass, f64),
        limit: f64,
    ) -> Result<CarbodyRms, AnalysisError> {
        let track = Generated::<car::Kernel>::new();
        if car.len() != track.param_names().len() {
            return Err(AnalysisError::BadArgument(format!(
                "the car set has {} values, the track model {} parameters",
                car.len(),
                track.param_names().len()
            )));
        }
        let from = track.param_names().iter().map(|n| optimised.param(n).ok()).collect();
        if output >= car::NY {
            return Err(AnalysisError::BadArgument(format!("output {output}: the car has {} standard outputs", car::NY)));
        }
        let frequencies_hz = frf::log_sweep(0.2, 20.0, 200)?;
        Ok(CarbodyRms { output, class, speed, frequencies_hz, limit, from, fixed: car, names: optimised.param_names().to_vec() })
    }

    fn track_values(&self, values: &[f64]) -> Vec<f64> {
        self.from.iter().zip(&self.fixed).map(|(i, f)| i.map_or(*f, |i| values[i])).collect()
    }

    fn outputs(&self, values: &[f64]) -> Result<(System, Vec<Wheel>, Vec<Output>), AnalysisError> {
        let track = Generated::<car::Kernel>::new();
        let v = self.track_values(values);
        let sys = track.assemble_unchecked(&v);
        let (l, a) = (v[track.param("l")?], v[track.param("a")?]);
        Ok((sys.clone(), wheels(&sys, l, a)?, standard_outputs(&v)?))
    }
}

impl Constraint for CarbodyRms {
    fn name(&self) -> String {
        let what = car::OUTPUTS.get(self.output).copied().unwrap_or("response");
        format!("RMS {what}, FRA class {} at {} m/s", self.class.number(), self.speed)
    }
    fn unit(&self) -> String {
        car::OUTPUT_UNITS.get(self.output).copied().unwrap_or("").into()
    }
    fn limit(&self) -> f64 {
        self.limit
    }
    fn at_least(&self) -> bool {
        false
    }
    fn evaluate(&self, values: &[f64], vars: &[usize]) -> Result<(f64, Vec<f64>), AnalysisError> {
        let track = Generated::<car::Kernel>::new();
        let v = self.track_values(values);
        let (sys, wheels, outputs) = self.outputs(values)?;
        let outputs = vec![outputs[self.output].clone()];
        let mut tr = TrackResponse::new(&sys, wheels.clone(), outputs.clone());
        let rms = track::random_response(&mut tr, self.class, self.speed, &self.frequencies_hz)?.rms[0];
        // Variables the track model does not have (creep coefficients) do not move it.
        let mapped: Vec<Option<usize>> = vars.iter().map(|&k| track.param(&self.names[k]).ok()).collect();
        let present: Vec<usize> = mapped.iter().flatten().copied().collect();
        let grads = sensitivity::rms_gradient(&track, &v, (&wheels, &outputs), (self.class, self.speed, &self.frequencies_hz), &present)?;
        let mut it = grads.iter();
        let grad = mapped.iter().map(|m| if m.is_some() { it.next().map_or(0.0, |g| g[0]) } else { 0.0 }).collect();
        Ok((rms, grad))
    }
    fn with_limit(&self, limit: f64) -> Box<dyn Constraint + '_> {
        Box::new(CarbodyRms { limit, ..self.clone() })
    }
}
