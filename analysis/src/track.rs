//! Track input at speed: the vertical wheel inputs come from the left and right rail
//! profiles, each wheel delayed by its distance behind the leading axle, τ = s / V, so
//! each input column of B carries e^{−jωτ}.
//!
//! Two excitations: staggered rail joints (a periodic dip every rail length, the right
//! rail's joints half a rail length behind the left's: the classic rock-and-roll input),
//! and the FRA track-class irregularity spectra.

use super::frf::FrfWorkspace;
use super::{AnalysisError, Complex, Outputs, System};
use std::f64::consts::PI;

/// The rail under a wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rail {
    /// Odd-numbered wheels.
    Left,
    /// Even-numbered wheels.
    Right,
}

/// A vertical wheel input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheel {
    /// Its column in B.
    pub input: usize,
    /// Distance behind the leading axle, m.
    pub behind: f64,
    /// Its rail.
    pub rail: Rail,
}

/// One wheel: `INPUT@DISTANCE:RAIL`, e.g. `z3@a:left` — the input that is the rail height
/// under the wheel, its distance behind the leading axle (a sum of numbers in m and
/// parameter names, `l+a`), and its rail.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelSpec {
    /// The input.
    pub input: String,
    /// Terms of the distance behind the leading axle: numbers (m) and parameter names.
    pub behind: Vec<Term>,
    /// Left or right rail.
    pub rail: Rail,
}

/// A term of a wheel's distance.
#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    /// Metres.
    Metres(f64),
    /// A parameter's value, m.
    Param(String),
}

impl WheelSpec {
    /// Parses `INPUT@DISTANCE:RAIL` (a clap value parser).
    pub fn parse(s: &str) -> Result<WheelSpec, String> {
        let shape = || format!("`{s}`: write INPUT@DISTANCE:RAIL, e.g. z3@a:left or z5@l+a:right");
        let (input, rest) = s.split_once('@').ok_or_else(shape)?;
        let (dist, rail) = rest.rsplit_once(':').ok_or_else(shape)?;
        let rail = match rail.trim() {
            "left" => Rail::Left,
            "right" => Rail::Right,
            other => return Err(format!("`{s}`: the rail is left or right, not `{other}`")),
        };
        let behind = dist
            .split('+')
            .map(|t| match t.trim() {
                "" => Err(shape()),
                t if t.starts_with(|c: char| c.is_ascii_digit() || c == '.') => t
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .map(Term::Metres)
                    .ok_or_else(|| format!("`{s}`: `{t}` needs a finite number")),
                t => Ok(Term::Param(t.to_string())),
            })
            .collect::<Result<_, _>>()?;
        if input.trim().is_empty() {
            return Err(shape());
        }
        Ok(WheelSpec { input: input.trim().to_string(), behind, rail })
    }
}

/// The wheels of `sys` by their specs, at parameter values `values` of a model with
/// parameter names `names`; an unknown input or parameter, or a negative distance, is named.
pub fn wheels(specs: &[WheelSpec], sys: &System, names: &[String], values: &[f64]) -> Result<Vec<Wheel>, AnalysisError> {
    crate::distinct("wheels (their inputs)", &specs.iter().map(|w| w.input.as_str()).collect::<Vec<_>>())?;
    specs
        .iter()
        .map(|w| {
            let input = sys.input(&w.input)?;
            let behind = w
                .behind
                .iter()
                .map(|t| match t {
                    Term::Metres(x) => Ok(*x),
                    Term::Param(p) => names
                        .iter()
                        .position(|n| n == p)
                        .map(|i| values[i])
                        .ok_or_else(|| AnalysisError::UnknownName { kind: "parameter (in a wheel's distance)", name: p.clone() }),
                })
                .sum::<Result<f64, AnalysisError>>()?;
            if !(behind.is_finite() && behind >= 0.0) {
                return Err(AnalysisError::OutOfRange(format!(
                    "wheel `{}` is {behind} m behind the leading axle; distances are finite and not negative",
                    w.input
                )));
            }
            Ok(Wheel { input, behind, rail: w.rail })
        })
        .collect()
}

