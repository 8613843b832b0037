//! Harmonic linearisation of Coulomb friction (describing functions): the steady response
//! to u = A·sin ωt in one input, every friction element replaced by the viscous damper
//! that dissipates what it dissipates per cycle at its own relative amplitude X,
//! c_eq = 4F/(π ω X), solved self-consistently at each frequency.
//!
//! An element whose drive cannot overcome it sticks: it is a rigid connection
//! (Δ = 0, a Lagrange multiplier Λ in the equations), and it stays stuck while the
//! first harmonic of the force it must carry, |Λ|, is at most that of a slipping friction,
//! 4F/π. The stuck set and the slipping amplitudes are found together: Newton's method on
//! ln X (the residual ln|Δ(X)| − ln X, Jacobian by differences) for the slipping set,
//! then the stuck elements checked and released one at a time. For one mass on a spring
//! with friction the result is X = (F0/k)·sqrt(1 − (4F/(πF0))²)/|1 − r²| exactly.

use super::frf::{self, Response};
use super::{AnalysisError, Complex, Friction, Outputs, System};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// What one friction element does at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElementState {
    /// Slipping at relative amplitude `amplitude` (of Δ) with equivalent damping `damping`.
    Slipping {
        /// The amplitude of Δ, m or rad.
        amplitude: f64,
        /// c_eq = 4F/(π ω X), N·s/m or N·m·s/rad.
        damping: f64,
    },
    /// Stuck: Δ does not move; `force` is the amplitude of the force it carries (≤ 4F/π).
    Stuck {
        /// |Λ|, N or N·m.
        force: f64,
    },
}

/// The harmonically linearised response: H = X/A per row and frequency, and each friction
/// element's state at each frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicResponse {
    /// The response per unit of the drive's amplitude, as [`frf::response`] gives it.
    pub response: Response,
    /// The driven input.
    pub input: String,
    /// The drive's amplitude, in the input's unit.
    pub amplitude: f64,
    /// Each friction element's label.
    pub labels: Vec<String>,
    /// `states[f][e]`: element e at frequency f.
    pub states: Vec<Vec<ElementState>>,
}

/// Most stick/slip changes tried at one frequency, per element.
const MAX_SWITCHES_PER_ELEMENT: usize = 4;
/// Newton iterations on the slipping amplitudes.
const MAX_NEWTON: usize = 200;
/// Converged when every ln-amplitude residual is below this.
const TOLERANCE: f64 = 1e-13;

/// The describing-function response to `amplitude`·sin ωt in `input` at each frequency
/// (Hz, positive), for the named rows (coordinates or outputs). A model without friction
/// gives the linear FRF.
pub fn response(
    sys: &System,
    outs: &Outputs,
    fr: &Friction,
    input: &str,
    amplitude: f64,
    rows: &[String],
    freqs: Vec<f64>,
) -> Result<HarmonicResponse, AnalysisError> {
    if !(amplitude > 0.0 && amplitude.is_finite()) {
        return Err(AnalysisError::BadArgument(format!("the drive's amplitude must be positive and finite, got {amplitude}")));
    }
    if let Some(f) = freqs.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
        return Err(AnalysisError::BadArgument(format!(
            "a describing function needs positive, finite frequencies (friction has no first harmonic at rest), got {f} Hz"
        )));
    }
    crate::distinct("rows", rows)?;
    let col = sys.input(input)?;
    let resolved = frf::resolve_rows(sys, outs, rows)?;
    let mut h: Vec<Vec<Complex<f64>>> = vec![Vec::with_capacity(freqs.len()); resolved.len()];
    let mut states = Vec::with_capacity(freqs.len());
    for &f in &freqs {
        let omega = 2.0 * PI * f;
        let point = Balance::new(sys, fr, col, amplitude, omega).solve()?;
        for (a, r) in resolved.iter().enumerate() {
            h[a].push(frf::row_value(r, outs, omega, col, &|i| point.x[i] / amplitude));
        }
        states.push(point.states);
    }
    let pairs = frf::pairs(sys, outs, &resolved, &[col]);
    Ok(HarmonicResponse { response: Response { freqs, pairs, h }, input: input.to_string(), amplitude, labels: fr.labels.clone(), states })
}

/// The solution at one frequency.
struct Point {
    /// Coordinate amplitudes (complex: q = Re(X e^{jωt})).
    x: DVector<Complex<f64>>,
    states: Vec<ElementState>,
}

/// The harmonic balance at one frequency: Z(ω) and the drive, fixed; the elements' states vary.
struct Balance<'a> {
    fr: &'a Friction,
    omega: f64,
    n: usize,
    /// K − ω²M + jωC.
    z: DMatrix<Complex<f64>>,
    /// (B0 + jωB1)·A of the driven input.
    b: DVector<Complex<f64>>,
    /// ∂Δ/∂u·U of each element (the support's motion in Δ).
    support: Vec<f64>,
    /// 4F/π of each element: the first harmonic of a slipping friction force.
    harmonic_force: Vec<f64>,
}

