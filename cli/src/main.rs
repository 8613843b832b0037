//! `eom`: any `.eom` model (or bundled kernel) from the shell, compiled at run time — no
//! Rust toolchain needed for the analyses. Results equal the generated kernel's
//! (runtime/tests/model.rs).
//!
//! Exit codes: 0 success, 2 a bad model, parameter set or argument (a named error on
//! stderr, nothing on stdout).

fn main() -> std::process::ExitCode {
    cli::main::<cli::Generic>()
}
