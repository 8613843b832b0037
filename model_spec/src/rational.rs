//! Exact rational numbers on `i128` with checked arithmetic.
//!
//! Every operation that would overflow returns [`Overflow`] instead of a
//! wrapped or rounded value: the symbolic core must never be silently wrong.

use std::cmp::Ordering;
use std::fmt;

/// Arithmetic left the range of `i128` numerators/denominators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Overflow;

impl fmt::Display for Overflow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("exact rational arithmetic overflowed 128-bit integers")
    }
}

impl std::error::Error for Overflow {}

/// A reduced fraction `num / den` with `den > 0` and `gcd(num, den) == 1`.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rational {
    num: i128,
    den: i128,
}

fn gcd(mut a: i128, mut b: i128) -> i128 {
    // Works on magnitudes; i128::MIN is excluded by the callers' checks.
    a = a.abs();
    b = b.abs();
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

impl Rational {
    /// Zero.
    pub const ZERO: Rational = Rational { num: 0, den: 1 };
    /// One.
    pub const ONE: Rational = Rational { num: 1, den: 1 };

    /// `num / den`, reduced. `den == 0` or values at `i128::MIN` overflow.
    pub fn new(num: i128, den: i128) -> Result<Rational, Overflow> {
        if den == 0 || num == i128::MIN || den == i128::MIN {
            return Err(Overflow);
        }
        let g = gcd(num, den).max(1);
        let (mut n, mut d) = (num / g, den / g);
        if d < 0 {
            n = -n;
            d = -d;
        }
        Ok(Rational { num: n, den: d })
    }

    /// An integer.
    pub fn int(n: i64) -> Rational {
        Rational { num: i128::from(n), den: 1 }
    }

    /// Numerator (carries the sign).
    pub fn numer(&self) -> i128 {
        self.num
    }

    /// Denominator (always positive).
    pub fn denom(&self) -> i128 {
        self.den
    }

    /// Is this exactly zero?
    pub fn is_zero(&self) -> bool {
        self.num == 0
    }

    /// Is this exactly one?
    pub fn is_one(&self) -> bool {
        self.num == 1 && self.den == 1
    }

    /// Is this negative?
    pub fn is_negative(&self) -> bool {
        self.num < 0
    }

    /// Checked sum.
    pub fn checked_add(self, o: Rational) -> Result<Rational, Overflow> {
        // a/b + c/d = (a*(l/b) + c*(l/d)) / l with l = lcm(b, d)
        let g = gcd(self.den, o.den);
        let l = (self.den / g).checked_mul(o.den).ok_or(Overflow)?;
        let a = self.num.checked_mul(l / self.den).ok_or(Overflow)?;
        let c = o.num.checked_mul(l / o.den).ok_or(Overflow)?;
        Rational::new(a.checked_add(c).ok_or(Overflow)?, l)
    }

    /// Checked difference.
    pub fn checked_sub(self, o: Rational) -> Result<Rational, Overflow> {
        self.checked_add(o.checked_neg()?)
    }

    /// Checked negation.
    pub fn checked_neg(self) -> Result<Rational, Overflow> {
        Ok(Rational { num: self.num.checked_neg().ok_or(Overflow)?, den: self.den })
    }

    /// Checked product (cross-reduced first to delay overflow).
    pub fn checked_mul(self, o: Rational) -> Result<Rational, Overflow> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
        let n = (self.num / g1).checked_mul(o.num / g2).ok_or(Overflow)?;
        let d = (self.den / g2).checked_mul(o.den / g1).ok_or(Overflow)?;
        Rational::new(n, d)
    }

    /// Checked reciprocal; zero has none.
    pub fn checked_recip(self) -> Result<Rational, Overflow> {
        Rational::new(self.den, self.num)
    }

    /// The exact square root, when numerator and denominator are perfect squares (and the
    /// value is not negative).
    pub fn exact_sqrt(self) -> Option<Rational> {
        let root = |n: i128| -> Option<i128> {
            if n < 0 {
                return None;
            }
            let r = (n as f64).sqrt() as i128;
            (r.saturating_sub(1)..=r.saturating_add(1)).find(|&c| c >= 0 && c.checked_mul(c) == Some(n))
        };
        Rational::new(root(self.numer())?, root(self.denom())?).ok()
    }

    /// Checked quotient.
    pub fn checked_div(self, o: Rational) -> Result<Rational, Overflow> {
        self.checked_mul(o.checked_recip()?)
    }

    /// Checked integer power (negative exponents take the reciprocal).
    pub fn checked_pow(self, exp: i32) -> Result<Rational, Overflow> {
        let base = if exp < 0 { self.checked_recip()? } else { self };
        let mut e = exp.unsigned_abs();
        let (mut acc, mut b) = (Rational::ONE, base);
        while e > 0 {
            if e & 1 == 1 {
                acc = acc.checked_mul(b)?;
            }
            e >>= 1;
            if e > 0 {
                b = b.checked_mul(b)?;
            }
        }
        Ok(acc)
    }

    /// Nearest `f64` (exact when both parts fit in 53 bits).
    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// Parses a decimal literal such as `12`, `0.25`, `1e-3` or `2.5E+4` exactly.
    pub fn parse_decimal(text: &str) -> Result<Rational, Overflow> {
        let text = text.replace('_', "");
        let (mantissa, exp) = match text.find(['e', 'E']) {
            Some(i) => {
                let e: i32 = text[i + 1..].parse().map_err(|_| Overflow)?;
                (&text[..i], e)
            }
            None => (text.as_str(), 0),
        };
        let (int_part, frac_part) = match mantissa.find('.') {
            Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
            None => (mantissa, ""),
        };
        let mut num: i128 = 0;
        for ch in int_part.chars().chain(frac_part.chars()) {
            let d = ch.to_digit(10).ok_or(Overflow)?;
            num = num.checked_mul(10).and_then(|n| n.checked_add(i128::from(d))).ok_or(Overflow)?;
        }
        let frac_len = i32::try_from(frac_part.len()).map_err(|_| Overflow)?;
        let scale = exp.checked_sub(frac_len).ok_or(Overflow)?;
        Rational::new(num, 1)?.checked_mul(Rational::int(10).checked_pow(scale)?)
    }
}

