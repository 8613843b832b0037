//! The element rules: what each statement (mass, spring, damper, force, potential, load,
//! output, require) asks of its coefficient and its Δ, and what it adds to the model.

use super::algebra::{Val, Var};
use super::*;

impl Elaborator {
    /// Splits Δ into its coordinate and input parts, enforcing the rules of the element.
    pub(super) fn delta(&mut self, v: &Val, span: Span, rules: Rules) -> Res<Linear> {
        let word = rules.keyword;
        if !v.konst.is_zero() {
            self.diags.push(
                Diagnostic::error(span, format!("the {word}'s combination has a constant part `{}`", self.show(&v.konst)))
                    .with_label("not a combination of coordinates and inputs")
                    .with_help("a linear model has no offsets or preloads: remove the constant term"),
            );
            return Err(());
        }
        if v.terms.keys().any(|k| matches!(k, Var::CoordRate(_) | Var::InputRate(_) | Var::CoordAccel(_))) {
            self.diags.push(Diagnostic::error(span, format!("`der()` in the {word}'s combination")).with_label("holds a rate").with_help(
                "rates enter through the element itself (a `damper` on Δ, a `mass` on Δ); `der()` belongs in a force magnitude",
            ));
            return Err(());
        }
        let mut lin = Linear::default();
        for (var, c) in &v.terms {
            match var {
                Var::Coord(i) => lin.coords.push((*i, c.clone())),
                Var::Input(j) => lin.inputs.push((*j, c.clone())),
                Var::CoordRate(_) | Var::InputRate(_) | Var::CoordAccel(_) => {}
            }
        }
        if let Some(help) = rules.no_inputs
            && !lin.inputs.is_empty()
        {
            let name = &self.inputs[lin.inputs[0].0].name;
            self.diags.push(
                Diagnostic::error(span, format!("the {word} acts on the input `{name}`")).with_label("holds an input").with_help(help),
            );
            return Err(());
        }
        if lin.coords.is_empty() {
            self.diags.push(
                Diagnostic::error(span, format!("the {word} acts on no coordinate"))
                    .with_label("holds no coordinate")
                    .with_help("an element must involve at least one `coord`, or it contributes nothing to the equations"),
            );
            return Err(());
        }
        Ok(lin)
    }

    /// A mass, spring, damper or friction: coefficient of parameters only, Δ a combination
    /// of coordinates (and inputs where allowed), and units that make its energy a J or a W.
    pub(super) fn element(&mut self, coef: &ast::Expr, on: &ast::Expr, span: Span, kind: ElementKind) -> Res<Option<Element>> {
        let (c, d) = (self.eval(coef), self.eval(on));
        let (c, mut d) = (c?, d?);
        let rules = kind.rules();
        if rules.rate_order == 1 && d.nonlinear {
            // A mass or damper sees only the rate of its Δ: the constant of an expanded
            // position (the l·cos θ of a pendulum bob) has none.
            d.konst = Poly::zero();
        }
        if self.vanishes(&d, span, rules.keyword)? {
            return Ok(None);
        }
        self.note_linearised(&d, span, &format!("the {}'s Δ", rules.keyword));
        let (word, what, quantity, target) = (rules.keyword, rules.coefficient, rules.energy, rules.energy_unit);
        let coef_poly = self.param_only(&c, coef.span, what);
        let delta = self.delta(&d, on.span, rules);
        let (coef_poly, delta) = (coef_poly?, delta?);
        if coef_poly.is_zero() {
            self.diags.push(
                Diagnostic::error(coef.span, format!("{what} is identically zero"))
                    .with_label("zero for every parameter value")
                    .with_help(format!("this {word} contributes nothing; remove it or correct its coefficient")),
            );
            return Err(());
        }
        if kind == ElementKind::Friction {
            self.friction_sign(&coef_poly, coef.span)?;
        }
        // The element's energy ½·coef·(dᵏΔ/dtᵏ)² (friction's power F·|Δ̇|: degree 1) must
        // be in its energy unit.
        let d2 = d.dim.pow(rules.degree).unwrap_or(Dim::ONE);
        let per = d2.checked_div(Dim::SECOND.pow(rules.degree * rules.rate_order).unwrap_or(Dim::ONE));
        let got = per.and_then(|p| c.dim.checked_mul(p));
        if got != Some(target) {
            let need = per.and_then(|p| target.checked_div(p));
            let got_text = got.map_or("out of range".to_string(), |g| g.to_string());
            let need_text = need.map_or("?".to_string(), |n| n.to_string());
            self.diags.push(
                Diagnostic::error(coef.span, format!("unit mismatch in {word}: the {quantity} would be in {got_text}, not {target}"))
                    .with_label(format!("{what} has unit {}", c.dim))
                    .with_secondary(on.span, format!("Δ has unit {}", d.dim))
                    .with_help(format!("for this Δ, {what} needs unit {need_text}; or check the unit of Δ")),
            );
            return Err(());
        }
        Ok(Some(Element { kind, coef: coef_poly, delta, delta_name: self.let_name(on), span }))
    }