/// A response quantity: d^k/dt^k of a combination of coordinates and inputs,
/// e.g. a spring deflection `z_f + b/2·θ_f − (z1 + z3)/2` or a carbody acceleration.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Name used in tables and plots.
    pub name: String,
    /// Unit of the quantity (after differentiation), for tables.
    pub unit: String,
    /// `(coordinate, factor)`.
    pub q: Vec<(usize, f64)>,
    /// `(input, factor)`.
    pub u: Vec<(usize, f64)>,
    /// Time derivatives: 0 displacement, 1 velocity, 2 acceleration.
    pub derivative: u32,
}

impl Output {
    /// Row `k` of a model's `output` statements as a track output: a combination of
    /// coordinates and inputs (C_q, D), of rates (C_v) or of accelerations (C_a). A row
    /// that mixes orders, or inputs with rates, has no single derivative: a named error.
    pub fn from_model(outs: &Outputs, k: usize) -> Result<Output, AnalysisError> {
        let name = outs.names.get(k).cloned().ok_or_else(|| AnalysisError::Unsupported(format!("no output {k}")))?;
        let row = |m: &nalgebra::DMatrix<f64>| -> Vec<(usize, f64)> {
            (0..m.ncols()).filter(|&j| m[(k, j)] != 0.0).map(|j| (j, m[(k, j)])).collect()
        };
        let (q, v, a, u) = (row(&outs.cq), row(&outs.cv), row(&outs.ca), row(&outs.d));
        let orders: Vec<(u32, Vec<(usize, f64)>)> = [(0, q), (1, v), (2, a)].into_iter().filter(|(_, t)| !t.is_empty()).collect();
        match orders.as_slice() {
            [(derivative, q)] if u.is_empty() || *derivative == 0 => {
                Ok(Output { name, unit: outs.units[k].clone(), q: q.clone(), u, derivative: *derivative })
            }
            [] => Ok(Output { name, unit: outs.units[k].clone(), q: Vec::new(), u, derivative: 0 }),
            _ => Err(AnalysisError::Unsupported(format!(
                "output `{name}` mixes positions, rates and accelerations (or inputs with rates); a track response takes one derivative order per output"
            ))),
        }
    }

    /// Every row of a model's `output`s as track outputs ([`Output::from_model`]).
    pub fn all_from_model(outs: &Outputs) -> Result<Vec<Output>, AnalysisError> {
        (0..outs.names.len()).map(|k| Output::from_model(outs, k)).collect()
    }
}

/// Evaluates outputs against rail excitations, reusing one FRF workspace.
#[derive(Debug, Clone)]
pub struct TrackResponse {
    ws: FrfWorkspace,
    wheels: Vec<Wheel>,
    outputs: Vec<Output>,
    /// Rail amplitude × delay per wheel at the current frequency (reused, no allocation).
    drive: Vec<Complex<f64>>,
}

impl TrackResponse {
    /// A response evaluator for `outputs` of `sys` driven through `wheels`.
    pub fn new(sys: &System, wheels: Vec<Wheel>, outputs: Vec<Output>) -> TrackResponse {
        let cols: Vec<usize> = wheels.iter().map(|w| w.input).collect();
        let drive = vec![Complex::new(0.0, 0.0); wheels.len()];
        TrackResponse { ws: FrfWorkspace::for_inputs(sys, &cols), wheels, outputs, drive }
    }

    /// The outputs.
    pub fn outputs(&self) -> &[Output] {
        &self.outputs
    }

