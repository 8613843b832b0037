//! The command tree, shared by every tool: one clap definition of each command, the
//! tool's defaults applied to it, and one path from arguments to output — open the model
//! and set (the preset), validate once (the session), run the command, write its plots,
//! render its report.

use crate::args::{Format, NoPlot, PlotArgs, ScanArgs, WheelArgs};
use crate::commands::{Render, check, export, frf, matrices, modes, optimize, speed_sweep, stability, statics, study, time, track};
use crate::error::{Fail, Res};
use crate::preset::{Preset, Purpose};
use crate::session::Session;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::io::{IsTerminal, Write};
use std::process::ExitCode;

/// The arguments of a tool whose model and set are chosen by `S`.
#[derive(Debug, Parser)]
#[command(version, propagate_version = true)]
struct Cli<S: clap::Args> {
    /// Output format.
    #[arg(long, value_enum, global = true, default_value_t = Format::Table)]
    format: Format,
    #[command(subcommand)]
    command: Command<S>,
}

/// Every command.
#[derive(Debug, Subcommand)]
enum Command<S: clap::Args> {
    /// Compile a model and say what it has (or where it is wrong); with a parameter set, check it too.
    Check {
        #[command(flatten)]
        set: S,
    },
    /// M, C, K, B0, B1 at a parameter set.
    Matrices {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        no_plot: NoPlot,
    },
    /// The static deflection under the model's steady loads (`load` statements): K q = Q0.
    Static {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        no_plot: NoPlot,
    },
    /// Undamped and damped modes, labelled by their dominant coordinates.
    Modes {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        no_plot: NoPlot,
    },
    /// Frequency response H(jω) = Z⁻¹B of coordinates and outputs to inputs, with a Bode plot.
    Frf {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        args: frf::Args,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Time response from rest (Newmark) to a step or a sine in one input, or to a dipped rail joint.
    Time {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        args: time::Args,
        #[command(flatten)]
        wheels: WheelArgs,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Response PSDs and RMS of every output to an FRA track class at a speed.
    Track {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        args: track::Args,
        #[command(flatten)]
        wheels: WheelArgs,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Staggered rail joints versus speed: the rock-and-roll band.
    SpeedSweep {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        args: speed_sweep::Args,
        #[command(flatten)]
        wheels: WheelArgs,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Unstable speed bands: every crossing of the imaginary axis, each band's onset, end,
    /// class and mode; plots of the largest Re λ (bands shaded) and the root locus.
    Stability {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        scan: ScanArgs,
        #[command(flatten)]
        args: stability::Args,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Unstable bands versus one design parameter (or several set alike), in parallel.
    Study {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        scan: ScanArgs,
        #[command(flatten)]
        args: study::Args,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Maximise the hunting speed (the first band that opens in the scan) over design
    /// variables (L-BFGS on exact gradients, several starts in parallel), with every mode
    /// stable over --operating, the body modes damped to --zeta there and, with --rms-max,
    /// an output's RMS on an FRA track class limited; --pareto traces the optimum.
    Optimize {
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        scan: ScanArgs,
        #[command(flatten)]
        args: optimize::Args,
        #[command(flatten)]
        wheels: WheelArgs,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Export the model for other tools: the Rust kernel and its listing, a C header and
    /// libraries (the parameter set as defaults), or an FMI 2.0 FMU (its start values).
    Export {
        /// What to write.
        #[arg(value_enum)]
        target: export::Target,
        #[command(flatten)]
        set: S,
        #[command(flatten)]
        args: export::Args,
    },
    /// Print a shell completion script.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

impl<S: clap::Args> Command<S> {
    /// The subcommand's name (the default plot file's name).
    fn name(&self) -> &'static str {
        match self {
            Command::Check { .. } => "check",
            Command::Matrices { .. } => "matrices",
            Command::Static { .. } => "static",
            Command::Modes { .. } => "modes",
            Command::Frf { .. } => "frf",
            Command::Time { .. } => "time",
            Command::Track { .. } => "track",
            Command::SpeedSweep { .. } => "speed-sweep",
            Command::Stability { .. } => "stability",
            Command::Study { .. } => "study",
            Command::Optimize { .. } => "optimize",
            Command::Export { .. } => "export",
            Command::Completions { .. } => "completions",
        }
    }
}

/// The clap command of tool `P`: its name, its help, its defaults, without the commands it
/// does not offer.
fn command<P: Preset>() -> clap::Command {
    let mut cmd = Cli::<P::Set>::command().name(P::TOOL).bin_name(P::TOOL).about(P::ABOUT);
    for &(sub, arg, value) in P::DEFAULTS {
        cmd = cmd.mut_subcommand(sub, |c| c.mut_arg(arg, |a| a.default_value(value)));
    }
    for &sub in P::WITHOUT {
        cmd = cmd.mut_subcommand(sub, |c| c.hide(true));
    }
    cmd
}

/// Runs tool `P` on the process's arguments: the output on stdout (written whole), or a
/// named error on stderr with exit code 2.
pub fn main<P: Preset>() -> ExitCode {
    let matches = command::<P>().get_matches();
    let cli = match Cli::<P::Set>::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    if let Command::Completions { shell } = &cli.command {
        clap_complete::generate(*shell, &mut command::<P>(), P::TOOL, &mut std::io::stdout());
        return ExitCode::SUCCESS;
    }
    finish(P::TOOL, dispatch::<P>(&cli))
}

/// What each command needs of the model.
fn purpose<S: clap::Args>(c: &Command<S>) -> Purpose {
    match c {
        Command::Check { .. } | Command::Export { .. } => Purpose::Model,
        Command::Stability { .. } | Command::Study { .. } | Command::Optimize { .. } => Purpose::Speed,
        _ => Purpose::Analysis,
    }
}

/// The set arguments of a command (every command but `completions` has them).
fn set_of<S: clap::Args>(c: &Command<S>) -> Option<&S> {
    match c {
        Command::Check { set }
        | Command::Matrices { set, .. }
        | Command::Static { set, .. }
        | Command::Modes { set, .. }
        | Command::Frf { set, .. }
        | Command::Time { set, .. }
        | Command::Track { set, .. }
        | Command::SpeedSweep { set, .. }
        | Command::Stability { set, .. }
        | Command::Study { set, .. }
        | Command::Optimize { set, .. }
        | Command::Export { set, .. } => Some(set),
        Command::Completions { .. } => None,
    }
}

fn dispatch<P: Preset>(cli: &Cli<P::Set>) -> Res<String> {
    let name = cli.command.name();
    if P::WITHOUT.contains(&name) {
        crate::fail!("{} has no `{name}` command", P::TOOL);
    }
    let set = set_of(&cli.command).ok_or_else(|| Fail(format!("`{name}` takes no model")))?;
    let opened = P::open(set, purpose(&cli.command))?;
    warn(P::TOOL, &opened.warnings);
    match &cli.command {
        Command::Check { .. } => return render(&check::run(&opened)?, cli.format, (P::TOOL, name)),
        Command::Export { target, args, .. } => return render(&export::run(&opened, *target, args)?, cli.format, (P::TOOL, name)),
        _ => {}
    }
    let s = Session::new(&opened, P::mode_name(), P::track_charts())?;
    let (out, plot): (Box<dyn Render>, Option<&PlotArgs>) = match &cli.command {
        Command::Matrices { .. } => (Box::new(matrices::run(&s)?), None),
        Command::Static { .. } => (Box::new(statics::run(&s)?), None),
        Command::Modes { .. } => (Box::new(modes::run(&s)?), None),
        Command::Frf { args, plot, .. } => (Box::new(frf::run(&s, args)?), Some(plot)),
        Command::Time { args, wheels, plot, .. } => (Box::new(time::run(&s, args, wheels)?), Some(plot)),
        Command::Track { args, wheels, plot, .. } => (Box::new(track::run(&s, args, wheels)?), Some(plot)),
        Command::SpeedSweep { args, wheels, plot, .. } => (Box::new(speed_sweep::run(&s, args, wheels)?), Some(plot)),
        Command::Stability { scan, args, plot, .. } => (stability::dispatch(&s, scan, args)?, Some(plot)),
        Command::Study { scan, args, plot, .. } => (Box::new(study::run(&s, scan, args)?), Some(plot)),
        Command::Optimize { scan, args, wheels, plot, .. } => (Box::new(optimize::run(&s, scan, args, wheels)?), Some(plot)),
        Command::Check { .. } | Command::Export { .. } | Command::Completions { .. } => {
            crate::fail!("`{name}` is handled before a session")
        }
    };
    // A machine-readable run writes no file it was not asked for: the tool's default plot
    // directory is for runs read by people.
    let default_dir = if cli.format == Format::Json { None } else { P::PLOT_DIR };
    if let Some(prefix) = plot.and_then(|p| p.prefix(default_dir, name)) {
        for [a, b] in crate::plot::write(out.plot(&prefix).map_err(Fail)?).map_err(Fail)? {
            eprintln!("{}: wrote {} and {}", P::TOOL, a.display(), b.display());
        }
    }
    render(out.as_ref(), cli.format, (P::TOOL, name))
}

/// Renders a result in `format` ([`crate::render`]); a non-finite number is an error, so
/// that NaN or an infinity never leaves with exit code 0.
fn render(out: &dyn Render, format: Format, names: (&str, &str)) -> Res<String> {
    crate::render::render(out, format, names).map_err(Fail)
}

/// `error` or `warning`, in bold red or yellow when stderr is a terminal (as clap's own
/// messages are), plain in a pipe or a log.
fn label(word: &str) -> String {
    if !std::io::stderr().is_terminal() {
        return word.to_string();
    }
    let colour = if word == "error" { "31" } else { "33" };
    format!("\x1b[1;{colour}m{word}\x1b[0m")
}

/// Prints warnings on stderr.
fn warn(tool: &str, warnings: &[String]) {
    for w in warnings {
        eprintln!("{tool}: {}: {w}", label("warning"));
    }
}

/// Writes the result on stdout (exit 0) or the error on stderr (exit 2).
fn finish(tool: &str, result: Res<String>) -> ExitCode {
    match result {
        Ok(text) => {
            // A closed pipe (e.g. `| head`) is not an error of ours.
            let _ = std::io::stdout().lock().write_all(text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(Fail(msg)) => {
            eprintln!("{tool}: {}: {msg}", label("error"));
            ExitCode::from(2)
        }
    }
}
