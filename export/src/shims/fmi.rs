//! FMI 2.0 Model Exchange and Co-Simulation around one generated kernel (the sibling
//! module `kernel`) and its value references (the sibling `layout`). `eom export fmu`
//! copies this file verbatim into the FMU's scratch crate (export/src/fmu.rs); the
//! workspace compiles and drives it against bundled kernels in tests/tests/shims.rs, where
//! the functions are plain Rust (`cfg(test)`: no `no_mangle`, so two instances can link).
//!
//! No call panics into the host simulator: a failed check is an `fmi2Error` with a logged
//! message, and every entry point runs inside [`guard`], which turns a panic (a bug) into
//! `fmi2Fatal` instead of unwinding across the C boundary (the FMU is built with
//! `panic = "unwind"` for this).
//!
//! The linear model M q̈ + C q̇ + K q = B0 u + B1 u̇ becomes first-order without u̇ by
//! the state s = q̇ − M⁻¹B1 u: q̇ = s + M⁻¹B1 u and ṡ = M⁻¹(B0 u − C q̇ − K q). The states
//! are q and s; q̇ and the model's outputs without accelerations are outputs. Parameters
//! are tunable: setting one marks the factorised matrices stale, and the next evaluation
//! re-validates and re-assembles them. Co-Simulation integrates with classical RK4 in
//! sub-steps of at most `MAX_SUBSTEP` with the inputs held over the communication step.
//!
//! A set with amplitude laws (`LAWS`: a parameter that follows its instantaneous law
//! g(|q_coord|), from `eom export fmu` with a parameter file that gives it as a table)
//! re-assembles and re-solves the matrices at each evaluation of the derivatives; the
//! parameter's own value is then only its value at rest.
//!
//! A model with Coulomb friction (`kernel::NF > 0`) is Co-Simulation only: each sub-step
//! is Moreau's time-stepping of the stick–slip (a free step of the smooth forces, then
//! each element's friction impulse, at most F·h, found by projected Gauss–Seidel so that
//! the element sticks or slides against its rate) — first order in the step, and exactly
//! at rest where an element sticks; Model Exchange calls are refused.

// FMI's names are its own; the numeric loops index several arrays of one size at once.
#![allow(non_snake_case, clippy::needless_range_loop)]

use super::kernel;
use super::layout::*;
use core::ffi::{c_char, c_int, c_uint, c_void};

type Status = c_int;
const OK: Status = 0;
const ERROR: Status = 3;
/// fmi2Fatal: the instance is unusable (an internal error).
const FATAL: Status = 4;

/// Runs an entry point's body; a panic (a bug, never an input) becomes `fatal` instead of
/// unwinding into the host.
pub fn guard<T>(fatal: T, body: impl FnOnce() -> T) -> T {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(body)).unwrap_or(fatal)
}

/// The model has Coulomb friction elements: Co-Simulation only, stepped by Moreau's method.
const HAS_FRICTION: bool = kernel::NF != 0;

/// Why a value needs the matrices that are not there: the parameters were never validated.
const NOT_READY: &str = "the parameters have not been validated and factorised: call fmi2ExitInitializationMode (or a step) first";

/// Longest RK4 sub-step of `fmi2DoStep`, s.
const MAX_SUBSTEP: f64 = 5.0e-4;

