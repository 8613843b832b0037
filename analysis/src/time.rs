//! Time response of M q̈ + C q̇ + K q = B0 u + B1 u̇ by Newmark's average-acceleration
//! method (β = 1/4, γ = 1/2): unconditionally stable, no numerical damping, exact energy
//! balance for linear systems — fit for stiff structural dynamics.

use super::track::Wheel;
use super::{AnalysisError, Checkable, Friction, System};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Coordinates (and rates) at each time step.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeHistory {
    /// Times, s.
    pub t: Vec<f64>,
    /// q at each time.
    pub q: Vec<DVector<f64>>,
    /// q̇ at each time.
    pub v: Vec<DVector<f64>>,
    /// q̈ at each time: M q̈ + C q̇ + K q = B0 u + B1 u̇ holds there (the average-acceleration
    /// step solves it at the new state).
    pub a: Vec<DVector<f64>>,
}

/// Integrates from rest-or-given state; `input(t, u, ud)` writes u(t) and u̇(t).
pub fn newmark(
    sys: &impl Checkable,
    dt: f64,
    steps: usize,
    q0: DVector<f64>,
    v0: DVector<f64>,
    input: impl FnMut(f64, &mut [f64], &mut [f64]),
) -> Result<TimeHistory, AnalysisError> {
    let mut hist = TimeHistory { t: Vec::new(), q: Vec::new(), v: Vec::new(), a: Vec::new() };
    integrate(sys.ensure_checked()?, dt, steps, (q0, v0), input, |_, t, q, v, a| hist.push(t, q, v, a))?;
    Ok(hist)
}

impl TimeHistory {
    fn push(&mut self, t: f64, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>) {
        self.t.push(t);
        self.q.push(q.clone());
        self.v.push(v.clone());
        self.a.push(a.clone());
    }
}

/// [`newmark`] on a checked system, handing each step `(step, t, q, q̇, q̈)` to `keep`
/// (step 0 is the start) instead of holding the history: the caller decides what to
/// keep, so memory need not grow with the step count.
fn integrate(
    sys: &System,
    dt: f64,
    steps: usize,
    (q0, v0): (DVector<f64>, DVector<f64>),
    mut input: impl FnMut(f64, &mut [f64], &mut [f64]),
    mut keep: impl FnMut(usize, f64, &DVector<f64>, &DVector<f64>, &DVector<f64>),
) -> Result<(), AnalysisError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(AnalysisError::BadArgument(format!("time step must be positive, got {dt}")));
    }
    let (n, nu) = (sys.n(), sys.nu());
    let (beta, gamma) = (0.25, 0.5);
    let eff: DMatrix<f64> = &sys.m + &sys.c * (gamma * dt) + &sys.k * (beta * dt * dt);
    let lu = eff.lu();
    let m_lu = sys.m.clone().lu();
    let (mut u, mut ud) = (vec![0.0; nu], vec![0.0; nu]);
    let mut force = |t: f64, u: &mut Vec<f64>, ud: &mut Vec<f64>| {
        input(t, u, ud);
        &sys.b0 * DVector::from_row_slice(u) + &sys.b1 * DVector::from_row_slice(ud)
    };
    let f0 = force(0.0, &mut u, &mut ud);
    let mut a = m_lu.solve(&(f0 - &sys.c * &v0 - &sys.k * &q0)).ok_or(AnalysisError::MassNotPositiveDefinite)?;
    let (mut q, mut v) = (q0, v0);
    keep(0, 0.0, &q, &v, &a);
    for step in 1..=steps {
        let t = step as f64 * dt;
        let q_pred = &q + &v * dt + &a * ((0.5 - beta) * dt * dt);
        let v_pred = &v + &a * ((1.0 - gamma) * dt);
        let f = force(t, &mut u, &mut ud);
        let a1 = lu.solve(&(f - &sys.c * &v_pred - &sys.k * &q_pred)).ok_or_else(|| {
            AnalysisError::BadArgument(format!(
                "the Newmark step matrix M + C·dt/2 + K·dt²/4 is singular at dt = {dt} s; choose another --dt"
            ))
        })?;
        q = q_pred + &a1 * (beta * dt * dt);
        v = v_pred + &a1 * (gamma * dt);
        if q.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            // Never a history of NaN: an input or a state that overflowed is named.
            return Err(AnalysisError::BadArgument(format!(
                "the time response is not finite at t = {t} s (an input or a state overflowed)"
            )));
        }
        a = a1;
        debug_assert_eq!(q.len(), n);
        keep(step, t, &q, &v, &a);
    }
    Ok(())
}

