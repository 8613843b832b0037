//! Physical dimensions (mass, length, time) and the unit names the DSL accepts.
//!
//! Radians are dimensionless, as in SI; a unit written `rad` only documents intent.

use std::fmt;

/// Exponents of kg, m and s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    /// Exponent of mass (kg).
    pub mass: i32,
    /// Exponent of length (m).
    pub length: i32,
    /// Exponent of time (s).
    pub time: i32,
}

/// The unit names of the DSL and their dimensions, for lookups and messages.
pub const UNIT_NAMES: &[(&str, Dim)] = &[
    ("kg", Dim::new(1, 0, 0)),
    ("m", Dim::new(0, 1, 0)),
    ("s", Dim::new(0, 0, 1)),
    ("N", Dim::new(1, 1, -2)),
    ("J", Dim::new(1, 2, -2)),
    ("W", Dim::new(1, 2, -3)),
    ("Pa", Dim::new(1, -1, -2)),
    ("rad", Dim::new(0, 0, 0)),
];

impl Dim {
    /// Dimensionless.
    pub const ONE: Dim = Dim::new(0, 0, 0);
    /// Energy, J = kg·m²·s⁻².
    pub const JOULE: Dim = Dim::new(1, 2, -2);
    /// Power, W = kg·m²·s⁻³.
    pub const WATT: Dim = Dim::new(1, 2, -3);
    /// Time, s.
    pub const SECOND: Dim = Dim::new(0, 0, 1);

    /// From exponents of kg, m, s.
    pub const fn new(mass: i32, length: i32, time: i32) -> Dim {
        Dim { mass, length, time }
    }

    /// Looks up a unit name of the DSL.
    pub fn named(name: &str) -> Option<Dim> {
        UNIT_NAMES.iter().find(|(n, _)| *n == name).map(|&(_, d)| d)
    }

    /// Product (exponents add); `None` on exponent overflow.
    pub fn checked_mul(self, o: Dim) -> Option<Dim> {
        Some(Dim::new(self.mass.checked_add(o.mass)?, self.length.checked_add(o.length)?, self.time.checked_add(o.time)?))
    }

    /// Quotient.
    pub fn checked_div(self, o: Dim) -> Option<Dim> {
        self.checked_mul(o.pow(-1)?)
    }

    /// Integer power.
    pub fn pow(self, n: i32) -> Option<Dim> {
        Some(Dim::new(self.mass.checked_mul(n)?, self.length.checked_mul(n)?, self.time.checked_mul(n)?))
    }

    /// The square root, when every exponent is even.
    pub fn sqrt(self) -> Option<Dim> {
        let half = |e: i32| (e % 2 == 0).then_some(e / 2);
        Some(Dim::new(half(self.mass)?, half(self.length)?, half(self.time)?))
    }

    /// Is this dimensionless?
    pub fn is_one(self) -> bool {
        self == Dim::ONE
    }

    /// A familiar name for common derived units, e.g. `N/m` or `N·s/m`.
    pub fn common_name(self) -> Option<&'static str> {
        const COMMON: &[(&str, Dim)] = &[
            ("N", Dim::new(1, 1, -2)),
            ("J", Dim::new(1, 2, -2)),
            ("W", Dim::new(1, 2, -3)),
            ("Pa", Dim::new(1, -1, -2)),
            ("N/m", Dim::new(1, 0, -2)),
            ("N·s/m", Dim::new(1, 0, -1)),
            ("N·m·s", Dim::new(1, 2, -1)),
            ("m/s", Dim::new(0, 1, -1)),
        ];
        COMMON.iter().find(|(_, d)| *d == self).map(|&(n, _)| n)
    }
}

fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

impl Dim {
    /// The unit as a model would write it: `m`, `m/s`, `kg*m/s^2`, `1`.
    pub fn written(&self) -> String {
        let factor = |sym: &str, e: i32| if e == 1 { sym.to_string() } else { format!("{sym}^{e}") };
        let (mut up, mut down) = (Vec::new(), Vec::new());
        for (sym, e) in [("kg", self.mass), ("m", self.length), ("s", self.time)] {
            match e.signum() {
                1 => up.push(factor(sym, e)),
                -1 => down.push(factor(sym, -e)),
                _ => {}
            }
        }
        let num = if up.is_empty() { "1".to_string() } else { up.join("*") };
        if down.is_empty() { num } else { format!("{num}/{}", down.join("/")) }
    }
}

impl fmt::Display for Dim {
    /// Base SI form such as `kg·m²·s⁻²`, followed by a common name when there is one.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (sym, e) in [("kg", self.mass), ("m", self.length), ("s", self.time)] {
            match e {
                0 => {}
                1 => parts.push(sym.to_string()),
                _ => parts.push(format!("{sym}{}", superscript(e))),
            }
        }
        if parts.is_empty() {
            return f.write_str("1 (dimensionless)");
        }
        f.write_str(&parts.join("·"))?;
        if let Some(n) = self.common_name() {
            write!(f, " ({n})")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_units() {
        let n = Dim::named("N").unwrap();
        let m = Dim::named("m").unwrap();
        assert_eq!(n.checked_mul(m), Some(Dim::JOULE));
        assert_eq!(Dim::JOULE.checked_div(Dim::SECOND), Some(Dim::WATT));
        assert_eq!(Dim::named("rad"), Some(Dim::ONE));
        assert_eq!(Dim::JOULE.to_string(), "kg·m²·s⁻² (J)");
        assert_eq!(Dim::new(1, 0, -2).to_string(), "kg·s⁻² (N/m)");
        assert_eq!(Dim::ONE.to_string(), "1 (dimensionless)");
    }
}
