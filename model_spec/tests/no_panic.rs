//! The front end never panics: arbitrary text, token soup and mutated valid models
//! all come back as Ok or as located diagnostics that render.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;

const MODELS: &[&str] = &[
    include_str!("../models/two_mass_chain.eom"),
    include_str!("../models/single_truck_lateral.eom"),
    include_str!("../models/freight_car_13dof.eom"),
    include_str!("../models/freight_car_13dof_creep.eom"),
    include_str!("../models/wheelset_creep.eom"),
    include_str!("../models/rigid_truck_creep.eom"),
    include_str!("models/language_tour.eom"),
    include_str!("models/friction_tour.eom"),
];

/// What mutations insert: every keyword of the language (so a new one is mutated as soon
/// as it exists), and the other words, units, names and numbers below.
static TOKENS: std::sync::LazyLock<Vec<&'static str>> = std::sync::LazyLock::new(|| {
    let mut t: Vec<&'static str> = model_spec::DSL_KEYWORDS.to_vec();
    t.extend(OTHER_TOKENS.iter().filter(|w| !model_spec::DSL_KEYWORDS.contains(w)));
    t
});

const OTHER_TOKENS: &[&str] = &[
    "moves",
    "model",
    "param",
    "coord",
    "input",
    "let",
    "mass",
    "spring",
    "damper",
    "force",
    "along",
    "on",
    "require",
    "der",
    "body",
    "point",
    "between",
    "ground",
    "free",
    "inertia",
    "potential",
    "sin",
    "cos",
    "component",
    "use",
    "$",
    "m",
    "kg",
    "N",
    "s",
    "rad",
    "J",
    "W",
    "Pa",
    "x",
    "y",
    "k",
    "m1",
    "fn",
    "type",
    "1",
    "0",
    "2.5",
    "1e-3",
    "1e40",
    "99999999999999999999999999999999999999999",
    "+",
    "-",
    "*",
    "/",
    "^",
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    ";",
    ":",
    ",",
    "=",
    "==",
    "#",
    "!",
    "///",
    "//",
    "\n",
    "\"",
    "'",
    "r#x",
    "_",
    "é",
    "\u{0}",
    "/*",
    "*/",
    "2u8",
    "^-1",
    "0x1F",
];

/// Compiles and renders; checks every span lies inside the text.
fn exercise(src: &str) {
    match model_spec::compile("fuzz.eom", src) {
        Ok(c) => {
            let _ = c.warnings.render_plain();
        }
        Err(r) => {
            assert!(r.has_errors(), "an Err report must hold an error");
            assert!(!r.diagnostics.iter().any(|d| d.message.starts_with("internal error")), "the parser panicked on {src:?}");
            for d in &r.diagnostics {
                assert!(d.span.lo <= d.span.hi && d.span.hi <= src.len(), "span {:?} outside a text of {} bytes", d.span, src.len());
                assert!(src.is_char_boundary(d.span.lo) && src.is_char_boundary(d.span.hi), "span {:?} splits a character", d.span);
            }
            let text = r.render_plain();
            assert!(text.contains("fuzz.eom"), "{text}");
        }
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    Replace { at: usize, token: usize },
    SwapLines { a: usize, b: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1usize..12).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Insert { at, token }),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(at, token)| Mutation::Replace { at, token }),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines { a, b }),
    ]
}

