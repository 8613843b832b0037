//! `freightcar`: the 13-DOF freight car of the FRA report, from the command line.
//!
//! Exit codes: 0 success, 2 bad arguments or a bad parameter set (a named error on
//! stderr, nothing on stdout).

use ::cli::cli::{self, DesignArgs, Fail, Progress, Res, count, finite};
use ::cli::commands::{self, FrfResult, OptimizeResult, StabilityResult, StudyResult, mph};
use ::cli::optimize::{Problem, Variable};
use ::cli::paramfile::{self, ParamFile};
use ::cli::plot::{self, Chart, Series};
use ::cli::report::{Cell, Format, Report, Table};
use analysis::bands::ScanSpec;
use analysis::frf::{linear_sweep, log_sweep};
use analysis::stability::SpeedFamily;
use analysis::time::{self, DippedJoint};
use analysis::track::{self, Output, RailJoints, TrackClass, TrackResponse};
use analysis::{Generated, Parametric, System};
use clap::{CommandFactory, Parser, Subcommand};
use freightcar::car::mode_name;
use freightcar::data;
use kernels::generated::freight_car_13dof::{self as car, Kernel};
use kernels::generated::freight_car_13dof_creep as creep;
use nalgebra::DVector;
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
        /// Accepted for uniform scripts: matrices writes no plot.
        #[arg(long)]
        no_plot: bool,
    },
    /// Undamped and damped modes, labelled by their dominant coordinates.
    Modes {
        #[command(flatten)]
        car: CarArgs,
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
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Hunting with creep forces: every unstable speed band (onset, end, body or truck
    /// hunting, frequency, wavelength), every crossing; growth and root-locus plots.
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
        /// Speed step of the scan, m/s (a band narrower than this may be missed).
        #[arg(long, default_value_t = 0.5, value_parser = finite, allow_negative_numbers = true)]
        step: f64,
        /// Bisection bracket of each crossing before it is polished to rounding level, m/s.
        #[arg(long, default_value_t = 0.01, value_parser = finite, allow_negative_numbers = true)]
        tol: f64,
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
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Truck design optimization: maximise the hunting speed (the first band that opens,
    /// body or truck hunting) over design variables (L-BFGS on exact gradients, several
    /// starts on all cores) with every mode stable over the operating range (1–30 m/s), the
    /// body modes damped to --zeta there and, with --rms-max, a carbody RMS response on an
    /// FRA class limited; --pareto traces the optimum against the last constraint's limit.
    Optimize {
        #[command(flatten)]
        car: CarArgs,
        #[command(flatten)]
        creep: CreepArgs,
        #[command(flatten)]
        design: DesignArgs,
        /// Lowest speed of the scans, m/s.
        #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
        vmin: f64,
        /// Highest speed of the scans, m/s.
        #[arg(long, default_value_t = 60.0, value_parser = finite, allow_negative_numbers = true)]
        vmax: f64,
        /// Upper limit of the carbody RMS response (no RMS constraint without it).
        #[arg(long, value_parser = finite, allow_negative_numbers = true)]
        rms_max: Option<f64>,
        /// The response limited: vertical acceleration over the fore truck, the aft truck or at the car centre.
        #[arg(long, default_value = "centre", value_parser = ["fore", "aft", "centre"])]
        rms_output: String,
        /// FRA track class of the RMS constraint (1 worst … 6 best).
        #[arg(long, default_value_t = 4)]
        rms_class: u8,
        /// Speed of the RMS constraint, m/s.
        #[arg(long, default_value_t = 25.0, value_parser = finite)]
        rms_speed: f64,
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
    /// The bundled car: freightcar/data/{loaded,empty}_100t.toml.
    #[arg(long, default_value = "loaded", value_parser = ["loaded", "empty"])]
    car: String,
    /// A TOML parameter set instead of the bundled car's.
    #[arg(long, value_name = "FILE")]
    params: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// The creep set layered on the car's (stability, study).
#[derive(Debug, Clone, clap::Args)]
struct CreepArgs {
    /// Creep parameters (default: freightcar/data/creep_{loaded,empty}_100t.toml; required with --params).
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

const TOOL: &str = "freightcar";

/// The creep model's speed parameter.
const SPEED: &str = "V";

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Matrices { car, no_plot: _ } => {
            run(&car, |p, _| Ok(commands::matrices(&Generated::<Kernel>::new(), &Generated::<Kernel>::values(p))?))
        }
        Command::Modes { car, no_plot: _ } => {
            run(&car, |p, title| Ok(commands::modes(&System::of::<Kernel>(p).checked()?, title, &mode_name)?))
        }
        Command::Frf { car, input, output, from, to, points, scale, plot } => run(&car, |p, title| {
            let freqs = if scale == "log" { log_sweep(from, to, points)? } else { linear_sweep(from, to, points)? };
            let r = FrfResult::compute(&System::of::<Kernel>(p), &input, &output, freqs)?;
            if let Some(prefix) = plot.prefix("frf") {
                cli::wrote(TOOL, r.plot(&prefix, "freight car frequency response"))?;
            }
            Ok(r.report(title))
        }),
        Command::Track { car, class, speed, from, to, points, plot } => {
            run(&car, |p, title| track_cmd(p, title, (class, speed), (from, to, points), plot.prefix("track")))
        }
        Command::SpeedSweep { car, from, to, steps, depth, dip, rail, plot } => {
            run(&car, |p, title| speed_sweep_cmd(p, title, (from, to, steps), (depth, dip, rail), plot.prefix("speed-sweep")))
        }
        Command::Time { car, speed, depth, length, duration, dt, plot } => {
            run(&car, |p, title| time_cmd(p, title, (speed, depth, length), (duration, dt), plot.prefix("time")))
        }
        Command::Stability { car, creep, vmin, vmax, step, tol, plot } => {
            let spec = ScanSpec { v_min: vmin, v_max: vmax, step, tol };
            run_creep(&car, &creep, |m, v, title| stability_cmd(m, v, title, spec, plot.prefix("stability")))
        }
        Command::Study { car, creep, param, from, to, steps, vmin, vmax, plot } => {
            run_creep(&car, &creep, |m, v, title| study_cmd(m, v, title, &param, (from, to, steps, vmin, vmax), plot.prefix("study")))
        }
        Command::Optimize { car, creep, design, vmin, vmax, rms_max, rms_output, rms_class, rms_speed, plot } => {
            let rms = match rms_max {
                Some(limit) if limit <= 0.0 => Err(Fail(format!("--rms-max {limit}: an RMS limit must be positive"))),
                Some(limit) => car_file(&car).map(|f| Some((f.values, rms_output.clone(), rms_class, rms_speed, limit))),
                None => Ok(None),
            };
            rms.and_then(|rms| {
                run_creep(&car, &creep, |m, v, title| optimize_cmd(m, v, title, (&design, vmin, vmax, rms), plot.prefix("optimize")))
            })
        }
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut Cli::command(), TOOL, &mut std::io::stdout());
            return ExitCode::SUCCESS;
        }
    };
    cli::finish(TOOL, result)
}

/// The bundled car chosen by `--car` (loaded or empty): its set and its creep set.
fn bundled_car(car: &CarArgs) -> (&'static str, &'static str, &'static str) {
    if car.car == "empty" {
        ("empty_100t.toml", data::EMPTY_100T, data::CREEP_EMPTY_100T)
    } else {
        ("loaded_100t.toml", data::LOADED_100T, data::CREEP_LOADED_100T)
    }
}

fn read(path: &str) -> Res<String> {
    std::fs::read_to_string(path).map_err(|e| Fail(format!("{path}: cannot read: {e} [io]")))
}

/// A parameter file's name, after printing its warnings.
fn loaded(file: Result<ParamFile, paramfile::ParamFileError>) -> Res<ParamFile> {
    let file = file.map_err(|e| Fail(format!("{e} [{}]", e.kind())))?;
    cli::warn(TOOL, &file.warnings);
    Ok(file)
}

/// The car's parameter set, then `f` on it, rendered in the chosen format.
fn run(car: &CarArgs, f: impl FnOnce(&car::Params, &str) -> Res<Report>) -> Res<String> {
    let file = car_file(car)?;
    let p = Generated::<Kernel>::params(&file.values).ok_or_else(|| Fail("internal: parameter count".into()))?;
    cli::render(f(&p, &format!("{} with {}", car::MODEL, file.name)), car.format)
}

/// The car's parameter set: the bundled one or `--params`.
fn car_file(car: &CarArgs) -> Res<ParamFile> {
    let (name, text, _) = bundled_car(car);
    let model = Generated::<Kernel>::new();
    loaded(match &car.params {
        Some(path) => paramfile::load(&model, Path::new(&path)),
        None => paramfile::parse(&model, text, &format!("bundled {name}")),
    })
}

/// The car's set with its creep set layered on (parameters of the creep model), then `f`.
fn run_creep(car: &CarArgs, creep: &CreepArgs, f: impl FnOnce(&dyn Parametric, &[f64], &str) -> Res<Report>) -> Res<String> {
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
                "--params {} needs its creep set: give --creep FILE (the bundled ones are freightcar/data/creep_loaded_100t.toml and creep_empty_100t.toml)",
                base.1
            )));
        }
        None => (creep_text.to_string(), format!("bundled creep_{name}")),
    };
    let (car_model, creep_model) = (Generated::<Kernel>::new(), Generated::<creep::Kernel>::new());
    let file = loaded(paramfile::parse_layered((&car_model, (&base.0, &base.1)), &creep_model, (&extra.0, &extra.1)))?;
    cli::render(f(&creep_model, &file.values, &file.name), car.format)
}