    /// A friction magnitude that is a negative constant would push along the sliding
    /// direction: refused. (A parameter expression is checked per parameter set.)
    fn friction_sign(&mut self, magnitude: &Poly, span: Span) -> Res<()> {
        let Some(value) = magnitude.as_constant() else { return Ok(()) };
        if value.is_negative() {
            self.diags.push(
                Diagnostic::error(span, format!("the friction magnitude is negative ({value})"))
                    .with_label("a Coulomb friction force is never negative")
                    .with_help("friction opposes the sliding rate by itself: give its magnitude, e.g. `friction 2000 on z_b - z_s;`"),
            );
            return Err(());
        }
        Ok(())
    }

    /// A Δ written nonlinearly whose first-order part holds no coordinate contributes only
    /// at fourth order (½·c·Δ̇² of a second-order Δ). For a mass that is ordinary
    /// kinematics (a pendulum bob's vertical velocity): no element, a note in the listing.
    /// For a spring, damper or force it is almost surely a mistake (a nonlinear energy
    /// belongs in a `potential`): an error, so that `spring k on x*th` does not compile into
    /// nothing.
    pub(super) fn vanishes(&mut self, d: &Val, span: Span, word: &str) -> Res<bool> {
        let first_order = d.terms.keys().any(|k| matches!(k, Var::Coord(_)));
        if !d.nonlinear || first_order || !d.konst.is_zero() {
            return Ok(false);
        }
        if word == "mass" {
            self.linearised.push(Linearisation { span, result: "the mass vanishes (its Δ is of second order)".into() });
            return Ok(true);
        }
        self.diags.push(
            Diagnostic::error(span, format!("this {word} vanishes when linearised about q = 0"))
                .with_label("its Δ has no first-order part: a product or an even function of coordinates")
                .with_help("a linear model keeps only first-order deflections; write a nonlinear energy as `potential V;` (e.g. `potential k/2*(x*th)^2` is of fourth order and also nothing), or linearise Δ"),
        );
        Err(())
    }

    /// Records that a statement was expanded, with its linear result.
    pub(super) fn note_linearised(&mut self, v: &Val, span: Span, what: &str) {
        if !v.nonlinear && v.quad.is_empty() {
            return;
        }
        let text = self.show_linear(v);
        self.linearised.push(Linearisation { span, result: format!("{what} ≈ {text}") });
    }

    /// `output NAME = EXPR;`: the first-order part of EXPR in coordinates, their rates
    /// and inputs; a constant part or an input rate is an error.
    pub(super) fn output(
        &mut self,
        name: &ast::Name,
        unit: Option<&Unit>,
        value: &ast::Expr,
        item: &ast::Item,
        file: &SourceFile,
    ) -> Res<OutputDef> {
        let v = self.eval(value)?;
        let written = match unit {
            None => v.dim.written(),
            Some(u) => {
                let dim = self.unit_dim(u)?;
                if dim != v.dim {
                    self.diags.push(
                        Diagnostic::error(u.span(), format!("the output's unit {dim} is not its expression's, {}", v.dim))
                            .with_label("declared here")
                            .with_secondary(value.span, format!("this has unit {}", v.dim))
                            .with_help(format!("declare `{}` (or an equal unit), or leave the unit out", v.dim.written())),
                    );
                    return Err(());
                }
                unit_text(file, u)
            }
        };
        if !v.konst.is_zero() {
            self.diags.push(
                Diagnostic::error(value.span, format!("the output has a constant part `{}`", self.show(&v.konst)))
                    .with_label("not a combination of coordinates, rates and inputs")
                    .with_help("an output of a linear model is zero at rest: remove the constant"),
            );
            return Err(());
        }
        if v.terms.keys().any(|k| matches!(k, Var::InputRate(_))) {
            self.diags.push(
                Diagnostic::error(value.span, "an output of an input rate")
                    .with_label("der() of an input")
                    .with_help("outputs combine coordinates, their rates and inputs"),
            );
            return Err(());
        }
        if !v.varies() {
            self.diags.push(Diagnostic::error(value.span, "the output is identically zero").with_label("zero").with_help("remove it"));
            return Err(());
        }
        self.note_linearised(&v, item.span, &format!("output `{}`", name.text));
        let (mut cq, mut cv, mut ca, mut d) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (k, c) in &v.terms {
            match k {
                Var::Coord(i) => cq.push((*i, c.clone())),
                Var::CoordRate(i) => cv.push((*i, c.clone())),
                Var::CoordAccel(i) => ca.push((*i, c.clone())),
                Var::Input(j) => d.push((*j, c.clone())),
                Var::InputRate(_) => {}
            }
        }
        Ok(OutputDef { name: name.text.clone(), unit: written, doc: item.doc.clone(), cq, cv, ca, d, span: item.span })
    }

