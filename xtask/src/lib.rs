//! What `cargo xtask gen` writes, computed in memory so that `check` and the
//! staleness test compare it byte for byte with the committed files.

use codegen::Stats;
use model_spec::Report;
use std::path::{Path, PathBuf};

/// Where the bundled models live, relative to the workspace root.
pub const MODELS_DIR: &str = "model_spec/models";
/// Where their kernels go, relative to the workspace root.
pub const GENERATED_DIR: &str = "kernels/src/generated";

/// The workspace root (the parent of this crate).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

/// One model's generated files.
#[derive(Debug, Clone)]
pub struct ModelOutput {
    /// The model name (= file stem = module name).
    pub name: String,
    /// `(path relative to the root, contents)` of the kernel and its listing.
    pub files: Vec<(PathBuf, String)>,
    /// What the kernel computes.
    pub stats: Stats,
    /// Warnings found while compiling the model.
    pub warnings: Report,
}

/// Everything generated from the bundled models.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// Per model, in file-name order.
    pub models: Vec<ModelOutput>,
    /// `generated/mod.rs`.
    pub module: (PathBuf, String),
    /// Models that failed, with their diagnostics.
    pub failures: Vec<Report>,
}

/// The `.eom` files of a directory, sorted.
pub fn model_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> =
        std::fs::read_dir(dir)?.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "eom")).collect();
    v.sort();
    Ok(v)
}

/// Kernel and listing of one model file; `shown` is the path printed in headers.
pub fn generate_one(path: &Path, shown: &str, kernel_path: &Path) -> Result<ModelOutput, Report> {
    let compiled = model_spec::compile_path(path).map(|mut c| {
        c.warnings.file = model_spec::SourceFile::new(shown, c.model.source.text());
        c
    });
    let compiled = compiled.map_err(|mut r| {
        r.file = model_spec::SourceFile::new(shown, r.file.text());
        r
    })?;
    let g = codegen::generate(&compiled, shown);
    let listing_path = kernel_path.with_extension("equations.md");
    Ok(ModelOutput {
        name: compiled.model.name.clone(),
        files: vec![(kernel_path.to_path_buf(), g.kernel), (listing_path, g.listing)],
        stats: g.stats,
        warnings: compiled.warnings,
    })
}

/// Generates every bundled model under `root`.
pub fn generate_all(root: &Path) -> std::io::Result<Outputs> {
    let mut out = Outputs::default();
    let mut names = Vec::new();
    for path in model_files(&root.join(MODELS_DIR))? {
        let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        let shown = format!("{MODELS_DIR}/{stem}.eom");
        let kernel = PathBuf::from(GENERATED_DIR).join(format!("{stem}.rs"));
        match generate_one(&path, &shown, &kernel) {
            Ok(m) if m.name != stem => {
                let file = model_spec::SourceFile::new(&shown, std::fs::read_to_string(&path)?);
                let d = model_spec::Diagnostic::error(
                    model_spec::Span::default(),
                    format!("model `{}` is in a file named `{stem}.eom`", m.name),
                )
                .with_label("")
                .with_help(format!(
                    "a bundled model's name is its module name: rename the file to `{}.eom` or the model to `{stem}`",
                    m.name
                ));
                out.failures.push(Report { file, diagnostics: vec![d] });
            }
            Ok(m) => {
                names.push(m.name.clone());
                out.models.push(m);
            }
            Err(r) => out.failures.push(r),
        }
    }
    out.module = (PathBuf::from(GENERATED_DIR).join("mod.rs"), codegen::generated_mod(&names));
    Ok(out)
}

/// Files under the generated directory that no model produces (relative to the root).
pub fn orphans(root: &Path, out: &Outputs) -> std::io::Result<Vec<PathBuf>> {
    let dir = root.join(GENERATED_DIR);
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let expected: Vec<PathBuf> =
        out.models.iter().flat_map(|m| m.files.iter().map(|(p, _)| p.clone())).chain([out.module.0.clone()]).collect();
    let mut v = Vec::new();
    for e in std::fs::read_dir(&dir)?.filter_map(Result::ok) {
        let rel = PathBuf::from(GENERATED_DIR).join(e.file_name());
        if e.path().is_file() && !expected.contains(&rel) {
            v.push(rel);
        }
    }
    v.sort();
    Ok(v)
}

/// The one-line summary printed per model.
pub fn summary(name: &str, s: &Stats, status: &str) -> String {
    let [m, c, k, b0, b1] = s.nonzeros;
    format!(
        "{name}: {} coordinates, {} parameters, {} inputs; non-zeros M {m}, C {c}, K {k}, B0 {b0}, B1 {b1}; assemble {} ops; {status}",
        s.coords, s.params, s.inputs, s.ops
    )
}
