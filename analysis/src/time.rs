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
        return Err(AnalysisError::OutOfRange(format!("time step must be positive, got {dt}")));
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
            AnalysisError::SingularSystem(format!(
                "the Newmark step matrix M + C·dt/2 + K·dt²/4 is singular at dt = {dt} s; choose another --dt"
            ))
        })?;
        q = q_pred + &a1 * (beta * dt * dt);
        v = v_pred + &a1 * (gamma * dt);
        if q.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            // Never a history of NaN: an input or a state that overflowed is named.
            return Err(AnalysisError::NotFinite(format!("the time response is not finite at t = {t} s (an input or a state overflowed)")));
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
    /// No input: the free motion from an initial displacement.
    Free,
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
            Drive::Free => {}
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
            Drive::Free => true,
        };
        if ok { Ok(()) } else { Err(AnalysisError::OutOfRange(format!("a drive needs positive, finite times, rates and sizes: {self:?}"))) }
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
    response_from(sys, fr, drive, None, (dt, steps, every))
}

/// [`response_with_friction`] from the displacement `q0` (at rest when None; its rates
/// zero), e.g. onto a limit cycle.
pub fn response_from(
    sys: &impl Checkable,
    fr: &Friction,
    drive: &Drive,
    q0: Option<DVector<f64>>,
    (dt, steps, every): (f64, usize, usize),
) -> Result<(TimeHistory, Vec<Vec<f64>>), AnalysisError> {
    drive.check()?;
    if steps > 10_000_000 {
        return Err(AnalysisError::TooLarge(format!("{steps} time steps: at most 1e7")));
    }
    if every == 0 {
        return Err(AnalysisError::OutOfRange("keep every 0th step: `every` must be at least 1".into()));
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
        return Err(AnalysisError::TooLarge(format!(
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
    let q0 = q0.unwrap_or_else(|| DVector::zeros(n));
    if q0.len() != n {
        return Err(AnalysisError::WrongLength(format!("the initial displacement needs {n} values, got {}", q0.len())));
    }
    let rest = (q0, DVector::zeros(n));
    if fr.is_empty() {
        integrate(sys, dt, steps, rest, |t, u, ud| drive.write(t, u, ud), keep)?;
    } else {
        crate::stick_slip::integrate(sys, fr, dt, steps, rest, &mut |t, u, ud| drive.write(t, u, ud), &mut keep)?;
    }
    Ok((hist, inputs))
}

/// The free response of `set` from the displacement `q0` (at rest otherwise) with its
/// amplitude-dependent parameters `laws` by their instantaneous laws
/// ([`crate::amplitude::AmplitudeLaw::instantaneous`]: the parameter at |q_coord(t)|, whose
/// describing function is the table), driven by `drive`: Newmark's average acceleration
/// with the matrices reassembled at each step at the predicted displacement. A model
/// with friction elements is refused (the stick–slip integrator keeps its matrices).
pub fn response_with_laws(
    set: &crate::ValidSet<'_>,
    laws: &[crate::amplitude::AmplitudeLaw],
    drive: &Drive,
    q0: DVector<f64>,
    (dt, steps, every): (f64, usize, usize),
) -> Result<(TimeHistory, Vec<Vec<f64>>), AnalysisError> {
    drive.check()?;
    if !(dt > 0.0 && dt.is_finite()) || steps > 10_000_000 || every == 0 {
        return Err(AnalysisError::OutOfRange(format!("need dt > 0, at most 1e7 steps and every ≥ 1 (got {dt}, {steps}, {every})")));
    }
    let model = set.model();
    let instantaneous: Vec<crate::amplitude::Instantaneous> = laws.iter().map(|l| (l.param, l.coord, l.instantaneous())).collect();
    let at = |q: &DVector<f64>| -> Result<System, AnalysisError> {
        let sys = model.assemble_unchecked(&crate::amplitude::values_instantaneous(set.values(), &instantaneous, q));
        sys.check_entries()?;
        Ok(sys)
    };
    let first = at(&q0)?;
    let (n, nu) = (first.n(), first.nu());
    if q0.len() != n {
        return Err(AnalysisError::WrongLength(format!("the initial displacement needs {n} values, got {}", q0.len())));
    }
    if kept_steps(steps, every).saturating_mul(3 * n + nu) > MAX_KEPT_VALUES {
        return Err(AnalysisError::TooLarge(format!("too many values kept: keep fewer steps (every > {every})")));
    }
    let fr = set.friction();
    if !fr.is_empty() {
        return with_friction_and_laws(set, laws, (&first, &fr, &at), drive, q0, (dt, steps, every));
    }
    let (beta, gamma) = (0.25, 0.5);
    let (mut u, mut ud) = (vec![0.0; nu], vec![0.0; nu]);
    let mut force = |sys: &System, t: f64| {
        drive.write(t, &mut u, &mut ud);
        &sys.b0 * DVector::from_row_slice(&u) + &sys.b1 * DVector::from_row_slice(&ud)
    };
    let mut hist = TimeHistory { t: Vec::new(), q: Vec::new(), v: Vec::new(), a: Vec::new() };
    let mut inputs = Vec::new();
    let (mut q, mut v) = (q0, DVector::zeros(n));
    let f0 = force(&first, 0.0);
    let mut a = first.m.clone().lu().solve(&(f0 - &first.k * &q)).ok_or(AnalysisError::MassNotPositiveDefinite)?;
    let mut keep = |step: usize, t: f64, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>, u: Vec<f64>| {
        if step.is_multiple_of(every) || step == steps {
            hist.push(t, q, v, a);
            inputs.push(u);
        }
    };
    keep(0, 0.0, &q, &v, &a, vec![0.0; nu]);
    for step in 1..=steps {
        let t = step as f64 * dt;
        let q_pred = &q + &v * dt + &a * ((0.5 - beta) * dt * dt);
        let v_pred = &v + &a * ((1.0 - gamma) * dt);
        // The parameters at the displacement this step is expected to reach.
        let sys = at(&(&q_pred + &a * (beta * dt * dt)))?;
        let eff: DMatrix<f64> = &sys.m + &sys.c * (gamma * dt) + &sys.k * (beta * dt * dt);
        let f = force(&sys, t);
        let a1 = eff
            .lu()
            .solve(&(f - &sys.c * &v_pred - &sys.k * &q_pred))
            .ok_or_else(|| AnalysisError::SingularSystem(format!("the Newmark step matrix is singular at t = {t} s; choose another dt")))?;
        q = q_pred + &a1 * (beta * dt * dt);
        v = v_pred + &a1 * (gamma * dt);
        if q.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            return Err(AnalysisError::NotFinite(format!("the time response is not finite at t = {t} s (a state overflowed)")));
        }
        a = a1;
        let mut u_now = vec![0.0; nu];
        drive.write(t, &mut u_now, &mut vec![0.0; nu]);
        keep(step, t, &q, &v, &a, u_now);
    }
    Ok((hist, inputs))
}

/// [`response_with_laws`] of a model with friction elements: the stick–slip integrator
/// with the matrices at each step's starting displacement ([`crate::stick_slip::integrate_varying`]).
/// A law's parameter must not change the friction elements (their magnitudes and
/// geometry are the set's): refused by name if it does.
fn with_friction_and_laws(
    set: &crate::ValidSet<'_>,
    laws: &[crate::amplitude::AmplitudeLaw],
    (first, fr, at): (&System, &Friction, crate::stick_slip::AtDisplacement<'_>),
    drive: &Drive,
    q0: DVector<f64>,
    (dt, steps, every): (f64, usize, usize),
) -> Result<(TimeHistory, Vec<Vec<f64>>), AnalysisError> {
    for law in laws {
        let changes = law.points.iter().any(|&(_, value)| {
            let mut other = set.values().to_vec();
            other[law.param] = value;
            let f = set.model().friction_unchecked(&other);
            f.magnitude != fr.magnitude || f.dq != fr.dq || f.du != fr.du
        });
        if changes {
            return Err(AnalysisError::Unsupported(format!(
                "`{}` changes the friction elements, which the stick–slip integrator holds fixed: give it as a number (--set {}=VALUE)",
                law.name, law.name
            )));
        }
    }
    let n = first.n();
    let (mut hist, mut inputs) = (TimeHistory { t: Vec::new(), q: Vec::new(), v: Vec::new(), a: Vec::new() }, Vec::new());
    let nu = first.nu();
    let mut keep = |step: usize, t: f64, q: &DVector<f64>, v: &DVector<f64>, a: &DVector<f64>| {
        if step.is_multiple_of(every) || step == steps {
            hist.push(t, q, v, a);
            let (mut u, mut ud) = (vec![0.0; nu], vec![0.0; nu]);
            drive.write(t, &mut u, &mut ud);
            inputs.push(u);
        }
    };
    crate::stick_slip::integrate_varying(
        first,
        Some(at),
        fr,
        (dt, steps),
        (q0, DVector::zeros(n)),
        &mut |t, u, ud| drive.write(t, u, ud),
        &mut keep,
    )?;
    Ok((hist, inputs))
}
