//! A model's kernel in the forms other tools take: a Rust file and its listing
//! ([`rust`]), a C header with the kernel behind a C ABI as static and shared libraries
//! ([`c`]), an FMI 2.0 FMU for Model Exchange and Co-Simulation ([`fmu`]). Every one is
//! written all or nothing, never over the model or a foreign file ([`files`]); the
//! libraries are the generated Rust kernel itself, built by cargo in a directory of their
//! own for each export ([`build`]), so an installed `eom`, the Python package and
//! `cargo xtask gen` all export the same way from the same code.

pub mod build;
pub mod c;
pub mod files;
pub mod fmu;
pub mod rust;

/// Why an export wrote nothing.
#[derive(Debug)]
pub enum ExportError {
    /// The library could not be built.
    Build(build::BuildError),
    /// A target is not ours, or the file system refused (nothing was changed).
    Files(files::WriteError),
    /// The archive could not be made or written.
    Write(String),
    /// The model's name cannot be exported in this form.
    Name(String),
}

impl std::fmt::Display for ExportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExportError::Build(e) => write!(f, "{e}"),
            ExportError::Files(e) => write!(f, "{e}"),
            ExportError::Write(e) | ExportError::Name(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ExportError {}

impl From<build::BuildError> for ExportError {
    fn from(e: build::BuildError) -> ExportError {
        ExportError::Build(e)
    }
}

impl From<files::WriteError> for ExportError {
    fn from(e: files::WriteError) -> ExportError {
        ExportError::Files(e)
    }
}
