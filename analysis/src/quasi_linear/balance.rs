//! The harmonic balance of a free oscillation with friction dampers at the state's own
//! amplitudes, as equations in the state (φ, λ) packed as 2N + 2 reals: its residual, its
//! exact Jacobian and its derivative in the friction scale, the scales of its rows; the
//! laws solved in it. [`super::solver`] solves it.

#[cfg(test)]
use super::mode::pack;
use super::mode::{QuasiMode, along, one_coordinate, unpack};
use super::solver::Equations;
use crate::amplitude::AmplitudeLaw;
use crate::{AnalysisError, Complex, Friction, Parametric, System};
use nalgebra::{DMatrix, DVector};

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

/// A law in the balance: its parameter is p0 + s·(p(X) − p0) at continuation scale s,
/// X = A·|w·φ|/|r·φ| its coordinate's amplitude in the state, p0 its value where the
/// matrices were assembled; they change by (p − p0)·(λ²M' + λC' + K').
#[derive(Debug, Clone)]
pub(super) struct LawTerm {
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
pub(super) fn law_terms(model: &dyn Parametric, values: &[f64], laws: &[AmplitudeLaw]) -> Result<Vec<LawTerm>, AnalysisError> {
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
pub(super) struct Balance<'s> {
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
    pub(super) fn new(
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
    pub(super) fn mode(&self, z: &DVector<f64>) -> QuasiMode {
        let (shape, root) = unpack(z);
        let damping = self.dampers(&shape, root, 1.0);
        let amplitude = self.amplitudes(&shape);
        let locked = self.describing(&shape, root, 1.0).iter().zip(&self.lock).map(|(cf, l)| *cf >= *l).collect();
        let laws = self.laws.iter().zip(self.law_shifts(&shape, 1.0)).map(|(t, d)| t.base + d).collect();
        QuasiMode { eigenvalue: root, shape, damping, amplitude, locked, lock: self.lock.clone(), laws }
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
}

impl Equations for Balance<'_> {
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

    /// The size of the balance's terms at state `z` (the scale of the rows of Z(λ)φ) and of
    /// the normalisation's (the amplitude).
    fn row_scales(&self, z: &DVector<f64>, scale: f64) -> (f64, f64) {
        let (shape, lam) = unpack(z);
        let dampers: f64 = self.dampers(&shape, lam, scale).iter().zip(&self.g).map(|(c, g)| c * g.norm_squared()).sum();
        let terms = (self.k.norm() + lam.norm() * (self.c.norm() + dampers) + lam.norm_sqr() * self.m.norm()) * shape.norm();
        (terms.max(f64::MIN_POSITIVE), self.amplitude)
    }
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
        let law =
            AmplitudeLaw::new((0, "p"), (2, "q2"), vec![(0.0, 1.0), (0.005, 2.0), (0.01, 5.0)], crate::amplitude::Interpolation::Linear)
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
