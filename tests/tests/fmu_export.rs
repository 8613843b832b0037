//! `eom export fmu` (the `export` crate, start values read and validated as the command
//! reads them): the archive's contents, its refusals (a foreign file, an incomplete
//! parameter file), and the model description's variables in value-reference order.
//! FMPy's validation and simulation of the FMU are in python/tests/test_fmu.py.

use std::path::{Path, PathBuf};

/// The FMU of a model file with start values from a parameter file, as the command makes it.
fn export_fmu(model: &Path, params: Option<&Path>, out: &Path) -> Result<PathBuf, String> {
    let rt = runtime::Runtime::load(model).map_err(|r| r.render_plain())?;
    let start = match params {
        Some(p) => Some(runtime::params::load(&rt, p).map_err(|e| e.to_string())?.values),
        None => None,
    };
    let c = rt.compiled();
    export::fmu::export(c, (c.model.source.text(), &model.display().to_string()), start.as_deref(), out, &[model])
        .map_err(|e| e.to_string())
}

#[test]
fn an_fmu_holds_its_description_binary_and_source_and_refuses_foreign_files() {
    let root = xtask::workspace_root();
    let model = root.join("model_spec/models/two_mass_chain.eom");
    let dir = root.join("target/fmu_export");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let params = dir.join("p.toml");
    let c = model_spec::compile_path(&model).unwrap();
    let names = c.model.param_names();
    let text: String = names.iter().map(|n| format!("{n} = 2.0\n")).collect();
    std::fs::write(&params, &text).unwrap();
    let out = dir.join("chain.fmu");
    export_fmu(&model, Some(&params), &out).unwrap_or_else(|e| panic!("{e}"));
    let mut z = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut entries: Vec<String> = (0..z.len()).map(|i| z.by_index(i).unwrap().name().to_string()).collect();
    entries.sort();
    assert_eq!(entries, ["binaries/linux64/two_mass_chain.so", "modelDescription.xml", "sources/two_mass_chain.eom"]);
    let mut md = String::new();
    std::io::Read::read_to_string(&mut z.by_name("modelDescription.xml").unwrap(), &mut md).unwrap();
    assert!(md.contains("fmiVersion=\"2.0\"") && md.contains("<ModelExchange") && md.contains("<CoSimulation"));
    // Parameters first (value references 0..NP, tunable, their start values), then inputs.
    for (k, n) in names.iter().enumerate() {
        assert!(md.contains(&format!("name=\"{n}\" valueReference=\"{k}\" causality=\"parameter\" variability=\"tunable\"")), "{n}");
    }
    assert!(md.contains("start=\"2e0\""));
    // Written again over its own FMU: fine. Over a foreign file: refused, file untouched.
    export_fmu(&model, Some(&params), &out).unwrap();
    let foreign = dir.join("mine.fmu");
    std::fs::write(&foreign, "not an fmu").unwrap();
    let e = export_fmu(&model, Some(&params), &foreign).unwrap_err();
    assert!(e.contains("not an FMU written by `eom export fmu`"), "{e}");
    assert_eq!(std::fs::read_to_string(&foreign).unwrap(), "not an fmu");
    // A parameter file without every parameter, or with an unknown one, is refused by name.
    std::fs::write(&params, text.lines().skip(1).collect::<Vec<_>>().join("\n")).unwrap();
    let e = export_fmu(&model, Some(&params), &dir.join("x.fmu")).unwrap_err();
    assert!(e.contains(&format!("missing parameters: {}", names[0])), "{e}");
    std::fs::write(&params, format!("{text}k_typo = 1.0\n")).unwrap();
    let e = export_fmu(&model, Some(&params), &dir.join("x.fmu")).unwrap_err();
    assert!(e.contains("unknown parameter `k_typo`"), "{e}");
    assert!(!dir.join("x.fmu").exists());
}
