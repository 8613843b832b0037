//! The repository's maintenance of its bundled kernels: what `cargo xtask gen` writes,
//! computed in memory so that `check` and the staleness test compare it byte for byte
//! with the committed files. The files themselves are the `export` crate's (the same
//! code as `eom export rust`), written by its rules. [`bench`] is `cargo xtask bench`:
//! the README's performance table from one run of the benchmarks.

pub mod bench;

pub use export::files::{WriteError, check_targets, is_generated, write_all_or_nothing};
pub use export::rust::KernelFiles as ModelOutput;
use model_spec::Report;
use std::path::{Path, PathBuf};

/// Where the bundled models live, relative to the workspace root.
pub const MODELS_DIR: &str = "model_spec/models";
/// Where their kernels go, relative to the workspace root.
pub const GENERATED_DIR: &str = "kernels/src/generated";

/// Where the fixtures of the shims' workspace test go (tests/tests/shims.rs), relative to
/// the workspace root.
pub const SHIMS_DIR: &str = "tests/shims";

/// The workspace root (the parent of this crate).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

/// Everything generated from the bundled models.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    /// Per model, in file-name order.
    pub models: Vec<ModelOutput>,
    /// `generated/mod.rs`.
    pub module: (PathBuf, String),
    /// The per-model glue of the C ABI and FMI runtime for the workspace test of the
    /// shims ([`shim_fixtures`]).
    pub fixtures: Vec<(PathBuf, String)>,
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
    export::rust::generate(path, shown, kernel_path)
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
    match shim_fixtures(root) {
        Ok(f) => out.fixtures = f,
        Err(r) => out.failures.push(r),
    }
    Ok(out)
}

/// An amplitude law of a fixture: parameter, coordinate, instantaneous law (|q|, value).
type ShimLaw = (&'static str, &'static str, &'static [(f64, f64)]);

/// The models the shims' workspace test compiles them against: a bundled kernel (linear,
/// with an amplitude law in its FMU layout) and a model with Coulomb friction (the FMU's
/// Moreau stepping), each with valid start values and the law (parameter, coordinate,
/// instantaneous law) its layout carries.
const SHIM_MODELS: [(&str, &str, &[f64], Option<ShimLaw>); 2] = [
    (
        "model_spec/models/two_mass_chain.eom",
        "two_mass_chain",
        &[1.0, 2.0, 100.0, 50.0, 1.0, 0.5],
        Some(("k2", "x2", &[(0.0, 70.0), (1.0, 70.0)])),
    ),
    ("tests/models/coulomb_oscillator.eom", "coulomb_oscillator", &[1.5, 600.0, 30.0], None),
];

/// The glue export writes per model beside the C ABI and FMI runtime sources (names.rs,
/// layout.rs), and the friction model's kernel, for [`SHIM_MODELS`]: committed under
/// [`SHIMS_DIR`], kept current by `gen` and `check` like the kernels.
pub fn shim_fixtures(root: &Path) -> Result<Vec<(PathBuf, String)>, Report> {
    let mut out = Vec::new();
    for (path, name, start, law) in SHIM_MODELS {
        let c = model_spec::compile_path(&root.join(path))?;
        let mark = format!("// @generated by `cargo xtask gen` from {path} for tests/tests/shims.rs — do not edit by hand.\n");
        let dir = PathBuf::from(SHIMS_DIR);
        let names = export::c::names_source(&c, &format!("eom-build:{name}:fixture"));
        out.push((dir.join(format!("{name}_names.rs")), format!("{mark}{names}")));
        let laws: Vec<export::c::Law<'_>> =
            law.iter().map(|(param, coord, g)| export::c::Law { param, coord, table: g, instantaneous: g }).collect();
        let text = c.model.source.text().to_string();
        let (layout, _) = export::fmu::layout_source(&c, &text, start, &laws).map_err(|e| internal(path, &e.to_string()))?;
        out.push((dir.join(format!("{name}_layout.rs")), format!("{mark}{layout}")));
        if !path.starts_with(MODELS_DIR) {
            out.push((dir.join(format!("{name}.rs")), codegen::generate(&c, path).kernel));
        }
    }
    Ok(out)
}

/// An export error of a fixture as a report on its model.
fn internal(path: &str, message: &str) -> Report {
    let file = model_spec::SourceFile::new(path, String::new());
    Report { file, diagnostics: vec![model_spec::Diagnostic::error(model_spec::Span::default(), message.to_string()).with_label("")] }
}

/// Files under the generated directory that no model produces (relative to the root),
/// split into those `gen` wrote once (safe to remove) and foreign ones (never touched).
pub fn orphans(root: &Path, out: &Outputs) -> std::io::Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    let dir = root.join(GENERATED_DIR);
    if !dir.exists() {
        return Ok((Vec::new(), Vec::new()));
    }
    let expected: Vec<PathBuf> =
        out.models.iter().flat_map(|m| m.files.iter().map(|(p, _)| p.clone())).chain([out.module.0.clone()]).collect();
    let (mut ours, mut foreign) = (Vec::new(), Vec::new());
    for e in std::fs::read_dir(&dir)?.filter_map(Result::ok) {
        let rel = PathBuf::from(GENERATED_DIR).join(e.file_name());
        if !e.path().is_file() || expected.contains(&rel) {
            continue;
        }
        if std::fs::read_to_string(e.path()).is_ok_and(|t| is_generated(&t)) { ours.push(rel) } else { foreign.push(rel) }
    }
    ours.sort();
    foreign.sort();
    Ok((ours, foreign))
}