/// The track outputs by unit, one chart each: `(file suffix, title, unit)`.
const TRACK_CHARTS: [(&str, &str, &str); 3] = [
    ("vertical", "carbody vertical acceleration", "m/s^2"),
    ("roll", "carbody roll acceleration", "rad/s^2"),
    ("deflection", "spring deflection", "m"),
];

fn track_cmd(
    p: &car::Params,
    title: &str,
    (class_num, speed): (u8, f64),
    (f0, f1, n): (f64, f64, usize),
    plot_to: Option<PathBuf>,
) -> Res<Report> {
    let class = TrackClass::new(class_num)?;
    let sys = System::of::<Kernel>(p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a)?;
    let outputs = freightcar::car::standard_outputs(&p.to_array())?;
    let mut tr = TrackResponse::new(&sys, wheels, outputs.clone());
    let freqs = log_sweep(f0, f1, n)?;
    let r = track::random_response(&mut tr, class, speed, &freqs)?;
    if let Some(prefix) = plot_to {
        // Every output is drawn, one chart per unit (PSDs of different units share no axis).
        for (suffix, what, unit) in TRACK_CHARTS {
            let series: Vec<Series> =
                outputs.iter().zip(&r.psd).filter(|(o, _)| o.unit == unit).map(|(o, s)| Series::new(o.name.clone(), s.clone())).collect();
            let title = format!("{what} PSD, FRA class {} track at {speed} m/s ({:.0} mph)", class.number(), mph(speed));
            let y = format!("PSD (({unit})²/Hz)");
            let chart = Chart { title: &title, x_label: "frequency (Hz)", y_label: &y, log_x: true, log_y: true };
            cli::wrote(TOOL, plot::lines(&PathBuf::from(format!("{}-{suffix}", prefix.display())), &chart, &freqs, &series))?;
        }
    }
    let mut rep = Report::new(format!(
        "{title}: FRA class {} track at {speed} m/s ({:.1} mph), vertical profile and cross-level, {f0}–{f1} Hz",
        class.number(),
        mph(speed)
    ));
    let mut rms = Table::new("rms", &[("output", ""), ("rms", ""), ("unit", "")]);
    for (o, v) in outputs.iter().zip(&r.rms) {
        rms.row(vec![o.name.as_str().into(), Cell::Num(*v), o.unit.as_str().into()]);
    }
    let mut psd = Table::new("psd", &[("frequency", "Hz")]);
    psd.text_columns = Some(4);
    for o in &outputs {
        psd.column(format!("{} PSD", o.name), format!("({})²/Hz", o.unit));
    }
    for (k, f) in freqs.iter().enumerate() {
        let mut row = vec![Cell::Num(*f)];
        row.extend(r.psd.iter().map(|s| Cell::Num(s[k])));
        psd.row(row);
    }
    rep.tables.extend([rms, psd]);
    rep.text_rows = Some(20);
    Ok(rep)
}

