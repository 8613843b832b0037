//! What the 13-DOF freight car adds to the generic analysis (`analysis` knows no
//! particular model): which inputs are its wheels and where they run, and the names of
//! its modes.

use analysis::track::{self, Output, Wheel, WheelSpec};
use analysis::{AnalysisError, Complex, Generated, Parametric, System, modes};
use kernels::generated::freight_car_13dof as car;
use nalgebra::DVector;

/// The eight wheels z1…z8 of the freight car (NOMENCLATURE), as `--wheels` takes them:
/// 1-2 leading wheelset of the fore truck, 3-4 a behind it, 5-6 ℓ behind, 7-8 ℓ + a behind;
/// odd numbers on the left. The one statement of the car's wheel layout: the tool's
/// default and [`wheels`] both read it.
pub const WHEELS: &str = "z1@0:left,z2@0:right,z3@a:left,z4@a:right,z5@l:left,z6@l:right,z7@l+a:left,z8@l+a:right";

/// The wheels of [`WHEELS`] for wheelbase `a` and truck centre distance `l`.
pub fn wheels(sys: &System, l: f64, a: f64) -> Result<Vec<Wheel>, AnalysisError> {
    let specs: Vec<WheelSpec> = WHEELS.split(',').map(WheelSpec::parse).collect::<Result<_, _>>().map_err(AnalysisError::OutOfRange)?;
    track::wheels(&specs, sys, &["l".to_string(), "a".to_string()], &[l, a])
}

/// [`wheels`] at a parameter set of the car (`l` and `a` read by name): the layout an RMS
/// constraint of the optimiser takes.
pub fn wheel_layout(sys: &System, values: &[f64]) -> Result<Vec<Wheel>, AnalysisError> {
    let m = Generated::<car::Kernel>::new();
    let (l, a) = (values[m.param("l")?], values[m.param("a")?]);
    wheels(sys, l, a)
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
