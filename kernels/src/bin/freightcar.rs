//! `freightcar`: the 13-DOF freight car of the FRA report, from the command line.
//!
//! Exit codes: 0 success, 2 bad arguments or a bad parameter set (a named error on
//! stderr, nothing on stdout).

use kernels::Model;
use kernels::generated::freight_car_13dof::{self as car, Kernel};
use kernels::{data, export, paramfile};
use std::io::Write;
use std::process::ExitCode;

const USAGE: &str = "usage: freightcar matrices [--params FILE] [--format json|text]

  matrices   print M, C, K (13×13) and B0, B1 (13×24) of M q̈ + C q̇ + K q = B0 u + B1 u̇,
             rows and columns in NOMENCLATURE order
  --params   a TOML parameter set (keys = parameter names, optional [meta]);
             default: the bundled loaded 100-ton car (kernels/data/loaded_100t.toml)
  --format   json (default) or text";

enum Format {
    Json,
    Text,
}

fn fail(message: &str) -> ExitCode {
    eprintln!("freightcar: error: {message}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("matrices") => matrices(&args[1..]),
        Some("-h" | "--help" | "help") => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some(other) => fail(&format!("unknown command `{other}`\n{USAGE}")),
        None => fail(&format!("no command given\n{USAGE}")),
    }
}

fn matrices(args: &[String]) -> ExitCode {
    let (mut params_path, mut format) = (None, Format::Json);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--params" => match it.next() {
                Some(p) => params_path = Some(p.clone()),
                None => return fail("--params needs a file"),
            },
            "--format" => match it.next().map(String::as_str) {
                Some("json") => format = Format::Json,
                Some("text") => format = Format::Text,
                Some(other) => return fail(&format!("unknown format `{other}` (json or text)")),
                None => return fail("--format needs json or text"),
            },
            other => return fail(&format!("unknown argument `{other}`\n{USAGE}")),
        }
    }
    let loaded = match &params_path {
        Some(path) => paramfile::load::<Kernel>(std::path::Path::new(path)),
        None => paramfile::parse::<Kernel>(data::LOADED_100T, "bundled loaded_100t.toml"),
    };
    let file = match loaded {
        Ok(f) => f,
        Err(e) => return fail(&format!("{} [{}]", e, e.kind())),
    };
    let mut m = car::Matrices::zeros();
    <Kernel as Model>::assemble(&file.params, &mut m);
    let text = match format {
        Format::Json => export::matrices_json::<Kernel>(&file.params, &m),
        Format::Text => export::matrices_text::<Kernel>(&m),
    };
    // A closed pipe (e.g. `| head`) is not an error of ours.
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    ExitCode::SUCCESS
}
