//! Differential testing of the generator on random valid models: each goes through the
//! whole pipeline and its emitted kernel text, interpreted, must equal the symbolic
//! system; the listing must read back to the same equations; and the equations must
//! satisfy Lagrange's equations from the element-wise energies. On each, an amplitude
//! law (the parameter kind of issue 25) on a drawn parameter round-trips through a
//! parameter file written with the model's own names.
//!
//! 256 models by default, 1024 with `EOM_DEEP=1` (as `.ci/run` runs it); a long run:
//! `PROPTEST_CASES=10000 cargo test --release -p tests --test differential`
//! (docs/VERIFICATION.md records the runs).

use proptest::prelude::*;
use tests::differential;
use tests::random_model::{Choices, choices, random_model};

/// 256 random models by default, 1024 in a deep run (`EOM_DEEP=1`), or `PROPTEST_CASES`.
fn cases() -> u32 {
    let default = if tests::deep() { 1024 } else { 256 };
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Compiles `text` (it must compile) and runs every check on it.
fn check_text(text: &str, seed: u64) -> Result<(), String> {
    let c = model_spec::compile("random.eom", text).map_err(|r| format!("a valid model was rejected:\n{text}\n{r}"))?;
    differential::check(&c, seed).map_err(|e| format!("{e}\n--- model ---\n{text}"))?;
    amplitude_law_round_trips(c, seed).map_err(|e| format!("amplitude law: {e}\n--- model ---\n{text}"))
}

/// The new parameter kind on every random model: one parameter (drawn) given as a table
/// of the amplitude of one coordinate (drawn) in a parameter file written with the
/// model's own names reads back exactly (every pair bit for bit, the value at rest, the
/// other values), and its instantaneous law's describing function is the table at every
/// table amplitude.
fn amplitude_law_round_trips(c: model_spec::Compiled, seed: u64) -> Result<(), String> {
    let (params, coords) = (c.model.params.clone(), c.model.coords.clone());
    if params.is_empty() || coords.is_empty() || runtime::dim(&coords[0].unit).is_none() {
        return Ok(());
    }
    let mut v = differential::Values::new(seed ^ 0x1a3);
    let values: Vec<f64> = params.iter().map(|_| v.param()).collect();
    let (i, k) = ((v.unit() * params.len() as f64) as usize, (v.unit() * coords.len() as f64) as usize);
    if runtime::dim(&coords[k].unit).is_none() {
        return Ok(());
    }
    let mut a = if v.unit() < 0.5 { 0.0 } else { 1e-3 * v.unit() };
    let table: Vec<(f64, f64)> = (0..2 + (v.unit() * 5.0) as usize)
        .map(|_| {
            let point = (a, values[i] * (0.5 + 1.5 * v.unit()));
            a += 1e-3 * (0.1 + v.unit());
            point
        })
        .collect();
    let mut file = String::new();
    for (j, p) in params.iter().enumerate().filter(|(j, _)| *j != i) {
        file.push_str(&format!("{} = {:?}\n", p.name, values[j]));
    }
    let pairs: Vec<String> = table.iter().map(|(a, x)| format!("[{a:?}, {x:?}]")).collect();
    file.push_str(&format!(
        "\n[{}]\nof = \"{}\"\nunit = \"{}\"\ninterpolation = \"linear\"\ntable = [{}]\n",
        params[i].name,
        coords[k].name,
        coords[k].unit,
        pairs.join(", ")
    ));
    let rt = runtime::Runtime::from_compiled(c);
    let read = runtime::params::read(&rt, &file, "random.toml").map_err(|e| format!("{e}\n--- file ---\n{file}"))?;
    let [law] = &read.laws[..] else { return Err(format!("{} laws read back\n{file}", read.laws.len())) };
    if law.param != i || law.coord != k || law.points != table {
        return Err(format!("read back as {law:?}\n{file}"));
    }
    let expected: Vec<f64> = (0..params.len()).map(|j| if j == i { table[0].1 } else { values[j] }).collect();
    if read.values != expected {
        return Err(format!("values {:?}, expected {expected:?}", read.values));
    }
    let g = law.instantaneous();
    let (knots, gv): (Vec<f64>, Vec<f64>) = g.iter().copied().unzip();
    let scale = table.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    for &(a, x) in &table {
        let df = analysis::amplitude::describing(&knots, &gv, a);
        if (df - x).abs() > 1e-9 * scale {
            return Err(format!("the instantaneous law's describing function at {a} is {df}, the table {x}"));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn random_models_yield_kernels_equal_to_their_equations(ch in choices(), seed in any::<u64>()) {
        let text = random_model(&mut Choices::new(&ch));
        if let Err(e) = check_text(&text, seed) {
            prop_assert!(false, "{}", e);
        }
    }
}

/// The reproductions of the bugs this suite was built for, each a regression test.
#[test]
fn reported_reproductions() {
    for (k, text) in tests::random_model::REPRODUCTIONS.iter().enumerate() {
        check_text(text, k as u64).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// An upright pendulum chain on a cart (x + Σ lᵢθᵢ), the case that came out 70–170 % wrong.
#[test]
fn upright_pendulum_chains() {
    for n in 1..=5 {
        let mut s = String::from("model chain { param mc: kg; param g: m/s^2; coord x: m; input F: N; mass mc on x; force F along x;\n");
        for i in 1..=n {
            s.push_str(&format!("param m{i}: kg; param l{i}: m; coord th{i}: rad;\n"));
            let arm: Vec<String> = (1..=i).map(|k| format!("l{k}*th{k}")).collect();
            s.push_str(&format!("mass m{i} on x + {};\n", arm.join(" + ")));
            for k in 1..=i {
                s.push_str(&format!("spring -m{i}*g*l{k} on th{k};\n"));
            }
        }
        s.push('}');
        check_text(&s, n).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// Entries and relations of thousands of terms stay shallow: the kernel, syn, prettyplease
/// and the interpreter all run on a test thread's 2 MiB stack.
#[test]
fn entries_of_thousands_of_terms() {
    // (a + … + h)^7 expands to 3,432 terms with many equal coefficients.
    let big = "model big { param m: kg; param k: N/m; param a: 1; param b: 1; param c: 1; param d: 1; param e: 1; param f: 1;
        param g: 1; param h: 1; param l1: m; param l2: m; coord x: m; coord y: m; mass m on x; mass m on y;
        spring k*(a + b + c + d + e + f + g + h)^7 on x - y; require (l1 + l2)^7 == (l1 + l2)^6*l1 + (l1 + l2)^6*l2 + l1^7 - l1^7; }";
    let c = model_spec::compile("big.eom", big).unwrap_or_else(|r| panic!("{r}"));
    assert_eq!(c.system.k.get(0, 1).len(), 3432);
    differential::check(&c, 3).unwrap();
    // 3,000 parameters summed in one coefficient.
    let decls: String = (0..3000).map(|i| format!("param p{i}: kg; ")).collect();
    let sum: Vec<String> = (0..3000).map(|i| format!("p{i}")).collect();
    let wide = format!("model wide {{ {decls} coord x: m; mass {} on x; }}", sum.join(" + "));
    check_text(&wide, 4).unwrap();
}

/// Chains of hundreds of coordinates, the sparse layout's default, through every check
/// in both layouts.
#[test]
fn chains_of_hundreds_of_coordinates() {
    for n in [65, 300] {
        let text = tests::random_model::chain_model(n);
        let c = model_spec::compile("chain.eom", &text).unwrap_or_else(|r| panic!("{r}"));
        assert_eq!(codegen::Layout::for_model(&c), codegen::Layout::Sparse);
        // The 300-chain's `assemble_values` is long enough to be split into parts, which the
        // interpreter then runs part by part.
        let parts = codegen::generate(&c, "chain.eom").kernel.matches("\nfn assemble_values_part_").count();
        assert_eq!(parts > 1, n == 300, "chain of {n}: {parts} parts");
        differential::check(&c, n as u64).unwrap_or_else(|e| panic!("chain of {n}: {e}"));
    }
}

/// The language tour (every construct in one model: bodies, points, links, components,
/// sines and potentials) through the same checks.
#[test]
fn the_language_tour_passes_every_check() {
    let text = include_str!("../../model_spec/tests/models/language_tour.eom");
    for seed in 0..4 {
        check_text(text, seed).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// Every form of friction (on a let, against a support, on an angle, a derived magnitude,
/// in a component) through the same checks: kernel, listing and friction power.
#[test]
fn the_friction_tour_passes_every_check() {
    let text = include_str!("../../model_spec/tests/models/friction_tour.eom");
    for seed in 0..4 {
        check_text(text, seed).unwrap_or_else(|e| panic!("{e}"));
    }
}
