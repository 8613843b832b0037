//! A progress bar on stderr for the long commands (scans, studies, optimisation), drawn
//! only when stderr is a terminal, so logs and pipes stay clean.

use std::io::IsTerminal;

/// A bar of `total` steps.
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
