//! A user's error: a message printed as `TOOL: error: …` with exit code 2, never a panic
//! and never a partial result on stdout.

/// A user error (bad model, parameter set or argument).
#[derive(Debug)]
pub struct Fail(pub String);

impl<E: std::fmt::Display> From<E> for Fail {
    fn from(e: E) -> Fail {
        Fail(e.to_string())
    }
}

/// A command's result.
pub type Res<T> = Result<T, Fail>;

/// Fails with a formatted message.
#[macro_export]
macro_rules! fail {
    ($($t:tt)*) => {
        return Err($crate::error::Fail(format!($($t)*)))
    };
}
