//! Canonical Laurent polynomials in named parameters with exact rational coefficients.
//!
//! A [`Poly`] is a finite sum `Σ q · p1^e1 · p2^e2 …` with `q` rational and the
//! exponents `e` non-zero integers, possibly negative. The representation is
//! canonical (sorted monomials, no zero coefficients, no zero exponents), so two
//! equal expressions are equal as values, compare with `==`, and print identically.
//! Symbols are indices into the owner's parameter table; printing takes the names.

use crate::rational::{Overflow, Rational};
use std::collections::BTreeMap;
use std::fmt;

/// Largest number of terms a polynomial may hold; past it an expansion is refused
/// instead of exhausting memory on an input such as `(a + b + c + d)^60`.
pub const MAX_TERMS: usize = 4096;

/// Why an algebraic operation was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgebraError {
    /// A coefficient or exponent left the range of exact integers.
    Overflow,
    /// Division by zero, or by something that is not a single monomial.
    NotMonomial,
    /// A negative power of a sum, which is not a Laurent polynomial.
    NegativePowerOfSum,
    /// The expansion would exceed [`MAX_TERMS`] terms.
    TooLarge,
    /// The arithmetic under [`metered`] passed its budget of term operations.
    WorkBudget,
}

impl From<Overflow> for AlgebraError {
    fn from(_: Overflow) -> Self {
        AlgebraError::Overflow
    }
}

impl fmt::Display for AlgebraError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AlgebraError::Overflow => "exact arithmetic overflowed 128-bit integers",
            AlgebraError::NotMonomial => "division by zero or by a sum",
            AlgebraError::NegativePowerOfSum => "negative power of a sum",
            AlgebraError::TooLarge => "expansion has too many terms",
            AlgebraError::WorkBudget => "the model's expansions passed the bound on exact arithmetic work",
        })
    }
}

impl std::error::Error for AlgebraError {}

thread_local! {
    /// (term operations done, budget) of the [`metered`] run on this thread.
    static METER: std::cell::Cell<(u64, u64)> = const { std::cell::Cell::new((0, u64::MAX)) };
}

/// Runs `f` allowing at most `budget` term operations of polynomial arithmetic on this
/// thread (each term added to a polynomial counts one, so a product of an m-term and an
/// n-term polynomial costs m·n); past the budget every operation fails with
/// [`AlgebraError::WorkBudget`]. Returns f's result and the operations it did. Why:
/// a result can be small while the work is not (a 511-term polynomial squared in 1,000
/// unused `let`s took minutes); the budget bounds the time of any compile. Nested runs
/// count toward the outer one.
pub fn metered<T>(budget: u64, f: impl FnOnce() -> T) -> (T, u64) {
    /// Restores the outer meter, adding this run's work to it, even if `f` panics.
    struct Restore((u64, u64));
    impl Drop for Restore {
        fn drop(&mut self) {
            let (outer_done, outer_budget) = self.0;
            METER.with(|m| m.set((outer_done.saturating_add(m.get().0), outer_budget)));
        }
    }
    let restore = Restore(METER.with(|m| m.replace((0, budget))));
    let r = f();
    let done = METER.with(|m| m.get().0);
    drop(restore);
    (r, done)
}

/// Counts one term operation against the budget of the [`metered`] run.
fn charge() -> Result<(), AlgebraError> {
    METER.with(|m| {
        let (done, budget) = m.get();
        if done >= budget {
            return Err(AlgebraError::WorkBudget);
        }
        m.set((done + 1, budget));
        Ok(())
    })
}

/// A product of symbols with non-zero integer exponents, sorted by symbol.
///
/// Ordered lexicographically on exponent vectors, higher powers first
/// (`a^2 < a*b < a < b^2 < b < 1 < 1/a`), the order terms print in.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct Monomial(Vec<(u32, i32)>);

