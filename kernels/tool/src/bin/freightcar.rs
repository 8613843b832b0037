//! `freightcar`: the 13-DOF freight car of the FRA report, from the command line.
//!
//! Exit codes: 0 success, 2 bad arguments or a bad parameter set (a named error on
//! stderr, nothing on stdout).

use clap::{CommandFactory, Parser, Subcommand};
use eom_analysis::frf::{FrfWorkspace, linear_sweep, log_sweep};
use eom_analysis::stability;
use eom_analysis::time::{self, DippedJoint};
use eom_analysis::track::{self, Output, RailJoints, TrackClass, TrackResponse};
use eom_analysis::{AnalysisError, Complex, System, modes};
use freightcar::plot::{self, Chart, Series};
use freightcar::{data, export, paramfile};
use kernels::Model;
use kernels::generated::freight_car_13dof::{self as car, Kernel};
use kernels::generated::freight_car_13dof_creep as creep;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The 13-DOF freight car of the FRA report (Vol. V): matrices, modes, frequency and
/// track responses, time response, hunting stability and design studies.
#[derive(Debug, Parser)]
#[command(name = "freightcar", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// M, C, K (13×13), B0, B1 (13×24) in NOMENCLATURE order.
    Matrices {
        #[command(flatten)]
        car: CarArgs,
        /// Output format.
        #[arg(long, default_value = "json", value_parser = ["json", "text"])]
        format: String,
        /// Accepted for uniform scripts: matrices writes no plot.
        #[arg(long)]
        no_plot: bool,
    },
    /// Undamped and damped modes, labelled by their dominant coordinates.
    Modes {
        #[command(flatten)]
        car: CarArgs,
        /// Output format.
        #[arg(long, default_value = "table", value_parser = ["table", "json"])]
        format: String,
        /// Accepted for uniform scripts: modes writes no plot.
        #[arg(long)]
        no_plot: bool,
    },
    /// Frequency response H(jω) = Z⁻¹B for input→coordinate pairs, with a Bode plot.
    Frf {
        #[command(flatten)]
        car: CarArgs,
        /// Inputs (comma-separated names of INPUTS).
        #[arg(long, value_delimiter = ',', default_value = "z1")]
        input: Vec<String>,
        /// Outputs (comma-separated coordinate names).
        #[arg(long, value_delimiter = ',', default_value = "z_f,theta_f")]
        output: Vec<String>,
        /// Lowest frequency, Hz.
        #[arg(long, default_value_t = 0.1, value_parser = finite, allow_negative_numbers = true)]
        from: f64,
        /// Highest frequency, Hz.
        #[arg(long, default_value_t = 30.0, value_parser = finite, allow_negative_numbers = true)]
        to: f64,
        /// Number of frequencies.
        #[arg(long, default_value_t = 400, value_parser = count)]
        points: usize,
        /// Frequency spacing.
        #[arg(long, default_value = "log", value_parser = ["log", "linear"])]
        scale: String,
        /// Output format.
        #[arg(long, default_value = "csv", value_parser = ["csv", "json"])]
        format: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Response PSDs and RMS to an FRA track class at a speed.
    Track {
        #[command(flatten)]
        car: CarArgs,
        /// FRA track class, 1 to 6.
        #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u8).range(1..=6))]
        class: u8,
        /// Speed, m/s.
        #[arg(long, default_value_t = 20.0, value_parser = finite, allow_negative_numbers = true)]
        speed: f64,
        /// Lowest frequency, Hz.
        #[arg(long, default_value_t = 0.2, value_parser = finite, allow_negative_numbers = true)]
        from: f64,
        /// Highest frequency, Hz.
        #[arg(long, default_value_t = 30.0, value_parser = finite, allow_negative_numbers = true)]
        to: f64,
        /// Number of frequencies.
        #[arg(long, default_value_t = 400, value_parser = count)]
        points: usize,
        /// Output format.
        #[arg(long, default_value = "table", value_parser = ["table", "csv", "json"])]
        format: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Staggered 39-ft rail joints versus speed: the rock-and-roll band.
    SpeedSweep {
        #[command(flatten)]
        car: CarArgs,
        /// Lowest speed, m/s.
        #[arg(long, default_value_t = 2.0, value_parser = finite, allow_negative_numbers = true)]
        from: f64,
        /// Highest speed, m/s.
        #[arg(long, default_value_t = 30.0, value_parser = finite, allow_negative_numbers = true)]
        to: f64,
        /// Number of speeds.
        #[arg(long, default_value_t = 141, value_parser = count)]
        steps: usize,
        /// Joint dip depth, m (default: the staggered 39-ft rail's).
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        depth: Option<f64>,
        /// Dip length, m.
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        dip: Option<f64>,
        /// Rail length, m.
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        rail: Option<f64>,
        /// Output format.
        #[arg(long, default_value = "table", value_parser = ["table", "csv", "json"])]
        format: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Time response to one dipped joint on both rails (Newmark average acceleration).
    Time {
        #[command(flatten)]
        car: CarArgs,
        /// Speed, m/s.
        #[arg(long, default_value_t = 10.0, value_parser = finite, allow_negative_numbers = true)]
        speed: f64,
        /// Dip depth, m.
        #[arg(long, default_value_t = 0.010, value_parser = finite, allow_negative_numbers = true)]
        depth: f64,
        /// Dip length, m.
        #[arg(long, default_value_t = 2.0, value_parser = finite, allow_negative_numbers = true)]
        length: f64,
        /// Duration, s.
        #[arg(long, default_value_t = 6.0, value_parser = finite, allow_negative_numbers = true)]
        duration: f64,
        /// Time step, s.
        #[arg(long, default_value_t = 0.002, value_parser = finite, allow_negative_numbers = true)]
        dt: f64,
        /// Output format.
        #[arg(long, default_value = "csv", value_parser = ["csv"])]
        format: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Hunting: eigenvalues versus speed with creep forces, the critical speed, root locus.
    Stability {
        #[command(flatten)]
        car: CarArgs,
        #[command(flatten)]
        creep: CreepArgs,
        /// Lowest speed, m/s.
        #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
        vmin: f64,
        /// Highest speed, m/s.
        #[arg(long, default_value_t = 60.0, value_parser = finite, allow_negative_numbers = true)]
        vmax: f64,
        /// Speed step of the scan, m/s.
        #[arg(long, default_value_t = 0.5, value_parser = finite, allow_negative_numbers = true)]
        step: f64,
        /// Output format.
        #[arg(long, default_value = "table", value_parser = ["table", "json"])]
        format: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Critical speed versus one parameter (several names move together, e.g.
    /// --param K_cf,K_ca), in parallel on all cores.
    Study {
        #[command(flatten)]
        car: CarArgs,
        #[command(flatten)]
        creep: CreepArgs,
        /// The parameter(s) to vary, comma-separated.
        #[arg(long, value_delimiter = ',', required = true)]
        param: Vec<String>,
        /// First value.
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        from: f64,
        /// Last value.
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        to: f64,
        /// Number of values.
        #[arg(long, default_value_t = 21, value_parser = count)]
        steps: usize,
        /// Lowest speed, m/s.
        #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
        vmin: f64,
        /// Highest speed, m/s.
        #[arg(long, default_value_t = 60.0, value_parser = finite, allow_negative_numbers = true)]
        vmax: f64,
        /// Output format.
        #[arg(long, default_value = "table", value_parser = ["table", "csv"])]
        format: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Print a shell completion script.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// Which car's parameters.
#[derive(Debug, Clone, clap::Args)]
struct CarArgs {
    /// The bundled car: kernels/data/{loaded,empty}_100t.toml.
    #[arg(long, default_value = "loaded", value_parser = ["loaded", "empty"])]
    car: String,
    /// A TOML parameter set instead of the bundled car's.
    #[arg(long, value_name = "FILE")]
    params: Option<String>,
}

/// The creep set layered on the car's (stability, study).
#[derive(Debug, Clone, clap::Args)]
struct CreepArgs {
    /// Creep parameters (default: kernels/data/creep_{loaded,empty}_100t.toml; required with --params).
    #[arg(long, value_name = "FILE")]
    creep: Option<String>,
}

/// Where plots go.
#[derive(Debug, Clone, clap::Args)]
struct PlotArgs {
    /// Plots as PREFIX.svg and PREFIX.png (default: freightcar-plots/COMMAND).
    #[arg(long, value_name = "PREFIX", conflicts_with = "no_plot")]
    plot: Option<PathBuf>,
    /// Write no plot.
    #[arg(long)]
    no_plot: bool,
}

impl PlotArgs {
    /// The prefix, unless --no-plot; the directory is made when the plots are written
    /// (and removed again if they fail).
    fn prefix(&self, cmd: &str) -> Option<PathBuf> {
        (!self.no_plot).then(|| self.plot.clone().unwrap_or_else(|| PathBuf::from(format!("freightcar-plots/{cmd}"))))
    }
}

/// A finite number.
fn finite(s: &str) -> Result<f64, String> {
    s.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("needs a finite number, got `{s}`"))
}

/// A whole number from 2 to 1,000,000.
fn count(s: &str) -> Result<usize, String> {
    s.parse::<usize>()
        .ok()
        .filter(|n| (2..=1_000_000).contains(n))
        .ok_or_else(|| format!("needs a whole number from 2 to 1000000, got `{s}`"))
}

/// A user error: printed as `freightcar: error: …`, exit code 2.
struct Fail(String);

impl From<AnalysisError> for Fail {
    fn from(e: AnalysisError) -> Fail {
        Fail(e.to_string())
    }
}

type Res<T> = Result<T, Fail>;

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Matrices { car, format, no_plot: _ } => matrices(&car, &format),
        Command::Modes { car, format, no_plot: _ } => modes_cmd(&car, &format),
        Command::Frf { car, input, output, from, to, points, scale, format, plot } => {
            frf_cmd(&car, (&input, &output), (from, to, points, &scale), &format, plot.prefix("frf"))
        }
        Command::Track { car, class, speed, from, to, points, format, plot } => {
            track_cmd(&car, (class, speed), (from, to, points), &format, plot.prefix("track"))
        }
        Command::SpeedSweep { car, from, to, steps, depth, dip, rail, format, plot } => {
            speed_sweep_cmd(&car, (from, to, steps), (depth, dip, rail), &format, plot.prefix("speed-sweep"))
        }
        Command::Time { car, speed, depth, length, duration, dt, format: _, plot } => {
            time_cmd(&car, (speed, depth, length), (duration, dt), plot.prefix("time"))
        }
        Command::Stability { car, creep, vmin, vmax, step, format, plot } => {
            stability_cmd(&car, &creep, (vmin, vmax, step), &format, plot.prefix("stability"))
        }
        Command::Study { car, creep, param, from, to, steps, vmin, vmax, format, plot } => {
            study_cmd(&car, &creep, &param, (from, to, steps, vmin, vmax), &format, plot.prefix("study"))
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), "freightcar", &mut std::io::stdout());
            return ExitCode::SUCCESS;
        }
    };
    // The last line of defence: a result with NaN or infinity is never printed with exit 0.
    let result =
        result.and_then(|text| match text.split(|c: char| c.is_whitespace() || ",;:[]{}()\"".contains(c)).find(|w| is_non_finite(w)) {
            Some(w) => {
                Err(Fail(format!("the result holds `{w}`: an input overflowed or is outside the model's range; nothing was printed")))
            }
            None => Ok(text),
        });
    match result {
        Ok(text) => {
            // A closed pipe (e.g. `| head`) is not an error of ours.
            let _ = std::io::stdout().lock().write_all(text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(Fail(msg)) => {
            eprintln!("freightcar: error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// `NaN`, `inf`, `-inf`, `infinity` as a number token.
fn is_non_finite(word: &str) -> bool {
    word.parse::<f64>().is_ok_and(|x| !x.is_finite())
}

/// The bundled car chosen by `--car` (loaded or empty): its set and its creep set.
fn bundled_car(car: &CarArgs) -> (&'static str, &'static str, &'static str) {
    if car.car == "empty" {
        ("empty_100t.toml", data::EMPTY_100T, data::CREEP_EMPTY_100T)
    } else {
        ("loaded_100t.toml", data::LOADED_100T, data::CREEP_LOADED_100T)
    }
}

/// Prints a parameter file's warnings on stderr; passes its name through.
fn warn(warnings: &[String], name: String) -> String {
    for w in warnings {
        eprintln!("freightcar: warning: {w}");
    }
    name
}

fn read(path: &str) -> Res<String> {
    std::fs::read_to_string(path).map_err(|e| Fail(format!("{path}: cannot read: {e} [io]")))
}

fn params(car: &CarArgs) -> Res<(String, car::Params)> {
    let (name, text, _) = bundled_car(car);
    let loaded = match &car.params {
        Some(path) => paramfile::load::<Kernel>(Path::new(&path)),
        None => paramfile::parse::<Kernel>(text, &format!("bundled {name}")),
    };
    loaded.map(|f| (warn(&f.warnings, f.name), f.params)).map_err(|e| Fail(format!("{e} [{}]", e.kind())))
}

/// The car's set with its creep set layered on: parameters of the creep model.
fn creep_params(car: &CarArgs, creep: &CreepArgs) -> Res<(String, creep::Params)> {
    let (name, text, creep_text) = bundled_car(car);
    let base = match &car.params {
        Some(path) => (read(path)?, path.clone()),
        None => (text.to_string(), format!("bundled {name}")),
    };
    let given_car = base.1 != format!("bundled {name}");
    let extra = match &creep.creep {
        Some(path) => (read(path)?, path.clone()),
        // A car set of the user's own with the bundled car's creep set would mix two cars silently.
        None if given_car => {
            return Err(Fail(format!(
                "--params {} needs its creep set: give --creep FILE (the bundled ones are kernels/data/creep_loaded_100t.toml and creep_empty_100t.toml)",
                base.1
            )));
        }
        None => (creep_text.to_string(), format!("bundled creep_{name}")),
    };
    paramfile::parse_layered::<Kernel, creep::Kernel>((&base.0, &base.1), (&extra.0, &extra.1))
        .map(|f| (warn(&f.warnings, f.name), f.params))
        .map_err(|e| Fail(format!("{e} [{}]", e.kind())))
}

fn wrote(paths: Result<[PathBuf; 2], String>) -> Res<()> {
    let [a, b] = paths.map_err(Fail)?;
    eprintln!("freightcar: wrote {} and {}", a.display(), b.display());
    Ok(())
}

fn matrices(car: &CarArgs, format: &str) -> Res<String> {
    let (_, p) = params(car)?;
    let mut m = car::Matrices::zeros();
    <Kernel as Model>::assemble(&p, &mut m);
    Ok(if format == "json" { export::matrices_json::<Kernel>(&p, &m) } else { export::matrices_text::<Kernel>(&m) })
}

use freightcar::export::{json_number as num, json_string as json_str};

fn modes_cmd(car: &CarArgs, format: &str) -> Res<String> {
    let (name, p) = params(car)?;
    let sys = System::of::<Kernel>(&p);
    let und = modes::undamped(&sys)?;
    let dam = modes::damped(&sys)?;
    if format == "json" {
        let dominant = |l: &modes::ModeLabel| {
            format!("{{{}}}", l.dominant.iter().map(|(c, s)| format!("{}: {}", json_str(c), num(*s))).collect::<Vec<_>>().join(", "))
        };
        let u: Vec<String> = und
            .iter()
            .map(|m| {
                format!(
                    "    {{\"frequency_hz\": {}, \"name\": {}, \"dominant\": {}}}",
                    num(m.frequency_hz),
                    json_str(&m.label.name),
                    dominant(&m.label)
                )
            })
            .collect();
        let d: Vec<String> = dam
            .iter()
            .map(|m| {
                format!(
                    "    {{\"eigenvalue\": [{}, {}], \"frequency_hz\": {}, \"damped_frequency_hz\": {}, \"damping_ratio\": {}, \"name\": {}, \"dominant\": {}}}",
                    num(m.eigenvalue.re),
                    num(m.eigenvalue.im),
                    num(m.frequency_hz),
                    num(m.damped_frequency_hz),
                    num(m.damping_ratio),
                    json_str(&m.label.name),
                    dominant(&m.label)
                )
            })
            .collect();
        return Ok(format!(
            "{{\n  \"model\": \"{}\",\n  \"params\": {},\n  \"undamped\": [\n{}\n  ],\n  \"damped\": [\n{}\n  ]\n}}\n",
            Kernel::NAME,
            json_str(&name),
            u.join(",\n"),
            d.join(",\n")
        ));
    }
    let mut s = format!("{} with {name}\n\nundamped modes (M-normalised shapes)\n  #    f (Hz)   mode\n", Kernel::NAME);
    for (i, m) in und.iter().enumerate() {
        s.push_str(&format!("{:3}  {:8.3}   {}\n", i + 1, m.frequency_hz, m.label.describe()));
    }
    s.push_str("\ndamped modes (state eigenvalues λ, Im λ ≥ 0)\n  #   |λ|/2π (Hz)  Im λ/2π (Hz)   ζ        mode\n");
    for (i, m) in dam.iter().enumerate() {
        s.push_str(&format!(
            "{:3}  {:10.3}  {:11.3}  {:7.3}   {}\n",
            i + 1,
            m.frequency_hz,
            m.damped_frequency_hz,
            m.damping_ratio,
            m.label.describe()
        ));
    }
    Ok(s)
}

fn frf_cmd(
    car: &CarArgs,
    (inputs, outputs): (&[String], &[String]),
    (f0, f1, n, scale): (f64, f64, usize, &str),
    format: &str,
    plot_to: Option<PathBuf>,
) -> Res<String> {
    let (_, p) = params(car)?;
    let freqs = match scale {
        "log" => log_sweep(f0, f1, n)?,
        "linear" => linear_sweep(f0, f1, n)?,
        other => return Err(Fail(format!("unknown scale `{other}` (log or linear)"))),
    };
    let sys = System::of::<Kernel>(&p);
    let cols: Vec<usize> = inputs.iter().map(|i| sys.input(i)).collect::<Result<_, _>>()?;
    let rows: Vec<usize> = outputs.iter().map(|o| sys.coord(o)).collect::<Result<_, _>>()?;
    let mut ws = FrfWorkspace::for_inputs(&sys, &cols);
    let mut h: Vec<Vec<Complex<f64>>> = vec![Vec::with_capacity(freqs.len()); cols.len() * rows.len()];
    for &f in &freqs {
        let frf = ws.solve(2.0 * std::f64::consts::PI * f)?;
        for (a, &r) in rows.iter().enumerate() {
            for b in 0..cols.len() {
                h[a * cols.len() + b].push(frf.get(r, b));
            }
        }
    }
    let pairs: Vec<(String, String)> = outputs.iter().flat_map(|o| inputs.iter().map(move |i| (o.clone(), i.clone()))).collect();
    let unit = |o: &str, i: &str| {
        let ou = car::COORD_UNITS[car::COORDS.iter().position(|c| *c == o).unwrap_or(0)];
        let iu = car::INPUT_UNITS[car::INPUTS.iter().position(|c| *c == i).unwrap_or(0)];
        format!("{ou}/{iu}")
    };
    if let Some(prefix) = plot_to {
        let mag: Vec<Series> = pairs
            .iter()
            .zip(&h)
            .map(|((o, i), v)| Series { name: format!("{o} / {i} ({})", unit(o, i)), y: v.iter().map(|c| c.norm()).collect() })
            .collect();
        let phase: Vec<Series> = pairs
            .iter()
            .zip(&h)
            .map(|((o, i), v)| Series { name: format!("{o} / {i}"), y: v.iter().map(|c| c.arg().to_degrees()).collect() })
            .collect();
        wrote(plot::bode(&prefix, "freight car frequency response", "per input unit", &freqs, &mag, &phase))?;
    }
    if format == "json" {
        let body: Vec<String> = pairs
            .iter()
            .zip(&h)
            .map(|((o, i), v)| {
                let re: Vec<String> = v.iter().map(|c| num(c.re)).collect();
                let im: Vec<String> = v.iter().map(|c| num(c.im)).collect();
                format!(
                    "    {{\"output\": {}, \"input\": {}, \"unit\": {}, \"re\": [{}], \"im\": [{}]}}",
                    json_str(o),
                    json_str(i),
                    json_str(&unit(o, i)),
                    re.join(", "),
                    im.join(", ")
                )
            })
            .collect();
        let f: Vec<String> = freqs.iter().map(|x| num(*x)).collect();
        return Ok(format!("{{\n  \"frequencies_hz\": [{}],\n  \"pairs\": [\n{}\n  ]\n}}\n", f.join(", "), body.join(",\n")));
    }
    let mut s = String::from("frequency_hz");
    for (o, i) in &pairs {
        let u = unit(o, i);
        s.push_str(&format!(",{o}/{i} re ({u}),{o}/{i} im ({u}),{o}/{i} magnitude ({u}),{o}/{i} phase_deg"));
    }
    s.push('\n');
    for (k, f) in freqs.iter().enumerate() {
        s.push_str(&format!("{f:?}"));
        for v in &h {
            let c = v[k];
            s.push_str(&format!(",{:?},{:?},{:?},{:?}", c.re, c.im, c.norm(), c.arg().to_degrees()));
        }
        s.push('\n');
    }
    Ok(s)
}

/// Carbody accelerations and spring deflections of the freight car.
fn standard_outputs(sys: &System, p: &car::Params) -> Res<Vec<Output>> {
    let q = |n: &str| sys.coord(n);
    let u = |n: &str| sys.input(n);
    let (zf, za, al, tf, ta) = (q("z_f")?, q("z_a")?, q("alpha")?, q("theta_f")?, q("theta_a")?);
    let acc = |name: &str, q: Vec<(usize, f64)>| Output { name: name.into(), unit: "m/s²".into(), q, u: vec![], derivative: 2 };
    let defl = |name: &str, z: usize, t: usize, side: f64, w1: &str, w2: &str| -> Res<Output> {
        Ok(Output {
            name: name.into(),
            unit: "m".into(),
            q: vec![(z, 1.0), (t, side * p.b / 2.0)],
            u: vec![(u(w1)?, -0.5), (u(w2)?, -0.5)],
            derivative: 0,
        })
    };
    Ok(vec![
        acc("vertical acc. over fore truck", vec![(zf, 1.0)]),
        acc("vertical acc. over aft truck", vec![(za, 1.0)]),
        // The joint of the two sections at the car centre: z_f/2 + z_a/2 − ℓα/4.
        acc("vertical acc. at car centre", vec![(zf, 0.5), (za, 0.5), (al, -p.l / 4.0)]),
        Output { name: "roll acc. fore section".into(), unit: "rad/s²".into(), q: vec![(tf, 1.0)], u: vec![], derivative: 2 },
        Output { name: "roll acc. aft section".into(), unit: "rad/s²".into(), q: vec![(ta, 1.0)], u: vec![], derivative: 2 },
        defl("spring deflection fore left", zf, tf, 1.0, "z1", "z3")?,
        defl("spring deflection fore right", zf, tf, -1.0, "z2", "z4")?,
        defl("spring deflection aft left", za, ta, 1.0, "z5", "z7")?,
        defl("spring deflection aft right", za, ta, -1.0, "z6", "z8")?,
    ])
}

fn track_cmd(
    car: &CarArgs,
    (class_num, speed): (u8, f64),
    (f0, f1, n): (f64, f64, usize),
    format: &str,
    plot_to: Option<PathBuf>,
) -> Res<String> {
    let (name, p) = params(car)?;
    let class = TrackClass::new(class_num)?;
    let sys = System::of::<Kernel>(&p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a)?;
    let outputs = standard_outputs(&sys, &p)?;
    let mut tr = TrackResponse::new(&sys, wheels, outputs.clone());
    let freqs = log_sweep(f0, f1, n)?;
    let r = track::random_response(&mut tr, class, speed, &freqs)?;
    if let Some(prefix) = plot_to {
        let series: Vec<Series> = outputs
            .iter()
            .zip(&r.psd)
            .filter(|(o, _)| o.unit == "m/s²")
            .map(|(o, s)| Series { name: o.name.clone(), y: s.clone() })
            .collect();
        let title = format!("carbody acceleration PSD, FRA class {} track at {speed} m/s ({:.0} mph)", class.number(), speed / 0.44704);
        wrote(plot::lines(
            &prefix,
            &Chart { title: &title, x_label: "frequency (Hz)", y_label: "PSD ((m/s²)²/Hz)", log_x: true, log_y: true },
            &freqs,
            &series,
        ))?;
    }
    match format {
        "csv" => {
            let mut s = String::from("frequency_hz");
            for o in &outputs {
                s.push_str(&format!(",{} PSD ({})^2/Hz", o.name, o.unit));
            }
            s.push('\n');
            for (k, f) in freqs.iter().enumerate() {
                s.push_str(&format!("{f:?}"));
                for psd in &r.psd {
                    s.push_str(&format!(",{:?}", psd[k]));
                }
                s.push('\n');
            }
            Ok(s)
        }
        "json" => {
            let items: Vec<String> = outputs
                .iter()
                .zip(&r.rms)
                .map(|(o, v)| format!("    {{\"output\": {}, \"unit\": {}, \"rms\": {}}}", json_str(&o.name), json_str(&o.unit), num(*v)))
                .collect();
            Ok(format!(
                "{{\n  \"params\": {},\n  \"class\": {},\n  \"speed_m_s\": {},\n  \"band_hz\": [{}, {}],\n  \"rms\": [\n{}\n  ]\n}}\n",
                json_str(&name),
                class.number(),
                num(speed),
                num(f0),
                num(f1),
                items.join(",\n")
            ))
        }
        _ => {
            let mut s = format!(
                "{name}: FRA class {} track at {speed} m/s ({:.1} mph), vertical profile and cross-level, {f0}–{f1} Hz\n\n",
                class.number(),
                speed / 0.44704
            );
            s.push_str(&format!("{:34} {:>12}  unit\n", "output", "RMS"));
            for (o, v) in outputs.iter().zip(&r.rms) {
                s.push_str(&format!("{:34} {:>12.4e}  {}\n", o.name, v, o.unit));
            }
            Ok(s)
        }
    }
}

/// A progress bar on stderr, drawn only when stderr is a terminal.
struct Progress {
    total: usize,
    on: bool,
}

impl Progress {
    fn new(total: usize) -> Progress {
        Progress { total, on: std::io::stderr().is_terminal() && total > 20 }
    }
    fn tick(&self, done: usize) {
        if self.on && (done.is_multiple_of((self.total / 50).max(1)) || done + 1 == self.total) {
            let filled = 40 * (done + 1) / self.total;
            eprint!("\r[{}{}] {}/{}", "#".repeat(filled), " ".repeat(40 - filled), done + 1, self.total);
            if done + 1 == self.total {
                eprintln!();
            }
        }
    }
}

fn speed_sweep_cmd(
    car: &CarArgs,
    (v0, v1, n): (f64, f64, usize),
    (depth, dip, rail): (Option<f64>, Option<f64>, Option<f64>),
    format: &str,
    plot_to: Option<PathBuf>,
) -> Res<String> {
    let (name, p) = params(car)?;
    let defaults = RailJoints::staggered_39ft();
    let joints = RailJoints {
        depth: depth.unwrap_or(defaults.depth),
        dip_length: dip.unwrap_or(defaults.dip_length),
        rail_length: rail.unwrap_or(defaults.rail_length),
        ..defaults
    };
    if !(v0 > 0.0 && v1 > v0) {
        return Err(Fail(format!("speeds need 0 < --from < --to, got {v0} and {v1}")));
    }
    if !(joints.depth > 0.0 && joints.dip_length > 0.0 && joints.rail_length > joints.dip_length) {
        return Err(Fail("need --depth > 0 and 0 < --dip < --rail".into()));
    }
    let sys = System::of::<Kernel>(&p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a)?;
    let (tf, ta) = (sys.coord("theta_f")?, sys.coord("theta_a")?);
    let mut outputs = vec![
        Output { name: "roll fore section".into(), unit: "rad".into(), q: vec![(tf, 1.0)], u: vec![], derivative: 0 },
        Output { name: "roll aft section".into(), unit: "rad".into(), q: vec![(ta, 1.0)], u: vec![], derivative: 0 },
    ];
    outputs.extend(standard_outputs(&sys, &p)?);
    let mut tr = TrackResponse::new(&sys, wheels, outputs.clone());
    let speeds = linear_sweep(v0, v1, n)?;
    let bar = Progress::new(speeds.len());
    let rs = track::speed_sweep(&mut tr, &joints, &speeds, |i| bar.tick(i))?;
    let roll: Vec<f64> = rs.iter().map(|r| r.peak[0].max(r.peak[1]).to_degrees()).collect();
    let (imax, rmax) = roll.iter().copied().enumerate().fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a });
    let band: Vec<f64> = speeds.iter().zip(&roll).filter(|(_, r)| **r >= 0.5 * rmax).map(|(v, _)| *v).collect();
    let (b0, b1) = (band.first().copied().unwrap_or(v0), band.last().copied().unwrap_or(v1));
    let mph = |v: f64| v / 0.44704;
    if let Some(prefix) = plot_to {
        let x: Vec<f64> = speeds.iter().map(|v| mph(*v)).collect();
        let series = vec![
            Series { name: "peak roll, fore section (deg)".into(), y: rs.iter().map(|r| r.peak[0].to_degrees()).collect() },
            Series { name: "peak roll, aft section (deg)".into(), y: rs.iter().map(|r| r.peak[1].to_degrees()).collect() },
        ];
        let title =
            format!("staggered {:.0}-ft joints, {:.0} mm dips: carbody roll versus speed", joints.rail_length / 0.3048, joints.depth * 1e3);
        wrote(plot::lines(
            &prefix,
            &Chart { title: &title, x_label: "speed (mph)", y_label: "peak roll angle (deg)", log_x: false, log_y: false },
            &x,
            &series,
        ))?;
    }
    match format {
        "csv" => {
            let mut s = String::from("speed_m_s,speed_mph");
            for o in &outputs {
                s.push_str(&format!(",{} peak ({}),{} rms ({})", o.name, o.unit, o.name, o.unit));
            }
            s.push('\n');
            for r in &rs {
                s.push_str(&format!("{:?},{:?}", r.speed, mph(r.speed)));
                for (pk, rm) in r.peak.iter().zip(&r.rms) {
                    s.push_str(&format!(",{pk:?},{rm:?}"));
                }
                s.push('\n');
            }
            Ok(s)
        }
        "json" => {
            let rows: Vec<String> = rs
                .iter()
                .zip(&roll)
                .map(|(r, d)| format!("    {{\"speed_m_s\": {}, \"peak_roll_deg\": {}}}", num(r.speed), num(*d)))
                .collect();
            Ok(format!(
                "{{\n  \"params\": {},\n  \"peak_speed_m_s\": {},\n  \"peak_roll_deg\": {},\n  \"band_m_s\": [{}, {}],\n  \"sweep\": [\n{}\n  ]\n}}\n",
                json_str(&name),
                num(speeds[imax]),
                num(rmax),
                num(b0),
                num(b1),
                rows.join(",\n")
            ))
        }
        _ => {
            let mut s = format!(
                "{name}: staggered {:.1} m joints, {:.0} mm × {:.1} m cosine dips, {} speeds {v0}–{v1} m/s\n\n",
                joints.rail_length,
                joints.depth * 1e3,
                joints.dip_length,
                speeds.len()
            );
            s.push_str(&format!(
                "largest roll: {rmax:.3}° at {:.2} m/s ({:.1} mph); roll above half of it from {b0:.2} to {b1:.2} m/s ({:.1}–{:.1} mph)\n\n",
                speeds[imax],
                mph(speeds[imax]),
                mph(b0),
                mph(b1)
            ));
            s.push_str("  speed (m/s)  (mph)   peak roll fore (deg)  aft (deg)\n");
            let stride = (rs.len() / 30).max(1);
            for r in rs.iter().step_by(stride) {
                s.push_str(&format!(
                    "  {:10.2}  {:6.1}  {:20.4}  {:9.4}\n",
                    r.speed,
                    mph(r.speed),
                    r.peak[0].to_degrees(),
                    r.peak[1].to_degrees()
                ));
            }
            Ok(s)
        }
    }
}

fn time_cmd(car: &CarArgs, (speed, depth, length): (f64, f64, f64), (duration, dt): (f64, f64), plot_to: Option<PathBuf>) -> Res<String> {
    let (_, p) = params(car)?;
    if !(speed > 0.0 && depth > 0.0 && length > 0.0 && duration > 0.0 && dt > 0.0 && duration / dt <= 1e7) {
        return Err(Fail("need positive --speed, --depth, --length, --duration, --dt and at most 1e7 steps".into()));
    }
    let sys = System::of::<Kernel>(&p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a)?;
    let joint = DippedJoint { depth, length, speed, start: 0.5, left: true, right: true };
    let steps = (duration / dt).round() as usize;
    let n = sys.n();
    let hist = time::newmark(&sys, dt, steps, nalgebra::DVector::zeros(n), nalgebra::DVector::zeros(n), |t, u, ud| {
        joint.inputs(&wheels, t, u, ud)
    })?;
    if let Some(prefix) = plot_to {
        let pick = |c: usize, scale: f64| hist.q.iter().map(|q| q[c] * scale).collect::<Vec<f64>>();
        let series = vec![
            Series { name: "z_f (mm)".into(), y: pick(sys.coord("z_f")?, 1e3) },
            Series { name: "z_a (mm)".into(), y: pick(sys.coord("z_a")?, 1e3) },
            Series { name: "alpha (mrad)".into(), y: pick(sys.coord("alpha")?, 1e3) },
        ];
        let title = format!("dipped joint ({:.0} mm over {length} m) passed at {speed} m/s", depth * 1e3);
        wrote(plot::lines(
            &prefix,
            &Chart { title: &title, x_label: "time (s)", y_label: "displacement", log_x: false, log_y: false },
            &hist.t,
            &series,
        ))?;
    }
    let mut s = String::from("t_s");
    for (c, u) in car::COORDS.iter().zip(car::COORD_UNITS) {
        s.push_str(&format!(",{c} ({u})"));
    }
    s.push('\n');
    for (t, q) in hist.t.iter().zip(&hist.q) {
        s.push_str(&format!("{t:?}"));
        for x in q.iter() {
            s.push_str(&format!(",{x:?}"));
        }
        s.push('\n');
    }
    Ok(s)
}

fn stability_cmd(car: &CarArgs, creep: &CreepArgs, (v0, v1, step): (f64, f64, f64), format: &str, plot_to: Option<PathBuf>) -> Res<String> {
    let (name, p) = creep_params(car, creep)?;
    if !(v0 > 0.0 && v1 > v0 && step > 0.0 && (v1 - v0) / step <= 1e5) {
        return Err(Fail(format!("need 0 < --vmin < --vmax and a positive --step (at most 1e5 steps), got {v0}, {v1}, {step}")));
    }
    let n = ((v1 - v0) / step).ceil() as usize + 1;
    let speeds: Vec<f64> = (0..n).map(|i| (v0 + step * i as f64).min(v1)).collect();
    let bar = Progress::new(speeds.len());
    let mut locus = Vec::with_capacity(speeds.len());
    for (i, &v) in speeds.iter().enumerate() {
        locus.push(stability::eigenvalues::<creep::Kernel>(&p, v)?);
        bar.tick(i);
    }
    let least: Vec<f64> = locus.iter().map(|ev| stability::least_stable(ev).map_or(f64::NAN, |l| l.re)).collect();
    // The scan for the critical speed is the root locus itself; only the bisection is added.
    let crit = match least.iter().position(|r| *r > 0.0) {
        None => None,
        Some(0) => stability::onset::<creep::Kernel>(&p, v0)?,
        Some(k) => stability::refine::<creep::Kernel>(&p, speeds[k - 1], speeds[k], 0.05)?,
    };
    if let Some(prefix) = plot_to {
        // Root locus: Re λ against the damped frequency, coloured by speed band.
        let bands = 5;
        let groups: Vec<(String, Vec<(f64, f64)>)> = (0..bands)
            .map(|b| {
                let (lo, hi) = (b * speeds.len() / bands, (b + 1) * speeds.len() / bands);
                let pts = locus[lo..hi]
                    .iter()
                    .flat_map(|ev| ev.iter().filter(|l| l.im > 0.0 && l.re > -40.0).map(|l| (l.re, l.im / (2.0 * std::f64::consts::PI))))
                    .collect();
                (format!("V = {:.0}–{:.0} m/s", speeds[lo], speeds[hi - 1]), pts)
            })
            .collect();
        let title = format!("root locus with creep forces, {name}");
        wrote(plot::scatter(
            &prefix,
            &Chart { title: &title, x_label: "Re λ (1/s)", y_label: "Im λ / 2π (Hz)", log_x: false, log_y: false },
            &groups,
        ))?;
    }
    let mph = |v: f64| v / 0.44704;
    if format == "json" {
        let c = match &crit {
            Some(c) => format!(
                "{{\"speed_m_s\": {}, \"frequency_hz\": {}, \"eigenvalue\": [{}, {}], \"mode\": {}}}",
                num(c.speed),
                num(c.frequency_hz),
                num(c.eigenvalue.re),
                num(c.eigenvalue.im),
                json_str(&c.label.describe())
            ),
            None => "null".into(),
        };
        let rows: Vec<String> =
            speeds.iter().zip(&least).map(|(v, r)| format!("    {{\"speed_m_s\": {}, \"max_real_part\": {}}}", num(*v), num(*r))).collect();
        return Ok(format!(
            "{{\n  \"params\": {},\n  \"critical\": {c},\n  \"sweep\": [\n{}\n  ]\n}}\n",
            json_str(&name),
            rows.join(",\n")
        ));
    }
    let mut s = format!("{name}: linear creep, eigenvalues from {v0} to {v1} m/s in steps of {step}\n\n");
    match &crit {
        Some(c) if c.speed <= v0 => s.push_str(&format!(
            "unstable already at {v0} m/s, the lowest speed scanned (lower --vmin to find the onset); least stable mode {:.3} Hz: {}\n\n",
            c.frequency_hz,
            c.label.describe()
        )),
        Some(c) => s.push_str(&format!(
            "critical speed: {:.1} m/s ({:.1} mph), mode at onset {:.3} Hz: {}\n\n",
            c.speed,
            mph(c.speed),
            c.frequency_hz,
            c.label.describe()
        )),
        None => s.push_str(&format!("stable from {v0} to {v1} m/s\n\n")),
    }
    s.push_str("  speed (m/s)  (mph)   largest Re λ (1/s)\n");
    let stride = (speeds.len() / 30).max(1);
    for (v, r) in speeds.iter().zip(&least).step_by(stride) {
        s.push_str(&format!("  {v:10.2}  {:6.1}  {r:12.4}\n", mph(*v)));
    }
    Ok(s)
}

fn study_cmd(
    car: &CarArgs,
    creep: &CreepArgs,
    param: &[String],
    (x0, x1, steps, v0, v1): (f64, f64, usize, f64, f64),
    format: &str,
    plot_to: Option<PathBuf>,
) -> Res<String> {
    let (name, p) = creep_params(car, creep)?;
    let names: Vec<&str> = param.iter().map(|s| s.trim()).filter(|n| !n.is_empty()).collect();
    let param = names.join("+");
    if names.is_empty() {
        return Err(Fail("--param needs at least one parameter name".into()));
    }
    if let Some(bad) = names.iter().find(|n| p.get(n).is_none()) {
        return Err(Fail(format!("unknown parameter `{bad}` of {}", creep::MODEL)));
    }
    if names.contains(&"V") {
        return Err(Fail("--param V: the speed is what the study scans (--vmin, --vmax); choose a design parameter".into()));
    }
    if !(x0.is_finite() && x1.is_finite() && x1 != x0) {
        return Err(Fail("--from and --to are required and must differ".into()));
    }
    stability::check_scan(v0, v1, stability::STUDY_STEP)?;
    let values = linear_sweep(x0.min(x1), x0.max(x1), steps)?;
    // Every set is validated before any work starts: a bad value is a named error, not a gap.
    let sets: Vec<creep::Params> = values
        .iter()
        .map(|&x| {
            let mut q = p;
            for n in &names {
                q.set(n, x);
            }
            q.validate().map(|()| q).map_err(|e| Fail(format!("{param} = {x}: {e}")))
        })
        .collect::<Res<_>>()?;
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(sets.len());
    let bar = Progress::new(sets.len());
    let crit: Vec<Option<f64>> = stability::study::<creep::Kernel>(&sets, v0, v1, |d| bar.tick(d))
        .into_iter()
        .map(|r| r.map(|c| c.map(|c| c.speed)))
        .collect::<Result<_, _>>()?;
    if let Some(prefix) = plot_to {
        let y: Vec<f64> = crit.iter().map(|c| c.unwrap_or(f64::NAN)).collect();
        let title = format!("critical speed versus {param}, {name}");
        let unit = creep::PARAM_UNITS[creep::PARAMS.iter().position(|n| *n == names[0]).unwrap_or(0)];
        wrote(plot::lines(
            &prefix,
            &Chart { title: &title, x_label: &format!("{param} ({unit})"), y_label: "critical speed (m/s)", log_x: false, log_y: false },
            &values,
            &[Series { name: format!("critical speed (stable up to {v1} m/s: no point)"), y }],
        ))?;
    }
    let show = |c: &Option<f64>| c.map_or(format!("> {v1}"), |v| format!("{v:.1}"));
    if format == "csv" {
        let mut s = format!("{param},critical_speed_m_s,critical_speed_mph\n");
        for (x, c) in values.iter().zip(&crit) {
            match c {
                Some(v) => s.push_str(&format!("{x:?},{v:?},{:?}\n", v / 0.44704)),
                None => s.push_str(&format!("{x:?},,\n")),
            }
        }
        return Ok(s);
    }
    let mut s = format!(
        "{name}: critical speed versus {param}, {} values on {workers} threads\n\n  {param:>14}  critical speed (m/s)\n",
        values.len()
    );
    for (x, c) in values.iter().zip(&crit) {
        s.push_str(&format!("  {x:>14.6e}  {}\n", show(c)));
    }
    Ok(s)
}