    /// Output amplitudes at ω for rail amplitudes `left`, `right` at the leading axle
    /// (each wheel sees its rail delayed by behind / `speed`). Writes into `out`.
    pub fn at(
        &mut self,
        omega: f64,
        speed: f64,
        left: Complex<f64>,
        right: Complex<f64>,
        out: &mut [Complex<f64>],
    ) -> Result<(), AnalysisError> {
        // Each wheel's excitation once per frequency, shared by every output.
        for (d, w) in self.drive.iter_mut().zip(&self.wheels) {
            *d = rail_at(w, omega, speed, left, right);
        }
        let h = self.ws.solve(omega)?;
        for (o, y) in self.outputs.iter().zip(out.iter_mut()) {
            *y = output_amplitude(o, &self.wheels, &self.drive, omega, |i, j| h.get(i, j), true);
        }
        Ok(())
    }
}

/// The rail amplitude a wheel sees at ω: its rail's, delayed by behind / `speed`.
fn rail_at(w: &Wheel, omega: f64, speed: f64, left: Complex<f64>, right: Complex<f64>) -> Complex<f64> {
    let rail = match w.rail {
        Rail::Left => left,
        Rail::Right => right,
    };
    rail * Complex::from_polar(1.0, -omega * w.behind / speed)
}

/// Each wheel's excitation at ω for rail amplitudes `left`, `right` at the leading axle.
pub fn wheel_drive(wheels: &[Wheel], omega: f64, speed: f64, left: Complex<f64>, right: Complex<f64>) -> Vec<Complex<f64>> {
    wheels.iter().map(|w| rail_at(w, omega, speed, left, right)).collect()
}

/// An output's amplitude at ω: the sum over wheels of drive times (the sum of
/// factor·H(coordinate, wheel), plus the output's direct input terms when `direct`),
/// times (jω)^derivative. `h(i, j)` is H of coordinate i per the j-th wheel's input.
pub fn output_amplitude(
    o: &Output,
    wheels: &[Wheel],
    drive: &[Complex<f64>],
    omega: f64,
    h: impl Fn(usize, usize) -> Complex<f64>,
    direct: bool,
) -> Complex<f64> {
    let mut sum = Complex::new(0.0, 0.0);
    for (j, (w, d)) in wheels.iter().zip(drive).enumerate() {
        if *d == Complex::new(0.0, 0.0) {
            continue;
        }
        let mut t: Complex<f64> = o.q.iter().map(|&(i, f)| h(i, j) * f).sum();
        if direct {
            t += o.u.iter().filter(|(k, _)| *k == w.input).map(|(_, f)| Complex::new(*f, 0.0)).sum::<Complex<f64>>();
        }
        sum += d * t;
    }
    sum * Complex::new(0.0, omega).powu(o.derivative)
}

/// Periodic joints with a smooth cosine dip on each rail.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailJoints {
    /// Rail length, m (39 ft = 11.887 m).
    pub rail_length: f64,
    /// Depth of the dip at each joint, m.
    pub depth: f64,
    /// Length of the dip, m.
    pub dip_length: f64,
    /// Right-rail joints half a rail length behind the left's (staggered) or opposite them.
    pub staggered: bool,
    /// Harmonics of the rail length kept.
    pub harmonics: usize,
}

impl RailJoints {
    /// 39-ft staggered joints, a 10 mm dip over 2 m (an assumed, moderately worn joint).
    pub fn staggered_39ft() -> RailJoints {
        RailJoints { rail_length: 39.0 * 0.3048, depth: 0.010, dip_length: 2.0, staggered: true, harmonics: 20 }
    }

    /// Complex Fourier coefficients c_n (n = 1…harmonics) of one rail's profile
    /// z(x) = Σ c_n e^{j2πnx/L} + c.c., with the dip z = −(depth/2)(1 + cos 2πx/d) at the joint.
    pub fn coefficients(&self) -> Vec<Complex<f64>> {
        let samples = 4096;
        let l = self.rail_length;
        let profile = |x: f64| {
            let x = if x > l / 2.0 { x - l } else { x };
            if x.abs() < self.dip_length / 2.0 { -0.5 * self.depth * (1.0 + (2.0 * PI * x / self.dip_length).cos()) } else { 0.0 }
        };
        (1..=self.harmonics)
            .map(|n| {
                let mut c = Complex::new(0.0, 0.0);
                for s in 0..samples {
                    let x = l * s as f64 / samples as f64;
                    c += Complex::from_polar(profile(x), -2.0 * PI * n as f64 * x / l);
                }
                c / samples as f64
            })
            .collect()
    }
}