impl Ord for Monomial {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        use std::cmp::Ordering;
        let (mut i, mut j) = (0, 0);
        loop {
            // Exponent of the next symbol present in either; absent means 0.
            let (sa, sb) = (self.0.get(i).map(|f| f.0), o.0.get(j).map(|f| f.0));
            let sym = match (sa, sb) {
                (None, None) => return Ordering::Equal,
                (Some(a), None) => a,
                (None, Some(b)) => b,
                (Some(a), Some(b)) => a.min(b),
            };
            let ea = if sa == Some(sym) {
                i += 1;
                self.0[i - 1].1
            } else {
                0
            };
            let eb = if sb == Some(sym) {
                j += 1;
                o.0[j - 1].1
            } else {
                0
            };
            match eb.cmp(&ea) {
                Ordering::Equal => continue,
                other => return other,
            }
        }
    }
}

impl PartialOrd for Monomial {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Monomial {
    /// The empty product, 1.
    pub fn one() -> Monomial {
        Monomial(Vec::new())
    }

    /// A single symbol to the first power.
    pub fn symbol(s: u32) -> Monomial {
        Monomial(vec![(s, 1)])
    }

    /// `(symbol, exponent)` pairs, sorted by symbol, exponents non-zero.
    pub fn factors(&self) -> &[(u32, i32)] {
        &self.0
    }

    /// Is this the empty product?
    pub fn is_one(&self) -> bool {
        self.0.is_empty()
    }

    fn mul(&self, o: &Monomial) -> Result<Monomial, AlgebraError> {
        let (mut i, mut j) = (0, 0);
        let mut out = Vec::with_capacity(self.0.len() + o.0.len());
        while i < self.0.len() || j < o.0.len() {
            match (self.0.get(i), o.0.get(j)) {
                (Some(&(a, ea)), Some(&(b, eb))) if a == b => {
                    let e = ea.checked_add(eb).ok_or(AlgebraError::Overflow)?;
                    if e != 0 {
                        out.push((a, e));
                    }
                    i += 1;
                    j += 1;
                }
                (Some(&(a, ea)), Some(&(b, _))) if a < b => {
                    out.push((a, ea));
                    i += 1;
                }
                (Some(_), Some(&(b, eb))) => {
                    out.push((b, eb));
                    j += 1;
                }
                (Some(&x), None) => {
                    out.push(x);
                    i += 1;
                }
                (None, Some(&x)) => {
                    out.push(x);
                    j += 1;
                }
                (None, None) => unreachable!("loop condition"),
            }
        }
        Ok(Monomial(out))
    }

    fn pow(&self, n: i32) -> Result<Monomial, AlgebraError> {
        if n == 0 {
            return Ok(Monomial::one());
        }
        let f =
            self.0.iter().map(|&(s, e)| e.checked_mul(n).map(|e| (s, e)).ok_or(AlgebraError::Overflow)).collect::<Result<Vec<_>, _>>()?;
        Ok(Monomial(f))
    }

    /// Evaluates the product for symbol values `vals[symbol]`.
    pub fn eval(&self, vals: &[f64]) -> f64 {
        self.0.iter().map(|&(s, e)| vals[s as usize].powi(e)).product()
    }
}

/// A canonical Laurent polynomial; see the module documentation.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Poly {
    terms: BTreeMap<Monomial, Rational>,
}

impl Poly {
    /// The zero polynomial.
    pub const fn zero() -> Poly {
        Poly { terms: BTreeMap::new() }
    }

    /// A rational constant.
    pub fn constant(q: Rational) -> Poly {
        Poly::term(q, Monomial::one())
    }

    /// An integer constant.
    pub fn int(n: i64) -> Poly {
        Poly::constant(Rational::int(n))
    }

    /// A single symbol.
    pub fn symbol(s: u32) -> Poly {
        Poly::term(Rational::ONE, Monomial::symbol(s))
    }

    /// `q · m` (zero when `q` is zero).
    pub fn term(q: Rational, m: Monomial) -> Poly {
        let mut terms = BTreeMap::new();
        if !q.is_zero() {
            terms.insert(m, q);
        }
        Poly { terms }
    }

    /// Is this exactly zero?
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The constant value, if the polynomial has no symbols.
    pub fn as_constant(&self) -> Option<Rational> {
        match self.terms.len() {
            0 => Some(Rational::ZERO),
            1 => self.terms.get(&Monomial::one()).copied(),
            _ => None,
        }
    }

