//! The READMEs' shell examples, run as written: every line of every ```sh block of
//! README.md and docs/tutorial/README.md, in a scratch directory that holds the
//! repository's model and data folders (so relative paths work and every file a command
//! writes lands there), with `eom` and `freightcar` on PATH as the workspace built them.
//! Not run: `cargo …` lines (the set-up and the test commands themselves, run by
//! `.ci/run`), Python lines (python/tests/test_readme.py runs the Python examples), `cc`
//! (it needs the reader's own main.c), and lines marked `# long:` (the README's measured
//! runs, minutes in a debug build).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    xtask::workspace_root()
}

/// The commands of the ```sh blocks of a markdown file, continuation lines joined.
fn shell_commands(markdown: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut pending = String::new();
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block && line.trim() == "```sh";
            continue;
        }
        if !in_block || line.trim().is_empty() {
            continue;
        }
        match line.trim_end().strip_suffix('\\') {
            Some(head) => pending.push_str(head),
            None => {
                pending.push_str(line);
                out.push(std::mem::take(&mut pending).trim().to_string());
            }
        }
    }
    out
}

/// Whether the test runs a line (see the module's documentation for what it leaves out).
fn runs(line: &str) -> bool {
    let first = line.split_whitespace().next().unwrap_or("");
    !(["cargo", "python", "python3", "cc"].contains(&first) || first.starts_with(".venv/") || line.contains("# long:"))
}

/// A directory with the repository's folders the examples read, and a `bin/` with the tools.
fn sandbox() -> (PathBuf, PathBuf) {
    // The same targets as `cargo test --workspace` builds, so after it this is a no-op
    // (a narrower selection would resolve features differently and rebuild).
    let built = Command::new(env!("CARGO"))
        .args(["build", "--quiet", "--offline", "--workspace", "--bins", "--tests", "--examples", "--manifest-path"])
        .arg(root().join("Cargo.toml"))
        .status()
        .unwrap();
    assert!(built.success(), "the tools build");
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root().join("target"), PathBuf::from).join("debug");
    let dir = std::env::temp_dir().join(format!("eom-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    for folder in ["docs", "model_spec", "freightcar", "tests"] {
        std::os::unix::fs::symlink(root().join(folder), dir.join(folder)).unwrap();
    }
    for tool in ["eom", "freightcar"] {
        std::os::unix::fs::symlink(target.join(tool), bin.join(tool)).unwrap();
    }
    (dir, bin)
}

fn run_all(file: &Path, dir: &Path, bin: &Path) -> usize {
    let text = std::fs::read_to_string(file).unwrap();
    let commands: Vec<String> = shell_commands(&text).into_iter().filter(|l| runs(l)).collect();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    for line in &commands {
        let o = Command::new("bash").args(["-e", "-o", "pipefail", "-c", line]).current_dir(dir).env("PATH", &path).output().unwrap();
        assert!(
            o.status.success() && !o.stdout.is_empty(),
            "{}: `{line}` failed:\n{}{}",
            file.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    commands.len()
}

#[test]
fn the_readmes_shell_examples_run_as_written() {
    let (dir, bin) = sandbox();
    let n = run_all(&root().join("README.md"), &dir, &bin) + run_all(&root().join("docs/tutorial/README.md"), &dir, &bin);
    assert!(n >= 20, "{n} commands run");
    // What the examples wrote is where a reader would find it.
    for f in ["bode.svg", "quarter_car_c/quarter_car.h", "car_c/libfreight_car_13dof.a", "car.fmu", "freightcar-plots/stability.svg"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_example_extractor_joins_continuations_and_skips_what_it_says() {
    let md = "text\n```sh\neom a \\\n  --b c   # x\ncargo test\n```\n```text\neom no\n```\n";
    let c = shell_commands(md);
    assert_eq!(c, ["eom a   --b c   # x", "cargo test"]);
    assert!(runs(&c[0]) && !runs(&c[1]) && !runs("freightcar optimize   # long: minutes"));
}

/// Timing figures in `text` (a number followed by ns, µs, ms or s, a rate in sets/s, or a
/// ratio ending in ×), for the check that the README's Performance prose carries none.
fn timing_figures(text: &str) -> Vec<String> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let is_number = |w: &str| {
        let w = w.trim_start_matches(['(', '~', '≈']);
        !w.is_empty() && w.chars().next().is_some_and(|c| c.is_ascii_digit()) && w.chars().all(|c| c.is_ascii_digit() || ".,–-".contains(c))
    };
    let mut found = Vec::new();
    for (i, w) in words.iter().enumerate() {
        let unit = words.get(i + 1).map(|u| u.trim_end_matches([',', '.', ';', ')', ':']));
        if is_number(w) && unit.is_some_and(|u| ["ns", "µs", "ms", "s", "sets/s"].contains(&u)) {
            found.push(format!("{w} {}", unit.unwrap_or_default()));
        }
        // A ratio ends in × (`1.36×`); a size (`20×20`) does not.
        let bare = w.trim_start_matches('(').trim_end_matches([',', '.', ';', ')', ':']);
        if bare.strip_suffix('×').is_some_and(is_number) {
            found.push(bare.to_string());
        }
    }
    found
}

/// Every performance figure of the README is `cargo xtask bench`'s: its block is there
/// once, says the machine, has a row for each benchmark it runs, and the Performance
/// section's prose around it (and the rest of the README) quotes no timing of its own.
#[test]
fn the_readmes_performance_figures_are_the_bench_commands_own() {
    use xtask::bench::{BEGIN, END, ROWS};
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let (b, e) = (readme.find(BEGIN).expect("the block's start"), readme.find(END).expect("the block's end"));
    assert!(b < e && readme.matches(BEGIN).count() == 1, "one block");
    let block = &readme[b..e];
    assert!(block.contains(" cores), load average ") && block.contains("at commit "), "the block names the machine and commit");
    for (id, _) in ROWS {
        assert!(block.contains(&format!("| `{id}` |")), "the block has a row for {id}");
    }
    let outside = format!("{}{}", &readme[..b], &readme[e..]);
    let performance = &outside[outside.find("## Performance").expect("the section")..];
    assert_eq!(timing_figures(performance), Vec::<String>::new(), "figures in the Performance prose, not from the bench");
    assert!(!outside.contains("sets/s"), "a rate outside the bench's block");
}

#[test]
fn timing_figures_are_found_in_prose() {
    let found = timing_figures("took 32.9 ns, then 2,130 sets/s (1.36×) and 12 ms; 9 KB, 20×20, 1e-9 m/s and 5 roots are not timings");
    assert_eq!(found, vec!["32.9 ns", "2,130 sets/s", "1.36×", "12 ms"]);
}
