//! Time response of M q̈ + C q̇ + K q = B0 u + B1 u̇ by Newmark's average-acceleration
//! method (β = 1/4, γ = 1/2): unconditionally stable, no numerical damping, exact energy
//! balance for linear systems — fit for stiff structural dynamics.

use super::track::Wheel;
use super::{AnalysisError, Checkable, System};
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
    integrate(sys.ensure_checked()?, dt, steps, q0, v0, input)
}

/// [`newmark`] on a checked system.
fn integrate(
    sys: &System,
    dt: f64,
    steps: usize,
    q0: DVector<f64>,
    v0: DVector<f64>,
    mut input: impl FnMut(f64, &mut [f64], &mut [f64]),
) -> Result<TimeHistory, AnalysisError> {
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
    let mut hist = TimeHistory { t: vec![0.0], q: vec![q.clone()], v: vec![v.clone()], a: vec![a.clone()] };
    for step in 1..=steps {
        let t = step as f64 * dt;
        let q_pred = &q + &v * dt + &a * ((0.5 - beta) * dt * dt);
        let v_pred = &v + &a * ((1.0 - gamma) * dt);
        let f = force(t, &mut u, &mut ud);
        let a1 = lu.solve(&(f - &sys.c * &v_pred - &sys.k * &q_pred)).ok_or(AnalysisError::Singular { frequency_hz: 0.0 })?;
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
        hist.t.push(t);
        hist.q.push(q.clone());
        hist.v.push(v.clone());
        hist.a.push(a.clone());
    }
    Ok(hist)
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

/// The response from rest to `drive` over `steps` steps of `dt` (at most 1e7), and u at
/// every step (for outputs with direct input terms).
pub fn response(sys: &impl Checkable, drive: &Drive, dt: f64, steps: usize) -> Result<(TimeHistory, Vec<Vec<f64>>), AnalysisError> {
    drive.check()?;
    if steps > 10_000_000 {
        return Err(AnalysisError::BadArgument(format!("{steps} time steps: at most 1e7")));
    }
    let sys = sys.ensure_checked()?;
    let n = sys.n();
    let hist = integrate(sys, dt, steps, DVector::zeros(n), DVector::zeros(n), |t, u, ud| drive.write(t, u, ud))?;
    let (mut u, mut ud) = (vec![0.0; sys.nu()], vec![0.0; sys.nu()]);
    let inputs = hist
        .t
        .iter()
        .map(|&t| {
            drive.write(t, &mut u, &mut ud);
            u.clone()
        })
        .collect();
    Ok((hist, inputs))
}
