//! How a front end names an option in a message: a rule decided once in a library speaks
//! in the words of whoever asked (`--operating` on the command line, `operating` in Python).

/// Whose words a message uses for an option.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spelling {
    /// The command line's flags (`--operating`).
    Cli,
    /// Python's keyword arguments (`operating`).
    Python,
}

impl Spelling {
    /// The option `key` (a Python keyword) as this front end writes it.
    pub fn option(self, key: &str) -> String {
        match (self, key) {
            (Spelling::Cli, _) => format!("--{}", key.replace('_', "-")),
            (Spelling::Python, "vars") => "optimization variables".into(),
            (Spelling::Python, _) => key.to_string(),
        }
    }
}
