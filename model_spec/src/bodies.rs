//! Bodies, points and links, lowered to the core language before elaboration.
//!
//! A `body` declares a coordinate for each of its free rigid-body motions (metres for a
//! translation, radians for a rotation) and puts its mass on each free translation and
//! its principal inertia on each free rotation (T = ½ m v² + ½ Σ J ω² about its reference
//! point, the centre of mass). A `point` is an offset r on a body. A link
//! `spring K between A and B along n` is a spring on the deflection
//! Δ = n · (u_A − u_B), where the small-angle displacement of a point is u = t + θ × r
//! (t the body's translations, θ its rotations, each zero when fixed); an end may be
//! `ground` (u = 0) or an input, which moves that end by its value along n. The result is
//! ordinary `coord`, `mass` and `spring`/`damper` items with the spans of what the user
//! wrote, so every later check (units, linearity, the energies) applies unchanged.
//!
//! A body may instead (or as well) `moves (MOTION = EXPR, …)`: that motion is a
//! combination of declared coordinates (the section of a carbody whose heave is
//! `z_f - x_cf*alpha_f`), with the body's mass or inertia on it if it has one; a body with
//! neither is a massless frame that only carries points. A link's end may also be a
//! parenthesised expression of inputs, e.g. the mean of two wheels `(z1 + z3)/2`.

use crate::ast::{Axis, BinOp, DeclKind, Dof, End, Expr, ExprKind, Item, ItemKind, Model, Name, Unit};
use crate::diag::{Diagnostic, Span};
use crate::rational::Rational;
use std::collections::HashMap;

/// Largest deviation of an axis's |n|² from 1 accepted (decimal components such as
/// 0.7071068 are as exact as the user can write them).
const AXIS_TOL: f64 = 1e-9;

/// A body as the lowering knows it.
#[derive(Debug, Clone)]
struct BodyInfo {
    /// Each motion as an expression of coordinates (a free motion's own name), by [`Dof`] index.
    free: [Option<Expr>; 6],
    span: Span,
}

/// A point: its body and offset.
#[derive(Debug, Clone)]
struct PointInfo {
    body: String,
    at: [Expr; 3],
}

/// Lowers bodies, points and links to `coord`, `mass` and `spring`/`damper` items;
/// a model without them is returned unchanged.
pub fn lower(ast: &Model) -> Result<Model, Vec<Diagnostic>> {
    if !ast.items.iter().any(|i| matches!(i.kind, ItemKind::Body { .. } | ItemKind::Point { .. } | ItemKind::Link { .. })) {
        return Ok(ast.clone());
    }
    let mut cx = Lowering::default();
    cx.collect(ast);
    let mut items = Vec::new();
    for item in &ast.items {
        match &item.kind {
            ItemKind::Body { name, mass, inertia, free, moves } => {
                items.extend(cx.body(item, name, mass.as_ref(), inertia.as_ref(), free));
                items.extend(cx.moved_inertia(item, mass.as_ref(), inertia.as_ref(), moves));
            }
            ItemKind::Point { .. } => {}
            ItemKind::Link { spring, damper, a, b, axis } => {
                if let Some(on) = cx.deflection(a, b, axis, item.span) {
                    items
                        .push(Item { kind: ItemKind::SpringDamper { spring: spring.clone(), damper: damper.clone(), on }, ..item.clone() });
                }
            }
            _ => items.push(item.clone()),
        }
    }
    if !cx.diags.is_empty() {
        return Err(cx.diags);
    }
    Ok(Model { items, ..ast.clone() })
}

#[derive(Default)]
struct Lowering {
    bodies: HashMap<String, BodyInfo>,
    points: HashMap<String, PointInfo>,
    /// Inputs by name (a link's end may be one).
    inputs: HashMap<String, Span>,
    diags: Vec<Diagnostic>,
}

