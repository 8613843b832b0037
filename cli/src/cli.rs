//! What every command line of the project does the same way: number arguments checked
//! by clap, a progress bar only on a terminal, results on stdout written whole (a closed
//! pipe ends quietly), errors as `TOOL: error: …` on stderr with exit code 2.

use crate::optimize::{self, Constraint, Damping};
use crate::report::{Format, Report};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// A finite number (a clap value parser).
pub fn finite(s: &str) -> Result<f64, String> {
    s.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("needs a finite number, got `{s}`"))
}

/// A whole number from 2 to 1,000,000 (a clap value parser).
pub fn count(s: &str) -> Result<usize, String> {
    s.parse::<usize>()
        .ok()
        .filter(|n| (2..=1_000_000).contains(n))
        .ok_or_else(|| format!("needs a whole number from 2 to 1000000, got `{s}`"))
}

/// A whole number from 1 to 10,000 (a clap value parser: starts, iterations).
pub fn small_count(s: &str) -> Result<usize, String> {
    s.parse::<usize>().ok().filter(|n| (1..=10_000).contains(n)).ok_or_else(|| format!("needs a whole number from 1 to 10000, got `{s}`"))
}

/// A user error: printed as `TOOL: error: …`, exit code 2.
#[derive(Debug)]
pub struct Fail(pub String);

impl<E: std::fmt::Display> From<E> for Fail {
    fn from(e: E) -> Fail {
        Fail(e.to_string())
    }
}

/// A command's result.
pub type Res<T> = Result<T, Fail>;

/// A progress bar on stderr, drawn only when stderr is a terminal.
#[derive(Debug)]
pub struct Progress {
    total: usize,
    on: bool,
}

impl Progress {
    /// A bar for `total` steps (none for 20 or fewer).
    pub fn new(total: usize) -> Progress {
        Progress { total, on: std::io::stderr().is_terminal() && total > 20 }
    }

    /// Step `done` (0-based) is finished.
    pub fn tick(&self, done: usize) {
        if self.on && (done.is_multiple_of((self.total / 50).max(1)) || done + 1 == self.total) {
            let filled = 40 * (done + 1) / self.total;
            eprint!("\r[{}{}] {}/{}", "#".repeat(filled), " ".repeat(40 - filled), done + 1, self.total);
            if done + 1 == self.total {
                eprintln!();
            }
        }
    }
}

/// Says on stderr which plot files were written.
pub fn wrote(tool: &str, paths: Result<[PathBuf; 2], String>) -> Res<()> {
    let [a, b] = paths.map_err(Fail)?;
    eprintln!("{tool}: wrote {} and {}", a.display(), b.display());
    Ok(())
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
pub fn warn(tool: &str, warnings: &[String]) {
    for w in warnings {
        eprintln!("{tool}: {}: {w}", label("warning"));
    }
}

/// Renders a report in `format`; a non-finite number is an error, so that NaN or an
/// infinity never leaves with exit code 0.
pub fn render(report: Res<Report>, format: Format) -> Res<String> {
    report?.render(format).map_err(Fail)
}

/// Writes the result on stdout (exit 0) or the error on stderr (exit 2).
pub fn finish(tool: &str, result: Res<String>) -> ExitCode {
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

/// The design problem of `optimize`.
#[derive(Debug, Clone, clap::Args)]
pub struct DesignArgs {
    /// Design variables, comma-separated: NAME (bounds ¼ and 4 × the base value) or NAME=LO:HI.
    #[arg(long, value_delimiter = ',', required = true)]
    pub vars: Vec<String>,
    /// Operating speeds, FROM:TO m/s: every mode must be stable there (freightcar: 1:30 by default).
    #[arg(long)]
    pub operating: Option<String>,
    /// Least damping ratio of the body modes over the operating range (needs body coordinates).
    #[arg(long, default_value_t = 0.0, value_parser = finite, allow_negative_numbers = true)]
    pub zeta: f64,
    /// Speed step of the scans, m/s.
    #[arg(long, default_value_t = 0.5, value_parser = finite, allow_negative_numbers = true)]
    pub step: f64,
    /// Number of starts (the base design and spread designs), run in parallel.
    #[arg(long, default_value_t = 8, value_parser = small_count)]
    pub starts: usize,
    /// Largest number of L-BFGS iterations per start.
    #[arg(long, default_value_t = 40, value_parser = small_count)]
    pub iters: usize,
    /// Also trace the optimum against N limits of the last constraint (a Pareto front).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u16).range(0..=100))]
    pub pareto: u16,
}

/// Widest operating range `optimize` accepts, m/s (checked every 1 m/s).
pub const MAX_OPERATING_SPAN: f64 = 500.0;

impl DesignArgs {
    /// The constraints over the operating range (`default` when --operating is not
    /// given): every mode stable there, and with `body` coordinates and a positive --zeta
    /// the body modes damped to it.
    pub fn operating_constraints<'a>(
        &self,
        family: &analysis::stability::SpeedFamily<'a>,
        body: &[usize],
        default: Option<&str>,
    ) -> Res<Vec<Box<dyn Constraint + 'a>>> {
        let Some(range) = self.operating.as_deref().or(default) else {
            if self.zeta != 0.0 {
                return Err(Fail("--zeta needs an operating range: give --operating FROM:TO".into()));
            }
            return Ok(Vec::new());
        };
        let (a, b) = optimize::parse_range(range).map_err(|e| Fail(format!("--operating {e}")))?;
        if b - a > MAX_OPERATING_SPAN {
            return Err(Fail(format!(
                "--operating {range}: a range of more than {MAX_OPERATING_SPAN} m/s (every operating speed is an eigenproblem per evaluation); narrow it"
            )));
        }
        let speeds = optimize::speeds(a, b, 1.0);
        let mut out: Vec<Box<dyn Constraint + 'a>> =
            vec![Box::new(Damping { family: family.clone(), body: Vec::new(), speeds: speeds.clone(), zeta: 0.0 })];
        if self.zeta != 0.0 {
            if body.is_empty() {
                return Err(Fail("--zeta limits the body modes: name them with --body COORDS".into()));
            }
            out.push(Box::new(Damping { family: family.clone(), body: body.to_vec(), speeds, zeta: self.zeta }));
        }
        Ok(out)
    }
}
