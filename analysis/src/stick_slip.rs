//! The time response with Coulomb friction, exactly: stick–slip with located switching
//! events, the reference for the describing functions.
//!
//! Between events the system is linear: each slipping element pushes with the constant
//! force −F·s·∂Δ/∂q (s = ±1, the sense of its sliding), each stuck element is a rigid
//! connection Δ̇ = 0 whose force λ (a Lagrange multiplier) is whatever holds it. A step
//! is Newmark's average-acceleration step of the constrained equations,
//!
//! ```text
//! [ M + C·h/2 + K·h²/4   −Gᵀ ] [a₁]   [ f − C·v_p − K·q_p ]
//! [ G·h/2                  0 ] [λ ] = [ −G·v_p − D·u̇₁    ]   (G, D: the stuck rows of ∂Δ/∂q, ∂Δ/∂u)
//! ```
//!
//! and a step in which a slipping element's Δ̇ changes sign, or a stuck element's |λ|
//! exceeds F, is cut at the event: the substep length τ at which it happens is found by
//! regula falsi (Illinois) on the Newmark step of length τ, to 1e-12 of the step. At the
//! event the element sticks if the force that holds it, from the instantaneous
//! equations [M −Gᵀ; G 0][q̈; λ] = [f − C q̇ − K q; −D ü], is at most F, else it slides
//! the other way; stuck elements that would need more than F are released one at a time.
//! Stuck elements on one motion (in parallel, or in a loop: dependent rows of G) are solved
//! on a basis of their rows and share the force that holds the motion as the λ of least
//! Σ λ_e²·|g_e|/F_e (each element the same share of its F on one motion): elements in
//! parallel hold together up to the sum of their magnitudes exactly, and an element
//! sliding on a motion the stuck ones hold stops with them. In a loop (x1−x2, x2−x3, x1−x3) the share is one of many that hold the same
//! motion; where it asks more than F of an element that another share would not, that
//! element breaks away early — an approximation of the loop's stick limit, on the safe side
//! of it (more slip, less stiffness), not of its sliding. The other approximations are
//! Newmark's (second order in the step) and two sign changes of one element within one
//! step, which a step shorter than the sliding periods avoids.

use super::{AnalysisError, Friction, System};
use nalgebra::{DMatrix, DVector};

/// An element's state: sliding in sense `s` (= sgn Δ̇), or stuck.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slide {
    Slip(f64),
    Stuck,
}

/// Writes u(t) and u̇(t) of every input.
pub type Input<'a> = &'a mut dyn FnMut(f64, &mut [f64], &mut [f64]);
/// Receives `(step, t, q, q̇, q̈)` of each step.
pub type Sink<'a> = &'a mut dyn FnMut(usize, f64, &DVector<f64>, &DVector<f64>, &DVector<f64>);

/// Most events within one step before the run is refused as chattering: this many, and
/// four more per element (elements on one motion stick and break away together, one event
/// each).
const MAX_EVENTS_PER_STEP: usize = 64;

/// A state: time, q, q̇, q̈.
#[derive(Debug, Clone)]
struct State {
    t: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
}

/// The integrator: the system (replaced between steps where it varies with q), its
/// friction, the input, the elements' states.
struct Stepper<'a> {
    sys: System,
    fr: &'a Friction,
    input: Input<'a>,
    mode: Vec<Slide>,
}

/// What a step of length h in the current mode gives: the end state and the stuck forces.
struct Trial {
    end: State,
    lambda: Vec<f64>,
}

/// Integrates from `(q0, v0)` over `steps` steps of `dt`, handing `(step, t, q, q̇, q̈)` of
/// each step to `keep` (step 0 is the start).
pub fn integrate(
    sys: &System,
    fr: &Friction,
    dt: f64,
    steps: usize,
    state: (DVector<f64>, DVector<f64>),
    input: Input<'_>,
    keep: Sink<'_>,
) -> Result<(), AnalysisError> {
    integrate_varying(sys, None, fr, (dt, steps), state, input, keep)
}