impl Lowering {
    /// Bodies, points and inputs by name; a coordinate claimed twice (by two bodies, a body
    /// and a `coord`, or one body twice) and repeated names are errors here.
    fn collect(&mut self, ast: &Model) {
        let mut claimed: HashMap<String, Span> = HashMap::new();
        for item in &ast.items {
            if let ItemKind::Decl { kind, name, .. } = &item.kind {
                match kind {
                    DeclKind::Coord => {
                        claimed.insert(name.text.clone(), name.span);
                    }
                    DeclKind::Input => {
                        self.inputs.insert(name.text.clone(), name.span);
                    }
                    DeclKind::Param => {}
                }
            }
        }
        for item in &ast.items {
            match &item.kind {
                ItemKind::Body { name, free, moves, .. } => {
                    if let Some(first) = self.bodies.get(&name.text) {
                        let first = first.span;
                        self.twice(name, first, "body");
                        continue;
                    }
                    let mut slots: [Option<Expr>; 6] = Default::default();
                    let named = free.iter().map(|(d, s, c)| (d, s, Expr { kind: ExprKind::Name(c.text.clone()), span: c.span }, Some(c)));
                    let moved = moves.iter().map(|(d, s, e)| (d, s, e.clone(), None));
                    for (dof, dof_span, motion, coord) in named.chain(moved) {
                        let k = Dof::ALL.iter().position(|d| d == dof).unwrap_or(0);
                        if slots[k].is_some() {
                            self.diags.push(
                                Diagnostic::error(*dof_span, format!("`{}` of body `{}` is given twice", dof.word(), name.text))
                                    .with_label("again")
                                    .with_help("give each motion once, in `free (…)` or in `moves (…)`"),
                            );
                            continue;
                        }
                        let Some(coord) = coord else {
                            slots[k] = Some(motion);
                            continue;
                        };
                        if let Some(first) = claimed.get(&coord.text) {
                            self.diags.push(
                                Diagnostic::error(coord.span, format!("coordinate `{}` is claimed twice", coord.text))
                                    .with_label("claimed again here")
                                    .with_secondary(*first, "first declared or claimed here")
                                    .with_help("each coordinate belongs to one motion of one body; a body's `free (…)` declares it, so drop the `coord` or rename one"),
                            );
                            continue;
                        }
                        claimed.insert(coord.text.clone(), coord.span);
                        slots[k] = Some(motion);
                    }
                    self.bodies.insert(name.text.clone(), BodyInfo { free: slots, span: name.span });
                }
                ItemKind::Point { name, body, at } => {
                    if let Some(input) = self.inputs.get(&name.text) {
                        // A link's end could mean either: refused.
                        self.diags.push(
                            Diagnostic::error(name.span, format!("point `{}` has the name of an input", name.text))
                                .with_label("ambiguous as a link's end")
                                .with_secondary(*input, "the input")
                                .with_help("rename the point, e.g. `p_…`"),
                        );
                        continue;
                    }
                    if let Some(first) = self.points.get(&name.text) {
                        let first = self.bodies.get(&first.body).map_or(name.span, |b| b.span);
                        self.twice(name, first, "point");
                        continue;
                    }
                    let mut at = at.clone();
                    for e in at.iter_mut().filter(|e| is_plain_number(e) && !is_zero(e)) {
                        self.plain_offset(&name.text, e);
                        // Kept as 0, so that the links using the point say nothing more.
                        *e = Expr { kind: ExprKind::Number(Rational::ZERO), span: e.span };
                    }
                    self.points.insert(name.text.clone(), PointInfo { body: body.text.clone(), at });
                }
                _ => {}
            }
        }
        // Unknown bodies, once every body is known (declarations may come in any order).
        for item in &ast.items {
            if let ItemKind::Point { body, .. } = &item.kind
                && !self.bodies.contains_key(&body.text)
            {
                let known: Vec<&str> = self.bodies.keys().map(String::as_str).collect();
                let help = if known.is_empty() {
                    "declare it first: `body NAME: mass M, free (…);`".to_string()
                } else {
                    format!("the bodies are {}", sorted(&known))
                };
                self.diags.push(
                    Diagnostic::error(body.span, format!("point on unknown body `{}`", body.text))
                        .with_label("no such body")
                        .with_help(help),
                );
            }
        }
    }

    /// A point's offset component written as a plain number: an offset is a length, and
    /// the language has no unit literals, so `1.5` would be refused later at the link that
    /// uses the point, as a sum of a length and a number. Said here, at the number.
    fn plain_offset(&mut self, point: &str, plain: &Expr) {
        self.diags.push(
            Diagnostic::error(plain.span, format!("the offset of point `{point}` is a length, but this is a plain number"))
                .with_label("a number without a unit")
                .with_help("declare a length and write it here (`param x_p: m;` … `at (x_p, 0, 0)`), or a multiple of one (`1.5*a`); 0 needs no unit"),
        );
    }

    fn twice(&mut self, name: &Name, first: Span, what: &str) {
        self.diags.push(
            Diagnostic::error(name.span, format!("{what} `{}` is declared twice", name.text))
                .with_label("second declaration")
                .with_secondary(first, "first declared here")
                .with_help(format!("give every {what} its own name")),
        );
    }

