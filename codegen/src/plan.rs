//! Evaluation plan for `assemble`: shared reciprocals, powers and monomial products
//! are bound once as `let`s, entries that repeat (symmetric pairs, equal or opposite
//! entries) are computed once, and every arithmetic operation is counted.
//!
//! The plan builds expression trees ([`Expr`]), never text. Printing a tree
//! ([`Expr::text`]) inserts exactly the parentheses Rust's precedence needs for that
//! tree, so no sign or grouping can be lost between the exact polynomial and the
//! emitted code (a negated group `−(a + b)` once came out as `-a + b` when text was
//! pasted together). Temporaries get names of their own namespace (`__…`, which no
//! model name may start with) that are unique by construction ([`Names`]).

use model_spec::poly::{Monomial, Poly};
use model_spec::rational::Rational;
use model_spec::{Derived, DerivedFunc};
use std::collections::{BTreeMap, BTreeSet};

/// A binary operator of the emitted arithmetic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

impl Op {
    /// Rust's binding strength: `*` `/` above `+` `-`; both associate to the left.
    fn prec(self) -> u8 {
        match self {
            Op::Add | Op::Sub => 1,
            Op::Mul | Op::Div => 2,
        }
    }

    fn symbol(self) -> &'static str {
        match self {
            Op::Add => "+",
            Op::Sub => "-",
            Op::Mul => "*",
            Op::Div => "/",
        }
    }
}

/// Binding strength of a prefix `-` and of atoms, above every binary operator.
const PREC_NEG: u8 = 3;
const PREC_ATOM: u8 = 4;

/// An arithmetic expression of the kernel, as it will be printed.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// An exact constant, printed as the nearest f64.
    Lit(Rational),
    /// Parameter `s` (printed through the [`Printer`]).
    Param(u32),
    /// Temporary `k` of the plan.
    Temp(usize),
    /// `-e`
    Neg(Box<Expr>),
    /// `a op b`
    Bin(Op, Box<Expr>, Box<Expr>),
    /// `__math::f(e)`: the kernel's own `sqrt`, `sin` or `cos` (`core` has none).
    Call(&'static str, Box<Expr>),
}

/// How the leaves of an [`Expr`] are written.
pub struct Printer<'a> {
    /// A parameter, e.g. `p.k1` or `self.k1`.
    pub param: &'a dyn Fn(u32) -> String,
    /// The names of the plan's temporaries.
    pub temps: &'a [String],
}

impl Expr {
    /// `a op b`, written so that `a + (−b)` is `a − b` and `a − (−b)` is `a + b`
    /// (identical in IEEE arithmetic, where subtraction is addition of the negation).
    pub fn bin(op: Op, a: Expr, b: Expr) -> Expr {
        match (op, b) {
            (Op::Add, Expr::Neg(b)) => Expr::Bin(Op::Sub, Box::new(a), b),
            (Op::Sub, Expr::Neg(b)) => Expr::Bin(Op::Add, Box::new(a), b),
            (op, b) => Expr::Bin(op, Box::new(a), Box::new(b)),
        }
    }

    /// `−e`, with `−(−e)` = `e`, negated constants folded and `−(a·b)` = `(−a)·b`,
    /// `−(a/b)` = `(−a)/b` (all exact in IEEE arithmetic, where negation only flips the
    /// sign bit and rounding is symmetric), so `−(2·x)` prints as `-2.0 * x`.
    pub fn negate(e: Expr) -> Expr {
        match e {
            Expr::Neg(inner) => *inner,
            Expr::Lit(q) => Expr::Lit(q.checked_neg().unwrap_or(q)),
            Expr::Bin(op @ (Op::Mul | Op::Div), a, b) => Expr::Bin(op, Box::new(Expr::negate(*a)), b),
            e => Expr::Neg(Box::new(e)),
        }
    }

    /// Is it a name (a parameter or a temporary), which costs nothing to read twice?
    pub fn is_name(&self) -> bool {
        matches!(self, Expr::Param(_) | Expr::Temp(_))
    }

