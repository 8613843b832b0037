//! `eom` as a user meets it: every subcommand answers --help, a broken model names its
//! line and column, a bad parameter set or argument is a named error with exit code 2
//! and nothing on stdout, and the commands run on the tutorial's quarter car.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::{Generated, Parametric, modes};
use std::path::PathBuf;
use std::process::Output;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn eom(args: &[&str]) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_eom")).args(args).current_dir(root()).output().unwrap()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn out(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const QC: &str = "docs/tutorial/quarter_car.eom";
const QP: &str = "docs/tutorial/quarter_car.toml";

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("eom-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The `result` of a command's JSON.
fn result(o: &Output) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", out(o)));
    v["result"].clone()
}

/// `frf`'s pairs as one object per frequency keyed `ROW/INPUT_re`, `_im` (the tests' view).
fn frf_rows(r: &serde_json::Value) -> Vec<serde_json::Value> {
    let freqs = r["frequencies"].as_array().unwrap();
    (0..freqs.len())
        .map(|k| {
            let mut row = serde_json::Map::new();
            row.insert("frequency".into(), freqs[k].clone());
            for p in r["pairs"].as_array().unwrap() {
                let key = format!("{}/{}", p["row"].as_str().unwrap(), p["input"].as_str().unwrap());
                for part in ["re", "im", "magnitude", "phase"] {
                    row.insert(format!("{key}_{part}"), p[part][k].clone());
                }
            }
            serde_json::Value::Object(row)
        })
        .collect()
}

/// `time`'s columns as one object per time keyed by coordinate and output (the tests' view).
fn time_rows(r: &serde_json::Value) -> Vec<serde_json::Value> {
    let t = r["t"].as_array().unwrap();
    (0..t.len())
        .map(|k| {
            let mut row = serde_json::Map::new();
            row.insert("t".into(), t[k].clone());
            for (names, cols) in [("coords", "q"), ("outputs", "y")] {
                for (i, n) in r[names].as_array().unwrap().iter().enumerate() {
                    row.insert(n.as_str().unwrap().into(), r[cols][i][k].clone());
                }
            }
            serde_json::Value::Object(row)
        })
        .collect()
}

/// Exit 2, nothing on stdout, and stderr mentions `needle`.
fn refused(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "stdout {} stderr {}", out(o), err(o));
    assert!(o.stdout.is_empty(), "nothing on stdout: {}", out(o));
    assert!(err(o).contains(needle), "stderr names `{needle}`: {}", err(o));
}

#[test]
fn every_subcommand_answers_help() {
    for cmd in ["check", "matrices", "modes", "frf", "time", "stability", "study", "completions"] {
        for flag in ["--help", "-h"] {
            let o = eom(&[cmd, flag]);
            assert!(o.status.success() && out(&o).contains("Usage: eom"), "{cmd} {flag}: {}", err(&o));
        }
    }
    assert!(eom(&["--version"]).status.success());
    assert!(eom(&["completions", "bash"]).status.success());
}

#[test]
fn every_analysis_runs_on_the_quarter_car_in_every_format() {
    let runs: [&[&str]; 4] = [
        &["matrices"],
        &["modes"],
        &["frf", "--points", "20", "--output", "z_s"],
        &["time", "--duration", "0.05", "--dt", "0.01", "--signal", "sine", "--frequency", "2"],
    ];
    for args in runs {
        for format in ["table", "csv", "json"] {
            let mut a = vec![args[0], QC, "--params", QP, "--format", format];
            a.extend_from_slice(&args[1..]);
            let o = eom(&a);
            assert!(o.status.success(), "{a:?}: {}", err(&o));
            if format == "json" {
                serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap_or_else(|e| panic!("{a:?}: {e}"));
            }
        }
    }
}

#[test]
fn a_broken_model_names_its_line_and_column() {
    let text = std::fs::read_to_string(root().join(QC)).unwrap().replace("param k_t: N/m;", "param k_t: N/mm;");
    let p = temp("broken.eom", &text);
    let o = eom(&["modes", p.to_str().unwrap(), "--params", QP]);
    refused(&o, "broken.eom:12:18");
    assert!(err(&o).contains("help"), "{}", err(&o));
}

