//! `cargo xtask gen [--model FILE --out FILE]` and `cargo xtask check`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use xtask::{Mode, Outputs, check_targets, generate_one, summary, sync, workspace_root, write_all_or_nothing};

const USAGE: &str = "usage:
  cargo xtask gen                          regenerate every model_spec/models/*.eom into kernels/src/generated/
  cargo xtask gen --model FILE --out FILE  generate one model's kernel (and FILE's .equations.md listing)
  cargo xtask check                        exit 1 naming each generated file that is stale";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("gen") => gen_cmd(&args[1..]),
        Some("check") if args.len() == 1 => check_cmd(),
        Some("check") => Err(format!("`check` takes no arguments\n{USAGE}")),
        Some("-h" | "--help" | "help") => {
            println!("{USAGE}");
            Ok(true)
        }
        _ => {
            eprintln!("{USAGE}");
            return ExitCode::from(2);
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

/// `--name VALUE` or `--name=VALUE`; a missing value, a repeated option or an unknown
/// argument is an error (a bare `--model` once regenerated every model and exited 0).
fn parse_gen_args(args: &[String]) -> Result<(Option<PathBuf>, Option<PathBuf>), String> {
    let (mut model, mut out) = (None, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let (name, inline) = match a.split_once('=') {
            Some((n, v)) if n.starts_with("--") => (n, Some(v.to_string())),
            _ => (a.as_str(), None),
        };
        let slot = match name {
            "--model" => &mut model,
            "--out" => &mut out,
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        };
        let value = match inline {
            Some(v) => v,
            None => it.next().filter(|v| !v.starts_with("--")).cloned().ok_or_else(|| format!("{name} needs a value\n{USAGE}"))?,
        };
        if value.is_empty() {
            return Err(format!("{name} needs a non-empty value\n{USAGE}"));
        }
        if slot.replace(PathBuf::from(value)).is_some() {
            return Err(format!("{name} is given twice\n{USAGE}"));
        }
    }
    Ok((model, out))
}

fn gen_cmd(args: &[String]) -> Result<bool, String> {
    match parse_gen_args(args)? {
        (None, None) => gen_bundled(),
        (Some(model), Some(out)) => gen_user(&model, &out),
        _ => Err(format!("--model and --out go together\n{USAGE}")),
    }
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
