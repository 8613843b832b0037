//! Names: declarations (parameters, coordinates, inputs with their units), what a name
//! refers to, `let`s (evaluated once, poisoned on error so one mistake is reported once),
//! "did you mean", and the warnings about names that nothing uses.

use super::algebra::{Val, Var};
use super::*;

/// What a name refers to.
#[derive(Debug, Clone, Copy)]
pub(super) enum Binding {
    Param(usize),
    Coord(usize),
    Input(usize),
    Let(usize),
}

#[derive(Debug)]
pub(super) enum LetState {
    Pending,
    Done(Val),
    Poisoned,
}

#[derive(Debug)]
pub(super) struct Let {
    pub(super) span: Span,
    pub(super) state: LetState,
}

/// The dimension of a parsed unit, or the diagnostics of an unknown unit name.
pub(crate) fn dim_of_unit(u: &Unit) -> Result<Dim, Vec<Diagnostic>> {
    let mut el = Elaborator::default();
    el.unit_dim(u).map_err(|_| el.diags)
}

/// The unit as written: a single name is its own text (also one the front end wrote for a
/// body's coordinate, `m` or `rad`), a compound unit the source text under its span.
pub(super) fn unit_text(file: &SourceFile, u: &Unit) -> String {
    if let Unit::Named(n) = u {
        return n.text.clone();
    }
    let s = u.span();
    file.text().get(s.lo..s.hi).unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ")
}

pub(super) const UNIT_FIX: &str = "units are built from kg, m, s, N, J, W, Pa and rad with `*`, `/`, `^n` and parentheses";

impl Elaborator {
    /// A parameter, coordinate or input with its unit checked.
    pub(super) fn declare_symbol(&mut self, kind: DeclKind, name: &ast::Name, unit: &Unit, doc: &[String], file: &SourceFile) -> Binding {
        let dim = self.unit_dim(unit);
        let sym = Symbol {
            name: name.text.clone(),
            unit: unit_text(file, unit),
            dim: dim.unwrap_or(Dim::ONE),
            doc: doc.to_vec(),
            span: name.span,
        };
        let (list, make): (&mut Vec<Symbol>, fn(usize) -> Binding) = match kind {
            DeclKind::Param => (&mut self.params, Binding::Param),
            DeclKind::Coord => (&mut self.coords, Binding::Coord),
            DeclKind::Input => (&mut self.inputs, Binding::Input),
        };
        list.push(sym);
        make(list.len() - 1)
    }

    pub(super) fn unit_dim(&mut self, u: &Unit) -> Res<Dim> {
        let overflow = |el: &mut Elaborator, s: Span| {
            el.diags.push(Diagnostic::error(s, "unit exponent out of range").with_label("too large").with_help(UNIT_FIX));
        };
        match u {
            Unit::One(_) => Ok(Dim::ONE),
            Unit::Named(n) => Dim::named(&n.text).ok_or_else(|| {
                let names: Vec<&str> = UNIT_NAMES.iter().map(|(n, _)| *n).collect();
                self.diags.push(
                    Diagnostic::error(n.span, format!("unknown unit `{}`", n.text))
                        .with_label("not a unit of the model language")
                        .with_help(format!("use one of {} (SI, no prefixes: write `N` and give values in newtons)", names.join(", "))),
                );
            }),
            Unit::Product(first, rest) => {
                // Every factor is checked, so each unknown unit is reported.
                let head = self.unit_dim(first);
                let dims: Vec<Res<Dim>> = rest.iter().map(|(_, f)| self.unit_dim(f)).collect();
                let mut d = head?;
                for ((divides, _), f) in rest.iter().zip(dims) {
                    let f = f?;
                    d = if *divides { d.checked_div(f) } else { d.checked_mul(f) }.ok_or_else(|| overflow(self, u.span()))?;
                }
                Ok(d)
            }
            Unit::Pow(a, n, _) => {
                let d = self.unit_dim(a)?;
                d.pow(*n).ok_or_else(|| overflow(self, u.span()))
            }
        }
    }

    pub(super) fn lookup(&mut self, n: &str, span: Span) -> Res<Val> {
        let Some(b) = self.names.get(n).copied() else {
            let mut d = Diagnostic::error(span, format!("unknown name `{n}`")).with_label("not declared");
            // Suggestions past what a report shows would only cost time.
            let suggestion = if self.diags.len() < crate::diag::MAX_RENDERED { self.similar(n) } else { None };
            d = match suggestion {
                Some(s) => d.with_help(format!("did you mean `{s}`? Otherwise declare it with `param`, `coord`, `input` or `let`")),
                None => d.with_help(format!(
                    "declare it, e.g. `param {n}: <unit>;`, `coord {n}: <unit>;`, `input {n}: <unit>;` or `let {n} = …;`"
                )),
            };
            self.diags.push(d);
            return Err(());
        };
        let one = Poly::int(1);
        Ok(match b {
            Binding::Param(i) => Val::of(self.params[i].dim, Poly::symbol(i as u32), BTreeMap::new()),
            Binding::Coord(i) => Val::of(self.coords[i].dim, Poly::zero(), BTreeMap::from([(Var::Coord(i), one)])),
            Binding::Input(i) => Val::of(self.inputs[i].dim, Poly::zero(), BTreeMap::from([(Var::Input(i), one)])),
            Binding::Let(i) => match &self.lets[i].state {
                LetState::Done(v) => v.clone(),
                LetState::Poisoned => return Err(()),
                LetState::Pending => {
                    let at = self.lets[i].span;
                    self.diags.push(
                        Diagnostic::error(span, format!("`{n}` is used before its `let`"))
                            .with_label("used here")
                            .with_secondary(at, "defined later here")
                            .with_help("move the `let` above its first use (a `let` cannot refer to itself or to later ones)"),
                    );
                    return Err(());
                }
            },
        })
    }

