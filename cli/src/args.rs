//! Arguments shared by several commands: value parsers that clap runs (so a bad number
//! is clap's error, naming the option), the enumerations of choices, where plots go, the
//! speed scan, and the wheels of a model that runs on a track.

use crate::error::Res;
use analysis::System;
use analysis::scan::ScanSpec;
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
    #[arg(long, default_value_t = ScanSpec::DEFAULT.v_min, value_parser = finite, allow_negative_numbers = true)]
    pub vmin: f64,
    /// Highest speed, m/s.
    #[arg(long, default_value_t = ScanSpec::DEFAULT.v_max, value_parser = finite, allow_negative_numbers = true)]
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
        Ok(track::wheels(self.given()?, sys, names, values)?)
    }

    /// The wheels as given, or the error that names the option when there are none.
    pub fn given(&self) -> Res<&[WheelSpec]> {
        if self.wheels.is_empty() {
            crate::fail!("this command runs the model on a track: name its wheels with --wheels INPUT@DISTANCE:RAIL,…");
        }
        Ok(&self.wheels)
    }
}

/// The amplitudes of `--amplitudes`, increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct Amplitudes(pub Vec<f64>);

/// `A1:A2:N`: N amplitudes evenly from A1 to A2 (0 < A1 < A2, 2 ≤ N ≤ 200).
pub fn amplitude_range(text: &str) -> Result<Amplitudes, String> {
    let parts: Vec<&str> = text.split(':').collect();
    let [a1, a2, n] = parts[..] else { return Err(format!("`{text}`: write A1:A2:N, e.g. 0.001:0.01:10")) };
    let number = |s: &str| finite(s.trim());
    let (a1, a2) = (number(a1)?, number(a2)?);
    let n: usize = n.trim().parse().map_err(|_| format!("`{n}`: N must be a whole number"))?;
    if !(a1 > 0.0 && a2 > a1 && (2..=200).contains(&n)) {
        return Err(format!("`{text}`: need 0 < A1 < A2 and 2 ≤ N ≤ 200"));
    }
    // Rounded to 12 significant digits, so that 0.001:0.01:10 gives 0.006, not 0.006000000000000001.
    let even = |i: usize| a1 + (a2 - a1) * i as f64 / (n - 1) as f64;
    let round = |x: f64| format!("{x:.11e}").parse().unwrap_or(x);
    let grid: Vec<f64> = (0..n).map(|i| if i + 1 == n { a2 } else { round(even(i)) }).collect();
    if grid.windows(2).any(|w| w[1] <= w[0]) {
        return Err(format!("`{text}`: the amplitudes are closer than 12 significant digits tell apart"));
    }
    Ok(Amplitudes(grid))
}

/// The amplitude of friction's harmonic linearisation, or the amplitudes of a bifurcation
/// diagram, of one coordinate: `stability` and `optimize` take them alike (`stability`
/// scans or follows them, `optimize` maximises the onset or the nonlinear critical speed).
#[derive(Debug, Clone, clap::Args)]
pub struct AmplitudeArgs {
    /// Harmonically linearise the model's friction elements at this amplitude of the
    /// coordinate --of (its unit, m or rad), each element at its describing function in
    /// the mode: `stability` gives the bands where an oscillation of that amplitude grows,
    /// `optimize` maximises their onset (friction magnitudes become design variables).
    #[arg(long, value_parser = finite, allow_negative_numbers = true, requires = "of", conflicts_with = "amplitudes")]
    pub amplitude: Option<f64>,
    /// The limit cycles at amplitudes A1:A2:N of --of (N evenly from A1 to A2; default
    /// --of: the coordinate of the set's amplitude-dependent parameters), each table at its
    /// amplitude: `stability` draws the bifurcation diagram with the linear and the nonlinear
    /// critical speed, `optimize` maximises the nonlinear critical speed.
    #[arg(long, value_name = "A1:A2:N", value_parser = amplitude_range)]
    pub amplitudes: Option<Amplitudes>,
    /// The coordinate whose amplitude --amplitude or --amplitudes states (e.g. a truck's
    /// lateral y_sf).
    #[arg(long, value_name = "COORD")]
    pub of: Option<String>,
}

/// The speed grid of a scan and the bisection of its crossings (`stability`).
#[derive(Debug, Clone, clap::Args)]
pub struct GridArgs {
    /// Speed step of the scan, m/s (a band narrower than this may be missed).
    #[arg(long, default_value_t = ScanSpec::DEFAULT.step, value_parser = finite, allow_negative_numbers = true)]
    pub step: f64,
    /// Bisection bracket of each crossing before it is polished to rounding level, m/s.
    #[arg(long, default_value_t = ScanSpec::DEFAULT.tol, value_parser = finite, allow_negative_numbers = true)]
    pub tol: f64,
}
