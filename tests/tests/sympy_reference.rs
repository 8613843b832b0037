//! A reference no one here wrote: SymPy mechanics. `tests/sympy/derive_fixtures.py`
//! lets SymPy build and linearise its own models (sympy.physics.mechanics.models and
//! examples from SymPy's mechanics tests) and writes their matrices at fixed parameter
//! values as JSON; `.ci/run` re-derives them with a pinned SymPy and fails if they
//! differ. Here each hand-linearised `.eom` model of `tests/sympy/models/` goes through
//! the whole pipeline — compile, generate, interpret the emitted kernel — and must equal
//! SymPy's matrices to 1e-12, matched by coordinate and input names.

use serde_json::Value;
use std::path::Path;

fn dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sympy")
}

fn matrix(v: &Value, key: &str) -> Vec<Vec<f64>> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("fixture lacks {key}"))
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
        .collect()
}

fn names(v: &Value, key: &str) -> Vec<String> {
    v[key].as_array().unwrap().iter().map(|x| x.as_str().unwrap().to_string()).collect()
}

fn read_fixture(fixture: &Path) -> Result<Value, String> {
    serde_json::from_str(&std::fs::read_to_string(fixture).map_err(|e| e.to_string())?).map_err(|e| e.to_string())
}

/// Compares the fixture with the model of the same name in tests/sympy/models.
fn compare(fixture: &Path) -> Result<(), String> {
    let v = read_fixture(fixture)?;
    let name = v["model"].as_str().ok_or("no model name")?;
    let text = std::fs::read_to_string(dir().join("models").join(format!("{name}.eom"))).map_err(|e| format!("{name}: {e}"))?;
    compare_text(&text, &v)
}

/// Compares a model text, through the whole pipeline, with a fixture.
fn compare_text(text: &str, v: &Value) -> Result<(), String> {
    let name = v["model"].as_str().ok_or("no model name")?;
    let c = model_spec::compile(&format!("{name}.eom"), text).map_err(|r| r.to_string())?;
    let model = &c.model;
    let params = v["params"].as_object().ok_or("no params")?;
    if params.len() != model.params.len() {
        return Err(format!("{name}: the fixture has {} parameters, the model {}", params.len(), model.params.len()));
    }
    let value = |n: &str| params.get(n).and_then(Value::as_f64);
    let kernel = codegen::generate(&c, &format!("tests/sympy/models/{name}.eom")).kernel;
    let a = tests::interp::assemble(&kernel, &value)?;
    let (coords, inputs) = (names(v, "coordinates"), names(v, "inputs"));
    let row = |i: usize| model.coord_index(&coords[i]).ok_or_else(|| format!("{name}: no coordinate {}", coords[i]));
    let col_input = |j: usize| model.input_index(&inputs[j]).ok_or_else(|| format!("{name}: no input {}", inputs[j]));
    if coords.len() != model.coords.len() || inputs.len() != model.inputs.len() {
        return Err(format!("{name}: coordinates or inputs differ in number"));
    }
    let (n, nu) = (model.coords.len(), model.inputs.len());
    for (k, key) in ["M", "C", "K", "B0", "B1"].iter().enumerate() {
        let want = matrix(v, key);
        let scale = want.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs())).max(1.0);
        for (i, r) in want.iter().enumerate() {
            for (j, &w) in r.iter().enumerate() {
                let (ii, jj) = (row(i)?, if k < 3 { row(j)? } else { col_input(j)? });
                let got = a.matrices[k][ii * if k < 3 { n } else { nu } + jj];
                if (got - w).abs() > 1e-12 * scale {
                    return Err(format!(
                        "{name}: {key}[{}, {}] = {got}, SymPy {w}",
                        coords[i],
                        if k < 3 { &coords[j] } else { &inputs[j] }
                    ));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn hand_linearised_models_equal_sympy_mechanics() {
    let mut fixtures: Vec<_> = std::fs::read_dir(dir().join("fixtures")).unwrap().filter_map(Result::ok).map(|e| e.path()).collect();
    fixtures.sort();
    assert!(fixtures.len() >= 17, "the SymPy corpus is missing: {fixtures:?}");
    let failures: Vec<String> = fixtures.iter().filter_map(|f| compare(f).err()).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Every model has its fixture.
    for m in std::fs::read_dir(dir().join("models")).unwrap().filter_map(Result::ok) {
        let stem = m.path().file_stem().unwrap().to_string_lossy().into_owned();
        assert!(dir().join("fixtures").join(format!("{stem}.json")).exists(), "model {stem} has no SymPy fixture");
    }
}

/// Automatic linearisation against SymPy: the pendulums of `tests/sympy/nonlinear/` are
/// written with sines, cosines and gravity potentials (no hand linearisation); the
/// generator expands them about q = 0 and each must equal SymPy's `linearize` of the same
/// system, the fixture of the same name.
#[test]
fn nonlinear_models_linearised_by_the_generator_equal_sympy() {
    let mut models: Vec<_> = std::fs::read_dir(dir().join("nonlinear")).unwrap().filter_map(Result::ok).map(|e| e.path()).collect();
    models.sort();
    assert!(models.len() >= 12, "the nonlinear corpus is missing: {models:?}");
    let failures: Vec<String> = models
        .iter()
        .filter_map(|m| {
            let stem = m.file_stem().unwrap().to_string_lossy().into_owned();
            let v = match read_fixture(&dir().join("fixtures").join(format!("{stem}.json"))) {
                Ok(v) => v,
                Err(e) => return Some(format!("{stem}: no SymPy fixture ({e})")),
            };
            let text = std::fs::read_to_string(m).map_err(|e| e.to_string());
            text.and_then(|t| compare_text(&t, &v)).err()
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Not vacuous: gravity with the wrong sign (upright written as hanging) is caught.
    let v = read_fixture(&dir().join("fixtures/pendulum_on_cart_upright_1.json")).unwrap();
    let text = std::fs::read_to_string(dir().join("nonlinear/pendulum_on_cart_upright_1.eom")).unwrap();
    let wrong = text.replace("potential m1*g*(l0*cos(q1));", "potential -m1*g*(l0*cos(q1));");
    assert_ne!(text, wrong);
    assert!(compare_text(&wrong, &v).unwrap_err().contains("K[q1, q1]"));
}

/// The comparison is not vacuous: a one-token change to a model (a sign) is caught.
#[test]
fn a_wrong_sign_is_caught() {
    let v = read_fixture(&dir().join("fixtures/pendulum_on_cart_upright_2.json")).unwrap();
    let model = std::fs::read_to_string(dir().join("models/pendulum_on_cart_upright_2.eom")).unwrap();
    assert_eq!(compare_text(&model, &v), Ok(()));
    let wrong = model.replace("mass m2 on q0 - l0*q1 - l1*q2;", "mass m2 on q0 - l0*q1 + l1*q2;");
    assert_ne!(model, wrong);
    let err = compare_text(&wrong, &v).unwrap_err();
    assert!(err.contains("M[q0, q2]"), "{err}");
}
