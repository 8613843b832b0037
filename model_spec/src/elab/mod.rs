//! Elaboration: names resolved, `let`s substituted, every term checked linear,
//! coefficients checked to be parameter expressions, and every element's energy
//! checked to be in joules.
//!
//! All independent errors are collected; a `let` whose value failed is poisoned so
//! that its uses do not repeat the error.
//!
//! This module holds the model's public types and the three passes (`declare`,
//! `evaluate`, `finish`); the [`Elaborator`]'s work is split by concern, one `impl` each:
//! [`names`] (declarations, lookups, `let`s, units, unused-name warnings), [`algebra`]
//! (the second-order algebra of expressions) and [`elements`] (what each statement asks
//! of its coefficient and Δ, and what it adds).

use crate::ast::{self, BinOp, DeclKind, ExprKind, Func, ItemKind, Unit};
use crate::derived::{Derived, DerivedFunc};
use crate::diag::{Diagnostic, SourceFile, Span};
use crate::poly::{AlgebraError, Poly};
use crate::rational::Rational;
use crate::units::{Dim, UNIT_NAMES};
use std::collections::{BTreeMap, HashMap};

mod algebra;
mod elements;
mod names;

pub(crate) use names::dim_of_unit;
use names::{Binding, Let, LetState, unit_text};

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
    /// Coulomb friction: the generalized force `−F·sgn(Δ̇)·∂Δ/∂q`, `F` the coefficient (a
    /// force or moment, parameters only, never negative), Δ̇ = L·q̇ + G·u̇. It is outside
    /// M, C, K: the kernel's `assemble_friction` gives F, L and G, and the nonlinear
    /// analyses (describing functions, the time response) use them.
    Friction,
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
    /// The power of that derivative: 2 for the quadratic energies, 1 for friction's F·|Δ̇|.
    pub degree: i32,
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
        degree: 1,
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
                degree: 2,
                no_inputs: Some(NO_INPUT_ACCELERATION),
            },
            ElementKind::Spring => Rules {
                keyword: "spring",
                coefficient: "the stiffness",
                energy: "potential energy ½·k·Δ²",
                energy_unit: Dim::JOULE,
                rate_order: 0,
                degree: 2,
                no_inputs: None,
            },
            ElementKind::Damper => Rules {
                keyword: "damper",
                coefficient: "the damping coefficient",
                energy: "dissipation ½·c·Δ̇²",
                energy_unit: Dim::WATT,
                rate_order: 1,
                degree: 2,
                no_inputs: None,
            },
            ElementKind::Friction => Rules {
                keyword: "friction",
                coefficient: "the friction magnitude",
                energy: "dissipated power F·|Δ̇|",
                energy_unit: Dim::WATT,
                rate_order: 1,
                degree: 1,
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
    /// Whether the model has `load` statements at all (whose Q0 may still vanish, e.g. a
    /// potential flat at q = 0).
    pub declares_load: bool,
    /// The `output` responses, in source order.
    pub outputs: Vec<OutputDef>,
    /// The source it came from.
    pub source: SourceFile,
}

impl Model {
    /// The Coulomb friction elements, in source order (the kernel's friction index).
    pub fn frictions(&self) -> impl Iterator<Item = &Element> {
        self.elements.iter().filter(|e| e.kind == ElementKind::Friction)
    }

    /// Each friction element's label for reports and the kernel's `FRICTIONS`: the `let`
    /// it acts on by name, else its Δ in ASCII (`z_b - z_s`, `(1/2)*y1 - u`).
    pub fn friction_labels(&self) -> Vec<String> {
        let names = self.symbol_names();
        let plain: Vec<String> =
            self.frictions().map(|e| e.delta_name.clone().unwrap_or_else(|| self.ascii_combination(&e.delta, &names))).collect();
        // Labels name the elements in tables and CSV headers: a second element on the same
        // Δ is `x #2`, not a second column `x`.
        let mut out: Vec<String> = Vec::with_capacity(plain.len());
        for (k, label) in plain.iter().enumerate() {
            let seen = plain[..k].iter().filter(|l| *l == label).count();
            out.push(if seen == 0 { label.clone() } else { format!("{label} #{}", seen + 1) });
        }
        out
    }

    /// `c1*q1 + c2*q2 - …` of a Δ's coordinate and input parts.
    fn ascii_combination(&self, l: &Linear, names: &[String]) -> String {
        let vars = l.coords.iter().map(|(i, c)| (&self.coords[*i].name, c)).chain(l.inputs.iter().map(|(j, c)| (&self.inputs[*j].name, c)));
        let mut out = String::new();
        for (k, (name, c)) in vars.enumerate() {
            let (neg, mag) = match c.as_constant() {
                Some(q) if q.is_negative() => (true, c.neg().unwrap_or_else(|_| c.clone())),
                _ => (false, c.clone()),
            };
            out.push_str(match (k, neg) {
                (0, false) => "",
                (0, true) => "-",
                (_, true) => " - ",
                (_, false) => " + ",
            });
            if mag != Poly::int(1) {
                let _ = std::fmt::Write::write_fmt(&mut out, format_args!("({})*", mag.display(names)));
            }
            out.push_str(name);
        }
        out
    }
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
        let expr = crate::lex::on_parser_thread(&file, || {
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
    /// A `load` statement was met.
    declares_load: bool,
    outputs: Vec<OutputDef>,
    derived: Vec<Derived>,
    /// The symbol of each derived parameter by function and argument, so equal ones are one.
    derived_keys: BTreeMap<(DerivedFunc, Poly), u32>,
}

type Res<T> = Result<T, ()>;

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
                ItemKind::Friction { magnitude, on } => {
                    if let Ok(Some(e)) = self.element(magnitude, on, item.span, ElementKind::Friction) {
                        body.elements.push(e);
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
                    self.declares_load = true;
                    if let Ok(es) = self.potential(value, item.span, true) {
                        body.elements.extend(es);
                    }
                }
                ItemKind::Load { value, along: Some(along) } => {
                    self.declares_load = true;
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
            declares_load: self.declares_load,
            outputs: self.outputs,
            source: file.clone(),
        };
        Ok((model, self.diags))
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