/// The equations' solution for one choice of states: X and each stuck element's Λ.
struct Solved {
    x: DVector<Complex<f64>>,
    lambda: Vec<Complex<f64>>,
}

impl<'a> Balance<'a> {
    fn new(sys: &System, fr: &'a Friction, col: usize, amplitude: f64, omega: f64) -> Balance<'a> {
        let n = sys.n();
        let z = DMatrix::from_fn(n, n, |i, j| Complex::new(sys.k[(i, j)] - omega * omega * sys.m[(i, j)], omega * sys.c[(i, j)]));
        let b = DVector::from_fn(n, |i, _| Complex::new(sys.b0[(i, col)], omega * sys.b1[(i, col)]) * amplitude);
        let support = (0..fr.len()).map(|e| fr.du[(e, col)] * amplitude).collect();
        let harmonic_force = fr.magnitude.iter().map(|f| 4.0 * f / PI).collect();
        Balance { fr, omega, n, z, b, support, harmonic_force }
    }

    /// Δ of element e for coordinate amplitudes x.
    fn delta(&self, e: usize, x: &DVector<Complex<f64>>) -> Complex<f64> {
        (0..self.n).map(|i| x[i] * self.fr.dq[(e, i)]).sum::<Complex<f64>>() + self.support[e]
    }

    /// Solves the linear equations with the slipping elements' dampers `c[e]` (`None`: stuck).
    fn linear(&self, c: &[Option<f64>]) -> Result<Solved, AnalysisError> {
        let stuck: Vec<usize> = (0..c.len()).filter(|&e| c[e].is_none()).collect();
        let (n, ns) = (self.n, stuck.len());
        let mut a = DMatrix::<Complex<f64>>::zeros(n + ns, n + ns);
        a.view_mut((0, 0), (n, n)).copy_from(&self.z);
        let mut rhs = DVector::<Complex<f64>>::zeros(n + ns);
        rhs.rows_mut(0, n).copy_from(&self.b);
        let dq = &self.fr.dq;
        for (e, ce) in c.iter().enumerate() {
            let Some(ce) = *ce else { continue };
            // −c·(dq·q̇ + du·u̇)·dqᵀ: jωc·dqᵀdq on the left, −jωc·dqᵀ·(du·U) on the right.
            let jwc = Complex::new(0.0, self.omega * ce);
            for i in 0..n {
                for j in 0..n {
                    a[(i, j)] += jwc * (dq[(e, i)] * dq[(e, j)]);
                }
                rhs[i] -= jwc * (dq[(e, i)] * self.support[e]);
            }
        }
        for (r, &e) in stuck.iter().enumerate() {
            // Z X − dqᵀΛ = b and dq·X = −du·U.
            for i in 0..n {
                a[(i, n + r)] = Complex::new(-dq[(e, i)], 0.0);
                a[(n + r, i)] = Complex::new(dq[(e, i)], 0.0);
            }
            rhs[n + r] = Complex::new(-self.support[e], 0.0);
        }
        let hz = self.omega / (2.0 * PI);
        if a.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
            return Err(AnalysisError::Overflow(format!("the harmonically linearised Z(jω) at {hz:.6e} Hz")));
        }
        let sol = a.lu().solve(&rhs).ok_or(AnalysisError::Singular { frequency_hz: hz })?;
        if sol.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
            return Err(AnalysisError::Singular { frequency_hz: hz });
        }
        Ok(Solved { x: sol.rows(0, n).into_owned(), lambda: sol.rows(n, ns).iter().copied().collect() })
    }

    /// The dampers of amplitudes `ln_a` for the slipping elements (`None` where stuck).
    fn dampers(&self, slipping: &[bool], ln_a: &[f64]) -> Vec<Option<f64>> {
        (0..slipping.len())
            .map(|e| slipping[e].then(|| Friction::equivalent_damping(self.fr.magnitude[e], self.omega, ln_a[e].exp())))
            .collect()
    }

    /// ln|Δ_e| − ln a_e of every slipping element, and the solution there.
    fn residual(&self, slipping: &[bool], ln_a: &[f64]) -> Result<(Vec<f64>, Solved), AnalysisError> {
        let s = self.linear(&self.dampers(slipping, ln_a))?;
        let r = (0..slipping.len()).map(|e| if slipping[e] { self.delta(e, &s.x).norm().ln() - ln_a[e] } else { 0.0 }).collect();
        Ok((r, s))
    }

    /// The consistent stick/slip states and the response.
    fn solve(&self) -> Result<Point, AnalysisError> {
        let nf = self.fr.len();
        if nf == 0 {
            return Ok(Point { x: self.linear(&[])?.x, states: Vec::new() });
        }
        let mut slipping = self.initial_states();
        let mut ln_a = self.initial_amplitudes(&slipping);
        for _ in 0..MAX_SWITCHES_PER_ELEMENT * nf + 2 {
            let s = self.slip_amplitudes(&mut slipping, &mut ln_a)?;
            // A stuck element that must carry more than a slipping friction can, slips: the
            // one furthest beyond first, since releasing it changes the others' forces.
            let stuck: Vec<usize> = (0..nf).filter(|&e| !slipping[e]).collect();
            let excess = stuck
                .iter()
                .zip(&s.lambda)
                .map(|(&e, l)| (e, l.norm() / self.harmonic_force[e]))
                .filter(|(_, ratio)| *ratio > 1.0 + 1e-9)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match excess {
                Some((e, _)) => {
                    slipping[e] = true;
                    ln_a[e] = self.release_amplitude(e, &slipping, &ln_a);
                }
                None => return Ok(self.point(&slipping, &ln_a, s)),
            }
        }
        Err(AnalysisError::BadArgument(format!(
            "the describing function found no consistent stick/slip state of the {nf} friction element(s) at {:.6e} Hz",
            self.omega / (2.0 * PI)
        )))
    }

    /// Stuck where the rigid connection carries at most 4F/π (all elements stuck at once),
    /// slipping elsewhere; all slipping if the rigid system cannot be solved.
    fn initial_states(&self) -> Vec<bool> {
        let nf = self.fr.len();
        match self.linear(&vec![None; nf]) {
            Ok(s) => (0..nf).map(|e| s.lambda[e].norm() > self.harmonic_force[e]).collect(),
            Err(_) => vec![true; nf],
        }
    }

    /// ln of each slipping element's amplitude without friction in it (the largest it can
    /// be), or of a unit amplitude where that response is singular or zero.
    fn initial_amplitudes(&self, slipping: &[bool]) -> Vec<f64> {
        let free: Vec<Option<f64>> = slipping.iter().map(|&s| s.then_some(0.0)).collect();
        let x = self.linear(&free).ok().map(|s| s.x);
        (0..slipping.len())
            .map(|e| x.as_ref().map(|x| self.delta(e, x).norm()).filter(|a| *a > 0.0 && a.is_finite()).unwrap_or(1.0).ln())
            .collect()
    }

    /// A starting amplitude for an element just released: a thousandth of the largest
    /// slipping amplitude, or of its support's motion, or 1e-6.
    fn release_amplitude(&self, e: usize, slipping: &[bool], ln_a: &[f64]) -> f64 {
        let others = (0..slipping.len()).filter(|&k| k != e && slipping[k]).map(|k| ln_a[k].exp()).fold(0.0, f64::max);
        let scale = others.max(self.support[e].abs());
        (if scale > 0.0 { 1e-3 * scale } else { 1e-6 }).ln()
    }

    /// Newton's method on the slipping amplitudes; an element whose amplitude falls to
    /// nothing (its drive cannot overcome it) becomes stuck.
    fn slip_amplitudes(&self, slipping: &mut [bool], ln_a: &mut [f64]) -> Result<Solved, AnalysisError> {
        let nf = slipping.len();
        for _ in 0..MAX_NEWTON {
            let (r, s) = self.residual(slipping, ln_a)?;
            let active: Vec<usize> = (0..nf).filter(|&e| slipping[e]).collect();
            if active.iter().all(|&e| r[e].abs() < TOLERANCE) {
                return Ok(s);
            }
            let step = self.newton_step(slipping, ln_a, &r, &active)?;
            let norm = |r: &[f64]| active.iter().map(|&e| r[e] * r[e]).sum::<f64>();
            let (mut t, r0) = (1.0, norm(&r));
            loop {
                let trial: Vec<f64> = (0..nf).map(|e| ln_a[e] + t * step[e]).collect();
                match self.residual(slipping, &trial) {
                    Ok((rt, _)) if norm(&rt) < r0 || t < 1e-4 => {
                        ln_a.copy_from_slice(&trial);
                        break;
                    }
                    _ => t *= 0.5,
                }
            }
            // Amplitude gone to nothing next to the drive: the element sticks.
            let floor = self.amplitude_floor(&s);
            if let Some(e) = active.iter().copied().find(|&e| ln_a[e] < floor) {
                slipping[e] = false;
            }
        }
        Err(AnalysisError::BadArgument(format!(
            "the describing function did not converge at {:.6e} Hz ({MAX_NEWTON} Newton steps)",
            self.omega / (2.0 * PI)
        )))
    }

    /// ln of an amplitude that counts as none: 1e-14 of the response's size.
    fn amplitude_floor(&self, s: &Solved) -> f64 {
        let scale = s.x.iter().map(|v| v.norm()).fold(0.0, f64::max).max(self.support.iter().fold(0.0, |m, v| m.max(v.abs())));
        (1e-14 * scale.max(f64::MIN_POSITIVE)).ln()
    }

    /// The Newton step −J⁻¹r on the active amplitudes, J by forward differences.
    fn newton_step(&self, slipping: &[bool], ln_a: &[f64], r: &[f64], active: &[usize]) -> Result<Vec<f64>, AnalysisError> {
        let na = active.len();
        let mut j = DMatrix::<f64>::zeros(na, na);
        const H: f64 = 1e-7;
        for (c, &e) in active.iter().enumerate() {
            let mut moved = ln_a.to_vec();
            moved[e] += H;
            let (rm, _) = self.residual(slipping, &moved)?;
            for (row, &k) in active.iter().enumerate() {
                j[(row, c)] = (rm[k] - r[k]) / H;
            }
        }
        let rv = DVector::from_iterator(na, active.iter().map(|&e| -r[e]));
        let mut step = vec![0.0; slipping.len()];
        // A singular Jacobian: a fixed-point step (ln a ← ln|Δ|) instead.
        let d = j.lu().solve(&rv).filter(|d| d.iter().all(|v| v.is_finite())).unwrap_or_else(|| rv.map(|v| -v));
        for (c, &e) in active.iter().enumerate() {
            step[e] = d[c];
        }
        Ok(step)
    }

    fn point(&self, slipping: &[bool], ln_a: &[f64], s: Solved) -> Point {
        let mut stuck = s.lambda.iter();
        let states = (0..slipping.len())
            .map(|e| {
                if slipping[e] {
                    let amplitude = ln_a[e].exp();
                    ElementState::Slipping { amplitude, damping: Friction::equivalent_damping(self.fr.magnitude[e], self.omega, amplitude) }
                } else {
                    ElementState::Stuck { force: stuck.next().map_or(0.0, |l| l.norm()) }
                }
            })
            .collect();
        Point { x: s.x, states }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One mass m on a spring k with friction F to ground, a force F0·sin ωt.
    fn oscillator(m: f64, k: f64, f: f64) -> (System, Friction) {
        let d = |v: f64| DMatrix::from_element(1, 1, v);
        let sys = System {
            m: d(m),
            c: d(0.0),
            k: d(k),
            b0: d(1.0),
            b1: d(0.0),
            coords: vec!["x".into()],
            coord_units: vec!["m".into()],
            inputs: vec!["F".into()],
            input_units: vec!["N".into()],
        };
        let fr = Friction { labels: vec!["x".into()], magnitude: vec![f], dq: d(1.0), du: DMatrix::zeros(1, 1) };
        (sys, fr)
    }

    #[test]
    fn one_mass_matches_the_closed_form_and_sticks_below_the_threshold() {
        let (m, k, f, f0) = (2.0, 800.0, 30.0, 100.0);
        let (sys, fr) = oscillator(m, k, f);
        let wn = (k / m).sqrt();
        for r in [0.3, 0.7, 1.3, 2.5] {
            let hz = r * wn / (2.0 * PI);
            let h = response(&sys, &Outputs::default(), &fr, "F", f0, &["x".into()], vec![hz]).unwrap();
            let x = h.response.h[0][0].norm() * f0;
            let a = 4.0 * f / (PI * f0);
            let want = f0 / k * (1.0 - a * a).sqrt() / (1.0 - r * r).abs();
            assert!((x - want).abs() <= 1e-9 * want, "r = {r}: {x} vs {want}");
            assert!(matches!(h.states[0][0], ElementState::Slipping { amplitude, .. } if (amplitude - x).abs() <= 1e-9 * x));
        }
        // F0 ≤ 4F/π: the drive cannot overcome the friction's first harmonic.
        let hz = 0.7 * wn / (2.0 * PI);
        let h = response(&sys, &Outputs::default(), &fr, "F", 35.0, &["x".into()], vec![hz]).unwrap();
        assert_eq!(h.response.h[0][0], Complex::new(0.0, 0.0));
        assert!(matches!(h.states[0][0], ElementState::Stuck { force } if (force - 35.0).abs() < 1e-12));
    }

    #[test]
    fn bad_amplitudes_and_frequencies_are_named() {
        let (sys, fr) = oscillator(1.0, 1.0, 0.1);
        let o = Outputs::default();
        for (a, f) in [(0.0, 1.0), (f64::NAN, 1.0), (1.0, 0.0), (1.0, -2.0)] {
            let e = response(&sys, &o, &fr, "F", a, &["x".into()], vec![f]).unwrap_err();
            assert!(matches!(e, AnalysisError::BadArgument(_)), "{e}");
        }
    }
}
