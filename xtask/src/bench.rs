//! `cargo xtask bench`: runs the benchmarks and writes the README's performance table
//! from what they measured, with the machine beside it, so that no figure in the README
//! is typed by hand or left from another machine.
//!
//! One run: the criterion benches (`tests`' kernels, `freightcar`'s analysis), the Python
//! scripts (`python/bench/bands.py`: the band map beside its SciPy port in one process;
//! `python/bench/boundary.py`: the Python boundary) when a Python with `eom` and SciPy is
//! given, and the scale example (generation and rustc time of chain models). Only the
//! criterion results written during this run are read (by their files' times), so a
//! benchmark that did not run shows as missing, never as an old figure.

use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

/// The README's generated block lies between these lines.
pub const BEGIN: &str = "<!-- cargo xtask bench: begin (generated; do not edit) -->";
/// See [`BEGIN`].
pub const END: &str = "<!-- cargo xtask bench: end -->";

/// A table row: the criterion id and what it measures (facts of the model, no figures).
pub const ROWS: &[(&str, &str)] = &[
    ("assemble/two_mass_chain", ""),
    ("assemble/single_truck_lateral", "3 coords, 10 inputs"),
    ("assemble/freight_car_13dof", "13 coords, 24 inputs, 1,131 entries, 173 non-zero"),
    ("floor/zero_fill_9048_bytes/freight_car_13dof", "zeros over the same output"),
    ("floor/zero_fill_and_173_stores/freight_car_13dof", "the same fill and stores, no arithmetic: `assemble`'s store floor"),
    ("assemble_values/freight_car_13dof", "the 173 non-zeros only, its own expressions"),
    ("ideal/sympy_cse/freight_car_13dof", "the peer: SymPy's cse of the same entries, printed by SymPy's Rust printer"),
    ("floor/zero_fill_1384_bytes/values/freight_car_13dof", "zeros over the same `Values`"),
    ("assemble/freight_car_13dof_creep", "13 coords, 8 inputs"),
    ("assemble/wheelset_creep", ""),
    ("assemble/rigid_truck_creep", ""),
    ("generate/two_mass_chain", "parse + derive + check + codegen + listing"),
    ("generate/single_truck_lateral", ""),
    ("generate/freight_car_13dof", ""),
    ("generate/freight_car_13dof_creep", ""),
    ("generate/chain_200", "200 coordinates"),
    ("generate/chain_2000", "2,000 coordinates"),
    ("modes/undamped", "Cholesky + symmetric eigenproblem, 13 DOF"),
    ("modes/damped", "26×26 state eigenvalues + shapes + labels"),
    ("modes/least_damping_eigenvalues_only", "the same least damping ratio from the eigenvalues alone"),
    ("frf/point_all_24_inputs", ""),
    ("frf/sweep_1000_points_all_24_inputs", ""),
    ("track/speed_sweep_100_speeds_20_harmonics", ""),
    ("stability/eigenvalues_one_speed", "the loaded creep car's 26 state eigenvalues at 30 m/s: a band map's unit of work"),
    ("stability/null_vectors_one_root", "what one Newton step of one root costs: a factorisation of Z(λ), its two null vectors"),
    ("stability/bands_1_to_60_m_s", "loaded creep car, every band: 119 grid speeds, each crossing located and polished"),
    ("study/8_parameter_sets_all_cores", "the bands of 8 parameter sets, on all cores"),
    ("gradient/truck_hunting_speed_exact_5_vars", "implicit function theorem on the crossing"),
    ("gradient/truck_hunting_speed_central_differences_5_vars", "10 rescans of ±1 m/s"),
    ("optimize/creep_car_5_vars_1_start_20_iters", "one start from the base design, every mode stable over 1–30 m/s"),
];

/// Lines the benches print about what they computed (evaluation counts, the optimum):
/// kept in the block, after the table, as printed.
const PRINTED: &[&str] = &["band map", "gradient of ", "optimisation run"];

/// What one run needs.
#[derive(Debug, Clone)]
pub struct Options {
    /// The workspace root.
    pub root: PathBuf,
    /// A Python with `eom` and SciPy installed, for the Python rows (none: not run).
    pub python: Option<PathBuf>,
    /// Chain sizes for the scale example (empty: not run).
    pub scale: Vec<usize>,
}