/// The matrices at a displacement (a model whose parameters follow laws of q).
pub type AtDisplacement<'a> = &'a dyn Fn(&DVector<f64>) -> Result<System, AnalysisError>;

/// [`integrate`] with the matrices `at(q)` taken at the start of each step (`sys` at the
/// start of the run; the friction elements' geometry and magnitudes stay `fr`'s): the
/// system is linear over each step, so the step is the constrained Newmark step of
/// those matrices and its events are located as in [`integrate`].
pub fn integrate_varying(
    sys: &System,
    at: Option<AtDisplacement<'_>>,
    fr: &Friction,
    (dt, steps): (f64, usize),
    (q0, v0): (DVector<f64>, DVector<f64>),
    input: Input<'_>,
    keep: Sink<'_>,
) -> Result<(), AnalysisError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(AnalysisError::OutOfRange(format!("time step must be positive, got {dt}")));
    }
    // An element that pushes on no coordinate here changes nothing: left out.
    let fr = &fr.only(&fr.acting());
    let mut st = Stepper { sys: sys.clone(), fr, input, mode: vec![Slide::Stuck; fr.len()] };
    let mut s = State { t: 0.0, a: DVector::zeros(q0.len()), q: q0, v: v0 };
    st.start(&mut s)?;
    keep(0, 0.0, &s.q, &s.v, &s.a);
    for step in 1..=steps {
        let t1 = step as f64 * dt;
        if let Some(at) = at {
            st.sys = at(&s.q)?;
        }
        st.advance(&mut s, t1)?;
        if s.q.iter().chain(s.v.iter()).any(|x| !x.is_finite()) {
            return Err(AnalysisError::NotFinite(format!(
                "the time response is not finite at t = {t1} s (an input or a state overflowed)"
            )));
        }
        keep(step, t1, &s.q, &s.v, &s.a);
    }
    Ok(())
}

/// The rows of `g` that span its row space, in order (each row kept when it is not a
/// combination of those kept before, to 1e-10 of its own size): Gram–Schmidt twice.
fn row_basis(g: &DMatrix<f64>) -> Vec<usize> {
    let mut span = Span::default();
    (0..g.nrows()).filter(|&k| span.extend(g.row(k).transpose())).collect()
}

/// An orthonormal basis of rows taken in so far.
#[derive(Default)]
struct Span(Vec<DVector<f64>>);

impl Span {
    /// The part of `row` outside the span (Gram–Schmidt twice).
    fn outside(&self, row: &DVector<f64>) -> DVector<f64> {
        let mut v = row.clone();
        for _ in 0..2 {
            for o in &self.0 {
                v -= o * o.dot(&v);
            }
        }
        v
    }

    /// Does `row` lie in the span, to 1e-10 of its own size?
    fn holds(&self, row: &DVector<f64>) -> bool {
        self.outside(row).norm() <= 1e-10 * row.norm()
    }

    /// Takes `row` in unless it lies in the span already; whether it did.
    fn extend(&mut self, row: DVector<f64>) -> bool {
        if self.holds(&row) {
            return false;
        }
        let v = self.outside(&row);
        self.0.push(&v / v.norm());
        true
    }
}

/// A row of `g` outside `basis` whose support row (of `supports`, ∂Δ/∂u) is not the
/// combination of the basis rows' supports that the row itself is of their rows (to 1e-9
/// of the terms), if any: its rate constraint would then contradict theirs.
fn inconsistent(g: &DMatrix<f64>, basis: &[usize], supports: &DMatrix<f64>) -> Option<usize> {
    let gb = g.select_rows(basis.iter());
    let lu = (&gb * gb.transpose()).lu();
    (0..g.nrows()).filter(|k| !basis.contains(k)).find(|&k| {
        let alpha = lu.solve(&(&gb * g.row(k).transpose())).unwrap_or_else(|| DVector::zeros(basis.len()));
        let mut combined = supports.row(k).transpose();
        let mut terms = combined.norm();
        for (a, &j) in alpha.iter().zip(basis) {
            combined -= supports.row(j).transpose() * *a;
            terms += a.abs() * supports.row(j).norm();
        }
        combined.norm() > 1e-9 * terms
    })
}