fn apply(src: &str, m: &Mutation) -> String {
    let bounds: Vec<usize> = src.char_indices().map(|(i, _)| i).chain([src.len()]).collect();
    let pick = |at: usize| bounds[at % bounds.len()];
    match *m {
        Mutation::Delete { at, len } => {
            let a = pick(at);
            let b = bounds.iter().copied().find(|&i| i >= a + len).unwrap_or(src.len());
            format!("{}{}", &src[..a], &src[b..])
        }
        Mutation::Insert { at, token } => {
            let a = pick(at);
            format!("{} {} {}", &src[..a], TOKENS[token], &src[a..])
        }
        Mutation::Replace { at, token } => {
            // Replace the word around a position.
            let a = pick(at);
            let start = src[..a].rfind(|c: char| c.is_whitespace()).map_or(0, |i| i + 1);
            let end = src[a..].find(|c: char| c.is_whitespace()).map_or(src.len(), |i| a + i);
            format!("{}{}{}", &src[..start], TOKENS[token], &src[end..])
        }
        Mutation::SwapLines { a, b } => {
            let mut lines: Vec<&str> = src.lines().collect();
            let n = lines.len().max(1);
            lines.swap(a % n, b % n);
            lines.join("\n")
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_strings(s in any::<String>()) {
        exercise(&s);
    }

    #[test]
    fn dsl_alphabet_strings(s in "[a-z_A-Z0-9 {}();:*/^+\\-=,.#!\\[\\]\"'\n]{0,200}") {
        exercise(&s);
    }

    #[test]
    fn token_soup(tokens in proptest::collection::vec(0..TOKENS.len(), 0..80)) {
        let s: Vec<&str> = tokens.iter().map(|&t| TOKENS[t]).collect();
        exercise(&s.join(" "));
        exercise(&format!("model m {{ {} }}", s.join(" ")));
    }

    #[test]
    fn mutated_valid_models(which in 0..MODELS.len(), ms in proptest::collection::vec(mutation(), 1..5)) {
        let src = ms.iter().fold(MODELS[which].to_string(), |s, m| apply(&s, m));
        exercise(&src);
    }
}

#[test]
fn pathological_inputs() {
    exercise(&"(".repeat(10_000));
    exercise(&format!("model m {{ param a: kg; coord x: m; mass {}a{} on x; }}", "(".repeat(5_000), ")".repeat(5_000)));
    exercise(&format!("model m {{ param a: kg; coord x: m; mass {}a on x; }}", "-".repeat(5_000)));
    exercise("model m { param a: kg; param b: kg; coord x: m; mass (a + b)^1000 / a^999 on x; }");
    exercise("model m { param a: kg; coord x: m; mass a*1e37*1e37 on x; }");
    exercise("model m { param a: m^2147483647; param b: m^2; coord x: m; mass a*b on x; }");
    exercise("model m { param a: kg; coord x: m; mass a on x; mass a on x^2; spring a^-1 on x; }");
    exercise("\u{feff}model m { }");
    exercise("#!shebang\nmodel m {}");
}

/// Inputs that once overflowed the stack, took minutes or rendered gigabytes.
#[test]
fn deep_long_and_error_laden_inputs_stay_bounded() {
    // 20,000 nested parentheses: refused by the delimiter pre-scan, located.
    let deep = format!("model m {{ param a: kg; coord x: m; mass {}a{} on x; }}", "(".repeat(20_000), ")".repeat(20_000));
    let r = model_spec::compile("deep.eom", &deep).unwrap_err();
    assert!(r.errors().next().unwrap().message.contains("nested more than"), "{r}");
    // A 10,000-term sum is one shallow chain.
    let terms = vec!["a"; 10_000].join(" + ");
    let c = model_spec::compile("sum.eom", &format!("model m {{ param a: kg; coord x: m; mass {terms} on x; }}")).unwrap();
    assert_eq!(c.system.m.get(0, 0).display(&c.model.param_names()).to_string(), "10000*a");
    // 20,000 errors on one line: the report shows the first 50 in windows of the line.
    let errors = format!("model m {{ param a: kg; coord x: m; mass a on x; {}}}", "x; ".repeat(20_000));
    let r = model_spec::compile("errors.eom", &errors).unwrap_err();
    let text = r.render_plain();
    assert!(text.len() < 100_000, "{} bytes rendered", text.len());
    assert!(text.contains("errors.eom:1:49"), "true column of the first error:\n{}", &text[..2000]);
    assert!(text.contains("more errors and 0 more warnings are not shown"), "{}", &text[text.len() - 300..]);
    // A "did you mean" over very long names, and 100-character names (refused, located).
    let long = "a".repeat(60);
    let src = format!("model m {{ param {long}1: kg; param {long}2: kg; coord x: m; mass {long}3 on x; }}");
    let r = model_spec::compile("long.eom", &src).unwrap_err();
    assert!(r.render_plain().contains(&format!("did you mean `{long}1`")), "{r}");
    let r = model_spec::compile("long.eom", &format!("model m {{ param {}: kg; }}", "b".repeat(100_000))).unwrap_err();
    assert!(r.errors().next().unwrap().message.contains("100000 characters"), "{r}");
}

/// Reading stops at the limit: a device that never ends is refused, a file of exactly the
/// limit is read, one byte more is refused, a directory and bad UTF-8 are named.
#[test]
fn bounded_reads_stop_at_the_limit() {
    let dir = std::env::temp_dir().join(format!("eom-bounded-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let at = dir.join("at.eom");
    std::fs::write(&at, "x".repeat(1024)).unwrap();
    assert_eq!(model_spec::read_text_bounded(&at, 1024).map(|t| t.len()), Ok(1024));
    assert!(model_spec::read_text_bounded(&at, 1023).unwrap_err().contains("larger than"));
    if std::path::Path::new("/dev/zero").exists() {
        assert!(model_spec::read_text_bounded(std::path::Path::new("/dev/zero"), 1 << 20).unwrap_err().contains("larger than"));
    }
    let bad = dir.join("bad.eom");
    std::fs::write(&bad, [b'a', 0xff, b'b']).unwrap();
    assert!(model_spec::read_text_bounded(&bad, 1024).unwrap_err().contains("byte 1"));
    assert!(model_spec::read_text_bounded(&dir, 1024).is_err());
}

/// Exact arithmetic is bounded by its work, not only by its result's size: 1,000 unused
/// `let`s each squaring a 511-term polynomial took 52 s (2.6e8 term operations); now the
/// compile stops at `MAX_WORK` with an error located at the `let` that passed it.
#[test]
fn exact_arithmetic_work_is_bounded_and_located() {
    let terms: Vec<String> = (0..23).flat_map(|i| (0..23).map(move |j| format!("a^{i}*b^{j}"))).take(511).collect();
    let mut text = format!(
        "model work {{\n    param a: 1; param b: 1; param k: N/m; param m: kg;\n    coord x: m;\n    let p = {};\n",
        terms.join(" + ")
    );
    for i in 0..1000 {
        text.push_str(&format!("    let q{i} = p * p + {i};\n"));
    }
    text.push_str("    mass m on x;\n    spring k on x;\n}\n");
    let (r, work) = model_spec::compile_metered("work.eom", &text, model_spec::MAX_WORK);
    assert!(work <= model_spec::MAX_WORK, "{work} term operations");
    let e = r.map(|_| ()).expect_err("refused").render_plain();
    assert!(e.contains("bound on exact arithmetic work") && e.contains("introduce a parameter"), "{e}");
    // Located at a `let` of the product (line 5 is q0's): the 19th square passes 5e6.
    let line = e
        .lines()
        .find_map(|l| l.trim().strip_prefix("┌─ work.eom:"))
        .and_then(|l| l.split(':').next())
        .and_then(|n| n.parse::<usize>().ok());
    assert!(line.is_some_and(|l| (5..1005).contains(&l)), "{e}");
    assert!(model_spec::check("work.eom", &text).is_err(), "check is bounded too");
}