/// The machine a run was on.
#[derive(Debug, Clone, PartialEq)]
pub struct Machine {
    /// CPU model name.
    pub cpu: String,
    /// Cores available to the process.
    pub cores: usize,
    /// One-minute load average.
    pub load: f64,
}

impl Machine {
    /// This machine, now (Linux's /proc; elsewhere "unknown" and a load of NaN).
    pub fn now() -> Machine {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|s| {
                s.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Machine { cpu, cores, load: load_average() }
    }
}

/// The one-minute load average (NaN where /proc/loadavg is not there).
fn load_average() -> f64 {
    std::fs::read_to_string("/proc/loadavg").ok().and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok())).unwrap_or(f64::NAN)
}

/// The largest chain the scale example is asked to build (its rustc -O run takes minutes
/// there already).
pub const MAX_CHAIN: usize = 5000;

/// What the Python scripts import: checked before the benchmarks, not after them.
const PYTHON_NEEDS: &str = "import eom, scipy, dask, distributed";

/// Runs everything and returns the README block (between [`BEGIN`] and [`END`]).
pub fn run(opts: &Options) -> Result<String, String> {
    if let Some(py) = &opts.python {
        python_ready(py)?;
    }
    let before = Machine::now();
    let started = SystemTime::now();
    let mut printed = cargo_bench(&opts.root, "tests", "kernels")?;
    printed.extend(cargo_bench(&opts.root, "freightcar", "analysis")?);
    let medians = criterion_medians(&opts.root.join("target/criterion"), started)?;
    let python = match &opts.python {
        Some(py) => Some([
            python_json(py, &opts.root.join("python/bench/bands.py"), &[])?,
            python_json(py, &opts.root.join("python/bench/boundary.py"), &[])?,
            python_json(py, &opts.root.join("python/examples/monte_carlo.py"), &["--sets", "100000"])?,
        ]),
        None => None,
    };
    let scale = if opts.scale.is_empty() { None } else { Some(scale_table(&opts.root, &opts.scale)?) };
    let after = Machine { load: load_average(), ..before.clone() };
    Ok(render(&Report { before, after, date: today(), commit: commit(&opts.root), medians, printed, python, scale }))
}

/// What a run measured, ready to render.
#[derive(Debug, Clone)]
pub struct Report {
    /// The machine at the start.
    pub before: Machine,
    /// The same at the end (its load average).
    pub after: Machine,
    /// The day, UTC (`YYYY-MM-DD`).
    pub date: String,
    /// The commit measured (short hash; `+` when the tree had changes).
    pub commit: String,
    /// Criterion medians by id, nanoseconds.
    pub medians: BTreeMap<String, f64>,
    /// The lines of [`PRINTED`] the benches wrote.
    pub printed: Vec<String>,
    /// The Python scripts' JSON: bands.py, boundary.py, monte_carlo.py.
    pub python: Option<[Value; 3]>,
    /// The scale example's markdown table.
    pub scale: Option<String>,
}

/// `cargo bench -p PACKAGE --bench BENCH`, its printed lines of [`PRINTED`] kept.
fn cargo_bench(root: &Path, package: &str, bench: &str) -> Result<Vec<String>, String> {
    eprintln!("cargo bench -p {package} --bench {bench}");
    let out = Command::new(env!("CARGO"))
        .args(["bench", "-p", package, "--bench", bench, "--", "--noplot"])
        .current_dir(root)
        .output()
        .map_err(|e| format!("cargo bench could not start: {e}"))?;
    if !out.status.success() {
        return Err(format!("cargo bench -p {package} --bench {bench} failed:\n{}", String::from_utf8_lossy(&out.stderr)));
    }
    let text = String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    Ok(text.lines().filter(|l| PRINTED.iter().any(|p| l.starts_with(p))).map(str::to_string).collect())
}

/// Every criterion median (ns) under `dir` written at or after `since`, by full id.
pub fn criterion_medians(dir: &Path, since: SystemTime) -> Result<BTreeMap<String, f64>, String> {
    let mut found = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.filter_map(Result::ok) {
            let p = e.path();
            if p.is_dir() && p.file_name().is_some_and(|n| n == "new") {
                if let Some((id, ns)) = estimate(&p, since)? {
                    found.insert(id, ns);
                }
            } else if p.is_dir() {
                stack.push(p);
            }
        }
    }
    Ok(found)
}