    /// Arithmetic operations it performs: one per operator and per negation.
    pub fn ops(&self) -> usize {
        match self {
            Expr::Lit(_) | Expr::Param(_) | Expr::Temp(_) => 0,
            Expr::Neg(a) | Expr::Call(_, a) => 1 + a.ops(),
            Expr::Bin(_, a, b) => 1 + a.ops() + b.ops(),
        }
    }

    fn prec(&self) -> u8 {
        match self {
            Expr::Bin(op, ..) => op.prec(),
            Expr::Neg(_) => PREC_NEG,
            Expr::Lit(q) if q.is_negative() => PREC_NEG,
            _ => PREC_ATOM,
        }
    }

    /// The Rust text of the tree.
    pub fn text(&self, pr: &Printer<'_>) -> String {
        let mut out = String::new();
        self.write_at(pr, 0, &mut out);
        out
    }

    /// The terms of the outermost `+`/`−` chain and the operator before each (none before
    /// the first), each printed for its position; one term when the tree is not a sum.
    /// A statement too long for one line is broken before these operators.
    pub fn sum_terms(&self, pr: &Printer<'_>) -> Vec<(Option<&'static str>, String)> {
        let mut spine = Vec::new();
        let mut e = self;
        while let Expr::Bin(op @ (Op::Add | Op::Sub), a, b) = e {
            spine.push((op.symbol(), &**b));
            e = a;
        }
        let mut first = String::new();
        e.write_at(pr, if spine.is_empty() { 0 } else { Op::Add.prec() }, &mut first);
        let mut terms = vec![(None, first)];
        for (op, b) in spine.into_iter().rev() {
            let mut t = String::new();
            b.write_at(pr, Op::Add.prec() + 1, &mut t);
            terms.push((Some(op), t));
        }
        terms
    }

    /// `(a, b)` when the tree is `a · (b)` with `b` a sum: the factor printed as a left
    /// operand of `·`, and the sum, so a long statement can break inside the parentheses.
    pub fn scaled_sum(&self, pr: &Printer<'_>) -> Option<(String, &Expr)> {
        match self {
            Expr::Bin(Op::Mul, a, b) if matches!(**b, Expr::Bin(Op::Add | Op::Sub, ..)) => {
                let mut t = String::new();
                a.write_at(pr, Op::Mul.prec(), &mut t);
                Some((t, b))
            }
            _ => None,
        }
    }

    /// Text for a position that needs binding strength `min`: parenthesised when weaker.
    /// A left operand needs its operator's strength, a right operand more (left
    /// associativity), the operand of `-` an atom (so `−(−x)` never prints as `--x`).
    fn write_at(&self, pr: &Printer<'_>, min: u8, out: &mut String) {
        let paren = self.prec() < min;
        if paren {
            out.push('(');
        }
        match self {
            Expr::Lit(q) => out.push_str(&literal(*q)),
            Expr::Param(s) => out.push_str(&(pr.param)(*s)),
            Expr::Temp(k) => out.push_str(&pr.temps[*k]),
            Expr::Neg(a) => {
                out.push('-');
                a.write_at(pr, PREC_ATOM, out);
            }
            Expr::Bin(op, a, b) => {
                a.write_at(pr, op.prec(), out);
                out.push(' ');
                out.push_str(op.symbol());
                out.push(' ');
                b.write_at(pr, op.prec() + 1, out);
            }
            Expr::Call(f, a) => {
                out.push_str("__math::");
                out.push_str(f);
                out.push('(');
                a.write_at(pr, 0, out);
                out.push(')');
            }
        }
        if paren {
            out.push(')');
        }
    }
}

/// f64 literal of an exact rational (correctly rounded when numerator and denominator
/// are exact in f64), as proc-macro2 spells an unsuffixed f64 (always with a `.` or an exponent).
pub fn literal(q: Rational) -> String {
    let lit = proc_macro2::Literal::f64_unsuffixed(q.to_f64().abs()).to_string();
    if q.is_negative() { format!("-{lit}") } else { lit }
}

/// Unique identifiers for temporaries. A wished-for name that is taken gets the first
/// free suffix `_2`, `_3`, …, so two temporaries can never share a name whatever the
/// model's names are (`x^-2` and `inv_x^2` both wish for a name about `inv_x`).
#[derive(Debug, Default)]
pub struct Names {
    taken: BTreeSet<String>,
}