/// A single dipped joint on both rails (or one), a cosine dip of `depth` over `length`,
/// reached by the leading axle at t = `start` s, passed at `speed` m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DippedJoint {
    /// Depth, m.
    pub depth: f64,
    /// Length, m.
    pub length: f64,
    /// Speed, m/s.
    pub speed: f64,
    /// Time the leading axle reaches the dip, s.
    pub start: f64,
    /// Left rail dipped.
    pub left: bool,
    /// Right rail dipped.
    pub right: bool,
}

impl DippedJoint {
    /// Writes z and ż of every wheel at time `t` into the input vectors.
    pub fn inputs(&self, wheels: &[Wheel], t: f64, u: &mut [f64], ud: &mut [f64]) {
        for w in wheels {
            let on = match w.rail {
                super::track::Rail::Left => self.left,
                super::track::Rail::Right => self.right,
            };
            // Position of the wheel relative to the start of the dip.
            let x = self.speed * (t - self.start) - w.behind;
            let (z, zd) = if on && (0.0..self.length).contains(&x) {
                let k = 2.0 * PI / self.length;
                (-0.5 * self.depth * (1.0 - (k * x).cos()), -0.5 * self.depth * k * (k * x).sin() * self.speed)
            } else {
                (0.0, 0.0)
            };
            u[w.input] = z;
            ud[w.input] = zd;
        }
    }
}

/// What drives a time response: u(t) and u̇(t) of every input.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// A half-cosine step of `amplitude` over `rise` s in input `input` (u̇ finite, so
    /// B1 u̇ is honoured).
    Step { input: usize, amplitude: f64, rise: f64 },
    /// A sine of `amplitude` at `frequency` Hz in input `input`.
    Sine { input: usize, amplitude: f64, frequency: f64 },
    /// A dipped joint passed by every wheel.
    Joint { joint: DippedJoint, wheels: Vec<Wheel> },
}

impl Drive {
    /// Writes u(t) and u̇(t) (inputs the drive does not touch are left as they are).
    pub fn write(&self, t: f64, u: &mut [f64], ud: &mut [f64]) {
        match *self {
            Drive::Step { input, amplitude: a, rise } => {
                (u[input], ud[input]) = if t >= rise {
                    (a, 0.0)
                } else {
                    let x = PI * t / rise;
                    (0.5 * a * (1.0 - x.cos()), 0.5 * a * PI / rise * x.sin())
                };
            }
            Drive::Sine { input, amplitude: a, frequency } => {
                let w = 2.0 * PI * frequency;
                (u[input], ud[input]) = (a * (w * t).sin(), a * w * (w * t).cos());
            }
            Drive::Joint { joint, ref wheels } => joint.inputs(wheels, t, u, ud),
        }
    }

    /// Refuses a drive that cannot be integrated: a rise, frequency, speed, depth or
    /// length that is not positive and finite.
    pub fn check(&self) -> Result<(), AnalysisError> {
        let positive = |x: f64| x > 0.0 && x.is_finite();
        let ok = match self {
            Drive::Step { amplitude, rise, .. } => positive(*rise) && amplitude.is_finite(),
            Drive::Sine { amplitude, frequency, .. } => positive(*frequency) && amplitude.is_finite(),
            Drive::Joint { joint, .. } => positive(joint.speed) && positive(joint.depth) && positive(joint.length),
        };
        if ok {
            Ok(())
        } else {
            Err(AnalysisError::BadArgument(format!("a drive needs positive, finite times, rates and sizes: {self:?}")))
        }
    }
}

