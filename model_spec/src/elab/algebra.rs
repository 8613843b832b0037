//! The second-order algebra: every expression held as `konst + Σ terms` to second order
//! about q = u = 0 (products, integer powers, `der`, `sin`, `cos`, `sqrt` and division by
//! parameter sums as derived atoms), dimensions checked as it goes.

use super::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Var {
    Coord(usize),
    Input(usize),
    CoordRate(usize),
    InputRate(usize),
    /// `der(der(q))`: only an `output` may hold it.
    CoordAccel(usize),
}

/// A value during elaboration, expanded to second order about q = u = 0:
/// `konst + Σ terms[v]·v + Σ quad[(a, b)]·a·b` (a ≤ b), all of dimension `dim`. Terms of
/// third order and above are dropped (`nonlinear` records that something was: a product
/// of variables, a sine or a cosine), which is exact for what a linear model keeps.
#[derive(Debug, Clone)]
pub(super) struct Val {
    pub(super) dim: Dim,
    pub(super) konst: Poly,
    pub(super) terms: BTreeMap<Var, Poly>,
    pub(super) quad: BTreeMap<(Var, Var), Poly>,
    pub(super) nonlinear: bool,
}

impl Val {
    pub(super) fn number(q: Rational) -> Val {
        Val::of(Dim::ONE, Poly::constant(q), BTreeMap::new())
    }

    pub(super) fn of(dim: Dim, konst: Poly, terms: BTreeMap<Var, Poly>) -> Val {
        Val { dim, konst, terms, quad: BTreeMap::new(), nonlinear: false }
    }

    pub(super) fn is_exact_zero(&self) -> bool {
        self.konst.is_zero() && self.terms.is_empty() && self.quad.is_empty()
    }

    /// Depends on a coordinate or an input (to first or second order)?
    pub(super) fn varies(&self) -> bool {
        !self.terms.is_empty() || !self.quad.is_empty()
    }
}

/// Longest identifier fragment of a derived parameter (the kernel's temporaries add to it).
pub(super) const MAX_LABEL: usize = 24;

impl Elaborator {
    pub(super) fn algebra_unit(&mut self, r: Result<(), AlgebraError>, span: Span) -> Res<()> {
        self.algebra(r.map(|()| Poly::zero()), span).map(|_| ())
    }

    pub(super) fn algebra(&mut self, r: Result<Poly, AlgebraError>, span: Span) -> Res<Poly> {
        r.map_err(|e| {
            let help = match e {
                AlgebraError::Overflow => {
                    "exact coefficients must fit 128-bit fractions; simplify the expression or introduce a parameter for part of it"
                }
                AlgebraError::TooLarge => "the expanded polynomial would be too large; introduce a parameter for part of it",
                AlgebraError::NotMonomial => "divide only by a single product of parameters",
                AlgebraError::NegativePowerOfSum => "a negative power of a sum is not a polynomial; introduce a parameter for it",
                AlgebraError::WorkBudget => {
                    "expanding this passed the bound on the whole model's exact arithmetic (a large sum multiplied out many times, e.g. in many `let`s or a high power); introduce a parameter for the repeated part"
                }
            };
            self.diags
                .push(Diagnostic::error(span, format!("cannot evaluate this expression exactly: {e}")).with_label("here").with_help(help));
        })
    }

    pub(super) fn eval(&mut self, e: &ast::Expr) -> Res<Val> {
        match &e.kind {
            ExprKind::Number(q) => Ok(Val::number(*q)),
            ExprKind::Name(n) => self.lookup(n, e.span),
            ExprKind::Neg(a) => {
                let v = self.eval(a)?;
                self.scale(v, &Poly::int(-1), e.span)
            }
            ExprKind::Der(a) => {
                let v = self.eval(a)?;
                self.der(v, e.span)
            }
            ExprKind::Pow(a, n) => {
                let v = self.eval(a)?;
                self.power(v, *n, e.span)
            }
            ExprKind::Chain(first, rest) => self.chain(first, rest),
            ExprKind::Call(f, a) => {
                let v = self.eval(a)?;
                self.function(*f, v, e.span)
            }
        }
    }

