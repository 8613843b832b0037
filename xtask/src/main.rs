//! `cargo xtask gen [--model FILE --out FILE]`, `cargo xtask check` and
//! `cargo xtask completions SHELL`, parsed by clap.

use clap::{CommandFactory, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use xtask::{Mode, Outputs, check_targets, generate_one, summary, sync, workspace_root, write_all_or_nothing};

/// Project tasks: generate the kernels from the models, or check that the committed
/// ones are current.
#[derive(Debug, Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Task,
}

#[derive(Debug, Subcommand)]
enum Task {
    /// Regenerate every model_spec/models/*.eom into kernels/src/generated/, or one
    /// model's kernel (and its .equations.md listing beside it) with --model and --out.
    Gen {
        /// A model file to generate on its own (with --out).
        #[arg(long, value_name = "FILE", requires = "out", value_parser = non_empty_path)]
        model: Option<PathBuf>,
        /// Where its kernel goes (with --model): a file for `--emit rust`, a directory for
        /// `--emit c`; never over the model or a file gen did not write.
        #[arg(long, value_name = "PATH", requires = "model", value_parser = non_empty_path)]
        out: Option<PathBuf>,
        /// What to write for --model: the Rust kernel and its listing, or a C header with a
        /// C-ABI static and shared library (built by cargo).
        #[arg(long, value_enum, default_value = "rust", requires = "model")]
        emit: Emit,
    },
    /// Exit 1 naming each generated file that is stale.
    Check,
    /// Export a model as an FMI 2.0 FMU (Model Exchange and Co-Simulation), its
    /// parameters tunable with start values from --params.
    Fmu {
        /// The model file.
        #[arg(long, value_name = "FILE", value_parser = non_empty_path)]
        model: PathBuf,
        /// Parameter start values: a TOML file of `name = value` (without it they start at 0).
        #[arg(long, value_name = "FILE", value_parser = non_empty_path)]
        params: Option<PathBuf>,
        /// The archive to write (`NAME.fmu`); never over a file that is not an FMU this tool wrote.
        #[arg(long, value_name = "FILE", value_parser = non_empty_path)]
        out: PathBuf,
    },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// What `gen --model` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Emit {
    /// The Rust kernel (`--out FILE.rs`) and its listing beside it.
    Rust,
    /// `NAME.h`, `libNAME.a` and the shared library in the directory `--out`.
    C,
}

/// One model as a C header and library in `dir`.
fn gen_c(model: &Path, dir: &Path) -> Result<bool, String> {
    match xtask::c::emit(model, dir) {
        Ok(files) => {
            for f in files {
                say(&format!("wrote {}", f.display()));
            }
            Ok(true)
        }
        Err(xtask::c::EmitError::Model(r)) => {
            r.eprint();
            Ok(false)
        }
        Err(e) => Err(e.to_string()),
    }
}

/// A path argument; an empty one (`--out=`) is an error rather than the current directory.
fn non_empty_path(s: &str) -> Result<PathBuf, String> {
    if s.is_empty() { Err("needs a non-empty value".into()) } else { Ok(PathBuf::from(s)) }
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Task::Gen { model: Some(model), out: Some(out), emit: Emit::Rust } => gen_user(&model, &out),
        Task::Gen { model: Some(model), out: Some(out), emit: Emit::C } => gen_c(&model, &out),
        Task::Gen { .. } => gen_bundled(),
        Task::Check => check_cmd(),
        Task::Fmu { model, params, out } => match xtask::fmu::export(&model, params.as_deref(), &out) {
            Ok(p) => {
                say(&format!("wrote {}", p.display()));
                Ok(true)
            }
            Err(xtask::fmu::FmuError::Model(r)) => {
                r.eprint();
                Ok(false)
            }
            Err(e) => Err(e.to_string()),
        },
        Task::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "cargo-xtask", &mut std::io::stdout());
            Ok(true)
        }
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

/// Prints a line; a closed pipe (`cargo xtask gen | head -1`) must not stop the generation.
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stdout(), "{line}");
}

fn report_failures(out: &Outputs) -> bool {
    for r in &out.failures {
        r.eprint();
    }
    for m in &out.models {
        if !m.warnings.diagnostics.is_empty() {
            m.warnings.eprint();
        }
    }
    out.failures.is_empty()
}

/// One user model: both files written, or neither; never over the model or a file `gen` did not write.
fn gen_user(model: &Path, out: &Path) -> Result<bool, String> {
    let shown = model.display().to_string();
    let m = match generate_one(model, &shown, out) {
        Ok(m) => m,
        Err(r) => {
            r.eprint();
            return Ok(false);
        }
    };
    if !m.warnings.diagnostics.is_empty() {
        m.warnings.eprint();
    }
    check_targets(&m.files, &[model]).map_err(|e| e.to_string())?;
    let changed = write_all_or_nothing(&m.files).map_err(|e| e.to_string())?;
    say(&summary(&m.name, &m.stats, if changed.contains(&true) { "written" } else { "unchanged" }));
    Ok(true)
}

fn gen_bundled() -> Result<bool, String> {
    let synced = sync(&workspace_root(), Mode::Write)?;
    if !report_failures(&synced.outputs) {
        return Ok(false);
    }
    for (m, changed) in synced.outputs.models.iter().zip(&synced.model_changed) {
        say(&summary(&m.name, &m.stats, if *changed { "written" } else { "unchanged" }));
    }
    for orphan in &synced.orphans {
        say(&format!("removed {} (generated earlier; no model produces it now)", orphan.display()));
    }
    for f in &synced.foreign {
        eprintln!("warning: {} is in the generated directory but was not written by `cargo xtask gen`; left alone", f.display());
    }
    Ok(true)
}

fn check_cmd() -> Result<bool, String> {
    let synced = sync(&workspace_root(), Mode::Check)?;
    if !report_failures(&synced.outputs) {
        return Ok(false);
    }
    if synced.is_current() {
        say(&format!("{} models, generated files up to date", synced.outputs.models.len()));
        return Ok(true);
    }
    for path in &synced.differing {
        eprintln!("stale: {} differs from what its model generates (or is missing)", path.display());
    }
    for orphan in synced.orphans.iter().chain(&synced.foreign) {
        eprintln!("stale: {} is produced by no model", orphan.display());
    }
    eprintln!("run `cargo xtask gen` and commit the result");
    Ok(false)
}
