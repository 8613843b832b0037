//! The hostile findings of issue 33 on friction, tables, amplitudes and the presets, each
//! as `eom` or `freightcar` is used: every test here failed before its fix.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Output;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn eom_in(dir: &Path, args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_eom")).args(args).current_dir(dir).output().unwrap()
}

fn eom(args: &[&str]) -> Output {
    eom_in(&root(), args)
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn out(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", err(o));
    out(o)
}

fn refused(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "{}{}", out(o), err(o));
    assert!(out(o).is_empty(), "stdout: {}", out(o));
    assert!(err(o).contains(needle), "{} does not say `{needle}`", err(o));
}

fn json(o: &Output) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_str(&ok(o)).unwrap();
    v["result"].clone()
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eom-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A file of its own for each call (tests run at once; two writing one name raced).
fn temp(name: &str, text: &str) -> String {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = scratch().join(format!("{k}-{name}"));
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

const OSC: &str = "tests/models/coulomb_oscillator.eom";
const WHEELSET: &str = "tests/models/hunting_wheelset.eom";
const WHEELSET_P: &str = "tests/models/hunting_wheelset.toml";
const FRICTION: &str = "tests/models/self_excited_friction.eom";
const FRICTION_P: &str = "tests/models/self_excited_friction.toml";

fn osc_params(f: f64) -> String {
    temp(&format!("osc_{f}.toml"), &format!("m = 1.5\nk = 600.0\nF_c = {f:?}\n"))
}

#[test]
fn several_frictions_on_one_motion_run_in_the_time_domain() {
    let m = temp(
        "parallel.eom",
        "model parallel {\n    param m: kg;\n    param k: N/m;\n    param Fa: N;\n    param Fb: N;\n    coord x: m;\n    input f: N;\n    mass m on x;\n    spring k on x;\n    friction Fa on x;\n    friction Fb on x;\n    force f along x;\n}\n",
    );
    let p = temp("parallel.toml", "m = 1.5\nk = 600.0\nFa = 20.0\nFb = 10.0\n");
    let o = eom(&[
        "time",
        &m,
        "--params",
        &p,
        "--signal",
        "sine",
        "--amplitude",
        "60",
        "--frequency",
        "1.2",
        "--duration",
        "1",
        "--format",
        "json",
    ]);
    let r = json(&o);
    assert!(r["q"][0].as_array().unwrap().iter().any(|x| x.as_f64().unwrap().abs() > 1e-3), "it moves");
}

#[test]
fn a_duration_that_is_not_whole_steps_is_refused() {
    let p = osc_params(30.0);
    refused(&eom(&["time", OSC, "--params", &p, "--duration", "0.4", "--dt", "1"]), "shorter than one step");
    refused(&eom(&["time", OSC, "--params", &p, "--duration", "2.6", "--dt", "1"]), "not a whole number of steps");
    refused(
        &eom(&["time", OSC, "--params", &p, "--duration", "1e300", "--dt", "1e-300"]),
        "1e300 s in steps of 1e-300 s is more than 1e7 steps",
    );
    let r = json(&eom(&["time", OSC, "--params", &p, "--duration", "3", "--dt", "1", "--format", "json"]));
    assert_eq!(r["t"].as_array().unwrap().last().unwrap().as_f64(), Some(3.0));
}

#[test]
fn set_applies_before_the_set_is_validated() {
    let bad = osc_params(-30.0);
    ok(&eom(&["modes", OSC, "--params", &bad, "--set", "F_c=30"]));
    refused(&eom(&["modes", OSC, "--params", &bad, "--set", "k=7"]), "with --set k=7: the friction on `x` has magnitude -30");
}

/// `frf --amplitude`'s JSON: the magnitudes of the first pair and each element's states.
fn describing(amplitude: &str, f: f64) -> serde_json::Value {
    json(&eom(&[
        "frf",
        OSC,
        "--params",
        &osc_params(f),
        "--input",
        "f",
        "--amplitude",
        amplitude,
        "--from",
        "1",
        "--to",
        "5",
        "--points",
        "3",
        "--format",
        "json",
    ]))
}

#[test]
fn a_drive_far_below_or_above_the_friction_is_solved_to_its_own_size() {
    let tiny = describing("1e-12", 30.0);
    let magnitudes = tiny["pairs"][0]["magnitude"].as_array().unwrap();
    assert!(magnitudes.iter().all(|m| m.as_f64().unwrap() < 1e-12), "a stuck element's response is zero: {magnitudes:?}");
    let huge = describing("1e13", 1e25);
    assert!(huge["pairs"][0]["magnitude"].as_array().unwrap().iter().all(|m| m.as_f64().unwrap() < 1e-12));
    let big = describing("1e308", 30.0);
    let h = big["pairs"][0]["magnitude"][0].as_f64().unwrap();
    // Friction negligible: the linear 1/|k − mω²| at 1 Hz.
    let w = 2.0 * std::f64::consts::PI;
    assert!((h * (600.0 - 1.5 * w * w) - 1.0).abs() < 1e-9, "{h}");
}

#[test]
fn two_elements_on_one_combination_get_two_csv_columns() {
    let m = temp(
        "twice.eom",
        "model twice {\n    param m: kg;\n    param k: N/m;\n    param Fa: N;\n    param Fb: N;\n    coord x: m;\n    input f: N;\n    mass m on x;\n    spring k on x;\n    friction Fa on x;\n    friction Fb on x;\n    force f along x;\n}\n",
    );
    let p = temp("twice.toml", "m = 1.5\nk = 600.0\nFa = 20.0\nFb = 10.0\n");
    let csv = ok(&eom(&["frf", &m, "--params", &p, "--input", "f", "--amplitude", "100", "--points", "2", "--format", "csv"]));
    let header = csv.lines().find(|l| l.contains("_state")).unwrap();
    let columns: Vec<&str> = header.split(',').collect();
    let mut unique = columns.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), columns.len(), "{header}");
    assert!(header.contains("x #2_state"), "{header}");
}