    /// `der(v)`: coordinates and inputs become their rates, coordinate rates accelerations;
    /// a constant part, an input rate or an acceleration is an error.
    pub(super) fn der(&mut self, v: Val, span: Span) -> Res<Val> {
        if !v.konst.is_zero() {
            self.diags.push(
                Diagnostic::error(span, format!("`der()` of an expression with a constant part `{}`", self.show(&v.konst)))
                    .with_label("not a combination of coordinates and inputs")
                    .with_help("take `der()` of coordinates and inputs only, e.g. `der(y_sf + a/2*psi_sf)`"),
            );
            return Err(());
        }
        let underivable = |k: &Var| matches!(k, Var::InputRate(_) | Var::CoordAccel(_));
        if v.terms.keys().any(underivable) || v.quad.keys().any(|(a, b)| underivable(a) || underivable(b)) {
            self.diags.push(
                Diagnostic::error(span, "`der()` of an input rate or of an acceleration")
                    .with_label("a derivative the language does not have")
                    .with_help("coordinates have rates and accelerations (`der(der(q))`, in outputs), inputs have rates"),
            );
            return Err(());
        }
        // q → q̇ → q̈ (an acceleration: only an `output` keeps it), u → u̇.
        let rate = |k: Var| match k {
            Var::Coord(i) => Var::CoordRate(i),
            Var::CoordRate(i) => Var::CoordAccel(i),
            Var::Input(j) => Var::InputRate(j),
            other => other,
        };
        let terms = v.terms.into_iter().map(|(k, c)| (rate(k), c)).collect();
        let dim = v.dim.checked_div(Dim::SECOND).ok_or_else(|| self.diags.push(Diagnostic::error(span, "unit exponent out of range")))?;
        let mut r = Val { nonlinear: v.nonlinear, ..Val::of(dim, v.konst, terms) };
        // d(a·b)/dt = ȧ·b + a·ḃ: second order still, and dropped by what keeps first order.
        for ((a, b), c) in v.quad {
            for pair in [(rate(a), b), (a, rate(b))] {
                let pair = if pair.0 <= pair.1 { pair } else { (pair.1, pair.0) };
                self.accumulate(&mut r.quad, pair, c.clone(), span)?;
            }
        }
        Ok(r)
    }

    /// `v^n`: any power of a parameter expression; a non-negative power of an expression
    /// of coordinates, expanded to second order.
    pub(super) fn power(&mut self, v: Val, n: i32, span: Span) -> Res<Val> {
        if n == 1 {
            return Ok(v);
        }
        if v.varies() {
            if n < 0 {
                self.diags.push(
                    Diagnostic::error(span, format!("power {n} of a term that depends on {}", self.describe_vars(&v)))
                        .with_label("a negative power of a coordinate")
                        .with_help("only parameters may be raised to a negative power; coordinates and inputs enter polynomially"),
                );
                return Err(());
            }
            // n ≤ 1000 (the parser's bound); each product is truncated to second order.
            let mut acc = Val::of(Dim::ONE, Poly::int(1), BTreeMap::new());
            for _ in 0..n {
                acc = self.product(acc, v.clone(), span)?;
            }
            let dim = v.dim.pow(n).ok_or_else(|| self.diags.push(Diagnostic::error(span, "unit exponent out of range")))?;
            acc.dim = dim;
            return Ok(acc);
        }
        let k = if n < 0 && !v.konst.is_zero() && v.konst.as_monomial().is_none() {
            let r = self.reciprocal(&v.konst, v.dim, span)?;
            self.algebra(r.pow(-n), span)?
        } else {
            self.algebra(v.konst.pow(n), span)?
        };
        let dim = v.dim.pow(n).ok_or_else(|| self.diags.push(Diagnostic::error(span, "unit exponent out of range")))?;
        Ok(Val::of(dim, k, BTreeMap::new()))
    }