    /// The single `(coefficient, monomial)` if there is exactly one term.
    pub fn as_monomial(&self) -> Option<(Rational, &Monomial)> {
        if self.terms.len() == 1 { self.terms.iter().next().map(|(m, q)| (*q, m)) } else { None }
    }

    /// Terms in canonical order.
    pub fn terms(&self) -> impl Iterator<Item = (&Monomial, Rational)> {
        self.terms.iter().map(|(m, q)| (m, *q))
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Is this the zero polynomial (no terms)?
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// This polynomial with every power `c^e`, e ≥ 2, of the symbol `c` written as
    /// `c^(e mod 2)·(1 − s²)^(e div 2)`: the identity sin²u + cos²u = 1 for `c` = cos u
    /// and `s` = sin u. Negative powers are left as they are.
    pub fn with_squares_of(&self, c: u32, s: u32) -> Result<Poly, AlgebraError> {
        let one_minus_s2 = Poly::int(1).sub(&Poly::symbol(s).pow(2)?)?;
        let mut out = Poly::zero();
        for (m, q) in self.terms() {
            let e = m.0.iter().find(|f| f.0 == c).map_or(0, |f| f.1);
            if e < 2 {
                out.add_assign(&Poly::term(q, m.clone()))?;
                continue;
            }
            let rest = Monomial(m.0.iter().map(|&(x, y)| (x, if x == c { e % 2 } else { y })).filter(|f| f.1 != 0).collect());
            out.add_assign(&Poly::term(q, rest).mul(&one_minus_s2.pow(e / 2)?)?)?;
        }
        Ok(out)
    }

    /// Symbols that occur, sorted and deduplicated.
    pub fn symbols(&self) -> Vec<u32> {
        let mut s: Vec<u32> = self.terms.keys().flat_map(|m| m.0.iter().map(|f| f.0)).collect();
        s.sort_unstable();
        s.dedup();
        s
    }

    fn add_term(&mut self, m: Monomial, q: Rational) -> Result<(), AlgebraError> {
        use std::collections::btree_map::Entry;
        charge()?;
        match self.terms.entry(m) {
            Entry::Vacant(v) => {
                if !q.is_zero() {
                    v.insert(q);
                }
            }
            Entry::Occupied(mut o) => {
                let s = o.get().checked_add(q)?;
                if s.is_zero() {
                    o.remove();
                } else {
                    *o.get_mut() = s;
                }
            }
        }
        if self.terms.len() > MAX_TERMS {
            return Err(AlgebraError::TooLarge);
        }
        Ok(())
    }

    /// Exact partial derivative ∂/∂s: each term `q·s^e·rest` becomes `q·e·s^(e−1)·rest`.
    pub fn derivative(&self, s: u32) -> Result<Poly, AlgebraError> {
        let mut out = Poly::zero();
        for (m, q) in &self.terms {
            let Some(k) = m.0.iter().position(|f| f.0 == s) else { continue };
            let e = m.0[k].1;
            let mut f = m.0.clone();
            if e == 1 {
                f.remove(k);
            } else {
                f[k].1 = e - 1;
            }
            out.add_term(Monomial(f), q.checked_mul(Rational::int(i64::from(e)))?)?;
        }
        Ok(out)
    }

    /// Exact sum.
    pub fn add(&self, o: &Poly) -> Result<Poly, AlgebraError> {
        let mut out = self.clone();
        out.add_assign(o)?;
        Ok(out)
    }

    /// `self += o` exactly, without copying `self` (long sums stay linear in their length).
    pub fn add_assign(&mut self, o: &Poly) -> Result<(), AlgebraError> {
        for (m, q) in &o.terms {
            self.add_term(m.clone(), *q)?;
        }
        Ok(())
    }

    /// Exact difference.
    pub fn sub(&self, o: &Poly) -> Result<Poly, AlgebraError> {
        self.add(&o.neg()?)
    }

    /// Exact negation.
    pub fn neg(&self) -> Result<Poly, AlgebraError> {
        let mut terms = BTreeMap::new();
        for (m, q) in &self.terms {
            terms.insert(m.clone(), q.checked_neg()?);
        }
        Ok(Poly { terms })
    }

    /// Exact product.
    pub fn mul(&self, o: &Poly) -> Result<Poly, AlgebraError> {
        if self.terms.len().saturating_mul(o.terms.len()) > MAX_TERMS * 64 {
            return Err(AlgebraError::TooLarge);
        }
        let mut out = Poly::zero();
        for (ma, qa) in &self.terms {
            for (mb, qb) in &o.terms {
                out.add_term(ma.mul(mb)?, qa.checked_mul(*qb)?)?;
            }
        }
        Ok(out)
    }

    /// Product with a rational.
    pub fn scale(&self, q: Rational) -> Result<Poly, AlgebraError> {
        self.mul(&Poly::constant(q))
    }

    /// Integer power; a negative power is allowed only for a single monomial.
    pub fn pow(&self, n: i32) -> Result<Poly, AlgebraError> {
        if n == 0 {
            return Ok(Poly::int(1));
        }
        if let Some((q, m)) = self.as_monomial() {
            return Ok(Poly::term(q.checked_pow(n)?, m.pow(n)?));
        }
        if self.is_zero() {
            return if n > 0 { Ok(Poly::zero()) } else { Err(AlgebraError::NotMonomial) };
        }
        if n < 0 {
            return Err(AlgebraError::NegativePowerOfSum);
        }
        let (mut acc, mut base, mut e) = (Poly::int(1), self.clone(), n as u32);
        while e > 0 {
            if e & 1 == 1 {
                acc = acc.mul(&base)?;
            }
            e >>= 1;
            if e > 0 {
                base = base.mul(&base)?;
            }
        }
        Ok(acc)
    }

    /// Division by a non-zero single monomial (the only division that stays a Laurent polynomial).
    pub fn div(&self, o: &Poly) -> Result<Poly, AlgebraError> {
        let (q, m) = o.as_monomial().ok_or(AlgebraError::NotMonomial)?;
        self.mul(&Poly::term(q.checked_recip()?, m.pow(-1)?))
    }

    /// Numeric value for symbol values `vals[symbol]`.
    pub fn eval(&self, vals: &[f64]) -> f64 {
        self.terms.iter().map(|(m, q)| q.to_f64() * m.eval(vals)).sum()
    }

    /// Σ |q|·|monomial|: the scale against which rounding error of [`Poly::eval`] is judged.
    pub fn eval_abs(&self, vals: &[f64]) -> f64 {
        self.terms.iter().map(|(m, q)| q.to_f64().abs() * m.eval(vals).abs()).sum()
    }

    /// Renders with the given symbol names, e.g. `a^2/4 - 2*b*c/d + 1`.
    pub fn display<'a>(&'a self, names: &'a [String]) -> PolyDisplay<'a> {
        PolyDisplay { poly: self, names }
    }
}

impl fmt::Debug for Poly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<String> = (0..=self.symbols().last().copied().unwrap_or(0)).map(|i| format!("p{i}")).collect();
        write!(f, "{}", self.display(&names))
    }
}

