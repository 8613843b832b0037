//! The C path: `eom export c` (the `export` crate) for the bundled car writes a header and a C-ABI
//! library; a C program compiled with `cc` against them validates the loaded 100-ton car,
//! assembles its matrices, a derivative, its outputs, and prints every value's bits, which
//! must equal the Rust kernel's bit for bit. A bad parameter set comes back as the
//! kernel's message; NULL pointers are refused.

use kernels::generated::freight_car_13dof as car;
use std::fmt::Write as _;
use std::process::Command;

fn c_program(values: &[f64]) -> String {
    let vals: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
    let mut s = String::from(
        "#include <stdio.h>\n#include <string.h>\n#include <stdint.h>\n#include \"freight_car_13dof.h\"\n\n\
         static void dump(const char *tag, const double *x, size_t n) {\n    printf(\"%s\", tag);\n    for (size_t i = 0; i < n; i++) {\n        uint64_t b;\n        memcpy(&b, &x[i], 8);\n        printf(\" %016llx\", (unsigned long long)b);\n    }\n    printf(\"\\n\");\n}\n\n\
         int main(void) {\n",
    );
    // Exact values through hexadecimal bits: no decimal round trip.
    let bits: Vec<String> = values.iter().map(|v| format!("0x{:016x}ULL", v.to_bits())).collect();
    let _ = writeln!(s, "    /* {} */", vals.join(", "));
    let _ = writeln!(s, "    const uint64_t bits[FREIGHT_CAR_13DOF_NP] = {{{}}};", bits.join(", "));
    s.push_str(
        "    double p[FREIGHT_CAR_13DOF_NP];\n    memcpy(p, bits, sizeof p);\n\
         enum { N = FREIGHT_CAR_13DOF_N, NU = FREIGHT_CAR_13DOF_NU, NY = FREIGHT_CAR_13DOF_NY };\n\
         static double m[N * N], c[N * N], k[N * N], b0[N * NU], b1[N * NU], cq[NY * N], cv[NY * N], ca[NY * N], d[NY * NU];\n\
         char msg[256];\n\
         printf(\"validate %d\\n\", freight_car_13dof_validate(p, msg, sizeof msg));\n\
         if (freight_car_13dof_assemble(p, m, c, k, b0, b1) != 0) return 2;\n\
         dump(\"m\", m, N * N); dump(\"c\", c, N * N); dump(\"k\", k, N * N); dump(\"b0\", b0, N * NU); dump(\"b1\", b1, N * NU);\n\
         if (freight_car_13dof_assemble_derivative(p, FREIGHT_CAR_13DOF_P_K_lf, m, c, k, b0, b1) != 0) return 3;\n\
         dump(\"dk\", k, N * N);\n\
         if (freight_car_13dof_assemble_outputs(p, cq, cv, ca, d) != 0) return 4;\n\
         dump(\"cq\", cq, NY * N); dump(\"ca\", ca, NY * N); dump(\"d\", d, NY * NU);\n\
         printf(\"names %s %s %s %s %d\\n\", freight_car_13dof_param_name(FREIGHT_CAR_13DOF_P_K_lf), freight_car_13dof_coord_name(FREIGHT_CAR_13DOF_Q_z_f), freight_car_13dof_input_name(FREIGHT_CAR_13DOF_U_F9f), freight_car_13dof_output_name(FREIGHT_CAR_13DOF_Y_acc_centre), freight_car_13dof_param_name(FREIGHT_CAR_13DOF_NP) == NULL);\n\
         p[FREIGHT_CAR_13DOF_P_m_c] = -1.0;\n\
         int bad = freight_car_13dof_validate(p, msg, sizeof msg);\n\
         printf(\"invalid %d %s\\n\", bad, msg);\n\
         printf(\"null %d %d\\n\", freight_car_13dof_validate(NULL, msg, sizeof msg), freight_car_13dof_assemble(p, NULL, c, k, b0, b1));\n\
         printf(\"build %d\\n\", strcmp(FREIGHT_CAR_13DOF_BUILD_ID, freight_car_13dof_build_id()) == 0);\n\
         return 0;\n}\n",
    );
    s
}

