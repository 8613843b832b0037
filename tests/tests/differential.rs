//! Differential testing of the generator on random valid models: each goes through the
//! whole pipeline and its emitted kernel text, interpreted, must equal the symbolic
//! system; the listing must read back to the same equations; and the equations must
//! satisfy Lagrange's equations from the element-wise energies.
//!
//! 256 models by default; a long run: `PROPTEST_CASES=10000 cargo test --release -p
//! eom_tests --test differential` (docs/VERIFICATION.md records the runs).

use eom_tests::differential;
use eom_tests::random_model::{Choices, choices, random_model};
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
}

/// Compiles `text` (it must compile) and runs every check on it.
fn check_text(text: &str, seed: u64) -> Result<(), String> {
    let c = model_spec::compile("random.eom", text).map_err(|r| format!("a valid model was rejected:\n{text}\n{r}"))?;
    differential::check(&c, seed).map_err(|e| format!("{e}\n--- model ---\n{text}"))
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
    for (k, text) in eom_tests::random_model::REPRODUCTIONS.iter().enumerate() {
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