/// Most values a time response keeps (q, q̇, q̈ and u of every kept step): 160 MB.
pub const MAX_KEPT_VALUES: usize = 20_000_000;

/// The number of steps kept of `steps` when keeping every `every`-th: step 0, each
/// multiple of `every`, and the last.
pub fn kept_steps(steps: usize, every: usize) -> usize {
    steps / every + 1 + usize::from(!steps.is_multiple_of(every))
}

/// The response from rest to `drive` over `steps` steps of `dt` (at most 1e7), keeping
/// every `every`-th step and the last (memory follows the kept steps, not the steps),
/// and u at every kept step (for outputs with direct input terms). More than
/// [`MAX_KEPT_VALUES`] kept is refused before integrating, with the `every` that fits.
pub fn response(
    sys: &impl Checkable,
    drive: &Drive,
    dt: f64,
    steps: usize,
    every: usize,
) -> Result<(TimeHistory, Vec<Vec<f64>>), AnalysisError> {
    response_with_friction(sys, &Friction::default(), drive, dt, steps, every)
}

/// [`response`] of a model with Coulomb friction elements `fr`, simulated exactly
/// (stick–slip with located events, [`crate::stick_slip`]); without elements, the same
/// Newmark steps as [`response`].
pub fn response_with_friction(
    sys: &impl Checkable,
    fr: &Friction,
    drive: &Drive,
    dt: f64,
    steps: usize,
    every: usize,
) -> Result<(TimeHistory, Vec<Vec<f64>>), AnalysisError> {
    drive.check()?;
    if steps > 10_000_000 {
        return Err(AnalysisError::BadArgument(format!("{steps} time steps: at most 1e7")));
    }
    if every == 0 {
        return Err(AnalysisError::BadArgument("keep every 0th step: `every` must be at least 1".into()));
    }
    let sys = sys.ensure_checked()?;
    let (n, nu) = (sys.n(), sys.nu());
    let per_step = 3 * n + nu;
    let kept = kept_steps(steps, every);
    if kept.saturating_mul(per_step) > MAX_KEPT_VALUES {
        let rows = (MAX_KEPT_VALUES / per_step).saturating_sub(2).max(1);
        let mut fits = steps.div_ceil(rows).max(1);
        while fits < steps && kept_steps(steps, fits).saturating_mul(per_step) > MAX_KEPT_VALUES {
            fits += 1;
        }
        return Err(AnalysisError::BadArgument(format!(
            "{steps} time steps, {kept} of them kept (one in {every}), of {per_step} values each ({} MB): at most {MAX_KEPT_VALUES} values are kept; keep one step in {fits} or more (`--every {fits}`, Python `every={fits}`) or shorten the run",
            kept * per_step * 8 / 1_000_000
        )));
    }
    let mut hist =
        TimeHistory { t: Vec::with_capacity(kept), q: Vec::with_capacity(kept), v: Vec::with_capacity(kept), a: Vec::with_capacity(kept) };
    let mut inputs = Vec::with_capacity(kept);
    let (mut u, mut ud) = (vec![0.0; nu], vec![0.0; nu]);
    let mut keep = |step: usize, t: f64, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>| {
        if step.is_multiple_of(every) || step == steps {
            hist.push(t, q, v, a);
            drive.write(t, &mut u, &mut ud);
            inputs.push(u.clone());
        }
    };
    let rest = (DVector::zeros(n), DVector::zeros(n));
    if fr.is_empty() {
        integrate(sys, dt, steps, rest, |t, u, ud| drive.write(t, u, ud), keep)?;
    } else {
        crate::stick_slip::integrate(sys, fr, dt, steps, rest, &mut |t, u, ud| drive.write(t, u, ud), &mut keep)?;
    }
    Ok((hist, inputs))
}