/// Whether [`sync`] makes the generated files current or only reports how they differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Write what differs (all or nothing) and remove orphans `gen` wrote earlier.
    Write,
    /// Change nothing.
    Check,
}

/// What [`sync`] found, and in [`Mode::Write`] did.
#[derive(Debug, Default)]
pub struct Synced {
    /// What the bundled models generate (and the models that failed).
    pub outputs: Outputs,
    /// Per model of `outputs.models`: did one of its files differ from what it generates?
    pub model_changed: Vec<bool>,
    /// Generated files (relative to the root) that differed or were missing: stale in
    /// [`Mode::Check`], rewritten in [`Mode::Write`].
    pub differing: Vec<PathBuf>,
    /// Files that an earlier `gen` wrote and no model produces now: removed in [`Mode::Write`].
    pub orphans: Vec<PathBuf>,
    /// Files in the generated directory that `gen` did not write: never touched.
    pub foreign: Vec<PathBuf>,
}

impl Synced {
    /// Every model compiles and every generated file equals what it generates.
    pub fn is_current(&self) -> bool {
        self.outputs.failures.is_empty() && self.differing.is_empty() && self.orphans.is_empty() && self.foreign.is_empty()
    }
}

/// The one comparison of the committed generated files with what the bundled models
/// generate, shared by `cargo xtask gen` ([`Mode::Write`]), `cargo xtask check` and the
/// staleness test ([`Mode::Check`]), after rust-analyzer's `ensure_file_contents`. While
/// any model fails, nothing is written: the kernels stay consistent with each other.
pub fn sync(root: &Path, mode: Mode) -> Result<Synced, String> {
    let outputs = generate_all(root).map_err(|e| format!("cannot read the models: {e}"))?;
    let mut synced = Synced { outputs, ..Synced::default() };
    if !synced.outputs.failures.is_empty() {
        return Ok(synced);
    }
    let out = &synced.outputs;
    let files: Vec<(PathBuf, String)> = out
        .models
        .iter()
        .flat_map(|m| m.files.iter())
        .chain([&out.module])
        .chain(&out.fixtures)
        .map(|(p, t)| (root.join(p), t.clone()))
        .collect();
    let differs: Vec<bool> = files.iter().map(|(p, t)| std::fs::read_to_string(p).ok().as_deref() != Some(t.as_str())).collect();
    let (orphans, foreign) = orphans(root, out).map_err(|e| e.to_string())?;
    if mode == Mode::Write {
        let inputs: Vec<PathBuf> = model_files(&root.join(MODELS_DIR)).unwrap_or_default();
        let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        check_targets(&files, &inputs).map_err(|e| e.to_string())?;
        write_all_or_nothing(&files).map_err(|e| e.to_string())?;
        for orphan in &orphans {
            std::fs::remove_file(root.join(orphan)).map_err(|e| format!("cannot remove {}: {e}", orphan.display()))?;
        }
    }
    let mut k = 0;
    for m in &out.models {
        synced.model_changed.push(differs[k..k + m.files.len()].contains(&true));
        k += m.files.len();
    }
    let relative = out.models.iter().flat_map(|m| m.files.iter()).chain([&out.module]).chain(&out.fixtures).map(|(p, _)| p.clone());
    synced.differing = relative.zip(&differs).filter(|(_, d)| **d).map(|(p, _)| p).collect();
    synced.orphans = orphans;
    synced.foreign = foreign;
    Ok(synced)
}

/// The one-line summary printed per model.
pub fn summary(name: &str, s: &codegen::Stats, status: &str) -> String {
    let [m, c, k, b0, b1] = s.nonzeros;
    format!(
        "{name}: {} coordinates, {} parameters, {} inputs; non-zeros M {m}, C {c}, K {k}, B0 {b0}, B1 {b1}; assemble {} ops; {status}",
        s.coords, s.params, s.inputs, s.ops
    )
}
