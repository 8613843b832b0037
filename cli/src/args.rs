//! Arguments shared by several commands: value parsers that clap runs (so a bad number
//! is clap's error, naming the option), the enumerations of choices, where plots go, the
//! speed scan, and the wheels of a model that runs on a track.

use crate::error::Res;
use analysis::System;
use analysis::track::{self, TrackClass, Wheel, WheelSpec};
use std::path::PathBuf;

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    s.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("needs a finite number, got `{s}`"))
}

/// A path; an empty one (`--out=`) is an error rather than the current directory.
pub fn non_empty_path(s: &str) -> Result<PathBuf, String> {
    if s.is_empty() { Err("needs a non-empty value".into()) } else { Ok(PathBuf::from(s)) }
}

/// A whole number from 2 to 1,000,000 (grid sizes).
pub fn count(s: &str) -> Result<usize, String> {
    s.parse::<usize>()
        .ok()
        .filter(|n| (2..=1_000_000).contains(n))
        .ok_or_else(|| format!("needs a whole number from 2 to 1000000, got `{s}`"))
}

/// A whole number from 1 to 10,000 (starts, iterations).
pub fn small_count(s: &str) -> Result<usize, String> {
    s.parse::<usize>().ok().filter(|n| (1..=10_000).contains(n)).ok_or_else(|| format!("needs a whole number from 1 to 10000, got `{s}`"))
}

/// An FRA track class, 1 (worst) to 6 (best).
pub fn track_class(s: &str) -> Result<TrackClass, String> {
    s.parse::<u8>().ok().and_then(|n| TrackClass::new(n).ok()).ok_or_else(|| format!("needs an FRA track class, 1 to 6, got `{s}`"))
}

/// The output formats of every command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned text, numbers to 5 significant digits.
    Table,
    /// Comma-separated values, one block per table, headers `key (unit)`.
    Csv,
    /// One JSON object {tool, command, title, result}: the typed result, names only as values.
    Json,
}

/// How a frequency grid is spaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scale {
    /// Evenly in log f.
    Log,
    /// Evenly in f.
    Linear,
}

/// Where plots go: `--plot PREFIX` (PREFIX.svg and PREFIX.png), `--no-plot`, or the
/// tool's default (none for `eom`; `freightcar-plots/COMMAND` for `freightcar`).
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// Write the plots as PREFIX.svg and PREFIX.png.
    #[arg(long, value_name = "PREFIX", conflicts_with = "no_plot")]
    pub plot: Option<PathBuf>,
    /// Write no plot.
    #[arg(long)]
    pub no_plot: bool,
}

impl PlotArgs {
    /// The prefix, unless --no-plot: --plot, else `DIR/command` under the tool's default
    /// directory, if it has one.
    pub fn prefix(&self, default_dir: Option<&str>, command: &str) -> Option<PathBuf> {
        if self.no_plot {
            return None;
        }
        self.plot.clone().or_else(|| default_dir.map(|d| PathBuf::from(d).join(command)))
    }
}

/// `--no-plot` on commands that draw nothing, so that a script can pass it to every
/// command alike.
#[derive(Debug, Clone, clap::Args)]
pub struct NoPlot {
    /// Accepted for uniform scripts: this command writes no plot.
    #[arg(long)]
    pub no_plot: bool,
}

/// The speed scan of `stability`, `study` and `optimize`.
#[derive(Debug, Clone, clap::Args)]
pub struct ScanArgs {
    /// The speed parameter (default: the model's only parameter in m/s).
    #[arg(long = "speed-param", visible_alias = "speed", value_name = "PARAM")]
    pub speed: Option<String>,
    /// Body coordinates (comma-separated): an oscillatory band whose mode has most of its
    /// kinetic energy in them is body hunting, else truck hunting (default: neither).
    #[arg(long, value_delimiter = ',', value_name = "COORDS")]
    pub body: Vec<String>,
    /// Lowest speed, m/s (0 allowed when the model does not divide by the speed).
    #[arg(long, default_value_t = 1.0, value_parser = finite, allow_negative_numbers = true)]
    pub vmin: f64,
    /// Highest speed, m/s.
    #[arg(long, default_value_t = 60.0, value_parser = finite, allow_negative_numbers = true)]
    pub vmax: f64,
}

/// The wheels of a model that runs on a track (`track`, `speed-sweep`, `time --signal
/// joint`, an RMS constraint of `optimize`).
#[derive(Debug, Clone, clap::Args)]
pub struct WheelArgs {
    /// The wheels, comma-separated INPUT@DISTANCE:RAIL (distance behind the leading axle in
    /// m, numbers and parameter names added: `z1@0:left,z2@0:right,z3@a:left,…`).
    #[arg(long, value_delimiter = ',', value_parser = WheelSpec::parse, value_name = "WHEELS")]
    pub wheels: Vec<WheelSpec>,
}

impl WheelArgs {
    /// The wheels of `sys` at parameter values `values` of a model with parameter names
    /// `names`; an error names an unknown input or parameter, or says that none were given.
    pub fn resolve(&self, sys: &System, names: &[String], values: &[f64]) -> Res<Vec<Wheel>> {
        if self.wheels.is_empty() {
            crate::fail!("this command runs the model on a track: name its wheels with --wheels INPUT@DISTANCE:RAIL,…");
        }
        Ok(track::wheels(&self.wheels, sys, names, values)?)
    }
}