type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`: only the logger and its environment are used.
#[repr(C)]
pub struct Callbacks {
    logger: Option<Logger>,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

impl Default for Callbacks {
    /// No callbacks at all (a host that takes no log).
    fn default() -> Callbacks {
        let null = core::ptr::null();
        Callbacks { logger: None, allocate: null, free: null, step_finished: null, env: core::ptr::null_mut() }
    }
}

/// One instance.
struct Instance {
    name: Vec<u8>,
    logger: Option<Logger>,
    env: *mut c_void,
    params: [f64; kernel::NP],
    u: [f64; kernel::NU],
    q: [f64; kernel::N],
    s: [f64; kernel::N],
    time: f64,
    /// M⁻¹K, M⁻¹C (N×N), M⁻¹B0, M⁻¹B1 (N×NU), row-major; `None` while stale.
    solved: Option<Solved>,
    /// C_q, C_v (NY×N), D (NY×NU) of the exported outputs.
    outputs: Option<OutputMatrices>,
    /// Past initialisation: a parameter change then keeps q̇ (not s) continuous.
    running: bool,
    /// The inputs at the end of the last communication step, and their rate over it (the
    /// support's rate a friction element sees).
    u_last: [f64; kernel::NU],
    u_rate: [f64; kernel::NU],
    /// q̇ and u when a parameter changed while running, until `ensure` re-expresses s
    /// = q̇ − M⁻¹B1·u with the new M⁻¹B1 (else the velocity would jump where B1 u ≠ 0).
    keep_qdot: Option<([f64; kernel::N], [f64; kernel::NU])>,
}

/// C_q, C_v, D of the kernel's outputs.
type OutputMatrices = ([[f64; kernel::N]; kernel::NY], [[f64; kernel::N]; kernel::NY], [[f64; kernel::NU]; kernel::NY]);

struct Solved {
    k: Vec<f64>,
    c: Vec<f64>,
    b0: Vec<f64>,
    b1: Vec<f64>,
    friction: Friction,
}

/// The friction elements at the current parameters: F, ∂Δ/∂q (NF×N), M⁻¹·∂Δ/∂qᵀ (N×NF)
/// ∂Δ/∂u (NF×NU) and the Delassus matrix W = ∂Δ/∂q·M⁻¹·∂Δ/∂qᵀ (NF×NF), row-major.
struct Friction {
    f: Vec<f64>,
    dq: Vec<f64>,
    du: Vec<f64>,
    minv_dqt: Vec<f64>,
    w: Vec<f64>,
}

impl Solved {
    /// M⁻¹ times K, C, B0, B1 and the friction elements at `p` (None: M singular).
    fn of(p: &kernel::Params) -> Option<Solved> {
        let mut x = kernel::Matrices::zeros();
        kernel::assemble(p, &mut x);
        let m = x.m.as_flattened();
        Some(Solved {
            k: solve(m, x.k.as_flattened(), kernel::N)?,
            c: solve(m, x.c.as_flattened(), kernel::N)?,
            b0: solve(m, x.b0.as_flattened(), kernel::NU)?,
            b1: solve(m, x.b1.as_flattened(), kernel::NU)?,
            friction: Friction::of(p, m)?,
        })
    }
}

/// The piecewise-linear table `t` ((x, value) pairs, x increasing) at `x`, constant outside.
fn interpolate(t: &[(f64, f64)], x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let (first, last) = (t[0], t[t.len() - 1]);
    if x <= first.0 {
        return first.1;
    }
    if x >= last.0 {
        return last.1;
    }
    let k = t.partition_point(|p| p.0 <= x);
    let ((x0, v0), (x1, v1)) = (t[k - 1], t[k]);
    v0 + (v1 - v0) * (x - x0) / (x1 - x0)
}

impl Friction {
    fn of(p: &kernel::Params, m: &[f64]) -> Option<Friction> {
        let (n, nf) = (kernel::N, kernel::NF);
        let (mut f, mut dq, mut du) = ([0.0; kernel::NF], [[0.0; kernel::N]; kernel::NF], [[0.0; kernel::NU]; kernel::NF]);
        kernel::assemble_friction(p, &mut f, &mut dq, &mut du);
        let (dq, du): (Vec<f64>, Vec<f64>) = (dq.as_flattened().to_vec(), du.as_flattened().to_vec());
        let dqt: Vec<f64> = (0..n * nf).map(|k| dq[(k % nf) * n + k / nf]).collect();
        let minv_dqt = solve(m, &dqt, nf)?;
        let w = (0..nf * nf).map(|k| (0..n).map(|i| dq[(k / nf) * n + i] * minv_dqt[i * nf + k % nf]).sum()).collect();
        Some(Friction { f: f.to_vec(), dq, du, minv_dqt, w })
    }
}

/// Solves M X = B for the columns of B (row-major, `cols` columns) by Gaussian elimination
/// with partial pivoting; `None` for a singular M.
fn solve(m: &[f64], b: &[f64], cols: usize) -> Option<Vec<f64>> {
    let n = kernel::N;
    let (mut a, mut x) = (m.to_vec(), b.to_vec());
    for p in 0..n {
        let piv = (p..n).max_by(|&i, &j| a[i * n + p].abs().total_cmp(&a[j * n + p].abs()))?;
        if a[piv * n + p] == 0.0 {
            return None;
        }
        for j in 0..n {
            a.swap(p * n + j, piv * n + j);
        }
        for j in 0..cols {
            x.swap(p * cols + j, piv * cols + j);
        }
        for i in p + 1..n {
            let f = a[i * n + p] / a[p * n + p];
            for j in p..n {
                a[i * n + j] -= f * a[p * n + j];
            }
            for j in 0..cols {
                x[i * cols + j] -= f * x[p * cols + j];
            }
        }
    }
    for p in (0..n).rev() {
        for j in 0..cols {
            let mut v = x[p * cols + j];
            for k in p + 1..n {
                v -= a[p * n + k] * x[k * cols + j];
            }
            x[p * cols + j] = v / a[p * n + p];
        }
    }
    Some(x)
}

impl Instance {
    fn log(&self, status: Status, message: &str) {
        if let Some(log) = self.logger {
            let mut msg = message.replace('%', "%%").into_bytes();
            msg.push(0);
            unsafe { log(self.env, self.name.as_ptr().cast(), status, c"eom".as_ptr(), c"%s".as_ptr(), msg.as_ptr()) };
        }
    }

    /// Validates the parameters and factorises the matrices if they are stale.
    fn ensure(&mut self) -> Result<(), String> {
        if self.solved.is_some() {
            return Ok(());
        }
        let p = kernel::Params::from_slice(&self.params).ok_or("parameter count")?;
        p.validate().map_err(|e| e.to_string())?;
        let solved = Solved::of(&p).ok_or_else(|| "the mass matrix is singular".to_string())?;
        let (mut cq, mut cv, mut ca, mut d) = (
            [[0.0; kernel::N]; kernel::NY],
            [[0.0; kernel::N]; kernel::NY],
            [[0.0; kernel::N]; kernel::NY],
            [[0.0; kernel::NU]; kernel::NY],
        );
        kernel::assemble_outputs(&p, &mut cq, &mut cv, &mut ca, &mut d);
        self.outputs = Some((cq, cv, d));
        if let Some((qd, u)) = self.keep_qdot.take() {
            for (i, s) in self.s.iter_mut().enumerate() {
                *s = qd[i] - (0..kernel::NU).map(|j| solved.b1[i * kernel::NU + j] * u[j]).sum::<f64>();
            }
        }
        self.solved = Some(solved);
        Ok(())
    }

    /// The factorised matrices, or why there are none.
    fn solved(&self) -> Result<&Solved, String> {
        self.solved.as_ref().ok_or_else(|| NOT_READY.to_string())
    }

    /// q̇ = s + M⁻¹B1 u.
    fn qdot(&self, s: &[f64; kernel::N]) -> Result<[f64; kernel::N], String> {
        let sv = self.solved()?;
        let mut out = *s;
        for (i, o) in out.iter_mut().enumerate() {
            for j in 0..kernel::NU {
                *o += sv.b1[i * kernel::NU + j] * self.u[j];
            }
        }
        Ok(out)
    }

    /// The matrices at displacement `q`: each amplitude law's parameter at its
    /// instantaneous value g(|q_coord|) (`LAWS`; such a parameter enters neither M nor
    /// B1, so q̇ = s + M⁻¹B1 u keeps its meaning); None without laws (the ensured ones hold).
    fn solved_at(&self, q: &[f64; kernel::N]) -> Option<Solved> {
        if LAWS.is_empty() {
            return None;
        }
        let mut values = self.params;
        for (param, coord, g) in LAWS {
            values[*param] = interpolate(g, q[*coord].abs());
        }
        Solved::of(&kernel::Params::from_slice(&values)?)
    }

    /// (q̇, ṡ) at the state (q, s) and the current inputs.
    fn derivatives(&self, q: &[f64; kernel::N], s: &[f64; kernel::N]) -> Result<([f64; kernel::N], [f64; kernel::N]), String> {
        let at_q = self.solved_at(q);
        let sv = match &at_q {
            Some(sv) => sv,
            None => self.solved()?,
        };
        let qd = self.qdot(s)?;
        let mut sd = [0.0; kernel::N];
        for (i, o) in sd.iter_mut().enumerate() {
            let mut v = 0.0;
            for j in 0..kernel::N {
                v -= sv.k[i * kernel::N + j] * q[j] + sv.c[i * kernel::N + j] * qd[j];
            }
            for j in 0..kernel::NU {
                v += sv.b0[i * kernel::NU + j] * self.u[j];
            }
            *o = v;
        }
        Ok((qd, sd))
    }

    /// One classical Runge–Kutta step of length h.
    fn rk4(&mut self, h: f64) -> Result<(), String> {
        let add = |a: &[f64; kernel::N], b: &[f64; kernel::N], f: f64| {
            let mut o = *a;
            o.iter_mut().zip(b).for_each(|(x, y)| *x += f * y);
            o
        };
        let (q, s) = (self.q, self.s);
        let (k1q, k1s) = self.derivatives(&q, &s)?;
        let (k2q, k2s) = self.derivatives(&add(&q, &k1q, h / 2.0), &add(&s, &k1s, h / 2.0))?;
        let (k3q, k3s) = self.derivatives(&add(&q, &k2q, h / 2.0), &add(&s, &k2s, h / 2.0))?;
        let (k4q, k4s) = self.derivatives(&add(&q, &k3q, h), &add(&s, &k3s, h))?;
        for i in 0..kernel::N {
            self.q[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
            self.s[i] += h / 6.0 * (k1s[i] + 2.0 * k2s[i] + 2.0 * k3s[i] + k4s[i]);
        }
        self.time += h;
        Ok(())
    }

    /// One sub-step of Moreau's time-stepping with the friction elements: the free step
    /// s* = s + h·ṡ(q, s), then impulses p (|p_e| ≤ F_e·h) that make each element's rate
    /// after the step zero where it can (stuck) and oppose it with F_e·h where not (slip),
    /// by projected Gauss–Seidel on the Delassus matrix; then q += h·q̇ (symplectic Euler).
    fn moreau(&mut self, h: f64) -> Result<(), String> {
        let (n, nf) = (kernel::N, kernel::NF);
        let (_, sd) = self.derivatives(&self.q, &self.s)?;
        let mut s = self.s;
        for i in 0..n {
            s[i] += h * sd[i];
        }
        let fr = &self.solved()?.friction;
        let qd = self.qdot(&s)?;
        // The rates after the free step; a support's rate is its input's change over the
        // previous communication step (the inputs are held within one).
        let nu = kernel::NU;
        let mut rate: Vec<f64> = (0..nf)
            .map(|e| {
                (0..n).map(|i| fr.dq[e * n + i] * qd[i]).sum::<f64>() + (0..nu).map(|j| fr.du[e * nu + j] * self.u_rate[j]).sum::<f64>()
            })
            .collect();
        let mut p = [0.0; kernel::NF];
        for _ in 0..200 {
            let mut moved: f64 = 0.0;
            for e in 0..nf {
                let wee = fr.w[e * nf + e];
                if wee <= 0.0 {
                    continue;
                }
                let cap = fr.f[e] * h;
                let next = (p[e] - rate[e] / wee).clamp(-cap, cap);
                let dp = next - p[e];
                if dp != 0.0 {
                    for (k, r) in rate.iter_mut().enumerate() {
                        *r += fr.w[k * nf + e] * dp;
                    }
                    p[e] = next;
                }
                moved = moved.max(dp.abs() / cap.max(f64::MIN_POSITIVE));
            }
            if moved < 1e-14 {
                break;
            }
        }
        for i in 0..n {
            s[i] += (0..nf).map(|e| fr.minv_dqt[i * nf + e] * p[e]).sum::<f64>();
        }
        let qd = self.qdot(&s)?;
        for i in 0..n {
            self.q[i] += h * qd[i];
        }
        self.s = s;
        self.time += h;
        Ok(())
    }

    /// The value of `vr`; `rates` holds (q̇, ṡ) once computed for this call of
    /// `fmi2GetReal`, so asking for many derived values costs one evaluation.
    fn get(&mut self, vr: usize, rates: &mut Option<([f64; kernel::N], [f64; kernel::N])>) -> Result<f64, String> {
        if self.keep_qdot.is_some() {
            // s awaits its re-expression under the new parameters.
            self.ensure()?;
        }
        if vr < VR_INPUT {
            return Ok(self.params[vr - VR_PARAM]);
        }
        if vr < VR_Q {
            return Ok(self.u[vr - VR_INPUT]);
        }
        if vr < VR_S {
            return Ok(self.q[vr - VR_Q]);
        }
        if vr < VR_DER_Q {
            return Ok(self.s[vr - VR_S]);
        }
        self.ensure()?;
        let (qd, sd) = match rates {
            Some(r) => *r,
            None => *rates.insert(self.derivatives(&self.q, &self.s)?),
        };
        if vr < VR_DER_S {
            return Ok(qd[vr - VR_DER_Q]);
        }
        if vr < VR_QD {
            return Ok(sd[vr - VR_DER_S]);
        }
        if vr < VR_Y {
            return Ok(qd[vr - VR_QD]);
        }
        let k = *EXPORTED_OUTPUTS.get(vr - VR_Y).ok_or_else(|| format!("no value reference {vr}"))?;
        let (cq, cv, d) = self.outputs.as_ref().ok_or(NOT_READY)?;
        let positions: f64 = cq[k].iter().zip(&self.q).map(|(c, q)| c * q).sum();
        let rates: f64 = cv[k].iter().zip(&qd).map(|(c, v)| c * v).sum();
        let inputs: f64 = d[k].iter().zip(&self.u).map(|(c, u)| c * u).sum();
        Ok(positions + rates + inputs)
    }

    fn set(&mut self, vr: usize, v: f64) -> Result<(), String> {
        if vr < VR_INPUT {
            if self.running && self.keep_qdot.is_none() && self.solved.is_some() {
                self.keep_qdot = Some((self.qdot(&self.s)?, self.u));
            }
            self.params[vr - VR_PARAM] = v;
            self.solved = None;
        } else if vr < VR_Q {
            self.u[vr - VR_INPUT] = v;
        } else if vr < VR_S {
            self.q[vr - VR_Q] = v;
        } else if vr < VR_DER_Q {
            self.s[vr - VR_S] = v;
            // A state set explicitly is the state; nothing to carry over.
            self.keep_qdot = None;
        } else {
            return Err(format!("value reference {vr} cannot be set"));
        }
        Ok(())
    }
}

unsafe fn instance<'a>(c: *mut c_void) -> Option<&'a mut Instance> {
    unsafe { c.cast::<Instance>().as_mut() }
}

/// Runs `f` on the instance `c` (null, or a pointer `fmi2Instantiate` returned, as FMI
/// requires of the host), logging an error as the FMU's message; a panic is `fmi2Fatal`.
fn with(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Result<(), String>) -> Status {
    let Some(inst) = (unsafe { instance(c) }) else { return ERROR };
    guard(FATAL, || match f(inst) {
        Ok(()) => OK,
        Err(e) => {
            inst.log(ERROR, &e);
            ERROR
        }
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub extern "C" fn fmi2SetDebugLogging(_c: *mut c_void, _on: c_int, _n: usize, _cats: *const *const c_char) -> Status {
    OK
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    _kind: c_int,
    guid: *const c_char,
    _resources: *const c_char,
    functions: *const Callbacks,
    _visible: c_int,
    _logging: c_int,
) -> *mut c_void {
    guard(core::ptr::null_mut(), || unsafe { instantiate(name, guid, functions) })
}

/// [`fmi2Instantiate`]'s body: the instance, or null if the GUID is not this FMU's.
unsafe fn instantiate(name: *const c_char, guid: *const c_char, functions: *const Callbacks) -> *mut c_void {
    let cb = unsafe { functions.as_ref() };
    let name_bytes = if name.is_null() { b"eom".to_vec() } else { unsafe { core::ffi::CStr::from_ptr(name) }.to_bytes().to_vec() };
    let inst = Instance {
        name: [name_bytes, vec![0]].concat(),
        logger: cb.and_then(|c| c.logger),
        env: cb.map_or(core::ptr::null_mut(), |c| c.env),
        params: START_PARAMS,
        u: [0.0; kernel::NU],
        q: [0.0; kernel::N],
        s: [0.0; kernel::N],
        time: 0.0,
        solved: None,
        outputs: None,
        running: false,
        keep_qdot: None,
        u_last: [0.0; kernel::NU],
        u_rate: [0.0; kernel::NU],
    };
    // black_box keeps the GUID's bytes whole in the binary, where the export checks them.
    if guid.is_null() || unsafe { core::ffi::CStr::from_ptr(guid) }.to_bytes() != core::hint::black_box(GUID.as_bytes()) {
        inst.log(ERROR, "the GUID does not match this FMU's modelDescription.xml");
        return core::ptr::null_mut();
    }
    Box::into_raw(Box::new(inst)).cast()
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        drop(unsafe { Box::from_raw(c.cast::<Instance>()) });
    }
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tol_defined: c_int,
    _tol: f64,
    start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> Status {
    with(c, |i| {
        i.time = start;
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, |_| Ok(()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, |i| {
        i.ensure()?;
        i.running = true;
        // The inputs as initialised: the first step's support rate is their change from here.
        i.u_last = i.u;
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, |_| Ok(()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, |i| {
        i.params = START_PARAMS;
        i.u = [0.0; kernel::NU];
        i.q = [0.0; kernel::N];
        i.s = [0.0; kernel::N];
        i.time = 0.0;
        i.solved = None;
        i.running = false;
        i.keep_qdot = None;
        i.u_last = [0.0; kernel::NU];
        i.u_rate = [0.0; kernel::NU];
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *mut f64) -> Status {
    if n > 0 && (vr.is_null() || value.is_null()) {
        return ERROR;
    }
    with(c, |i| {
        let mut rates = None;
        for k in 0..n {
            let v = i.get(unsafe { *vr.add(k) } as usize, &mut rates)?;
            unsafe { *value.add(k) = v };
        }
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, n: usize, value: *const f64) -> Status {
    if n > 0 && (vr.is_null() || value.is_null()) {
        return ERROR;
    }
    with(c, |i| {
        for k in 0..n {
            i.set(unsafe { *vr.add(k) } as usize, unsafe { *value.add(k) })?;
        }
        Ok(())
    })
}

/// Integer, Boolean and String variables: there are none.
fn none_of_this_type(c: *mut c_void, n: usize) -> Status {
    if n == 0 {
        return OK;
    }
    with(c, |_| Err("this FMU has only Real variables".into()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *mut c_int) -> Status {
    none_of_this_type(c, n)
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *const c_int) -> Status {
    none_of_this_type(c, n)
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *mut c_int) -> Status {
    none_of_this_type(c, n)
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *const c_int) -> Status {
    none_of_this_type(c, n)
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetString(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *mut *const c_char) -> Status {
    none_of_this_type(c, n)
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetString(c: *mut c_void, _vr: *const c_uint, n: usize, _v: *const *const c_char) -> Status {
    none_of_this_type(c, n)
}

/// FMU states, serialisation and directional derivatives are not offered (the model
/// description says so); a call is an error.
fn unsupported(c: *mut c_void, what: &str) -> Status {
    with(c, |_| Err(format!("{what} is not supported by this FMU")))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, _s: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2GetFMUstate")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, _s: *mut c_void) -> Status {
    unsupported(c, "fmi2SetFMUstate")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, _s: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2FreeFMUstate")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: *mut c_void, _s: *mut c_void, _n: *mut usize) -> Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SerializeFMUstate(c: *mut c_void, _s: *mut c_void, _b: *mut c_char, _n: usize) -> Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: *mut c_void, _b: *const c_char, _n: usize, _s: *mut *mut c_void) -> Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const c_uint,
    _nu: usize,
    _z: *const c_uint,
    _nz: usize,
    _dv: *const f64,
    _dz: *mut f64,
) -> Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

// ---- Model Exchange ---------------------------------------------------------------------

#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: c_int,
    terminate_simulation: c_int,
    nominals_changed: c_int,
    values_changed: c_int,
    next_event_time_defined: c_int,
    next_event_time: f64,
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Status {
    with(c, |_| Ok(()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Status {
    let mut changed = 0;
    let status = with(c, |i| {
        // A parameter changed at this event: s is re-expressed to keep q̇, so the
        // importer must read the states again.
        if i.keep_qdot.is_some() {
            i.ensure()?;
            changed = 1;
        }
        Ok(())
    });
    if let Some(info) = unsafe { info.as_mut() } {
        *info = EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_changed: 0,
            values_changed: changed,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
    }
    status
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Status {
    with(c, |_| Ok(()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set: c_int,
    enter_event: *mut c_int,
    terminate: *mut c_int,
) -> Status {
    unsafe {
        if !enter_event.is_null() {
            *enter_event = 0;
        }
        if !terminate.is_null() {
            *terminate = 0;
        }
    }
    with(c, |_| Ok(()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, t: f64) -> Status {
    with(c, |i| {
        i.time = t;
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: *mut c_void, x: *const f64, n: usize) -> Status {
    if n != 2 * kernel::N || x.is_null() {
        return with(c, |_| Err(format!("{n} continuous states given, the model has {}", 2 * kernel::N)));
    }
    with(c, |i| {
        let x = unsafe { core::slice::from_raw_parts(x, n) };
        i.q.copy_from_slice(&x[..kernel::N]);
        i.s.copy_from_slice(&x[kernel::N..]);
        i.keep_qdot = None;
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: *mut c_void, x: *mut f64, n: usize) -> Status {
    if n != 2 * kernel::N || x.is_null() {
        return with(c, |_| Err(format!("{n} continuous states asked, the model has {}", 2 * kernel::N)));
    }
    with(c, |i| {
        if i.keep_qdot.is_some() {
            i.ensure()?;
        }
        let x = unsafe { core::slice::from_raw_parts_mut(x, n) };
        x[..kernel::N].copy_from_slice(&i.q);
        x[kernel::N..].copy_from_slice(&i.s);
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, dx: *mut f64, n: usize) -> Status {
    if n != 2 * kernel::N || dx.is_null() {
        return with(c, |_| Err(format!("{n} derivatives asked, the model has {}", 2 * kernel::N)));
    }
    with(c, |i| {
        if HAS_FRICTION {
            return Err("a model with friction is Co-Simulation only: its derivatives are not continuous".into());
        }
        i.ensure()?;
        let (qd, sd) = i.derivatives(&i.q, &i.s)?;
        let dx = unsafe { core::slice::from_raw_parts_mut(dx, n) };
        dx[..kernel::N].copy_from_slice(&qd);
        dx[kernel::N..].copy_from_slice(&sd);
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: *mut c_void, _z: *mut f64, n: usize) -> Status {
    if n == 0 { with(c, |_| Ok(())) } else { with(c, |_| Err("this FMU has no event indicators".into())) }
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: *mut c_void, x: *mut f64, n: usize) -> Status {
    if !x.is_null() {
        unsafe { core::slice::from_raw_parts_mut(x, n) }.fill(1.0);
    }
    with(c, |_| Ok(()))
}

// ---- Co-Simulation ------------------------------------------------------------------------

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _o: *const c_int,
    _v: *const f64,
) -> Status {
    unsupported(c, "fmi2SetRealInputDerivatives")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _o: *const c_int,
    _v: *mut f64,
) -> Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, current: f64, h: f64, _no_set_prior: c_int) -> Status {
    with(c, |i| {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!("communication step {h} is not positive"));
        }
        i.ensure()?;
        i.time = current;
        let steps = (h / MAX_SUBSTEP).ceil().max(1.0) as usize;
        for j in 0..kernel::NU {
            i.u_rate[j] = (i.u[j] - i.u_last[j]) / h;
            i.u_last[j] = i.u[j];
        }
        for _ in 0..steps {
            if HAS_FRICTION {
                i.moreau(h / steps as f64)?;
            } else {
                i.rk4(h / steps as f64)?;
            }
        }
        i.time = current + h;
        if i.q.iter().chain(&i.s).any(|x| !x.is_finite()) {
            return Err(format!("the state is not finite at t = {} s", i.time));
        }
        Ok(())
    })
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    unsupported(c, "fmi2CancelStep")
}

/// Status queries: the FMU is never asynchronous.
#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, |_| Err("fmi2GetStatus: no asynchronous step".into()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Status {
    // fmi2LastSuccessfulTime = 2.
    if kind == 2 && !value.is_null() {
        return with(c, |i| {
            unsafe { *value = i.time };
            Ok(())
        });
    }
    with(c, |_| Err("fmi2GetRealStatus: only fmi2LastSuccessfulTime".into()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, |_| Err("fmi2GetIntegerStatus: none".into()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, _kind: c_int, _value: *mut c_int) -> Status {
    with(c, |_| Err("fmi2GetBooleanStatus: none".into()))
}

#[cfg_attr(not(test), unsafe(no_mangle))]
pub unsafe extern "C" fn fmi2GetStringStatus(c: *mut c_void, _kind: c_int, _value: *mut *const c_char) -> Status {
    with(c, |_| Err("fmi2GetStringStatus: none".into()))
}