#[test]
fn an_amplitude_takes_the_sets_tables_at_that_amplitude() {
    let at = json(&eom(&[
        "stability",
        WHEELSET,
        "--params",
        WHEELSET_P,
        "--amplitude",
        "0.004",
        "--of",
        "y",
        "--vmax",
        "150",
        "--no-plot",
        "--format",
        "json",
    ]));
    let diagram = json(&eom(&[
        "stability",
        WHEELSET,
        "--params",
        WHEELSET_P,
        "--amplitudes",
        "0.002:0.004:2",
        "--vmax",
        "150",
        "--no-plot",
        "--format",
        "json",
    ]));
    let cycle =
        diagram["branches"][0]["points"].as_array().unwrap().iter().find(|p| p["amplitude"].as_f64() == Some(0.004)).unwrap().clone();
    let (onset, lowest) = (at["critical_speed"].as_f64().unwrap(), cycle["speed"].as_f64().unwrap());
    assert!((onset - lowest).abs() < 1e-6 * lowest, "stability --amplitude {onset} against the diagram's {lowest}");
    // A forced response does not solve its laws: it says so.
    let law = temp(
        "osc_law.toml",
        "m = 1.5\nF_c = 30.0\n\n[k]\nof = \"x\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 600.0], [0.01, 900.0]]\n",
    );
    let text = ok(&eom(&["frf", OSC, "--params", &law, "--input", "f", "--amplitude", "100", "--points", "2"]));
    assert!(text.lines().next().unwrap().contains("amplitude-dependent parameter(s) (k) at rest"), "{text}");
}