/// `eom export c` of a model file without defaults, as the command runs it.
fn emit(model: &std::path::Path, dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>, String> {
    let c = model_spec::compile_path(model).map_err(|r| r.render_plain())?;
    export::c::emit(&c, &model.display().to_string(), None, dir, &[model]).map_err(|e| e.to_string())
}

fn bits(x: &[f64]) -> String {
    x.iter().map(|v| format!(" {:016x}", v.to_bits())).collect()
}

#[test]
fn a_c_program_gets_the_rust_kernels_matrices_bit_for_bit() {
    let root = xtask::workspace_root();
    let dir = root.join("target/c_embedding");
    let _ = std::fs::remove_dir_all(&dir);
    let files = emit(&root.join("model_spec/models/freight_car_13dof.eom"), &dir).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(files.len(), 3, "{files:?}");
    let p = freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded_100t").unwrap();
    let values = p.to_array();
    std::fs::write(dir.join("main.c"), c_program(&values)).unwrap();
    let exe = dir.join("main");
    let cc = Command::new("cc")
        .current_dir(&dir)
        .args(["-std=c99", "-O2", "-Wall", "-Werror", "-ffp-contract=off", "main.c", "-o"])
        .arg(&exe)
        .args(["-L.", "-l:libfreight_car_13dof.a", "-lpthread", "-ldl", "-lm"])
        .output()
        .expect("cc runs");
    assert!(cc.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&cc.stderr));
    let run = Command::new(&exe).output().expect("the C program runs");
    assert!(run.status.success(), "the C program failed: {run:?}");
    let out = String::from_utf8_lossy(&run.stdout).into_owned();
    let line =
        |tag: &str| out.lines().find(|l| l.split(' ').next() == Some(tag)).unwrap_or_else(|| panic!("no `{tag}` in\n{out}")).to_string();

    // The Rust kernel on the same values.
    assert_eq!(p.validate(), Ok(()));
    assert_eq!(line("validate"), "validate 0");
    let mut x = car::Matrices::zeros();
    car::assemble(&p, &mut x);
    for (tag, m) in [
        ("m", x.m.as_flattened()),
        ("c", x.c.as_flattened()),
        ("k", x.k.as_flattened()),
        ("b0", x.b0.as_flattened()),
        ("b1", x.b1.as_flattened()),
    ] {
        assert_eq!(line(tag), format!("{tag}{}", bits(m)), "{tag} differs");
    }
    let mut dx = car::Matrices::zeros();
    assert!(car::assemble_derivative(&p, car::PARAMS.iter().position(|n| *n == "K_lf").unwrap(), &mut dx));
    assert_eq!(line("dk"), format!("dk{}", bits(dx.k.as_flattened())));
    let (mut cq, mut cv, mut ca, mut d) =
        ([[0.0; car::N]; car::NY], [[0.0; car::N]; car::NY], [[0.0; car::N]; car::NY], [[0.0; car::NU]; car::NY]);
    car::assemble_outputs(&p, &mut cq, &mut cv, &mut ca, &mut d);
    assert_eq!(line("cq"), format!("cq{}", bits(cq.as_flattened())));
    assert_eq!(line("ca"), format!("ca{}", bits(ca.as_flattened())));
    assert_eq!(line("d"), format!("d{}", bits(d.as_flattened())));
    assert_eq!(line("names"), "names K_lf z_f F9f acc_centre 1");
    // A bad set: the kernel's own message; NULL: -1.
    let mut bad = p;
    bad.m_c = -1.0;
    let want = bad.validate().unwrap_err().to_string();
    assert_eq!(line("invalid"), format!("invalid 1 {want}"));
    assert_eq!(line("null"), "null -1 -1");
    // The library is the one built with this header.
    assert_eq!(line("build"), "build 1");
}

/// `eom export c` never writes over a header it did not write, nor a library without its header.
#[test]
fn emit_c_refuses_foreign_files() {
    let root = xtask::workspace_root();
    let model = root.join("model_spec/models/two_mass_chain.eom");
    let dir = root.join("target/c_embedding_foreign");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("two_mass_chain.h"), "/* mine */\n").unwrap();
    let e = emit(&model, &dir).unwrap_err().to_string();
    assert!(e.contains("was not written by `cargo xtask gen`"), "{e}");
    assert_eq!(std::fs::read_to_string(dir.join("two_mass_chain.h")).unwrap(), "/* mine */\n");
    std::fs::remove_file(dir.join("two_mass_chain.h")).unwrap();
    std::fs::write(dir.join("libtwo_mass_chain.a"), "mine").unwrap();
    let e = emit(&model, &dir).unwrap_err().to_string();
    assert!(e.contains("libtwo_mass_chain.a"), "{e}");
    assert_eq!(std::fs::read_to_string(dir.join("libtwo_mass_chain.a")).unwrap(), "mine");
    assert!(!dir.join("two_mass_chain.h").exists(), "nothing written");
    // A model error is the front end's located report.
    std::fs::write(dir.join("bad.eom"), "model bad {\n    param m: kg;\n    coord x: m;\n    mass m on y;\n}\n").unwrap();
    let e = emit(&dir.join("bad.eom"), &dir).unwrap_err().to_string();
    assert!(e.contains("bad.eom:4:15") && e.contains("unknown name `y`"), "{e}");
}

