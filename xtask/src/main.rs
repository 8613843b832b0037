//! `cargo xtask gen [--model FILE --out FILE]` and `cargo xtask check`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use xtask::{Outputs, generate_all, generate_one, orphans, summary, workspace_root};

const USAGE: &str = "usage:
  cargo xtask gen                          regenerate every model_spec/models/*.eom into kernels/src/generated/
  cargo xtask gen --model FILE --out FILE  generate one model's kernel (and FILE's .equations.md listing)
  cargo xtask check                        exit 1 naming each generated file that is stale";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("gen") => gen_cmd(&args[1..]),
        Some("check") if args.len() == 1 => check_cmd(),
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

fn write_if_changed(path: &Path, text: &str) -> std::io::Result<bool> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == text) {
        return Ok(false);
    }
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text)?;
    Ok(true)
}

fn gen_cmd(args: &[String]) -> Result<bool, String> {
    let (mut model, mut out) = (None, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--model" => model = it.next().map(PathBuf::from),
            "--out" => out = it.next().map(PathBuf::from),
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        }
    }
    match (model, out) {
        (None, None) => gen_bundled(),
        (Some(model), Some(out)) => {
            let shown = model.display().to_string();
            match generate_one(&model, &shown, &out) {
                Ok(m) => {
                    if !m.warnings.diagnostics.is_empty() {
                        m.warnings.eprint();
                    }
                    let mut changed = false;
                    for (path, text) in &m.files {
                        changed |= write_if_changed(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                    }
                    say(&summary(&m.name, &m.stats, if changed { "written" } else { "unchanged" }));
                    Ok(true)
                }
                Err(r) => {
                    r.eprint();
                    Ok(false)
                }
            }
        }
        _ => Err(format!("--model and --out go together\n{USAGE}")),
    }
}

fn gen_bundled() -> Result<bool, String> {
    let root = workspace_root();
    let out = generate_all(&root).map_err(|e| format!("cannot read the models: {e}"))?;
    let ok = report_failures(&out);
    if !ok {
        // Write nothing while any model is malformed: the kernels stay consistent with each other.
        return Ok(false);
    }
    for m in &out.models {
        let mut changed = false;
        for (path, text) in &m.files {
            changed |= write_if_changed(&root.join(path), text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        say(&summary(&m.name, &m.stats, if changed { "written" } else { "unchanged" }));
    }
    let (path, text) = &out.module;
    write_if_changed(&root.join(path), text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    for orphan in orphans(&root, &out).map_err(|e| e.to_string())? {
        std::fs::remove_file(root.join(&orphan)).map_err(|e| format!("cannot remove {}: {e}", orphan.display()))?;
        say(&format!("removed {} (no model produces it)", orphan.display()));
    }
    Ok(true)
}

fn check_cmd() -> Result<bool, String> {
    let root = workspace_root();
    let out = generate_all(&root).map_err(|e| format!("cannot read the models: {e}"))?;
    if !report_failures(&out) {
        return Ok(false);
    }
    let mut stale = Vec::new();
    let files = out.models.iter().flat_map(|m| m.files.iter()).chain([&out.module]);
    for (path, text) in files {
        match std::fs::read_to_string(root.join(path)) {
            Ok(old) if &old == text => {}
            Ok(_) => stale.push(format!("{} is stale", path.display())),
            Err(_) => stale.push(format!("{} is missing", path.display())),
        }
    }
    for orphan in orphans(&root, &out).map_err(|e| e.to_string())? {
        stale.push(format!("{} is produced by no model", orphan.display()));
    }
    if stale.is_empty() {
        say(&format!("{} models, generated files up to date", out.models.len()));
        return Ok(true);
    }
    for s in &stale {
        eprintln!("stale: {s}");
    }
    eprintln!("run `cargo xtask gen` and commit the result");
    Ok(false)
}