impl Names {
    /// A fresh identifier close to `wish` (which must be a valid identifier).
    pub fn fresh(&mut self, wish: &str) -> String {
        let mut name = wish.to_string();
        let mut k = 2;
        while self.taken.contains(&name) {
            name = format!("{wish}_{k}");
            k += 1;
        }
        self.taken.insert(name.clone());
        name
    }
}

/// A named intermediate value.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    /// `1 / p`
    Recip(u32),
    /// `p^e` (e ≥ 2) or `(1/p)^|e|` (e ≤ −2)
    Pow(u32, i32),
    /// product of the factors, in canonical order (at least two)
    Product(Vec<(u32, i32)>),
    /// a derived parameter, computed from its argument
    Derived(u32),
}

/// Longest wished-for name of a product temporary; longer products are `__prod…`.
const MAX_PRODUCT_NAME: usize = 40;

/// Builds `let` bindings and expressions.
#[derive(Debug)]
pub struct Plan<'a> {
    names: &'a [String],
    /// Derived parameters, symbols `params..` (empty: every symbol is a parameter).
    derived: &'a [Derived],
    params: usize,
    /// `(temporary, value)` in dependency order.
    lets: Vec<(usize, Expr)>,
    temps: Vec<String>,
    fresh: Names,
    memo: BTreeMap<Key, usize>,
    entries: BTreeMap<Poly, usize>,
    uses: BTreeMap<Poly, usize>,
}

impl<'a> Plan<'a> {
    /// A plan over parameters named `names`; `entries` are all polynomials to be
    /// assigned (with repetition), so that repeated ones are bound once.
    pub fn new<'p>(names: &'a [String], entries: impl IntoIterator<Item = &'p Poly>) -> Plan<'a> {
        let mut uses: BTreeMap<Poly, usize> = BTreeMap::new();
        for e in entries {
            // An entry and its negation share one computation; constants and bare parameters need none.
            let key = canonical_sign(e);
            if !trivial(&key) {
                *uses.entry(key).or_default() += 1;
            }
        }
        let params = names.len();
        Plan {
            names,
            derived: &[],
            params,
            lets: Vec::new(),
            temps: Vec::new(),
            fresh: Names::default(),
            memo: BTreeMap::new(),
            entries: BTreeMap::new(),
            uses,
        }
    }