fn speed_sweep_cmd(
    p: &car::Params,
    title: &str,
    (v0, v1, n): (f64, f64, usize),
    (depth, dip, rail): (Option<f64>, Option<f64>, Option<f64>),
    plot_to: Option<PathBuf>,
) -> Res<Report> {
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
    let sys = System::of::<Kernel>(p);
    let wheels = freightcar::car::wheels(&sys, p.l, p.a)?;
    let (tf, ta) = (sys.coord("theta_f")?, sys.coord("theta_a")?);
    let mut outputs = vec![
        Output { name: "roll fore section".into(), unit: "rad".into(), q: vec![(tf, 1.0)], u: vec![], derivative: 0 },
        Output { name: "roll aft section".into(), unit: "rad".into(), q: vec![(ta, 1.0)], u: vec![], derivative: 0 },
    ];
    outputs.extend(freightcar::car::standard_outputs(&p.to_array())?);
    let mut tr = TrackResponse::new(&sys, wheels, outputs.clone());
    let speeds = linear_sweep(v0, v1, n)?;
    let bar = Progress::new(speeds.len());
    let rs = track::speed_sweep(&mut tr, &joints, &speeds, |i| bar.tick(i))?;
    let roll: Vec<f64> = rs.iter().map(|r| r.peak[0].max(r.peak[1]).to_degrees()).collect();
    let (imax, rmax) = roll.iter().copied().enumerate().fold((0, 0.0), |a, (i, v)| if v > a.1 { (i, v) } else { a });
    let band: Vec<f64> = speeds.iter().zip(&roll).filter(|(_, r)| **r >= 0.5 * rmax).map(|(v, _)| *v).collect();
    let (b0, b1) = (band.first().copied().unwrap_or(v0), band.last().copied().unwrap_or(v1));
    if let Some(prefix) = plot_to {
        let series = vec![
            Series::new("peak roll, fore section (deg)", rs.iter().map(|r| r.peak[0].to_degrees()).collect()),
            Series::new("peak roll, aft section (deg)", rs.iter().map(|r| r.peak[1].to_degrees()).collect()),
        ];
        let title =
            format!("staggered {:.0}-ft joints, {:.0} mm dips: carbody roll versus speed", joints.rail_length / 0.3048, joints.depth * 1e3);
        let chart =
            Chart { title: &title, x_label: "speed (m/s, mph in brackets)", y_label: "peak roll angle (deg)", log_x: false, log_y: false };
        cli::wrote(TOOL, plot::speed_lines(&prefix, &chart, &speeds, &series))?;
    }
    let mut rep = Report::new(format!(
        "{title}: staggered {:.1} m joints, {:.0} mm × {:.1} m cosine dips, {} speeds {v0}–{v1} m/s",
        joints.rail_length,
        joints.depth * 1e3,
        joints.dip_length,
        speeds.len()
    ));
    rep.field("peak_speed", "m/s", speeds[imax]);
    rep.field("peak_speed_mph", "mph", mph(speeds[imax]));
    rep.field("peak_roll", "deg", rmax);
    rep.field("band_from", "m/s", b0);
    rep.field("band_to", "m/s", b1);
    let mut t = Table::new("sweep", &[("speed", "m/s"), ("speed_mph", "mph"), ("peak_roll", "deg")]);
    for o in &outputs {
        t.column(format!("{} peak", o.name), o.unit.clone());
        t.column(format!("{} rms", o.name), o.unit.clone());
    }
    t.text_columns = Some(3);
    for (r, d) in rs.iter().zip(&roll) {
        let mut row = vec![Cell::Num(r.speed), Cell::Num(mph(r.speed)), Cell::Num(*d)];
        for (pk, rm) in r.peak.iter().zip(&r.rms) {
            row.extend([Cell::Num(*pk), Cell::Num(*rm)]);
        }
        t.row(row);
    }
    rep.tables.push(t);
    rep.text_rows = Some(30);
    rep.keep.push((0, imax));
    Ok(rep)
}

