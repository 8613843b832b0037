//! Derived parameters: `sin`, `cos`, `sqrt` of parameter expressions and the reciprocal
//! of a sum, which no Laurent polynomial can hold.
//!
//! Each becomes a symbol of its own after the parameters (symbol `NP + i` for
//! `Model::derived[i]`), so the exact algebra, the derivation and the checks treat it as
//! an atom; the kernel computes it once per call from its argument, and the chain rule
//! carries sensitivities through it (∂ sin u/∂p = cos u · ∂u/∂p, so a sine always comes
//! with its cosine). Equal arguments share one atom: `1/(a + b)` and `2/(2*a + 2*b)` are
//! the same `inv(a + b)`.

use crate::diag::Span;
use crate::math;
use crate::poly::{AlgebraError, Poly};
use crate::rational::Rational;
use crate::units::Dim;

/// The function a derived parameter applies to its argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum DerivedFunc {
    /// sin u (u dimensionless)
    Sin,
    /// cos u (u dimensionless)
    Cos,
    /// √u (u ≥ 0; its unit's exponents even)
    Sqrt,
    /// 1/u (u ≠ 0; a sum: a single product is a Laurent monomial and needs no atom)
    Inv,
}

impl DerivedFunc {
    /// The name written in listings and in the kernel's `__math` calls.
    pub fn name(self) -> &'static str {
        match self {
            DerivedFunc::Sin => "sin",
            DerivedFunc::Cos => "cos",
            DerivedFunc::Sqrt => "sqrt",
            DerivedFunc::Inv => "inv",
        }
    }
}

/// One derived parameter: `func(arg)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Derived {
    /// The function.
    pub func: DerivedFunc,
    /// Its argument, in the parameters and the derived parameters before this one.
    pub arg: Poly,
    /// How it is shown, e.g. `sin(alpha)`, `inv(m1 + m2)`.
    pub name: String,
    /// An identifier fragment for the kernel's temporaries, e.g. `sin_alpha`.
    pub label: String,
    /// Its unit.
    pub dim: Dim,
    /// Where it is first written.
    pub span: Span,
    /// The symbol of the cosine of a sine's argument, or of the sine of a cosine's.
    pub partner: Option<u32>,
}

impl Derived {
    /// Its value for the value `arg` of its argument (NaN outside the function's domain,
    /// ±∞ for the reciprocal of zero).
    pub fn value(&self, arg: f64) -> f64 {
        match self.func {
            DerivedFunc::Sin => math::sin(arg),
            DerivedFunc::Cos => math::cos(arg),
            DerivedFunc::Sqrt => math::sqrt(arg),
            DerivedFunc::Inv => 1.0 / arg,
        }
    }

    /// d func(u)/du as a polynomial in the symbols, for this quantity's own symbol `own`.
    fn slope(&self, own: u32) -> Result<Poly, AlgebraError> {
        let partner = || Poly::symbol(self.partner.unwrap_or(own));
        match self.func {
            DerivedFunc::Sin => Ok(partner()),
            DerivedFunc::Cos => partner().neg(),
            DerivedFunc::Sqrt => Poly::symbol(own).pow(-1)?.scale(Rational::new(1, 2)?),
            DerivedFunc::Inv => Poly::symbol(own).pow(2)?.neg(),
        }
    }
}

/// For each derived parameter, its non-zero derivatives `(parameter, d/dp)`.
pub type Chains = Vec<Vec<(u32, Poly)>>;

/// The values of every symbol: the parameters, then each derived parameter from them.
pub fn symbol_values(params: &[f64], derived: &[Derived]) -> Vec<f64> {
    let mut vals = params.to_vec();
    for d in derived {
        let v = d.value(d.arg.eval(&vals));
        vals.push(v);
    }
    vals
}

/// d(derived i)/d(parameter p) for every derived parameter, as the non-zero `(p, poly)`
/// pairs, by the chain rule in declaration order (an argument holds only earlier
/// symbols). An error names the symbol whose derivative overflowed.
pub fn chains(params: usize, derived: &[Derived]) -> Result<Chains, (u32, AlgebraError)> {
    let mut out: Vec<Vec<(u32, Poly)>> = Vec::with_capacity(derived.len());
    for (i, d) in derived.iter().enumerate() {
        let own = (params + i) as u32;
        let inner = total_derivatives(&d.arg, params, &out).map_err(|e| (own, e.1))?;
        let slope = d.slope(own).map_err(|e| (own, e))?;
        let mut mine = Vec::with_capacity(inner.len());
        for (p, du) in inner {
            mine.push((p, slope.mul(&du).map_err(|e| (own, e))?));
        }
        out.push(mine);
    }
    Ok(out)
}

/// dP/dp for every parameter p that `poly` depends on (directly or through derived
/// parameters, whose `chains` are given), as non-zero `(p, poly)` pairs in order of p.
pub fn total_derivatives(poly: &Poly, params: usize, chains: &[Vec<(u32, Poly)>]) -> Result<Vec<(u32, Poly)>, (u32, AlgebraError)> {
    let mut acc: std::collections::BTreeMap<u32, Poly> = std::collections::BTreeMap::new();
    for s in poly.symbols() {
        let partial = poly.derivative(s).map_err(|e| (s, e))?;
        if (s as usize) < params {
            let slot = acc.entry(s).or_default();
            slot.add_assign(&partial).map_err(|e| (s, e))?;
        } else {
            for (p, da) in &chains[s as usize - params] {
                let term = partial.mul(da).map_err(|e| (*p, e))?;
                acc.entry(*p).or_default().add_assign(&term).map_err(|e| (*p, e))?;
            }
        }
    }
    Ok(acc.into_iter().filter(|(_, d)| !d.is_zero()).collect())
}
