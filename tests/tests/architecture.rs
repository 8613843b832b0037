//! The architecture as the folders show it: every crate is a top-level folder named as its
//! package, no crate lives inside another's folder (`cargo metadata`), and inside each
//! crate the top-level modules import one another in one direction only (no circle).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    xtask::workspace_root()
}

/// `(package name, manifest directory)` of every workspace member.
fn members() -> Vec<(String, PathBuf)> {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["metadata", "--no-deps", "--offline", "--format-version", "1", "--manifest-path"])
        .arg(root().join("Cargo.toml"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let manifest = PathBuf::from(p["manifest_path"].as_str().unwrap());
            (p["name"].as_str().unwrap().to_string(), manifest.parent().unwrap().to_path_buf())
        })
        .collect()
}

/// The package name in a manifest that is not a workspace member (python, fuzz, solvers).
fn package_name(manifest: &Path) -> String {
    let text = std::fs::read_to_string(manifest).unwrap();
    let line = text.lines().find(|l| l.starts_with("name = ")).unwrap();
    line.trim_start_matches("name = ").trim_matches('"').to_string()
}

#[test]
fn every_crate_is_a_top_level_folder_named_as_its_package() {
    let root = root().canonicalize().unwrap();
    let mut all = members();
    for extra in ["python", "fuzz", "solvers"] {
        let dir = root.join(extra);
        all.push((package_name(&dir.join("Cargo.toml")), dir));
    }
    assert!(all.len() >= 12, "{all:?}");
    for (name, dir) in &all {
        let dir = dir.canonicalize().unwrap();
        assert_eq!(dir.parent(), Some(root.as_path()), "crate `{name}` is not a top-level folder: {}", dir.display());
        assert_eq!(dir.file_name().unwrap().to_string_lossy(), name.as_str(), "folder and package names differ");
        for (other, odir) in &all {
            let odir = odir.canonicalize().unwrap();
            assert!(other == name || !odir.starts_with(&dir), "crate `{other}` is nested in `{name}`'s folder");
        }
    }
}

/// The top-level module a source file belongs to (`src/bands.rs` → `bands`,
/// `src/elab/names.rs` → `elab`); `None` for the crate root and binaries.
fn top_module(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel.components().next()?.as_os_str().to_string_lossy().into_owned();
    let name = first.trim_end_matches(".rs").to_string();
    (!["lib", "main", "bin"].contains(&name.as_str())).then_some(name)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().filter_map(Result::ok) {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The names a file refers to through `crate::NAME`, `crate::{A, B}` and, in a top-level
/// module's own file, `super::NAME` (there `super` is the crate root).
fn referenced(text: &str, top_level_file: bool) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let roots: &[&str] = if top_level_file { &["crate::", "super::"] } else { &["crate::"] };
    for root in roots {
        for (i, _) in text.match_indices(root) {
            let before = text[..i].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let rest = &text[i + root.len()..];
            if let Some(group) = rest.strip_prefix('{') {
                out.extend(top_level_items(group).iter().map(|s| s.trim().split("::").next().unwrap_or("").to_string()));
            } else {
                out.insert(rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect());
            }
        }
    }
    out
}

/// The comma-separated items of a `{…}` group (its text after the `{`), nested groups kept whole.
fn top_level_items(group: &str) -> Vec<String> {
    let (mut depth, mut item, mut out) = (0, String::new(), Vec::new());
    for c in group.chars() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(std::mem::take(&mut item));
                continue;
            }
            _ => {}
        }
        item.push(c);
    }
    out.push(item);
    out
}

/// Source text without comments (a doc link to a module is not an import of it).
fn code(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// A circle in `graph`, if there is one.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(n: &str, g: &BTreeMap<String, BTreeSet<String>>, path: &mut Vec<String>, done: &mut BTreeSet<String>) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|p| p == n) {
            return Some(path[k..].to_vec());
        }
        if done.contains(n) {
            return None;
        }
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn no_crate_has_modules_that_import_each_other_in_a_circle() {
    let mut checked = 0;
    for (name, dir) in members() {
        let src = dir.join("src");
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let modules: BTreeSet<String> = files.iter().filter_map(|f| top_module(&src, f)).collect();
        let mut graph: BTreeMap<String, BTreeSet<String>> = modules.iter().map(|m| (m.clone(), BTreeSet::new())).collect();
        for f in &files {
            let Some(m) = top_module(&src, f) else { continue };
            let top_level_file = f.parent() == Some(src.as_path()) || f.file_name().is_some_and(|n| n == "mod.rs");
            let text = code(&std::fs::read_to_string(f).unwrap());
            for r in referenced(&text, top_level_file) {
                if r != m && modules.contains(&r) {
                    graph.get_mut(&m).unwrap().insert(r);
                }
            }
        }
        if let Some(cycle) = find_cycle(&graph) {
            panic!("crate `{name}`: modules import each other in a circle: {}", cycle.join(" → "));
        }
        checked += graph.len();
    }
    assert!(checked > 40, "{checked} modules checked");
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let g: BTreeMap<String, BTreeSet<String>> =
        [("bands", &["stability"][..]), ("stability", &["study"]), ("study", &["bands"]), ("frf", &[])]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.iter().map(|s| s.to_string()).collect()))
            .collect();
    assert_eq!(find_cycle(&g).map(|c| c.len()), Some(3));
    assert_eq!(
        referenced("use super::{bands::{self, X}, Checked};\nuse crate::frf::y;", true),
        ["Checked", "bands", "frf"].map(String::from).into()
    );
}