#[test]
fn tables_that_a_scan_would_misread_are_refused() {
    // A table on the speed parameter: the scan would set V at every grid point.
    let speed_law = temp(
        "speed_law.toml",
        "m = 2.0\nk = 800.0\nc0 = 4.0\na = 0.5\nF_c = 0.5\n\n[V]\nof = \"x\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 10.0], [0.01, 20.0]]\n",
    );
    refused(&eom(&["stability", FRICTION, "--params", &speed_law, "--no-plot"]), "`V` is the speed the scan varies");
    // Laws of two coordinates without --of.
    let m = temp(
        "two_laws.eom",
        "model two_laws {\n    param m: kg;\n    param k1: N/m;\n    param k2: N/m;\n    param c: N*s/m;\n    param V: m/s;\n    coord x1: m;\n    coord x2: m;\n    mass m on x1;\n    mass m on x2;\n    spring k1 on x1;\n    spring k2 on x2 - x1;\n    damper c on x1;\n    force -V*c/(V + 1.0*V)*der(x2) along x2;\n}\n",
    );
    let table = |name: &str, of: &str| {
        format!("\n[{name}]\nof = \"{of}\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 100.0], [0.01, 200.0]]\n")
    };
    let p = temp("two_laws.toml", &format!("m = 1.0\nc = 1.0\nV = 1.0\n{}{}", table("k1", "x1"), table("k2", "x2")));
    let o = eom(&["stability", &m, "--params", &p, "--amplitudes", "0.001:0.002:2", "--vmax", "5", "--no-plot"]);
    refused(&o, "are of 2 coordinates (x1, x2)");
}

#[test]
fn amplitudes_the_balance_cannot_hold_are_named_and_others_print_short() {
    refused(
        &eom(&["stability", WHEELSET, "--params", WHEELSET_P, "--amplitudes", "0.001:1e300:5", "--no-plot"]),
        "is outside 1e-100 to 1e100",
    );
    refused(
        &eom(&["stability", FRICTION, "--params", FRICTION_P, "--amplitude", "1e-200", "--of", "x", "--no-plot"]),
        "outside 1e-100 to 1e100",
    );
    let text = ok(&eom(&["stability", FRICTION, "--params", FRICTION_P, "--amplitude", "1e-20", "--of", "x", "--vmax", "20", "--no-plot"]));
    assert!(text.contains("an oscillation of 1e-20 m in x decays"), "{text}");
}

#[test]
fn a_cycle_whose_growth_does_not_change_with_amplitude_is_neutral() {
    // A conicity table that is the same at every amplitude, no friction: the growth rate
    // is the same at every amplitude, neither stable nor unstable (it was "unstable").
    let text = std::fs::read_to_string(root().join(WHEELSET_P)).unwrap();
    let flat = text
        .replace("table = [[0.0, 0.1], [0.002, 0.12], [0.004, 0.3], [0.006, 0.25], [0.008, 0.15]]", "table = [[0.0, 0.2], [0.01, 0.2]]");
    assert_ne!(flat, text);
    let p = temp("flat_table.toml", &flat);
    let r = json(&eom(&[
        "stability",
        WHEELSET,
        "--params",
        &p,
        "--amplitudes",
        "0.002:0.004:2",
        "--vmax",
        "150",
        "--step",
        "2.5",
        "--no-plot",
        "--format",
        "json",
    ]));
    let points: Vec<&serde_json::Value> = r["branches"].as_array().unwrap().iter().flat_map(|b| b["points"].as_array().unwrap()).collect();
    assert!(!points.is_empty() && points.iter().all(|p| p["stability"] == "neutral"), "{points:?}");
}

#[test]
fn a_track_response_of_a_model_unstable_as_linearised_is_refused() {
    let m = temp(
        "negative.eom",
        "model negative {\n    param m: kg;\n    param k: N/m;\n    param c: N*s/m;\n    param F: N;\n    coord x: m;\n    input z: m;\n    mass m on x;\n    spring k on x - z;\n    damper c on x - z;\n    friction F on x - z;\n    output travel = x - z;\n}\n",
    );
    let p = temp("negative.toml", "m = 1000.0\nk = 1e5\nc = -912.0\nF = 1.0\n");
    refused(&eom(&["track", &m, "--params", &p, "--wheels", "z@0:left", "--no-plot"]), "is unstable");
}

