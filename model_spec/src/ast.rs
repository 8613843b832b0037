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
    /// `friction F on D;`: Coulomb friction of magnitude F (parameters only) opposing the
    /// rate of D (coordinates and inputs): a generalized force −F·sgn(Ḋ)·∂D/∂q, outside
    /// the linear matrices.
    Friction {
        /// The friction force (or moment), a parameter expression.
        magnitude: Expr,
        /// The sliding combination.
        on: Expr,
    },
    /// `require LHS == RHS;`
    Require {
        /// Left side.
        lhs: Expr,
        /// Right side.
        rhs: Expr,
    },
    /// `potential V;`: a potential energy (gravity, a nonlinear spring) of coordinates and
    /// inputs, expanded to second order about q = 0; the origin must be an equilibrium.
    Potential {
        /// V, in J.
        value: Expr,
    },
    /// `output NAME [: UNIT] = EXPR;`: a response y = C_q q + C_v q̇ + C_a q̈ + D u (a
    /// deflection, a velocity, an acceleration) that the kernel assembles.
    Output {
        /// Its name.
        name: Name,
        /// Its unit as the model writes it (`rad/s^2`), checked against the expression's.
        unit: Option<Unit>,
        /// Its value.
        value: Expr,
    },
    /// `load V;` or `load F along D;`: a steady load — the potential energy of a constant
    /// force field (gravity; its first-order part is the load, its second-order part a
    /// stiffness) or a constant force F along D. The linear model is about q = 0; the load
    /// gives the static deflection, K q = Q0.
    Load {
        /// V (in J), or the force F.
        value: Expr,
        /// D, for a force.
        along: Option<Expr>,
    },
    /// `body NAME: mass M, inertia (Jx, Jy, Jz), free (y = c1, yaw = c2);`: a rigid body
    /// whose free rigid-body motions are new coordinates (the others fixed), with its
    /// mass on each free translation and its principal inertia about each free rotation.
    Body {
        /// The body's name.
        name: Name,
        /// Its mass (needed when a translation is free).
        mass: Option<Expr>,
        /// Principal inertias about x, y, z through the reference point (needed for a
        /// free rotation).
        inertia: Option<[Expr; 3]>,
        /// The free motions and the coordinate each becomes.
        free: Vec<(Dof, Span, Name)>,
        /// Motions given by declared coordinates: `moves (z = z_f - x_cf*alpha_f, …)`.
        moves: Vec<(Dof, Span, Expr)>,
    },
    /// `point NAME on BODY at (x, y, z);`: a point fixed on a body, offset from its
    /// reference point.
    Point {
        /// The point's name.
        name: Name,
        /// The body it is on.
        body: Name,
        /// Its offset (parameter expressions, lengths).
        at: [Expr; 3],
    },
    /// `spring K, damper C between A and B along AXIS;`: a spring and/or damper whose
    /// deflection the small-angle kinematics of two ends (points, `ground`, or an input
    /// moving the second end along the axis) give.
    Link {
        /// Stiffness, if any.
        spring: Option<Expr>,
        /// Damping, if any.
        damper: Option<Expr>,
        /// First end.
        a: End,
        /// Second end.
        b: End,
        /// The line of action.
        axis: Axis,
    },
}

/// An end of a link.
#[derive(Debug, Clone)]
pub enum End {
    /// A point, `ground` or an input.
    Name(Name),
    /// `(EXPR)`: an expression (of inputs, or coordinates) that moves this end along the
    /// axis, e.g. the mean of two rails `(z1 + z3)/2`.
    Expr(Expr),
}

/// A rigid-body degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dof {
    /// Translation along x.
    X,
    /// Translation along y.
    Y,
    /// Translation along z.
    Z,
    /// Rotation about x.
    Roll,
    /// Rotation about y.
    Pitch,
    /// Rotation about z.
    Yaw,
}

impl Dof {
    /// Every degree of freedom, in the order of their words.
    pub const ALL: [Dof; 6] = [Dof::X, Dof::Y, Dof::Z, Dof::Roll, Dof::Pitch, Dof::Yaw];

    /// `x`, `y`, `z`, `roll`, `pitch`, `yaw`.
    pub fn word(self) -> &'static str {
        match self {
            Dof::X => "x",
            Dof::Y => "y",
            Dof::Z => "z",
            Dof::Roll => "roll",
            Dof::Pitch => "pitch",
            Dof::Yaw => "yaw",
        }
    }

    /// A rotation?
    pub fn rotation(self) -> bool {
        matches!(self, Dof::Roll | Dof::Pitch | Dof::Yaw)
    }

    /// The axis index 0, 1, 2 (x, y, z) it moves along or about.
    pub fn axis(self) -> usize {
        match self {
            Dof::X | Dof::Roll => 0,
            Dof::Y | Dof::Pitch => 1,
            Dof::Z | Dof::Yaw => 2,
        }
    }
}

/// A line of action: `x`, `y`, `z` or `(a, b, c)` with exact components.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Its components.
    pub n: [Rational; 3],
    /// Where it is written.
    pub span: Span,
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
    /// `sin(e)`, `cos(e)`, `sqrt(e)`: of parameters a derived parameter; `sin`, `cos` of
    /// coordinates expanded to second order about q = 0.
    Call(Func, Box<Expr>),
}

/// The functions of the language.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    /// `sin`
    Sin,
    /// `cos`
    Cos,
    /// `sqrt`, of parameter expressions only
    Sqrt,
}

impl Func {
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Sqrt => "sqrt",
        }
    }
}