/// A criterion `new/` directory's full id and median, if written at or after `since`.
fn estimate(new: &Path, since: SystemTime) -> Result<Option<(String, f64)>, String> {
    let estimates = new.join("estimates.json");
    let Ok(meta) = std::fs::metadata(&estimates) else { return Ok(None) };
    if meta.modified().map_or(true, |t| t < since) {
        return Ok(None);
    }
    let read = |p: &Path| -> Result<Value, String> {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
    };
    let id = read(&new.join("benchmark.json"))?["full_id"].as_str().map(str::to_string);
    let ns = read(&estimates)?["median"]["point_estimate"].as_f64();
    match (id, ns) {
        (Some(id), Some(ns)) => Ok(Some((id, ns))),
        _ => Err(format!("{}: no full_id or median", new.display())),
    }
}

/// That `python` runs and has what the scripts import (a named error, before ten minutes
/// of benchmarks, rather than after them).
fn python_ready(python: &Path) -> Result<(), String> {
    let out = Command::new(python).args(["-c", PYTHON_NEEDS]).output().map_err(|e| format!("--python {}: {e}", python.display()))?;
    if out.status.success() {
        return Ok(());
    }
    Err(format!(
        "--python {}: `{PYTHON_NEEDS}` failed (install the package and its bench needs: pip install -r python/requirements-test.txt './python[dask]'):\n{}",
        python.display(),
        String::from_utf8_lossy(&out.stderr).trim_end()
    ))
}

