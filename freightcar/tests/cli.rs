//! The `freightcar` binary: bundled data by default, named errors and exit code 2 for
//! bad parameter sets, never a partial result.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_freightcar")).args(args).output().expect("freightcar runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An error of the tool (`freightcar: error: …`) or of its argument parser (clap's
/// `error: …`, coloured on a terminal).
fn is_error(stderr: &str) -> bool {
    stderr.starts_with("freightcar: error:") || stderr.starts_with("error:")
}

fn data(name: &str) -> String {
    std::fs::read_to_string(format!("{}/data/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("freightcar-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A matrix of the matrices JSON as rows of numbers, in coordinate order.
fn json_matrix(v: &serde_json::Value, key: &str) -> Vec<Vec<f64>> {
    let rows = v["result"][key].as_array().unwrap();
    rows.iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect()
}

fn json_param(v: &serde_json::Value, name: &str) -> Option<f64> {
    v["result"]["params"].as_array()?.iter().find(|r| r["name"] == name)?["value"].as_f64()
}

/// A command's JSON `result`.
fn result(o: &Output) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_str(&stdout(o)).expect("valid JSON");
    v["result"].clone()
}

#[test]
fn matrices_json_is_the_bundled_loaded_car() {
    let o = run(&["matrices", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    assert!(v["title"].as_str().unwrap().starts_with("freight_car_13dof"));
    let coords: Vec<&str> = v["result"]["coords"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert_eq!(coords.len(), 13);
    assert_eq!((coords[0], coords[12]), ("y_sf", "alpha"));
    let inputs: Vec<&str> = v["result"]["inputs"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert_eq!((inputs.len(), inputs[23]), (24, "F16a"));
    assert_eq!(json_param(&v, "m_s"), Some(4815.1));
    for key in ["M", "C", "K"] {
        let m = json_matrix(&v, key);
        assert_eq!(m.len(), 13);
        for (i, row) in m.iter().enumerate() {
            assert_eq!(row.len(), 13);
            for (j, x) in row.iter().enumerate() {
                assert_eq!(*x, m[j][i], "{key} symmetric at {i},{j}");
            }
        }
    }
    for key in ["B0", "B1"] {
        let b = json_matrix(&v, key);
        assert!(b.len() == 13 && b.iter().all(|r| r.len() == 24));
    }
    // Row y_sf of B0: F9f − F10f + F11f − F12f (eq. 96).
    let b0 = json_matrix(&v, "B0");
    assert_eq!((b0[0][8], b0[0][9]), (1.0, -1.0));
}

#[test]
fn params_file_and_text_format() {
    let p = temp_file("empty.toml", &data("empty_100t.toml"));
    let o = run(&["matrices", "--params", p.to_str().unwrap(), "--format", "table"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("\nB1\n") && out.contains("theta_f"), "{out}");
    let json = run(&["matrices", "--params", p.to_str().unwrap(), "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    assert_eq!(json_param(&v, "h"), Some(0.9));
}

fn rejected(text: &str, kind: &str, mention: &str) {
    let p = temp_file(&format!("{kind}.toml"), text);
    let o = run(&["matrices", "--params", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "no partial result");
    let e = stderr(&o);
    assert!(e.contains(&format!("[{kind}]")) && e.contains(mention), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn bad_parameter_sets_are_named_errors() {
    let good = data("loaded_100t.toml");
    rejected(&good.replacen("K_lf = ", "K_lff = ", 1), "unknown-key", "K_lff");
    rejected(&good.replacen("K_lf = 3.2e6", "", 1), "missing-keys", "K_lf");
    rejected(&good.replacen("K_lf = 3.2e6", "K_lf = \"stiff\"", 1), "not-a-number", "K_lf");
    rejected(&good.replacen("K_lf = 3.2e6", "K_lf = inf", 1), "not-finite", "K_lf");
    rejected(&good.replacen("K_lf = 3.2e6", "K_lf = nan", 1), "not-finite", "K_lf");
    rejected(&good.replacen("l = 12.5", "l = 13.5", 1), "invalid", "x_f + x_a == l");
    rejected(&good.replacen("m_s = ", "m_s = -", 1), "invalid", "mass matrix is not positive definite");
    rejected(&good.replacen("K_lf = 3.2e6", "K_lf = = 3", 1), "syntax", "not valid TOML");
    rejected(&good.replacen("name = \"loaded_100t\"", "name = 3", 1), "bad-meta", "name");
    rejected(&format!("{good}K_lf = 1.0\n"), "bad-meta", "before the [meta] table");
}

#[test]
fn argument_errors_exit_2() {
    for args in [
        &["matrices", "--format", "xml"][..],
        &["matrices", "--params"],
        &["frobnicate"],
        &[],
        &["matrices", "--params", "/no/such/file.toml"],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(o.stdout.is_empty());
        // No command at all: the usage, on stderr.
        assert!(is_error(&stderr(&o)) || (args.is_empty() && stderr(&o).contains("Usage: freightcar")), "{}", stderr(&o));
    }
}

#[test]
fn bundled_sets_load_and_validate() {
    use kernels::generated::freight_car_13dof::Kernel;
    for (name, text) in freightcar::data::BUNDLED {
        let f = runtime::params::parse(&analysis::Generated::<Kernel>::new(), text, name).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(f.name, name);
        assert!(!f.description.is_empty() && f.sources.len() >= 2, "{name}: describe and cite");
    }
}

fn plot_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("freightcar-plots-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn analysis_commands_run_on_bundled_data_and_write_plots() {
    for (cmd, extra) in [
        ("modes", &[][..]),
        ("frf", &["--input", "z1,z2", "--output", "z_f,theta_f", "--points", "60"][..]),
        ("track", &["--class", "3", "--speed", "15", "--points", "80"][..]),
        ("speed-sweep", &["--steps", "30"][..]),
        ("time", &["--duration", "1.5", "--dt", "0.005"][..]),
    ] {
        let dir = plot_dir(cmd);
        let prefix = dir.join(cmd);
        let mut args = if cmd == "modes" { vec![cmd] } else { vec![cmd, "--plot", prefix.to_str().unwrap()] };
        args.extend_from_slice(extra);
        let o = run(&args);
        assert!(o.status.success(), "{cmd}: {}", stderr(&o));
        assert!(!o.stdout.is_empty(), "{cmd} prints its result");
        if cmd != "modes" {
            // The track response draws one chart per unit: every output is plotted.
            let prefixes: Vec<std::path::PathBuf> = if cmd == "track" {
                ["vertical", "roll", "deflection"].iter().map(|s| dir.join(format!("{cmd}-{s}"))).collect()
            } else {
                vec![prefix.clone()]
            };
            for (prefix, ext) in prefixes.iter().flat_map(|p| [(p, "svg"), (p, "png")]) {
                let f = prefix.with_extension(ext);
                let len = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
                assert!(len > 1000, "{cmd}: {} written ({len} bytes)", f.display());
            }
        }
    }
}

#[test]
fn analysis_outputs_parse() {
    let v = result(&run(&["modes", "--format", "json"]));
    assert_eq!(v["undamped"].as_array().unwrap().len(), 13);
    assert_eq!(v["units"]["frequency"], "Hz");
    assert!(v["damped"].as_array().unwrap().iter().any(|m| m["description"].as_str().unwrap().starts_with("bounce: ")));
    let v = result(&run(&["frf", "--format", "json", "--no-plot", "--points", "10"]));
    assert_eq!(v["frequencies"].as_array().unwrap().len(), 10);
    let pairs = v["pairs"].as_array().unwrap();
    assert_eq!(pairs.len(), 2, "re, im, magnitude, phase of 2 pairs");
    for p in pairs {
        assert!(["re", "im", "magnitude", "phase"].iter().all(|k| p[k].as_array().unwrap().len() == 10), "{p}");
    }
    assert_eq!(pairs.iter().find(|p| p["row"] == "theta_f" && p["input"] == "z1").unwrap()["unit"], "rad/m");
    let v = result(&run(&["speed-sweep", "--format", "json", "--no-plot", "--steps", "20"]));
    assert!(v["peak_roll"].as_f64().unwrap() > 0.0 && v["units"]["peak_roll"] == "deg");
    let v = result(&run(&["track", "--format", "json", "--no-plot", "--points", "5"]));
    assert_eq!(v["outputs"].as_array().unwrap().len(), 9);
    let o = run(&["modes", "--format", "json", "--no-plot"]);
    assert!(o.status.success(), "--no-plot is accepted everywhere");
    // Two CSV blocks: "# rms" with 9 outputs, a blank line, "# psd" with 5 frequencies.
    let o = run(&["track", "--format", "csv", "--no-plot", "--points", "5"]);
    assert_eq!(stdout(&o).lines().count(), (1 + 1 + 9) + 1 + (1 + 1 + 5), "{}", stdout(&o));
    let o = run(&["time", "--no-plot", "--duration", "0.1", "--dt", "0.01", "--format", "csv"]);
    assert_eq!(stdout(&o).lines().count(), 12);
}

#[test]
fn analysis_argument_errors_exit_2() {
    for args in [
        &["frf", "--input", "z9"][..],
        &["frf", "--output", "nope"],
        &["frf", "--from", "-1"],
        &["frf", "--points", "1"],
        &["track", "--class", "7"],
        &["track", "--speed", "0"],
        &["speed-sweep", "--from", "10", "--to", "5"],
        &["time", "--dt", "nan"],
        &["modes", "--frobnicate", "1"],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty(), "{args:?}");
        assert!(is_error(&stderr(&o)), "{args:?}: {}", stderr(&o));
    }
}

#[test]
fn stability_and_study_run_on_bundled_data_and_write_plots() {
    let dir = plot_dir("stability");
    let prefix = dir.join("stability");
    let o = run(&["stability", "--vmax", "30", "--step", "1", "--format", "json", "--plot", prefix.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    let vc = v["critical_speed"].as_f64().expect("the bundled loaded car has a critical speed below 30 m/s");
    assert_eq!(v["units"]["critical_speed"], "m/s");
    assert!(vc > 1.0 && vc < 30.0);
    for p in ["stability.png", "stability.svg", "stability-locus.png", "stability-locus.svg"] {
        assert!(std::fs::metadata(dir.join(p)).map(|m| m.len()).unwrap_or(0) > 1000, "{p}");
    }
    let prefix = dir.join("study");
    let o = run(&[
        "study",
        "--param",
        "K_bf",
        "--from",
        "1e6",
        "--to",
        "4e6",
        "--steps",
        "4",
        "--vmax",
        "30",
        "--format",
        "csv",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let study = out.split("\n\n").next().unwrap();
    assert_eq!(study.lines().count(), 6, "{out}");
    assert!(study.starts_with("# study\nK_bf (N*m/rad),critical_speed (m/s),critical_speed_mph (mph)"), "{out}");
    assert!(out.contains("# bands\nK_bf (N*m/rad),from (m/s),to (m/s),class"), "{out}");
    assert!(std::fs::metadata(prefix.with_extension("svg")).map(|m| m.len()).unwrap_or(0) > 1000);
    // Several parameters can move together; stiffer centerplates raise the critical speed.
    let o = run(&[
        "study",
        "--param",
        "K_cf,K_ca",
        "--from",
        "1e5",
        "--to",
        "5e6",
        "--steps",
        "2",
        "--vmax",
        "40",
        "--format",
        "json",
        "--no-plot",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    let rows: Vec<f64> = v["values"].as_array().unwrap().iter().map(|r| r["critical_speed"].as_f64().unwrap()).collect();
    assert!(v["parameter"] == "K_cf+K_ca" && v["unit"] == "N*m/rad" && rows.len() == 2 && rows[1] > rows[0], "{v}");
}

/// The bundled loaded car as the stability command reports it: bands in speed order,
/// each inner one closed, every band classed, the body-hunting bands bounded, and the
/// first onset the first band's.
#[test]
fn the_loaded_car_has_classified_bands() {
    let o = run(&["stability", "--format", "json", "--no-plot"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    let bands = v["bands"].as_array().unwrap();
    assert!(bands.len() >= 2, "{bands:?}");
    let mut last = 0.0;
    for (k, b) in bands.iter().enumerate() {
        let from = b["from"].as_f64().expect("the loaded car is stable at 1 m/s");
        assert!(from > last, "bands in order: {bands:?}");
        let class = b["class"].as_str().unwrap();
        assert!(["body hunting", "truck hunting"].contains(&class), "{class}");
        let share = b["body_share"].as_f64().unwrap();
        assert_eq!(class == "body hunting", share >= 0.5, "class follows the body share: {b}");
        match b["to"].as_f64() {
            Some(to) => last = to,
            None => assert_eq!(k, bands.len() - 1, "only the last band may be unbounded"),
        }
        assert!(b["wavelength"].as_f64().unwrap() > 0.0 && b["frequency"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(v["critical_speed"], bands[0]["from"]);
    assert_eq!(v["units"]["truck_hunting_speed"], "m/s");
}

#[test]
fn stability_argument_errors_exit_2() {
    for args in [
        &["study", "--from", "1", "--to", "2"][..],
        &["study", "--param", "nope", "--from", "1", "--to", "2"],
        &["study", "--param", "x_f", "--from", "1", "--to", "2", "--steps", "3"],
        &["stability", "--car", "heavy"],
        &["stability", "--vmin", "0"],
        &["stability", "--creep", "/no/such.toml"],
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    // A creep file that repeats a car parameter is told where it belongs.
    let p = temp_file("creep_bad.toml", &format!("{}K_lf = 1.0\n", data("creep_loaded_100t.toml").replace("[meta]", "[other]")));
    let o = run(&["stability", "--creep", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let p = temp_file("creep_dup.toml", &format!("K_lf = 1.0\n{}", data("creep_loaded_100t.toml")));
    let o = run(&["stability", "--creep", p.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("belongs in the base set"), "{}", stderr(&o));
}

/// Inputs found by a hostile user: each is a named error with exit code 2 and nothing on
/// stdout, never a hang, a NaN or an infinity printed with exit 0.
#[test]
fn hostile_analysis_inputs_are_named_errors() {
    let car = data("loaded_100t.toml");
    assert!(car.contains("m_s = 4815.10 "), "the bundled file changed; update this test");
    let subnormal = temp_file("subnormal.toml", &car.replace("m_s = 4815.10 ", "m_s = 5e-324 "));
    let tiny = temp_file("tiny.toml", &car.replace("m_s = 4815.10 ", "m_s = 1e-12 "));
    let sub = subnormal.to_str().unwrap();
    let creep = format!("{}/data/creep_loaded_100t.toml", env!("CARGO_MANIFEST_DIR"));
    let cases: [(&[&str], &str); 5] = [
        (&["modes", "--params", sub, "--no-plot"], "not a finite, normal number"),
        (&["stability", "--params", sub, "--creep", &creep, "--no-plot"], "not a finite, normal number"),
        (&["modes", "--params", tiny.to_str().unwrap(), "--no-plot"], "nearly singular"),
        (
            &["study", "--param", "K_cf", "--from", "1e5", "--to", "1e6", "--steps", "2", "--vmax", "1e12", "--no-plot"],
            "more than 100000 speeds",
        ),
        (&["track", "--speed", "1e300", "--no-plot"], "not finite"),
    ];
    for (args, says) in cases {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty(), "{args:?} printed {}", stdout(&o));
    }
}

/// Arguments that ran and should not have: a study of the speed itself, an empty list, a
/// car set of the user's own silently given the bundled car's creep set.
#[test]
fn study_and_stability_refuse_ambiguous_arguments() {
    let empty = temp_file("empty_car.toml", &data("empty_100t.toml"));
    let cases: [(&[&str], &str); 3] = [
        (&["study", "--param", "V", "--from", "10", "--to", "20", "--no-plot"], "the speed is what the study scans"),
        (&["study", "--param", ",", "--from", "1", "--to", "2", "--no-plot"], "at least one parameter"),
        (&["stability", "--params", empty.to_str().unwrap(), "--no-plot"], "needs its creep set"),
    ];
    for (args, says) in cases {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

/// `--plot DIR/run.v2` writes `run.v2.svg` and `run.v2.png` (the extension appended), and a
/// command that fails leaves no directory behind.
#[test]
fn plots_keep_their_prefix_and_failures_leave_nothing() {
    let dir = std::env::temp_dir().join(format!("freightcar-plots-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let prefix = dir.join("run.v2");
    let o = run(&["frf", "--plot", prefix.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for ext in ["svg", "png"] {
        assert!(dir.join(format!("run.v2.{ext}")).is_file(), "run.v2.{ext}");
    }
    let names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 2, "no temporary file is left: {names:?}");
    let failed = dir.join("never");
    let o = run(&["frf", "--input", "nosuch", "--plot", failed.join("x").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!failed.exists(), "a failed command left {}", failed.display());
    let _ = std::fs::remove_dir_all(&dir);
}

/// clap: every command answers --help and -h with exit 0, --version works, `--opt=value`
/// is accepted, a repeated option and a misspelt one are named as such.
#[test]
fn every_command_answers_help_and_names_argument_mistakes() {
    for cmd in ["matrices", "modes", "frf", "track", "speed-sweep", "time", "stability", "study", "completions"] {
        for flag in ["--help", "-h"] {
            let o = run(&[cmd, flag]);
            assert!(o.status.success() && stdout(&o).contains("Usage: freightcar"), "{cmd} {flag}: {}", stderr(&o));
        }
    }
    assert!(run(&["--version"]).status.success());
    let o = run(&["matrices", "--format=json"]);
    assert!(o.status.success() && stdout(&o).starts_with('{'), "{}", stderr(&o));
    let o = run(&["modes", "--format", "json", "--format", "table"]);
    assert!(o.status.code() == Some(2) && stderr(&o).contains("cannot be used multiple times"), "{}", stderr(&o));
    let o = run(&["frf", "--poitns", "10"]);
    assert!(o.status.code() == Some(2) && stderr(&o).contains("'--points'"), "{}", stderr(&o));
}

/// `freightcar frf … | head -1`: the closed pipe ends the tool quietly (the output, some
/// MB, is far more than a pipe buffers).
#[test]
fn a_closed_pipe_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_freightcar"))
        .args(["frf", "--points", "20000", "--no-plot"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

/// A negative stiffness is legal (a destabilising spring is a model) but said on stderr;
/// a creep file's `[meta]` is checked as strictly as a car file's.
#[test]
fn negative_springs_are_said_and_creep_meta_is_strict() {
    let car = data("loaded_100t.toml");
    assert!(car.contains("K_lf = 3.2e6 "), "the bundled file changed; update this test");
    let negative = temp_file("negative.toml", &car.replace("K_lf = 3.2e6 ", "K_lf = -3.2e6 "));
    let o = run(&["modes", "--params", negative.to_str().unwrap()]);
    assert!(stderr(&o).contains("warning") && stderr(&o).contains("`K_lf` = -3200000 N/m is negative"), "{}", stderr(&o));
    let creep = data("creep_loaded_100t.toml").replace("[meta]", "[meta]\nsoruces = [\"typo\"]");
    let creep = temp_file("creep_typo.toml", &creep);
    let car_file = temp_file("car.toml", &car);
    let o = run(&["stability", "--params", car_file.to_str().unwrap(), "--creep", creep.to_str().unwrap(), "--no-plot"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("unknown key `soruces`"), "{}", stderr(&o));
}

/// Every column of the frf and time CSV names its unit.
#[test]
fn csv_headers_name_their_units() {
    let frf = stdout(&run(&["frf", "--points", "2", "--no-plot", "--format", "csv"]));
    let head = frf.lines().next().unwrap();
    assert!(head.split(',').all(|c| c.ends_with(')')), "{head}");
    assert!(head.contains("z_f/z1_magnitude (m/m)") && head.contains("theta_f/z1_phase (deg)"), "{head}");
    let time = stdout(&run(&["time", "--duration", "0.01", "--no-plot", "--format", "csv"]));
    let head = time.lines().next().unwrap();
    assert!(head.starts_with("t (s),y_sf (m),") && head.contains("psi_c (rad)"), "{head}");
}

/// A negative design value is the model's to judge, and a set already unstable at the
/// lowest speed says so instead of passing v_min off as its critical speed.
#[test]
fn study_says_when_a_set_is_unstable_from_the_lowest_speed() {
    let o = run(&[
        "study",
        "--param",
        "K_bf",
        "--from",
        "-1e9",
        "--to",
        "1e6",
        "--steps",
        "2",
        "--vmax",
        "20",
        "--format",
        "json",
        "--no-plot",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    let rows = v["values"].as_array().unwrap();
    assert_eq!(rows[0]["status"], "unstable already at 1 m/s", "{rows:?}");
    assert_eq!(rows[1]["status"], "onset", "{rows:?}");
}

/// `optimize` on a clean clone: the bundled loaded car, two design variables, a short
/// run; the report lists the design within its bounds, the body-damping constraint, every
/// start, and the plot is written. Bad design variables are named errors.
#[test]
fn optimize_runs_on_the_bundled_car_and_writes_its_plot() {
    let dir = plot_dir("optimize");
    let prefix = dir.join("optimize");
    let o = run(&[
        "optimize",
        "--vars",
        "K_bf,C_lf=1e4:2e5",
        "--starts",
        "2",
        "--iters",
        "3",
        "--vmax",
        "45",
        "--format",
        "json",
        "--plot",
        prefix.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    assert_eq!(v["objective"], "hunting speed (first onset of instability)");
    // The base design's first onset is its body hunting at 5.4 m/s, inside the operating range.
    assert!(v["base_speed"].as_f64().unwrap() < 10.0, "{v}");
    assert!(v["constraints"][0]["base"].as_f64().unwrap() < 0.0, "{v}");
    let design = v["design"].as_array().unwrap();
    assert_eq!(design.len(), 2);
    for d in design {
        let (x, lo, hi) = (d["optimum"].as_f64().unwrap(), d["lower"].as_f64().unwrap(), d["upper"].as_f64().unwrap());
        assert!(lo <= x && x <= hi, "{d}");
        assert!(d["d_speed_d_variable"].as_f64().unwrap().is_finite());
    }
    assert_eq!(design[1]["lower"].as_f64(), Some(1e4));
    assert_eq!(v["constraints"].as_array().unwrap().len(), 1);
    assert_eq!(v["runs"].as_array().unwrap().len(), 2);
    for p in ["optimize.svg", "optimize.png"] {
        assert!(std::fs::metadata(dir.join(p)).map(|m| m.len()).unwrap_or(0) > 1000, "{p}");
    }
    for (args, needle) in [
        (&["optimize", "--vars", "nope", "--no-plot"][..], "unknown parameter `nope`"),
        (&["optimize", "--vars", "V", "--no-plot"], "the speed is what the scans vary"),
        (&["optimize", "--vars", "K_bf=5:1", "--no-plot"], "LO < HI"),
        (&["optimize", "--vars", "D_f", "--no-plot"], "give bounds"),
        (&["optimize", "--vars", "K_bf", "--operating", "30:1", "--no-plot"], "--operating"),
        (&["optimize", "--vars", "K_bf", "--starts", "0", "--no-plot"], "--starts"),
        (&["optimize", "--vars", "K_bf", "--operating", "1:5e4", "--no-plot"], "narrow it"),
        (&["optimize", "--vars", "K_bf", "--rms-max", "-1", "--no-plot"], "must be positive"),
        (&["optimize", "--vars", "K_bf", "--rms-max", "1", "--rms-class", "9", "--no-plot"], "track class"),
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(o.stdout.is_empty() && stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

/// The car's wheels or a roll coordinate given twice are refused by name (issue 23, item 3).
#[test]
fn wheels_and_roll_coordinates_given_twice_are_refused() {
    for (args, says) in [
        (&["track", "--no-plot", "--wheels", "z1@0:left,z1@0:right"][..], "`z1` is given twice"),
        (&["speed-sweep", "--no-plot", "--roll", "theta_f,theta_f"], "--roll: `theta_f` is given twice"),
        (&["stability", "--no-plot", "--body", "psi_c,psi_c"], "--body: `psi_c` is given twice"),
    ] {
        let o = run(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

/// Where two truck modes veer (max Re λ jumps by 0.0035 1/s within 0.01 m/s at this
/// design, the optimizer's), the crossing is the same whatever the scan: found by the
/// rank of Re λ, not by tracking the nearest root, which jumped to the neighbour (38.08
/// on a fine grid, the next crossing 38.2877 on the default one).
#[test]
fn a_crossing_between_veering_modes_does_not_depend_on_the_scan() {
    let design = [
        "--set",
        "K_bf=4634771.939477096",
        "--set",
        "K_cf=104957.7446410026",
        "--set",
        "C_lf=127234.70876997757",
        "--set",
        "C_cf=133194.83678034804",
        "--set",
        "K_lf=1332445.1169818852",
    ];
    let first = |scan: &[&str]| {
        let mut args = vec!["stability", "--no-plot", "--format", "json"];
        args.extend(design);
        args.extend(scan);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r = result(&o);
        let c = r["crossings"].as_array().unwrap().iter().find(|c| c["speed"].as_f64().unwrap() > 38.0).cloned().unwrap();
        (c["speed"].as_f64().unwrap(), c["slope"].as_f64().unwrap())
    };
    let default = first(&[]);
    for scan in [&["--vmin", "37.9", "--vmax", "38.4", "--step", "0.01"][..], &["--tol", "1e-9"], &["--step", "0.25"]] {
        let (v, slope) = first(scan);
        assert!((v - default.0).abs() < 1e-6, "{scan:?}: {v} vs {}", default.0);
        assert!((slope - default.1).abs() < 1e-3 * default.1.abs(), "{scan:?}: slope {slope} vs {}", default.1);
    }
    assert!((default.0 - 38.0859).abs() < 1e-3, "{default:?}");
}

#[test]
fn the_friction_car_linearises_its_friction_in_every_command_that_can() {
    // Track: the same outputs as the viscous car, and every friction element with its
    // consistent damper; the wedges slide, their damper is sqrt(2/π)·F/σ_v.
    let o = run(&["track", "--friction", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    let elements = v["friction"].as_array().unwrap();
    assert_eq!(elements.len(), 10);
    assert_eq!(elements[0]["label"], "wedges_left_f");
    let (c, s) = (elements[0]["equivalent_damping"].as_f64().unwrap(), elements[0]["rms_rate"].as_f64().unwrap());
    assert!((c * s - (2.0 / std::f64::consts::PI).sqrt() * 8.0e3).abs() < 1e-6 * c * s, "{c} {s}");
    assert_eq!(v["outputs"].as_array().unwrap().len(), 9);
    // The describing function names each element's state.
    let o = run(&["frf", "--friction", "--car", "empty", "--amplitude", "0.02", "--points", "3", "--no-plot", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    assert_eq!(v["friction"]["elements"].as_array().unwrap().len(), 10);
    // The speed commands run the creep car with friction: stability at an amplitude sees
    // the friction; the linear scans say that they omit it, and refuse a friction
    // magnitude as a study or design variable by name.
    let o = run(&[
        "stability",
        "--friction",
        "--car",
        "empty",
        "--amplitude",
        "0.01",
        "--of",
        "y_sf",
        "--vmin",
        "10",
        "--vmax",
        "16",
        "--no-plot",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = result(&o);
    let onset = v["critical_speed"].as_f64().unwrap();
    assert!(onset > 10.0 && onset < 16.0, "{onset}");
    assert_eq!(v["bands"][0]["elements"].as_array().unwrap().len(), 10);
    let o = run(&["stability", "--friction", "--vmax", "3", "--no-plot"]);
    assert!(o.status.success() && stdout(&o).lines().next().unwrap_or("").contains("10 friction element(s) omitted"), "{}", stdout(&o));
    for cmd in [&["study", "--param", "F_vf", "--from", "1e3", "--to", "2e4"][..], &["optimize", "--vars", "M_cf=1e4:3e4"]] {
        let o = run(&[cmd, &["--friction"]].concat());
        assert!(
            !o.status.success() && is_error(&stderr(&o)) && stderr(&o).contains("enters none of the model's matrices"),
            "{cmd:?}: {}",
            stderr(&o)
        );
    }
}

/// `--conicity new|worn` picks the bundled creep set whose λ is a table of the fore truck's
/// lateral amplitude: the linear scans take it at rest (the table's first value), and it is
/// refused where there is no creep set or beside --creep.
#[test]
fn the_conicity_tables_are_bundled_creep_sets() {
    let o = run(&["stability", "--conicity", "worn", "--vmin", "1", "--vmax", "3", "--no-plot", "--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (args, needle) in [
        (&["frf", "--conicity", "worn"][..], "--conicity is the creep set's"),
        (
            &["stability", "--conicity", "new", "--creep", "freightcar/data/creep_loaded_100t.toml"][..],
            "--conicity chooses a bundled creep set",
        ),
    ] {
        let o = run(args);
        assert!(!o.status.success() && stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    // The tables read as laws of y_sf whose value at rest is the constant set's λ (0.2) for worn wheels.
    let rt = runtime::Runtime::from_text("creep.eom", freightcar::data::CREEP_FRICTION_MODEL).unwrap();
    let car = runtime::Runtime::from_text("car.eom", freightcar::data::FRICTION_MODEL).unwrap();
    let base = runtime::params::parse(&car, freightcar::data::FRICTION_LOADED_100T, "car").unwrap();
    for (text, at_rest) in [(freightcar::data::CREEP_LOADED_100T_WORN, 0.2), (freightcar::data::CREEP_EMPTY_100T_NEW, 0.05)] {
        let f = runtime::params::read_layered((&car, &base), &rt, (text, "table")).unwrap();
        assert_eq!(f.laws.len(), 1);
        assert_eq!((f.laws[0].name.as_str(), f.laws[0].of.as_str(), f.laws[0].at_rest()), ("lambda", "y_sf", at_rest));
    }
}

/// A machine-readable run writes no file it was not asked for: with `--format json` the
/// default plot directory is not written (it was, into the working directory).
#[test]
fn a_json_run_writes_no_default_plots() {
    let dir = std::env::temp_dir().join(format!("freightcar-json-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_freightcar")).args(["frf", "--format", "json"]).current_dir(&dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("freightcar-plots").exists(), "a JSON run wrote freightcar-plots/");
    let o = Command::new(env!("CARGO_BIN_EXE_freightcar")).args(["frf", "--points", "3"]).current_dir(&dir).output().unwrap();
    assert!(o.status.success() && dir.join("freightcar-plots").exists(), "a run for people still gets its plots");
    let _ = std::fs::remove_dir_all(&dir);
}
