//! `include_model!` turns a DSL error into a compile error that carries the model's
//! file:line:col. A scratch crate embedding a malformed model is built with cargo
//! and must fail with that location in its error output.

use std::path::Path;
use std::process::Command;

fn scratch_crate(dir: &Path, root: &Path) {
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::create_dir_all(dir.join("models")).unwrap();
    let macros = root.join("macros");
    let manifest = format!(
        "[package]\nname = \"compile_fail_probe\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
         [dependencies]\neom_macros = {{ package = \"macros\", path = {:?} }}\n\n[workspace]\n",
        macros.display().to_string()
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    // The workspace lock pins the same dependency versions, so the build works offline.
    std::fs::copy(root.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    std::fs::copy(root.join("tests/compile_fail/main.rs"), dir.join("src/main.rs")).unwrap();
    std::fs::copy(root.join("tests/compile_fail/bad_unit.eom"), dir.join("models/bad_unit.eom")).unwrap();
}

#[test]
fn dsl_error_is_a_compile_error_with_the_model_location() {
    let root = xtask::workspace_root();
    let dir = root.join("target/nested/compile_fail_probe");
    scratch_crate(&dir, &root);
    let out = Command::new(env!("CARGO"))
        .current_dir(&dir)
        .args(["check", "--offline", "--quiet", "--target-dir"])
        .arg(root.join("target/nested"))
        .env("CARGO_TERM_COLOR", "never")
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a malformed model compiled:\n{stderr}");
    // `spring k on x;` is line 6; `k` (column 12) has the wrong unit.
    assert!(stderr.contains("model error at models/bad_unit.eom:6:12: unit mismatch in spring"), "{stderr}");
    assert!(stderr.contains("help: for this Δ, the stiffness needs unit kg·s⁻² (N/m)"), "{stderr}");
    // The compiler points at the macro's argument in the embedding crate.
    assert!(stderr.contains("src/main.rs:4:32"), "{stderr}");
}