/// RMS and peak (half peak-to-peak) of each output in the periodic steady state.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicResponse {
    /// Speed, m/s.
    pub speed: f64,
    /// RMS per output.
    pub rms: Vec<f64>,
    /// Largest |y(t)| per output over a period (mean removed).
    pub peak: Vec<f64>,
}

/// Steady response to rail joints passed at `speed` m/s.
pub fn joint_response(tr: &mut TrackResponse, joints: &RailJoints, speed: f64) -> Result<PeriodicResponse, AnalysisError> {
    joint_response_with(tr, joints, &joints.coefficients(), speed)
}

/// Steady responses over a range of speeds (the profile's harmonics computed once);
/// `progress(i)` is called after each speed.
pub fn speed_sweep(
    tr: &mut TrackResponse,
    joints: &RailJoints,
    speeds: &[f64],
    mut progress: impl FnMut(usize),
) -> Result<Vec<PeriodicResponse>, AnalysisError> {
    let coeffs = joints.coefficients();
    speeds
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let r = joint_response_with(tr, joints, &coeffs, v);
            progress(i);
            r
        })
        .collect()
}

/// [`joint_response`] with the profile's harmonics (`joints.coefficients()`) given.
pub fn joint_response_with(
    tr: &mut TrackResponse,
    joints: &RailJoints,
    coeffs: &[Complex<f64>],
    speed: f64,
) -> Result<PeriodicResponse, AnalysisError> {
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("speed must be positive, got {speed}")));
    }
    let no = tr.outputs.len();
    let mut amps = vec![vec![Complex::new(0.0, 0.0); no]; coeffs.len()];
    for (k, c) in coeffs.iter().enumerate() {
        let n = (k + 1) as f64;
        let omega = 2.0 * PI * n * speed / joints.rail_length;
        let right = if joints.staggered { *c * Complex::from_polar(1.0, -PI * n) } else { *c };
        tr.at(omega, speed, *c, right, &mut amps[k])?;
    }
    let rms = (0..no).map(|o| (amps.iter().map(|a| 2.0 * a[o].norm_sqr()).sum::<f64>()).sqrt()).collect();
    let samples = 256;
    let mut peak = vec![0.0f64; no];
    for sample in 0..samples {
        // e^{jkφ} by repeated multiplication: one sin/cos per sample, not per harmonic.
        let step = Complex::from_polar(1.0, 2.0 * PI * sample as f64 / samples as f64);
        for (o, pk) in peak.iter_mut().enumerate() {
            let mut rot = step;
            let mut y = 0.0;
            for a in &amps {
                y += 2.0 * (a[o] * rot).re;
                rot *= step;
            }
            *pk = pk.max(y.abs());
        }
    }
    Ok(PeriodicResponse { speed, rms, peak })
}

/// US track classes 1–6 of the FRA irregularity spectra.
///
/// Source: the FRA spectra as reproduced by Hamid & Yang and in Garg & Dukkipati,
/// *Dynamics of Railway Vehicle Systems* (1984): S_v(Ω) = k A_v Ω_c² / (Ω²(Ω² + Ω_c²)) for the
/// vertical profile and S_c(Ω) = 4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²)) for cross-level,
/// k = 0.25, Ω_c = 0.8245 rad/m, Ω_s = 0.4380 rad/m, A in cm²·rad/m. The class-5 and class-6
/// A_v agree with ../shared/DOMAIN.md; the other classes' values are the commonly quoted table
/// [U — check against the source before relying on them].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrackClass(u8);

