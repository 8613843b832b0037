//! The differential check of one compiled model through the whole pipeline: the
//! emitted kernel text, interpreted ([`crate::interp`]), equals the symbolic system
//! at random parameters; the listing read back ([`crate::listing_check`]) equals it
//! too; and the system satisfies Lagrange's equations built element by element from
//! the energies (model_spec::energy), which never form a matrix.

use crate::interp;
use crate::listing_check::{self, State};
use model_spec::Compiled;
use model_spec::energy::{State as EState, energies, virtual_work};

/// A small deterministic generator of test values (splitmix64).
#[derive(Debug, Clone)]
pub struct Values(u64);

impl Values {
    /// Values from a seed.
    pub fn new(seed: u64) -> Values {
        Values(seed)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// ±[0.1, 10], log-uniform in magnitude: never zero, so every division is defined.
    pub fn param(&mut self) -> f64 {
        let m = 10f64.powf(2.0 * self.unit() - 1.0);
        if self.unit() < 0.25 { -m } else { m }
    }

    /// n values in [−1, 1).
    pub fn state(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| 2.0 * self.unit() - 1.0).collect()
    }
}

/// Runs every check on `c` at parameter sets and states drawn from `seed`, for the
/// kernel of each layout (dense and sparse).
pub fn check(c: &Compiled, seed: u64) -> Result<(), String> {
    for layout in [codegen::Layout::Dense, codegen::Layout::Sparse] {
        check_layout(c, seed, layout).map_err(|e| format!("{layout:?} layout: {e}"))?;
    }
    Ok(())
}

fn check_layout(c: &Compiled, seed: u64, layout: codegen::Layout) -> Result<(), String> {
    let g = codegen::generate_with(c, "random.eom", layout);
    no_aliases(&g.kernel)?;
    let model = &c.model;
    let (n, nu) = (model.coords.len(), model.inputs.len());
    let mut v = Values::new(seed);
    for _ in 0..2 {
        let mut p: Vec<f64> = model.params.iter().map(|_| v.param()).collect();
        if model.symbol_values(&p).iter().any(|x| !x.is_finite()) {
            // A derived parameter outside its domain (a root of a negative): positive values.
            p.iter_mut().for_each(|x| *x = x.abs());
        }
        let lookup = |name: &str| model.param_index(name).map(|i| p[i]);
        let a = interp::assemble(&g.kernel, &lookup)?;
        let names = |s: &[model_spec::Symbol]| s.iter().map(|x| x.name.clone()).collect::<Vec<_>>();
        if a.coords != names(&model.coords) || a.inputs != names(&model.inputs) || a.params != names(&model.params) {
            return Err(format!("the kernel's COORDS/INPUTS/PARAMS differ from the model: {:?} {:?} {:?}", a.coords, a.inputs, a.params));
        }
        kernel_equals_symbolic(c, &a, &p)?;
        values_equal_assemble(&g.kernel, &a, &lookup)?;
        derivatives_are_exact(c, &g.kernel, &p)?;
        load_is_exact(c, &g.kernel, &p)?;
        outputs_are_exact(c, &g.kernel, &p)?;
        friction_is_exact(c, &g.kernel, &p)?;
        let s = State { q: [v.state(n), v.state(n), v.state(n)], u: [v.state(nu), v.state(nu)] };
        listing_check::check(c, &g.listing, &p, &s).map_err(|e| format!("listing: {e}"))?;
        lagrange(c, &a, &p, &s, &v.state(n))?;
        friction_power(c, &g.kernel, &p, &s)?;
    }
    Ok(())
}