/// The friction car from C: `NAME_assemble_friction` gives each element's F and its rows
/// ∂Δ/∂q, ∂Δ/∂u as the run-time model evaluates them (to rounding), and `validate` refuses
/// a negative friction with the run time's message.
#[test]
fn a_c_program_gets_the_friction_elements() {
    use analysis::Parametric;
    let root = xtask::workspace_root();
    let dir = root.join("target/c_embedding_friction");
    let _ = std::fs::remove_dir_all(&dir);
    let model = root.join("freightcar/models/freight_car_13dof_friction.eom");
    emit(&model, &dir).unwrap_or_else(|e| panic!("{e}"));
    let rt = runtime::Runtime::load(&model).unwrap();
    let text = std::fs::read_to_string(root.join("freightcar/data/friction_loaded_100t.toml")).unwrap();
    let values = runtime::params::parse(&rt, &text, "friction_loaded_100t.toml").unwrap().values;
    let bits: Vec<String> = values.iter().map(|v| format!("0x{:016x}ULL", v.to_bits())).collect();
    let program = format!(
        "#include <stdio.h>\n#include <string.h>\n#include <stdint.h>\n#include \"freight_car_13dof_friction.h\"\n\
         enum {{ N = FREIGHT_CAR_13DOF_FRICTION_N, NU = FREIGHT_CAR_13DOF_FRICTION_NU, NF = FREIGHT_CAR_13DOF_FRICTION_NF }};\n\
         int main(void) {{\n    const uint64_t bits[FREIGHT_CAR_13DOF_FRICTION_NP] = {{{}}};\n    double p[FREIGHT_CAR_13DOF_FRICTION_NP];\n    memcpy(p, bits, sizeof p);\n\
         static double f[NF], dq[NF * N], du[NF * NU];\n    char msg[256];\n\
         printf(\"validate %d\\n\", freight_car_13dof_friction_validate(p, msg, sizeof msg));\n\
         if (freight_car_13dof_friction_assemble_friction(p, f, dq, du) != 0) return 2;\n\
         printf(\"f\"); for (int i = 0; i < NF; i++) printf(\" %.17g\", f[i]); printf(\"\\n\");\n\
         printf(\"dq\"); for (int i = 0; i < NF * N; i++) printf(\" %.17g\", dq[i]); printf(\"\\n\");\n\
         printf(\"du\"); for (int i = 0; i < NF * NU; i++) printf(\" %.17g\", du[i]); printf(\"\\n\");\n\
         p[FREIGHT_CAR_13DOF_FRICTION_P_F_vf] = -1.0;\n\
         printf(\"invalid %d %s\\n\", freight_car_13dof_friction_validate(p, msg, sizeof msg), msg);\n\
         printf(\"null %d\\n\", freight_car_13dof_friction_assemble_friction(p, NULL, dq, du));\n    return 0;\n}}\n",
        bits.join(", ")
    );
    std::fs::write(dir.join("main.c"), program).unwrap();
    let exe = dir.join("main");
    let cc = Command::new("cc")
        .current_dir(&dir)
        .args(["-std=c99", "-O2", "-Wall", "-Werror", "main.c", "-o"])
        .arg(&exe)
        .args(["-L.", "-l:libfreight_car_13dof_friction.a", "-lpthread", "-ldl", "-lm"])
        .output()
        .expect("cc runs");
    assert!(cc.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&cc.stderr));
    let run = Command::new(&exe).output().expect("the C program runs");
    let out = String::from_utf8_lossy(&run.stdout).into_owned();
    let line =
        |tag: &str| out.lines().find(|l| l.split(' ').next() == Some(tag)).unwrap_or_else(|| panic!("no `{tag}` in\n{out}")).to_string();
    let numbers = |tag: &str| line(tag).split(' ').skip(1).map(|x| x.parse::<f64>().unwrap()).collect::<Vec<f64>>();
    assert_eq!(line("validate"), "validate 0");
    let fr = rt.friction_unchecked(&values);
    let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-15 * x.abs().max(y.abs()));
    assert!(close(&numbers("f"), &fr.magnitude), "{out}");
    let row_major = |m: &nalgebra::DMatrix<f64>| (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect::<Vec<f64>>();
    assert!(close(&numbers("dq"), &row_major(&fr.dq)), "{out}");
    assert!(close(&numbers("du"), &row_major(&fr.du)), "{out}");
    let mut bad = values.clone();
    bad[rt.param("F_vf").unwrap()] = -1.0;
    assert_eq!(line("invalid"), format!("invalid 1 {}", rt.validate(&bad).unwrap_err()));
    assert_eq!(line("null"), "null -1");
}