    /// A body's coordinates and inertia elements.
    fn body(
        &mut self,
        item: &Item,
        name: &Name,
        mass: Option<&Expr>,
        inertia: Option<&[Expr; 3]>,
        free: &[(Dof, Span, Name)],
    ) -> Vec<Item> {
        let mut out = Vec::new();
        for (dof, dof_span, coord) in free {
            let Some(info) = self.bodies.get(&name.text) else { continue };
            // A motion rejected in `collect` (free twice, claimed twice) is not declared again.
            let k = Dof::ALL.iter().position(|d| d == dof).unwrap_or(0);
            if info.free[k].as_ref().is_none_or(|c| c.span != coord.span || !matches!(&c.kind, ExprKind::Name(n) if *n == coord.text)) {
                continue;
            }
            let unit = Unit::Named(Name { text: if dof.rotation() { "rad" } else { "m" }.into(), span: *dof_span });
            let mut doc = item.doc.clone();
            doc.push(format!("{} of body `{}`", dof.word(), name.text));
            out.push(Item { kind: ItemKind::Decl { kind: DeclKind::Coord, name: coord.clone(), unit }, span: item.span, doc });
            let coef = if dof.rotation() { inertia.map(|j| j[dof.axis()].clone()) } else { mass.cloned() };
            let Some(coef) = coef else {
                let (what, fix) = if dof.rotation() { ("inertia", "add `inertia (Jx, Jy, Jz)`") } else { ("mass", "add `mass M`") };
                self.diags.push(
                    Diagnostic::error(*dof_span, format!("body `{}` moves in `{}` but has no {what}", name.text, dof.word()))
                        .with_label(format!("free without {what}"))
                        .with_help(format!("{fix}, or do not free `{}`", dof.word())),
                );
                continue;
            };
            let on = Expr { kind: ExprKind::Name(coord.text.clone()), span: coord.span };
            out.push(Item { kind: ItemKind::Mass { coef, on }, span: item.span, doc: Vec::new() });
        }
        out
    }

    /// The mass or inertia of a body on each motion it `moves` by an expression: none
    /// for a motion the body has no mass or inertia for (a massless frame).
    fn moved_inertia(&self, item: &Item, mass: Option<&Expr>, inertia: Option<&[Expr; 3]>, moves: &[(Dof, Span, Expr)]) -> Vec<Item> {
        moves
            .iter()
            .filter_map(|(dof, _, motion)| {
                let coef = if dof.rotation() { inertia.map(|j| j[dof.axis()].clone()) } else { mass.cloned() }?;
                // A zero inertia about an axis the body moves about is no element.
                if matches!(coef.kind, ExprKind::Number(q) if q.is_zero()) {
                    return None;
                }
                Some(Item { kind: ItemKind::Mass { coef, on: motion.clone() }, span: item.span, doc: Vec::new() })
            })
            .collect()
    }

    /// Δ = n · (u_a − u_b) as an expression, or an error (unknown end, non-unit axis, an
    /// end that cannot move).
    fn deflection(&mut self, a: &End, b: &End, axis: &Axis, span: Span) -> Option<Expr> {
        let n2 = axis.n.iter().map(|c| c.to_f64() * c.to_f64()).sum::<f64>();
        if (n2 - 1.0).abs() > AXIS_TOL {
            self.diags.push(
                Diagnostic::error(axis.span, format!("the axis is not a unit vector: |n|² = {n2}"))
                    .with_label("not of length 1")
                    .with_help("divide the components by the vector's length, e.g. `(0.6, 0, 0.8)` for the direction (3, 0, 4)"),
            );
            return None;
        }
        let mut terms = Vec::new();
        for (end, sign) in [(a, Rational::ONE), (b, Rational::int(-1))] {
            self.end_terms(end, sign, axis, &mut terms)?;
        }
        if terms.is_empty() {
            let show = |e: &End| match e {
                End::Name(n) => format!("`{}`", n.text),
                End::Expr(_) => "an expression".to_string(),
            };
            self.diags.push(
                Diagnostic::error(span, format!("the link between {} and {} never deflects", show(a), show(b)))
                    .with_label("no free motion moves either end along the axis")
                    .with_help("free a motion of one of the bodies, or choose another axis"),
            );
            return None;
        }
        Some(sum(terms, span))
    }

