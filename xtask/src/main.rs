//! `cargo xtask gen [--model FILE --out FILE]`, `cargo xtask check`,
//! `cargo xtask bench [--python PY]` and `cargo xtask completions SHELL`, parsed by clap. (C and FMI export are `eom export`,
//! the installed tool's, from the same `export` crate.)

use clap::{CommandFactory, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use xtask::{Mode, Outputs, generate_one, summary, sync, workspace_root};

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
        /// Where its kernel goes (with --model); never over the model or a file gen did not write.
        #[arg(long, value_name = "PATH", requires = "model", value_parser = non_empty_path)]
        out: Option<PathBuf>,
    },
    /// Exit 1 naming each generated file that is stale.
    Check,
    /// Run the benchmarks (criterion, the Python scripts, the scale example) and write the
    /// README's performance table from them, with the machine beside it.
    Bench {
        /// A Python with `eom` and SciPy installed, for the band map's SciPy port and the
        /// Python boundary (without it those rows are left out).
        #[arg(long, value_name = "PY")]
        python: Option<PathBuf>,
        /// Chain sizes for the scale example (generation and rustc time).
        #[arg(long, value_name = "N", value_delimiter = ',', default_value = "13,200,1000", value_parser = chain_size)]
        scale: Vec<usize>,
        /// Print the block instead of writing it into README.md.
        #[arg(long)]
        print: bool,
    },
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// A chain size for the scale example: 1 to [`xtask::bench::MAX_CHAIN`] coordinates.
fn chain_size(s: &str) -> Result<usize, String> {
    let n: usize = s.parse().map_err(|_| format!("`{s}` is not a whole number of coordinates"))?;
    if (1..=xtask::bench::MAX_CHAIN).contains(&n) {
        Ok(n)
    } else {
        Err(format!("a chain of 1 to {} coordinates, not {n}", xtask::bench::MAX_CHAIN))
    }
}

/// A path argument; an empty one (`--out=`) is an error rather than the current directory.
fn non_empty_path(s: &str) -> Result<PathBuf, String> {
    if s.is_empty() { Err("needs a non-empty value".into()) } else { Ok(PathBuf::from(s)) }
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Task::Gen { model: Some(model), out: Some(out) } => gen_user(&model, &out),
        Task::Gen { .. } => gen_bundled(),
        Task::Check => check_cmd(),
        Task::Bench { python, scale, print } => bench_cmd(xtask::bench::Options { root: workspace_root(), python, scale }, print),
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
    let changed = export::rust::write(&m, &[model]).map_err(|e| e.to_string())?;
    say(&summary(&m.name, &m.stats, if changed { "written" } else { "unchanged" }));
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

/// One run of the benchmarks; the README's block replaced whole (written all or nothing,
/// so an interrupted run leaves the old README).
fn bench_cmd(opts: xtask::bench::Options, print: bool) -> Result<bool, String> {
    let block = xtask::bench::run(&opts)?;
    if print {
        say(&block);
        return Ok(true);
    }
    let path = opts.root.join("README.md");
    let readme = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let updated = xtask::bench::replace_block(&readme, &block)?;
    xtask::write_all_or_nothing(&[(path, updated)]).map_err(|e| e.to_string())?;
    say("README.md: the performance table written");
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