#[test]
fn static_names_the_free_motion_and_a_flat_load() {
    let m = temp(
        "free.eom",
        "model free {\n    param m: kg;\n    param k: N/m;\n    param F: N;\n    coord x: m;\n    coord y: m;\n    mass m on x;\n    mass m on y;\n    spring k on x - y;\n    load F along x;\n}\n",
    );
    let p = temp("free.toml", "m = 1.0\nk = 100.0\nF = 3.0\n");
    refused(&eom(&["static", &m, "--params", &p]), "here x + y has none");
    let flat = temp(
        "flat.eom",
        "model flat {\n    param m: kg;\n    param k: N*m/rad;\n    param g: m/s^2;\n    param l: m;\n    coord th: rad;\n    mass m on l*th;\n    spring k on th;\n    load m*g*l*cos(th);\n}\n",
    );
    let p = temp("flat.toml", "m = 1.0\nk = 100.0\ng = 9.81\nl = 1.0\n");
    let o = eom(&["static", &flat, "--params", &p, "--format", "json"]);
    let note = json(&o)["note"].as_str().unwrap_or_default().to_string();
    assert!(note.contains("no first-order part"), "{note}");
}

#[test]
fn a_diagram_keeps_only_the_modes_it_carries() {
    // Every amplitude's map held every consistent mode of every grid speed (11.5 MB per
    // amplitude on the friction car): the diagram keeps none of them once carried over.
    let m = runtime::Runtime::load(&root().join(WHEELSET)).unwrap();
    let text = std::fs::read_to_string(root().join(WHEELSET_P)).unwrap();
    let file = runtime::params::parse(&m, &text, WHEELSET_P).unwrap();
    let set = analysis::ValidSet::new(&m, file.values.clone()).unwrap();
    let spec = analysis::limit_cycle::DiagramSpec {
        speed: "V",
        reference: analysis::quasi_linear::one_coordinate(2, 0),
        amplitudes: vec![0.002, 0.004, 0.006],
        laws: &file.laws,
        scan: analysis::bands::ScanSpec { v_min: 5.0, v_max: 150.0, step: 2.5, tol: 0.01 },
    };
    let d = analysis::limit_cycle::diagram(&set, &spec, |_| {}).unwrap();
    assert!(!d.points.is_empty() && d.maps.iter().all(|map| map.modes.is_empty()));
}

#[test]
fn optimize_at_an_amplitude_takes_the_tables_there_as_stability_does() {
    // The one rule (the onset at an amplitude, each law at its table's value there) serves
    // both: the optimiser's base design is the stability scan's onset.
    let scan = ["--vmin", "5", "--vmax", "150", "--step", "2.5"];
    let at = json(&eom(&[
        &["stability", WHEELSET, "--params", WHEELSET_P, "--amplitude", "0.004", "--of", "y", "--no-plot", "--format", "json"][..],
        &scan,
    ]
    .concat()));
    let o = eom(&[
        &[
            "optimize",
            WHEELSET,
            "--params",
            WHEELSET_P,
            "--amplitude",
            "0.004",
            "--of",
            "y",
            "--vars",
            "k_y=2e5:5e6",
            "--starts",
            "1",
            "--iters",
            "1",
            "--no-plot",
            "--format",
            "json",
        ][..],
        &scan,
    ]
    .concat());
    let r = json(&o);
    assert_eq!(
        r["base_speed"].as_f64(),
        at["critical_speed"].as_f64(),
        "optimize's base {} against stability's {}",
        r["base_speed"],
        at["critical_speed"]
    );
    // Without friction or laws an amplitude has nothing to act on: one reason for both commands.
    let p = temp("no_law.toml", &std::fs::read_to_string(root().join(WHEELSET_P)).unwrap().replace("[lambda]\nof = \"y\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1], [0.002, 0.12], [0.004, 0.3], [0.006, 0.25], [0.008, 0.15]]\n", "lambda = 0.1\n"));
    for cmd in [
        &["stability", WHEELSET, "--params", &p, "--amplitude", "0.004", "--of", "y", "--no-plot"][..],
        &["optimize", WHEELSET, "--params", &p, "--amplitude", "0.004", "--of", "y", "--vars", "k_y", "--no-plot"],
    ] {
        refused(&eom(cmd), "nothing depends on amplitude, for --amplitude it has none: drop --amplitude");
    }
}