impl TrackClass {
    /// Class 1 (worst) to 6 (best).
    pub fn new(class: u8) -> Result<TrackClass, AnalysisError> {
        if (1..=6).contains(&class) {
            Ok(TrackClass(class))
        } else {
            Err(AnalysisError::OutOfRange(format!("track class must be 1 to 6, got {class}")))
        }
    }

    /// The class number.
    pub fn number(self) -> u8 {
        self.0
    }

    /// A_v, cm²·rad/m.
    pub fn a_v(self) -> f64 {
        [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339][usize::from(self.0 - 1)]
    }

    /// A_a (alignment), cm²·rad/m.
    pub fn a_a(self) -> f64 {
        [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339][usize::from(self.0 - 1)]
    }
}

const K_FRA: f64 = 0.25;
const OMEGA_C: f64 = 0.8245;
const OMEGA_S: f64 = 0.4380;
const CM2: f64 = 1e-4;

/// Vertical profile PSD, m²/(rad/m), at spatial frequency Ω rad/m.
pub fn profile_psd(class: TrackClass, big_omega: f64) -> f64 {
    let w2 = big_omega * big_omega;
    CM2 * K_FRA * class.a_v() * OMEGA_C * OMEGA_C / (w2 * (w2 + OMEGA_C * OMEGA_C))
}

/// Cross-level PSD (left minus right rail height), m²/(rad/m).
pub fn crosslevel_psd(class: TrackClass, big_omega: f64) -> f64 {
    let w2 = big_omega * big_omega;
    CM2 * 4.0 * K_FRA * class.a_v() * OMEGA_C * OMEGA_C / ((w2 + OMEGA_C * OMEGA_C) * (w2 + OMEGA_S * OMEGA_S))
}

/// The vertical-profile and cross-level PSDs seen at `speed` at ω rad/s, m²/Hz:
/// S(ω) = S(Ω)/V at Ω = ω/V (m²/(rad/m) → m²/(rad/s)), times 2π (→ m²/Hz).
pub fn temporal_psd(class: TrackClass, omega: f64, speed: f64) -> (f64, f64) {
    let big = omega / speed;
    (profile_psd(class, big) / speed * 2.0 * PI, crosslevel_psd(class, big) / speed * 2.0 * PI)
}

/// One-sided response PSDs on a frequency grid, and RMS values.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomResponse {
    /// Frequencies, Hz.
    pub frequencies_hz: Vec<f64>,
    /// PSD per output and frequency, (unit)²/Hz.
    pub psd: Vec<Vec<f64>>,
    /// RMS per output over the grid.
    pub rms: Vec<f64>,
}

/// Response to a track class at `speed`: vertical profile common to both rails (mean
/// elevation) and cross-level (difference) as independent processes; temporal PSD
/// S(ω) = S(Ω)/V at ω = VΩ.
pub fn random_response(
    tr: &mut TrackResponse,
    class: TrackClass,
    speed: f64,
    frequencies_hz: &[f64],
) -> Result<RandomResponse, AnalysisError> {
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("speed must be positive, got {speed}")));
    }
    let no = tr.outputs.len();
    let (mut hv, mut hc) = (vec![Complex::new(0.0, 0.0); no], vec![Complex::new(0.0, 0.0); no]);
    let mut psd = vec![Vec::with_capacity(frequencies_hz.len()); no];
    for &f in frequencies_hz {
        let omega = 2.0 * PI * f;
        tr.at(omega, speed, Complex::new(1.0, 0.0), Complex::new(1.0, 0.0), &mut hv)?;
        tr.at(omega, speed, Complex::new(0.5, 0.0), Complex::new(-0.5, 0.0), &mut hc)?;
        let (sv, sc) = temporal_psd(class, omega, speed);
        for o in 0..no {
            psd[o].push(hv[o].norm_sqr() * sv + hc[o].norm_sqr() * sc);
        }
    }
    let rms = psd.iter().map(|s| rms_of_psd(frequencies_hz, s)).collect::<Vec<f64>>();
    if psd.iter().flatten().chain(&rms).any(|x| !x.is_finite()) {
        return Err(AnalysisError::NotFinite(format!(
            "the response at {speed:e} m/s is not finite (the track spectrum or the response overflowed): choose a physical speed"
        )));
    }
    Ok(RandomResponse { frequencies_hz: frequencies_hz.to_vec(), psd, rms })
}

