//! Design variables: a parameter and its bounds, optimised through an unbounded variable
//! (log-scale between positive bounds, since stiffnesses and dampings span decades).

/// A design variable: a parameter and its bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Parameter name.
    pub name: String,
    /// Its index in the model's parameters.
    pub index: usize,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Variable {
    /// Log-scale when both bounds are positive (stiffnesses and dampings span decades).
    pub(crate) fn log(&self) -> bool {
        self.lo > 0.0
    }

    /// The design value of the unbounded optimisation variable z, and dx/dz.
    pub(crate) fn design_of(&self, z: f64) -> (f64, f64) {
        let s = 1.0 / (1.0 + (-z).exp());
        let ds = s * (1.0 - s);
        if self.log() {
            let r = (self.hi / self.lo).ln();
            let x = self.lo * (r * s).exp();
            (x.clamp(self.lo, self.hi), x * r * ds)
        } else {
            (self.lo + (self.hi - self.lo) * s, (self.hi - self.lo) * ds)
        }
    }

    /// z of a design value strictly inside the bounds.
    pub(crate) fn unbounded_of(&self, x: f64) -> f64 {
        let s = if self.log() { (x / self.lo).ln() / (self.hi / self.lo).ln() } else { (x - self.lo) / (self.hi - self.lo) };
        let s = s.clamp(1e-6, 1.0 - 1e-6);
        (s / (1.0 - s)).ln()
    }
}

impl Variable {
    /// `NAME` (bounds a quarter and four times the base value, which must be positive)
    /// or `NAME=LO:HI`, for a parameter of `names` whose base values are `base`.
    pub fn parse(spec: &str, names: &[String], base: &[f64]) -> Result<Variable, String> {
        let (name, bounds) = match spec.split_once('=') {
            Some((n, b)) => (n.trim(), Some(b)),
            None => (spec.trim(), None),
        };
        let index = names.iter().position(|n| n == name).ok_or_else(|| format!("--vars {spec}: unknown parameter `{name}`"))?;
        let (lo, hi) = match bounds {
            Some(b) => {
                let (lo, hi) = b.split_once(':').ok_or_else(|| format!("--vars {spec}: write NAME=LO:HI"))?;
                let num = |s: &str| s.trim().parse::<f64>().map_err(|_| format!("--vars {spec}: `{s}` is not a number"));
                (num(lo)?, num(hi)?)
            }
            None if base[index] > 0.0 => (base[index] / 4.0, base[index] * 4.0),
            None => return Err(format!("--vars {spec}: the base value {} is not positive: give bounds, {name}=LO:HI", base[index])),
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!("--vars {spec}: need finite bounds LO < HI"));
        }
        Ok(Variable { name: name.to_string(), index, lo, hi })
    }
}