    /// A declared name close to `n` (edit distance ≤ 2, or equal ignoring case).
    pub(super) fn similar(&self, n: &str) -> Option<String> {
        let mut best: Option<(usize, &String)> = None;
        for name in self.names.keys() {
            let d = if name.eq_ignore_ascii_case(n) { Some(0) } else { edit_distance_within(name, n, 2) };
            if let Some(d) = d
                && best.is_none_or(|(bd, bn)| d < bd || (d == bd && name < bn))
            {
                best = Some((d, name));
            }
        }
        best.map(|(_, s)| s.clone())
    }

    /// Evaluates a `let`, or poisons it so that its uses are not reported again.
    pub(super) fn evaluate_let(&mut self, name: &ast::Name, value: &ast::Expr) {
        // A duplicate name is already reported; only the first binding is evaluated.
        let Some(Binding::Let(i)) = self.names.get(&name.text).copied() else { return };
        if self.lets[i].span != name.span {
            return;
        }
        self.lets[i].state = match self.eval(value) {
            Ok(v) => LetState::Done(v),
            Err(()) => LetState::Poisoned,
        };
    }

    /// The name of the `let` that `e` is, if it is one.
    pub(super) fn let_name(&self, e: &ast::Expr) -> Option<String> {
        match &e.kind {
            ExprKind::Name(n) if matches!(self.names.get(n), Some(Binding::Let(_))) => Some(n.clone()),
            _ => None,
        }
    }

    pub(super) fn describe_vars(&self, v: &Val) -> String {
        let vars: std::collections::BTreeSet<Var> = v.terms.keys().copied().chain(v.quad.keys().flat_map(|&(a, b)| [a, b])).collect();
        let names: Vec<String> = vars
            .iter()
            .take(3)
            .map(|k| match k {
                Var::Coord(i) => format!("coordinate `{}`", self.coords[*i].name),
                Var::Input(i) => format!("input `{}`", self.inputs[*i].name),
                Var::CoordRate(i) => format!("the rate of `{}`", self.coords[*i].name),
                Var::CoordAccel(i) => format!("the acceleration of `{}`", self.coords[*i].name),
                Var::InputRate(i) => format!("the rate of `{}`", self.inputs[*i].name),
            })
            .collect();
        names.join(", ")
    }

    pub(super) fn var_name(&self, k: Var) -> String {
        match k {
            Var::Coord(i) => self.coords[i].name.clone(),
            Var::Input(i) => self.inputs[i].name.clone(),
            Var::CoordRate(i) => format!("der({})", self.coords[i].name),
            Var::CoordAccel(i) => format!("der(der({}))", self.coords[i].name),
            Var::InputRate(i) => format!("der({})", self.inputs[i].name),
        }
    }

    pub(super) fn show(&self, p: &Poly) -> String {
        let names: Vec<String> = self.params.iter().map(|s| s.name.clone()).chain(self.derived.iter().map(|d| d.name.clone())).collect();
        p.display(&names).to_string()
    }

    /// `c1·q1 + c2·q2 …` of a value's first-order part, for notes.
    pub(super) fn show_linear(&self, v: &Val) -> String {
        let parts: Vec<String> = v.terms.iter().map(|(k, c)| format!("({})·{}", self.show(c), self.var_name(*k))).collect();
        if parts.is_empty() { "0".into() } else { parts.join(" + ") }
    }

    pub(super) fn warn_unused(&mut self, elements: &[Element], requires: &[Require]) {
        let np = self.params.len();
        let mut used_p = vec![false; np + self.derived.len()];
        let mut used_u = vec![false; self.inputs.len()];
        let mut mark = |p: &Poly| p.symbols().into_iter().for_each(|s| used_p[s as usize] = true);
        for e in elements {
            mark(&e.coef);
            let mut lins = vec![&e.delta];
            if let ElementKind::Force(m) = &e.kind {
                lins.push(m);
            }
            for l in lins {
                l.coefficients().for_each(&mut mark);
                for (j, _) in l.inputs.iter().chain(&l.input_rates) {
                    used_u[*j] = true;
                }
            }
        }
        for q in &self.load {
            mark(q);
        }
        for o in &self.outputs {
            o.cq.iter().chain(&o.cv).chain(&o.ca).chain(&o.d).for_each(|(_, c)| mark(c));
        }
        for r in requires {
            mark(&r.lhs);
            mark(&r.rhs);
        }
        // A derived parameter in use uses what its argument holds (only earlier symbols).
        for (i, d) in self.derived.iter().enumerate().rev() {
            if used_p[np + i] {
                d.arg.symbols().into_iter().for_each(|s| used_p[s as usize] = true);
            }
        }
        for p in self.params.iter().zip(&used_p).filter(|(_, used)| !**used).map(|(p, _)| p) {
            self.diags.push(
                Diagnostic::warning(p.span, format!("parameter `{}` has no effect on the equations or the outputs", p.name))
                    .with_label("unused")
                    .with_help("remove it, or use it in an element, a load, an output or a `require`"),
            );
        }
        for u in self.inputs.iter().zip(&used_u).filter(|(_, used)| !**used).map(|(u, _)| u) {
            self.diags.push(
                Diagnostic::warning(u.span, format!("input `{}` drives nothing", u.name))
                    .with_label("unused")
                    .with_help("remove it, or use it in a spring, damper or force"),
            );
        }
    }
}
