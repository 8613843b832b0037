//! The `.eom` modelling language for linear mechanical systems.
//!
//! Pipeline (private stages): text → tokens (`lex`) → syntax tree (`parse`) → checked
//! model (`elab`) → exact symbolic equations of motion (`derive`) → the checks of the
//! derived mass matrix (`structure`). [`compile`] runs it all and returns a
//! [`Compiled`] model or a [`Report`]; [`energy`] is an element-by-element numeric
//! evaluator of T, V, D, an independent path for tests.

// The stages are private: a tool sees the language through `compile` and the types
// re-exported below; the algebra (`poly`, `rational`) and the energy evaluator are
// public modules because generators and tests compute with them.
mod ast;
mod bodies;
mod derive;
pub mod derived;
mod diag;
pub mod domain;
mod elab;
pub mod energy;
mod lex;
pub mod math;
mod parse;
pub mod poly;
pub mod rational;
mod structure;
mod template;
mod units;

pub use derive::{Matrix, System};
pub use derived::{Derived, DerivedFunc};
pub use diag::{Diagnostic, Report, Severity, SourceFile, Span};
pub use elab::{Element, ElementKind, Linear, Linearisation, Model, OutputDef, Require, Rules, Symbol, edit_distance_within};
pub use lex::MAX_SOURCE_BYTES;
pub use parse::DSL_KEYWORDS;
pub use poly::{AlgebraError, Monomial, Poly};
pub use rational::Rational;
pub use units::Dim;

/// The text of [`math`], which a generated kernel carries as its `mod __math` when its
/// model takes sines, cosines or square roots of parameters.
pub const MATH_SOURCE: &str = include_str!("math.rs");

/// The text of [`domain`], which every generated kernel carries as its `mod __domain`:
/// why a derived parameter is not finite, in the messages of the generated `validate` and
/// of the run-time model alike.
pub const DOMAIN_SOURCE: &str = include_str!("domain.rs");

/// Relative tolerance of a `require` relation: `|lhs − rhs| ≤ REQUIRE_RTOL·max(|lhs|, |rhs|)`.
pub const REQUIRE_RTOL: f64 = 1e-9;

/// Smallest accepted LDLᵀ pivot of M relative to its diagonal entry: below it, M is not
/// positive definite to working precision.
pub const MASS_PIVOT_RTOL: f64 = 1e-12;

/// A model that passed every check, with its equations and any warnings.
#[derive(Debug, Clone)]
pub struct Compiled {
    /// The checked model.
    pub model: Model,
    /// Its symbolic equations of motion.
    pub system: System,
    /// ∂system/∂p for each parameter p (in declaration order), exactly: the generated
    /// sensitivities' source, and the run-time model's.
    pub sensitivities: Vec<System>,
    /// Warnings (no errors), renderable as text.
    pub warnings: Report,
}

impl Compiled {
    /// Symbols (parameters, then derived parameters) that appear with a negative power in a
    /// matrix entry, the load, an output or a relation: a parameter set where one of them is
    /// zero is invalid.
    pub fn divisors(&self) -> Vec<usize> {
        let mut seen = vec![false; self.model.params.len() + self.model.derived.len()];
        let sys = &self.system;
        let polys = [&sys.m, &sys.c, &sys.k, &sys.b0, &sys.b1]
            .into_iter()
            .flat_map(|m| m.nonzero_entries().map(|(_, p)| p))
            .chain(self.model.requires.iter().flat_map(|r| [&r.lhs, &r.rhs]))
            .chain(&self.model.load)
            .chain(self.model.outputs.iter().flat_map(OutputDef::polys))
            .chain(self.model.derived.iter().map(|d| &d.arg));
        for p in polys {
            for (m, _) in p.terms() {
                for &(s, e) in m.factors() {
                    if e < 0 {
                        seen[s as usize] = true;
                    }
                }
            }
        }
        (0..seen.len()).filter(|&i| seen[i]).collect()
    }
}

/// The dimension of a unit as a model writes it (`N*m/rad`, `m/s^2`, `1`): kernels and
/// tools carry units as text, and compare them as dimensions (`N*m/rad` and `J` are one).
pub fn unit_dim(text: &str) -> Result<Dim, String> {
    let file = SourceFile::new("<unit>", text);
    let report = |diagnostics| Report { file: file.clone(), diagnostics };
    let unit = lex::on_parser_thread(&file, || {
        let tokens = lex::tokenize(&file).map_err(|d| vec![d])?;
        parse::parse_standalone_unit(&file, tokens)
    })
    .map_err(|d| report(d).render_plain())?;
    elab::dim_of_unit(&unit).map_err(|d| report(d).render_plain())
}

