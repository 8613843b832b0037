//! What the 13-DOF freight car adds to the generic analysis (`eom_analysis` knows no
//! particular model): which inputs are its wheels and where they run, and the names of
//! its modes.

use eom_analysis::track::{Rail, Wheel};
use eom_analysis::{AnalysisError, Complex, System, modes};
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