fn time_cmd(
    p: &car::Params,
    title: &str,
    (speed, depth, length): (f64, f64, f64),
    (duration, dt): (f64, f64),
    plot_to: Option<PathBuf>,
) -> Res<Report> {
    if !(speed > 0.0 && depth > 0.0 && length > 0.0 && duration > 0.0 && dt > 0.0 && duration / dt <= 1e7) {
        return Err(Fail("need positive --speed, --depth, --length, --duration, --dt and at most 1e7 steps".into()));
    }
    let sys = System::of::<Kernel>(p).checked()?;
    let wheels = freightcar::car::wheels(&sys, p.l, p.a)?;
    let joint = DippedJoint { depth, length, speed, start: 0.5, left: true, right: true };
    let steps = (duration / dt).round() as usize;
    let n = sys.n();
    let hist = time::newmark(&sys, dt, steps, DVector::zeros(n), DVector::zeros(n), |t, u, ud| joint.inputs(&wheels, t, u, ud))?;
    let title = format!("{title}: dipped joint ({:.0} mm over {length} m) passed at {speed} m/s ({:.1} mph)", depth * 1e3, mph(speed));
    if let Some(prefix) = plot_to {
        cli::wrote(TOOL, commands::time_plot(&sys, &hist, &[sys.coord("z_f")?, sys.coord("z_a")?], &prefix, &title))?;
    }
    Ok(commands::time_report(&sys, &hist, &title))
}