/// Most term operations of exact arithmetic one compile may do ([`poly::metered`]): the
/// largest test model (an entry of 3,432 terms and its sensitivities) needs 223,308, the
/// 13-DOF car 1,985; 5e6 take about a second in a release build (7 s in a debug one), so
/// no model text makes a compile run for minutes (1,000 `let`s squaring a 511-term
/// polynomial did 2.6e8 in 52 s). Measured with `cargo run --release -p model_spec
/// --example work_of -- FILE.eom`.
pub const MAX_WORK: u64 = 5_000_000;

/// Parses and checks a model without deriving its matrices.
pub fn check(file_name: &str, text: &str) -> Result<(Model, Report), Report> {
    poly::metered(MAX_WORK, || check_unmetered(file_name, text)).0
}

fn check_unmetered(file_name: &str, text: &str) -> Result<(Model, Report), Report> {
    let file = SourceFile::new(file_name, text);
    let report = |diagnostics| Report { file: file.clone(), diagnostics };
    let ast = lex::on_parser_thread(&file, || {
        let tokens = lex::tokenize(&file).map_err(|d| vec![d])?;
        parse::parse_file(&file, tokens)
    })
    .map_err(report)?;
    let ast = bodies::lower(&ast).map_err(report)?;
    let (model, warnings) = elab::elaborate(&ast, &file).map_err(report)?;
    Ok((model, report(warnings)))
}

/// Parses, checks and derives a model: the whole front end, within [`MAX_WORK`].
pub fn compile(file_name: &str, text: &str) -> Result<Compiled, Report> {
    compile_metered(file_name, text, MAX_WORK).0
}

/// [`compile`] within a budget of `budget` term operations, and the operations done.
pub fn compile_metered(file_name: &str, text: &str, budget: u64) -> (Result<Compiled, Report>, u64) {
    poly::metered(budget, || compile_unmetered(file_name, text))
}

fn compile_unmetered(file_name: &str, text: &str) -> Result<Compiled, Report> {
    let (model, warnings) = check_unmetered(file_name, text)?;
    let report = |diagnostics| Report { file: model.source.clone(), diagnostics };
    let system = derive::derive(&model).map_err(|d| report(vec![d]))?;
    let errors = structure::check(&model, &system);
    if !errors.is_empty() {
        return Err(report(errors));
    }
    let np = model.params.len();
    let sensitivities = derived::chains(np, &model.derived).and_then(|chains| system.sensitivities(np, &chains)).map_err(|(s, e)| {
        let (name, span) = match model.params.get(s as usize) {
            Some(p) => (p.name.clone(), p.span),
            None => (model.derived[s as usize - np].name.clone(), model.derived[s as usize - np].span),
        };
        report(vec![
            Diagnostic::error(span, format!("the derivative of the matrices with respect to `{name}` cannot be formed: {e}"))
                .with_label("this parameter")
                .with_help("simplify the coefficients that contain it (smaller exact numbers or exponents)"),
        ])
    })?;
    Ok(Compiled { model, system, sensitivities, warnings })
}

/// Reads a text file of at most `limit` bytes, reading no more than `limit + 1`: a file
/// that is larger, or a device that never ends (`/dev/zero`), is refused without being
/// read whole. The error says why, for a message `<path>: cannot read: <why>`.
pub fn read_text_bounded(path: &std::path::Path, limit: usize) -> Result<String, String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    file.take(limit as u64 + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() > limit {
        return Err(format!(
            "it is larger than {} MiB, the most a model or parameter file may hold; check that this is the file meant",
            limit >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|e| format!("it is not UTF-8 text (byte {} is not)", e.utf8_error().valid_up_to()))
}

/// Reads and compiles a model file (at most [`MAX_SOURCE_BYTES`], read no further);
/// an unreadable file is reported like a model error.
pub fn compile_path(path: &std::path::Path) -> Result<Compiled, Report> {
    let name = path.display().to_string();
    match read_text_bounded(path, MAX_SOURCE_BYTES) {
        Ok(text) => compile(&name, &text),
        Err(e) => Err(Report {
            file: SourceFile::new(&name, ""),
            diagnostics: vec![
                Diagnostic::error(Span::default(), format!("cannot read {name}: {e}")).with_label("").with_help("check the path"),
            ],
        }),
    }
}
