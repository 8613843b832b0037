//! The exact-arithmetic work (term operations, see `model_spec::MAX_WORK`) and time of
//! compiling each model file given, without the bound:
//! `cargo run --release -p model_spec --example work_of -- model_spec/models/*.eom`.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

fn main() {
    for path in std::env::args().skip(1) {
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{path}: {e}");
                continue;
            }
        };
        let start = std::time::Instant::now();
        let (r, work) = model_spec::compile_metered(&path, &text, u64::MAX);
        let verdict = if r.is_ok() { "compiles" } else { "does not compile" };
        println!("{work:>12} term operations {:>9.3} s  {path} ({verdict})", start.elapsed().as_secs_f64());
    }
}