/// The stuck forces λ (one per row of `g`) with Gᵀλ = `held` and the least
/// Σ λ_e²·|g_e|/F_e: λ = W g y, W = diag(F_e/|g_e|), (gᵀ W g) y = held solved in least
/// squares (held lies in the rows' span). With independent rows it is the one λ there is;
/// with rows on one motion (g_e = c_e·ĝ) λ_e = F_e·sgn(c_e)·ĝ·y: each element the same share
/// of its F, as the least largest share would give.
fn share(g: &DMatrix<f64>, magnitudes: &[f64], held: &DVector<f64>) -> Vec<f64> {
    let mut wg = g.clone();
    for (mut row, f) in wg.row_iter_mut().zip(magnitudes) {
        let size = row.norm();
        row *= f / size;
    }
    let normal = g.transpose() * &wg;
    let y = normal
        .clone()
        .svd(true, true)
        .solve(held, 1e-13 * normal.amax().max(f64::MIN_POSITIVE))
        .unwrap_or_else(|_| DVector::zeros(held.len()));
    (wg * y).iter().copied().collect()
}

impl Stepper<'_> {
    fn inputs(&mut self, t: f64) -> (DVector<f64>, DVector<f64>) {
        let nu = self.sys.nu();
        let (mut u, mut ud) = (vec![0.0; nu], vec![0.0; nu]);
        (self.input)(t, &mut u, &mut ud);
        (DVector::from_vec(u), DVector::from_vec(ud))
    }

    /// ü by a central difference of u̇ (the drives give u and u̇ only).
    fn input_accel(&mut self, t: f64) -> DVector<f64> {
        let d = 1e-7 * (1.0 + t.abs());
        let (_, up) = self.inputs(t + d);
        let (_, um) = self.inputs(t - d);
        (up - um) / (2.0 * d)
    }

    /// Δ̇ of element e.
    fn rate(&self, e: usize, v: &DVector<f64>, ud: &DVector<f64>) -> f64 {
        self.fr.dq.row(e).dot(&v.transpose()) + self.fr.du.row(e).dot(&ud.transpose())
    }

    /// B0 u + B1 u̇ − Σ_slipping F·s·∂Δ/∂q at time t.
    fn force(&mut self, t: f64) -> (DVector<f64>, DVector<f64>) {
        let (u, ud) = self.inputs(t);
        let mut f = &self.sys.b0 * &u + &self.sys.b1 * &ud;
        for (e, m) in self.mode.iter().enumerate() {
            if let Slide::Slip(s) = *m {
                f -= self.fr.dq.row(e).transpose() * (self.fr.magnitude[e] * s);
            }
        }
        (f, ud)
    }

    fn stuck(&self) -> Vec<usize> {
        (0..self.mode.len()).filter(|&e| self.mode[e] == Slide::Stuck).collect()
    }

    /// Solves [A −Gᵀ; w·G 0][x; λ] = [r; c] for the stuck rows G. Several stuck elements
    /// may act on one motion (wedges on both sides of a bolster, a loop x1−x2, x2−x3, x1−x3):
    /// their rows are then dependent, the motion is still unique and the forces that hold
    /// it are not. The system is solved on a basis of the rows ([`row_basis`]), and the
    /// generalised force Gᵀλ the basis needs is shared among all stuck elements as the λ
    /// of least Σ λ_e²·|g_e|/F_e ([`share`]): equal shares of their F for elements on one
    /// motion, so that they hold together up to the sum of their magnitudes.
    fn constrained(&self, a: DMatrix<f64>, w: f64, r: DVector<f64>, c: DVector<f64>) -> Result<(DVector<f64>, Vec<f64>), AnalysisError> {
        let stuck = self.stuck();
        let n = a.nrows();
        let g = DMatrix::from_fn(stuck.len(), n, |k, i| self.fr.dq[(stuck[k], i)]);
        let basis = row_basis(&g);
        let nb = basis.len();
        let mut big = DMatrix::<f64>::zeros(n + nb, n + nb);
        big.view_mut((0, 0), (n, n)).copy_from(&a);
        let mut rhs = DVector::<f64>::zeros(n + nb);
        rhs.rows_mut(0, n).copy_from(&r);
        for (k, &row) in basis.iter().enumerate() {
            for i in 0..n {
                big[(i, n + k)] = -g[(row, i)];
                big[(n + k, i)] = w * g[(row, i)];
            }
            rhs[n + k] = c[row];
        }
        let labels = || stuck.iter().map(|&e| self.fr.labels[e].as_str()).collect::<Vec<_>>();
        let sol = big.lu().solve(&rhs).ok_or_else(|| {
            AnalysisError::SingularSystem(format!("the equations of motion with the stuck friction elements {:?} are singular", labels()))
        })?;
        let x = sol.rows(0, n).into_owned();
        // A dependent row's constraint must follow from the basis's: its support's rate the
        // same combination of theirs as its row is of their rows (always so for elements on
        // the ground). Elements on one motion whose supports move apart cannot all stick.
        let supports = DMatrix::from_fn(stuck.len(), self.fr.du.ncols(), |k, j| self.fr.du[(stuck[k], j)]);
        if let Some(k) = inconsistent(&g, &basis, &supports) {
            return Err(AnalysisError::SingularSystem(format!(
                "the stuck friction elements {:?} act on one motion but their supports move apart, so `{}` cannot stick with the others",
                labels(),
                self.fr.labels[stuck[k]]
            )));
        }
        if nb == stuck.len() {
            // Independent rows: the one λ there is.
            return Ok((x, sol.rows(n, nb).iter().copied().collect()));
        }
        let held = g.select_rows(basis.iter()).transpose() * sol.rows(n, nb);
        let magnitudes: Vec<f64> = stuck.iter().map(|&e| self.fr.magnitude[e]).collect();
        Ok((x, share(&g, &magnitudes, &held)))
    }

    /// q̈ and the stuck forces at a state, from the instantaneous equations.
    fn accel(&mut self, t: f64, q: &DVector<f64>, v: &DVector<f64>) -> Result<(DVector<f64>, Vec<f64>), AnalysisError> {
        let (f, _) = self.force(t);
        let r = f - &self.sys.c * v - &self.sys.k * q;
        let udd = self.input_accel(t);
        let c = DVector::from_iterator(self.stuck().len(), self.stuck().into_iter().map(|e| -self.fr.du.row(e).dot(&udd.transpose())));
        self.constrained(self.sys.m.clone(), 1.0, r, c)
    }

    /// One Newmark step of length h from `s` in the current mode.
    fn trial(&mut self, s: &State, h: f64) -> Result<Trial, AnalysisError> {
        let (beta, gamma) = (0.25, 0.5);
        let t1 = s.t + h;
        let q_pred = &s.q + &s.v * h + &s.a * ((0.5 - beta) * h * h);
        let v_pred = &s.v + &s.a * ((1.0 - gamma) * h);
        let (f, ud) = self.force(t1);
        let eff = &self.sys.m + &self.sys.c * (gamma * h) + &self.sys.k * (beta * h * h);
        let r = f - &self.sys.c * &v_pred - &self.sys.k * &q_pred;
        let stuck = self.stuck();
        let c = DVector::from_iterator(stuck.len(), stuck.iter().map(|&e| -self.rate(e, &v_pred, &ud)));
        let (a1, lambda) = self.constrained(eff, gamma * h, r, c)?;
        let end = State { t: t1, q: q_pred + &a1 * (beta * h * h), v: v_pred + &a1 * (gamma * h), a: a1 };
        Ok(Trial { end, lambda })
    }

    /// The event function of element e after a trial: positive while its state holds.
    fn margin(&mut self, e: usize, tr: &Trial) -> f64 {
        match self.mode[e] {
            Slide::Slip(sense) => {
                let (_, ud) = self.inputs(tr.end.t);
                sense * self.rate(e, &tr.end.v, &ud)
            }
            Slide::Stuck => {
                let k = self.stuck().iter().position(|&x| x == e).unwrap_or(0);
                self.fr.magnitude[e] - tr.lambda[k].abs()
            }
        }
    }

    /// The initial states: elements moving at t = 0 slide, the others stick where they can.
    fn start(&mut self, s: &mut State) -> Result<(), AnalysisError> {
        let (_, ud) = self.inputs(s.t);
        for e in 0..self.mode.len() {
            let r = self.rate(e, &s.v, &ud);
            self.mode[e] = if r != 0.0 { Slide::Slip(r.signum()) } else { Slide::Stuck };
        }
        s.a = self.settle(s)?;
        Ok(())
    }

    /// Releases stuck elements that would need more than F (the furthest beyond first,
    /// sliding against the force that held them), then q̈ of the final states.
    fn settle(&mut self, s: &State) -> Result<DVector<f64>, AnalysisError> {
        for _ in 0..=self.mode.len() {
            let (a, lambda) = self.accel(s.t, &s.q, &s.v)?;
            let stuck = self.stuck();
            let worst = stuck
                .iter()
                .zip(&lambda)
                .map(|(&e, l)| (e, *l, l.abs() / self.fr.magnitude[e]))
                .filter(|(_, _, ratio)| *ratio > 1.0 + 1e-12)
                .max_by(|a, b| a.2.total_cmp(&b.2));
            match worst {
                // Held by λ beyond F: it slides so that friction (−F·s) pushes as λ did.
                Some((e, l, _)) => self.mode[e] = Slide::Slip(-l.signum()),
                None => return Ok(a),
            }
        }
        Err(AnalysisError::NoConvergence(format!("no consistent stick/slip state at t = {} s", s.t)))
    }

    /// Advances `s` to time `t1`, cutting the step at every event.
    fn advance(&mut self, s: &mut State, t1: f64) -> Result<(), AnalysisError> {
        let most = MAX_EVENTS_PER_STEP + 4 * self.mode.len();
        for _ in 0..most {
            let h = t1 - s.t;
            if h <= 1e-12 * t1.abs().max(1.0) * f64::EPSILON.sqrt() {
                return Ok(());
            }
            let tr = self.trial(s, h)?;
            // An element sliding on a held motion has no rate of its own to change sign (its
            // state changes with the stuck ones', in `settle`).
            let held = self.held_sliding();
            let crossing: Vec<(usize, f64)> =
                (0..self.mode.len()).filter(|&e| !held[e]).map(|e| (e, self.margin(e, &tr))).filter(|(_, m)| *m < 0.0).collect();
            if crossing.is_empty() {
                *s = tr.end;
                return Ok(());
            }
            // The earliest event of the step.
            let mut first: Option<(usize, f64)> = None;
            for (e, _) in crossing {
                let tau = self.locate(s, e, h)?;
                if first.is_none_or(|(_, t)| tau < t) {
                    first = Some((e, tau));
                }
            }
            let (e, tau) = first.unwrap_or((0, h));
            *s = self.trial(s, tau)?.end;
            self.switch(s, e)?;
        }
        Err(AnalysisError::NoConvergence(format!(
            "more than {most} stick/slip events in the step ending at t = {t1} s: the friction chatters; shorten --dt"
        )))
    }

    /// The substep τ ∈ (0, h] at which element e's margin reaches zero (Illinois).
    fn locate(&mut self, s: &State, e: usize, h: f64) -> Result<f64, AnalysisError> {
        let at_start = match self.mode[e] {
            Slide::Slip(sense) => {
                let (_, ud) = self.inputs(s.t);
                sense * self.rate(e, &s.v, &ud)
            }
            Slide::Stuck => {
                let (_, lambda) = self.accel(s.t, &s.q, &s.v)?;
                let k = self.stuck().iter().position(|&x| x == e).unwrap_or(0);
                self.fr.magnitude[e] - lambda[k].abs()
            }
        };
        let (mut lo, mut glo) = (0.0, at_start.max(0.0));
        let (mut hi, mut ghi) = (h, {
            let tr = self.trial(s, h)?;
            self.margin(e, &tr)
        });
        let mut side = 0;
        for _ in 0..100 {
            if hi - lo <= 1e-12 * h {
                break;
            }
            // Regula falsi kept inside the bracket (never a step of length 0).
            let guard = 1e-3 * (hi - lo);
            let mid = if glo == ghi { 0.5 * (lo + hi) } else { (lo * ghi - hi * glo) / (ghi - glo) }.clamp(lo + guard, hi - guard);
            let tr = self.trial(s, mid)?;
            let g = self.margin(e, &tr);
            if g >= 0.0 {
                (lo, glo) = (mid, g);
                if side == 1 {
                    ghi *= 0.5;
                }
                side = 1;
            } else {
                (hi, ghi) = (mid, g);
                if side == -1 {
                    glo *= 0.5;
                }
                side = -1;
            }
        }
        Ok(hi)
    }

    /// At element e's event: a stuck element breaks away, sliding so that friction pushes
    /// as the force that held it did; a sliding one sticks if it can, else slides the
    /// other way. Then every state is settled and q̈ recomputed.
    fn switch(&mut self, s: &mut State, e: usize) -> Result<(), AnalysisError> {
        if self.mode[e] == Slide::Stuck {
            let (_, lambda) = self.accel(s.t, &s.q, &s.v)?;
            let k = self.stuck().iter().position(|&x| x == e).unwrap_or(0);
            self.mode[e] = Slide::Slip(-lambda[k].signum());
        } else {
            self.mode[e] = Slide::Stuck;
            if self.fr.du.row(e).iter().all(|x| *x == 0.0) {
                // The event leaves Δ̇ within rounding of zero; sticking sets it to zero.
                self.project(s, e);
            }
            self.stick_the_dependent();
        }
        s.a = self.settle(s)?;
        Ok(())
    }

    /// Sticks every sliding element whose row lies in the span of the stuck ones' (an
    /// element on a motion the stuck ones hold: in parallel, or closing a loop): its rate
    /// is theirs, zero, so it stops with them, and [`Stepper::settle`] decides which of the
    /// group break away. Left sliding, it pushed its full F at rest and the stuck element
    /// beside it broke away and stuck again at every step.
    fn stick_the_dependent(&mut self) {
        for (k, held) in self.held_sliding().into_iter().enumerate() {
            if held {
                self.mode[k] = Slide::Stuck;
            }
        }
    }

    /// Which elements slide on a motion the stuck ones hold (their rows in the stuck rows'
    /// span): their rate is the stuck ones', zero, and only rounding moves it.
    fn held_sliding(&self) -> Vec<bool> {
        let mut span = Span::default();
        for e in self.stuck() {
            span.extend(self.fr.dq.row(e).transpose());
        }
        self.mode.iter().enumerate().map(|(k, m)| matches!(m, Slide::Slip(_)) && span.holds(&self.fr.dq.row(k).transpose())).collect()
    }

    /// Removes the residual rate of element e from q̇ (M-orthogonally, the least kinetic
    /// energy change), so that a stuck element starts exactly at rest.
    fn project(&mut self, s: &mut State, e: usize) {
        let g = self.fr.dq.row(e).transpose();
        let Some(minv_g) = self.sys.m.clone().lu().solve(&g) else { return };
        let denom = g.dot(&minv_g);
        if denom > 0.0 {
            let r = g.dot(&s.v);
            s.v -= minv_g * (r / denom);
        }
    }
}
