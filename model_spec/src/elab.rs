//! Elaboration: names resolved, `let`s substituted, every term checked linear,
//! coefficients checked to be parameter expressions, and every element's energy
//! checked to be in joules.
//!
//! All independent errors are collected; a `let` whose value failed is poisoned so
//! that its uses do not repeat the error.

use crate::ast::{self, BinOp, DeclKind, ExprKind, Func, ItemKind, Unit};
use crate::derived::{Derived, DerivedFunc};
use crate::diag::{Diagnostic, SourceFile, Span};
use crate::poly::{AlgebraError, Poly};
use crate::rational::Rational;
use crate::units::{Dim, UNIT_NAMES};
use std::collections::{BTreeMap, HashMap};

/// A declared parameter, coordinate or input.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Symbol {
    /// Its name.
    pub name: String,
    /// Its unit as written, e.g. `N*m/rad`.
    pub unit: String,
    /// Its dimension.
    pub dim: Dim,
    /// Its `///` documentation.
    pub doc: Vec<String>,
    /// Its declaration.
    pub span: Span,
}

/// A linear combination `Σ L_i q_i + Σ G_j u_j` (+ `Σ R_i q̇_i + Σ S_j u̇_j` in force laws)
/// with parameter-expression coefficients.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Linear {
    /// `(coordinate index, coefficient)`, sorted, no zero coefficients.
    pub coords: Vec<(usize, Poly)>,
    /// `(input index, coefficient)`, sorted, no zero coefficients.
    pub inputs: Vec<(usize, Poly)>,
    /// `(coordinate index, coefficient)` of rates `der(q)`; only in force magnitudes.
    pub coord_rates: Vec<(usize, Poly)>,
    /// `(input index, coefficient)` of rates `der(u)`; only in force magnitudes.
    pub input_rates: Vec<(usize, Poly)>,
}

fn dot(terms: &[(usize, Poly)], params: &[f64], x: &[f64]) -> f64 {
    terms.iter().map(|(i, c)| c.eval(params) * x[*i]).sum()
}

impl Linear {
    /// Numeric value `L·q + G·u` for given parameter values (rate terms excluded).
    pub fn eval(&self, params: &[f64], q: &[f64], u: &[f64]) -> f64 {
        dot(&self.coords, params, q) + dot(&self.inputs, params, u)
    }

    /// Numeric value including rate terms.
    pub fn eval_with_rates(&self, params: &[f64], q: &[f64], qd: &[f64], u: &[f64], ud: &[f64]) -> f64 {
        self.eval(params, q, u) + dot(&self.coord_rates, params, qd) + dot(&self.input_rates, params, ud)
    }

    /// Every coefficient, for scans over the symbols used.
    pub fn coefficients(&self) -> impl Iterator<Item = &Poly> {
        self.coords.iter().chain(&self.inputs).chain(&self.coord_rates).chain(&self.input_rates).map(|(_, c)| c)
    }
}

/// What an element contributes to the equations of motion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ElementKind {
    /// `T += ½ c Δ̇²`
    Mass,
    /// `V += ½ k Δ²`
    Spring,
    /// `D += ½ c Δ̇²` (Rayleigh dissipation)
    Damper,
    /// Virtual work `F δΔ`; the coefficient is 1 and the magnitude is `force`.
    Force(Linear),
}

/// What the language asks of an element kind: its keyword, the name of its coefficient,
/// the energy it adds (whose unit fixes the coefficient's), and what its Δ may hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rules {
    /// The statement keyword.
    pub keyword: &'static str,
    /// Its coefficient, in messages ("the stiffness").
    pub coefficient: &'static str,
    /// The energy (or power) it adds, in messages.
    pub energy: &'static str,
    /// The unit of that energy: J for T and V, W for D.
    pub energy_unit: Dim,
    /// The time derivative of Δ in the energy: 1 for ½·m·Δ̇² and ½·c·Δ̇², 0 for ½·k·Δ².
    pub rate_order: i32,
    /// May Δ hold inputs? `None`, or why not.
    pub no_inputs: Option<&'static str>,
}