/// [`Poly`] rendered with names; see [`Poly::display`].
#[derive(Debug)]
pub struct PolyDisplay<'a> {
    poly: &'a Poly,
    names: &'a [String],
}

fn factor(names: &[String], s: u32, e: i32) -> String {
    let name = names.get(s as usize).map_or("?", String::as_str);
    if e == 1 { name.to_string() } else { format!("{name}^{e}") }
}

impl fmt::Display for PolyDisplay<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.poly.is_zero() {
            return f.write_str("0");
        }
        // Constant term last reads naturally ("a + 1"); the rest in canonical order.
        let mut terms: Vec<_> = self.poly.terms.iter().filter(|(m, _)| !m.is_one()).collect();
        terms.extend(self.poly.terms.iter().filter(|(m, _)| m.is_one()));
        for (i, (m, q)) in terms.into_iter().enumerate() {
            let neg = q.is_negative();
            match (i, neg) {
                (0, true) => f.write_str("-")?,
                (0, false) => {}
                (_, true) => f.write_str(" - ")?,
                (_, false) => f.write_str(" + ")?,
            }
            let num = q.numer().unsigned_abs();
            let den = q.denom().unsigned_abs();
            let mut top: Vec<String> = Vec::new();
            let mut bottom: Vec<String> = Vec::new();
            if num != 1 || m.0.iter().all(|&(_, e)| e < 0) {
                top.push(num.to_string());
            }
            if den != 1 {
                bottom.push(den.to_string());
            }
            for &(s, e) in &m.0 {
                if e > 0 { top.push(factor(self.names, s, e)) } else { bottom.push(factor(self.names, s, -e)) }
            }
            f.write_str(&top.join("*"))?;
            match bottom.len() {
                0 => {}
                1 => write!(f, "/{}", bottom[0])?,
                _ => write!(f, "/({})", bottom.join("*"))?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["a", "b", "c"].iter().map(|s| s.to_string()).collect()
    }

    /// d/da (a²b + 3/a − 2c + 5) = 2ab − 3/a²; d/dc = −2; d/db = a²; and a central
    /// difference of the value agrees with the derivative's value.
    #[test]
    fn derivative_is_exact_and_matches_a_difference() {
        let (a, b, c) = (Poly::symbol(0), Poly::symbol(1), Poly::symbol(2));
        let p = a.pow(2).unwrap().mul(&b).unwrap();
        let p = p.add(&a.pow(-1).unwrap().scale(Rational::int(3)).unwrap()).unwrap();
        let p = p.sub(&c.scale(Rational::int(2)).unwrap()).unwrap().add(&Poly::int(5)).unwrap();
        let want = a.mul(&b).unwrap().scale(Rational::int(2)).unwrap().sub(&a.pow(-2).unwrap().scale(Rational::int(3)).unwrap()).unwrap();
        assert_eq!(p.derivative(0).unwrap(), want);
        assert_eq!(p.derivative(2).unwrap(), Poly::int(-2));
        assert_eq!(p.derivative(1).unwrap(), a.pow(2).unwrap());
        assert!(Poly::int(7).derivative(0).unwrap().is_zero());
        let x = [1.3, -0.7, 2.0];
        let h = 1e-6;
        let f = |d: f64| p.eval(&[x[0] + d, x[1], x[2]]);
        let fd = (f(h) - f(-h)) / (2.0 * h);
        let exact = p.derivative(0).unwrap().eval(&x);
        assert!((fd - exact).abs() < 1e-6 * exact.abs().max(1.0), "{fd} vs {exact}");
    }

    /// `Σ_{i<n} x^i` over symbol 0: n distinct terms.
    fn powers(n: i32) -> Poly {
        let mut p = Poly::zero();
        for i in 0..n {
            p.add_assign(&Poly::symbol(0).pow(i).unwrap()).unwrap();
        }
        p
    }

    #[test]
    fn size_limits_are_exact() {
        // Exactly MAX_TERMS terms are allowed, one more is not.
        let full = powers(MAX_TERMS as i32);
        assert_eq!(full.len(), MAX_TERMS);
        let mut over = full.clone();
        assert_eq!(over.add_assign(&Poly::symbol(1)), Err(AlgebraError::TooLarge));
        // A product of exactly MAX_TERMS·64 term pairs is formed (512 × 512, 1023 terms).
        let p512 = powers(512);
        assert_eq!(p512.mul(&p512).unwrap().len(), 1023);
        assert_eq!(p512.mul(&powers(513)), Err(AlgebraError::TooLarge));
        // p¹ needs no squaring of p (600² pairs would exceed the limit).
        let p600 = powers(600);
        assert_eq!(p600.pow(1).unwrap(), p600);
    }

    #[test]
    fn constants_and_emptiness() {
        assert_eq!(Poly::zero().as_constant(), Some(Rational::ZERO));
        assert_eq!(Poly::int(3).as_constant(), Some(Rational::int(3)));
        assert_eq!(Poly::symbol(0).as_constant(), None);
        assert!(Poly::zero().is_empty() && !Poly::int(3).is_empty());
        assert_eq!((Poly::zero().len(), Poly::symbol(0).add(&Poly::int(1)).unwrap().len()), (0, 2));
    }

    #[test]
    fn monomial_order_is_total_and_partial_order_agrees() {
        let ms = [Monomial::one(), Monomial::symbol(0), Monomial::symbol(1), Monomial::symbol(0).mul(&Monomial::symbol(1)).unwrap()];
        for a in &ms {
            for b in &ms {
                assert_eq!(a.partial_cmp(b), Some(a.cmp(b)));
                assert_eq!(a == b, a.cmp(b) == std::cmp::Ordering::Equal);
            }
        }
    }

    #[test]
    fn absolute_scale_and_messages() {
        let (a, b) = (Poly::symbol(0), Poly::symbol(1));
        let p = a.mul(&b).unwrap().scale(Rational::int(-2)).unwrap().add(&Poly::int(3)).unwrap();
        assert_eq!(p.eval(&[-1.5, 4.0]), 15.0);
        assert_eq!(p.eval_abs(&[-1.5, 4.0]), 15.0);
        assert_eq!(p.eval_abs(&[1.5, 4.0]), 15.0);
        assert_eq!(p.eval(&[1.5, 4.0]), -9.0);
        assert_eq!(format!("{p:?}"), "-2*p0*p1 + 3");
        let msgs = [AlgebraError::Overflow, AlgebraError::NotMonomial, AlgebraError::NegativePowerOfSum, AlgebraError::TooLarge]
            .map(|e| e.to_string());
        assert_eq!(
            msgs,
            [
                "exact arithmetic overflowed 128-bit integers",
                "division by zero or by a sum",
                "negative power of a sum",
                "expansion has too many terms"
            ]
        );
    }

    #[test]
    fn binomial_square_is_canonical() {
        let (a, b) = (Poly::symbol(0), Poly::symbol(1));
        let lhs = a.add(&b).unwrap().pow(2).unwrap();
        let rhs = a.pow(2).unwrap().add(&a.mul(&b).unwrap().scale(Rational::int(2)).unwrap()).unwrap().add(&b.pow(2).unwrap()).unwrap();
        assert_eq!(lhs, rhs);
        assert!(lhs.sub(&rhs).unwrap().is_zero());
        assert_eq!(lhs.display(&names()).to_string(), "a^2 + 2*a*b + b^2");
    }

    #[test]
    fn laurent_division_and_printing() {
        let (a, b, c) = (Poly::symbol(0), Poly::symbol(1), Poly::symbol(2));
        let q = a.sub(&b.scale(Rational::int(2)).unwrap()).unwrap().div(&c.scale(Rational::int(4)).unwrap()).unwrap();
        assert_eq!(q.display(&names()).to_string(), "a/(4*c) - b/(2*c)");
        assert_eq!(q.mul(&c).unwrap().scale(Rational::int(4)).unwrap(), a.sub(&b.scale(Rational::int(2)).unwrap()).unwrap());
        assert_eq!(Poly::int(1).div(&a).unwrap().display(&names()).to_string(), "1/a");
        assert_eq!(Poly::int(-3).display(&names()).to_string(), "-3");
    }

    #[test]
    fn refused_operations_are_errors() {
        let (a, b) = (Poly::symbol(0), Poly::symbol(1));
        let s = a.add(&b).unwrap();
        assert_eq!(a.div(&s), Err(AlgebraError::NotMonomial));
        assert_eq!(a.div(&Poly::zero()), Err(AlgebraError::NotMonomial));
        assert_eq!(s.pow(-1), Err(AlgebraError::NegativePowerOfSum));
        assert_eq!(Poly::int(10).pow(60), Err(AlgebraError::Overflow));
        let wide = (0..8).map(Poly::symbol).try_fold(Poly::zero(), |acc, p| acc.add(&p)).unwrap();
        assert_eq!(wide.pow(12), Err(AlgebraError::TooLarge));
    }

    #[test]
    fn evaluation() {
        let (a, b) = (Poly::symbol(0), Poly::symbol(1));
        let p = a.pow(2).unwrap().sub(&b.pow(-1).unwrap()).unwrap();
        assert!((p.eval(&[3.0, 2.0]) - 8.5).abs() < 1e-15);
    }
}
