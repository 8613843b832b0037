//! Generated equation kernels and the [`Model`] trait: `no_std`, no dependency, no feature.
//!
//! Every module of [`generated`] is a self-contained file written by `cargo xtask gen`
//! from a `model_spec/models/*.eom` model: plain Rust with no dependency, usable under
//! `#![no_std]`. A tool depends on this crate and pulls in nothing else, or copies a
//! generated file. The analysis of any kernel is the crate `analysis`
//! (kernels/analysis); the `freightcar` tool is the crate of that name (kernels/tool).

#![no_std]

pub mod generated;
mod model;

pub use model::Model;
