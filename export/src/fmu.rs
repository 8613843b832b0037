//! `eom export fmu`: a model as an FMI 2.0 FMU for Model Exchange and Co-Simulation.
//!
//! The FMU's binary is the generated kernel with the FMI runtime (`shims/fmi.rs`, the
//! state-space form without u̇, its integrator and the FMI functions) and a per-model
//! `layout.rs` (value references, start values, the GUID), built by cargo as a `cdylib` in
//! a build directory of its own ([`crate::build`]); `modelDescription.xml` lists the
//! variables in the same value-reference order, each with its unit, and the units in its
//! `UnitDefinitions` by their SI base units. The archive is written whole or not at all,
//! never over a file that is not an FMU this tool wrote.

use model_spec::Compiled;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The FMI runtime's source (export/src/shims/fmi.rs), copied verbatim into every FMU's
/// scratch crate; compiled and tested in the workspace by tests/tests/shims.rs.
pub const FMI_SOURCE: &str = include_str!("shims/fmi.rs");

/// Value-reference bases, in `modelDescription.xml` order.
struct Layout {
    np: usize,
    nu: usize,
    n: usize,
    /// The model outputs exported (those without accelerations, which would need u̇).
    outputs: Vec<usize>,
}

impl Layout {
    fn of(c: &Compiled) -> Layout {
        let m = &c.model;
        let outputs = m.outputs.iter().enumerate().filter(|(_, o)| o.ca.is_empty()).map(|(k, _)| k).collect();
        Layout { np: m.params.len(), nu: m.inputs.len(), n: m.coords.len(), outputs }
    }
    fn input(&self) -> usize {
        self.np
    }
    fn q(&self) -> usize {
        self.np + self.nu
    }
    fn s(&self) -> usize {
        self.q() + self.n
    }
    fn der_q(&self) -> usize {
        self.s() + self.n
    }
    fn der_s(&self) -> usize {
        self.der_q() + self.n
    }
    fn qd(&self) -> usize {
        self.der_s() + self.n
    }
    fn y(&self) -> usize {
        self.qd() + self.n
    }
}

