//! Random models compiled by rustc: 24 fixed-seed models (64 with `EOM_DEEP=1`), the reproductions from
//! the issue and a chain of 120 coordinates, each in both layouts (dense and sparse), are emitted as modules of one
//! scratch crate (`#![deny(warnings)]`), built with cargo, and run. Each module's
//! `assemble` must equal the interpreter's result bit for bit and the symbolic system
//! to 1e-12 of the term scale (more with large trig arguments: `differential::tolerance`), its `assemble_values` must hold exactly the entries of
//! `assemble` at its patterns (and `assemble` zeros everywhere else), and its `Params`
//! API (`from_slice`, `to_array`, `get`, `set`, `validate`) must work by name; beside each
//! kernel, the FMU export's `LAWS` text of an amplitude law on one of its parameters
//! compiles and holds the law bit for bit. This catches what an interpreter cannot:
//! names, types, hygiene and warnings.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use tests::differential::{Values, tolerance};
use tests::interp;
use tests::random_model::{REPRODUCTIONS, chain_model, seeded_model};

/// Number of seeded random models: 24 in the default run, 64 in a deep one
/// (`EOM_DEEP=1`); each is compiled in both layouts.
fn seeded() -> u64 {
    if tests::deep() { 64 } else { 24 }
}

struct Case {
    compiled: model_spec::Compiled,
    kernel: String,
    values: Vec<f64>,
    /// An amplitude law on a drawn parameter and coordinate (the new parameter kind): its
    /// instantaneous law, and the FMU's `LAWS` text of it, compiled with the kernel.
    law: Option<Law>,
}

/// (parameter, coordinate, instantaneous law, the FMU's `LAWS` text).
type Law = (usize, usize, Vec<(f64, f64)>, String);

/// A law of parameter `k mod NP` of the amplitude of coordinate `k mod N`: a table of
/// three points around the drawn value, and the text the FMU export writes for it.
fn law_of(compiled: &model_spec::Compiled, values: &[f64], k: usize) -> Option<Law> {
    let (np, n) = (compiled.model.params.len(), compiled.model.coords.len());
    if np == 0 || n == 0 {
        return None;
    }
    let (i, j) = (k % np, k % n);
    let table = vec![(0.0, values[i]), (1e-3, 1.5 * values[i]), (3e-3, 0.75 * values[i])];
    let (param, coord) = (&compiled.model.params[i].name, &compiled.model.coords[j].name);
    let law =
        analysis::amplitude::AmplitudeLaw::new((i, param), (j, coord), table.clone(), analysis::amplitude::Interpolation::Linear).ok()?;
    let g = law.instantaneous();
    let text = export::fmu::laws_rs(compiled, &[export::c::Law { param, coord, table: &table, instantaneous: &g }]).ok()?;
    Some((i, j, g, text))
}

fn cases() -> Vec<Case> {
    let texts: Vec<String> = (0..seeded())
        .map(seeded_model)
        .chain(REPRODUCTIONS.iter().map(|s| s.to_string()))
        .chain([chain_model(120), chain_model(300)])
        .collect();
    let layouts = [codegen::Layout::Dense, codegen::Layout::Sparse];
    texts
        .iter()
        .enumerate()
        .flat_map(|(k, text)| layouts.map(|layout| (k, text, layout)))
        .map(|(k, text, layout)| {
            let compiled = model_spec::compile("random.eom", text).unwrap_or_else(|r| panic!("model {k} rejected:\n{text}\n{r}"));
            let kernel = codegen::generate_with(&compiled, &format!("random model {k}"), layout).kernel;
            let mut v = Values::new(k as u64);
            let values: Vec<f64> = compiled.model.params.iter().map(|_| v.param()).collect();
            let law = law_of(&compiled, &values, k);
            Case { compiled, kernel, values, law }
        })
        .collect()
}

fn f64_lit(x: f64) -> String {
    format!("f64::from_bits({:#018x})", x.to_bits())
}