    /// `a·b` to second order (units multiply).
    pub(super) fn product(&mut self, a: Val, b: Val, span: Span) -> Res<Val> {
        let dim = a.dim.checked_mul(b.dim).ok_or_else(|| self.diags.push(Diagnostic::error(span, "unit exponent out of range")))?;
        let konst = self.algebra(a.konst.mul(&b.konst), span)?;
        let mut r = Val::of(dim, konst, BTreeMap::new());
        r.nonlinear = a.nonlinear || b.nonlinear || (a.varies() && b.varies());
        // Third-order products (quadratic × linear) are dropped.
        r.nonlinear |= (!a.quad.is_empty() && b.varies()) || (!b.quad.is_empty() && a.varies());
        for (x, y) in [(&a, &b), (&b, &a)] {
            for (v, c) in &x.terms {
                let t = self.algebra(c.mul(&y.konst), span)?;
                self.accumulate(&mut r.terms, *v, t, span)?;
            }
            for (pair, c) in &x.quad {
                let t = self.algebra(c.mul(&y.konst), span)?;
                self.accumulate(&mut r.quad, *pair, t, span)?;
            }
        }
        for (va, ca) in &a.terms {
            for (vb, cb) in &b.terms {
                let t = self.algebra(ca.mul(cb), span)?;
                let pair = if va <= vb { (*va, *vb) } else { (*vb, *va) };
                self.accumulate(&mut r.quad, pair, t, span)?;
            }
        }
        Ok(r)
    }

    pub(super) fn accumulate<K: Ord>(&mut self, map: &mut BTreeMap<K, Poly>, k: K, c: Poly, span: Span) -> Res<()> {
        if c.is_zero() {
            return Ok(());
        }
        match map.entry(k) {
            std::collections::btree_map::Entry::Vacant(v) => {
                v.insert(c);
            }
            std::collections::btree_map::Entry::Occupied(mut o) => {
                let r = o.get_mut().add_assign(&c);
                self.algebra_unit(r, span)?;
                if o.get().is_zero() {
                    o.remove();
                }
            }
        }
        Ok(())
    }

    /// `sin`, `cos` or `sqrt` of `v`. Of a parameter expression it is a derived parameter;
    /// `sin` and `cos` of an expression of coordinates are expanded to second order about
    /// q = 0, around the derived parameters of the constant part c:
    /// sin(c + δ) ≈ sin c + cos c·δ − sin c·δ²/2 and cos(c + δ) ≈ cos c − sin c·δ − cos c·δ²/2.
    pub(super) fn function(&mut self, f: Func, v: Val, span: Span) -> Res<Val> {
        if f == Func::Sqrt {
            return self.square_root(v, span);
        }
        let name = f.name();
        if v.dim != Dim::ONE {
            self.diags.push(
                Diagnostic::error(span, format!("`{name}` of a quantity with unit {}", v.dim))
                    .with_label("not dimensionless")
                    .with_help(format!("`{name}` takes an angle in rad or a ratio; e.g. `{name}(theta)`, not `{name}(x)`")),
            );
            return Err(());
        }
        let (sin_c, cos_c) = self.sin_cos(&v.konst, span)?;
        let value = if f == Func::Sin { sin_c.clone() } else { cos_c.clone() };
        if !v.varies() {
            return Ok(Val::of(Dim::ONE, value, BTreeMap::new()));
        }
        let half = Rational::new(-1, 2).map_err(|_| ())?;
        let (slope, curvature) = match f {
            Func::Sin => (cos_c, self.algebra(sin_c.scale(half), span)?),
            _ => (self.algebra(sin_c.neg(), span)?, self.algebra(cos_c.scale(half), span)?),
        };
        let delta = Val { konst: Poly::zero(), ..v };
        let lin = Val { quad: BTreeMap::new(), ..delta.clone() };
        let square = self.product(lin.clone(), lin, span)?;
        let first = self.scale(delta, &slope, span)?;
        let second = self.scale(square, &curvature, span)?;
        let mut r = self.add(first, second, false, span, span, span)?;
        r.konst = value;
        r.dim = Dim::ONE;
        r.nonlinear = true;
        Ok(r)
    }