    /// The same plan where symbols `params..` are the derived parameters `derived` (and
    /// `names` labels every symbol): each is bound once, on first use, after what its
    /// argument uses.
    pub fn with_derived(mut self, params: usize, derived: &'a [Derived]) -> Plan<'a> {
        self.params = params;
        self.derived = derived;
        self
    }

    /// The value of symbol `s`: a parameter as it is, a derived parameter through its
    /// temporary (bound here if this is its first use).
    pub fn symbol(&mut self, s: u32) -> Expr {
        let Some(d) = (s as usize).checked_sub(self.params).and_then(|i| self.derived.get(i)) else {
            return Expr::Param(s);
        };
        if let Some(&k) = self.memo.get(&Key::Derived(s)) {
            return Expr::Temp(k);
        }
        let arg = self.sum(&d.arg);
        let value = match d.func {
            DerivedFunc::Inv => Expr::bin(Op::Div, Expr::Lit(Rational::ONE), arg),
            f => Expr::Call(f.name(), Box::new(arg)),
        };
        let k = self.bind(&format!("__{}", d.label), value);
        self.memo.insert(Key::Derived(s), k);
        Expr::Temp(k)
    }

    /// A new temporary bound to `value`, named close to `wish`.
    pub fn bind(&mut self, wish: &str, value: Expr) -> usize {
        let k = self.temps.len();
        self.temps.push(self.fresh.fresh(wish));
        self.lets.push((k, value));
        k
    }

    /// A new temporary that the caller binds itself (its value is not in [`Plan::lets`]).
    pub fn name(&mut self, wish: &str) -> usize {
        let k = self.temps.len();
        self.temps.push(self.fresh.fresh(wish));
        k
    }

    /// The temporaries' names, indexed like [`Expr::Temp`].
    pub fn temps(&self) -> &[String] {
        &self.temps
    }

    /// The shared `let` bindings, in dependency order.
    pub fn lets(&self) -> &[(usize, Expr)] {
        &self.lets
    }

    fn label(&self, s: u32, e: i32) -> String {
        let p = &self.names[s as usize];
        match e {
            1 => p.clone(),
            -1 => format!("inv_{p}"),
            e if e > 0 => format!("{p}_pow{e}"),
            e => format!("inv_{p}_pow{}", e.unsigned_abs()),
        }
    }

    fn factor(&mut self, s: u32, e: i32) -> Expr {
        if e == 1 {
            return self.symbol(s);
        }
        let key = if e == -1 { Key::Recip(s) } else { Key::Pow(s, e) };
        if let Some(&k) = self.memo.get(&key) {
            return Expr::Temp(k);
        }
        let value = if e == -1 {
            Expr::bin(Op::Div, Expr::Lit(Rational::ONE), self.symbol(s))
        } else {
            // Square-and-multiply over p (e > 0) or 1/p (e < 0).
            let unit = if e > 0 { 1 } else { -1 };
            let (a, b) =
                if e % 2 == 0 { (self.factor(s, e / 2), self.factor(s, e / 2)) } else { (self.factor(s, e - unit), self.factor(s, unit)) };
            Expr::bin(Op::Mul, a, b)
        };
        let wish = format!("__{}", self.label(s, e));
        let k = self.bind(&wish, value);
        self.memo.insert(key, k);
        Expr::Temp(k)
    }

    /// The value of a monomial other than 1.
    fn monomial(&mut self, m: &Monomial) -> Expr {
        self.product_prefix(m.factors())
    }

    /// Left-to-right prefix products, each memoized: a·b·c shares a·b with a·b·d.
    fn product_prefix(&mut self, f: &[(u32, i32)]) -> Expr {
        if f.len() == 1 {
            return self.factor(f[0].0, f[0].1);
        }
        let key = Key::Product(f.to_vec());
        if let Some(&k) = self.memo.get(&key) {
            return Expr::Temp(k);
        }
        let head = self.product_prefix(&f[..f.len() - 1]);
        let last = self.factor(f[f.len() - 1].0, f[f.len() - 1].1);
        let labels: Vec<String> = f.iter().map(|&(s, e)| self.label(s, e)).collect();
        let wish = format!("__{}", labels.join("_"));
        let wish = if wish.len() > MAX_PRODUCT_NAME { "__prod".to_string() } else { wish };
        let k = self.bind(&wish, Expr::bin(Op::Mul, head, last));
        self.memo.insert(key, k);
        Expr::Temp(k)
    }

    /// `Σ q·m` without sharing at the entry level. Terms with equal |q| are grouped,
    /// `q·(a − b)` instead of `q·a − q·b`, which saves a multiplication per extra term.
    fn sum(&mut self, p: &Poly) -> Expr {
        // (|q| or zero for the constant, [(negative, monomial, |q|)])
        type Group<'m> = (Rational, Vec<(bool, &'m Monomial, Rational)>);
        let mut groups: Vec<Group<'_>> = Vec::new();
        for (m, q) in p.terms() {
            let mag = abs(q);
            // The constant term is its own group (key zero): it is a literal, not a product.
            let key = if m.is_one() { Rational::ZERO } else { mag };
            match groups.iter_mut().find(|(g, _)| *g == key) {
                Some((_, v)) => v.push((q.is_negative(), m, mag)),
                None => groups.push((key, vec![(q.is_negative(), m, mag)])),
            }
        }
        let mut out = Chain::default();
        for (key, terms) in groups {
            if key.is_zero() {
                let (neg, _, mag) = terms[0];
                out.push(self, neg, Expr::Lit(mag));
                continue;
            }
            // Inner signed sum, oriented so that its first term is positive.
            let flip = terms[0].0;
            let mut inner = Chain::default();
            for (neg, m, _) in &terms {
                let v = self.monomial(m);
                inner.push(self, *neg != flip, v);
            }
            let inner = inner.expr();
            let group = if key.is_one() { inner } else { Expr::bin(Op::Mul, Expr::Lit(key), inner) };
            out.push(self, flip, group);
        }
        out.expr()
    }

    /// The expression assigned for an entry; `wish` names its temporary if it is shared.
    /// Zero and other constants are literals with no arithmetic.
    pub fn entry(&mut self, p: &Poly, wish: &str) -> Expr {
        if let Some(q) = p.as_constant() {
            return Expr::Lit(q);
        }
        let key = canonical_sign(p);
        let negated = &key != p;
        let value = if let Some(&k) = self.entries.get(&key) {
            Expr::Temp(k)
        } else if self.uses.get(&key).copied().unwrap_or(0) > 1 {
            // A body that is already a temporary is shared as it is: no alias `let a = b;`.
            let k = match self.sum(&key) {
                Expr::Temp(k) => k,
                body => self.bind(wish, body),
            };
            self.entries.insert(key, k);
            Expr::Temp(k)
        } else {
            return self.sum(p);
        };
        if negated { Expr::negate(value) } else { value }
    }
}

