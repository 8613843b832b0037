//! Building a generated crate (the kernel behind a C ABI, or an FMU's binary) with cargo,
//! in a fresh temporary directory of its own for every export: two exports at once, of
//! the same model or not, never share a source or a target directory, and nothing is
//! left in the user's checkout or working directory. Each build carries a stamp (an id of
//! its sources compiled into the library, also written beside it: the C header's
//! `_BUILD_ID`, the FMU's GUID), and [`build`] refuses artifacts that do not hold it, so a
//! library is never shipped beside a header or a model description it was not built for.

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
    /// A built artifact does not hold the stamp of the sources it was built from.
    Mismatch { artifact: String, stamp: String },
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
            BuildError::Mismatch { artifact, stamp } => write!(
                f,
                "the built {artifact} does not hold the id `{stamp}` of the sources it was built from (was its build directory shared?); nothing was written: run the export again"
            ),
        }
    }
}

/// The cargo to run: the one running us if any (`CARGO`, set by cargo for build scripts,
/// tests and `cargo run`), else `cargo` on PATH.
fn cargo() -> std::ffi::OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

/// A stable 128-bit identifier of `parts` as 32 hex digits (FNV-1a with two seeds, each
/// part preceded by its length so that the split between parts counts). Not a
/// cryptographic hash: it tells builds of different sources apart, it does not resist
/// forgery.
pub fn fingerprint(parts: &[&[u8]]) -> String {
    let fnv = |seed: u64| {
        let mut h = seed;
        for part in parts {
            for b in (part.len() as u64).to_le_bytes().iter().chain(part.iter()) {
                h ^= u64::from(*b);
                h = h.wrapping_mul(0x100_0000_01b3);
            }
        }
        h
    };
    format!("{:016x}{:016x}", fnv(0xcbf2_9ce4_8422_2325), fnv(0x8422_2325_cbf2_9ce4))
}

/// Platform file names of the static and the shared library of crate `name`.
pub fn library_files(name: &str) -> [String; 2] {
    let shared = if cfg!(target_os = "macos") {
        format!("lib{name}.dylib")
    } else if cfg!(windows) {
        format!("{name}.dll")
    } else {
        format!("lib{name}.so")
    };
    let static_lib = if cfg!(windows) { format!("{name}.lib") } else { format!("lib{name}.a") };
    [static_lib, shared]
}

/// Writes `files` (paths relative to the crate) into a new temporary directory, builds
/// the crate in release mode there, and returns the bytes of each artifact named in
/// `artifacts` (file names in `target/release/`), each checked to hold the bytes of
/// `stamp` (which the sources must compile into the library).
pub fn build(files: &[(&str, String)], artifacts: &[String], stamp: &str) -> Result<Vec<Vec<u8>>, BuildError> {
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
    let read = |a: &String| std::fs::read(release.join(a)).map_err(|e| BuildError::Io(format!("{a}: {e}")));
    let built: Vec<Vec<u8>> = artifacts.iter().map(read).collect::<Result<_, _>>()?;
    match artifacts.iter().zip(&built).find(|(_, bytes)| !holds(bytes, stamp.as_bytes())) {
        Some((a, _)) => Err(BuildError::Mismatch { artifact: a.clone(), stamp: stamp.to_string() }),
        None => Ok(built),
    }
}

/// Does `bytes` contain `needle`?
fn holds(bytes: &[u8], needle: &[u8]) -> bool {
    !needle.is_empty() && bytes.windows(needle.len()).any(|w| w == needle)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A crate whose library holds `id`.
    fn stamped(id: &str) -> Vec<(&'static str, String)> {
        vec![
            ("Cargo.toml", "[package]\nname = \"stamped\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\n[lib]\ncrate-type = [\"cdylib\"]\n\n[workspace]\n".to_string()),
            ("src/lib.rs", format!("static ID: &[u8] = b\"{id}\\0\";\n#[unsafe(no_mangle)]\npub extern \"C\" fn stamped_id() -> *const u8 {{ ID.as_ptr() }}\n")),
        ]
    }

    #[test]
    fn a_library_without_the_stamp_of_its_sources_is_refused() {
        let [_, shared] = library_files("stamped");
        let files = stamped("eom-build:stamped:0123");
        let ok = build(&files, std::slice::from_ref(&shared), "eom-build:stamped:0123").unwrap_or_else(|e| panic!("{e}"));
        assert!(holds(&ok[0], b"eom-build:stamped:0123"));
        match build(&files, std::slice::from_ref(&shared), "eom-build:stamped:4567") {
            Err(BuildError::Mismatch { artifact, stamp }) => assert_eq!((artifact, stamp.as_str()), (shared, "eom-build:stamped:4567")),
            other => panic!("a library of other sources was accepted: {other:?}"),
        }
    }

    #[test]
    fn fingerprints_tell_the_split_between_parts_apart() {
        assert_ne!(fingerprint(&[b"ab", b"c"]), fingerprint(&[b"a", b"bc"]));
        assert_eq!(fingerprint(&[b"ab", b"c"]), fingerprint(&[b"ab", b"c"]));
        assert_eq!(fingerprint(&[b"x"]).len(), 32);
    }
}