/// A stable identifier of the model text, start values and laws, written as a GUID.
fn guid(text: &str, start: &[f64], laws: &str) -> String {
    let bits: Vec<u8> = start.iter().flat_map(|v| v.to_le_bytes()).collect();
    let h = if laws.is_empty() {
        crate::build::fingerprint(&[text.as_bytes(), &bits])
    } else {
        crate::build::fingerprint(&[text.as_bytes(), &bits, laws.as_bytes()])
    };
    format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `modelDescription.xml`.
fn model_description(c: &Compiled, l: &Layout, start: &[f64], guid: &str) -> String {
    let m = &c.model;
    let name = &m.name;
    let mut x = String::new();
    let _ = writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{name}\" guid=\"{guid}\" description=\"{}\" generationTool=\"{TOOL}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">",
        xml(&m.doc.first().cloned().unwrap_or_default())
    );
    // Friction makes the right-hand side discontinuous and needs stick states: offered as
    // Co-Simulation only (its own time-stepping of the stick–slip), not Model Exchange.
    if m.frictions().next().is_none() {
        let _ = writeln!(x, "  <ModelExchange modelIdentifier=\"{name}\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\"/>");
    }
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{name}\" canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\"/>"
    );
    unit_definitions(&mut x, &units(c));
    let _ = writeln!(x, "  <DefaultExperiment startTime=\"0\" stopTime=\"1\"/>");
    x.push_str("  <ModelVariables>\n");
    let mut index = 0usize;
    let mut var = |x: &mut String, name: &str, vr: usize, attrs: &str, (real, unit): (&str, &str), desc: &str| {
        index += 1;
        let unit = if unit.is_empty() { String::new() } else { format!(" unit=\"{}\"", xml(unit)) };
        let _ = writeln!(
            x,
            "    <!-- {index} --><ScalarVariable name=\"{}\" valueReference=\"{vr}\" {attrs} description=\"{}\"><Real {real}{unit}/></ScalarVariable>",
            xml(name),
            xml(desc)
        );
        index
    };
    for (k, p) in m.params.iter().enumerate() {
        var(
            &mut x,
            &p.name,
            k,
            "causality=\"parameter\" variability=\"tunable\"",
            (&format!("start=\"{:e}\"", start[k]), &p.unit),
            &format!("[{}] {}", p.unit, p.doc.join(" ")),
        );
    }
    for (j, u) in m.inputs.iter().enumerate() {
        var(
            &mut x,
            &u.name,
            l.input() + j,
            "causality=\"input\" variability=\"continuous\"",
            ("start=\"0\"", &u.unit),
            &format!("[{}] {}", u.unit, u.doc.join(" ")),
        );
    }
    let mut q_index = Vec::new();
    for (i, q) in m.coords.iter().enumerate() {
        q_index.push(var(
            &mut x,
            &q.name,
            l.q() + i,
            "causality=\"output\" variability=\"continuous\" initial=\"exact\"",
            ("start=\"0\"", &q.unit),
            &format!("[{}] coordinate", q.unit),
        ));
    }
    let mut s_index = Vec::new();
    for (i, q) in m.coords.iter().enumerate() {
        let name = format!("_s.{}", q.name);
        s_index.push(var(
            &mut x,
            &name,
            l.s() + i,
            "causality=\"local\" variability=\"continuous\" initial=\"exact\"",
            ("start=\"0\"", &rate(&q.unit)),
            "state s = der(q) - inv(M)*B1*u",
        ));
    }
    let mut der_index = Vec::new();
    for (i, q) in m.coords.iter().enumerate() {
        der_index.push(var(
            &mut x,
            &format!("der({})", q.name),
            l.der_q() + i,
            "causality=\"local\" variability=\"continuous\"",
            (&format!("derivative=\"{}\"", q_index[i]), &rate(&q.unit)),
            "rate of the coordinate",
        ));
    }
    for (i, q) in m.coords.iter().enumerate() {
        der_index.push(var(
            &mut x,
            &format!("der(_s.{})", q.name),
            l.der_s() + i,
            "causality=\"local\" variability=\"continuous\"",
            (&format!("derivative=\"{}\"", s_index[i]), &rate(&rate(&q.unit))),
            "rate of the state s",
        ));
    }
    let mut outputs = q_index.clone();
    let mut calculated = Vec::new();
    for (i, q) in m.coords.iter().enumerate() {
        let k = var(
            &mut x,
            &format!("v.{}", q.name),
            l.qd() + i,
            "causality=\"output\" variability=\"continuous\"",
            ("", &rate(&q.unit)),
            &format!("[{}/s] rate of the coordinate", q.unit),
        );
        outputs.push(k);
        calculated.push(k);
    }
    for (e, &k) in l.outputs.iter().enumerate() {
        let o = &m.outputs[k];
        let idx = var(
            &mut x,
            &o.name,
            l.y() + e,
            "causality=\"output\" variability=\"continuous\"",
            ("", &o.unit),
            &format!("[{}] {}", o.unit, o.doc.join(" ")),
        );
        outputs.push(idx);
        calculated.push(idx);
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for k in &outputs {
        let _ = writeln!(x, "      <Unknown index=\"{k}\"/>");
    }
    x.push_str("    </Outputs>\n    <Derivatives>\n");
    for k in &der_index {
        let _ = writeln!(x, "      <Unknown index=\"{k}\"/>");
    }
    x.push_str("    </Derivatives>\n    <InitialUnknowns>\n");
    let mut initial: Vec<usize> = der_index.iter().chain(&calculated).copied().collect();
    initial.sort_unstable();
    for k in initial {
        let _ = writeln!(x, "      <Unknown index=\"{k}\"/>");
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// `LAWS` of `layout.rs`: (parameter index, coordinate index, instantaneous law) each,
/// every number as its bits (`f64::from_bits`), so the FMU's law is the set's exactly.
pub fn laws_rs(c: &Compiled, laws: &[crate::c::Law<'_>]) -> Result<String, crate::ExportError> {
    let m = &c.model;
    let mut rows = Vec::new();
    for l in laws {
        let param = m.params.iter().position(|p| p.name == l.param);
        let coord = m.coords.iter().position(|q| q.name == l.coord);
        let (Some(param), Some(coord)) = (param, coord) else {
            return Err(crate::ExportError::Write(format!(
                "the amplitude law of `{}` of `{}` names no parameter or coordinate of the model",
                l.param, l.coord
            )));
        };
        let g: Vec<String> = l
            .instantaneous
            .iter()
            .map(|(a, v)| format!("(f64::from_bits({:#018x}), f64::from_bits({:#018x}))", a.to_bits(), v.to_bits()))
            .collect();
        rows.push(format!("    ({param}, {coord}, &[{}]),", g.join(", ")));
    }
    Ok(format!(
        "/// Amplitude laws: (parameter, coordinate, instantaneous law (|q|, value), linear between points).
pub const LAWS: &[(usize, usize, &[(f64, f64)])] = &[
{}
];
",
        rows.join("\n")
    ))
}

/// The FMU's `layout.rs` for a model whose text is `text`, with start values `start` and
/// amplitude laws `laws` (value references, start values, the GUID, the exported outputs,
/// the laws), and the GUID.
pub fn layout_source(c: &Compiled, text: &str, start: &[f64], laws: &[crate::c::Law<'_>]) -> Result<(String, String), crate::ExportError> {
    let laws_src = laws_rs(c, laws)?;
    let id = guid(text, start, if laws.is_empty() { "" } else { &laws_src });
    Ok((layout_rs(&Layout::of(c), start, &id) + &laws_src, id))
}

/// `layout.rs`: value references, start values, the GUID and the exported outputs.
fn layout_rs(l: &Layout, start: &[f64], guid: &str) -> String {
    let starts: Vec<String> = start.iter().map(|v| format!("f64::from_bits({:#018x})", v.to_bits())).collect();
    let outs: Vec<String> = l.outputs.iter().map(usize::to_string).collect();
    format!(
        "//! Value references of this FMU (written by `eom export fmu`).\n\
         pub const VR_PARAM: usize = 0;\npub const VR_INPUT: usize = {};\npub const VR_Q: usize = {};\npub const VR_S: usize = {};\n\
         pub const VR_DER_Q: usize = {};\npub const VR_DER_S: usize = {};\npub const VR_QD: usize = {};\npub const VR_Y: usize = {};\n\
         pub const GUID: &str = \"{guid}\";\n\
         pub const START_PARAMS: [f64; super::kernel::NP] = [{}];\n\
         /// Rows of the kernel's outputs that the FMU exports (no accelerations).\n\
         pub const EXPORTED_OUTPUTS: [usize; {}] = [{}];\n",
        l.input(),
        l.q(),
        l.s(),
        l.der_q(),
        l.der_s(),
        l.qd(),
        l.y(),
        starts.join(", "),
        outs.len(),
        outs.join(", ")
    )
}

/// How the model description names the tool, now and before: an FMU either wrote is ours.
const TOOL: &str = "eom export fmu";
const OLD_TOOL: &str = "cargo xtask fmu";

/// The unit of the rate of a quantity in `unit`.
fn rate(unit: &str) -> String {
    if unit.contains(['*', '/', '^']) { format!("({unit})/s") } else { format!("{unit}/s") }
}

/// Every unit the FMU's variables carry, once each, in order of first use.
fn units(c: &Compiled) -> Vec<String> {
    let m = &c.model;
    let mut all: Vec<String> = m.params.iter().chain(&m.inputs).map(|s| s.unit.clone()).collect();
    for q in &m.coords {
        all.extend([q.unit.clone(), rate(&q.unit), rate(&rate(&q.unit))]);
    }
    all.extend(m.outputs.iter().map(|o| o.unit.clone()));
    let mut seen = Vec::new();
    for u in all {
        if !u.is_empty() && !seen.contains(&u) {
            seen.push(u);
        }
    }
    seen
}

/// `<UnitDefinitions>`: each unit by its exponents of the SI base units kg, m, s (rad is
/// dimensionless, as in the model language).
fn unit_definitions(x: &mut String, units: &[String]) {
    x.push_str("  <UnitDefinitions>\n");
    for u in units {
        let base = match model_spec::unit_dim(u) {
            Ok(d) => [("kg", d.mass), ("m", d.length), ("s", d.time)]
                .iter()
                .filter(|(_, e)| *e != 0)
                .map(|(n, e)| format!(" {n}=\"{e}\""))
                .collect::<String>(),
            Err(_) => String::new(),
        };
        let _ = writeln!(x, "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>", xml(u));
    }
    x.push_str("  </UnitDefinitions>\n");
}

/// Builds the FMU of a compiled model into the archive `out`: `text` is the model's source
/// (packed under `sources/`), `shown` its name in the kernel's header, `start` the
/// parameters' start values (validated by the caller; zeros without them, and the FMU's
/// initialisation then names what is invalid). Never over `inputs` or a foreign file.
pub fn export(
    c: &Compiled,
    (text, shown): (&str, &str),
    start: Option<&[f64]>,
    out: &Path,
    inputs: &[&Path],
) -> Result<PathBuf, crate::ExportError> {
    export_with_laws(c, (text, shown), (start, &[]), out, inputs)
}

/// [`export`] with a set's amplitude laws: each such parameter follows its instantaneous
/// law g(|q_coord|) in the FMU's simulation (the caller checks that it enters neither M
/// nor B1 and that the model has no friction elements).
pub fn export_with_laws(
    c: &Compiled,
    (text, shown): (&str, &str),
    (start, laws): (Option<&[f64]>, &[crate::c::Law<'_>]),
    out: &Path,
    inputs: &[&Path],
) -> Result<PathBuf, crate::ExportError> {
    if out.exists() && !is_our_fmu(out) {
        return Err(crate::ExportError::Write(format!(
            "{} exists and is not an FMU written by `eom export fmu` (or `cargo xtask fmu`); refusing to replace it (choose another --out, or remove it yourself)",
            out.display()
        )));
    }
    if inputs.iter().any(|i| crate::files::same_file(out, i)) {
        return Err(crate::files::WriteError::SameFile(out.to_path_buf()).into());
    }
    let start = start.map_or_else(|| vec![0.0; c.model.params.len()], <[f64]>::to_vec);
    let (layout, id) = layout_source(c, text, &start, laws)?;
    let l = Layout::of(c);
    let kernel = codegen::generate(c, shown).kernel;
    let name = &c.model.name;
    let files = [
        (
            "Cargo.toml",
            format!(
                "# Written by `eom export fmu`; rebuilt on every run.\n[package]\nname = \"{name}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n[lib]\ncrate-type = [\"cdylib\"]\npath = \"src/lib.rs\"\n\n[profile.release]\n# Unwind, so that the FMI runtime's guard turns a panic into fmi2Fatal rather than an abort of the host.\npanic = \"unwind\"\n\n[workspace]\n"
            ),
        ),
        (
            "src/lib.rs",
            "//! The FMU of one model (written by `eom export fmu`).\n#![allow(clippy::missing_safety_doc)]\n// The generated kernel is whole; the FMU uses part of it.\n#[allow(dead_code, clippy::all)]\nmod kernel;\nmod layout;\nmod fmi;\n".to_string(),
        ),
        ("src/kernel.rs", kernel),
        ("src/layout.rs", layout),
        ("src/fmi.rs", FMI_SOURCE.to_string()),
    ];
    let [_, shared] = crate::build::library_files(name);
    let binary = crate::build::build(&files, std::slice::from_ref(&shared), &id)?.remove(0);
    let platform = if cfg!(target_os = "macos") {
        "darwin64"
    } else if cfg!(windows) {
        "win64"
    } else {
        "linux64"
    };
    let ext = Path::new(&shared).extension().and_then(|e| e.to_str()).unwrap_or("so");
    let archive = zip_archive(&[
        ("modelDescription.xml".to_string(), model_description(c, &l, &start, &id).into_bytes()),
        (format!("binaries/{platform}/{name}.{ext}"), binary),
        (format!("sources/{name}.eom"), text.as_bytes().to_vec()),
    ])
    .map_err(crate::ExportError::Write)?;
    crate::files::write_bytes_all_or_nothing(&[(out.to_path_buf(), archive)])?;
    Ok(out.to_path_buf())
}

/// Is `path` a zip whose model description says this tool wrote it?
fn is_our_fmu(path: &Path) -> bool {
    let Ok(f) = std::fs::File::open(path) else { return false };
    let Ok(mut z) = zip::ZipArchive::new(f) else { return false };
    let Ok(mut md) = z.by_name("modelDescription.xml") else { return false };
    let mut s = String::new();
    std::io::Read::read_to_string(&mut md, &mut s).is_ok()
        && (s.contains(&format!("generationTool=\"{TOOL}\"")) || s.contains(&format!("generationTool=\"{OLD_TOOL}\"")))
}

/// A zip of stored entries.
fn zip_archive(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, data) in entries {
        w.start_file(name.as_str(), opts).map_err(|e| e.to_string())?;
        std::io::Write::write_all(&mut w, data).map_err(|e| e.to_string())?;
    }
    Ok(w.finish().map_err(|e| e.to_string())?.into_inner())
}
