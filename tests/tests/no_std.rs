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
