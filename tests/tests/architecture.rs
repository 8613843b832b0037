//! The architecture as the folders show it: every crate is a top-level folder named as its
//! package, no crate lives inside another's folder (`cargo metadata`), and inside each
//! crate the modules, at every depth, import one another in one direction only (no circle).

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

/// The module path of a source file (`src/bands.rs` → `bands`, `src/elab/names.rs` →
/// `elab::names`, `src/elab/mod.rs` → `elab`, `src/lib.rs` → the root, ``); `None` for
/// binaries (`main.rs`, `bin/`), which are crates of their own.
fn module_path(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let mut parts: Vec<String> = rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
    if parts.first().is_some_and(|p| p == "bin") || parts == ["main.rs"] {
        return None;
    }
    let last = parts.pop()?.trim_end_matches(".rs").to_string();
    if !["mod", "lib"].contains(&last.as_str()) {
        parts.push(last);
    }
    Some(parts.join("::"))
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

/// Source text without comments (a doc link to a module is not an import of it) and
/// without its unit tests (`#[cfg(test)] mod … { … }`: a test drives the crate through
/// its face, which is not a dependency of the module it sits in).
fn code(text: &str) -> String {
    let text = text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        let Some(open) = after.find('{').filter(|&o| after[..o].contains("mod ") && !after[..o].contains(';')) else {
            out.push_str("#[cfg(test)]");
            rest = &after["#[cfg(test)]".len()..];
            continue;
        };
        let mut depth = 0;
        let mut end = after.len();
        for (i, c) in after[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + i + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// A crate's modules: each module's file text, what it re-exports (`pub use PATH;` and
/// `pub use PATH::{A, B};`: name → the path it names) and where each exported macro is
/// defined, so a path can be resolved to the module that defines what it names.
struct Crate {
    modules: BTreeMap<String, String>,
    reexports: BTreeMap<String, BTreeMap<String, String>>,
    macros: BTreeMap<String, String>,
}

fn join(module: &str, name: &str) -> String {
    if module.is_empty() { name.to_string() } else { format!("{module}::{name}") }
}

fn parent(module: &str) -> String {
    module.rsplit_once("::").map_or(String::new(), |(p, _)| p.to_string())
}

impl Crate {
    fn read(src: &Path) -> Crate {
        let mut files = Vec::new();
        rust_files(src, &mut files);
        let mut modules = BTreeMap::new();
        for f in &files {
            if let Some(m) = module_path(src, f) {
                modules.insert(m, code(&std::fs::read_to_string(f).unwrap()));
            }
        }
        Crate::of(modules)
    }

    /// The crate of these modules (path → code).
    fn of(modules: BTreeMap<String, String>) -> Crate {
        let mut reexports = BTreeMap::new();
        let mut macros = BTreeMap::new();
        for (m, text) in &modules {
            let mut names = BTreeMap::new();
            for stmt in text.split(';') {
                let stmt = stmt.trim();
                let Some(path) = stmt.strip_prefix("pub use ").or_else(|| stmt.strip_prefix("pub(crate) use ")) else { continue };
                for (name, target) in use_items(path.trim()) {
                    names.insert(name, target);
                }
            }
            reexports.insert(m.clone(), names);
            for (i, _) in text.match_indices("macro_rules!") {
                let name: String = text[i + 12..].trim_start().chars().take_while(|c| is_ident(*c)).collect();
                macros.insert(name, m.clone());
            }
        }
        Crate { modules, reexports, macros }
    }

    /// The module that defines what `path` names, seen from `from`; `None` for a path into
    /// another crate or one this reading cannot follow.
    fn resolve(&self, from: &str, path: &str, depth: usize) -> Option<String> {
        let segs: Vec<&str> = path.split("::").map(str::trim).filter(|s| !s.is_empty()).collect();
        let (mut at, rest) = match segs.first()? {
            &"crate" => (String::new(), &segs[1..]),
            &"self" => (from.to_string(), &segs[1..]),
            &"super" => {
                let mut at = from.to_string();
                let mut k = 0;
                while segs.get(k) == Some(&"super") {
                    at = parent(&at);
                    k += 1;
                }
                (at, &segs[k..])
            }
            first if self.modules.contains_key(&join(from, first)) => (from.to_string(), &segs[..]),
            _ => return None,
        };
        for (k, seg) in rest.iter().enumerate() {
            let child = join(&at, seg);
            if self.modules.contains_key(&child) {
                at = child;
                continue;
            }
            if let Some(target) = self.reexports.get(&at).and_then(|r| r.get(*seg))
                && depth < 8
            {
                let tail = rest[k + 1..].join("::");
                let full = if tail.is_empty() { target.clone() } else { format!("{target}::{tail}") };
                return self.resolve(&at, &full, depth + 1).or(Some(at));
            }
            break;
        }
        Some(at)
    }

    /// The modules `module`'s file refers to (other than itself): every path that starts
    /// with `crate::`, `super::`, `self::` or the name of one of its own child modules, in
    /// `use` items and in code; `crate::NAME!` goes to the module defining the macro.
    fn references(&self, module: &str) -> BTreeSet<String> {
        let text = &self.modules[module];
        let mut out = BTreeSet::new();
        for path in paths(text) {
            let target = match path.strip_prefix("crate::").and_then(|p| p.strip_suffix('!')) {
                Some(mac) => self.macros.get(mac).cloned(),
                None => self.resolve(module, path.trim_end_matches('!'), 0),
            };
            out.extend(target.filter(|t| t != module));
        }
        out
    }
}

/// `use` paths as (name bound, full path): `a::b::C` → (C, a::b::C); `a::{B, c::D as E}` →
/// (B, a::B), (E, a::c::D); `a::b::{self}` → (b, a::b).
fn use_items(path: &str) -> Vec<(String, String)> {
    if let Some(open) = path.find('{') {
        let prefix = path[..open].trim_end_matches("::").trim();
        return top_level_items(&path[open + 1..])
            .into_iter()
            .flat_map(|item| use_items(item.trim()))
            .map(|(name, p)| {
                if p == "self" {
                    (prefix.rsplit("::").next().unwrap_or("").to_string(), prefix.to_string())
                } else {
                    (name, format!("{prefix}::{p}"))
                }
            })
            .collect();
    }
    let (p, alias) = path.split_once(" as ").map_or((path, None), |(p, a)| (p.trim(), Some(a.trim())));
    if p.is_empty() || p.ends_with('*') {
        return Vec::new();
    }
    let name = alias.unwrap_or_else(|| p.rsplit("::").next().unwrap_or(p));
    vec![(name.to_string(), p.to_string())]
}

/// Every path in a file's code that could name a module of its crate: the paths of its
/// `use` items (groups expanded) and each `a::b::c` (a macro call keeps its `!`).
fn paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for stmt in text.split(';') {
        let stmt = stmt.trim_start();
        let body = stmt.strip_prefix("pub ").or(Some(stmt)).map(|s| s.trim_start_matches("(crate) ").trim_start()).unwrap_or(stmt);
        if let Some(path) = body.strip_prefix("use ") {
            out.extend(use_items(path.trim()).into_iter().map(|(_, p)| p));
        }
    }
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let starts = is_ident(chars[i]) && (i == 0 || !(is_ident(chars[i - 1]) || chars[i - 1] == ':'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len()
            && (is_ident(chars[j]) || (chars[j] == ':' && chars.get(j + 1) == Some(&':') && chars.get(j + 2).is_some_and(|c| is_ident(*c))))
        {
            j += if chars[j] == ':' { 2 } else { 1 };
        }
        let path: String = chars[i..j].iter().collect();
        if path.contains("::") {
            out.push(if chars.get(j) == Some(&'!') { format!("{path}!") } else { path });
        }
        i = j.max(i + 1);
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
    out.retain(|i| !i.trim().is_empty());
    out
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

/// The import graph of a crate's modules at every depth (the root is `crate`).
fn graph(krate: &Crate) -> BTreeMap<String, BTreeSet<String>> {
    let name = |m: &str| if m.is_empty() { "crate".to_string() } else { m.to_string() };
    krate.modules.keys().map(|m| (name(m), krate.references(m).iter().map(|r| name(r)).collect())).collect()
}

#[test]
fn no_crate_has_modules_that_import_each_other_in_a_circle() {
    let mut checked = 0;
    let root = root();
    let mut dirs = members();
    dirs.push(("python".into(), root.join("python")));
    for (name, dir) in dirs {
        let g = graph(&Crate::read(&dir.join("src")));
        if let Some(cycle) = find_cycle(&g) {
            panic!("crate `{name}`: modules import each other in a circle: {}", cycle.join(" → "));
        }
        checked += g.len();
    }
    assert!(checked > 90, "{checked} modules checked");
}

#[test]
fn the_reader_resolves_paths_at_every_depth_and_the_finder_finds_a_cycle() {
    let modules: BTreeMap<String, String> = [
        ("", "pub mod a; pub mod b; mod err; pub use a::Thing;"),
        ("a", "use super::b::{self, X}; pub struct Thing; fn f() { crate::fail!(\"x\"); }"),
        ("b", "use crate::Thing; pub mod c; fn g() { c::h(); std::mem::drop(1); }"),
        ("b::c", "use super::super::a::Y as Z; pub fn h() {}"),
        ("err", "#[macro_export] macro_rules! fail { () => {} }"),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let krate = Crate::of(modules);
    let refs = |m: &str| krate.references(m).into_iter().collect::<Vec<_>>();
    assert_eq!(refs("a"), ["b", "err"]);
    assert_eq!(refs("b"), ["a", "b::c"], "crate::Thing is a's, through the root's re-export");
    assert_eq!(refs("b::c"), ["a"]);
    assert_eq!(refs(""), ["a"]);
    let g = graph(&krate);
    assert_eq!(find_cycle(&g), Some(vec!["a".to_string(), "b".to_string()]));
    let mut acyclic = g.clone();
    acyclic.get_mut("a").unwrap().remove("b");
    assert_eq!(find_cycle(&acyclic), None);
}

#[test]
fn shipped_code_is_held_to_the_no_unwrap_lint() {
    let root = root();
    let workspace = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let lints = workspace.split("[workspace.lints.clippy]").nth(1).unwrap();
    for lint in ["unwrap_used", "expect_used"] {
        assert!(
            lints.contains(&format!("{lint} = \"warn\"")) || lints.contains(&format!("{lint} = \"deny\"")),
            "the workspace does not lint {lint}"
        );
        let python = std::fs::read_to_string(root.join("python/Cargo.toml")).unwrap();
        assert!(python.contains(&format!("{lint} = \"warn\"")), "python/Cargo.toml does not lint {lint}");
    }
    // Every shipped crate inherits the workspace's lints; only the test package has its own.
    for (name, dir) in members() {
        let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
        let inherits = manifest.contains("[lints]\nworkspace = true");
        assert!(inherits != (name == "tests"), "crate `{name}`: inherits the workspace lints: {inherits}");
    }
}