/// Longest chain of `+`/`-` in one expression. A longer sum continues from a temporary
/// that holds its first part: the additions happen in the same order, so the value is
/// bitwise the same, while the expression trees (and syn's and prettyplease's recursion
/// over them) stay shallow for sums of thousands of terms.
const MAX_CHAIN: usize = 32;

/// A sum being built left to right.
#[derive(Debug, Default)]
struct Chain {
    acc: Option<Expr>,
    len: usize,
}

impl Chain {
    fn push(&mut self, plan: &mut Plan<'_>, negative: bool, t: Expr) {
        if self.len == MAX_CHAIN
            && let Some(a) = self.acc.take()
        {
            self.acc = Some(Expr::Temp(plan.bind("__sum", a)));
            self.len = 1;
        }
        self.acc = Some(combine(self.acc.take(), negative, t));
        self.len += 1;
    }

    fn expr(self) -> Expr {
        self.acc.unwrap_or(Expr::Lit(Rational::ZERO))
    }
}

/// `acc ± t`, or `t` / `−t` when there is no accumulator yet.
fn combine(acc: Option<Expr>, negative: bool, t: Expr) -> Expr {
    match (acc, negative) {
        (None, false) => t,
        (None, true) => Expr::negate(t),
        (Some(a), false) => Expr::bin(Op::Add, a, t),
        (Some(a), true) => Expr::bin(Op::Sub, a, t),
    }
}

fn abs(q: Rational) -> Rational {
    if q.is_negative() { q.checked_neg().unwrap_or(q) } else { q }
}

/// A constant or a bare parameter: nothing to share.
fn trivial(p: &Poly) -> bool {
    p.as_constant().is_some() || p.as_monomial().is_some_and(|(q, m)| q.is_one() && m.factors().len() == 1 && m.factors()[0].1 == 1)
}