/// A Python bench script's `--json` output.
fn python_json(python: &Path, script: &Path, args: &[&str]) -> Result<Value, String> {
    eprintln!("{} {} {} --json", python.display(), script.display(), args.join(" "));
    let out = Command::new(python)
        .arg(script)
        .args(args)
        .arg("--json")
        .output()
        .map_err(|e| format!("{} could not start: {e}", python.display()))?;
    if !out.status.success() {
        return Err(format!("{} failed:\n{}", script.display(), String::from_utf8_lossy(&out.stderr)));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or("");
    serde_json::from_str(line).map_err(|e| format!("{}: not JSON ({e}): {line}", script.display()))
}

/// The scale example's table for `sizes`.
fn scale_table(root: &Path, sizes: &[usize]) -> Result<String, String> {
    eprintln!("cargo run --release -p tests --example scale");
    let out = Command::new(env!("CARGO"))
        .args(["run", "--release", "-q", "-p", "tests", "--example", "scale", "--"])
        .args(sizes.iter().map(usize::to_string))
        .current_dir(root)
        .output()
        .map_err(|e| format!("the scale example could not start: {e}"))?;
    if !out.status.success() {
        return Err(format!("the scale example failed:\n{}", String::from_utf8_lossy(&out.stderr)));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim_end().to_string())
}

/// The day, UTC, from `date` (the one place a calendar is needed; no dependency).
fn today() -> String {
    Command::new("date")
        .args(["-u", "+%Y-%m-%d"])
        .output()
        .ok()
        .map_or_else(|| "unknown".into(), |o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// The commit measured, `+` when the working tree differs from it.
fn commit(root: &Path) -> String {
    let git = |args: &[&str]| {
        Command::new("git").args(args).current_dir(root).output().ok().map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let hash = git(&["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    if dirty { format!("{hash}+") } else { hash }
}

/// A time in nanoseconds as people read it: 3 significant digits, in ns, µs, ms or s.
pub fn human(ns: f64) -> String {
    let (v, unit) = if ns < 1e3 {
        (ns, "ns")
    } else if ns < 1e6 {
        (ns / 1e3, "µs")
    } else if ns < 1e9 {
        (ns / 1e6, "ms")
    } else {
        (ns / 1e9, "s")
    };
    let digits = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {unit}")
}

/// The README block for a report.
pub fn render(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{BEGIN}");
    let _ = writeln!(
        s,
        "Measured {} at commit {} on {} ({} cores), load average {:.2} at the start and {:.2} at the end, by `cargo xtask bench{}`. Criterion medians; rows of one run compare, runs on a shared machine move by up to 1.5×.\n",
        r.date,
        r.commit,
        r.before.cpu,
        r.before.cores,
        r.before.load,
        r.after.load,
        if r.python.is_some() { " --python PY" } else { "" },
    );
    let _ = writeln!(s, "| benchmark | what | time |\n|---|---|---:|");
    for (id, what) in ROWS {
        let time = r.medians.get(*id).map_or_else(|| "not run".to_string(), |ns| human(*ns));
        let _ = writeln!(s, "| `{id}` | {what} | {time} |");
    }
    let _ = writeln!(s, "\nRatios of the same run:\n");
    for line in ratios(r) {
        let _ = writeln!(s, "- {line}");
    }
    if !r.printed.is_empty() {
        let _ = writeln!(s, "\nPrinted by the benches:\n");
        for line in &r.printed {
            let _ = writeln!(s, "- {line}");
        }
    }
    if let Some(table) = &r.scale {
        let _ = writeln!(
            s,
            "\nGeneration and compilation of chain models (`cargo run --release -p tests --example scale`; wall time, rustc's peak memory):\n\n{table}"
        );
    }
    let _ = write!(s, "{END}");
    s
}

/// The derived figures: each a ratio or a rate of rows measured in the same run.
fn ratios(r: &Report) -> Vec<String> {
    let m = |id: &str| r.medians.get(id).copied();
    let mut out = Vec::new();
    if let (Some(v), Some(i)) = (m("assemble_values/freight_car_13dof"), m("ideal/sympy_cse/freight_car_13dof")) {
        out.push(format!("`assemble_values` against the ideal kernel: {:.2}×", v / i));
    }
    if let (Some(a), Some(f)) = (m("assemble/freight_car_13dof"), m("floor/zero_fill_and_173_stores/freight_car_13dof")) {
        out.push(format!("`assemble` against its store floor: {:.2}×", a / f));
    }
    if let (Some(d), Some(l)) = (m("modes/damped"), m("modes/least_damping_eigenvalues_only")) {
        out.push(format!("`modes::damped` against `least_damping` (eigenvalues only): {:.2}×", d / l));
    }
    if let (Some(e), Some(n)) = (m("stability/eigenvalues_one_speed"), m("stability/null_vectors_one_root")) {
        out.push(format!("a full solve at one speed against one root's Newton step: {:.1}×", e / n));
    }
    if let (Some(b), Some(e)) = (m("stability/bands_1_to_60_m_s"), m("stability/eigenvalues_one_speed")) {
        out.push(format!("the band map in full solves at one speed: {:.0}", b / e));
    }
    if let Some(t) = m("study/8_parameter_sets_all_cores") {
        let per_s = 8.0 / (t * 1e-9);
        out.push(format!(
            "study: {per_s:.0} parameter sets per second on {} cores, {:.0} per CPU-second per core",
            r.before.cores,
            per_s / r.before.cores as f64
        ));
    }
    if let (Some(e), Some(d)) =
        (m("gradient/truck_hunting_speed_exact_5_vars"), m("gradient/truck_hunting_speed_central_differences_5_vars"))
    {
        out.push(format!("the hunting speed's gradient, central differences against exact: {:.0}×", d / e));
    }
    if let Some([bands, boundary, cluster]) = &r.python {
        let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        out.push(format!(
            "band map (`python/bench/bands.py`, one process, one core each): Rust {} against the SciPy port of the same scan {} ({:.2}×; the port by blocks {}, whole {}, the faster its figure), {} eigenvalue problems, crossings equal to {:.1e} m/s",
            human(f(bands, "rust_ms") * 1e6),
            human(f(bands, "scipy_ms") * 1e6),
            f(bands, "ratio"),
            human(f(bands, "scipy_by_blocks_ms") * 1e6),
            human(f(bands, "scipy_whole_ms") * 1e6),
            f(bands, "scipy_eigenproblems"),
            f(bands, "max_speed_difference_m_s"),
        ));
        out.push(format!(
            "Python boundary (`python/bench/boundary.py`): `matrices` {} per call (the native call alone {}), `matrices_many` {} per set (`matrices` in a Python loop {}), `least_damping` {} per set on all cores ({:.0} sets/s; the least damping of `modes()` in a loop {} per set)",
            human(f(boundary, "matrices_us") * 1e3),
            human(f(boundary, "native_us") * 1e3),
            human(f(boundary, "matrices_many_us") * 1e3),
            human(f(boundary, "matrices_loop_us") * 1e3),
            human(f(boundary, "least_damping_us") * 1e3),
            1e6 / f(boundary, "least_damping_us"),
            human(f(boundary, "modes_loop_us") * 1e3),
        ));
        let sets = f(cluster, "sets");
        out.push(format!(
            "Dask (`python/examples/monte_carlo.py --sets 100000`, creep car at 30 m/s, ten parameters within ±20 %): a LocalCluster of {} workers {:.2} s, {:.0} sets/s; the same sets locally (`least_damping`, all cores) {:.2} s, {:.0} sets/s; results equal",
            f(cluster, "workers"),
            f(cluster, "cluster_s"),
            sets / f(cluster, "cluster_s"),
            f(cluster, "local_s"),
            sets / f(cluster, "local_s"),
        ));
    }
    out
}

/// `readme` with its block between [`BEGIN`] and [`END`] replaced by `block`; an error
/// when the markers are not there once each, in order.
pub fn replace_block(readme: &str, block: &str) -> Result<String, String> {
    let (Some(b), Some(e)) = (readme.find(BEGIN), readme.find(END)) else {
        return Err(format!("README.md has no `{BEGIN}` … `{END}` block"));
    };
    if e < b || readme.matches(BEGIN).count() != 1 || readme.matches(END).count() != 1 {
        return Err("README.md's bench markers are not one pair in order".into());
    }
    Ok(format!("{}{block}{}", &readme[..b], &readme[e + END.len()..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> Report {
        let machine = Machine { cpu: "CPU".into(), cores: 2, load: 1.0 };
        let mut medians = BTreeMap::new();
        medians.insert("assemble_values/freight_car_13dof".to_string(), 30.0);
        medians.insert("ideal/sympy_cse/freight_car_13dof".to_string(), 40.0);
        medians.insert("study/8_parameter_sets_all_cores".to_string(), 50e6);
        Report {
            before: machine.clone(),
            after: machine,
            date: "2026-12-18".into(),
            commit: "abc".into(),
            medians,
            printed: vec![],
            python: None,
            scale: None,
        }
    }

    #[test]
    fn the_block_carries_the_machine_and_each_rows_figure_or_not_run() {
        let s = render(&report());
        assert!(s.starts_with(BEGIN) && s.ends_with(END));
        assert!(s.contains("on CPU (2 cores), load average 1.00"));
        assert!(s.contains("| `assemble_values/freight_car_13dof` | the 173 non-zeros only, its own expressions | 30.0 ns |"));
        assert!(s.contains("| `modes/damped` | 26×26 state eigenvalues + shapes + labels | not run |"));
        assert!(s.contains("against the ideal kernel: 0.75×"));
        // 8 sets in 50 ms: 160 per second, 80 per CPU-second on each of 2 cores.
        assert!(s.contains("study: 160 parameter sets per second on 2 cores, 80 per CPU-second per core"));
    }

    #[test]
    fn times_read_in_their_unit_to_three_digits() {
        assert_eq!(human(3.04), "3.04 ns");
        assert_eq!(human(45_300.0), "45.3 µs");
        assert_eq!(human(973e6), "973 ms");
        assert_eq!(human(1.5e9), "1.50 s");
    }

    #[test]
    fn the_block_is_replaced_between_its_markers_or_named_missing() {
        let readme = format!("a\n{BEGIN}\nold\n{END}\nb\n");
        assert_eq!(replace_block(&readme, &format!("{BEGIN}\nnew\n{END}")).unwrap(), format!("a\n{BEGIN}\nnew\n{END}\nb\n"));
        assert!(replace_block("no block", "x").unwrap_err().contains("has no"));
        assert!(replace_block(&format!("{END}{BEGIN}"), "x").is_err());
    }

    #[test]
    fn only_results_of_this_run_are_read() {
        let dir = std::env::temp_dir().join(format!("xtask_bench_{}", std::process::id()));
        let new = dir.join("group/name/new");
        std::fs::create_dir_all(&new).unwrap();
        std::fs::write(new.join("benchmark.json"), r#"{"full_id":"group/name"}"#).unwrap();
        std::fs::write(new.join("estimates.json"), r#"{"median":{"point_estimate":12.5}}"#).unwrap();
        let past = SystemTime::now() - std::time::Duration::from_secs(3600);
        let future = SystemTime::now() + std::time::Duration::from_secs(3600);
        assert_eq!(criterion_medians(&dir, past).unwrap().get("group/name"), Some(&12.5));
        assert!(criterion_medians(&dir, future).unwrap().is_empty(), "a result older than the run is not read");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
