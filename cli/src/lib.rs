//! One command tree for every tool of the project. A tool is a [`preset::Preset`]: how its
//! commands find their model and parameter set, and its defaults. `eom` ([`Generic`],
//! this crate's binary) takes any `.eom` file or bundled model; `freightcar` (its own
//! crate) is a preset of the 13-DOF car. Both run the same commands.
//!
//! - [`app`]: the clap tree, the tool's defaults applied, and the path arguments →
//!   preset → [`session::Session`] (the set validated once) → command → plots → report;
//! - [`commands`]: one module per command, its `Args` and `run`, its result a
//!   [`commands::Render`];
//! - [`render`]: the one renderer — text and CSV from a result's [`report`] tables, JSON
//!   from its typed (`Serialize`) view, every number checked finite; [`plot`]: SVG and
//!   PNG charts;
//! - [`args`], [`error`], [`progress`]: what the commands share.

pub mod app;
pub mod args;
pub mod commands;
pub mod error;
pub mod plot;
pub mod preset;
pub mod progress;
pub mod render;
pub mod report;
pub mod session;

pub use app::main;
pub use preset::Generic;