/// `p` or `−p`, whichever has a positive leading coefficient.
fn canonical_sign(p: &Poly) -> Poly {
    match p.terms().next() {
        Some((_, q)) if q.is_negative() => p.neg().unwrap_or_else(|_| p.clone()),
        _ => p.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn print(e: &Expr) -> String {
        let names = ["a", "b", "c"];
        let param = |s: u32| names[s as usize].to_string();
        e.text(&Printer { param: &param, temps: &[] })
    }

    fn p(s: u32) -> Expr {
        Expr::Param(s)
    }

    #[test]
    fn parentheses_follow_the_tree() {
        let sum = Expr::bin(Op::Add, p(0), p(1));
        assert_eq!(print(&Expr::negate(sum.clone())), "-(a + b)");
        assert_eq!(print(&Expr::bin(Op::Sub, p(2), sum.clone())), "c - (a + b)");
        assert_eq!(print(&Expr::bin(Op::Sub, sum.clone(), p(2))), "a + b - c");
        assert_eq!(print(&Expr::bin(Op::Mul, Expr::Lit(Rational::int(2)), sum.clone())), "2.0 * (a + b)");
        assert_eq!(print(&Expr::bin(Op::Div, p(0), Expr::bin(Op::Mul, p(1), p(2)))), "a / (b * c)");
        assert_eq!(print(&Expr::bin(Op::Mul, Expr::Lit(Rational::int(-2)), p(0))), "-2.0 * a");
        assert_eq!(print(&Expr::Neg(Box::new(Expr::Neg(Box::new(p(0)))))), "-(-a)");
        assert_eq!(print(&Expr::bin(Op::Add, p(0), Expr::negate(p(1)))), "a - b");
        assert_eq!(print(&Expr::bin(Op::Sub, p(0), Expr::negate(sum))), "a + (a + b)");
        // Literals: a negative one binds like a prefix minus, a positive one like an atom.
        assert_eq!(print(&Expr::Neg(Box::new(Expr::Lit(Rational::int(-2))))), "-(-2.0)");
        assert_eq!(print(&Expr::Neg(Box::new(Expr::Lit(Rational::int(2))))), "-2.0");
        assert_eq!(print(&Expr::negate(Expr::bin(Op::Mul, p(0), p(1)))), "-a * b");
        assert_eq!(print(&Expr::negate(Expr::bin(Op::Div, Expr::Lit(Rational::int(3)), p(1)))), "-3.0 / b");
    }

    /// The `let`s and the expression a plan emits for `p` over parameters `names`.
    fn emitted(names: &[&str], p: &Poly) -> String {
        let names: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        let mut plan = Plan::new(&names, [p]);
        let e = plan.entry(p, "__entry");
        let temps = plan.temps().to_vec();
        let param = |s: u32| names[s as usize].clone();
        let pr = Printer { param: &param, temps: &temps };
        let mut out: Vec<String> = plan.lets().iter().map(|(k, v)| format!("{} = {}", temps[*k], v.text(&pr))).collect();
        out.push(e.text(&pr));
        out.join("; ")
    }

    #[test]
    fn powers_by_square_and_multiply() {
        let a = Poly::symbol(0);
        assert_eq!(emitted(&["a"], &a.pow(3).unwrap()), "__a_pow2 = a * a; __a_pow3 = __a_pow2 * a; __a_pow3");
        assert_eq!(emitted(&["a"], &a.pow(4).unwrap()), "__a_pow2 = a * a; __a_pow4 = __a_pow2 * __a_pow2; __a_pow4");
        assert_eq!(
            emitted(&["a"], &a.pow(-3).unwrap()),
            "__inv_a = 1.0 / a; __inv_a_pow2 = __inv_a * __inv_a; __inv_a_pow3 = __inv_a_pow2 * __inv_a; __inv_a_pow3"
        );
        assert_eq!(emitted(&["a"], &a.pow(-1).unwrap()), "__inv_a = 1.0 / a; __inv_a");
    }

    #[test]
    fn products_share_prefixes_and_long_names_are_shortened() {
        let (a, b) = (Poly::symbol(0), Poly::symbol(1));
        let ab2 = a.mul(&b.pow(2).unwrap()).unwrap().scale(Rational::int(3)).unwrap();
        assert_eq!(emitted(&["a", "b"], &ab2), "__b_pow2 = b * b; __a_b_pow2 = a * __b_pow2; 3.0 * __a_b_pow2");
        // "__" + 19 + "_" + 18 = 40 characters: kept; one more: `__prod`.
        let (n19, n18) = ("a".repeat(19), "b".repeat(18));
        assert_eq!(emitted(&[&n19, &n18], &a.mul(&b).unwrap()), format!("__{n19}_{n18} = {n19} * {n18}; __{n19}_{n18}"));
        let n19b = "b".repeat(19);
        assert_eq!(emitted(&[&n19, &n19b], &a.mul(&b).unwrap()), format!("__prod = {n19} * {n19b}; __prod"));
    }

    #[test]
    fn fresh_names_never_repeat() {
        let mut n = Names::default();
        let a = n.fresh("__inv_x_pow2");
        let b = n.fresh("__inv_x_pow2");
        let c = n.fresh("__inv_x_pow2_2");
        assert_eq!((a.as_str(), b.as_str()), ("__inv_x_pow2", "__inv_x_pow2_2"));
        assert_eq!(c, "__inv_x_pow2_2_2");
    }
}