    /// `p` with sin²u + cos²u = 1 applied for each sine–cosine pair in it where that makes
    /// it shorter (cos²u → 1 − sin²u): an argument such as sin²a + cos²a − 1 + 10⁻²⁰ is
    /// then 10⁻²⁰ exactly, where evaluating it in f64 keeps no correct digit. Applied to
    /// the arguments of derived parameters (a reciprocal, a root, a sine), where such a
    /// cancellation decides between a pole, a domain error and a number.
    pub(super) fn pythagorean(&self, p: &Poly) -> Poly {
        let mut best = p.clone();
        for c in p.symbols() {
            let Some(d) = (c as usize).checked_sub(self.params.len()).and_then(|i| self.derived.get(i)) else { continue };
            if let (DerivedFunc::Cos, Some(s)) = (d.func, d.partner)
                && let Ok(r) = best.with_squares_of(c, s)
                && r.len() < best.len()
            {
                best = r;
            }
        }
        best
    }

    /// sin c and cos c of a parameter expression c: (0, 1) for zero, else the derived pair,
    /// with sin(−u) = −sin u and cos(−u) = cos u so that a sign does not make a new pair.
    pub(super) fn sin_cos(&mut self, c: &Poly, span: Span) -> Res<(Poly, Poly)> {
        let c = &self.pythagorean(c);
        if c.is_zero() {
            return Ok((Poly::zero(), Poly::int(1)));
        }
        if let Some(q) = c.as_constant()
            && q.to_f64().abs() > crate::math::MAX_ANGLE
        {
            // Else every parameter set would be refused, the angle being the same for all.
            self.diags.push(
                Diagnostic::error(span, format!("a sine or cosine of the number {q}, beyond the ±1e6 rad the kernel's sine covers"))
                    .with_label("angle too large")
                    .with_help("reduce the angle modulo 2π, or check the number"),
            );
            return Err(());
        }
        let negative = c.terms().next().is_some_and(|(_, q)| q.is_negative());
        let u = if negative { self.algebra(c.neg(), span)? } else { c.clone() };
        let s = self.atom(DerivedFunc::Sin, u.clone(), Dim::ONE, span);
        let k = self.atom(DerivedFunc::Cos, u, Dim::ONE, span);
        self.derived[s as usize - self.params.len()].partner = Some(k);
        self.derived[k as usize - self.params.len()].partner = Some(s);
        let sin = if negative { self.algebra(Poly::symbol(s).neg(), span)? } else { Poly::symbol(s) };
        Ok((sin, Poly::symbol(k)))
    }

    /// `sqrt(v)` of a parameter expression whose unit has even exponents: a derived
    /// parameter (a perfect square of a number is folded, `sqrt(9/4)` = 3/2).
    pub(super) fn square_root(&mut self, mut v: Val, span: Span) -> Res<Val> {
        v.konst = self.pythagorean(&v.konst);
        if v.varies() {
            self.diags.push(
                Diagnostic::error(span, format!("`sqrt` of an expression that depends on {}", self.describe_vars(&v)))
                    .with_label("not a parameter expression")
                    .with_help(
                        "`sqrt` takes parameter expressions, e.g. `sqrt(k/m)`; a coordinate enters polynomially or through `sin`/`cos`",
                    ),
            );
            return Err(());
        }
        let Some(dim) = v.dim.sqrt() else {
            self.diags.push(
                Diagnostic::error(span, format!("`sqrt` of a quantity with unit {}", v.dim))
                    .with_label("an odd unit exponent")
                    .with_help("the root of a unit needs even exponents, e.g. `sqrt(k/m)` in 1/s² gives 1/s"),
            );
            return Err(());
        };
        if let Some(q) = v.konst.as_constant().or(v.konst.is_zero().then_some(Rational::ZERO)) {
            if q.is_negative() {
                self.diags.push(
                    Diagnostic::error(span, format!("`sqrt` of the negative number {q}"))
                        .with_label("no real square root")
                        .with_help("check the sign"),
                );
                return Err(());
            }
            if let Some(r) = q.exact_sqrt() {
                return Ok(Val::of(dim, Poly::constant(r), BTreeMap::new()));
            }
        }
        let s = self.atom(DerivedFunc::Sqrt, v.konst, dim, span);
        Ok(Val::of(dim, Poly::symbol(s), BTreeMap::new()))
    }

