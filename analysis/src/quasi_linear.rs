//! Stability of a model with friction, harmonically linearised at a stated amplitude: the
//! report's "quasi-linear" analysis ("non-linear frictional damping approximated by
//! frequency and amplitude dependent coefficients").
//!
//! An oscillation q = Re(φ·e^{λt}), λ = σ + jω, whose reference combination r·q has
//! amplitude A moves each friction element's Δ with amplitude X_e = A·|∂Δ_e/∂q·φ| / |r·φ|;
//! the element becomes the viscous damper c_e = 4F_e/(π ω X_e) (its describing function),
//! and the mode is that of the damped system. The mode and its dampers are solved together
//! as one balance, (λ²M + λ(C + Σ c_e g_e g_eᵀ) + K)φ = 0 with r·φ = A, by Newton's method
//! with its exact Jacobian (`Balance`): each oscillatory mode of the system without
//! friction that moves the reference is followed from zero friction to the full
//! magnitudes by pseudo-arclength continuation (which passes folds), and the modes found
//! at one speed are followed to the next. The growth rate at (V, A) is the largest σ of
//! the consistent modes; where it is positive the oscillation of amplitude A grows, where
//! negative it decays; its zeros are the speeds of the limit cycles of amplitude A. An
//! element's damper saturates at a lock of `LOCK`·|λ|·m_e (rigid to about 1/LOCK); a
//! mode that cannot be followed is reported, not dropped.
//!
//! An amplitude-dependent parameter of a coordinate other than the reference (each
//! truck's conicity of its own lateral amplitude, say) is solved in the balance the same
//! way ([`QuasiLinear::with_laws`]): at its coordinate's amplitude in the mode,
//! X = A·|w·φ|/|r·φ|, it takes its table's value p(X), the matrices being affine in it
//! (their exact derivative ∂/∂p from the kernel, checked constant over the table).

use super::amplitude::AmplitudeLaw;
use super::bands::ScanSpec;
use super::stability::SpeedFamily;
use super::{AnalysisError, Complex, Friction, Parametric, System, modes};
use nalgebra::{DMatrix, DVector};

/// A mode that moves its reference less than this, relative to its largest component,
/// does not oscillate "at an amplitude of the reference" and is left out.
const REFERENCE_SHARE: f64 = 1e-6;
/// Consistent modes closer than this (relative to |λ|) are one mode found from two seeds.
const SAME_ROOT: f64 = 1e-6;

/// A mode of the harmonically linearised system, consistent with its own dampers.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiMode {
    /// Its eigenvalue, Im λ > 0.
    pub eigenvalue: Complex<f64>,
    /// Coordinate shape, scaled so that the reference's amplitude is the stated one.
    pub shape: DVector<Complex<f64>>,
    /// Each friction element's equivalent damper.
    pub damping: Vec<f64>,
    /// Each element's relative amplitude X_e in this mode, m or rad.
    pub amplitude: Vec<f64>,
    /// Each element locked (its describing damper beyond the lock).
    pub locked: Vec<bool>,
    /// Each element's lock: its damper is c_f/(1 + (c_f/lock)⁴)^¼, c_f = 4F/(πωX).
    pub lock: Vec<f64>,
    /// Each law solved in the balance ([`QuasiLinear::with_laws`]): its parameter's value
    /// in this mode.
    pub laws: Vec<f64>,
}

impl QuasiMode {
    /// Its frequency Im λ / 2π, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.eigenvalue.im / (2.0 * std::f64::consts::PI)
    }
}

/// Where an analysis linearises friction: at `amplitude` of the combination `reference·q`.
#[derive(Debug, Clone, PartialEq)]
pub struct AtAmplitude {
    /// One weight per coordinate.
    pub reference: DVector<f64>,
    /// m or rad, > 0.
    pub amplitude: f64,
}