impl ElementKind {
    /// The rules of a force (whose unit rule is on its magnitude, checked by `force`).
    pub const FORCE_RULES: Rules = Rules {
        keyword: "force",
        coefficient: "the force magnitude",
        energy: "virtual work F·δΔ",
        energy_unit: Dim::JOULE,
        rate_order: 0,
        no_inputs: Some("a force does work only through the coordinates; put input-dependent deflections in a spring or damper"),
    };

    /// The rules of this kind (a force's unit rule is on its magnitude, not a coefficient).
    pub fn rules(&self) -> Rules {
        const NO_INPUT_ACCELERATION: &str =
            "inertia acts on coordinates only: the model form M q̈ + C q̇ + K q = B0 u + B1 u̇ has no input accelerations";
        match self {
            ElementKind::Mass => Rules {
                keyword: "mass",
                coefficient: "the mass coefficient",
                energy: "kinetic energy ½·m·Δ̇²",
                energy_unit: Dim::JOULE,
                rate_order: 1,
                no_inputs: Some(NO_INPUT_ACCELERATION),
            },
            ElementKind::Spring => Rules {
                keyword: "spring",
                coefficient: "the stiffness",
                energy: "potential energy ½·k·Δ²",
                energy_unit: Dim::JOULE,
                rate_order: 0,
                no_inputs: None,
            },
            ElementKind::Damper => Rules {
                keyword: "damper",
                coefficient: "the damping coefficient",
                energy: "dissipation ½·c·Δ̇²",
                energy_unit: Dim::WATT,
                rate_order: 1,
                no_inputs: None,
            },
            ElementKind::Force(_) => Self::FORCE_RULES,
        }
    }
}

/// One element of the model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Element {
    /// Mass, spring, damper or force.
    pub kind: ElementKind,
    /// The coefficient (mass, stiffness, damping); 1 for a force.
    pub coef: Poly,
    /// The combination Δ it acts on.
    pub delta: Linear,
    /// The `let` that names Δ, when the element is written on a name (`mass m_f on z_cf`):
    /// the listing shows `z̈_cf` and defines `z_cf` once, as the model does.
    pub delta_name: Option<String>,
    /// The statement that declared it.
    pub span: Span,
}

/// A relation among parameters that the kernel must validate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Require {
    /// Left side.
    pub lhs: Poly,
    /// Right side.
    pub rhs: Poly,
    /// The statement, for messages.
    pub span: Span,
    /// The relation as written, e.g. `x_f + x_a == l`.
    pub text: String,
}

/// A checked model: the input of derivation and code generation.
#[derive(Debug, Clone)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// Its documentation.
    pub doc: Vec<String>,
    /// Parameters in declaration order (symbols `0..NP` of every [`Poly`]).
    pub params: Vec<Symbol>,
    /// Derived parameters (`sin`, `cos`, `sqrt` of parameters, reciprocals of sums),
    /// symbols `NP..` in the order they were first written.
    pub derived: Vec<Derived>,
    /// Generalized coordinates in declaration order.
    pub coords: Vec<Symbol>,
    /// Inputs in declaration order.
    pub inputs: Vec<Symbol>,
    /// Elements in source order.
    pub elements: Vec<Element>,
    /// Parameter relations.
    pub requires: Vec<Require>,
    /// Statements whose expressions were expanded about q = 0, and what they became.
    pub linearised: Vec<Linearisation>,
    /// The steady generalized load Q0 per coordinate (zero without `load` statements):
    /// the static deflection solves K q = Q0.
    pub load: Vec<Poly>,
    /// The `output` responses, in source order.
    pub outputs: Vec<OutputDef>,
    /// The source it came from.
    pub source: SourceFile,
}

impl Model {
    /// Parameter names, indexable by symbol, for printing polynomials.
    pub fn param_names(&self) -> Vec<String> {
        self.params.iter().map(|p| p.name.clone()).collect()
    }

    /// Names of every symbol, parameters then derived parameters, for printing polynomials.
    pub fn symbol_names(&self) -> Vec<String> {
        self.params.iter().map(|p| p.name.clone()).chain(self.derived.iter().map(|d| d.name.clone())).collect()
    }

    /// Identifier fragments of every symbol (a parameter's name, a derived parameter's
    /// label), for naming the kernel's temporaries.
    pub fn symbol_labels(&self) -> Vec<String> {
        self.params.iter().map(|p| p.name.clone()).chain(self.derived.iter().map(|d| d.label.clone())).collect()
    }

