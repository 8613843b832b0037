//! Analysis of any model from the shell. The library holds what the `eom` and
//! `freightcar` command lines share: a `.eom` model compiled at run time ([`runtime`]),
//! TOML parameter files with named errors ([`paramfile`]), the analyses as commands
//! ([`commands`]), design optimisation on exact gradients ([`optimize`]), their results
//! as tables, CSV or JSON ([`report`]), plots ([`plot`]) and the conventions of a command
//! line ([`cli`]).

pub mod cli;
pub mod commands;
pub mod optimize;
pub mod paramfile;
pub mod plot;
pub mod report;
pub mod runtime;
