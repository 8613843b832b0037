//! The 13-DOF freight car's geometry as the analysis needs it: which inputs are its wheels
//! and where they run. (The generic analysis, `eom_analysis`, knows no particular model.)

use eom_analysis::track::{Rail, Wheel};
use eom_analysis::{AnalysisError, System};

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