#[test]
fn bad_parameter_sets_and_arguments_are_named() {
    refused(&eom(&["modes", QC]), "give --params FILE");
    refused(&eom(&["modes", QC, "--params", QP, "--set", "m_u=0"]), "mass matrix is not positive definite");
    refused(&eom(&["modes", QC, "--params", QP, "--set", "m_s=5e-324"]), "M[z_s, z_s] = 5e-324 is not a finite, normal number");
    // Masses 1e300 and 1e-300 pass the kernel's LDLᵀ but leave M singular to rounding.
    refused(&eom(&["modes", QC, "--params", QP, "--set", "m_s=1e300", "--set", "m_u=1e-300"]), "nearly singular");
    refused(&eom(&["modes", QC, "--params", QP, "--set", "k_tt=1"]), "unknown parameter `k_tt`");
    refused(&eom(&["modes", QC, "--params", QP, "--set", "k_t"]), "NAME=VALUE");
    let p = temp("typo.toml", &std::fs::read_to_string(root().join(QP)).unwrap().replace("k_t =", "k_tt ="));
    refused(&eom(&["modes", QC, "--params", p.to_str().unwrap()]), "did you mean `k_t`");
    // No parameter in m/s: stability must be told which parameter is the speed.
    refused(&eom(&["stability", QC, "--params", QP]), "--speed-param PARAM");
    // (A speed in m/s: naming k_s, in N/m, is itself refused now.)
    refused(&eom(&["stability", BIKE, "--params", BIKE_P, "--speed", "v", "--vmax", "1e12", "--step", "1"]), "more than");
    refused(&eom(&["study", BIKE, "--params", BIKE_P, "--param", "M_pp", "--from", "1", "--to", "1", "--speed", "v"]), "must differ");
    refused(&eom(&["frf", QC, "--params", QP, "--input", "nope"]), "unknown input `nope`");
    let o = eom(&["modes", QC, "--params", QP, "--format=xml"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
}

#[test]
fn a_huge_value_never_prints_infinity_with_exit_0() {
    let o = eom(&["time", QC, "--params", QP, "--set", "k_t=1e308", "--set", "k_s=1e308", "--duration", "0.01", "--dt", "0.001"]);
    assert_eq!(o.status.code(), Some(2), "{}", out(&o));
    assert!(o.stdout.is_empty());
}

#[test]
fn stability_and_study_scan_a_named_speed_parameter() {
    let model = std::fs::read_to_string(root().join("model_spec/models/wheelset_creep.eom")).unwrap();
    let m = temp("ws.eom", &model);
    let params = "m_w = 1777.55\nJ_w = 1179.6\nf11 = 1e7\nf22 = 1e7\nlambda = 0.2\nr0 = 0.4572\na0 = 0.75\nV = 10.0\nW = 0.0\n";
    let p = temp("ws.toml", params);
    let (m, p) = (m.to_str().unwrap(), p.to_str().unwrap());
    let o = eom(&["stability", m, "--params", p, "--vmax", "20", "--step", "2", "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    assert_eq!(result(&o)["sweep"]["speeds"].as_array().unwrap().len(), 11);
    let o = eom(&[
        "study", m, "--params", p, "--param", "f11", "--from", "1e6", "--to", "1e7", "--steps", "2", "--vmax", "20", "--format", "csv",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(out(&o).starts_with("# study\nf11 (N),critical_speed (m/s)"), "{}", out(&o));
    assert!(out(&o).contains("# bands\nf11 (N),from (m/s),to (m/s),class"), "{}", out(&o));
    refused(&eom(&["study", m, "--params", p, "--param", "V", "--from", "1", "--to", "2"]), "the speed is what the study scans");
}

#[test]
fn plots_are_written_when_asked() {
    let dir = std::env::temp_dir().join(format!("eom-plots-{}", std::process::id()));
    let prefix = dir.join("bode");
    let o = eom(&["frf", QC, "--params", QP, "--points", "30", "--plot", prefix.to_str().unwrap()]);
    assert!(o.status.success(), "{}", err(&o));
    for ext in ["svg", "png"] {
        assert!(std::fs::metadata(prefix.with_extension(ext)).map(|m| m.len()).unwrap_or(0) > 1000, "{ext}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_closed_pipe_is_not_a_panic() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_eom"))
        .args(["frf", QC, "--params", QP, "--points", "100000", "--format", "csv"])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    let status = child.wait().unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(status.success() || status.code().is_some(), "ended by itself");
}

const BIKE: &str = "tests/models/benchmark_bicycle.eom";
const BIKE_P: &str = "tests/models/benchmark_bicycle.toml";

/// The published benchmark (Meijaard et al. 2007, Table 2(a)): self-stable between the
/// weave speed, where the weave pair leaves the right half plane, and the capsize speed,
/// where a real root enters it through zero. Both through the CLI, from speed 0, with
/// the speed parameter named.
#[test]
fn benchmark_bicycle_weave_and_capsize_speeds_through_the_cli() {
    const WEAVE: f64 = 4.29238253634111;
    const CAPSIZE: f64 = 6.02426201538837;
    let dir = std::env::temp_dir().join(format!("eom-bike-{}", std::process::id()));
    let prefix = dir.join("bike");
    let o = eom(&[
        "stability",
        BIKE,
        "--params",
        BIKE_P,
        "--speed-param",
        "v",
        "--vmin",
        "0",
        "--vmax",
        "10",
        "--step",
        "0.25",
        "--format",
        "json",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let v = result(&o);
    let crossings = v["crossings"].as_array().unwrap();
    assert_eq!(crossings.len(), 2, "{crossings:?}");
    let (weave, capsize) = (&crossings[0], &crossings[1]);
    assert_eq!((weave["direction"].as_str(), weave["root"].as_str()), (Some("stabilising"), Some("oscillatory")));
    assert_eq!((capsize["direction"].as_str(), capsize["root"].as_str()), (Some("destabilising"), Some("real")));
    let rel = |x: &serde_json::Value, want: f64| (x.as_f64().unwrap() - want).abs() / want;
    assert!(rel(&weave["speed"], WEAVE) < 1e-9, "weave {}", weave["speed"]);
    assert!(rel(&capsize["speed"], CAPSIZE) < 1e-9, "capsize {}", capsize["speed"]);
    // Independently: λ = 0 is a root exactly where det(g K0 + v² K2) = 0; with K2's first
    // column zero that is linear in v².
    let (g, k0pp, k0pd, k0dd, k2pd, k2dd): (f64, f64, f64, f64, f64, f64) =
        (9.81, -80.95, -2.59951685249872, -0.80329488458618, 76.59734589573222, 2.65431523794604);
    let v2 = g * (k0pd * k0pd - k0pp * k0dd) / (k0pp * k2dd - k0pd * k2pd);
    assert!(rel(&capsize["speed"], v2.sqrt()) < 1e-12, "capsize {} vs det K = 0 at {}", capsize["speed"], v2.sqrt());
    // Weave frequency at the weave speed, published ω = 3.43503384866144 rad/s.
    assert!(rel(&weave["frequency"], 3.43503384866144 / (2.0 * std::f64::consts::PI)) < 1e-8);
    let bands = v["bands"].as_array().unwrap();
    assert_eq!(bands.len(), 2);
    assert!(bands[0]["from"].is_null() && bands[1]["to"].is_null(), "unstable from 0, and again above the capsize speed: {bands:?}");
    assert_eq!(bands[1]["class"], "divergence");
    for p in ["bike.svg", "bike.png", "bike-locus.svg", "bike-locus.png"] {
        assert!(dir.join(p).is_file(), "{p} written");
    }
}

/// A model that divides by the speed cannot be scanned from 0: a named error, not inf.
#[test]
fn a_scan_from_zero_speed_of_a_creep_model_is_refused_by_name() {
    let model = std::fs::read_to_string(root().join("model_spec/models/wheelset_creep.eom")).unwrap();
    let m = temp("ws0.eom", &model);
    let params = "m_w = 1777.55\nJ_w = 1179.6\nf11 = 1e7\nf22 = 1e7\nlambda = 0.2\nr0 = 0.4572\na0 = 0.75\nV = 10.0\nW = 0.0\n";
    let p = temp("ws0.toml", params);
    refused(&eom(&["stability", m.to_str().unwrap(), "--params", p.to_str().unwrap(), "--vmin", "0"]), "at V = 0");
}

/// The bicycle's weave and capsize speeds move with its matrices as the exact crossing
/// derivatives say (implicit function theorem), checked against rescans.
#[test]
fn benchmark_bicycle_crossing_derivatives_match_rescans() {
    use analysis::Parametric;
    use analysis::bands::{self, ScanSpec};
    use analysis::sensitivity::crossing_gradient;
    use analysis::stability::SpeedFamily;
    let rt = runtime::Runtime::load(&root().join(BIKE)).unwrap();
    let values = runtime::params::load(&rt, &root().join(BIKE_P)).unwrap().values;
    let spec = ScanSpec { v_min: 0.0, v_max: 10.0, step: 0.25, tol: 0.01 };
    let scan = |v: &[f64]| bands::scan(&SpeedFamily::new(&rt, v.to_vec(), "v").unwrap(), spec, &[], |_| {}).unwrap();
    let map = scan(&values);
    let params: Vec<usize> = ["K2_pd", "C1_dd", "M_dd", "K0_pd", "g"].iter().map(|n| rt.param(n).unwrap()).collect();
    let family = SpeedFamily::new(&rt, values.clone(), "v").unwrap();
    for (k, c) in map.crossings.iter().enumerate() {
        let exact = crossing_gradient(&family, (c.speed, c.eigenvalue), &params).unwrap();
        for (&p, d) in params.iter().zip(&exact) {
            let h = 1e-5 * values[p].abs();
            let at = |s: f64| {
                let mut v = values.clone();
                v[p] += s * h;
                scan(&v).crossings[k].speed
            };
            let fd = (at(1.0) - at(-1.0)) / (2.0 * h);
            assert!(
                (fd - d).abs() <= 1e-5 * d.abs() + 1e-9,
                "crossing {k} at {}: d/d{} exact {d}, rescans {fd}",
                c.speed,
                rt.param_names()[p]
            );
        }
    }
}

/// `eom optimize` on any model with a speed parameter: the bicycle's first band that
/// opens in the scan is capsize; the base design is start 0, so the optimum cannot be
/// worse, and here it moves the capsize speed up.
#[test]
fn eom_optimize_raises_the_bicycle_capsize_speed() {
    let o = eom(&[
        "optimize",
        BIKE,
        "--params",
        BIKE_P,
        "--speed-param",
        "v",
        "--vmin",
        "0",
        "--vmax",
        "10",
        "--step",
        "0.25",
        "--vars",
        "K2_dd=1.5:4,C1_dd=1:3",
        "--starts",
        "2",
        "--iters",
        "10",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let v = result(&o);
    let base = v["base_speed"].as_f64().unwrap();
    assert!((base - 6.02426201538837).abs() < 1e-9, "{base}");
    let best = v["optimum_speed"].as_f64().unwrap_or(10.0);
    assert!(best > base, "{v}");
}

/// Steady loads: gravity written as a potential with a first-order part and a constant
/// force along a coordinate give the static deflection K q = Q0.
#[test]
fn eom_static_gives_the_deflection_under_gravity_and_a_steady_force() {
    let m = temp(
        "hang.eom",
        "model hanging_mass {\n    param m: kg;\n    param k: N/m;\n    param g: m/s^2;\n    param F0: N;\n    coord z: m;\n    mass m on z;\n    spring k on z;\n    load m*g*z;\n    load F0 along z;\n}\n",
    );
    let p = temp("hang.toml", "m = 10.0\nk = 1000.0\ng = 9.81\nF0 = 20.0\n");
    let o = eom(&["static", m.to_str().unwrap(), "--params", p.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    let row = result(&o);
    assert!((row["load"][0].as_f64().unwrap() - (-10.0 * 9.81 + 20.0)).abs() < 1e-12, "{row}");
    assert!((row["deflection"][0].as_f64().unwrap() - (-98.1 + 20.0) / 1000.0).abs() < 1e-14, "{row}");
    assert!(o.stderr.is_empty(), "no warnings: {}", err(&o));
    // A free body cannot be held by a steady load.
    let free =
        temp("free.eom", "model free {\n    param m: kg;\n    param F0: N;\n    coord x: m;\n    mass m on x;\n    load F0 along x;\n}\n");
    let p = temp("free.toml", "m = 1.0\nF0 = 1.0\n");
    refused(&eom(&["static", free.to_str().unwrap(), "--params", p.to_str().unwrap()]), "singular");
}

/// `output`s in a frequency response: a deflection output equals the difference of its
/// coordinates' responses, a rate output jω times the coordinate's and an acceleration
/// output −ω² times it, at every frequency; in a time response each at every step, the
/// acceleration the integrator's (checked by the average-acceleration identity
/// q₊ − 2q + q₋ = dt²/4·(a₊ + 2a + a₋), exact for its steps).
#[test]
fn outputs_respond_as_their_combinations() {
    let text = std::fs::read_to_string(root().join(QC)).unwrap().replace(
        "    spring k_t on z_u - z_r;\n}",
        "    spring k_t on z_u - z_r;\n    /// suspension travel\n    output travel = z_s - z_u;\n    output body_velocity = der(z_s);\n    output tyre = z_u - z_r;\n    output body_acceleration = der(der(z_s));\n}",
    );
    let m = temp("qc_out.eom", &text);
    let o = eom(&["frf", m.to_str().unwrap(), "--params", QP, "--points", "12", "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    let v = result(&o);
    let rows = &frf_rows(&v);
    let h = |row: &serde_json::Value, name: &str| {
        (row[format!("{name}/z_r_re")].as_f64().unwrap(), row[format!("{name}/z_r_im")].as_f64().unwrap())
    };
    assert!(!rows.is_empty());
    let pair = v["pairs"].as_array().unwrap().iter().find(|p| p["row"] == "body_velocity" && p["input"] == "z_r").unwrap();
    assert_eq!(pair["unit"], "m/s/m");
    for row in rows {
        let f = row["frequency"].as_f64().unwrap();
        let w = 2.0 * std::f64::consts::PI * f;
        let ((sr, si), (ur, ui)) = (h(row, "z_s"), h(row, "z_u"));
        let (tr, ti) = h(row, "travel");
        assert!((tr - (sr - ur)).abs() < 1e-12 * (1.0 + sr.abs()) && (ti - (si - ui)).abs() < 1e-12 * (1.0 + si.abs()), "{row}");
        let (vr, vi) = h(row, "body_velocity");
        assert!((vr - (-w * si)).abs() < 1e-10 * (1.0 + w * si.abs()) && (vi - w * sr).abs() < 1e-10 * (1.0 + w * sr.abs()), "{row}");
        let (yr, yi) = h(row, "tyre");
        assert!((yr - (ur - 1.0)).abs() < 1e-12 && (yi - ui).abs() < 1e-12, "{row}");
        let (ar, ai) = h(row, "body_acceleration");
        let scale = 1e-10 * (1.0 + w * w * (sr.abs() + si.abs()));
        assert!((ar + w * w * sr).abs() < scale && (ai + w * w * si).abs() < scale, "{row}");
    }
    // In the time response too: travel = z_s − z_u, tyre = z_u − z_r(t) at every step.
    let o = eom(&["time", m.to_str().unwrap(), "--params", QP, "--duration", "0.05", "--dt", "0.005", "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    let rows = &time_rows(&result(&o));
    assert!(rows.len() > 5);
    for row in rows {
        let g = |k: &str| row[k].as_f64().unwrap();
        assert!((g("travel") - (g("z_s") - g("z_u"))).abs() < 1e-12, "{row}");
        let t = g("t");
        // The default drive: a 1 m half-cosine step over 0.01 s.
        let zr = if t >= 0.01 { 1.0 } else { 0.5 * (1.0 - (std::f64::consts::PI * t / 0.01).cos()) };
        assert!((g("tyre") - (g("z_u") - zr)).abs() < 1e-12, "{row}");
    }
    let dt = 0.005;
    for w in rows.windows(3) {
        let (z, a) = (|k: usize| w[k]["z_s"].as_f64().unwrap(), |k: usize| w[k]["body_acceleration"].as_f64().unwrap());
        let (lhs, rhs) = (z(2) - 2.0 * z(1) + z(0), dt * dt / 4.0 * (a(2) + 2.0 * a(1) + a(0)));
        assert!((lhs - rhs).abs() <= 1e-9 * (z(1).abs() + dt * dt * a(1).abs() + 1e-12), "{lhs} vs {rhs}");
    }
    assert!(rows.iter().any(|r| r["body_acceleration"].as_f64().unwrap().abs() > 1.0), "the drive accelerates the body");
}

/// `--pareto N` traces the optimum against N limits of the last constraint (here the
/// damping ratio over an operating range inside the bicycle's self-stable window) and
/// writes its plot; every traced point satisfies its limit (to the optimizer's
/// feasibility tolerance, `cli::optimize::FEASIBLE` of the limit's scale).
#[test]
fn eom_optimize_traces_a_pareto_front_and_plots_it() {
    let dir = std::env::temp_dir().join(format!("eom-pareto-{}", std::process::id()));
    let prefix = dir.join("front");
    let o = eom(&[
        "optimize",
        BIKE,
        "--params",
        BIKE_P,
        "--speed-param",
        "v",
        "--vmin",
        "0",
        "--vmax",
        "10",
        "--step",
        "0.25",
        "--vars",
        "K2_dd=1.5:4,C1_dd=1:3",
        "--operating",
        "4.6:5.6",
        "--starts",
        "2",
        "--iters",
        "5",
        "--pareto",
        "3",
        "--format",
        "json",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let v = result(&o);
    let rows = v["pareto"].as_array().unwrap();
    assert_eq!(rows.len(), 3, "{v}");
    for r in rows {
        if let (Some(limit), Some(value)) = (r["limit"].as_f64(), r["value"].as_f64()) {
            // Feasible as the optimizer defines it: within 1e-3 of the limit's scale.
            assert!(value >= limit - 1e-3 * limit.abs().max(0.01), "a traced optimum breaks its limit: {r}");
        }
    }
    for p in ["front.svg", "front.png"] {
        assert!(dir.join(p).is_file(), "{p} written");
    }
}

mod quarter_car {
    macros::include_model!("../docs/tutorial/quarter_car.eom");
}
kernels::impl_model!(quarter_car);

#[test]
fn eom_modes_of_the_tutorial_quarter_car_equal_its_generated_kernel() {
    let o = eom(&["modes", "docs/tutorial/quarter_car.eom", "--params", "docs/tutorial/quarter_car.toml", "--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = result(&o);
    let kernel = Generated::<quarter_car::Kernel>::new();
    let text = std::fs::read_to_string(root().join("docs/tutorial/quarter_car.toml")).unwrap();
    let values = runtime::params::parse(&kernel, &text, "quarter_car.toml").unwrap().values;
    let sys = kernel.system(&values).unwrap();
    let (und, dam) = (modes::undamped(&sys).unwrap(), modes::damped(&sys).unwrap());
    let rows = |t: &str| v[t].as_array().unwrap().clone();
    assert_eq!(rows("undamped").len(), und.len());
    for (r, m) in rows("undamped").iter().zip(&und) {
        let f = r["frequency"].as_f64().unwrap();
        assert!((f - m.frequency_hz).abs() <= 1e-12 * m.frequency_hz.abs(), "{f} vs {}", m.frequency_hz);
    }
    assert_eq!(rows("damped").len(), dam.len());
    for (r, m) in rows("damped").iter().zip(&dam) {
        for (key, want) in [("re", m.eigenvalue.re), ("im", m.eigenvalue.im), ("damping_ratio", m.damping_ratio)] {
            let got = r[key].as_f64().unwrap();
            assert!((got - want).abs() <= 1e-9 * want.abs().max(1e-9), "{key}: {got} vs {want}");
        }
    }
}

/// `eom export`: the Rust kernel and its listing, a C header (the set as defaults) and
/// libraries, an FMU with units; refusals by name: no --out, a bundled kernel (no model
/// text), an invalid set, a foreign file; the FMU without a set says its starts are zeros.
#[test]
fn eom_export_writes_rust_c_and_fmu_and_refuses_by_name() {
    let dir = std::env::temp_dir().join(format!("eom-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (k, c, f) = (dir.join("qc.rs"), dir.join("qc_c"), dir.join("qc.fmu"));
    let o = eom(&["export", "rust", QC, "--params", QP, "--out", k.to_str().unwrap()]);
    assert!(o.status.success(), "{}", err(&o));
    let kernel = std::fs::read_to_string(&k).unwrap();
    assert!(
        kernel.starts_with("// @generated by eom from docs/tutorial/quarter_car.eom") && kernel.contains("pub fn assemble("),
        "{}",
        &kernel[..200]
    );
    assert!(dir.join("qc.equations.md").is_file());
    let o = eom(&["export", "c", QC, "--params", QP, "--out", c.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    let v = result(&o);
    assert_eq!(v["files"].as_array().unwrap().len(), 3, "{v}");
    let header = std::fs::read_to_string(c.join("quarter_car.h")).unwrap();
    let params = std::fs::read_to_string(root().join(QP)).unwrap();
    assert!(header.contains("static const double QUARTER_CAR_DEFAULTS[QUARTER_CAR_NP] = {"), "{header}");
    // The defaults are the file's values, shortest round-trip form, in the P_ order.
    let kernel_model = Generated::<quarter_car::Kernel>::new();
    let want = runtime::params::parse(&kernel_model, &params, "qc").unwrap().values;
    let line = header.lines().find(|l| l.contains("_DEFAULTS[")).unwrap();
    let got: Vec<f64> = line[line.find('{').unwrap() + 1..line.find('}').unwrap()].split(", ").map(|x| x.parse().unwrap()).collect();
    assert_eq!(got, want);
    let o = eom(&["export", "fmu", QC, "--out", f.to_str().unwrap()]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(err(&o).contains("every parameter of the FMU starts at 0"), "{}", err(&o));
    let mut z = zip::ZipArchive::new(std::fs::File::open(&f).unwrap()).unwrap();
    let mut md = String::new();
    std::io::Read::read_to_string(&mut z.by_name("modelDescription.xml").unwrap(), &mut md).unwrap();
    assert!(md.contains("<UnitDefinitions>") && md.contains("<Unit name=\"N/m\"><BaseUnit kg=\"1\" s=\"-2\"/></Unit>"), "{md}");
    assert!(md.contains("unit=\"N/m\"") && md.contains("generationTool=\"eom export fmu\""), "{md}");
    refused(&eom(&["export", "c", QC]), "--out <PATH>");
    refused(&eom(&["export", "c", "two_mass_chain", "--out", c.to_str().unwrap()]), "carries no model text");
    refused(&eom(&["export", "c", QC, "--params", QP, "--set", "m_u=0", "--out", c.to_str().unwrap()]), "[invalid]");
    std::fs::write(dir.join("mine.fmu"), "mine").unwrap();
    refused(&eom(&["export", "fmu", QC, "--out", dir.join("mine.fmu").to_str().unwrap()]), "not an FMU written by `eom export fmu`");
    assert_eq!(std::fs::read_to_string(dir.join("mine.fmu")).unwrap(), "mine");
    refused(&eom(&["export", "rust", QC, "--out", QC]), "both read and written");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A name given twice in a list is refused by name (issue 23, item 3): `--body psi` five
/// times raised the body share fivefold and flipped a band's class; `--vars kp,kp=…`
/// reported two optima for one parameter.
#[test]
fn names_given_twice_are_refused() {
    let model = std::fs::read_to_string(root().join("model_spec/models/wheelset_creep.eom")).unwrap();
    let m = temp("ws_dup.eom", &model);
    let params = "m_w = 1777.55\nJ_w = 1179.6\nf11 = 1e7\nf22 = 1e7\nlambda = 0.2\nr0 = 0.4572\na0 = 0.75\nV = 10.0\nW = 0.0\n";
    let p = temp("ws_dup.toml", params);
    let (m, p) = (m.to_str().unwrap(), p.to_str().unwrap());
    refused(&eom(&["stability", m, "--params", p, "--vmax", "20", "--body", "psi,psi,psi"]), "--body: `psi` is given twice");
    refused(&eom(&["stability", m, "--params", p, "--vmax", "20", "--body", "psi", "--body", "psi"]), "given twice");
    refused(&eom(&["optimize", m, "--params", p, "--vmax", "20", "--vars", "f11,f11=1e6:2e7"]), "--vars: `f11` is given twice");
    refused(&eom(&["study", m, "--params", p, "--param", "f11,f11", "--from", "1e6", "--to", "1e7"]), "--param: `f11` is given twice");
    refused(&eom(&["modes", m, "--params", p, "--set", "f11=1", "--set", "f11=2"]), "--set: `f11` is given twice");
    refused(&eom(&["frf", QC, "--params", QP, "--output", "z_s,z_s"]), "--output: `z_s` is given twice");
    refused(&eom(&["time", QC, "--params", QP, "--show", "z_s,z_s"]), "--show: `z_s` is given twice");
}

/// A model whose names are the reports' own keys (`row`, `t`, `critical_speed`, `values`,
/// `inputs`, `title`), or bland names of the same lengths.
fn named_model(hostile: bool) -> String {
    let text = "model hostile {\n    param critical_speed: kg;\n    param values: N/m;\n    param V: m/s;\n    param c: N*s/m;\n    param v0: m/s;\n    \
                coord row: m;\n    coord t: m;\n    input inputs: m;\n    output title: m = row + t;\n    mass critical_speed on row;\n    mass critical_speed on t;\n    \
                spring values, damper c on row - inputs;\n    spring values on t - row;\n    damper c * V / v0 on t;\n}\n";
    if hostile { text.to_string() } else { relabel(text, &NAME_PAIRS.map(|(h, b)| (h, b))) }
}

/// (hostile, bland) names, the bland ones of the same length and in no report's text.
const NAME_PAIRS: [(&str, &str); 6] =
    [("critical_speed", "kkkkkkkkkkkkkk"), ("values", "gggggg"), ("row", "jjj"), ("t", "j"), ("inputs", "hhhhhh"), ("title", "fffff")];

/// `text` with each whole word `from` replaced by `to`; words are identifiers, or with
/// `split` runs of letters and digits (so `hhhhhh` is found in a header `row/hhhhhh_re`).
fn relabel_words(text: &str, pairs: &[(&str, &str)], split: bool) -> String {
    let mut out = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        out.push_str(pairs.iter().find(|(f, _)| f == word).map_or(word.as_str(), |(_, t)| t));
        word.clear();
    };
    for ch in text.chars() {
        if ch.is_alphanumeric() || (ch == '_' && !split) {
            word.push(ch);
        } else {
            flush(&mut word, &mut out);
            out.push(ch);
        }
    }
    flush(&mut word, &mut out);
    out
}

/// `text` with each identifier `from` replaced by `to`.
fn relabel(text: &str, pairs: &[(&str, &str)]) -> String {
    relabel_words(text, pairs, false)
}

/// A JSON value with every string emptied: its shape and numbers.
fn blank(v: &serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::String(_) => serde_json::Value::String(String::new()),
        serde_json::Value::Array(a) => a.iter().map(blank).collect(),
        serde_json::Value::Object(o) => o.iter().map(|(k, v)| (k.clone(), blank(v))).collect(),
        other => other.clone(),
    }
}

/// Names are data: a model whose names are the reports' own keys gets the same JSON shape
/// and numbers, and the same table and CSV text up to the names, as one with bland names.
/// Before, JSON rows were keyed by name: a coordinate `row` erased M's row labels, `t` the
/// time column, a parameter `critical_speed` the studied values.
#[test]
fn reports_are_the_same_whatever_the_models_names() {
    let params = "critical_speed = 10.0\nvalues = 1000.0\nV = 1.0\nc = 5.0\nv0 = 1.0\n";
    let (hm, hp) = (temp("names_h.eom", &named_model(true)), temp("names_h.toml", params));
    let dir = std::env::temp_dir().join(format!("eom-cli-bland-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (bm, bp) = (dir.join("names_h.eom"), dir.join("names_h.toml"));
    std::fs::write(&bm, named_model(false)).unwrap();
    std::fs::write(&bp, relabel(params, &NAME_PAIRS)).unwrap();
    let runs: [&[&str]; 8] = [
        &["check"],
        &["matrices"],
        &["modes"],
        &["static"],
        &["frf", "--input", "inputs", "--output", "row,t,title", "--from", "0.5", "--to", "5", "--points", "4"],
        &["time", "--input", "inputs", "--duration", "0.02", "--dt", "0.005", "--show", "row,t"],
        &["stability", "--speed-param", "V", "--vmax", "5", "--body", "row,t"],
        &["study", "--speed-param", "V", "--vmax", "5", "--param", "critical_speed", "--from", "5", "--to", "10", "--steps", "2"],
    ];
    let back: Vec<(&str, &str)> = NAME_PAIRS.iter().map(|(h, b)| (*b, *h)).collect();
    for args in runs {
        for format in ["json", "csv", "table"] {
            let run = |model: &PathBuf, p: &PathBuf, names: &[(&str, &str)]| {
                let mut a: Vec<String> = vec![args[0].to_string(), model.display().to_string()];
                if args[0] != "check" {
                    a.extend(["--params".to_string(), p.display().to_string()]);
                }
                a.extend(args[1..].iter().map(|s| relabel(s, names)));
                a.extend(["--format".to_string(), format.to_string()]);
                let o = eom(&a.iter().map(String::as_str).collect::<Vec<_>>());
                assert!(o.status.success(), "{a:?}: {}", err(&o));
                o
            };
            let h = run(&hm, &hp, &[]);
            let b = run(&bm, &bp, &NAME_PAIRS);
            if format == "json" {
                let (hv, bv): (serde_json::Value, serde_json::Value) =
                    (serde_json::from_slice(&h.stdout).unwrap(), serde_json::from_slice(&b.stdout).unwrap());
                assert_eq!(blank(&hv), blank(&bv), "{args:?} json: the shape depends on the names");
            } else {
                let clean = |o: &Output, d: &std::path::Path| out(o).replace(&d.display().to_string(), "DIR");
                let hdir = hm.parent().unwrap();
                assert_eq!(
                    clean(&h, hdir),
                    relabel_words(&clean(&b, &dir), &back, true),
                    "{args:?} {format}: the text depends on the names"
                );
            }
        }
    }
    // And what the JSON holds is right: M's rows, the time, the studied values.
    let m = result(&eom(&["matrices", hm.to_str().unwrap(), "--params", hp.to_str().unwrap(), "--format", "json"]));
    assert_eq!(m["coords"], serde_json::json!(["row", "t"]));
    assert_eq!(m["M"], serde_json::json!([[10.0, 0.0], [0.0, 10.0]]));
    let t = result(&eom(&[
        "time",
        hm.to_str().unwrap(),
        "--params",
        hp.to_str().unwrap(),
        "--duration",
        "0.01",
        "--dt",
        "0.005",
        "--format",
        "json",
    ]));
    assert_eq!(t["t"], serde_json::json!([0.0, 0.005, 0.01]));
    let s = result(&eom(&[
        "study",
        hm.to_str().unwrap(),
        "--params",
        hp.to_str().unwrap(),
        "--speed-param",
        "V",
        "--vmax",
        "5",
        "--param",
        "critical_speed",
        "--from",
        "5",
        "--to",
        "10",
        "--steps",
        "2",
        "--format",
        "json",
    ]));
    let studied: Vec<f64> = s["values"].as_array().unwrap().iter().map(|r| r["value"].as_f64().unwrap()).collect();
    assert_eq!(studied, [5.0, 10.0]);
}

/// The polished crossing is the zero of Re λ (or det K) whatever the bracket's width:
/// with `--tol 1e-12` the count's bracket lay 1e-9 m/s from the capsize zero (the count
/// calls |Re λ| at rounding level neutral) and the speed came out 1e-9 off.
#[test]
fn the_polished_crossing_does_not_depend_on_the_tolerance() {
    const PUBLISHED: [f64; 2] = [4.29238253634111, 6.02426201538837];
    for tol in ["1e-3", "1e-6", "1e-9", "1e-12", "1e-14"] {
        let o = eom(&[
            "stability",
            BIKE,
            "--params",
            BIKE_P,
            "--speed-param",
            "v",
            "--vmin",
            "0",
            "--vmax",
            "10",
            "--step",
            "0.1",
            "--tol",
            tol,
            "--format",
            "json",
        ]);
        assert!(o.status.success(), "{}", err(&o));
        let speeds: Vec<f64> = result(&o)["crossings"].as_array().unwrap().iter().map(|c| c["speed"].as_f64().unwrap()).collect();
        assert_eq!(speeds.len(), 2, "--tol {tol}: {speeds:?}");
        for (v, p) in speeds.iter().zip(PUBLISHED) {
            assert!((v - p).abs() < 1e-12, "--tol {tol}: {v} vs the published {p} ({:e} off)", v - p);
        }
    }
}

/// `--every N` keeps step 0, each N-th step and the last, with the very numbers of the
/// full run there (the integration is the same; only what is kept differs), and a run
/// that would keep more than the bound is refused before integrating, with the N that fits.
#[test]
fn a_time_response_keeps_every_nth_step_and_bounds_what_it_keeps() {
    let run = |every: &str| {
        let o = eom(&["time", QC, "--params", QP, "--duration", "0.01", "--dt", "0.001", "--every", every, "--format", "csv"]);
        assert!(o.status.success(), "{}", err(&o));
        out(&o).lines().skip(1).take_while(|l| !l.is_empty()).map(str::to_string).collect::<Vec<_>>()
    };
    let all = run("1");
    assert_eq!(all.len(), 11);
    let kept = run("3");
    let want: Vec<String> = [0, 3, 6, 9, 10].iter().map(|&k| all[k].clone()).collect();
    assert_eq!(kept, want);
    refused(&eom(&["time", QC, "--params", QP, "--duration", "10000", "--dt", "0.001"]), "keep one step in 4 or more (`--every 4`");
    refused(&eom(&["time", QC, "--params", QP, "--every", "0"]), "at least 1");
}

/// A model or parameter file that never ends (`/dev/zero`) is refused after the size
/// limit, never read whole (it read ~2 GB before): exit 2, named, nothing on stdout.
#[test]
fn a_file_that_never_ends_is_refused_after_the_limit() {
    if !std::path::Path::new("/dev/zero").exists() {
        return;
    }
    refused(&eom(&["check", "/dev/zero"]), "larger than 16 MiB");
    refused(&eom(&["modes", QC, "--params", "/dev/zero"]), "/dev/zero: cannot read: it is larger than 16 MiB");
}

/// Plots follow export's rules: a run replaces the plots it wrote, but never a file it
/// did not write (before, `--plot` overwrote any file silently, and replaced PREFIX.svg
/// when PREFIX.png then failed), and a command's charts are written all or none.
#[test]
fn plots_never_replace_a_foreign_file_and_are_written_all_or_none() {
    let dir = std::env::temp_dir().join(format!("eom-plot-rules-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let frf = |prefix: &std::path::Path| eom(&["frf", QC, "--params", QP, "--points", "20", "--plot", prefix.to_str().unwrap()]);
    // Our own plots are replaced; each carries its mark.
    let ours = dir.join("ours");
    for _ in 0..2 {
        assert!(frf(&ours).status.success());
    }
    let svg = std::fs::read_to_string(ours.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<!-- @generated by eom") && svg.contains("<svg"), "{}", &svg[..200]);
    let png = std::fs::read(ours.with_extension("png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.windows(12).any(|w| w == b"Software\0eom"));
    // A foreign PNG beside the prefix: refused, and no SVG is written either.
    let mine = dir.join("mine");
    std::fs::write(mine.with_extension("png"), "my picture").unwrap();
    refused(&frf(&mine), "mine.png exists and is not a plot written by eom");
    assert_eq!(std::fs::read_to_string(mine.with_extension("png")).unwrap(), "my picture");
    assert!(!mine.with_extension("svg").exists());
    // An SVG of ours with a directory where the PNG goes: nothing replaced.
    let half = dir.join("half");
    assert!(frf(&half).status.success());
    let before = std::fs::read(half.with_extension("svg")).unwrap();
    std::fs::remove_file(half.with_extension("png")).unwrap();
    std::fs::create_dir(half.with_extension("png")).unwrap();
    let o = eom(&["frf", QC, "--params", QP, "--points", "33", "--plot", half.to_str().unwrap()]);
    refused(&o, "half.png exists and is not a plot");
    assert_eq!(std::fs::read(half.with_extension("svg")).unwrap(), before, "the SVG was replaced");
    // A command with two charts (stability: growth and root locus): a foreign file at
    // the second stops both.
    let both = dir.join("bike");
    std::fs::write(dir.join("bike-locus.svg"), "<svg/>").unwrap();
    let o = eom(&[
        "stability",
        BIKE,
        "--params",
        BIKE_P,
        "--speed-param",
        "v",
        "--vmin",
        "0",
        "--vmax",
        "10",
        "--plot",
        both.to_str().unwrap(),
    ]);
    refused(&o, "bike-locus.svg exists and is not a plot");
    assert!(!both.with_extension("svg").exists() && !both.with_extension("png").exists(), "the first chart was written");
    let _ = std::fs::remove_dir_all(dir);
}

/// Messages that said the wrong thing: an overflow is not a domain error nor a
/// singularity, a free motion is not "Z(jω) singular at 0 Hz", and a model whose load is
/// zero at its values still declares one.
#[test]
fn messages_name_what_happened() {
    // √(m²k²) with m, k = 1e200: the argument overflows (it read "a square root of a
    // negative, a reciprocal of zero, an angle beyond 1e6").
    let m = temp(
        "ovf.eom",
        "model ovf {\n    param k: N/m;\n    param m: kg;\n    coord x: m;\n    spring sqrt(m^2*k^2)/m on x;\n    mass m on x;\n}\n",
    );
    let p = temp("ovf.toml", "k = 1e200\nm = 1e200\n");
    refused(&eom(&["modes", m.to_str().unwrap(), "--params", p.to_str().unwrap()]), "is inf for these values: its argument overflowed");
    let p = temp("neg.toml", "k = 1.0\nm = 1.0\n");
    let o = eom(&["modes", m.to_str().unwrap(), "--params", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", err(&o));
    // An FRF past f64: an overflow, its frequency written as a number people read (it
    // read "singular at 7663410868007950000…000 Hz").
    let o = eom(&["frf", QC, "--params", QP, "--from", "1e150", "--to", "1e160", "--points", "3"]);
    refused(&o, "at 1.000000e150 Hz overflows for these parameters");
    assert!(!err(&o).contains("singular"), "{}", err(&o));
    // A free motion under `static`: K is singular, said as such.
    let free =
        temp("free2.eom", "model free {\n    param m: kg;\n    param F0: N;\n    coord x: m;\n    mass m on x;\n    load F0 along x;\n}\n");
    let p = temp("free2.toml", "m = 1.0\nF0 = 1.0\n");
    refused(
        &eom(&["static", free.to_str().unwrap(), "--params", p.to_str().unwrap()]),
        "K is singular for these parameters: a motion without stiffness",
    );
    // A load that is zero at these values is still a declared load.
    let hang = temp(
        "hang0.eom",
        "model hang {\n    param m: kg;\n    param k: N/m;\n    param g: m/s^2;\n    coord z: m;\n    mass m on z;\n    spring k on z;\n    load m*g*z;\n}\n",
    );
    let p = temp("hang0.toml", "m = 1.0\nk = 10.0\ng = 0.0\n");
    let o = eom(&["static", hang.to_str().unwrap(), "--params", p.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    assert_eq!(result(&o)["note"], "the model's loads are zero for these parameter values: the deflection is zero");
    let o = eom(&["static", QC, "--params", QP, "--format", "json"]);
    assert_eq!(result(&o)["note"], "the model declares no load: the deflection is zero");
}

/// A band is classed over its range: the benchmark bicycle from 0.5 m/s is unstable by
/// two real roots (a divergence) that merge into the weave pair (oscillatory) before the
/// band closes at the weave speed; it was called a divergence throughout.
#[test]
fn a_band_whose_root_changes_kind_lists_its_parts() {
    const SCAN: [&str; 13] =
        ["stability", BIKE, "--params", BIKE_P, "--speed-param", "v", "--vmin", "0.5", "--vmax", "10", "--step", "0.05", "--no-plot"];
    let o = eom(&[&SCAN[..], &["--format", "json"]].concat());
    assert!(o.status.success(), "{}", err(&o));
    let r = result(&o);
    let first = &r["bands"][0];
    assert_eq!(first["class"], "divergence");
    let parts: Vec<(f64, String)> = first["parts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["from"].as_f64().unwrap(), p["class"].as_str().unwrap().to_string()))
        .collect();
    assert_eq!(parts.len(), 2, "{parts:?}");
    assert_eq!((parts[0].0, parts[0].1.as_str()), (0.5, "divergence"));
    // Meijaard et al. (2007): the two real roots meet near 0.68 m/s; the grid has 0.05.
    assert!((parts[1].0 - 0.7).abs() < 1e-9 && parts[1].1 == "oscillatory", "{parts:?}");
    // The capsize band is one part.
    assert_eq!(r["bands"][1]["parts"].as_array().unwrap().len(), 1);
    let text = out(&eom(&SCAN));
    assert!(text.contains("divergence, then oscillatory from 0.7 m/s"), "{text}");
}

/// `--speed-param` must name a speed: a length scanned as m/s gave bands in m/s of a
/// parameter in m.
#[test]
fn the_speed_parameter_must_be_a_speed() {
    refused(&eom(&["stability", QC, "--params", QP, "--speed-param", "m_s"]), "--speed-param m_s: `m_s` is in kg, not a speed in m/s");
    refused(
        &eom(&["study", BIKE, "--params", BIKE_P, "--speed-param", "g", "--param", "M_pp", "--from", "0.5", "--to", "1"]),
        "`g` is in m/s^2, not a speed",
    );
}

/// A set stable over the whole scan shows the scan's top in each speed column in that
/// column's unit (the mph column printed the m/s value).
#[test]
fn a_stable_study_row_shows_the_bound_in_mph_too() {
    const STUDY: [&str; 19] = [
        "study",
        BIKE,
        "--params",
        BIKE_P,
        "--speed-param",
        "v",
        "--vmin",
        "4.5",
        "--vmax",
        "5.5",
        "--param",
        "M_pp",
        "--from",
        "80",
        "--to",
        "81",
        "--steps",
        "2",
        "--no-plot",
    ];
    let o = eom(&[&STUDY[..], &["--format", "csv"]].concat());
    assert!(o.status.success(), "{}", err(&o));
    let row = out(&o).lines().nth(2).unwrap().to_string();
    assert!(row.starts_with("80.0,,,"), "{row}");
    let text = out(&eom(&STUDY));
    assert!(text.contains("> 5.5") && text.contains("> 12.303"), "{text}");
}

#[test]
fn a_model_with_friction_is_simulated_linearised_or_said_to_be_omitted() {
    let model = root().join("tests/models/coulomb_oscillator.eom");
    let params = root().join("tests/models/coulomb_oscillator.toml");
    let (m, p) = (model.to_str().unwrap(), params.to_str().unwrap());
    // Linear analyses say they omit the friction.
    for cmd in [&["modes"][..], &["static"], &["frf", "--input", "f", "--no-plot"]] {
        let o = eom(&[cmd, &[m, "--params", p]].concat());
        assert!(o.status.success(), "{cmd:?}: {}", err(&o));
        assert!(out(&o).lines().next().unwrap_or("").contains("1 friction element(s) omitted"), "{cmd:?}: {}", out(&o));
    }
    // The describing function and the time response do not.
    let o = eom(&[
        "frf",
        m,
        "--params",
        p,
        "--input",
        "f",
        "--amplitude",
        "100",
        "--from",
        "1",
        "--to",
        "5",
        "--points",
        "3",
        "--no-plot",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let v: serde_json::Value = serde_json::from_str(&out(&o)).unwrap();
    assert_eq!(v["result"]["friction"]["elements"][0]["label"], "x");
    assert_eq!(v["result"]["friction"]["amplitude"], 100.0);
    let o = eom(&[
        "time",
        m,
        "--params",
        p,
        "--signal",
        "sine",
        "--input",
        "f",
        "--amplitude",
        "100",
        "--frequency",
        "3",
        "--duration",
        "0.5",
        "--no-plot",
    ]);
    assert!(o.status.success() && out(&o).lines().next().unwrap_or("").contains("stick–slip exact"), "{}", err(&o));
    // --amplitude drives one input; a negative friction magnitude is the set's named error.
    let o = eom(&["frf", m, "--params", p, "--amplitude", "0", "--no-plot"]);
    assert!(!o.status.success() && err(&o).contains("amplitude must be positive"), "{}", err(&o));
    let bad = temp("negative_friction.toml", "m = 1.5\nk = 600.0\nF_c = -3.0\n");
    let o = eom(&["modes", m, "--params", bad.to_str().unwrap()]);
    assert!(!o.status.success() && err(&o).contains("never negative"), "{}", err(&o));
}

#[test]
fn stability_at_an_amplitude_finds_the_describing_function_onset() {
    let model = root().join("tests/models/self_excited_friction.eom");
    let params = root().join("tests/models/self_excited_friction.toml");
    let (m, p) = (model.to_str().unwrap(), params.to_str().unwrap());
    let scan = ["--vmin", "0", "--vmax", "40", "--step", "2", "--no-plot", "--format", "json"];
    let o = eom(&[&["stability", m, "--params", p, "--amplitude", "0.01", "--of", "x"][..], &scan].concat());
    assert!(o.status.success(), "{}", err(&o));
    let r = result(&o);
    // c0 − aV + 4F/(π ωn A) = 0 with ωn = 20 rad/s.
    let exact = (4.0 + 4.0 * 0.5 / (std::f64::consts::PI * 20.0 * 0.01)) / 0.5;
    let onset = r["critical_speed"].as_f64().unwrap();
    assert!((onset / exact - 1.0).abs() < 1e-9, "{onset} vs {exact}");
    assert_eq!(r["amplitude"], 0.01);
    assert_eq!(r["reference"], "x");
    assert_eq!(r["bands"][0]["elements"][0]["element"], "x");
    assert_eq!(r["unresolved"].as_array().unwrap().len(), 0);
    // The linear scan (friction omitted) crosses where c0 − aV = 0, where Z(λ) of this one
    // coordinate vanishes exactly (its null vector is then any vector).
    let o = eom(&[&["stability", m, "--params", p][..], &scan].concat());
    assert!(o.status.success(), "{}", err(&o));
    assert!((result(&o)["critical_speed"].as_f64().unwrap() - 8.0).abs() < 1e-12);
    // Without its coordinate, or on a model without friction, it is refused by name.
    refused(&eom(&[&["stability", m, "--params", p, "--amplitude", "0.01"][..], &scan].concat()), "--of");
    refused(&eom(&[&["stability", m, "--params", p, "--amplitude", "0", "--of", "x"][..], &scan].concat()), "amplitude");
    refused(&eom(&[&["stability", m, "--params", p, "--amplitude", "0.01", "--of", "nope"][..], &scan].concat()), "nope");
    let ws = root().join("model_spec/models/wheelset_creep.eom");
    let wp =
        temp("ws_amp.toml", "m_w = 1777.55\nJ_w = 1179.6\nf11 = 1e7\nf22 = 1e7\nlambda = 0.2\nr0 = 0.4572\na0 = 0.75\nV = 10.0\nW = 0.0\n");
    let o = eom(&["stability", ws.to_str().unwrap(), "--params", wp.to_str().unwrap(), "--amplitude", "0.01", "--of", "y", "--no-plot"]);
    refused(&o, "has none: drop --amplitude");
}

#[test]
fn optimize_at_an_amplitude_takes_a_friction_magnitude_as_a_design_variable() {
    let model = root().join("tests/models/self_excited_friction.eom");
    let params = root().join("tests/models/self_excited_friction.toml");
    let (m, p) = (model.to_str().unwrap(), params.to_str().unwrap());
    let args = [
        "--vars",
        "F_c=0.1:2",
        "--vmin",
        "0",
        "--vmax",
        "40",
        "--step",
        "2",
        "--starts",
        "2",
        "--iters",
        "10",
        "--no-plot",
        "--format",
        "json",
    ];
    let o = eom(&[&["optimize", m, "--params", p, "--amplitude", "0.01", "--of", "x"][..], &args].concat());
    assert!(o.status.success(), "{}", err(&o));
    let r = result(&o);
    // V* = (c0 + 4F/(π ωn A))/a grows with F: the optimum is F at its upper bound.
    let (wn, a, amp) = (20.0, 0.5, 0.01);
    let onset = |f: f64| (4.0 + 4.0 * f / (std::f64::consts::PI * wn * amp)) / a;
    let got = r["optimum_speed"].as_f64().unwrap();
    assert!((got / onset(2.0) - 1.0).abs() < 1e-6, "{got} vs {}", onset(2.0));
    assert!((r["base_speed"].as_f64().unwrap() / onset(0.5) - 1.0).abs() < 1e-9);
    // The linear objective cannot see a friction magnitude and says so.
    let o = eom(&[&["optimize", m, "--params", p][..], &args].concat());
    refused(&o, "enters none of the model's matrices");
}

/// The wheelset set of tests/models with its conicity law replaced by `law` (TOML lines).
fn wheelset_law(name: &str, law: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("tests/models/hunting_wheelset.toml")).unwrap();
    let head = text.split("[lambda]").next().unwrap();
    temp(name, &format!("{head}{law}\n"))
}

#[test]
fn stability_at_amplitudes_draws_the_bifurcation_diagram() {
    let model = root().join("tests/models/hunting_wheelset.eom");
    let params = root().join("tests/models/hunting_wheelset.toml");
    let (m, p) = (model.to_str().unwrap(), params.to_str().unwrap());
    let scan = ["--vmin", "5", "--vmax", "150", "--step", "2.5", "--no-plot", "--format", "json"];
    let o = eom(&[&["stability", m, "--params", p, "--amplitudes", "0.002:0.008:4"][..], &scan].concat());
    assert!(o.status.success(), "{}", err(&o));
    let r = result(&o);
    assert_eq!(r["reference"], "y", "--of defaults to the law's coordinate");
    let points = r["branches"][0]["points"].as_array().unwrap();
    assert_eq!(r["branches"].as_array().unwrap().len(), 1);
    let stability: Vec<&str> = points.iter().map(|p| p["stability"].as_str().unwrap()).collect();
    assert_eq!(stability, ["unstable", "unstable", "stable", "stable"]);
    let lowest = r["nonlinear_critical_speed"].as_f64().unwrap();
    assert_eq!(lowest, points[1]["speed"].as_f64().unwrap());
    assert_eq!(r["nonlinear_critical_amplitude"], 0.004);
    assert!(lowest < r["linear_critical_speed"].as_f64().unwrap());
    assert_eq!(r["laws"][0]["parameter"], "lambda");
    assert_eq!(r["laws"][0]["table"][2], serde_json::json!([0.004, 0.3]));
    // A --set makes the parameter constant again: then nothing depends on amplitude.
    refused(
        &eom(&[&["stability", m, "--params", p, "--set", "lambda=0.2", "--amplitudes", "0.002:0.008:4"][..], &scan].concat()),
        "neither",
    );
    for bad in ["0.002:0.008", "0:0.008:4", "0.008:0.002:4", "0.002:0.008:1", "a:b:c"] {
        refused(&eom(&[&["stability", m, "--params", p, "--amplitudes", bad][..], &scan].concat()), "--amplitudes");
    }
    refused(&eom(&[&["stability", m, "--params", p, "--of", "y"][..], &scan].concat()), "--of states");
    // Stated in the yaw, the law of y is solved with each mode: listed with y's amplitude in it.
    let o = eom(&[&["stability", m, "--params", p, "--amplitudes", "0.002:0.008:4", "--of", "psi"][..], &scan].concat());
    assert!(o.status.success(), "{}", err(&o));
    let r = result(&o);
    let point = &r["branches"][0]["points"][0];
    assert_eq!(point["laws_in_mode"][0]["parameter"], "lambda");
    assert_eq!(point["laws_in_mode"][0]["of"], "y");
    let (x, value) = (point["laws_in_mode"][0]["amplitude"].as_f64().unwrap(), point["laws_in_mode"][0]["value"].as_f64().unwrap());
    let table = |a: f64| if a <= 0.002 { 0.1 + 0.01 * a / 0.002 * 2.0 } else { 0.12 + (0.3 - 0.12) * (a - 0.002) / 0.002 };
    assert!(x > 0.0 && x < 0.004 && (value / table(x) - 1.0).abs() < 1e-9, "λ {value} at {x} m of y");
    // The free motion with the instantaneous law.
    let o = eom(&[
        "time",
        m,
        "--params",
        p,
        "--set",
        "V=49.79",
        "--signal",
        "free",
        "--initial",
        "y=0.007",
        "--duration",
        "0.5",
        "--format",
        "json",
        "--no-plot",
    ]);
    assert!(o.status.success(), "{}", err(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["title"].as_str().unwrap().contains("instantaneous laws"));
    refused(&eom(&["time", m, "--params", p, "--signal", "free", "--initial", "nope=1", "--no-plot"]), "nope");
}

#[test]
fn a_bad_amplitude_law_names_its_line_column_and_fix() {
    let m = root().join("tests/models/hunting_wheelset.eom");
    let m = m.to_str().unwrap();
    let cases = [
        ("of = \"z\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1], [0.01, 0.2]]", "not a coordinate", 15),
        ("of = \"y\"\nunit = \"rad\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1], [0.01, 0.2]]", "write them in that unit", 16),
        ("of = \"y\"\nunit = \"m\"\ninterpolation = \"cubic\"\ntable = [[0.0, 0.1], [0.01, 0.2]]", "unknown interpolation", 17),
        ("of = \"y\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.01, 0.1], [0.0, 0.2]]", "increase strictly", 18),
        ("of = \"y\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1]]", "2 to", 18),
        ("of = \"y\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, \"x\"], [0.01, 0.2]]", "two numbers", 18),
        ("of = \"y\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1], [0.01, 0.2]]\nslope = 2", "unknown key `slope`", 19),
        ("unit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1], [0.01, 0.2]]", "`of` is missing", 14),
        (
            "of = \"y\"\nunit = \"m\"\nvalue_unit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 0.1], [0.01, 0.2]]",
            "the values are in `m`",
            17,
        ),
    ];
    for (i, (law, needle, line)) in cases.iter().enumerate() {
        let p = wheelset_law(&format!("law{i}.toml"), &format!("[lambda]\n{law}"));
        let o = eom(&["modes", m, "--params", p.to_str().unwrap()]);
        refused(&o, needle);
        assert!(err(&o).contains(&format!(":{line}:")) && err(&o).contains("[bad-law]"), "case {i}: line {line}: {}", err(&o));
    }
}

/// The C header carries a set's amplitude laws (table and instantaneous law, numbered):
/// a C program compiled against it (-Wall -Werror) reads the conicity at 5 mm from the
/// table and the kernel validates the set with it.
#[test]
fn the_c_header_carries_the_amplitude_laws() {
    let dir = std::env::temp_dir().join(format!("eom-export-laws-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (m, p) = ("tests/models/hunting_wheelset.eom", "tests/models/hunting_wheelset.toml");
    let out = dir.join("c");
    let o = eom(&["export", "c", m, "--params", p, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", err(&o));
    let header = std::fs::read_to_string(out.join("hunting_wheelset.h")).unwrap();
    assert!(
        header.contains("#define HUNTING_WHEELSET_NLAW 1")
            && header.contains("#define HUNTING_WHEELSET_LAW0_PARAM HUNTING_WHEELSET_P_lambda"),
        "{header}"
    );
    let rt = runtime::Runtime::load(&root().join(m)).unwrap();
    let file = runtime::params::load(&rt, &root().join(p)).unwrap();
    let g = file.laws[0].instantaneous();
    let line = header.lines().find(|l| l.contains("LAW0_INSTANTANEOUS[")).unwrap();
    let body = &line[line.find("= {").unwrap() + 3..line.rfind("};").unwrap()];
    let got: Vec<f64> = body.replace(['{', '}'], "").split(", ").map(|x| x.parse().unwrap()).collect();
    let want: Vec<f64> = g.iter().flat_map(|(a, v)| [*a, *v]).collect();
    assert_eq!(got, want, "the instantaneous law, shortest round-trip form");
    let main = r#"#include <stdio.h>
#include "hunting_wheelset.h"
static double law0(double a) {
    const double (*t)[2] = HUNTING_WHEELSET_LAW0_TABLE;
    int n = HUNTING_WHEELSET_LAW0_POINTS, i;
    if (a <= t[0][0]) return t[0][1];
    for (i = 1; i < n; i++) if (a < t[i][0]) return t[i-1][1] + (t[i][1] - t[i-1][1]) * (a - t[i-1][0]) / (t[i][0] - t[i-1][0]);
    return t[n-1][1];
}
int main(void) {
    double p[HUNTING_WHEELSET_NP];
    char msg[256];
    int i;
    for (i = 0; i < HUNTING_WHEELSET_NP; i++) p[i] = HUNTING_WHEELSET_DEFAULTS[i];
    p[HUNTING_WHEELSET_LAW0_PARAM] = law0(0.005);
    if (hunting_wheelset_validate(p, msg, sizeof msg) != 0) { puts(msg); return 1; }
    printf("%d %.17g %.17g\n", HUNTING_WHEELSET_LAW0_COORD, p[HUNTING_WHEELSET_LAW0_PARAM], HUNTING_WHEELSET_DEFAULTS[HUNTING_WHEELSET_LAW0_PARAM]);
    return 0;
}
"#;
    std::fs::write(dir.join("main.c"), main).unwrap();
    let cc = std::process::Command::new("cc")
        .current_dir(&dir)
        .args([
            "-std=c99",
            "-Wall",
            "-Werror",
            "main.c",
            "-Ic",
            "-Lc",
            "-l:libhunting_wheelset.a",
            "-lpthread",
            "-ldl",
            "-lm",
            "-o",
            "main",
        ])
        .output()
        .unwrap();
    assert!(cc.status.success(), "{}", String::from_utf8_lossy(&cc.stderr));
    let run = std::process::Command::new(dir.join("main")).output().unwrap();
    let printed = String::from_utf8_lossy(&run.stdout).trim().to_string();
    let numbers: Vec<f64> = printed.split(' ').map(|x| x.parse().unwrap()).collect();
    // The coordinate's index, the table at 5 mm as C reads it, the value at rest: as in Rust, bit for bit.
    assert_eq!(numbers, [0.0, file.laws[0].value(0.005), file.laws[0].at_rest()], "{printed}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An FMU's states q, s = q̇ − M⁻¹B1·u cannot follow a law on a parameter in M: refused by name.
#[test]
fn an_fmu_refuses_a_law_on_a_mass() {
    let p = wheelset_law(
        "law_mass.toml",
        "lambda = 0.1\n\n[m]\nof = \"y\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 1250.0], [0.01, 1300.0]]",
    );
    let text = std::fs::read_to_string(&p).unwrap().replace("m = 1250.0\n", "");
    std::fs::write(&p, text).unwrap();
    let out = p.with_extension("fmu");
    let o = eom(&["export", "fmu", "tests/models/hunting_wheelset.eom", "--params", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    refused(&o, "`m` enters M or B1");
    assert!(!out.exists());
}

/// A model may name a parameter `meta`: its number (or its law) is that parameter in a
/// parameter file, not the [meta] table.
#[test]
fn a_parameter_named_meta_is_a_parameter() {
    let m = temp("meta.eom", "model m { param meta: kg; param k: N/m; coord x: m; mass meta on x; spring k on x; }");
    let m = m.to_str().unwrap();
    let p = temp("meta.toml", "meta = 2.0\nk = 800.0\n");
    let o = eom(&["modes", m, "--params", p.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
    let f = result(&o)["undamped"][0]["frequency"].as_f64().unwrap();
    assert!((f - 20.0 / (2.0 * std::f64::consts::PI)).abs() < 1e-12, "{f}");
    let p = temp(
        "meta_law.toml",
        "k = 800.0\n[meta]\nof = \"x\"\nunit = \"m\"\ninterpolation = \"linear\"\ntable = [[0.0, 2.0], [0.01, 3.0]]\n",
    );
    let o = eom(&["modes", m, "--params", p.to_str().unwrap(), "--format", "json"]);
    assert!(o.status.success(), "{}", err(&o));
}