/// The RMS of a one-sided PSD on a frequency grid: the square root of its area by trapezoids.
pub fn rms_of_psd(frequencies_hz: &[f64], psd: &[f64]) -> f64 {
    frequencies_hz.windows(2).zip(psd.windows(2)).map(|(f, p)| 0.5 * (p[0] + p[1]) * (f[1] - f[0])).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Two coordinates, one input; rows: a deflection with its input, a rate, an
    /// acceleration, and one that mixes a position with a rate.
    fn outputs() -> Outputs {
        let m = |rows: &[[f64; 2]]| DMatrix::from_row_slice(rows.len(), 2, rows.as_flattened());
        Outputs {
            names: ["defl", "vel", "acc", "mixed"].map(String::from).to_vec(),
            units: ["m", "m/s", "m/s^2", "m"].map(String::from).to_vec(),
            cq: m(&[[1.0, -1.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]),
            cv: m(&[[0.0, 0.0], [0.0, 2.0], [0.0, 0.0], [0.0, 1.0]]),
            ca: m(&[[0.0, 0.0], [0.0, 0.0], [0.5, 0.5], [0.0, 0.0]]),
            d: DMatrix::from_row_slice(4, 1, &[-1.0, 0.0, 0.0, 0.0]),
        }
    }

    #[test]
    fn model_outputs_become_track_outputs_of_one_derivative_order() {
        let o = outputs();
        let defl = Output::from_model(&o, 0).unwrap();
        assert_eq!((defl.q.clone(), defl.u.clone(), defl.derivative), (vec![(0, 1.0), (1, -1.0)], vec![(0, -1.0)], 0));
        let vel = Output::from_model(&o, 1).unwrap();
        assert_eq!((vel.q.clone(), vel.derivative, vel.unit.as_str()), (vec![(1, 2.0)], 1, "m/s"));
        let acc = Output::from_model(&o, 2).unwrap();
        assert_eq!((acc.q.clone(), acc.derivative), (vec![(0, 0.5), (1, 0.5)], 2));
        let e = Output::from_model(&o, 3).unwrap_err();
        assert!(format!("{e:?}").contains("mixes positions, rates and accelerations"), "{e:?}");
        assert!(Output::from_model(&o, 4).is_err());
        assert!(Output::all_from_model(&o).is_err());
    }
}

#[cfg(test)]
mod wheel_specs {
    use super::{Rail, Term, WheelSpec};

    #[test]
    fn wheel_specs_parse_and_refuse_by_name() {
        let w = WheelSpec::parse("z7@l+a:left").unwrap();
        assert_eq!(w, WheelSpec { input: "z7".into(), behind: vec![Term::Param("l".into()), Term::Param("a".into())], rail: Rail::Left });
        assert_eq!(WheelSpec::parse("z1@0:right").unwrap().behind, vec![Term::Metres(0.0)]);
        assert_eq!(WheelSpec::parse("z1@2.5+a:right").unwrap().behind, vec![Term::Metres(2.5), Term::Param("a".into())]);
        assert!(WheelSpec::parse("z1@0:up").unwrap_err().contains("left or right"));
        assert!(WheelSpec::parse("z1:left").unwrap_err().contains("INPUT@DISTANCE:RAIL"));
        assert!(WheelSpec::parse("z1@1e999:left").unwrap_err().contains("finite"));
        assert!(WheelSpec::parse("@0:left").is_err());
    }
}