fn stability_cmd(model: &dyn Parametric, values: &[f64], name: &str, spec: ScanSpec, plot_to: Option<PathBuf>) -> Res<Report> {
    let family = SpeedFamily::new(model, values.to_vec(), SPEED)?;
    let body = freightcar::car::body_coords(&model.system(values)?)?;
    let bar = Progress::new(spec.grid()?.len());
    let r = StabilityResult::compute(&family, spec, &body, &mode_name, |i| bar.tick(i))?;
    if let Some(prefix) = plot_to {
        cli::wrote(TOOL, r.plot_growth(&prefix, &format!("hunting with creep, {name}: largest Re λ")))?;
        cli::wrote(TOOL, r.plot_locus(&commands::locus_prefix(&prefix), &format!("root locus with creep, {name}")))?;
    }
    let (v0, v1, step) = (spec.v_min, spec.v_max, spec.step);
    Ok(r.report(&format!("{name}: linear creep, unstable bands from {v0} to {v1} m/s (grid {step} m/s)")))
}

fn study_cmd(
    model: &dyn Parametric,
    values: &[f64],
    name: &str,
    param: &[String],
    (x0, x1, steps, v0, v1): (f64, f64, usize, f64, f64),
    plot_to: Option<PathBuf>,
) -> Res<Report> {
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(steps);
    let bar = Progress::new(steps);
    let body = freightcar::car::body_coords(&model.system(values)?)?;
    let r = StudyResult::compute(model, values, (param, SPEED, &body), (x0, x1, steps), (v0, v1), |d| bar.tick(d)).map_err(Fail)?;
    if let Some(prefix) = plot_to {
        cli::wrote(TOOL, r.plot(&prefix, name))?;
    }
    Ok(r.report(&format!("{name}, {steps} values on {workers} threads")))
}

/// The operating speeds of `optimize` unless --operating is given, m/s: the freight car's
/// range up to 30 m/s (67 mph).
const OPERATING: &str = "1:30";

/// The RMS constraint of `optimize`: the car's parameter set (for the track model's own
/// parameters), output, track class, speed, limit.
type RmsLimit = (Vec<f64>, String, u8, f64, f64);

fn optimize_cmd(
    model: &dyn Parametric,
    values: &[f64],
    name: &str,
    (design, vmin, vmax, rms): (&DesignArgs, f64, f64, Option<RmsLimit>),
    plot_to: Option<PathBuf>,
) -> Res<Report> {
    let family = SpeedFamily::new(model, values.to_vec(), SPEED)?;
    let body = freightcar::car::body_coords(&model.system(values)?)?;
    let vars = design.vars.iter().map(|s| Variable::parse(s, model.param_names(), values)).collect::<Result<Vec<_>, _>>().map_err(Fail)?;
    if vars.iter().any(|v| v.name == SPEED) {
        return Err(Fail(format!("--vars {SPEED}: the speed is what the scans vary; choose design parameters")));
    }
    let scan = ScanSpec { v_min: vmin, v_max: vmax, step: design.step, tol: analysis::study::STUDY_TOL };
    scan.grid()?;
    let mut constraints = design.operating_constraints(&family, &body, Some(OPERATING))?;
    if let Some((car_values, output, class, speed, limit)) = rms {
        let k = ["fore", "aft", "centre"].iter().position(|o| *o == output).unwrap_or(2);
        constraints.push(Box::new(freightcar::car::CarbodyRms::new(model, car_values, k, (TrackClass::new(class)?, speed), limit)?));
    }
    let problem = Problem { family, vars, scan, body, constraints };
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(design.starts);
    let bar = Progress::new(design.starts * (1 + design.pareto as usize));
    let r = OptimizeResult::compute(&problem, (design.starts, design.iters as u64, design.pareto as usize), |d| bar.tick(d))?;
    if let Some(prefix) = plot_to {
        cli::wrote(TOOL, r.plot(&prefix, &format!("truck design optimization, {name}")))?;
    }
    Ok(r.report(&format!("{name}: {} over {}, {} starts on {workers} threads", r.objective, design.vars.join(", "), design.starts)))
}