/// `assemble_values` (its own expressions in either layout) interpreted gives `assemble`'s
/// entries bit for bit, zero outside its patterns.
fn values_equal_assemble(kernel: &str, a: &interp::Assembled, lookup: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<(), String> {
    let v = interp::assemble_values(kernel, lookup)?;
    for (k, (x, y)) in a.matrices.iter().zip(&v.matrices).enumerate() {
        if let Some(e) = (0..x.len()).find(|&e| x[e].to_bits() != y[e].to_bits()) {
            return Err(format!("assemble_values' {}[{e}] = {}, assemble's {}", interp::FIELDS[k], y[e], x[e]));
        }
    }
    Ok(())
}

/// No `let a = b;` between locals: a reviewer reads a name once, for one value.
fn no_aliases(kernel: &str) -> Result<(), String> {
    let alias = |l: &str| {
        l.trim()
            .strip_prefix("let ")
            .and_then(|r| r.strip_suffix(';'))
            .and_then(|r| r.split_once(" = "))
            .is_some_and(|(_, v)| v.starts_with("__") && v.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
    };
    match kernel.lines().find(|l| alias(l)) {
        Some(l) => Err(format!("a dead alias in the kernel: {}", l.trim())),
        None => Ok(()),
    }
}

/// The relative tolerance of a kernel value against its symbolic entry: 1e-12, times
/// 1 + the largest |x| of the model's sin(x) and cos(x) at `sv` — the kernel and the
/// symbolic side may round x an ulp apart (1/r^2 against r^-2), which the function
/// multiplies by up to |x| (a random draw with cos(1/r25²) failed at 1.25e-12).
pub fn tolerance(c: &Compiled, sv: &[f64]) -> f64 {
    use model_spec::derived::DerivedFunc;
    let angle = c
        .model
        .derived
        .iter()
        .filter(|d| matches!(d.func, DerivedFunc::Sin | DerivedFunc::Cos))
        .map(|d| d.arg.eval(sv).abs())
        .fold(0.0, f64::max);
    1e-12 * (1.0 + angle)
}

/// Every entry within [`tolerance`] of the term scale Σ|q·monomial| of the symbolic entry.
fn kernel_equals_symbolic(c: &Compiled, a: &interp::Assembled, p: &[f64]) -> Result<(), String> {
    let sys = &c.system;
    let names = c.model.symbol_names();
    let sv = c.model.symbol_values(p);
    let tol = tolerance(c, &sv);
    for (k, m) in [&sys.m, &sys.c, &sys.k, &sys.b0, &sys.b1].into_iter().enumerate() {
        for i in 0..m.rows() {
            for j in 0..m.cols() {
                let e = m.get(i, j);
                let (want, scale, got) = (e.eval(&sv), e.eval_abs(&sv), a.matrices[k][i * m.cols() + j]);
                // NaN on either side fails too.
                let close = (got - want).abs() <= tol * scale;
                if !close {
                    return Err(format!(
                        "kernel {}[{i}][{j}] = {got}, symbolic {want} ({}) at {p:?}",
                        interp::FIELDS[k],
                        e.display(&names)
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The emitted `assemble_derivative`, interpreted, equals the symbolic derivative of
/// every entry for every parameter (1e-12 of its term scale); and the symbolic
/// derivative equals central differences of the symbolic entries (extrapolated), which do
/// not use the derivative code at all (relative step 1e-5: truncation error ~1e-10 of the
/// entry's scale for the powers and sines a model has, rounding ~1e-11; near a pole, where
/// the truncation error stays larger, again at an eighth of the step).
fn derivatives_are_exact(c: &Compiled, kernel: &str, p: &[f64]) -> Result<(), String> {
    let lookup = |name: &str| c.model.param_index(name).map(|i| p[i]);
    let interpreted = interp::derivatives(kernel, &lookup)?;
    let names = c.model.symbol_names();
    let sv = c.model.symbol_values(p);
    let tol = tolerance(c, &sv);
    let angles: Vec<&model_spec::Poly> = c
        .model
        .derived
        .iter()
        .filter(|d| matches!(d.func, model_spec::derived::DerivedFunc::Sin | model_spec::derived::DerivedFunc::Cos))
        .map(|d| &d.arg)
        .collect();
    for (s, got) in interpreted.iter().enumerate() {
        // Every symbol's value with parameter s moved by d (derived ones recomputed).
        let at = |d: f64| {
            let mut q = p.to_vec();
            q[s] += d;
            c.model.symbol_values(&q)
        };
        // A large sin/cos argument turns through radians over a relative step of 1e-5 (a
        // deep-run draw with cos(f64/(r19² + r14)) did): the step is cut by eighths until
        // every argument moves by at most 0.02 rad across it.
        let mut h = 1e-5 * p[s].abs();
        while h > 1e-11 * p[s].abs() && {
            let (a, b) = (at(h), at(-h));
            angles.iter().any(|x| (x.eval(&a) - x.eval(&b)).abs() > 0.02)
        } {
            h /= 8.0;
        }
        let (up, down, up2, down2) = (at(h), at(-h), at(h / 2.0), at(-h / 2.0));
        for (k, (m, d)) in c.system.matrices().into_iter().zip(c.sensitivities[s].matrices()).enumerate() {
            for i in 0..m.rows() {
                for j in 0..m.cols() {
                    let (e, de) = (m.get(i, j), d.get(i, j));
                    let (want, scale) = (de.eval(&sv), de.eval_abs(&sv));
                    let g = got[k][i * m.cols() + j];
                    if (g - want).abs() > tol * scale {
                        return Err(format!(
                            "kernel ∂{}[{i}][{j}]/∂{} = {g}, symbolic {want} ({})",
                            interp::FIELDS[k],
                            names[s],
                            de.display(&names)
                        ));
                    }
                    // Richardson's extrapolation of two central differences: error O(h⁴), so
                    // that sin(250·r) moves by a few hundredths of a radian per step.
                    let (wide, narrow) = ((e.eval(&up) - e.eval(&down)) / (2.0 * h), (e.eval(&up2) - e.eval(&down2)) / h);
                    let mut fd = (4.0 * narrow - wide) / 3.0;
                    let entry_scale = e.eval_abs(&sv).max(e.eval_abs(&up)) / p[s].abs();
                    let tol = 1e-6 * (scale + entry_scale);
                    if (fd - want).abs() > tol {
                        // An entry near a pole (cos²(p/(N + r²)) with N + r² small) keeps a
                        // truncation error above the tolerance at this step: the same
                        // extrapolation at an eighth of it, where that error is 4096 times
                        // smaller and a wrong derivative is as wrong as before.
                        let at8 = |d: f64| at(d / 8.0);
                        let (w8, n8) = (
                            (e.eval(&at8(h)) - e.eval(&at8(-h))) / (h / 4.0),
                            (e.eval(&at8(h / 2.0)) - e.eval(&at8(-h / 2.0))) / (h / 8.0),
                        );
                        fd = (4.0 * n8 - w8) / 3.0;
                    }
                    if (fd - want).abs() > tol {
                        return Err(format!(
                            "symbolic ∂{}[{i}][{j}]/∂{} = {want} ({}), central difference {fd} of {}",
                            interp::FIELDS[k],
                            names[s],
                            de.display(&names),
                            e.display(&names)
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}

/// The emitted `assemble_load`, interpreted, equals the symbolic steady load.
fn load_is_exact(c: &Compiled, kernel: &str, p: &[f64]) -> Result<(), String> {
    let lookup = |name: &str| c.model.param_index(name).map(|i| p[i]);
    let got = interp::load(kernel, &lookup)?;
    let sv = c.model.symbol_values(p);
    for (i, q) in c.model.load.iter().enumerate() {
        let (want, scale) = (q.eval(&sv), q.eval_abs(&sv));
        if (got[i] - want).abs() > tolerance(c, &sv) * scale {
            return Err(format!("kernel load[{}] = {}, symbolic {want}", c.model.coords[i].name, got[i]));
        }
    }
    Ok(())
}

/// The emitted `assemble_outputs`, interpreted, equals the symbolic output matrices.
fn outputs_are_exact(c: &Compiled, kernel: &str, p: &[f64]) -> Result<(), String> {
    let lookup = |name: &str| c.model.param_index(name).map(|i| p[i]);
    let got = interp::outputs(kernel, &lookup)?;
    let sv = c.model.symbol_values(p);
    let (n, nu) = (c.model.coords.len(), c.model.inputs.len());
    for (r, o) in c.model.outputs.iter().enumerate() {
        for (k, (terms, cols)) in [(&o.cq, n), (&o.cv, n), (&o.ca, n), (&o.d, nu)].into_iter().enumerate() {
            let mut want = vec![0.0; cols];
            let mut scale = vec![0.0; cols];
            for (j, q) in terms {
                want[*j] = q.eval(&sv);
                scale[*j] = q.eval_abs(&sv);
            }
            for j in 0..cols {
                let g = got[k][r * cols + j];
                if (g - want[j]).abs() > tolerance(c, &sv) * scale[j] {
                    return Err(format!("kernel output {}[{k}][{j}] = {g}, symbolic {}", o.name, want[j]));
                }
            }
        }
    }
    Ok(())
}

/// The emitted `assemble_friction`, interpreted, equals the model's friction elements:
/// labels, magnitudes and the rows ∂Δ/∂q, ∂Δ/∂u (1e-12 of each term scale).
fn friction_is_exact(c: &Compiled, kernel: &str, p: &[f64]) -> Result<(), String> {
    let lookup = |name: &str| c.model.param_index(name).map(|i| p[i]);
    let got = interp::friction(kernel, &lookup)?;
    if got.labels != c.model.friction_labels() {
        return Err(format!("kernel FRICTIONS {:?}, model {:?}", got.labels, c.model.friction_labels()));
    }
    let sv = c.model.symbol_values(p);
    let (n, nu) = (c.model.coords.len(), c.model.inputs.len());
    let tol = tolerance(c, &sv);
    let close = |g: f64, q: &model_spec::Poly| (g - q.eval(&sv)).abs() <= tol * q.eval_abs(&sv);
    for (k, e) in c.model.frictions().enumerate() {
        let mut ok = close(got.f[k], &e.coef);
        let row = |terms: &[(usize, model_spec::Poly)], cols: usize, kernel: &[f64]| {
            (0..cols)
                .all(|j| terms.iter().find(|(i, _)| *i == j).map_or(kernel[k * cols + j] == 0.0, |(_, q)| close(kernel[k * cols + j], q)))
        };
        ok &= row(&e.delta.coords, n, &got.dq) && row(&e.delta.inputs, nu, &got.du);
        if !ok {
            return Err(format!("kernel friction {k} ({}) differs from the model's element at {p:?}: {got:?}", got.labels[k]));
        }
    }
    Ok(())
}

/// The power of the kernel's friction forces, −Σ F·sgn(Δ̇)·(∂Δ/∂q·q̇), equals minus the
/// dissipation Σ F·|Δ̇| summed element by element (model_spec::energy), for a state with
/// the inputs at rest (u̇ = 0, so that Δ̇ = ∂Δ/∂q·q̇ and nothing is fed in by a support).
fn friction_power(c: &Compiled, kernel: &str, p: &[f64], s: &State) -> Result<(), String> {
    let (n, nu) = (c.model.coords.len(), c.model.inputs.len());
    let lookup = |name: &str| c.model.param_index(name).map(|i| p[i]);
    let k = interp::friction(kernel, &lookup)?;
    let qd = &s.q[1];
    let rest = vec![0.0; nu];
    let mut power = 0.0;
    let mut scale = 0.0;
    for e in 0..k.f.len() {
        let rate: f64 = (0..n).map(|j| k.dq[e * n + j] * qd[j]).sum();
        let sgn = if rate == 0.0 { 0.0 } else { rate.signum() };
        power -= k.f[e] * sgn * rate;
        scale += k.f[e].abs() * (0..n).map(|j| (k.dq[e * n + j] * qd[j]).abs()).sum::<f64>();
    }
    let want = -energies(&c.model, p, EState { q: &s.q[0], qd, u: &s.u[0], ud: &rest }).friction;
    if (power - want).abs() > 1e-12 * scale.max(1e-300) {
        return Err(format!("the kernel's friction forces do {power} W, the elements dissipate {}", -want));
    }
    Ok(())
}

fn mat_vec(m: &[f64], cols: usize, x: &[f64], i: usize) -> f64 {
    (0..cols).map(|j| m[i * cols + j] * x[j]).sum()
}

/// δqᵀ(M q̈ + C q̇ + K q − B0 u − B1 u̇) = δT + δV + δD − δW, each variation taken from the
/// element-wise energies by central differences, exact for quadratic forms.
fn lagrange(c: &Compiled, a: &interp::Assembled, p: &[f64], s: &State, dq: &[f64]) -> Result<(), String> {
    let (n, nu) = (c.model.coords.len(), c.model.inputs.len());
    let [m, cm, k, b0, b1] = &a.matrices;
    let residual: Vec<f64> = (0..n)
        .map(|i| {
            mat_vec(m, n, &s.q[2], i) + mat_vec(cm, n, &s.q[1], i) + mat_vec(k, n, &s.q[0], i)
                - mat_vec(b0, nu, &s.u[0], i)
                - mat_vec(b1, nu, &s.u[1], i)
        })
        .collect();
    let lhs: f64 = dq.iter().zip(&residual).map(|(d, r)| d * r).sum();
    let shift = |x: &[f64], sign: f64| x.iter().zip(dq).map(|(a, d)| a + sign * d).collect::<Vec<f64>>();
    let e = |q: &[f64], qd: &[f64]| energies(&c.model, p, EState { q, qd, u: &s.u[0], ud: &s.u[1] });
    let (qp, qm) = (shift(&s.q[0], 1.0), shift(&s.q[0], -1.0));
    let (vp, vm) = (shift(&s.q[1], 1.0), shift(&s.q[1], -1.0));
    let (ap, am) = (shift(&s.q[2], 1.0), shift(&s.q[2], -1.0));
    let d_t = (e(&s.q[0], &ap).kinetic - e(&s.q[0], &am).kinetic) / 2.0;
    let d_v = (e(&qp, &s.q[1]).potential - e(&qm, &s.q[1]).potential) / 2.0;
    let d_d = (e(&s.q[0], &vp).dissipation - e(&s.q[0], &vm).dissipation) / 2.0;
    let d_w = virtual_work(&c.model, p, EState { q: &s.q[0], qd: &s.q[1], u: &s.u[0], ud: &s.u[1] }, dq);
    let rhs = d_t + d_v + d_d - d_w;
    if (lhs - rhs).abs() > 1e-9 * energy_scale(c, p, s, dq).max(1e-300) {
        return Err(format!(
            "Lagrange's equations fail: δqᵀ·residual = {lhs}, from the energies {rhs} (δT {d_t}, δV {d_v}, δD {d_d}, δW {d_w})"
        ));
    }
    Ok(())
}

/// Σ over elements of |coefficient|·|Δ|² (and |F|·|Δ| for forces) with every polynomial
/// and state value taken by magnitude: the scale of the rounding error of any of the
/// energies above, however much their terms cancel.
fn energy_scale(c: &Compiled, p: &[f64], s: &State, dq: &[f64]) -> f64 {
    let (n, nu) = (c.model.coords.len(), c.model.inputs.len());
    let q: Vec<f64> = (0..n).map(|i| s.q.iter().map(|v| v[i].abs()).sum::<f64>() + dq[i].abs()).collect();
    let u: Vec<f64> = (0..nu).map(|j| s.u.iter().map(|v| v[j].abs()).sum::<f64>()).collect();
    let p = &c.model.symbol_values(p);
    let lin = |terms: &[(usize, model_spec::Poly)], x: &[f64]| terms.iter().map(|(i, k)| k.eval_abs(p) * x[*i]).sum::<f64>();
    c.model
        .elements
        .iter()
        .map(|e| {
            let delta = lin(&e.delta.coords, &q) + lin(&e.delta.inputs, &u);
            match &e.kind {
                model_spec::ElementKind::Force(f) => {
                    (lin(&f.coords, &q) + lin(&f.coord_rates, &q) + lin(&f.inputs, &u) + lin(&f.input_rates, &u)) * delta
                }
                _ => e.coef.eval_abs(p) * delta * delta,
            }
        })
        .sum()
}