/// The reference combination of one coordinate: weight 1 on coordinate `k` of `n`.
pub fn one_coordinate(n: usize, k: usize) -> DVector<f64> {
    DVector::from_fn(n, |i, _| if i == k { 1.0 } else { 0.0 })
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
        if !(amplitude > 0.0 && amplitude.is_finite()) {
            return Err(AnalysisError::OutOfRange(format!("the amplitude must be finite and > 0, got {amplitude}")));
        }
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

/// An element locks at the damper c = LOCK·|λ|·m_e (m_e its effective mass): the
/// time constant m_e/c of its relative motion is 1/LOCK of the mode's 1/|λ|, so that
/// it is rigid to about 1/LOCK, while the balance stays well conditioned for Newton's
/// method (a lock of 1 µs, as the statistical linearisation's, is not: its knee in the
/// damper is too sharp to converge on).
const LOCK: f64 = 1e4;

/// A describing damper `cf` saturated smoothly at the lock `l`: c = c_f/(1 + (c_f/l)⁴)^¼
/// (within (c_f/l)⁴/4 of c_f below the lock, l at most; a hard min(c_f, l) would leave
/// Newton's method a kink where an element locks), and dc/dc_f.
fn saturated(cf: f64, l: f64) -> (f64, f64) {
    if !cf.is_finite() {
        return (l, 0.0);
    }
    let r4 = (cf / l).powi(4);
    (cf * (1.0 + r4).powf(-0.25), (1.0 + r4).powf(-1.25))
}

/// A root whose Im λ falls below this fraction of its seed's |λ| has stopped oscillating.
const LOST_OSCILLATION: f64 = 1e-6;
/// The smallest arclength step of the continuation.
const MIN_STEP: f64 = 1e-7;
/// The most arclength steps.
const MAX_STEPS: usize = 20_000;
/// Newton iterations per continuation step.
const NEWTON_STEPS: usize = 30;
/// The balance is solved when its residual is this small against its terms …
const CONVERGED: f64 = 1e-13;
/// … or when Newton steps stop lowering a residual this small (rounding level where an
/// element sits at its lock, the kink of c = min(4F/(πωX), lock)).
const ROUNDING: f64 = 1e-9;

/// The state (φ, λ) as 2N + 2 reals: Re φ, Im φ, σ, ω.
fn pack(shape: &DVector<Complex<f64>>, lam: Complex<f64>) -> DVector<f64> {
    let n = shape.len();
    DVector::from_fn(2 * n + 2, |i, _| match i {
        i if i < n => shape[i].re,
        i if i < 2 * n => shape[i - n].im,
        i if i == 2 * n => lam.re,
        _ => lam.im,
    })
}

fn unpack(z: &DVector<f64>) -> (DVector<Complex<f64>>, Complex<f64>) {
    let n = (z.len() - 2) / 2;
    (DVector::from_fn(n, |i, _| Complex::new(z[i], z[n + i])), Complex::new(z[2 * n], z[2 * n + 1]))
}

/// Σ w_i·x_i of real weights and a complex vector.
fn along(w: &DVector<f64>, x: &DVector<Complex<f64>>) -> Complex<f64> {
    w.iter().zip(x.iter()).map(|(a, b)| b * *a).sum()
}

/// A law in the balance: its parameter is p0 + s·(p(X) − p0) at continuation scale s,
/// X = A·|w·φ|/|r·φ| its coordinate's amplitude in the state, p0 its value where the
/// matrices were assembled; they change by (p − p0)·(λ²M' + λC' + K').
#[derive(Debug, Clone)]
struct LawTerm {
    law: AmplitudeLaw,
    /// One weight on the law's coordinate.
    w: DVector<f64>,
    base: f64,
    /// ∂M/∂p, ∂C/∂p, ∂K/∂p.
    dm: DMatrix<Complex<f64>>,
    dc: DMatrix<Complex<f64>>,
    dk: DMatrix<Complex<f64>>,
}

impl LawTerm {
    /// (λ²M' + λC' + K').
    fn z(&self, lam: Complex<f64>) -> DMatrix<Complex<f64>> {
        &self.dm * (lam * lam) + &self.dc * lam + &self.dk
    }
}

/// Relative change of ∂(M, C, K)/∂p over a law's table within which the matrices count
/// as affine in p.
const AFFINE: f64 = 1e-9;

/// Each of `laws` as a term of the balance at `values`: the matrices' exact derivative in
/// its parameter, which must be the same at the table's smallest and largest value (the
/// balance adds (p − p0)·derivative).
fn law_terms(model: &dyn Parametric, values: &[f64], laws: &[AmplitudeLaw]) -> Result<Vec<LawTerm>, AnalysisError> {
    let cx = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    laws.iter()
        .map(|law| {
            let at = |p: f64| {
                let mut v = values.to_vec();
                v[law.param] = p;
                model.derivative_unchecked(&v, law.param)
            };
            let lo = law.points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = law.points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let (d, d_lo, d_hi) = (at(values[law.param]), at(lo), at(hi));
            let size = d.m.norm() + d.c.norm() + d.k.norm();
            let change = (&d_hi.m - &d_lo.m).norm() + (&d_hi.c - &d_lo.c).norm() + (&d_hi.k - &d_lo.k).norm();
            if !(size.is_finite() && change <= AFFINE * size) {
                return Err(AnalysisError::Unsupported(format!(
                    "`{}` (a law of `{}`) is solved in the balance only where the matrices are affine in it, and they are not \
                     (or not finite) over its table: give the amplitudes of `{}` (--of {})",
                    law.name, law.of, law.of, law.of
                )));
            }
            Ok(LawTerm {
                law: law.clone(),
                w: one_coordinate(d.m.nrows(), law.coord),
                base: values[law.param],
                dm: cx(&d.m),
                dc: cx(&d.c),
                dk: cx(&d.k),
            })
        })
        .collect()
}

/// The harmonic balance of a free oscillation at one speed with friction dampers at the
/// state's own amplitudes.
struct Balance<'s> {
    /// M, C, K as complex matrices.
    m: DMatrix<Complex<f64>>,
    c: DMatrix<Complex<f64>>,
    k: DMatrix<Complex<f64>>,
    /// ∂Δ_e/∂q of each element.
    g: Vec<DVector<f64>>,
    /// 4F/π of each element (zero for one that does nothing here).
    force: Vec<f64>,
    /// The damper that locks each element ([`LOCK`] times the mode's rate |λ| and its effective mass).
    lock: Vec<f64>,
    reference: &'s DVector<f64>,
    amplitude: f64,
    /// The laws solved in the balance.
    laws: Vec<LawTerm>,
}