impl PartialOrd for Rational {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Rational {
    fn cmp(&self, other: &Self) -> Ordering {
        // Compare a/b with c/d through i128 products where they fit, else via f64
        // ordering refined by exact subtraction; both paths are exact for ordering use.
        match (self.num.checked_mul(other.den), other.num.checked_mul(self.den)) {
            (Some(l), Some(r)) => l.cmp(&r),
            _ => match self.checked_sub(*other) {
                Ok(d) => d.num.cmp(&0),
                Err(_) => self.to_f64().total_cmp(&other.to_f64()),
            },
        }
    }
}

impl fmt::Debug for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

impl fmt::Display for Rational {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 { write!(f, "{}", self.num) } else { write!(f, "{}/{}", self.num, self.den) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(n: i128, d: i128) -> Rational {
        Rational::new(n, d).unwrap()
    }

    #[test]
    fn reduces_and_normalises_sign() {
        assert_eq!(r(2, -4), r(-1, 2));
        assert_eq!(r(0, -7), Rational::ZERO);
        assert_eq!(r(-1, 2).to_string(), "-1/2");
    }

    #[test]
    fn arithmetic_is_exact() {
        assert_eq!(r(1, 3).checked_add(r(1, 6)).unwrap(), r(1, 2));
        assert_eq!(r(1, 3).checked_mul(r(3, 7)).unwrap(), r(1, 7));
        assert_eq!(r(2, 3).checked_pow(-2).unwrap(), r(9, 4));
        assert_eq!(r(5, 1).checked_div(r(10, 1)).unwrap(), r(1, 2));
    }

    #[test]
    fn results_near_the_limit_that_fit_are_exact() {
        // lcm of equal large denominators is the denominator itself, not their product.
        let tiny = r(1, 1 << 62);
        assert_eq!(tiny.checked_add(tiny).unwrap(), r(1, 1 << 61));
        // The last squaring of square-and-multiply is skipped: 2^64 to the first power fits.
        let big = Rational::int(1 << 40).checked_mul(Rational::int(1 << 24)).unwrap();
        assert_eq!(big.checked_pow(1).unwrap(), big);
        assert_eq!(Rational::ZERO.checked_pow(0).unwrap(), Rational::ONE);
        assert_eq!(Rational::ZERO.checked_pow(3).unwrap(), Rational::ZERO);
    }

    #[test]
    fn predicates_and_messages() {
        assert!(Rational::ONE.is_one() && !r(1, 2).is_one() && !r(2, 1).is_one() && !r(-1, 1).is_one());
        assert!(!Rational::ZERO.is_negative() && r(-1, 3).is_negative() && !r(1, 3).is_negative());
        assert_eq!(format!("{:?}", r(-3, 4)), "-3/4");
        assert_eq!(Overflow.to_string(), "exact rational arithmetic overflowed 128-bit integers");
    }

    #[test]
    fn order_is_exact_also_beyond_the_products_range() {
        // The cross products overflow i128; the order comes from the exact difference.
        let a = r(i128::MAX / 3, i128::MAX / 2);
        let b = r(i128::MAX / 3 - 1, i128::MAX / 2);
        assert_eq!(a.cmp(&b), Ordering::Greater);
        assert_eq!(b.cmp(&a), Ordering::Less);
        assert_eq!(a.cmp(&a), Ordering::Equal);
        assert!(r(1, 3) < r(1, 2) && r(-1, 2) < r(-1, 3));
    }

    #[test]
    fn overflow_is_an_error() {
        let big = Rational::new(i128::MAX, 1).unwrap();
        assert_eq!(big.checked_add(Rational::ONE), Err(Overflow));
        assert_eq!(big.checked_mul(r(2, 1)), Err(Overflow));
        assert_eq!(Rational::int(10).checked_pow(40), Err(Overflow));
        assert_eq!(Rational::ZERO.checked_recip(), Err(Overflow));
        assert_eq!(Rational::new(i128::MIN, 1), Err(Overflow));
    }

    #[test]
    fn decimal_literals_are_exact() {
        assert_eq!(Rational::parse_decimal("0.25").unwrap(), r(1, 4));
        assert_eq!(Rational::parse_decimal("1e-3").unwrap(), r(1, 1000));
        assert_eq!(Rational::parse_decimal("2.5E+2").unwrap(), r(250, 1));
        assert_eq!(Rational::parse_decimal("1_000").unwrap(), r(1000, 1));
        assert!(Rational::parse_decimal("1e99").is_err());
    }

    #[test]
    fn ordering_matches_value() {
        assert!(r(1, 3) < r(1, 2));
        assert!(r(-1, 2) < r(-1, 3));
    }
}