    /// `load F along D;`: a constant force F (parameters only) along D adds L·F to Q0.
    pub(super) fn steady_force(&mut self, magnitude: &ast::Expr, along: &ast::Expr, span: Span) -> Res<()> {
        let (f, d) = (self.eval(magnitude), self.eval(along));
        let (f, d) = (f?, d?);
        let force = self.param_only(&f, magnitude.span, "a steady load");
        let delta = self.delta(&d, along.span, ElementKind::FORCE_RULES);
        let (force, delta) = (force?, delta?);
        if f.dim.checked_mul(d.dim) != Some(Dim::JOULE) {
            let need = Dim::JOULE.checked_div(d.dim).map_or("?".to_string(), |n| n.to_string());
            self.diags.push(
                Diagnostic::error(magnitude.span, format!("unit mismatch in load: its work F·Δ would not be in {}", Dim::JOULE))
                    .with_label(format!("the load has unit {}", f.dim))
                    .with_secondary(along.span, format!("Δ has unit {}", d.dim))
                    .with_help(format!("along this Δ the load needs unit {need}")),
            );
            return Err(());
        }
        for (i, c) in &delta.coords {
            let q = self.algebra(c.mul(&force), span)?;
            self.add_load(*i, &q, span)?;
        }
        Ok(())
    }

    pub(super) fn add_load(&mut self, i: usize, q: &Poly, span: Span) -> Res<()> {
        if self.load.len() < self.coords.len() {
            self.load.resize(self.coords.len(), Poly::zero());
        }
        let r = self.load[i].add_assign(q);
        self.algebra_unit(r, span)
    }

