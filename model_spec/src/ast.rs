//! Syntax tree of a `.eom` model, every node with its byte span.

use crate::diag::Span;
use crate::rational::Rational;

/// An identifier as written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Name {
    /// The identifier.
    pub text: String,
    /// Where it is.
    pub span: Span,
}

/// `model NAME { items }`.
#[derive(Debug, Clone)]
pub struct Model {
    /// The model's name (becomes the kernel's module name).
    pub name: Name,
    /// `///` or `//!` lines before the model.
    pub doc: Vec<String>,
    /// Declarations and elements in source order.
    pub items: Vec<Item>,
}

/// One statement of the body with its doc comment.
#[derive(Debug, Clone)]
pub struct Item {
    /// What it says.
    pub kind: ItemKind,
    /// From its keyword to its `;`.
    pub span: Span,
    /// `///` lines before it or on its line after it.
    pub doc: Vec<String>,
}

/// The three kinds of declared symbol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeclKind {
    /// `param`: a constant of the model.
    Param,
    /// `coord`: a generalized coordinate.
    Coord,
    /// `input`: a prescribed excitation.
    Input,
}

impl DeclKind {
    /// The keyword.
    pub fn keyword(self) -> &'static str {
        match self {
            DeclKind::Param => "param",
            DeclKind::Coord => "coord",
            DeclKind::Input => "input",
        }
    }

    /// The noun used in messages.
    pub fn noun(self) -> &'static str {
        match self {
            DeclKind::Param => "parameter",
            DeclKind::Coord => "coordinate",
            DeclKind::Input => "input",
        }
    }
}

/// The statements of a model body.
#[derive(Debug, Clone)]
pub enum ItemKind {
    /// `param|coord|input NAME: UNIT;`
    Decl {
        /// Which kind.
        kind: DeclKind,
        /// The declared name.
        name: Name,
        /// Its unit.
        unit: Unit,
    },
    /// `let NAME = EXPR;`
    Let {
        /// The bound name.
        name: Name,
        /// Its value.
        value: Expr,
    },
    /// `mass COEF on DELTA;`
    Mass {
        /// The inertia coefficient.
        coef: Expr,
        /// The velocity-carrying combination.
        on: Expr,
    },
    /// `spring K on D;`, `damper C on D;` or `spring K, damper C on D;`
    SpringDamper {
        /// Stiffness, if any.
        spring: Option<Expr>,
        /// Damping, if any.
        damper: Option<Expr>,
        /// The deflection.
        on: Expr,
    },
    /// `force F along D;`
    Force {
        /// Magnitude (a combination of inputs).
        magnitude: Expr,
        /// Direction: its virtual displacement.
        along: Expr,
    },
    /// `require LHS == RHS;`
    Require {
        /// Left side.
        lhs: Expr,
        /// Right side.
        rhs: Expr,
    },
}

/// A unit such as `N*m*s/rad` or `kg*m^2`.
#[derive(Debug, Clone)]
pub enum Unit {
    /// `1`: dimensionless.
    One(Span),
    /// A unit name.
    Named(Name),
    /// `a * b / c …` left to right: the first factor, then each further factor with
    /// `true` when it divides. One node for the whole chain, so depth stays bounded.
    Product(Box<Unit>, Vec<(bool, Unit)>),
    /// `a ^ n`
    Pow(Box<Unit>, i32, Span),
}

impl Unit {
    /// Where the unit is written.
    pub fn span(&self) -> Span {
        match self {
            Unit::One(s) => *s,
            Unit::Named(n) => n.span,
            Unit::Product(a, rest) => rest.last().map_or(a.span(), |(_, b)| a.span().join(b.span())),
            Unit::Pow(a, _, s) => a.span().join(*s),
        }
    }
}

/// Binary operators of expressions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

/// An expression with its span.
#[derive(Debug, Clone)]
pub struct Expr {
    /// Its form.
    pub kind: ExprKind,
    /// From its first to its last token.
    pub span: Span,
}

/// Forms of expressions.
#[derive(Debug, Clone)]
pub enum ExprKind {
    /// An exact number.
    Number(Rational),
    /// A parameter, coordinate, input or `let` name.
    Name(String),
    /// `-e`
    Neg(Box<Expr>),
    /// `a ± b ± c …` (only `Add`/`Sub`) or `a */ b */ c …` (only `Mul`/`Div`), left to right,
    /// each operand after the first with its operator and the operator's span.
    ///
    /// A chain is one node, not a left-deep tree, so a 10,000-term sum is as shallow as a
    /// two-term one: recursion depth is bounded by parenthesis nesting alone.
    Chain(Box<Expr>, Vec<(BinOp, Span, Expr)>),
    /// `e ^ n`
    Pow(Box<Expr>, i32),
    /// `der(e)`: the time derivative of a combination of coordinates or inputs.
    Der(Box<Expr>),
}
