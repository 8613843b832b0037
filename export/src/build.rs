//! Building a generated crate (the kernel behind a C ABI, or an FMU's binary) with cargo,
//! in a fresh temporary directory of its own for every export: two exports at once, of
//! the same model or not, never share a source or a target directory, and nothing is
//! left in the user's checkout or working directory.

use std::path::Path;

/// Why a build failed.
#[derive(Debug)]
pub enum BuildError {
    /// No cargo to run: an export builds the kernel's library with the Rust toolchain.
    NoCargo(String),
    /// cargo failed; its messages.
    Failed(String),
    /// The file system refused (a temporary directory, a file of the crate).
    Io(String),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::NoCargo(e) => write!(
                f,
                "cannot run cargo ({e}): exporting a library builds it with the Rust toolchain; install one (https://rustup.rs) or put cargo on PATH"
            ),
            BuildError::Failed(e) => write!(f, "cargo could not build the library:\n{e}"),
            BuildError::Io(e) => write!(f, "{e}"),
        }
    }
}

/// The cargo to run: the one running us if any (`CARGO`, set by cargo for build scripts,
/// tests and `cargo run`), else `cargo` on PATH.
fn cargo() -> std::ffi::OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

/// Writes `files` (paths relative to the crate) into a new temporary directory, builds
/// the crate in release mode there, and returns the bytes of each artifact named in
/// `artifacts` (file names in `target/release/`).
pub fn build(files: &[(&str, String)], artifacts: &[String]) -> Result<Vec<Vec<u8>>, BuildError> {
    let dir = tempfile::Builder::new()
        .prefix("eom-export-")
        .tempdir()
        .map_err(|e| BuildError::Io(format!("cannot make a build directory: {e}")))?;
    write_files(dir.path(), files)?;
    let out = std::process::Command::new(cargo())
        .args(["build", "--release", "--quiet", "--offline", "--manifest-path"])
        .arg(dir.path().join("Cargo.toml"))
        .arg("--target-dir")
        .arg(dir.path().join("target"))
        .env("CARGO_TERM_COLOR", "never")
        .output()
        .map_err(|e| BuildError::NoCargo(e.to_string()))?;
    if !out.status.success() {
        return Err(BuildError::Failed(String::from_utf8_lossy(&out.stderr).into_owned()));
    }
    let release = dir.path().join("target/release");
    artifacts.iter().map(|a| std::fs::read(release.join(a)).map_err(|e| BuildError::Io(format!("{a}: {e}")))).collect()
}

fn write_files(root: &Path, files: &[(&str, String)]) -> Result<(), BuildError> {
    for (rel, text) in files {
        let path = root.join(rel);
        let parent = path.parent().unwrap_or(root);
        std::fs::create_dir_all(parent).map_err(|e| BuildError::Io(format!("{}: {e}", parent.display())))?;
        std::fs::write(&path, text).map_err(|e| BuildError::Io(format!("{}: {e}", path.display())))?;
    }
    Ok(())
}