    /// `potential V;`: V to second order about q = 0. The constant is dropped; a
    /// first-order term in a coordinate means the origin is not an equilibrium (an error);
    /// the quadratic part becomes one conservative force per coordinate,
    /// Q_i = −∂V₂/∂q_i (so K += ∂²V/∂q∂q, B0 −= ∂²V/∂q∂u).
    pub(super) fn potential(&mut self, value: &ast::Expr, span: Span, load: bool) -> Res<Vec<Element>> {
        let v = self.eval(value)?;
        if v.dim != Dim::JOULE {
            self.diags.push(
                Diagnostic::error(value.span, format!("a potential energy must be in {}, this is in {}", Dim::JOULE, v.dim))
                    .with_label("not an energy")
                    .with_help("e.g. gravity `m*g*l*(1 - cos(theta))` or `-m*g*l*cos(theta)` (J = kg·m²/s²)"),
            );
            return Err(());
        }
        let rate = |k: &Var| matches!(k, Var::CoordRate(_) | Var::InputRate(_) | Var::CoordAccel(_));
        if v.terms.keys().any(rate) || v.quad.keys().any(|(a, b)| rate(a) || rate(b)) {
            self.diags.push(
                Diagnostic::error(value.span, "a potential energy depends on positions only")
                    .with_label("holds a rate")
                    .with_help("rates belong in a `damper` or a force law"),
            );
            return Err(());
        }
        let gradient: Vec<String> = v
            .terms
            .iter()
            .filter(|(k, _)| matches!(k, Var::Coord(_)))
            .map(|(k, c)| format!("∂V/∂{} = {}", self.var_name(*k), self.show(c)))
            .collect();
        if load {
            // The first-order part of a load's potential is the steady load: Q0 = −∇V.
            for (k, c) in v.terms.iter().filter(|(k, _)| matches!(k, Var::Coord(_))) {
                let Var::Coord(i) = k else { continue };
                let q = self.algebra(c.neg(), span)?;
                self.add_load(*i, &q, span)?;
            }
        } else if !gradient.is_empty() {
            self.diags.push(
                Diagnostic::error(value.span, format!("q = 0 is not an equilibrium of this potential: {}", gradient.join(", ")))
                    .with_label("has a first-order part")
                    .with_help("expand about the equilibrium: measure the coordinates from it (e.g. the angle of a pendulum from the vertical), or declare a steady load with `load V;`, whose static deflection K q = Q0 the kernel's `assemble_load` gives"),
            );
            return Err(());
        }
        let mut per: BTreeMap<usize, Linear> = BTreeMap::new();
        let mut push = |el: &mut Elaborator, i: usize, other: Var, c: Result<Poly, AlgebraError>| -> Res<()> {
            let c = el.algebra(c, span)?;
            let lin = per.entry(i).or_default();
            match other {
                Var::Coord(j) => lin.coords.push((j, c)),
                Var::Input(j) => lin.inputs.push((j, c)),
                Var::CoordRate(_) | Var::InputRate(_) | Var::CoordAccel(_) => {}
            }
            Ok(())
        };
        for ((a, b), c) in &v.quad.clone() {
            match (a, b) {
                (Var::Coord(i), _) if a == b => push(self, *i, *a, c.scale(Rational::int(-2)))?,
                _ => {
                    if let Var::Coord(i) = a {
                        push(self, *i, *b, c.neg())?;
                    }
                    if let Var::Coord(j) = b {
                        push(self, *j, *a, c.neg())?;
                    }
                }
            }
        }
        if per.is_empty() && !load {
            self.diags.push(
                Diagnostic::warning(span, "this potential has no second-order part in the coordinates")
                    .with_label("contributes nothing to the linear equations")
                    .with_help("remove it, or check the expression"),
            );
        }
        let quad: Vec<String> =
            v.quad.iter().map(|((a, b), c)| format!("({})·{}·{}", self.show(c), self.var_name(*a), self.var_name(*b))).collect();
        self.linearised
            .push(Linearisation { span, result: format!("V ≈ const + {}", if quad.is_empty() { "0".into() } else { quad.join(" + ") }) });
        Ok(per
            .into_iter()
            .map(|(i, mut mag)| {
                mag.coords.sort_by_key(|t| t.0);
                mag.inputs.sort_by_key(|t| t.0);
                let delta = Linear { coords: vec![(i, Poly::int(1))], ..Linear::default() };
                Element { kind: ElementKind::Force(mag), coef: Poly::int(1), delta, delta_name: None, span }
            })
            .collect())
    }

