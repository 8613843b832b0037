//! How generation and compilation scale with the model: for each size N, a chain of N
//! masses (`tests::random_model::chain_model`) is generated (best of three runs) and
//! its kernel compiled by rustc as a library, unoptimised and with `-O`, measuring wall
//! time and rustc's peak resident memory (VmHWM, polled from /proc: Linux only).
//!
//! `cargo run --release -p tests --example scale -- 13 200 1000 2000`

use std::process::Command;
use std::time::{Duration, Instant};

fn main() {
    let sizes: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() { vec![200] } else { sizes };
    let dir = std::env::temp_dir().join(format!("eom_scale_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    println!("| coordinates | non-zeros | layout | generate | kernel | rustc (debug) | rustc -O |");
    println!("|---:|---:|---|---:|---:|---:|---:|");
    for n in sizes {
        let text = tests::random_model::chain_model(n);
        let (generated, gen_time) = best_of_three(|| {
            let c = model_spec::compile("chain.eom", &text).expect("the chain compiles");
            let layout = codegen::Layout::for_model(&c);
            (codegen::generate(&c, "chain.eom"), layout)
        });
        let (g, layout) = generated;
        let file = dir.join(format!("chain{n}.rs"));
        std::fs::write(&file, &g.kernel).expect("the kernel is written");
        let debug = rustc(&file, &dir, false);
        let opt = rustc(&file, &dir, true);
        println!(
            "| {n} | {} | {layout:?} | {:.1} ms | {} KB | {} | {} |",
            g.stats.nonzeros.iter().sum::<usize>(),
            gen_time.as_secs_f64() * 1e3,
            g.kernel.len() / 1024,
            debug,
            opt
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn best_of_three<T>(mut f: impl FnMut() -> T) -> (T, Duration) {
    let mut best = (None, Duration::MAX);
    for _ in 0..3 {
        let t = Instant::now();
        let v = f();
        let e = t.elapsed();
        if e < best.1 {
            best = (Some(v), e);
        }
    }
    (best.0.expect("three runs"), best.1)
}

/// Compiles `file` as a library; "time s, peak MB" or why it failed.
fn rustc(file: &std::path::Path, dir: &std::path::Path, optimise: bool) -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let mut cmd = Command::new(rustc);
    cmd.args(["--edition", "2024", "--crate-type", "lib", "--out-dir"]).arg(dir).arg(file);
    if optimise {
        cmd.arg("-O");
    }
    let t = Instant::now();
    let Ok(mut child) = cmd.spawn() else { return "rustc did not start".into() };
    let mut peak_kb = 0u64;
    let status = loop {
        peak_kb = peak_kb.max(vm_hwm_kb(child.id()).unwrap_or(0));
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return format!("rustc: {e}"),
        }
    };
    if !status.success() {
        return format!("failed ({status})");
    }
    format!("{:.1} s, {} MB", t.elapsed().as_secs_f64(), peak_kb / 1024)
}

/// The peak resident set of a running process, from /proc/<pid>/status.
fn vm_hwm_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