    /// The terms of ±n · u of one end.
    fn end_terms(&mut self, end: &End, sign: Rational, axis: &Axis, out: &mut Vec<Term>) -> Option<()> {
        let end = match end {
            End::Expr(e) => {
                // An expression of inputs moves this end by its value along the axis.
                out.push(Term { coef: sign, offset: None, value: e.clone() });
                return Some(());
            }
            End::Name(n) => n,
        };
        if end.text == "ground" {
            return Some(());
        }
        if self.inputs.contains_key(&end.text) {
            // The input moves this end by its value along the axis.
            out.push(Term { coef: sign, offset: None, value: Expr { kind: ExprKind::Name(end.text.clone()), span: end.span } });
            return Some(());
        }
        let Some(point) = self.points.get(&end.text).cloned() else {
            let mut known: Vec<&str> = self.points.keys().map(String::as_str).collect();
            known.extend(self.inputs.keys().map(String::as_str));
            self.diags.push(
                Diagnostic::error(end.span, format!("unknown end `{}`", end.text))
                    .with_label("not a point, `ground` or an input")
                    .with_help(if known.is_empty() {
                        "declare it with `point NAME on BODY at (x, y, z);`".into()
                    } else {
                        format!("ends are `ground` or one of {}", sorted(&known))
                    }),
            );
            return None;
        };
        let body = self.bodies.get(&point.body)?.clone();
        let coord = |d: Dof| body.free[Dof::ALL.iter().position(|x| *x == d).unwrap_or(0)].clone();
        // u = t + θ × r: u_x = x + θy rz − θz ry, u_y = y + θz rx − θx rz, u_z = z + θx ry − θy rx.
        let rows: [Row; 3] = [
            (Dof::X, [(Dof::Pitch, 2, 1), (Dof::Yaw, 1, -1)]),
            (Dof::Y, [(Dof::Yaw, 0, 1), (Dof::Roll, 2, -1)]),
            (Dof::Z, [(Dof::Roll, 1, 1), (Dof::Pitch, 0, -1)]),
        ];
        for (k, (translation, rotations)) in rows.into_iter().enumerate() {
            let nk = axis.n[k];
            if nk.is_zero() {
                continue;
            }
            let c = sign.checked_mul(nk).ok()?;
            if let Some(t) = coord(translation) {
                out.push(Term { coef: c, offset: None, value: t });
            }
            for (rot, r, s) in rotations {
                if let Some(theta) = coord(rot) {
                    out.push(Term { coef: c.checked_mul(Rational::int(s)).ok()?, offset: Some(point.at[r].clone()), value: theta });
                }
            }
        }
        Some(())
    }
}

/// A component of u = t + θ × r: the translation, then two (rotation, offset component,
/// sign) terms.
type Row = (Dof, [(Dof, usize, i64); 2]);

/// `coef · offset · value` (a motion, an input or an end's expression).
struct Term {
    coef: Rational,
    offset: Option<Expr>,
    value: Expr,
}

/// Σ terms as one chain, every synthesised node spanning the link statement.
fn sum(terms: Vec<Term>, span: Span) -> Expr {
    let product = |t: Term| -> (bool, Expr) {
        let neg = t.coef.is_negative();
        let mag = if neg { t.coef.checked_neg().unwrap_or(t.coef) } else { t.coef };
        let mut factors = Vec::new();
        if mag != Rational::ONE {
            factors.push(Expr { kind: ExprKind::Number(mag), span });
        }
        if let Some(o) = t.offset {
            // Parenthesised by construction: the offset is one operand of the product.
            factors.push(o);
        }
        factors.push(t.value);
        let mut it = factors.into_iter();
        let first = it.next().unwrap_or(Expr { kind: ExprKind::Number(Rational::ONE), span });
        let rest: Vec<(BinOp, Span, Expr)> = it.map(|e| (BinOp::Mul, span, e)).collect();
        let e = if rest.is_empty() { first } else { Expr { kind: ExprKind::Chain(Box::new(first), rest), span } };
        (neg, e)
    };
    let mut it = terms.into_iter().map(product);
    let Some((neg0, first)) = it.next() else { return Expr { kind: ExprKind::Number(Rational::ZERO), span } };
    let first = if neg0 { Expr { kind: ExprKind::Neg(Box::new(first)), span } } else { first };
    let rest: Vec<(BinOp, Span, Expr)> = it.map(|(neg, e)| (if neg { BinOp::Sub } else { BinOp::Add }, span, e)).collect();
    if rest.is_empty() { first } else { Expr { kind: ExprKind::Chain(Box::new(first), rest), span } }
}

fn sorted(names: &[&str]) -> String {
    let mut v: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    v.sort();
    v.join(", ")
}

/// Does `e` hold no name (only numbers and operators)?
fn is_plain_number(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number(_) => true,
        ExprKind::Name(_) => false,
        ExprKind::Neg(x) | ExprKind::Pow(x, _) | ExprKind::Der(x) | ExprKind::Call(_, x) => is_plain_number(x),
        ExprKind::Chain(first, rest) => is_plain_number(first) && rest.iter().all(|(_, _, x)| is_plain_number(x)),
    }
}

/// Is `e` the literal 0 (or −0), which needs no unit?
fn is_zero(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number(q) => q.is_zero(),
        ExprKind::Neg(x) => is_zero(x),
        _ => false,
    }
}
