//! Why an analysis could not be done ([`AnalysisError`]), and the checks of arguments
//! that every analysis shares.

use std::fmt;

/// Refuses a list of names that gives one twice: a coordinate named twice as a body
/// coordinate would count its energy share twice, a variable named twice would be two
/// optima of one parameter. `what` names the list in the message (`--body`, `vars`).
pub fn distinct<S: AsRef<str>>(what: &str, names: &[S]) -> Result<(), AnalysisError> {
    for (i, a) in names.iter().enumerate() {
        if names[..i].iter().any(|b| b.as_ref() == a.as_ref()) {
            return Err(AnalysisError::Duplicate { list: what.to_string(), name: a.as_ref().to_string() });
        }
    }
    Ok(())
}

/// Smallest accepted λmin/λmax of M in [`System::check`].
pub const MIN_MASS_RCOND: f64 = 1e-12;

/// Why an analysis could not be done.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalysisError {
    /// M is not symmetric positive definite.
    MassNotPositiveDefinite,
    /// M is positive definite but so badly conditioned that its modes are noise.
    IllConditionedMass { rcond: f64 },
    /// An entry of the matrices is NaN, infinite or subnormal.
    BadEntry { matrix: &'static str, row: String, col: String, value: f64 },
    /// Z(jω) is singular at this frequency (e.g. a rigid-body mode at ω = 0).
    Singular { frequency_hz: f64 },
    /// A computation left f64's range (what overflowed), which is not a singularity.
    Overflow(String),
    /// K is singular: a motion without stiffness has no unique static deflection.
    SingularStiffness {
        /// The motion without stiffness (K's null vector), its leading coordinates written
        /// out (`0.7071·x1 + 0.7071·x2`).
        motion: String,
    },
    /// A coordinate or input name that the model does not have.
    UnknownName { kind: &'static str, name: String },
    /// An argument outside what the analysis takes: a range, a step, a tolerance, a
    /// drive's size (the message says which and what it needs).
    OutOfRange(String),
    /// A number of values that does not fit the model (parameter values, an initial
    /// displacement, a load).
    WrongLength(String),
    /// A list (`list`: the option or argument) that names `name` twice.
    Duplicate { list: String, name: String },
    /// A run larger than the analysis keeps or scans (time steps, kept values, speeds).
    TooLarge(String),
    /// A computed response or matrix that left f64's range at a named point.
    NotFinite(String),
    /// A system the method must solve is singular there (a step matrix, Z(λ), the
    /// constraints of stuck friction elements).
    SingularSystem(String),
    /// An iteration that did not converge, or an event sequence that did not settle.
    NoConvergence(String),
    /// A derivative or crossing that is not defined there (a defective eigenvalue, a root
    /// touching the axis).
    Degenerate(String),
    /// The model or set lacks what the analysis needs, or has what it cannot treat (no
    /// such speed parameter or output, a law the method cannot hold).
    Unsupported(String),
    /// The model has no root that moves with speed: nothing to scan.
    NoMovingRoot,
    /// A parallel worker did not return its result (which pool).
    WorkerLost(&'static str),
    /// The model rejected the parameter values (its `validate`).
    InvalidParams(String),
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::MassNotPositiveDefinite => write!(f, "the mass matrix is not positive definite"),
            AnalysisError::IllConditionedMass { rcond } => write!(
                f,
                "the mass matrix is nearly singular (λmin/λmax = {rcond:.3e} < {MIN_MASS_RCOND:e}): check for a mass or inertia that is tiny next to the others"
            ),
            AnalysisError::BadEntry { matrix, row, col, value } => {
                write!(f, "{matrix}[{row}, {col}] = {value:e} is not a finite, normal number: check the parameters that enter it")
            }
            AnalysisError::Singular { frequency_hz } => write!(f, "Z(jω) is singular at {} Hz", hz(*frequency_hz)),
            AnalysisError::SingularStiffness { motion } => write!(
                f,
                "K is singular for these parameters: a motion without stiffness (free, or a rigid-body mode) has no unique static deflection, and here {motion} has none; hold it with a spring, or compute modes or a time response instead"
            ),
            AnalysisError::Overflow(what) => {
                write!(f, "{what} overflows for these parameters (a value beyond f64): check the parameters' magnitudes and units")
            }
            AnalysisError::UnknownName { kind, name } => write!(f, "unknown {kind} `{name}`"),
            AnalysisError::Duplicate { list, name } => write!(f, "{list}: `{name}` is given twice; name each once"),
            AnalysisError::NoMovingRoot => write!(f, "the model has no root that moves with speed"),
            AnalysisError::WorkerLost(pool) => write!(f, "{pool} worker did not finish"),
            AnalysisError::OutOfRange(s)
            | AnalysisError::WrongLength(s)
            | AnalysisError::TooLarge(s)
            | AnalysisError::NotFinite(s)
            | AnalysisError::SingularSystem(s)
            | AnalysisError::NoConvergence(s)
            | AnalysisError::Degenerate(s)
            | AnalysisError::Unsupported(s)
            | AnalysisError::InvalidParams(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for AnalysisError {}

/// A frequency for a message: 4 decimals in the everyday range, else scientific
/// (never the 23 digits `{}` gives 7.66e22).
fn hz(f: f64) -> String {
    if f == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&f.abs()) {
        let s = format!("{f:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{f:.4e}")
    }
}

/// A number in running text (messages, titles): as `{}` writes it when that is short, else
/// in exponent form (`0.004`, `1e-200`, never the 300 digits `{}` gives 1e300).
pub fn short_number(x: f64) -> String {
    let plain = x.to_string();
    if plain.len() <= 16 { plain } else { format!("{x:e}") }
}
