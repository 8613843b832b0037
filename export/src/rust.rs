//! `eom export rust` and `cargo xtask gen --model`: a model's kernel as a self-contained
//! Rust file, with its equation listing beside it.

use codegen::Stats;
use model_spec::{Compiled, Report};
use std::path::{Path, PathBuf};

/// One model's generated files.
#[derive(Debug, Clone)]
pub struct KernelFiles {
    /// The model name (= the module name of a bundled kernel).
    pub name: String,
    /// `(path, contents)` of the kernel and of its listing (`.equations.md` beside it).
    pub files: Vec<(PathBuf, String)>,
    /// What the kernel computes.
    pub stats: Stats,
    /// Warnings found while compiling the model.
    pub warnings: Report,
}

/// The kernel of a compiled model at `kernel_path`, and its listing beside it; `shown`
/// names the model in the files' headers.
pub fn files(c: &Compiled, shown: &str, kernel_path: &Path) -> KernelFiles {
    let g = codegen::generate(c, shown);
    let listing_path = kernel_path.with_extension("equations.md");
    KernelFiles {
        name: c.model.name.clone(),
        files: vec![(kernel_path.to_path_buf(), g.kernel), (listing_path, g.listing)],
        stats: g.stats,
        warnings: c.warnings.clone(),
    }
}

/// Compiles the model file `path` (its diagnostics naming it `shown`) and generates its
/// files ([`files`]).
pub fn generate(path: &Path, shown: &str, kernel_path: &Path) -> Result<KernelFiles, Report> {
    let compiled = model_spec::compile_path(path).map(|mut c| {
        c.warnings.file = model_spec::SourceFile::new(shown, c.model.source.text());
        c
    });
    let compiled = compiled.map_err(|mut r| {
        r.file = model_spec::SourceFile::new(shown, r.file.text());
        r
    })?;
    Ok(files(&compiled, shown, kernel_path))
}

/// Writes a kernel and its listing, both or neither, never over `inputs` (the model) or a
/// file the generator did not write. Returns whether any file changed.
pub fn write(k: &KernelFiles, inputs: &[&Path]) -> Result<bool, crate::files::WriteError> {
    crate::files::check_targets(&k.files, inputs)?;
    Ok(crate::files::write_all_or_nothing(&k.files)?.contains(&true))
}
