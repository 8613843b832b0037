//! The root finders of the quasi-linear analysis, on any [`Equations`]: Newton's method
//! with a halving line search on a merit of the residual against its terms, and
//! pseudo-arclength continuation in a scale parameter (the friction magnitudes from 0 to
//! 1), which passes folds where the solution turns back in the scale.

use super::mode::unpack;
use nalgebra::{DMatrix, DVector};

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

/// A system of equations in a state z and a continuation scale, as the solvers need it.
pub(super) trait Equations {
    /// The residual at `z`, scale `scale`.
    fn residual(&self, z: &DVector<f64>, scale: f64) -> DVector<f64>;
    /// Its Jacobian in z.
    fn jacobian(&self, z: &DVector<f64>, scale: f64) -> DMatrix<f64>;
    /// Its derivative in the scale.
    fn by_scale(&self, z: &DVector<f64>, scale: f64) -> DVector<f64>;
    /// The size of the terms of the balance rows and of the normalisation rows at `z`.
    fn row_scales(&self, z: &DVector<f64>, scale: f64) -> (f64, f64);
}

/// The solvers, for every [`Equations`].
pub(super) trait Solve: Equations {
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

impl<E: Equations> Solve for E {}