impl<'s> Balance<'s> {
    fn new(
        sys: &System,
        fr: &Friction,
        reference: &'s DVector<f64>,
        amplitude: f64,
        rate: f64,
        laws: Vec<LawTerm>,
    ) -> Result<Balance<'s>, AnalysisError> {
        let acting = fr.acting();
        let lock: Vec<f64> = fr.effective_masses(sys).iter().map(|m| LOCK * rate * m).collect();
        if (0..fr.len()).any(|e| acting[e] && !(lock[e].is_finite() && lock[e] > 0.0)) {
            return Err(AnalysisError::NotFinite("a friction element's effective mass is not finite: check M".into()));
        }
        let force = (0..fr.len()).map(|e| if acting[e] { 4.0 * fr.magnitude[e] / std::f64::consts::PI } else { 0.0 }).collect();
        let cx = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
        Ok(Balance {
            m: cx(&sys.m),
            c: cx(&sys.c),
            k: cx(&sys.k),
            g: (0..fr.len()).map(|e| fr.dq.row(e).transpose()).collect(),
            force,
            lock,
            reference,
            amplitude,
            laws,
        })
    }

    /// Each law's coordinate amplitude X = A·|w·φ|/|r·φ| in `shape`.
    fn law_amplitudes(&self, shape: &DVector<Complex<f64>>) -> Vec<f64> {
        let at_reference = along(self.reference, shape).norm();
        self.laws.iter().map(|t| self.amplitude * along(&t.w, shape).norm() / at_reference).collect()
    }

    /// Each law's p − p0 at continuation scale `scale`.
    fn law_shifts(&self, shape: &DVector<Complex<f64>>, scale: f64) -> Vec<f64> {
        self.laws.iter().zip(self.law_amplitudes(shape)).map(|(t, x)| scale * (t.law.value(x) - t.base)).collect()
    }

    /// The mode of a solved state at full friction.
    fn mode(&self, z: &DVector<f64>) -> QuasiMode {
        let (shape, root) = unpack(z);
        let damping = self.dampers(&shape, root, 1.0);
        let amplitude = self.amplitudes(&shape);
        let locked = self.describing(&shape, root, 1.0).iter().zip(&self.lock).map(|(cf, l)| *cf >= *l).collect();
        let laws = self.laws.iter().zip(self.law_shifts(&shape, 1.0)).map(|(t, d)| t.base + d).collect();
        QuasiMode { eigenvalue: root, shape, damping, amplitude, locked, lock: self.lock.clone(), laws }
    }

    /// Follows the consistent state from `start` (the seed's mode at friction scale 0) to
    /// scale 1 by pseudo-arclength continuation in (φ, λ, scale), which passes the folds
    /// where the state turns back in scale; Ok(None) if it stops oscillating or returns to
    /// scale 0 (no consistent state of this mode with the friction), Err if it cannot be
    /// followed. `root` scales λ in the arclength.
    fn follow(&self, start: DVector<f64>, root: f64) -> Result<Option<DVector<f64>>, String> {
        let nz = start.len();
        let big = start.rows(0, nz - 2).amax();
        let d = DVector::from_fn(nz + 1, |i, _| match i {
            i if i < nz - 2 => big,
            i if i < nz => root,
            _ => 1.0,
        });
        let mut y = start.clone().insert_row(nz, 0.0);
        let mut t = DVector::from_fn(nz + 1, |i, _| if i == nz { 1.0 } else { 0.0 });
        let mut h = 0.1;
        for _ in 0..MAX_STEPS {
            t = self.tangent(&y, &t, &d).ok_or("the continuation's tangent is singular")?;
            let predicted = &y + d.component_mul(&t) * h;
            let corrected = self.correct(&predicted, &t, &d);
            let Some((next, iterations)) = corrected else {
                h *= 0.5;
                if h < MIN_STEP {
                    return Err(format!("Newton's method failed at {:.3}% of the friction magnitudes", 100.0 * y[nz]));
                }
                continue;
            };
            if next[nz] >= 1.0 {
                // Land on scale 1 from the chord's crossing.
                let f = (1.0 - y[nz]) / (next[nz] - y[nz]);
                let guess = (&y + (&next - &y) * f).rows(0, nz).into_owned();
                if let Some((z, _)) = self.newton(&guess, 1.0) {
                    return Ok(Some(z));
                }
                h *= 0.5;
                continue;
            }
            let (_, lam) = unpack(&next.rows(0, nz).into_owned());
            if next[nz] <= 0.0 || lam.im <= LOST_OSCILLATION * root {
                return Ok(None);
            }
            y = next;
            if iterations <= 3 {
                h = (h * 1.5).min(0.5);
            }
        }
        Err(format!("{MAX_STEPS} continuation steps did not reach the friction magnitudes"))
    }

    /// The residual's Jacobian in (φ, λ, scale), columns scaled by `d`.
    fn extended_jacobian(&self, y: &DVector<f64>, d: &DVector<f64>) -> DMatrix<f64> {
        let nz = y.len() - 1;
        let (z, scale) = (y.rows(0, nz).into_owned(), y[nz]);
        let mut j = self.jacobian(&z, scale).insert_column(nz, 0.0);
        j.set_column(nz, &self.by_scale(&z, scale));
        for c in 0..=nz {
            j.column_mut(c).scale_mut(d[c]);
        }
        j
    }

    /// The unit tangent of the branch at `y` (scaled by `d`) on the side of `previous`.
    fn tangent(&self, y: &DVector<f64>, previous: &DVector<f64>, d: &DVector<f64>) -> Option<DVector<f64>> {
        let n = y.len();
        let a = self.extended_jacobian(y, d).insert_row(n - 1, 0.0);
        let mut a = a;
        a.set_row(n - 1, &previous.transpose());
        let mut rhs = DVector::zeros(n);
        rhs[n - 1] = 1.0;
        let t = a.lu().solve(&rhs)?;
        let norm = t.norm();
        (norm.is_finite() && norm > 0.0).then(|| t / norm)
    }

    /// Newton's method on the residual and the arclength condition t·(ŷ − ŷ_predicted) = 0,
    /// each step halved until it lowers the residual.
    fn correct(&self, predicted: &DVector<f64>, t: &DVector<f64>, d: &DVector<f64>) -> Option<(DVector<f64>, usize)> {
        let n = predicted.len();
        let size = |y: &DVector<f64>| -> (DVector<f64>, f64) {
            let z = y.rows(0, n - 1).into_owned();
            let r = self.residual(&z, y[n - 1]);
            let arc = t.dot(&(y - predicted).component_div(d));
            let m = self.merit(&z, &r, y[n - 1]).max(arc.abs());
            (r.insert_row(n - 1, arc), m)
        };
        let mut y = predicted.clone();
        let (mut g, mut m) = size(&y);
        for it in 1..=NEWTON_STEPS {
            if m <= CONVERGED {
                return Some((y, it));
            }
            let mut a = self.extended_jacobian(&y, d).insert_row(n - 1, 0.0);
            a.set_row(n - 1, &t.transpose());
            let step = self.step(&y.rows(0, n - 1).into_owned(), y[n - 1], a, &g)?.component_mul(d);
            let mut f = 1.0;
            loop {
                let trial = &y + &step * f;
                let (gt, mt) = size(&trial);
                if mt < m {
                    (y, g, m) = (trial, gt, mt);
                    break;
                }
                f *= 0.5;
                if f < 1e-4 {
                    return (m <= ROUNDING).then_some((y, it));
                }
            }
        }
        (m <= ROUNDING).then_some((y, NEWTON_STEPS))
    }

    /// ∂(residual)/∂scale: each free damper is proportional to the scale.
    fn by_scale(&self, z: &DVector<f64>, scale: f64) -> DVector<f64> {
        let (shape, lam) = unpack(z);
        let n = shape.len();
        let x = self.amplitudes(&shape);
        let cf = self.describing(&shape, lam, scale);
        let mut d = DVector::<Complex<f64>>::zeros(n);
        for e in 0..self.g.len() {
            if self.force[e] > 0.0 && cf[e].is_finite() && lam.im > 0.0 && x[e] > 0.0 {
                let rate = saturated(cf[e], self.lock[e]).1 * self.force[e] / (lam.im * x[e]);
                let push = along(&self.g[e], &shape) * lam * rate;
                for (i, gi) in self.g[e].iter().enumerate() {
                    d[i] += push * *gi;
                }
            }
        }
        for (t, x) in self.laws.iter().zip(self.law_amplitudes(&shape)) {
            d += t.z(lam) * &shape * Complex::new(t.law.value(x) - t.base, 0.0);
        }
        DVector::from_fn(2 * n + 2, |i, _| match i {
            i if i < n => d[i].re,
            i if i < 2 * n => d[i - n].im,
            _ => 0.0,
        })
    }

    /// Each element's relative amplitude X_e = A·|g_e·φ| / |r·φ|.
    fn amplitudes(&self, shape: &DVector<Complex<f64>>) -> Vec<f64> {
        let at_reference = along(self.reference, shape).norm();
        self.g.iter().map(|g| self.amplitude * along(g, shape).norm() / at_reference).collect()
    }

    /// Each element's describing damper c_f = `scale`·4F/(π ω X) (infinite where X or ω
    /// is zero; zero for an element that does nothing).
    fn describing(&self, shape: &DVector<Complex<f64>>, lam: Complex<f64>, scale: f64) -> Vec<f64> {
        let x = self.amplitudes(shape);
        (0..self.g.len())
            .map(|e| match self.force[e] * scale {
                0.0 => 0.0,
                p if lam.im > 0.0 && x[e] > 0.0 => p / (lam.im * x[e]),
                _ => f64::INFINITY,
            })
            .collect()
    }

    /// Each element's damper at friction scale `scale`: its describing damper saturated at
    /// its lock ([`saturated`]).
    fn dampers(&self, shape: &DVector<Complex<f64>>, lam: Complex<f64>, scale: f64) -> Vec<f64> {
        self.describing(shape, lam, scale).iter().zip(&self.lock).map(|(cf, l)| saturated(*cf, *l).0).collect()
    }

    /// The balance's residual: Re and Im of Z(λ)φ, then r·φ − A.
    fn residual(&self, z: &DVector<f64>, scale: f64) -> DVector<f64> {
        let (shape, lam) = unpack(z);
        let n = shape.len();
        let c = self.dampers(&shape, lam, scale);
        let mut zphi = &self.m * &shape * (lam * lam) + &self.c * &shape * lam + &self.k * &shape;
        for (g, ce) in self.g.iter().zip(&c) {
            if *ce != 0.0 {
                let push = along(g, &shape) * lam * *ce;
                for (i, gi) in g.iter().enumerate() {
                    zphi[i] += push * *gi;
                }
            }
        }
        for (t, shift) in self.laws.iter().zip(self.law_shifts(&shape, scale)) {
            zphi += t.z(lam) * &shape * Complex::new(shift, 0.0);
        }
        let at_reference = along(self.reference, &shape);
        DVector::from_fn(2 * n + 2, |i, _| match i {
            i if i < n => zphi[i].re,
            i if i < 2 * n => zphi[i - n].im,
            i if i == 2 * n => at_reference.re - self.amplitude,
            _ => at_reference.im,
        })
    }

    /// ∂(residual)/∂z: column by column, the balance's change along each real direction
    /// of (φ, λ); an element's damper changes with its amplitude and the frequency unless
    /// it is locked (or does nothing).
    fn jacobian(&self, z: &DVector<f64>, scale: f64) -> DMatrix<f64> {
        let (shape, lam) = unpack(z);
        let n = shape.len();
        let c = self.dampers(&shape, lam, scale);
        let rho = along(self.reference, &shape);
        let u: Vec<Complex<f64>> = self.g.iter().map(|g| along(g, &shape)).collect();
        let cf = self.describing(&shape, lam, scale);
        let slope: Vec<f64> = cf.iter().zip(&self.lock).map(|(f, l)| saturated(*f, *l).1).collect();
        let free: Vec<bool> = (0..c.len()).map(|e| cf[e] > 0.0 && cf[e].is_finite() && u[e].norm() > 0.0).collect();
        let shifts = self.law_shifts(&shape, scale);
        let mut z0 = &self.m * (lam * lam) + &self.c * lam + &self.k;
        // ∂R/∂λ at fixed dampers and laws: (2λM + C + Σ c g gᵀ)φ, each law's (p − p0)(2λM' + C')φ.
        let mut by_lam = &self.m * &shape * (lam * 2.0) + &self.c * &shape;
        // Each law: its (λ²M' + λC' + K')φ, its u = w·φ and ∂p/∂X.
        let mut law_push = Vec::with_capacity(self.laws.len());
        for ((t, shift), x) in self.laws.iter().zip(&shifts).zip(self.law_amplitudes(&shape)) {
            let zl = t.z(lam);
            by_lam += (&t.dm * &shape * (lam * 2.0) + &t.dc * &shape) * Complex::new(*shift, 0.0);
            law_push.push((&zl * &shape, along(&t.w, &shape), scale * t.law.slope(x) * x));
            z0 += zl * Complex::new(*shift, 0.0);
        }
        for e in 0..c.len() {
            for (i, gi) in self.g[e].iter().enumerate() {
                by_lam[i] += u[e] * (c[e] * gi);
            }
        }
        let mut jac = DMatrix::zeros(2 * n + 2, 2 * n + 2);
        for j in 0..2 * n + 2 {
            // The direction: δφ = e_i or j·e_i, or δλ = 1 or j.
            let (i, unit) = (j % n, if (j / n) % 2 == 0 { Complex::new(1.0, 0.0) } else { Complex::new(0.0, 1.0) });
            let (dphi_at, dlam) = match j {
                j if j < 2 * n => (Some((i, unit)), Complex::new(0.0, 0.0)),
                j if j == 2 * n => (None, Complex::new(1.0, 0.0)),
                _ => (None, Complex::new(0.0, 1.0)),
            };
            let mut d: DVector<Complex<f64>> = &by_lam * dlam;
            let mut drho = Complex::new(0.0, 0.0);
            let mut du = vec![Complex::new(0.0, 0.0); c.len()];
            if let Some((i, unit)) = dphi_at {
                d += z0.column(i) * unit;
                drho = unit * self.reference[i];
                for (d, g) in du.iter_mut().zip(&self.g) {
                    *d = unit * g[i];
                }
            }
            for e in 0..c.len() {
                // λ·c·g·(g·δφ) and λ·δc·g·u.
                let dc = if free[e] {
                    slope[e]
                        * cf[e]
                        * ((rho.conj() * drho).re / rho.norm_sqr() - (u[e].conj() * du[e]).re / u[e].norm_sqr() - dlam.im / lam.im)
                } else {
                    0.0
                };
                let push = lam * (du[e] * c[e] + u[e] * dc);
                for (k, gk) in self.g[e].iter().enumerate() {
                    d[k] += push * *gk;
                }
            }
            if let Some((i, unit)) = dphi_at {
                // δp = ∂p/∂X · X·(Re(ū·δu)/|u|² − Re(ρ̄·δρ)/|ρ|²), δu = w·δφ.
                for ((zl_phi, u, dp_dlnx), t) in law_push.iter().zip(&self.laws) {
                    if *dp_dlnx != 0.0 && u.norm() > 0.0 {
                        let du = unit * t.w[i];
                        let dp = dp_dlnx * ((u.conj() * du).re / u.norm_sqr() - (rho.conj() * drho).re / rho.norm_sqr());
                        d += zl_phi * Complex::new(dp, 0.0);
                    }
                }
            }
            for k in 0..n {
                jac[(k, j)] = d[k].re;
                jac[(n + k, j)] = d[k].im;
            }
            jac[(2 * n, j)] = drho.re;
            jac[(2 * n + 1, j)] = drho.im;
        }
        jac
    }

    /// The size of the balance's terms at state `z` (the scale of the rows of Z(λ)φ) and of
    /// the normalisation's (the amplitude).
    fn row_scales(&self, z: &DVector<f64>, scale: f64) -> (f64, f64) {
        let (shape, lam) = unpack(z);
        let dampers: f64 = self.dampers(&shape, lam, scale).iter().zip(&self.g).map(|(c, g)| c * g.norm_squared()).sum();
        let terms = (self.k.norm() + lam.norm() * (self.c.norm() + dampers) + lam.norm_sqr() * self.m.norm()) * shape.norm();
        (terms.max(f64::MIN_POSITIVE), self.amplitude)
    }

    /// The size of a residual against the balance's terms at state `z`: a step is taken
    /// only if it lowers this, and [`CONVERGED`] of it is converged.
    fn merit(&self, z: &DVector<f64>, r: &DVector<f64>, scale: f64) -> f64 {
        let n = (z.len() - 2) / 2;
        let (terms, amp) = self.row_scales(z, scale);
        (r.rows(0, 2 * n).norm() / terms).max(r.rows(2 * n, 2).norm() / amp)
    }

    /// The Newton step of `jac`·δ = −`r`, its balance rows divided by their scales at `z`
    /// (the rows differ by many orders of magnitude: K·A against A).
    fn step(&self, z: &DVector<f64>, scale: f64, mut jac: DMatrix<f64>, r: &DVector<f64>) -> Option<DVector<f64>> {
        let n = (z.len() - 2) / 2;
        let (terms, amp) = self.row_scales(z, scale);
        let mut rhs = -r;
        for i in 0..2 * n + 2 {
            let w = if i < 2 * n { 1.0 / terms } else { 1.0 / amp };
            jac.row_mut(i).scale_mut(w);
            rhs[i] *= w;
        }
        let dz = jac.lu().solve(&rhs)?;
        dz.iter().all(|v| v.is_finite()).then_some(dz)
    }

    /// Newton's method from `z` at friction scale `scale`, each step halved until it
    /// lowers the residual: the solution and the iterations it took, or None if it does
    /// not converge.
    fn newton(&self, z: &DVector<f64>, scale: f64) -> Option<(DVector<f64>, usize)> {
        let mut z = z.clone();
        let mut r = self.residual(&z, scale);
        let mut size = self.merit(&z, &r, scale);
        for it in 1..=NEWTON_STEPS {
            if size <= CONVERGED {
                return Some((z, it));
            }
            let dz = self.step(&z, scale, self.jacobian(&z, scale), &r)?;
            let mut t = 1.0;
            loop {
                let trial = &z + &dz * t;
                let rt = self.residual(&trial, scale);
                let st = self.merit(&trial, &rt, scale);
                if st < size {
                    (z, r, size) = (trial, rt, st);
                    break;
                }
                t *= 0.5;
                if t < 1e-4 {
                    return (size <= ROUNDING).then_some((z, it));
                }
            }
        }
        (size <= ROUNDING).then_some((z, NEWTON_STEPS))
    }
}