    /// The values of every symbol for parameter values `params` (each derived parameter
    /// computed from them as a kernel computes it; NaN or ±∞ outside its domain).
    pub fn symbol_values(&self, params: &[f64]) -> Vec<f64> {
        crate::derived::symbol_values(params, &self.derived)
    }

    /// Index of a parameter by name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// Index of a coordinate by name.
    pub fn coord_index(&self, name: &str) -> Option<usize> {
        self.coords.iter().position(|p| p.name == name)
    }

    /// Index of an input by name.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|p| p.name == name)
    }

    /// Parses a parameter expression such as `m1 + m2 + (m3 + m4)*a^2/4` in this
    /// model's parameter names (for tools and tests).
    pub fn param_expr(&self, text: &str) -> Result<Poly, crate::diag::Report> {
        let file = SourceFile::new("<expression>", text);
        let report = |diagnostics| crate::diag::Report { file: file.clone(), diagnostics };
        let expr = crate::on_parser_thread(&file, || {
            let tokens = crate::lex::tokenize(&file).map_err(|d| vec![d])?;
            crate::parse::parse_standalone_expr(&file, tokens)
        })
        .map_err(report)?;
        let mut names = HashMap::new();
        for (i, p) in self.params.iter().enumerate() {
            names.insert(p.name.clone(), Binding::Param(i));
        }
        let derived_keys =
            self.derived.iter().enumerate().map(|(i, d)| ((d.func, d.arg.clone()), (self.params.len() + i) as u32)).collect();
        let mut el =
            Elaborator { names, params: self.params.clone(), derived: self.derived.clone(), derived_keys, ..Elaborator::default() };
        match el.eval(&expr).and_then(|v| el.param_only(&v, expr.span, "the expression")) {
            Ok(_) if el.derived.len() > self.derived.len() => Err(report(vec![
                Diagnostic::error(
                    expr.span,
                    format!("`{}` is not a function of parameters that the model computes", el.derived[self.derived.len()].name),
                )
                .with_label("not in the model")
                .with_help("an expression here may use the model's parameters and the functions of them its equations use"),
            ])),
            Ok(p) => Ok(p),
            Err(()) => Err(report(el.diags)),
        }
    }
}

/// What a name refers to.
#[derive(Debug, Clone, Copy)]
enum Binding {
    Param(usize),
    Coord(usize),
    Input(usize),
    Let(usize),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Var {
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
struct Val {
    dim: Dim,
    konst: Poly,
    terms: BTreeMap<Var, Poly>,
    quad: BTreeMap<(Var, Var), Poly>,
    nonlinear: bool,
}

impl Val {
    fn number(q: Rational) -> Val {
        Val::of(Dim::ONE, Poly::constant(q), BTreeMap::new())
    }

    fn of(dim: Dim, konst: Poly, terms: BTreeMap<Var, Poly>) -> Val {
        Val { dim, konst, terms, quad: BTreeMap::new(), nonlinear: false }
    }

    fn is_exact_zero(&self) -> bool {
        self.konst.is_zero() && self.terms.is_empty() && self.quad.is_empty()
    }

    /// Depends on a coordinate or an input (to first or second order)?
    fn varies(&self) -> bool {
        !self.terms.is_empty() || !self.quad.is_empty()
    }
}

/// An `output`: y = C_q q + C_v q̇ + D u, each part a list of (index, coefficient).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputDef {
    /// Its name.
    pub name: String,
    /// Its unit (SI, from the expression).
    pub unit: String,
    /// Its `///` documentation.
    pub doc: Vec<String>,
    /// Coefficients of the coordinates.
    pub cq: Vec<(usize, Poly)>,
    /// Coefficients of the coordinate rates.
    pub cv: Vec<(usize, Poly)>,
    /// Coefficients of the coordinate accelerations (`der(der(q))`).
    pub ca: Vec<(usize, Poly)>,
    /// Coefficients of the inputs.
    pub d: Vec<(usize, Poly)>,
    /// The statement.
    pub span: Span,
}

impl OutputDef {
    /// Every coefficient.
    pub fn polys(&self) -> impl Iterator<Item = &Poly> {
        self.cq.iter().chain(&self.cv).chain(&self.ca).chain(&self.d).map(|(_, p)| p)
    }
}

/// A statement whose expressions the front end expanded about q = 0, for the listing:
/// where it is and what it became.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Linearisation {
    /// The statement.
    pub span: Span,
    /// What it was linearised to, in words (`Δ ≈ q0 + l0·q1`).
    pub result: String,
}

