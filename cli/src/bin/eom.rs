//! `eom`: any `.eom` model from the shell, compiled at run time — no Rust toolchain
//! needed. Results equal the generated kernel's (tests/runtime.rs).
//!
//! Exit codes: 0 success, 2 a bad model, parameter set or argument (a named error on
//! stderr, nothing on stdout).

use ::cli::cli::{self, DesignArgs, Fail, Progress, Res, count, finite};
use ::cli::commands::{self, FrfResult, OptimizeResult, StabilityResult, StudyResult, no_names};
use ::cli::optimize::{Problem, Variable};
use ::cli::paramfile;
use ::cli::report::{Format, Report};
use ::cli::runtime::Runtime;
use analysis::bands::ScanSpec;
use analysis::frf::{linear_sweep, log_sweep};
use analysis::stability::SpeedFamily;
use analysis::{Parametric, time};
use clap::{CommandFactory, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Linear mechanical models written in the .eom language, analysed from the shell:
/// matrices, modes, frequency and time response, hunting stability, design studies.
#[derive(Debug, Parser)]
#[command(name = "eom", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Compile a model and say what it has (or where it is wrong).
    Check {
        /// The model file.
        model: PathBuf,
    },
    /// M, C, K, B0, B1 at a parameter set.
    Matrices {
        #[command(flatten)]
        set: SetArgs,
    },
    /// The static deflection under the model's steady loads (`load` statements): K q = Q0.
    Static {
        #[command(flatten)]
        set: SetArgs,
    },
    /// Undamped and damped modes, labelled by their dominant coordinates.
    Modes {
        #[command(flatten)]
        set: SetArgs,
    },
    /// Frequency response H(jω) = Z⁻¹B, with a Bode plot.
    Frf {
        #[command(flatten)]
        set: SetArgs,
        /// Inputs (comma-separated; default: the first input).
        #[arg(long, value_delimiter = ',')]
        input: Vec<String>,
        /// Output coordinates or `output`s (comma-separated; default: all of both).
        #[arg(long, value_delimiter = ',')]
        output: Vec<String>,
        /// Lowest frequency, Hz.
        #[arg(long, default_value_t = 0.1, value_parser = finite, allow_negative_numbers = true)]
        from: f64,
        /// Highest frequency, Hz.
        #[arg(long, default_value_t = 50.0, value_parser = finite, allow_negative_numbers = true)]
        to: f64,
        /// Number of frequencies.
        #[arg(long, default_value_t = 200, value_parser = count)]
        points: usize,
        /// Frequency spacing.
        #[arg(long, default_value = "log", value_parser = ["log", "linear"])]
        scale: String,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Time response from rest to a smooth step or a sine in one input (Newmark).
    Time {
        #[command(flatten)]
        set: SetArgs,
        /// The input driven (default: the first input).
        #[arg(long)]
        input: Option<String>,
        /// Signal shape.
        #[arg(long, default_value = "step", value_parser = ["step", "sine"])]
        signal: String,
        /// Amplitude, in the input's unit.
        #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
        amplitude: f64,
        /// Step: rise time (half-cosine), s. Sine: ignored.
        #[arg(long, default_value_t = 0.01, value_parser = finite, allow_negative_numbers = true)]
        rise: f64,
        /// Sine: frequency, Hz.
        #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
        frequency: f64,
        /// Duration, s.
        #[arg(long, default_value_t = 2.0, value_parser = finite, allow_negative_numbers = true)]
        duration: f64,
        /// Time step, s.
        #[arg(long, default_value_t = 0.001, value_parser = finite, allow_negative_numbers = true)]
        dt: f64,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Unstable speed bands: every crossing of the imaginary axis, each band's onset,
    /// end, class and mode; plots of the largest Re λ (bands shaded) and the root locus.
    Stability {
        #[command(flatten)]
        set: SetArgs,
        #[command(flatten)]
        speed: SpeedArgs,
        /// Speed step of the scan, m/s (a band narrower than this may be missed).
        #[arg(long, default_value_t = 0.5, value_parser = finite, allow_negative_numbers = true)]
        step: f64,
        /// Bisection bracket of each crossing before it is polished to rounding level, m/s.
        #[arg(long, default_value_t = 0.01, value_parser = finite, allow_negative_numbers = true)]
        tol: f64,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Unstable bands versus one design parameter (or several set alike), in parallel.
    Study {
        #[command(flatten)]
        set: SetArgs,
        #[command(flatten)]
        speed: SpeedArgs,
        /// Parameters to vary together (comma-separated).
        #[arg(long, value_delimiter = ',', required = true)]
        param: Vec<String>,
        /// First value.
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        from: f64,
        /// Last value.
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        to: f64,
        /// Number of values.
        #[arg(long, default_value_t = 10, value_parser = count)]
        steps: usize,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Maximise the hunting speed (the first band that opens in the scan) over design
    /// variables (L-BFGS on exact gradients, several starts in parallel), with every mode
    /// stable over --operating and, with --body and --zeta, the body modes damped there.
    Optimize {
        #[command(flatten)]
        set: SetArgs,
        #[command(flatten)]
        speed: SpeedArgs,
        #[command(flatten)]
        design: DesignArgs,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Print a shell completion script.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// A model and its parameter set.
#[derive(Debug, Clone, clap::Args)]
struct SetArgs {
    /// The model file (.eom).
    model: PathBuf,
    /// A TOML parameter set: every parameter of the model, optional [meta].
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Overrides one parameter, e.g. `--set k1=2e5` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// The speed scan of stability and study.
#[derive(Debug, Clone, clap::Args)]
struct SpeedArgs {
    /// The speed parameter (default: the model's only parameter in m/s).
    #[arg(long = "speed-param", visible_alias = "speed", value_name = "PARAM")]
    speed: Option<String>,
    /// Body coordinates (comma-separated): an oscillatory band whose mode has most of its
    /// kinetic energy in them is body hunting, else truck hunting (default: neither).
    #[arg(long, value_delimiter = ',', value_name = "COORDS")]
    body: Vec<String>,
    /// Lowest speed, m/s (0 allowed when the model does not divide by the speed).
    #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
    vmin: f64,
    /// Highest speed, m/s.
    #[arg(long, default_value_t = 60.0, value_parser = finite, allow_negative_numbers = true)]
    vmax: f64,
}

/// Where plots go: nowhere unless asked.
#[derive(Debug, Clone, clap::Args)]
struct PlotArgs {
    /// Write the plot as PREFIX.svg and PREFIX.png.
    #[arg(long, value_name = "PREFIX")]
    plot: Option<PathBuf>,
}

const TOOL: &str = "eom";

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Check { model } => check(&model),
        Command::Matrices { set } => with_set(&set, |m, v, _| Ok(commands::matrices(m, v)?)),
        Command::Static { set } => with_set(&set, |m, v, title| Ok(commands::statics(m, v, title)?)),
        Command::Modes { set } => with_set(&set, |m, v, title| Ok(commands::modes(&m.system(v)?.checked()?, title, &no_names)?)),
        Command::Frf { set, input, output, from, to, points, scale, plot } => with_set(&set, |m, v, title| {
            let sys = m.system(v)?;
            let freqs = if scale == "log" { log_sweep(from, to, points)? } else { linear_sweep(from, to, points)? };
            let inputs = if input.is_empty() { sys.inputs.iter().take(1).cloned().collect() } else { input.clone() };
            let outs = m.outputs_unchecked(v);
            let outputs = if output.is_empty() { sys.coords.iter().chain(&outs.names).cloned().collect() } else { output.clone() };
            if inputs.is_empty() {
                return Err(Fail(format!("model `{}` has no input to respond to", m.name())));
            }
            let r = FrfResult::compute_with(&sys, &outs, &inputs, &outputs, freqs)?;
            if let Some(prefix) = &plot.plot {
                cli::wrote(TOOL, r.plot(prefix, &format!("{}: frequency response", m.name())))?;
            }
            Ok(r.report(title))
        }),
        Command::Time { set, input, signal, amplitude, rise, frequency, duration, dt, plot } => with_set(&set, |m, v, title| {
            let sys = m.system(v)?.checked()?;
            let drive = Drive { signal: &signal, amplitude, rise, frequency };
            time_cmd(&sys, &m.outputs_unchecked(v), input.as_deref(), &drive, (duration, dt), plot.plot.as_deref(), title)
        }),
        Command::Stability { set, speed, step, tol, plot } => with_set(&set, |m, v, title| {
            let name = speed_param(m, speed.speed.as_deref())?;
            let family = SpeedFamily::new(m, v.to_vec(), &name)?;
            let body = body_coords(m, v, &speed.body)?;
            let spec = ScanSpec { v_min: speed.vmin, v_max: speed.vmax, step, tol };
            let bar = Progress::new(spec.grid()?.len());
            let r = StabilityResult::compute(&family, spec, &body, &no_names, |i| bar.tick(i))?;
            if let Some(prefix) = &plot.plot {
                cli::wrote(TOOL, r.plot_growth(prefix, &format!("{}: largest Re λ and unstable bands", m.name())))?;
                cli::wrote(TOOL, r.plot_locus(&commands::locus_prefix(prefix), &format!("{}: root locus", m.name())))?;
            }
            Ok(r.report(title))
        }),
        Command::Study { set, speed, param, from, to, steps, plot } => {
            with_set(&set, |m, v, title| study_cmd(m, v, (&param, from, to, steps), &speed, plot.plot.as_deref(), title))
        }
        Command::Optimize { set, speed, design, plot } => {
            with_set(&set, |m, v, title| optimize_cmd(m, v, &speed, &design, plot.plot.as_deref(), title))
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), TOOL, &mut std::io::stdout());
            return ExitCode::SUCCESS;
        }
    };
    cli::finish(TOOL, result)
}

/// Compiles the model (a failure prints the located diagnostics and exits 2).
fn load_model(path: &Path) -> Res<Runtime> {
    let model = Runtime::load(path).map_err(|report| Fail(format!("the model does not compile:\n{}", report.render_plain())))?;
    if !model.warnings().diagnostics.is_empty() {
        eprint!("{}", model.warnings().render_plain());
    }
    Ok(model)
}

fn check(path: &Path) -> Res<String> {
    let m = load_model(path)?;
    let c = m.compiled();
    let mut s = format!("{}: model `{}` compiles\n", path.display(), c.model.name);
    let list = |kind: &str, syms: &[model_spec::Symbol]| {
        let items: Vec<String> = syms.iter().map(|x| format!("{} ({})", x.name, x.unit)).collect();
        format!("  {} {kind}: {}\n", syms.len(), items.join(", "))
    };
    s.push_str(&list("coordinates", &c.model.coords));
    s.push_str(&list("inputs", &c.model.inputs));
    s.push_str(&list("parameters", &c.model.params));
    if !c.model.derived.is_empty() {
        let items: Vec<String> = c.model.derived.iter().map(|d| format!("{} ({})", d.name, d.dim.written())).collect();
        s.push_str(&format!("  {} derived parameters: {}\n", items.len(), items.join(", ")));
    }
    Ok(s)
}

/// Loads the model and its parameter set (file, then `--set` overrides, validated),
/// runs `f` on them and renders its report.
fn with_set(set: &SetArgs, f: impl FnOnce(&Runtime, &[f64], &str) -> Res<Report>) -> Res<String> {
    let model = load_model(&set.model)?;
    let (name, values) = param_values(&model, set)?;
    let title = format!("{} with {name}", model.name());
    cli::render(f(&model, &values, &title), set.format)
}

fn param_values(model: &Runtime, set: &SetArgs) -> Res<(String, Vec<f64>)> {
    let names = model.param_names();
    let (name, mut values) = match &set.params {
        Some(path) => {
            let file = paramfile::load(model, path).map_err(|e| Fail(format!("{e} [{}]", e.kind())))?;
            cli::warn(TOOL, &file.warnings);
            let shown = if file.name.is_empty() { path.display().to_string() } else { file.name };
            (shown, file.values)
        }
        None if names.is_empty() || names.len() == set.sets.len() => ("--set values".to_string(), vec![f64::NAN; names.len()]),
        None => {
            return Err(Fail(format!(
                "model `{}` has parameters ({}): give --params FILE (or every one with --set NAME=VALUE)",
                model.name(),
                names.join(", ")
            )));
        }
    };
    for s in &set.sets {
        let (k, v) = s.split_once('=').ok_or_else(|| Fail(format!("--set {s}: write NAME=VALUE")))?;
        let i = model.param(k.trim())?;
        values[i] = finite(v.trim()).map_err(|e| Fail(format!("--set {s}: {e}")))?;
    }
    if let Some(n) = names.iter().zip(&values).find(|(_, v)| v.is_nan()).map(|(n, _)| n) {
        return Err(Fail(format!("parameter `{n}` has no value: give it with --set {n}=VALUE")));
    }
    model.validate(&values).map_err(|e| Fail(format!("{name}: {e} [invalid]")))?;
    Ok((name, values))
}

/// The speed parameter: the one named, or the only parameter in m/s.
fn speed_param(model: &dyn Parametric, given: Option<&str>) -> Res<String> {
    if let Some(name) = given {
        model.param(name)?;
        return Ok(name.to_string());
    }
    let speeds: Vec<&String> = model.param_names().iter().zip(model.param_units()).filter(|(_, u)| *u == "m/s").map(|(n, _)| n).collect();
    match speeds.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(Fail(format!("model `{}` has no parameter in m/s to scan as the speed: name it with --speed-param PARAM", model.name()))),
        many => Err(Fail(format!(
            "model `{}` has several parameters in m/s ({}): name the speed with --speed-param PARAM",
            model.name(),
            many.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// Indices of the `--body` coordinates.
fn body_coords(m: &dyn Parametric, values: &[f64], names: &[String]) -> Res<Vec<usize>> {
    if names.is_empty() {
        return Ok(Vec::new());
    }
    let sys = m.system(values)?;
    Ok(names.iter().map(|n| sys.coord(n.trim())).collect::<Result<_, _>>()?)
}

/// The input signal of `eom time`.
struct Drive<'a> {
    signal: &'a str,
    amplitude: f64,
    rise: f64,
    frequency: f64,
}

impl Drive<'_> {
    /// u(t) and u̇(t): a half-cosine step (so u̇ is finite and B1 u̇ is honoured), or a sine.
    fn at(&self, t: f64) -> (f64, f64) {
        let (a, pi) = (self.amplitude, std::f64::consts::PI);
        if self.signal == "sine" {
            let w = 2.0 * pi * self.frequency;
            (a * (w * t).sin(), a * w * (w * t).cos())
        } else if t >= self.rise {
            (a, 0.0)
        } else {
            let x = pi * t / self.rise;
            (0.5 * a * (1.0 - x.cos()), 0.5 * a * pi / self.rise * x.sin())
        }
    }
}

fn time_cmd(
    sys: &analysis::Checked,
    outs: &analysis::Outputs,
    input: Option<&str>,
    drive: &Drive<'_>,
    (duration, dt): (f64, f64),
    plot: Option<&Path>,
    title: &str,
) -> Res<Report> {
    if !(duration > 0.0 && dt > 0.0 && duration / dt <= 1e7 && drive.rise > 0.0 && drive.frequency > 0.0) {
        return Err(Fail("need positive --duration, --dt, --rise, --frequency and at most 1e7 steps".into()));
    }
    let j = match input {
        Some(name) => sys.input(name)?,
        None if sys.nu() > 0 => 0,
        None => return Err(Fail("the model has no input to drive".into())),
    };
    let steps = (duration / dt).round() as usize;
    let n = sys.n();
    let hist = time::newmark(sys, dt, steps, nalgebra::DVector::zeros(n), nalgebra::DVector::zeros(n), |t, u, ud| {
        (u[j], ud[j]) = drive.at(t);
    })?;
    if let Some(prefix) = plot {
        let all: Vec<usize> = (0..n.min(6)).collect();
        cli::wrote(TOOL, commands::time_plot(sys, &hist, &all, prefix, &format!("{title}: {} in {}", drive.signal, sys.inputs[j])))?;
    }
    let nu = sys.nu();
    let inputs = |t: f64| {
        let mut u = vec![0.0; nu];
        u[j] = drive.at(t).0;
        u
    };
    Ok(commands::time_report_with(
        sys,
        &hist,
        outs,
        &inputs,
        &format!("{title}: {} of {} {} in {}", drive.signal, drive.amplitude, sys.input_units[j], sys.inputs[j]),
    ))
}

fn study_cmd(
    m: &Runtime,
    base: &[f64],
    (param, from, to, steps): (&[String], f64, f64, usize),
    speed: &SpeedArgs,
    plot: Option<&Path>,
    title: &str,
) -> Res<Report> {
    let name = speed_param(m, speed.speed.as_deref())?;
    let body = body_coords(m, base, &speed.body)?;
    let bar = Progress::new(steps);
    let r =
        StudyResult::compute(m, base, (param, &name, &body), (from, to, steps), (speed.vmin, speed.vmax), |d| bar.tick(d)).map_err(Fail)?;
    if let Some(prefix) = plot {
        cli::wrote(TOOL, r.plot(prefix, title))?;
    }
    Ok(r.report(title))
}

fn optimize_cmd(m: &Runtime, base: &[f64], speed: &SpeedArgs, design: &DesignArgs, plot: Option<&Path>, title: &str) -> Res<Report> {
    let name = speed_param(m, speed.speed.as_deref())?;
    let family = SpeedFamily::new(m, base.to_vec(), &name)?;
    let body = body_coords(m, base, &speed.body)?;
    let vars = design.vars.iter().map(|s| Variable::parse(s, m.param_names(), base)).collect::<Result<Vec<_>, _>>().map_err(Fail)?;
    if vars.iter().any(|v| v.name == name) {
        return Err(Fail(format!("--vars {name}: the speed is what the scans vary; choose design parameters")));
    }
    let scan = ScanSpec { v_min: speed.vmin, v_max: speed.vmax, step: design.step, tol: analysis::study::STUDY_TOL };
    scan.grid()?;
    let constraints = design.operating_constraints(&family, &body, None)?;
    let problem = Problem { family, vars, scan, body, constraints };
    let bar = Progress::new(design.starts * (1 + design.pareto as usize));
    let r = OptimizeResult::compute(&problem, (design.starts, design.iters as u64, design.pareto as usize), |d| bar.tick(d))?;
    if let Some(prefix) = plot {
        cli::wrote(TOOL, r.plot(prefix, &format!("{}: optimum", m.name())))?;
    }
    Ok(r.report(&format!("{title}: {} over {}", r.objective, design.vars.join(", "))))
}
