//! The generated kernels build under `#![no_std]`: the kernels crate without its `std`
//! feature is a `no_std` library, checked here by cargo in a separate target directory.

use std::process::Command;

#[test]
fn kernels_build_without_std() {
    let root = xtask::workspace_root();
    let target = root.join("target").join("nested");
    let out = Command::new(env!("CARGO"))
        .current_dir(&root)
        .args(["check", "--quiet", "--offline", "--package", "kernels", "--lib", "--no-default-features", "--target-dir"])
        .arg(&target)
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "kernels does not build as no_std:\n{stderr}");
    // The crate is really no_std in that configuration (not merely std-free by accident).
    let lib = std::fs::read_to_string(root.join("kernels/src/lib.rs")).unwrap();
    assert!(lib.contains("#![cfg_attr(not(feature = \"std\"), no_std)]"));
}

#[test]
fn embedding_without_default_features_pulls_no_dependency() {
    let root = xtask::workspace_root();
    let out = Command::new(env!("CARGO"))
        .current_dir(&root)
        .args(["tree", "--offline", "--package", "kernels", "--no-default-features", "--edges", "normal", "--prefix", "none"])
        .output()
        .expect("cargo runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = tree.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "kernels without default features depends on nothing, got:\n{tree}");
    assert!(lines[0].starts_with("kernels "));
}