/// The scratch crate: one module per case, and a main that prints every entry's bits.
fn write_crate(dir: &Path, cases: &[Case]) {
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        "[package]\nname = \"random_kernels\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n[workspace]\n",
    )
    .unwrap();
    let mut lib = String::from("#![deny(warnings)]\n#![no_std]\n");
    let mut main = String::from(
        "#![deny(warnings)]\nuse random_kernels::*;\n\nfn dump(m: &[f64]) {\n    for v in m {\n        print!(\"{:016x} \", v.to_bits());\n    }\n    println!();\n}\n\n\
         // Kernels of hundreds of coordinates keep megabytes of matrices on the stack, and a\n\
         // debug build gives every block its own: run on a thread with room for them.\n\
         fn main() {\n    \
         std::thread::Builder::new().stack_size(1 << 30).spawn(run).expect(\"a thread\").join().expect(\"the run\");\n}\n\n\
         fn run() {\n",
    );
    for (k, c) in cases.iter().enumerate() {
        std::fs::write(dir.join(format!("src/k{k}.rs")), &c.kernel).unwrap();
        let _ = writeln!(lib, "pub mod k{k};");
        let law_text = c.law.as_ref().map_or("pub const LAWS: &[(usize, usize, &[(f64, f64)])] = &[];\n", |l| l.3.as_str());
        let _ = writeln!(lib, "pub mod laws{k} {{\n{law_text}}}");
        let vals: Vec<String> = c.values.iter().map(|&x| f64_lit(x)).collect();
        let _ = write!(
            main,
            "    {{
        let v: [f64; k{k}::NP] = [{vals}];
        let p = k{k}::Params::from_slice(&v).unwrap();
        assert!(k{k}::Params::from_slice(&v[..v.len().saturating_sub(1)]).is_none() || v.is_empty());
        assert_eq!(p.to_array(), v);
        for (i, name) in k{k}::PARAMS.iter().enumerate() {{
            assert_eq!(p.get(name), Some(v[i]), \"get {{name}}\");
            let mut q = p;
            assert!(q.set(name, 0.5) && q.get(name) == Some(0.5), \"set {{name}}\");
        }}
        assert!(p.get(\"__not_a_parameter\").is_none());
        let mut out = k{k}::Matrices::zeros();
        k{k}::assemble(&p, &mut out);
        let mut vals = k{k}::Values::zeros();
        k{k}::assemble_values(&p, &mut vals);
        let mut seen = k{k}::Matrices::zeros();
        for (s, &(i, j)) in k{k}::M_PATTERN.iter().enumerate() {{ assert_eq!(vals.m[s].to_bits(), out.m[i][j].to_bits()); seen.m[i][j] = 1.0; }}
        for (s, &(i, j)) in k{k}::C_PATTERN.iter().enumerate() {{ assert_eq!(vals.c[s].to_bits(), out.c[i][j].to_bits()); seen.c[i][j] = 1.0; }}
        for (s, &(i, j)) in k{k}::K_PATTERN.iter().enumerate() {{ assert_eq!(vals.k[s].to_bits(), out.k[i][j].to_bits()); seen.k[i][j] = 1.0; }}
        for (s, &(i, j)) in k{k}::B0_PATTERN.iter().enumerate() {{ assert_eq!(vals.b0[s].to_bits(), out.b0[i][j].to_bits()); seen.b0[i][j] = 1.0; }}
        for (s, &(i, j)) in k{k}::B1_PATTERN.iter().enumerate() {{ assert_eq!(vals.b1[s].to_bits(), out.b1[i][j].to_bits()); seen.b1[i][j] = 1.0; }}
        for (a, b) in [(&out.m, &seen.m), (&out.c, &seen.c), (&out.k, &seen.k)] {{
            assert!(a.as_flattened().iter().zip(b.as_flattened()).all(|(x, s)| *s == 1.0 || x.to_bits() == 0), \"an entry outside the pattern\");
        }}
        for (a, b) in [(&out.b0, &seen.b0), (&out.b1, &seen.b1)] {{
            assert!(a.as_flattened().iter().zip(b.as_flattened()).all(|(x, s)| *s == 1.0 || x.to_bits() == 0), \"an entry outside the pattern\");
        }}
        match p.validate() {{
            Ok(()) => println!(\"model {k} valid\"),
            Err(k{k}::ParamError::Violated {{ relation, lhs, rhs }}) => println!(\"model {k} violated {{:016x}} {{:016x}} {{}}\", lhs.to_bits(), rhs.to_bits(), relation.replace(' ', \"\")),
            Err(k{k}::ParamError::MassNotPositiveDefinite {{ coordinate, pivot }}) => println!(\"model {k} mass {{coordinate}} {{:016x}}\", pivot.to_bits()),
            Err(k{k}::ParamError::OutOfDomain {{ derived, .. }}) => println!(\"model {k} domain {{}}\", derived.replace(' ', \"\")),
            Err(k{k}::ParamError::NegativeFriction {{ friction, .. }}) => println!(\"model {k} friction {{}}\", friction.replace(' ', \"\")),
            Err(e) => println!(\"model {k} other {{}}\", e.to_string().replace(' ', \"_\")),
        }}
        dump(out.m.as_flattened());
        dump(out.c.as_flattened());
        dump(out.k.as_flattened());
        dump(out.b0.as_flattened());
        dump(out.b1.as_flattened());
        let (mut f, mut dq, mut du) = ([0.0; k{k}::NF], [[0.0; k{k}::N]; k{k}::NF], [[0.0; k{k}::NU]; k{k}::NF]);
        k{k}::assemble_friction(&p, &mut f, &mut dq, &mut du);
        dump(&f);
        dump(dq.as_flattened());
        dump(du.as_flattened());
        for (param, coord, g) in laws{k}::LAWS {{
            println!(\"law {{param}} {{coord}}\");
            dump(&g.iter().flat_map(|(a, v)| [*a, *v]).collect::<Vec<f64>>());
        }}
    }}
",
            vals = vals.join(", ")
        );
    }
    main.push_str("}\n");
    std::fs::write(dir.join("src/lib.rs"), lib).unwrap();
    std::fs::write(dir.join("src/main.rs"), main).unwrap();
}

/// `validate`'s verdict, judged independently: the first derived parameter outside its
/// domain (a root of a negative, from the run-time values), else the first `require`
/// that does not hold (its two sides evaluated from the exact polynomials), else the
/// first LDLᵀ pivot of M that is not positive (from leading principal minors), else
/// valid. The random values are finite and never zero, so no other error may occur.
fn check_validate(k: usize, c: &Case, verdict: &str) {
    let model = &c.compiled.model;
    let v = &model.symbol_values(&c.values);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let words: Vec<&str> = verdict.split(' ').collect();
    let np = model.params.len();
    if let Some(d) = model.derived.iter().zip(&v[np..]).find(|(_, x)| !x.is_finite()).map(|(d, _)| d) {
        assert_eq!(verdict, format!("domain {}", d.name.replace(' ', "")), "model {k}: `{}` is outside its domain", d.name);
        return;
    }
    if let Some(r) = model.requires.iter().find(|r| !close(r.lhs.eval(v), r.rhs.eval(v))) {
        assert_eq!(words[0], "violated", "model {k}: `{}` does not hold, validate says {verdict}", r.text);
        let (lhs, rhs) =
            (f64::from_bits(u64::from_str_radix(words[1], 16).unwrap()), f64::from_bits(u64::from_str_radix(words[2], 16).unwrap()));
        assert_eq!(words[3], r.text.replace(' ', ""), "model {k}: the first violated relation");
        let tol = |p: &model_spec::Poly| 1e-12 * p.eval_abs(v);
        assert!(
            (lhs - r.lhs.eval(v)).abs() <= tol(&r.lhs) && (rhs - r.rhs.eval(v)).abs() <= tol(&r.rhs),
            "model {k}: {verdict} vs {} {}",
            r.lhs.eval(v),
            r.rhs.eval(v)
        );
        return;
    }
    let negative = model.frictions().zip(model.friction_labels()).find(|(e, _)| e.coef.as_constant().is_none() && e.coef.eval(v) < 0.0);
    if let Some((_, label)) = negative {
        assert_eq!(verdict, format!("friction {}", label.replace(' ', "")), "model {k}: the friction on `{label}` is negative");
        return;
    }
    let n = model.coords.len();
    let m = nalgebra::DMatrix::from_row_slice(n, n, &c.compiled.system.m.eval(v));
    let minor = |j: usize| if j == 0 { 1.0 } else { m.view((0, 0), (j, j)).determinant() };
    // A NaN pivot fails too: `positive` is false for it.
    let positive = |j: usize| minor(j + 1) / minor(j) > 1e-9 * m[(j, j)].abs();
    let failing = (0..n).find(|&j| !positive(j));
    match failing {
        Some(j) => {
            assert_eq!(words[0], "mass", "model {k}: M fails at `{}`, validate says {verdict}", model.coords[j].name);
            assert_eq!(words[1], model.coords[j].name, "model {k}: the coordinate where LDLᵀ fails");
        }
        None => assert_eq!(verdict, "valid", "model {k}"),
    }
}

/// The `eom` tool's run-time model reaches the compiled kernel's verdict on the same
/// values, naming the same relation or coordinate: on random models with hostile names,
/// not only on the bundled ones.
fn run_time_agrees(k: usize, c: &Case, verdict: &str) {
    use analysis::Parametric;
    let rt = runtime::Runtime::from_compiled(c.compiled.clone());
    let got = rt.validate(&c.values);
    let words: Vec<&str> = verdict.split(' ').collect();
    match (words[0], &got) {
        ("valid", Ok(())) => {}
        ("violated", Err(e)) if e.starts_with("relation `") && e.contains("does not hold") => {
            let relation = e.split('`').nth(1).unwrap_or_default();
            assert_eq!(relation.replace(' ', ""), words[3], "model {k}: the first violated relation");
        }
        ("mass", Err(e)) => {
            assert!(e.contains(&format!("pivot at `{}`", words[1])), "model {k}: kernel says {verdict}, run time {e}");
        }
        ("friction", Err(e)) => {
            let label = e.split('`').nth(1).unwrap_or_default();
            assert_eq!(label.replace(' ', ""), words[1], "model {k}: the first negative friction");
        }
        ("domain", Err(e)) => {
            let name = e.split('`').nth(1).unwrap_or_default();
            assert_eq!(name.replace(' ', ""), words[1], "model {k}: the first derived parameter outside its domain");
        }
        _ => panic!("model {k}: the compiled kernel says {verdict}, the run-time model {got:?}"),
    }
}

fn parse_bits(line: &str) -> Vec<f64> {
    line.split_whitespace().map(|h| f64::from_bits(u64::from_str_radix(h, 16).unwrap())).collect()
}

#[test]
fn random_kernels_compile_without_warnings_and_compute_their_equations() {
    let root = xtask::workspace_root();
    let dir = root.join("target/nested/random_kernels");
    let _ = std::fs::remove_dir_all(dir.join("src"));
    let cases = cases();
    write_crate(&dir, &cases);
    let out = Command::new(env!("CARGO"))
        .current_dir(&dir)
        .args(["run", "--offline", "--quiet", "--target-dir"])
        .arg(root.join("target/nested"))
        .env("CARGO_TERM_COLOR", "never")
        .output()
        .expect("cargo runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the scratch crate of random kernels failed:\n{stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut lines = stdout.lines();
    let mut verdicts = std::collections::BTreeSet::new();
    for (k, c) in cases.iter().enumerate() {
        let head = lines.next().unwrap_or_default();
        assert!(head.starts_with(&format!("model {k} ")), "output out of step at model {k}: {head}");
        let verdict = &head[format!("model {k} ").len()..];
        check_validate(k, c, verdict);
        run_time_agrees(k, c, verdict);
        verdicts.insert(verdict.split(' ').next().unwrap_or_default().to_string());
        let compiled: [Vec<f64>; 5] = std::array::from_fn(|_| parse_bits(lines.next().unwrap_or_default()));
        let model = &c.compiled.model;
        let lookup = |n: &str| model.param_index(n).map(|i| c.values[i]);
        let symbols = model.symbol_values(&c.values);
        let interpreted = interp::assemble(&c.kernel, &lookup).unwrap_or_else(|e| panic!("model {k}: {e}"));
        let tol = tolerance(&c.compiled, &symbols);
        for (w, (got, sym)) in compiled
            .iter()
            .zip([&c.compiled.system.m, &c.compiled.system.c, &c.compiled.system.k, &c.compiled.system.b0, &c.compiled.system.b1])
            .enumerate()
        {
            assert_eq!(got.len(), sym.rows() * sym.cols(), "model {k} {}", interp::FIELDS[w]);
            for (e, &g) in got.iter().enumerate() {
                let i = interpreted.matrices[w][e];
                assert!(g.to_bits() == i.to_bits(), "model {k} {}[{e}]: rustc {g}, interpreter {i}", interp::FIELDS[w]);
                let p = sym.get(e / sym.cols(), e % sym.cols());
                let (want, scale) = (p.eval(&symbols), p.eval_abs(&symbols));
                // Outside a derived parameter's domain the entries are NaN on both sides.
                let domain = verdict.starts_with("domain");
                assert!(domain || (g - want).abs() <= tol * scale, "model {k} {}[{e}] = {g}, symbolic {want}", interp::FIELDS[w]);
            }
        }
        let frictions: [Vec<f64>; 3] = std::array::from_fn(|_| parse_bits(lines.next().unwrap_or_default()));
        let want = interp::friction(&c.kernel, &lookup).unwrap_or_else(|e| panic!("model {k}: {e}"));
        for (w, (got, interpreted)) in frictions.iter().zip([&want.f, &want.dq, &want.du]).enumerate() {
            assert_eq!(got.len(), interpreted.len(), "model {k} friction array {w}");
            for (e, (g, i)) in got.iter().zip(interpreted).enumerate() {
                assert!(g.to_bits() == i.to_bits(), "model {k} friction array {w}[{e}]: rustc {g}, interpreter {i}");
            }
        }
        if let Some((i, j, g, _)) = &c.law {
            // The FMU's law, compiled: the parameter, the coordinate and every pair bit for bit.
            assert_eq!(lines.next().unwrap_or_default(), format!("law {i} {j}"), "model {k}: the law's indices");
            let want: Vec<f64> = g.iter().flat_map(|(a, v)| [*a, *v]).collect();
            let got = parse_bits(lines.next().unwrap_or_default());
            assert!(
                got.len() == want.len() && got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
                "model {k}: the law's pairs"
            );
        }
        for (e, el) in model.frictions().enumerate() {
            let (want, scale) = (el.coef.eval(&symbols), el.coef.eval_abs(&symbols));
            assert!(
                verdict.starts_with("domain") || (frictions[0][e] - want).abs() <= tol * scale,
                "model {k} friction {e}: {} vs {want}",
                frictions[0][e]
            );
        }
    }
    // The random values exercise every verdict: valid, a violated relation, an indefinite
    // M, a derived parameter outside its domain; the deep run's 64 seeds also a negative
    // friction (the default 24 draw none).
    let mut want = vec!["domain", "mass", "valid", "violated"];
    if tests::deep() {
        want.insert(1, "friction");
    }
    assert_eq!(verdicts.into_iter().collect::<Vec<_>>(), want);
}