/// One speed range where an oscillation of the stated amplitude grows.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiBand {
    /// Where the growth rate turns positive (None: already at the lowest speed scanned), m/s.
    pub onset: Option<f64>,
    /// Where it turns negative again (None: still growing at the highest speed), m/s.
    pub end: Option<f64>,
    /// The growing mode at the onset (or at the lowest speed).
    pub mode: QuasiMode,
}

/// The growth rates over a speed grid at one amplitude, and the bands where it is positive.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiMap {
    /// The stated amplitude.
    pub amplitude: f64,
    /// Grid speeds, m/s.
    pub speeds: Vec<f64>,
    /// The largest growth rate σ at each speed, 1/s (−∞ where no mode moves the reference).
    pub growth: Vec<f64>,
    /// The frequency of that mode, Hz (NaN where there is none).
    pub frequency_hz: Vec<f64>,
    /// Where σ > 0.
    pub bands: Vec<QuasiBand>,
    /// `(grid speed, why)` for each seed whose mode could not be followed to its friction.
    pub unresolved: Vec<(f64, String)>,
    /// The consistent modes at each grid speed, by decreasing growth rate.
    pub modes: Vec<Vec<QuasiMode>>,
}

impl QuasiMap {
    /// The lowest speed at which an oscillation of the stated amplitude grows.
    pub fn critical(&self) -> Option<f64> {
        self.bands.first().map(|b| b.onset.unwrap_or(self.speeds[0]))
    }
}

