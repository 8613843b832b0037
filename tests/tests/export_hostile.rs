//! Exports used as a hostile user would: two different models of one name exported at
//! the same time (each output must hold its own library: before, they shared a scratch
//! crate `target/eom-c/<name>` and one directory got the other's library), comment text
//! that would end or nest a C comment, and model names whose C macros would read as
//! another model's.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A model `rig` with `n` masses in a chain (so two of them differ in size).
fn rig(n: usize) -> String {
    let mut s = String::from("/// A chain rig.\nmodel rig {\n    param m: kg;\n    param k: N/m;\n    input u: m;\n");
    for i in 0..n {
        s.push_str(&format!("    coord x{i}: m;\n    mass m on x{i};\n"));
    }
    s.push_str("    spring k on x0 - u;\n");
    for i in 1..n {
        s.push_str(&format!("    spring k on x{i} - x{};\n", i - 1));
    }
    s.push_str("}\n");
    s
}

fn scratch(name: &str) -> PathBuf {
    let dir = xtask::workspace_root().join("target/export_hostile").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn compile(path: &Path) -> model_spec::Compiled {
    model_spec::compile_path(path).unwrap_or_else(|r| panic!("{}", r.render_plain()))
}

/// Compiles and runs `main.c` against the header and static library in `dir`.
fn run_c(dir: &Path, lib: &str, main: &str) -> String {
    std::fs::write(dir.join("main.c"), main).unwrap();
    let exe = dir.join("main");
    let cc = Command::new("cc")
        .current_dir(dir)
        .args(["-std=c99", "-Wall", "-Werror", "main.c", "-o"])
        .arg(&exe)
        .args(["-L.", &format!("-l:lib{lib}.a"), "-lpthread", "-ldl", "-lm"])
        .output()
        .expect("cc runs");
    assert!(cc.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&cc.stderr));
    let run = Command::new(&exe).output().expect("the C program runs");
    assert!(run.status.success(), "{run:?}");
    String::from_utf8_lossy(&run.stdout).into_owned()
}

/// The GUID in an FMU's model description, and whether its binary holds it.
fn fmu_guid_in_binary(fmu: &Path) -> (String, bool) {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut text).unwrap();
    let guid = text.split("guid=\"").nth(1).and_then(|t| t.split('"').next()).unwrap().to_string();
    let bin = (0..zip.len()).find(|&i| zip.by_index(i).unwrap().name().starts_with("binaries/")).unwrap();
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_index(bin).unwrap(), &mut bytes).unwrap();
    let holds = bytes.windows(guid.len()).any(|w| w == guid.as_bytes());
    (guid, holds)
}

#[test]
fn same_named_models_exported_at_once_each_get_their_own_library() {
    let dir = scratch("race");
    let sizes = [1usize, 3];
    let models: Vec<PathBuf> = sizes
        .iter()
        .map(|&n| {
            let sub = dir.join(format!("m{n}"));
            std::fs::create_dir_all(&sub).unwrap();
            let path = sub.join("rig.eom");
            std::fs::write(&path, rig(n)).unwrap();
            path
        })
        .collect();
    std::thread::scope(|scope| {
        for m in &models {
            scope.spawn(move || {
                let c = compile(m);
                let out = m.parent().unwrap();
                export::c::emit(&c, &m.display().to_string(), None, out, &[m]).unwrap_or_else(|e| panic!("{e}"));
            });
            scope.spawn(move || {
                let c = compile(m);
                let text = std::fs::read_to_string(m).unwrap();
                export::fmu::export(&c, (&text, "rig.eom"), Some(&[1.0, 100.0]), &m.with_extension("fmu"), &[m])
                    .unwrap_or_else(|e| panic!("{e}"));
            });
        }
    });
    let main = "#include <stdio.h>\n#include <string.h>\n#include \"rig.h\"\n\
                int main(void) {\n    printf(\"%d %d %d\\n\", RIG_N, rig_coord_name(RIG_N - 1) != NULL && rig_coord_name(RIG_N) == NULL, strcmp(RIG_BUILD_ID, rig_build_id()) == 0);\n    return 0;\n}\n";
    for (m, n) in models.iter().zip(sizes) {
        let out = run_c(m.parent().unwrap(), "rig", main);
        assert_eq!(out.trim(), format!("{n} 1 1"), "{}: the header and the library disagree", m.display());
        let (guid, holds) = fmu_guid_in_binary(&m.with_extension("fmu"));
        assert!(holds, "{}: the FMU's binary does not hold its GUID {guid}", m.display());
    }
    let (a, _) = fmu_guid_in_binary(&models[0].with_extension("fmu"));
    let (b, _) = fmu_guid_in_binary(&models[1].with_extension("fmu"));
    assert_ne!(a, b, "two different models share a GUID");
}

#[test]
fn comment_text_cannot_end_or_nest_the_headers_comments() {
    // A path holding `*/` and a doc holding both `/*` and `*/`.
    let dir = scratch("comment*/x");
    let path = dir.join("rig.eom");
    std::fs::write(&path, rig(1).replacen("/// A chain rig.", "/// A chain rig /* see */ the notes */ here.", 1)).unwrap();
    export::c::emit(&compile(&path), &path.display().to_string(), None, &dir, &[&path]).unwrap_or_else(|e| panic!("{e}"));
    let header = std::fs::read_to_string(dir.join("rig.h")).unwrap();
    assert!(header.contains("the notes"), "{header}");
    let out = run_c(&dir, "rig", "#include <stdio.h>\n#include \"rig.h\"\nint main(void) { printf(\"%d\\n\", RIG_N); return 0; }\n");
    assert_eq!(out.trim(), "1");
}

#[test]
fn a_model_name_with_a_macro_tag_part_is_exported_under_a_prefix_no_other_model_has() {
    // `rig_p`'s size macro was `RIG_P_N`: the index macro of a parameter `N` of a model `rig`.
    // Its prefix is `RIG_P0` now, and both headers compile in one translation unit.
    let dir = scratch("prefix");
    let rig = rig(1).replacen("    param k: N/m;\n", "    param k: N/m;\n    param N: N/m;\n", 1).replacen(
        "    spring k on x0 - u;\n",
        "    spring k on x0 - u;\n    spring N on x0;\n",
        1,
    );
    let rig_p = rig.replace("model rig", "model rig_p");
    for (name, text) in [("rig", &rig), ("rig_p", &rig_p)] {
        let path = dir.join(format!("{name}.eom"));
        std::fs::write(&path, text).unwrap();
        export::c::emit(&compile(&path), "x.eom", None, &dir, &[&path]).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let header = std::fs::read_to_string(dir.join("rig_p.h")).unwrap();
    assert!(header.contains("#define RIG_P0_N 1") && !header.contains("#define RIG_P_N"), "{header}");
    let main = "#include <stdio.h>\n#include \"rig.h\"\n#include \"rig_p.h\"\nint main(void) { printf(\"%d %d %d\\n\", RIG_P_N, RIG_P0_N, RIG_P0_P_N); return 0; }\n";
    assert_eq!(run_c(&dir, "rig", main).trim(), "2 1 2", "rig's index of N, rig_p's size, rig_p's index of N");
}