    /// 1/b of a non-zero parameter expression: a Laurent monomial for a single product,
    /// else the derived `inv` of b scaled so that its first coefficient is 1 (so `a + b`,
    /// `2*a + 2*b` and `-a - b` share one).
    pub(super) fn reciprocal(&mut self, b: &Poly, dim: Dim, span: Span) -> Res<Poly> {
        let b = &self.pythagorean(b);
        if b.is_zero() {
            self.diags.push(
                Diagnostic::error(span, "division by zero")
                    .with_label("this is zero: sin²u + cos²u = 1")
                    .with_help("remove the division, or check the expression"),
            );
            return Err(());
        }
        if b.as_monomial().is_some() {
            return self.algebra(Poly::int(1).div(b), span);
        }
        let lead = b.terms().next().map_or(Rational::ONE, |(_, q)| q);
        let inv_lead = Rational::ONE
            .checked_div(lead)
            .ok()
            .ok_or_else(|| self.diags.push(Diagnostic::error(span, "exact arithmetic overflowed").with_label("here")))?;
        let unit = self.algebra(b.scale(inv_lead), span)?;
        let inv_dim = Dim::ONE.checked_div(dim).ok_or_else(|| self.diags.push(Diagnostic::error(span, "unit exponent out of range")))?;
        let s = self.atom(DerivedFunc::Inv, unit, inv_dim, span);
        self.algebra(Poly::symbol(s).scale(inv_lead), span)
    }

    /// The symbol of `func(arg)`, a new derived parameter unless the same was written before.
    pub(super) fn atom(&mut self, func: DerivedFunc, arg: Poly, dim: Dim, span: Span) -> u32 {
        if let Some(&s) = self.derived_keys.get(&(func, arg.clone())) {
            return s;
        }
        let s = (self.params.len() + self.derived.len()) as u32;
        let name = format!("{}({})", func.name(), self.show(&arg));
        let labels: Vec<&str> = arg
            .symbols()
            .into_iter()
            .map(|x| {
                let x = x as usize;
                if x < self.params.len() { self.params[x].name.as_str() } else { self.derived[x - self.params.len()].label.as_str() }
            })
            .collect();
        let mut label = format!("{}_{}", func.name(), labels.join("_"));
        label.truncate(MAX_LABEL);
        let label = label.trim_end_matches('_').to_string();
        self.derived.push(Derived { func, arg: arg.clone(), name, label, dim, span, partner: None });
        self.derived_keys.insert((func, arg), s);
        s
    }

    /// An n-ary sum or product, left to right. Every operand is evaluated, so independent
    /// mistakes are all reported.
    pub(super) fn chain(&mut self, first: &ast::Expr, rest: &[(BinOp, Span, ast::Expr)]) -> Res<Val> {
        let head = self.eval(first);
        let operands: Vec<Res<Val>> = rest.iter().map(|(_, _, x)| self.eval(x)).collect();
        let mut acc = head?;
        let mut acc_span = first.span;
        for ((op, op_span, x), v) in rest.iter().zip(operands) {
            acc = self.binary(acc, acc_span, *op, *op_span, v?, x.span)?;
            acc_span = acc_span.join(x.span);
        }
        Ok(acc)
    }

