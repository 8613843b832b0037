//! The generated kernels build under `#![no_std]`: the kernels crate is a `no_std`
//! library with no feature and no dependency, checked here by cargo in a separate target
//! directory.

use std::process::Command;

#[test]
fn kernels_build_without_std() {
    let root = xtask::workspace_root();
    let target = root.join("target").join("nested");
    let out = Command::new(env!("CARGO"))
        .current_dir(&root)
        .args(["check", "--quiet", "--offline", "--package", "kernels", "--lib", "--target-dir"])
        .arg(&target)
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "kernels does not build as no_std:\n{stderr}");
    // The crate is really no_std in that configuration (not merely std-free by accident).
    let lib = std::fs::read_to_string(root.join("kernels/src/lib.rs")).unwrap();
    assert!(lib.lines().any(|l| l.trim() == "#![no_std]"));
    let manifest = std::fs::read_to_string(root.join("kernels/Cargo.toml")).unwrap();
    assert!(!manifest.contains("[features]") && !manifest.contains("[dependencies]"), "kernels has a feature or a dependency");
}

#[test]
fn embedding_pulls_no_dependency() {
    let root = xtask::workspace_root();
    let out = Command::new(env!("CARGO"))
        .current_dir(&root)
        .args(["tree", "--offline", "--package", "kernels", "--edges", "normal", "--prefix", "none"])
        .output()
        .expect("cargo runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = tree.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "kernels depends on nothing, got:\n{tree}");
    assert!(lines[0].starts_with("kernels "));
}