#[derive(Debug)]
enum LetState {
    Pending,
    Done(Val),
    Poisoned,
}

#[derive(Debug)]
struct Let {
    span: Span,
    state: LetState,
}

#[derive(Default)]
struct Elaborator {
    names: HashMap<String, Binding>,
    lets: Vec<Let>,
    params: Vec<Symbol>,
    coords: Vec<Symbol>,
    inputs: Vec<Symbol>,
    diags: Vec<Diagnostic>,
    linearised: Vec<Linearisation>,
    /// The steady generalized load Q0, per coordinate (empty until a `load`).
    load: Vec<Poly>,
    outputs: Vec<OutputDef>,
    derived: Vec<Derived>,
    /// The symbol of each derived parameter by function and argument, so equal ones are one.
    derived_keys: BTreeMap<(DerivedFunc, Poly), u32>,
}

type Res<T> = Result<T, ()>;

/// Longest identifier fragment of a derived parameter (the kernel's temporaries add to it).
const MAX_LABEL: usize = 24;

/// The unit as written: a single name is its own text (also one the front end wrote for a
/// body's coordinate, `m` or `rad`), a compound unit the source text under its span.
fn unit_text(file: &SourceFile, u: &Unit) -> String {
    if let Unit::Named(n) = u {
        return n.text.clone();
    }
    let s = u.span();
    file.text().get(s.lo..s.hi).unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Checks a parsed model. Warnings come back with the model; errors instead of it.
pub fn elaborate(ast: &ast::Model, file: &SourceFile) -> Result<(Model, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut el = Elaborator::default();
    el.declare(ast, file);
    let body = el.evaluate(ast, file);
    el.finish(ast, file, body)
}

/// What the second pass produced: the elements and relations, and whether a mass failed.
struct Body {
    elements: Vec<Element>,
    requires: Vec<Require>,
    mass_failed: bool,
}

const UNIT_FIX: &str = "units are built from kg, m, s, N, J, W, Pa and rad with `*`, `/`, `^n` and parentheses";

impl Elaborator {
    /// Pass 1: declarations and `let` names, so that declarations may come in any order.
    fn declare(&mut self, ast: &ast::Model, file: &SourceFile) {
        let mut first_decl: HashMap<String, Span> = HashMap::new();
        for item in &ast.items {
            let name = match &item.kind {
                ItemKind::Decl { name, .. } | ItemKind::Let { name, .. } | ItemKind::Output { name, .. } => name,
                _ => continue,
            };
            if let Some(first) = first_decl.get(&name.text) {
                self.diags.push(
                    Diagnostic::error(name.span, format!("`{}` is declared twice", name.text))
                        .with_label("second declaration")
                        .with_secondary(*first, "first declared here")
                        .with_help("every parameter, coordinate, input and `let` needs its own name; rename or remove one"),
                );
                continue;
            }
            first_decl.insert(name.text.clone(), name.span);
            if matches!(item.kind, ItemKind::Output { .. }) {
                // An output names a response; expressions cannot read it.
                continue;
            }
            let binding = match &item.kind {
                ItemKind::Decl { kind, unit, .. } => self.declare_symbol(*kind, name, unit, &item.doc, file),
                _ => {
                    self.lets.push(Let { span: name.span, state: LetState::Pending });
                    Binding::Let(self.lets.len() - 1)
                }
            };
            self.names.insert(name.text.clone(), binding);
        }
        if self.coords.is_empty() {
            self.diags.push(
                Diagnostic::error(ast.name.span, format!("model `{}` has no coordinates", ast.name.text))
                    .with_label("declares no `coord`")
                    .with_help("declare the generalized coordinates, e.g. `coord y: m;`, and the masses and springs that act on them"),
            );
        }
    }

    /// A parameter, coordinate or input with its unit checked.
    fn declare_symbol(&mut self, kind: DeclKind, name: &ast::Name, unit: &Unit, doc: &[String], file: &SourceFile) -> Binding {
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

    /// Pass 2: lets, elements and relations in source order.
    fn evaluate(&mut self, ast: &ast::Model, file: &SourceFile) -> Body {
        let mut body = Body { elements: Vec::new(), requires: Vec::new(), mass_failed: false };
        for item in &ast.items {
            match &item.kind {
                ItemKind::Decl { .. } => {}
                ItemKind::Let { name, value } => self.evaluate_let(name, value),
                ItemKind::Mass { coef, on } => match self.element(coef, on, item.span, ElementKind::Mass) {
                    Ok(e) => body.elements.extend(e),
                    Err(()) => body.mass_failed = true,
                },
                ItemKind::SpringDamper { spring, damper, on } => {
                    for (coef, kind) in [(spring, ElementKind::Spring), (damper, ElementKind::Damper)] {
                        if let Some(coef) = coef
                            && let Ok(e) = self.element(coef, on, item.span, kind)
                        {
                            body.elements.extend(e);
                        }
                    }
                }
                ItemKind::Force { magnitude, along } => {
                    if let Ok(e) = self.force(magnitude, along, item.span) {
                        body.elements.push(e);
                    }
                }
                ItemKind::Potential { value } => {
                    if let Ok(es) = self.potential(value, item.span, false) {
                        body.elements.extend(es);
                    }
                }
                ItemKind::Load { value, along: None } => {
                    if let Ok(es) = self.potential(value, item.span, true) {
                        body.elements.extend(es);
                    }
                }
                ItemKind::Load { value, along: Some(along) } => {
                    let _ = self.steady_force(value, along, item.span);
                }
                ItemKind::Output { name, unit, value } => {
                    if let Ok(o) = self.output(name, unit.as_ref(), value, item, file) {
                        self.outputs.push(o);
                    }
                }
                ItemKind::Require { lhs, rhs } => {
                    if let Ok(r) = self.require(lhs, rhs, item.span, file) {
                        body.requires.push(r);
                    }
                }
                // Lowered to coordinates, masses and springs before elaboration (bodies.rs).
                ItemKind::Body { .. } | ItemKind::Point { .. } | ItemKind::Link { .. } => {}
            }
        }
        body
    }

    /// Evaluates a `let`, or poisons it so that its uses are not reported again.
    fn evaluate_let(&mut self, name: &ast::Name, value: &ast::Expr) {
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

    /// Model-wide checks and warnings, then the model or every error.
    fn finish(mut self, ast: &ast::Model, file: &SourceFile, body: Body) -> Result<(Model, Vec<Diagnostic>), Vec<Diagnostic>> {
        if !body.mass_failed {
            // A failed mass statement would make "no mass" errors a mere echo of it.
            self.check_masses(&body.elements);
        }
        if !self.diags.iter().any(Diagnostic::is_error) {
            // Unused-symbol warnings are noise while elements are failing.
            self.warn_unused(&body.elements, &body.requires);
        }
        self.diags.sort_by_key(|d| d.span.lo);
        if self.diags.iter().any(Diagnostic::is_error) {
            return Err(self.diags);
        }
        self.load.resize(self.coords.len(), Poly::zero());
        let model = Model {
            name: ast.name.text.clone(),
            doc: ast.doc.clone(),
            params: self.params,
            derived: self.derived,
            coords: self.coords,
            inputs: self.inputs,
            elements: body.elements,
            requires: body.requires,
            linearised: self.linearised,
            load: self.load,
            outputs: self.outputs,
            source: file.clone(),
        };
        Ok((model, self.diags))
    }

    fn unit_dim(&mut self, u: &Unit) -> Res<Dim> {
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

    fn algebra_unit(&mut self, r: Result<(), AlgebraError>, span: Span) -> Res<()> {
        self.algebra(r.map(|()| Poly::zero()), span).map(|_| ())
    }

    fn algebra(&mut self, r: Result<Poly, AlgebraError>, span: Span) -> Res<Poly> {
        r.map_err(|e| {
            let help = match e {
                AlgebraError::Overflow => {
                    "exact coefficients must fit 128-bit fractions; simplify the expression or introduce a parameter for part of it"
                }
                AlgebraError::TooLarge => "the expanded polynomial would be too large; introduce a parameter for part of it",
                AlgebraError::NotMonomial => "divide only by a single product of parameters",
                AlgebraError::NegativePowerOfSum => "a negative power of a sum is not a polynomial; introduce a parameter for it",
            };
            self.diags
                .push(Diagnostic::error(span, format!("cannot evaluate this expression exactly: {e}")).with_label("here").with_help(help));
        })
    }

    fn describe_vars(&self, v: &Val) -> String {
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

    fn eval(&mut self, e: &ast::Expr) -> Res<Val> {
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
    fn der(&mut self, v: Val, span: Span) -> Res<Val> {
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
    fn power(&mut self, v: Val, n: i32, span: Span) -> Res<Val> {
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
    fn product(&mut self, a: Val, b: Val, span: Span) -> Res<Val> {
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

    fn accumulate<K: Ord>(&mut self, map: &mut BTreeMap<K, Poly>, k: K, c: Poly, span: Span) -> Res<()> {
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
    fn function(&mut self, f: Func, v: Val, span: Span) -> Res<Val> {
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

    /// sin c and cos c of a parameter expression c: (0, 1) for zero, else the derived pair,
    /// with sin(−u) = −sin u and cos(−u) = cos u so that a sign does not make a new pair.
    fn sin_cos(&mut self, c: &Poly, span: Span) -> Res<(Poly, Poly)> {
        if c.is_zero() {
            return Ok((Poly::zero(), Poly::int(1)));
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
    fn square_root(&mut self, v: Val, span: Span) -> Res<Val> {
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
    fn reciprocal(&mut self, b: &Poly, dim: Dim, span: Span) -> Res<Poly> {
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
    fn atom(&mut self, func: DerivedFunc, arg: Poly, dim: Dim, span: Span) -> u32 {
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
    fn chain(&mut self, first: &ast::Expr, rest: &[(BinOp, Span, ast::Expr)]) -> Res<Val> {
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
    fn binary(&mut self, a: Val, sa: Span, op: BinOp, op_span: Span, b: Val, sb: Span) -> Res<Val> {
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

    fn show(&self, p: &Poly) -> String {
        let names: Vec<String> = self.params.iter().map(|s| s.name.clone()).chain(self.derived.iter().map(|d| d.name.clone())).collect();
        p.display(&names).to_string()
    }

    fn lookup(&mut self, n: &str, span: Span) -> Res<Val> {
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
    fn similar(&self, n: &str) -> Option<String> {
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

    fn scale(&mut self, v: Val, k: &Poly, span: Span) -> Res<Val> {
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

    fn add(&mut self, a: Val, b: Val, subtract: bool, sa: Span, sb: Span, op: Span) -> Res<Val> {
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

    fn param_only(&mut self, v: &Val, span: Span, what: &str) -> Res<Poly> {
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

    /// Splits Δ into its coordinate and input parts, enforcing the rules of the element.
    fn delta(&mut self, v: &Val, span: Span, rules: Rules) -> Res<Linear> {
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

    /// The name of the `let` that `e` is, if it is one.
    fn let_name(&self, e: &ast::Expr) -> Option<String> {
        match &e.kind {
            ExprKind::Name(n) if matches!(self.names.get(n), Some(Binding::Let(_))) => Some(n.clone()),
            _ => None,
        }
    }

    /// A mass, spring or damper: coefficient of parameters only, Δ a combination of
    /// coordinates (and inputs where allowed), and units that make its energy a J or a W.
    fn element(&mut self, coef: &ast::Expr, on: &ast::Expr, span: Span, kind: ElementKind) -> Res<Option<Element>> {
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
        // The element's energy ½·coef·(dᵏΔ/dtᵏ)² must be in its energy unit.
        let d2 = d.dim.pow(2).unwrap_or(Dim::ONE);
        let per = d2.checked_div(Dim::SECOND.pow(2 * rules.rate_order).unwrap_or(Dim::ONE));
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

    /// A Δ written nonlinearly whose first-order part holds no coordinate contributes only
    /// at fourth order (½·c·Δ̇² of a second-order Δ). For a mass that is ordinary
    /// kinematics (a pendulum bob's vertical velocity): no element, a note in the listing.
    /// For a spring, damper or force it is almost surely a mistake (a nonlinear energy
    /// belongs in a `potential`): an error, so that `spring k on x*th` does not compile into
    /// nothing.
    fn vanishes(&mut self, d: &Val, span: Span, word: &str) -> Res<bool> {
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
    fn note_linearised(&mut self, v: &Val, span: Span, what: &str) {
        if !v.nonlinear && v.quad.is_empty() {
            return;
        }
        let text = self.show_linear(v);
        self.linearised.push(Linearisation { span, result: format!("{what} ≈ {text}") });
    }

    /// `output NAME = EXPR;`: the first-order part of EXPR in coordinates, their rates
    /// and inputs; a constant part or an input rate is an error.
    fn output(&mut self, name: &ast::Name, unit: Option<&Unit>, value: &ast::Expr, item: &ast::Item, file: &SourceFile) -> Res<OutputDef> {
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
    fn steady_force(&mut self, magnitude: &ast::Expr, along: &ast::Expr, span: Span) -> Res<()> {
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

    fn add_load(&mut self, i: usize, q: &Poly, span: Span) -> Res<()> {
        if self.load.len() < self.coords.len() {
            self.load.resize(self.coords.len(), Poly::zero());
        }
        let r = self.load[i].add_assign(q);
        self.algebra_unit(r, span)
    }

    /// `c1·q1 + c2·q2 …` of a value's first-order part, for notes.
    fn show_linear(&self, v: &Val) -> String {
        let parts: Vec<String> = v.terms.iter().map(|(k, c)| format!("({})·{}", self.show(c), self.var_name(*k))).collect();
        if parts.is_empty() { "0".into() } else { parts.join(" + ") }
    }

    fn var_name(&self, k: Var) -> String {
        match k {
            Var::Coord(i) => self.coords[i].name.clone(),
            Var::Input(i) => self.inputs[i].name.clone(),
            Var::CoordRate(i) => format!("der({})", self.coords[i].name),
            Var::CoordAccel(i) => format!("der(der({}))", self.coords[i].name),
            Var::InputRate(i) => format!("der({})", self.inputs[i].name),
        }
    }

    /// `potential V;`: V to second order about q = 0. The constant is dropped; a
    /// first-order term in a coordinate means the origin is not an equilibrium (an error);
    /// the quadratic part becomes one conservative force per coordinate,
    /// Q_i = −∂V₂/∂q_i (so K += ∂²V/∂q∂q, B0 −= ∂²V/∂q∂u).
    fn potential(&mut self, value: &ast::Expr, span: Span, load: bool) -> Res<Vec<Element>> {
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

    fn force(&mut self, magnitude: &ast::Expr, along: &ast::Expr, span: Span) -> Res<Element> {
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

    fn require(&mut self, lhs: &ast::Expr, rhs: &ast::Expr, span: Span, file: &SourceFile) -> Res<Require> {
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

    fn check_masses(&mut self, elements: &[Element]) {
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

    fn warn_unused(&mut self, elements: &[Element], requires: &[Require]) {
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
            o.cq.iter().chain(&o.cv).chain(&o.d).for_each(|(_, c)| mark(c));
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
                Diagnostic::warning(p.span, format!("parameter `{}` has no effect on the equations", p.name))
                    .with_label("unused")
                    .with_help("remove it, or use it in an element or a `require`"),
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

/// Levenshtein distance (strsim) when it is at most `limit`. Names whose lengths differ
/// by more than `limit` are refused before any table is built, so a "did you mean" over
/// a 100,000-character name costs a length count (declared names have at most 64). Tools'
/// "did you mean" (parameter-file keys) use it too.
pub fn edit_distance_within(a: &str, b: &str, limit: usize) -> Option<usize> {
    if a.chars().count().abs_diff(b.chars().count()) > limit {
        return None;
    }
    let d = strsim::levenshtein(a, b);
    (d <= limit).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::edit_distance_within;

    #[test]
    fn edit_distance_with_a_limit() {
        assert_eq!(edit_distance_within("K_cf", "K_cf", 2), Some(0));
        assert_eq!(edit_distance_within("K_cf", "K_ca", 2), Some(1));
        assert_eq!(edit_distance_within("kitten", "sitting", 2), None);
        assert_eq!(edit_distance_within("kitten", "sitting", 3), Some(3));
        assert_eq!(edit_distance_within("", "ab", 2), Some(2));
        assert_eq!(edit_distance_within("abc", "", 2), None);
        assert_eq!(edit_distance_within(&"x".repeat(100_000), "x", 2), None);
    }
}