    /// `a op b` for the value so far `a` (written at `sa`) and the next operand `b` (at `sb`).
    pub(super) fn binary(&mut self, a: Val, sa: Span, op: BinOp, op_span: Span, b: Val, sb: Span) -> Res<Val> {
        let whole = sa.join(sb);
        match op {
            BinOp::Add | BinOp::Sub => self.add(a, b, op == BinOp::Sub, sa, sb, op_span),
            BinOp::Mul => {
                if a.varies() && b.varies() {
                    // Expanded to second order; the element or potential decides what it keeps.
                    return self.product(a, b, whole);
                }
                let (lin, k) = if a.varies() { (a, b) } else { (b, a) };
                let dim =
                    lin.dim.checked_mul(k.dim).ok_or_else(|| self.diags.push(Diagnostic::error(whole, "unit exponent out of range")))?;
                let mut r = self.scale(lin, &k.konst, whole)?;
                r.dim = dim;
                Ok(r)
            }
            BinOp::Div => {
                if b.varies() {
                    self.diags.push(
                        Diagnostic::error(sb, format!("division by a term that depends on {}", self.describe_vars(&b)))
                            .with_label("not linear")
                            .with_help("divide only by parameter expressions"),
                    );
                    return Err(());
                }
                if b.konst.is_zero() {
                    self.diags.push(Diagnostic::error(sb, "division by zero").with_label("this is zero").with_help("remove the division"));
                    return Err(());
                }
                let recip = self.reciprocal(&b.konst, b.dim, sb)?;
                let dim =
                    a.dim.checked_div(b.dim).ok_or_else(|| self.diags.push(Diagnostic::error(whole, "unit exponent out of range")))?;
                let mut r = self.scale(a, &recip, whole)?;
                r.dim = dim;
                Ok(r)
            }
        }
    }

    pub(super) fn scale(&mut self, v: Val, k: &Poly, span: Span) -> Res<Val> {
        let konst = self.algebra(v.konst.mul(k), span)?;
        let mut terms = BTreeMap::new();
        for (var, c) in v.terms {
            let c = self.algebra(c.mul(k), span)?;
            if !c.is_zero() {
                terms.insert(var, c);
            }
        }
        let mut quad = BTreeMap::new();
        for (pair, c) in v.quad {
            let c = self.algebra(c.mul(k), span)?;
            if !c.is_zero() {
                quad.insert(pair, c);
            }
        }
        Ok(Val { dim: v.dim, konst, terms, quad, nonlinear: v.nonlinear })
    }

    pub(super) fn add(&mut self, a: Val, b: Val, subtract: bool, sa: Span, sb: Span, op: Span) -> Res<Val> {
        if a.dim != b.dim && !a.is_exact_zero() && !b.is_exact_zero() {
            self.diags.push(
                Diagnostic::error(op, format!("cannot {} quantities of different units", if subtract { "subtract" } else { "add" }))
                    .with_label("unit mismatch")
                    .with_secondary(sa, format!("this has unit {}", a.dim))
                    .with_secondary(sb, format!("this has unit {}", b.dim))
                    .with_help("every term of a sum needs the same unit; look for a missing lever arm or length (e.g. `x_f*psi_c`)"),
            );
            return Err(());
        }
        let dim = if a.is_exact_zero() { b.dim } else { a.dim };
        let b = if subtract { self.scale(b, &Poly::int(-1), op)? } else { b };
        // In place: a long sum costs the size of its result per term, not the size of the sum so far.
        let Val { mut konst, mut terms, mut quad, nonlinear, .. } = a;
        let r = konst.add_assign(&b.konst);
        self.algebra_unit(r, op)?;
        for (var, c) in b.terms {
            self.accumulate(&mut terms, var, c, op)?;
        }
        for (pair, c) in b.quad {
            self.accumulate(&mut quad, pair, c, op)?;
        }
        Ok(Val { dim, konst, terms, quad, nonlinear: nonlinear || b.nonlinear })
    }

    pub(super) fn param_only(&mut self, v: &Val, span: Span, what: &str) -> Res<Poly> {
        if !v.varies() {
            return Ok(v.konst.clone());
        }
        self.diags.push(
            Diagnostic::error(span, format!("{what} must be a parameter expression, but it depends on {}", self.describe_vars(v)))
                .with_label("not a parameter expression")
                .with_help("coefficients are built from parameters and numbers only; coordinates and inputs go after `on` or `along`"),
        );
        Err(())
    }
}