/// The growth rate over `spec`'s grid, each change of sign polished to rounding level.
pub fn scan(q: &QuasiLinear<'_>, spec: ScanSpec, progress: impl Fn(usize)) -> Result<QuasiMap, AnalysisError> {
    scan_from(q, spec, &[], progress)
}

/// [`scan`], with the modes `nearby[i]` (those of a neighbouring amplitude at the same
/// grid speed, [`QuasiMap::modes`]) followed into each grid speed i too: continuation in
/// amplitude as well as in speed.
pub fn scan_from(
    q: &QuasiLinear<'_>,
    spec: ScanSpec,
    nearby: &[Vec<QuasiMode>],
    progress: impl Fn(usize),
) -> Result<QuasiMap, AnalysisError> {
    let speeds = spec.grid()?;
    let mut all: Vec<Vec<QuasiMode>> = Vec::with_capacity(speeds.len());
    let mut unresolved = Vec::new();
    for (i, &v) in speeds.iter().enumerate() {
        let mut previous: Vec<QuasiMode> = all.last().cloned().unwrap_or_default();
        previous.extend(nearby.get(i).into_iter().flatten().cloned());
        let at = q.at_from(v, &previous)?;

        unresolved.extend(at.unresolved.into_iter().map(|why| (v, why)));
        all.push(at.modes);
        progress(i);
    }
    let top: Vec<Option<QuasiMode>> = all.iter().map(|m| m.first().cloned()).collect();
    let growth: Vec<f64> = top.iter().map(|m| m.as_ref().map_or(f64::NEG_INFINITY, |m| m.eigenvalue.re)).collect();
    let frequency_hz = top.iter().map(|m| m.as_ref().map_or(f64::NAN, QuasiMode::frequency_hz)).collect();
    // Between grid speeds, the modes of the lower one are followed too.
    let at_between =
        |v: f64, k: usize| -> Result<Option<QuasiMode>, AnalysisError> { Ok(q.at_from(v, &all[k - 1])?.modes.into_iter().next()) };
    let edge = |k: usize| -> Result<f64, AnalysisError> {
        let (a, b) = (speeds[k - 1], speeds[k]);
        let (ga, gb) = (growth[k - 1], growth[k]);
        if !(ga.is_finite() && gb.is_finite()) {
            return Ok(if ga.is_finite() { a } else { b });
        }
        let sigma = |v: f64| -> Result<f64, AnalysisError> { Ok(at_between(v, k)?.map_or(f64::NEG_INFINITY, |m| m.eigenvalue.re)) };
        super::bands::illinois(sigma, (a, ga), (b, gb))
    };
    let mut bands = Vec::new();
    let mut open: Option<(Option<f64>, QuasiMode)> = None;
    for k in 0..speeds.len() {
        let up = growth[k] > 0.0;
        match (&open, up) {
            (None, true) => {
                let onset = if k == 0 { None } else { Some(edge(k)?) };
                let mode = match onset {
                    Some(v) => at_between(v, k)?.or_else(|| top[k].clone()),
                    None => top[k].clone(),
                };
                open = mode.map(|m| (onset, m));
            }
            (Some(_), false) => {
                let end = edge(k)?;
                let (onset, mode) = open.take().expect("open band");
                bands.push(QuasiBand { onset, end: Some(end), mode });
            }
            _ => {}
        }
    }
    if let Some((onset, mode)) = open {
        bands.push(QuasiBand { onset, end: None, mode });
    }
    Ok(QuasiMap { amplitude: q.amplitude, speeds, growth, frequency_hz, bands, unresolved, modes: all })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4-coordinate system with three friction elements, one relative.
    fn case() -> (System, Friction) {
        let n = 4;
        let sym = |f: &dyn Fn(usize, usize) -> f64| DMatrix::from_fn(n, n, |i, j| f(i.min(j), i.max(j)));
        let sys = System {
            m: sym(&|i, j| if i == j { 2.0 + i as f64 } else { 0.1 }),
            c: sym(&|i, j| if i == j { 0.3 } else { -0.05 * (i + j) as f64 }),
            k: DMatrix::from_fn(n, n, |i, j| if i == j { 400.0 + 50.0 * i as f64 } else { 20.0 * (i as f64 - j as f64) - 10.0 }),
            b0: DMatrix::zeros(n, 0),
            b1: DMatrix::zeros(n, 0),
            coords: (0..n).map(|i| format!("q{i}")).collect(),
            coord_units: vec!["m".into(); n],
            inputs: vec![],
            input_units: vec![],
        };
        let dq = DMatrix::from_row_slice(3, n, &[1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.0, 0.0, -2.0]);
        (sys, Friction { labels: vec!["a".into(), "b".into(), "c".into()], magnitude: vec![3.0, 5.0, 2.0], dq, du: DMatrix::zeros(3, 0) })
    }

    #[test]
    fn the_jacobians_are_the_derivatives_of_the_residual() {
        let (sys, fr) = case();
        let r = DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0]);
        let b = Balance::new(&sys, &fr, &r, 0.01, 13.0, Vec::new()).unwrap();
        let shape = DVector::from_fn(4, |i, _| Complex::new(0.01 / (1.0 + i as f64), 0.003 * i as f64));
        // A balance whose locks are near the describing dampers: the saturation's slope.
        let mut tight = Balance::new(&sys, &fr, &r, 0.01, 13.0, Vec::new()).unwrap();
        tight.lock = vec![20.0, 5.0, 80.0];
        // A balance with a law of coordinate 2 (X ≈ 6.9e-3 here, on the table's slope 600).
        let law = AmplitudeLaw::new(
            (0, "p"),
            (2, "q2"),
            vec![(0.0, 1.0), (0.005, 2.0), (0.01, 5.0)],
            super::super::amplitude::Interpolation::Linear,
        )
        .unwrap();
        let cx = |f: &dyn Fn(usize, usize) -> f64| DMatrix::from_fn(4, 4, |i, j| Complex::new(f(i, j), 0.0));
        let term = LawTerm {
            law,
            w: one_coordinate(4, 2),
            base: 1.5,
            dm: cx(&|i, j| if i == j { 0.1 } else { 0.0 }),
            dc: cx(&|i, j| 0.02 * (i + 2 * j) as f64),
            dk: cx(&|i, j| 30.0 * i as f64 - 7.0 * j as f64 + 3.0),
        };
        let with_law = Balance::new(&sys, &fr, &r, 0.01, 13.0, vec![term]).unwrap();
        for (b, scale) in [(&b, 0.3), (&b, 1.0), (&tight, 1.0), (&with_law, 0.3), (&with_law, 1.0)] {
            let z = pack(&shape, Complex::new(-0.4, 13.0));
            let jac = b.jacobian(&z, scale);
            for j in 0..z.len() {
                let h = 1e-6 * z[j].abs().max(1e-4);
                let (mut up, mut down) = (z.clone(), z.clone());
                up[j] += h;
                down[j] -= h;
                let fd = (b.residual(&up, scale) - b.residual(&down, scale)) / (2.0 * h);
                let err = (&fd - jac.column(j)).norm() / fd.norm().max(1e-12);
                assert!(err < 1e-6, "scale {scale}, column {j}: relative error {err}");
            }
            let h = 1e-6;
            let fd = (b.residual(&z, scale + h) - b.residual(&z, scale - h)) / (2.0 * h);
            let err = (&fd - b.by_scale(&z, scale)).norm() / fd.norm();
            assert!(err < 1e-6, "scale {scale}, ∂/∂scale: relative error {err}");
        }
    }
}
