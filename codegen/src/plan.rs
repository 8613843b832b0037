//! Evaluation plan for `assemble`: shared reciprocals, powers and monomial products
//! are bound once as `let`s, entries that repeat (symmetric pairs, equal or opposite
//! entries) are computed once, and every arithmetic operation is counted.

use model_spec::poly::{Monomial, Poly};
use model_spec::rational::Rational;
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::BTreeMap;

/// A named intermediate value.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    /// `1 / p`
    Recip(u32),
    /// `p^e` (e ≥ 2) or `(1/p)^|e|` (e ≤ −2)
    Pow(u32, i32),
    /// product of the factors, in canonical order (at least two)
    Product(Vec<(u32, i32)>),
}

/// Builds `let` bindings and expressions, counting arithmetic.
#[derive(Debug)]
pub struct Plan<'a> {
    names: &'a [String],
    lets: Vec<(Ident, TokenStream)>,
    memo: BTreeMap<Key, Ident>,
    entries: BTreeMap<Poly, Ident>,
    uses: BTreeMap<Poly, usize>,
    /// Arithmetic operations (+, −, ×, ÷, negation) emitted so far.
    pub ops: usize,
    next: usize,
}

/// f64 literal of an exact rational (correctly rounded when numerator and denominator are exact in f64).
pub fn literal(q: Rational) -> TokenStream {
    let lit = Literal::f64_unsuffixed(q.to_f64().abs());
    if q.is_negative() { quote!(-#lit) } else { quote!(#lit) }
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
        Plan { names, lets: Vec::new(), memo: BTreeMap::new(), entries: BTreeMap::new(), uses, ops: 0, next: 0 }
    }

    /// Is this expression a plain identifier (a parameter or a bound temporary)?
    pub fn is_name(&self, e: &TokenStream) -> bool {
        let mut it = e.clone().into_iter();
        matches!((it.next(), it.next()), (Some(proc_macro2::TokenTree::Ident(_)), None))
    }

    /// The `let` statements, in dependency order.
    pub fn lets(&self) -> TokenStream {
        let stmts = self.lets.iter().map(|(n, e)| quote!(let #n = #e;));
        quote!(#(#stmts)*)
    }

    fn param(&self, s: u32) -> Ident {
        format_ident!("{}", self.names[s as usize])
    }

    fn bind(&mut self, key: Key, name: Ident, value: TokenStream, ops: usize) -> Ident {
        self.ops += ops;
        self.lets.push((name.clone(), value));
        self.memo.insert(key, name.clone());
        name
    }

    fn temp(&mut self) -> Ident {
        self.next += 1;
        format_ident!("__t{}", self.next - 1)
    }

    fn factor(&mut self, s: u32, e: i32) -> Ident {
        if e == 1 {
            return self.param(s);
        }
        let key = if e == -1 { Key::Recip(s) } else { Key::Pow(s, e) };
        if let Some(n) = self.memo.get(&key) {
            return n.clone();
        }
        let p = &self.names[s as usize];
        if e == -1 {
            let v = self.param(s);
            return self.bind(key, format_ident!("__inv_{}", p), quote!(1.0 / #v), 1);
        }
        // Square-and-multiply over p (e > 0) or 1/p (e < 0).
        let unit = if e > 0 { 1 } else { -1 };
        let (a, b) =
            if e % 2 == 0 { (self.factor(s, e / 2), self.factor(s, e / 2)) } else { (self.factor(s, e - unit), self.factor(s, unit)) };
        let name = if e > 0 { format_ident!("__{}_{}", p, e.unsigned_abs()) } else { format_ident!("__inv_{}_{}", p, e.unsigned_abs()) };
        self.bind(key, name, quote!(#a * #b), 1)
    }

    /// The value of a monomial other than 1, as an identifier.
    fn monomial(&mut self, m: &Monomial) -> Ident {
        self.product_prefix(m.factors())
    }

    /// Left-to-right prefix products, each memoized: a·b·c shares a·b with a·b·d.
    fn product_prefix(&mut self, f: &[(u32, i32)]) -> Ident {
        if f.len() == 1 {
            return self.factor(f[0].0, f[0].1);
        }
        let key = Key::Product(f.to_vec());
        if let Some(n) = self.memo.get(&key) {
            return n.clone();
        }
        let head = self.product_prefix(&f[..f.len() - 1]);
        let last = self.factor(f[f.len() - 1].0, f[f.len() - 1].1);
        let name = self.temp();
        self.bind(key, name, quote!(#head * #last), 1)
    }

    /// `Σ q·m` without sharing at the entry level. Terms with equal |q| are grouped,
    /// `q·(a − b)` instead of `q·a − q·b`, which saves a multiplication per extra term.
    fn sum(&mut self, p: &Poly) -> TokenStream {
        let mut groups: Vec<(Rational, Vec<(bool, &Monomial)>)> = Vec::new();
        for (m, q) in p.terms() {
            let mag = if q.is_negative() { q.checked_neg().unwrap_or(q) } else { q };
            let key = if m.is_one() { Rational::ZERO } else { mag };
            match groups.iter_mut().find(|(g, _)| *g == key) {
                Some((_, v)) => v.push((q.is_negative(), m)),
                None => groups.push((key, vec![(q.is_negative(), m)])),
            }
        }
        let mut out: Option<TokenStream> = None;
        for (mag, terms) in groups {
            if mag.is_zero() {
                // The constant term is a literal.
                let (neg, _) = terms[0];
                let q = p.as_constant().unwrap_or(Rational::ZERO);
                let c = p.terms().find(|(m, _)| m.is_one()).map_or(q, |(_, q)| q);
                let lit = literal(if neg { c.checked_neg().unwrap_or(c) } else { c });
                out = Some(self.combine(out, neg, lit));
                continue;
            }
            // Inner signed sum, oriented so that its first term is positive.
            let flip = terms[0].0;
            let mut inner: Option<TokenStream> = None;
            for (neg, m) in &terms {
                let v = self.monomial(m);
                inner = Some(self.combine(inner, *neg != flip, quote!(#v)));
            }
            let inner = inner.unwrap_or_default();
            let group = if mag.is_one() {
                inner
            } else {
                self.ops += 1;
                let lit = literal(mag);
                if terms.len() > 1 { quote!(#lit * (#inner)) } else { quote!(#lit * #inner) }
            };
            let group = if out.is_some() && terms.len() > 1 && mag.is_one() { quote!((#group)) } else { group };
            out = Some(self.combine(out, flip, group));
        }
        out.unwrap_or_else(|| quote!(0.0))
    }

    /// `acc ± t`, or `t` / `−t` when there is no accumulator yet; counts the operation.
    fn combine(&mut self, acc: Option<TokenStream>, negative: bool, t: TokenStream) -> TokenStream {
        match (acc, negative) {
            (None, false) => t,
            (None, true) => {
                self.ops += 1;
                quote!(-#t)
            }
            (Some(a), false) => {
                self.ops += 1;
                quote!(#a + #t)
            }
            (Some(a), true) => {
                self.ops += 1;
                quote!(#a - #t)
            }
        }
    }

    /// The expression assigned for an entry; zero is the literal `0.0` with no arithmetic.
    pub fn entry(&mut self, p: &Poly) -> TokenStream {
        if let Some(q) = p.as_constant() {
            return literal(q);
        }
        let key = canonical_sign(p);
        let negated = &key != p;
        let shared = self.uses.get(&key).copied().unwrap_or(0) > 1;
        let value = if let Some(n) = self.entries.get(&key) {
            quote!(#n)
        } else if shared {
            let body = self.sum(&key);
            let name = self.temp();
            self.lets.push((name.clone(), body));
            self.entries.insert(key.clone(), name.clone());
            quote!(#name)
        } else {
            return self.sum(p);
        };
        if negated {
            self.ops += 1;
            quote!(-#value)
        } else {
            value
        }
    }
}

/// A constant or a bare parameter: nothing to share.
fn trivial(p: &Poly) -> bool {
    p.as_constant().is_some() || p.as_monomial().is_some_and(|(q, m)| q.is_one() && m.factors() == [(m.factors()[0].0, 1)])
}

/// `p` or `−p`, whichever has a positive leading coefficient.
fn canonical_sign(p: &Poly) -> Poly {
    match p.terms().next() {
        Some((_, q)) if q.is_negative() => p.neg().unwrap_or_else(|_| p.clone()),
        _ => p.clone(),
    }
}

/// An expression for `p` with parameters read through `access`, without sharing (for `validate`).
pub fn inline_expr(p: &Poly, access: &dyn Fn(u32) -> TokenStream) -> TokenStream {
    if p.is_zero() {
        return quote!(0.0);
    }
    let mut out = TokenStream::new();
    for (i, (m, q)) in p.terms().enumerate() {
        let mag = if q.is_negative() { q.checked_neg().unwrap_or(q) } else { q };
        let mut t = if !mag.is_one() || m.is_one() { Some(literal(mag)) } else { None };
        let mut divisors = Vec::new();
        for &(s, e) in m.factors() {
            let v = access(s);
            for _ in 0..e.unsigned_abs() {
                if e > 0 {
                    t = Some(match t {
                        Some(t) => quote!(#t * #v),
                        None => v.clone(),
                    });
                } else {
                    divisors.push(v.clone());
                }
            }
        }
        let mut t = t.unwrap_or_else(|| quote!(1.0));
        for d in divisors {
            t = quote!(#t / #d);
        }
        out = match (i, q.is_negative()) {
            (0, false) => t,
            (0, true) => quote!(-(#t)),
            (_, false) => quote!(#out + #t),
            (_, true) => quote!(#out - #t),
        };
    }
    out
}