    pub(super) fn force(&mut self, magnitude: &ast::Expr, along: &ast::Expr, span: Span) -> Res<Element> {
        let (f, d) = (self.eval(magnitude), self.eval(along));
        let (f, d) = (f?, d?);
        let mut ok = true;
        if !f.konst.is_zero() || f.terms.is_empty() {
            self.diags.push(
                Diagnostic::error(magnitude.span, "a force magnitude must be a linear combination of inputs, coordinates and their rates")
                    .with_label(match (f.terms.is_empty(), f.konst.is_zero()) {
                        (true, true) => "identically zero",
                        (true, false) => "a constant force",
                        _ => "has a constant part",
                    })
                    .with_help("declare an excitation as an `input` (e.g. `input F9f: N;`) or write a force law such as `-2*f22/V*der(y) + 2*f22*psi`; a constant force has no place in a linear model"),
            );
            ok = false;
        }
        let delta = self.delta(&d, along.span, ElementKind::FORCE_RULES);
        if !ok {
            return Err(());
        }
        let delta = delta?;
        let got = f.dim.checked_mul(d.dim);
        if got != Some(Dim::JOULE) {
            let need = Dim::JOULE.checked_div(d.dim).map_or("?".to_string(), |n| n.to_string());
            self.diags.push(
                Diagnostic::error(
                    magnitude.span,
                    format!(
                        "unit mismatch in force: its virtual work F·δΔ would be in {}, not {}",
                        got.map_or("?".to_string(), |g| g.to_string()),
                        Dim::JOULE
                    ),
                )
                .with_label(format!("the force has unit {}", f.dim))
                .with_secondary(along.span, format!("Δ has unit {}", d.dim))
                .with_help(format!("along this Δ the force needs unit {need} (a moment for an angle, a force for a length)")),
            );
            return Err(());
        }
        self.note_linearised(&f, span, "the force");
        self.note_linearised(&d, span, "the force's direction");
        let mut mag = Linear::default();
        for (var, c) in f.terms {
            match var {
                Var::Coord(i) => mag.coords.push((i, c)),
                Var::Input(j) => mag.inputs.push((j, c)),
                Var::CoordRate(i) => mag.coord_rates.push((i, c)),
                Var::InputRate(j) => mag.input_rates.push((j, c)),
                Var::CoordAccel(_) => {
                    self.diags.push(
                        Diagnostic::error(magnitude.span, "an acceleration in a force law")
                            .with_label("holds `der(der(…))`")
                            .with_help("inertia belongs in a `mass` element; accelerations are for `output`s"),
                    );
                    return Err(());
                }
            }
        }
        Ok(Element { kind: ElementKind::Force(mag), coef: Poly::int(1), delta, delta_name: self.let_name(along), span })
    }

    pub(super) fn require(&mut self, lhs: &ast::Expr, rhs: &ast::Expr, span: Span, file: &SourceFile) -> Res<Require> {
        let (l, r) = (self.eval(lhs), self.eval(rhs));
        let (l, r) = (l?, r?);
        let (lp, rp) = (self.param_only(&l, lhs.span, "a relation"), self.param_only(&r, rhs.span, "a relation"));
        let (lp, rp) = (lp?, rp?);
        if l.dim != r.dim {
            self.diags.push(
                Diagnostic::error(span, "the two sides of the relation have different units")
                    .with_label("unit mismatch")
                    .with_secondary(lhs.span, format!("this has unit {}", l.dim))
                    .with_secondary(rhs.span, format!("this has unit {}", r.dim))
                    .with_help("a relation compares quantities of one kind, e.g. `x_f + x_a == l`"),
            );
            return Err(());
        }
        let diff = self.algebra(lp.sub(&rp), span)?;
        if diff.is_zero() {
            self.diags.push(
                Diagnostic::warning(span, "this relation holds for every parameter value")
                    .with_label("always true")
                    .with_help("remove it, or check that it says what you meant"),
            );
        } else if let Some((_, m)) = diff.as_monomial() {
            // lhs − rhs = q·Π pᵢ^eᵢ vanishes only where a parameter with eᵢ > 0 is zero.
            let zero: Vec<&str> = m.factors().iter().filter(|(_, e)| *e > 0).map(|(s, _)| self.params[*s as usize].name.as_str()).collect();
            let (message, label) = if zero.is_empty() {
                ("this relation holds for no parameter values".to_string(), "never true")
            } else {
                (format!("this relation holds only when `{}` is zero", zero.join("` or `")), "forces a parameter to zero")
            };
            self.diags.push(
                Diagnostic::error(span, message)
                    .with_label(label)
                    .with_help(format!("the two sides differ by `{}`; check the relation", self.show(&diff))),
            );
            return Err(());
        }
        let text = file.text().get(lhs.span.lo..rhs.span.hi).unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ");
        Ok(Require { lhs: lp, rhs: rp, span, text })
    }

    pub(super) fn check_masses(&mut self, elements: &[Element]) {
        let mut reached = vec![false; self.coords.len()];
        for e in elements.iter().filter(|e| e.kind == ElementKind::Mass) {
            for (i, _) in &e.delta.coords {
                reached[*i] = true;
            }
        }
        for (i, c) in self.coords.iter().enumerate() {
            if !reached[i] {
                self.diags.push(
                    Diagnostic::error(c.span, format!("coordinate `{}` has no mass", c.name))
                        .with_label("no `mass` term reaches it")
                        .with_help(format!(
                            "M would be singular; add an inertia, e.g. `mass <m> on {}` or a mass on a combination that includes it",
                            c.name
                        )),
                );
            }
        }
    }
}
