//! Generated equation kernels, and (behind features) the tools on top of them.
//!
//! Every module of [`generated`] is a self-contained file written by `cargo xtask gen`
//! from a `model_spec/models/*.eom` model: plain Rust with no dependency, usable under
//! `#![no_std]` (this crate is `no_std` unless the `std` feature is on). A tool can
//! depend on this crate with `default-features = false`, pulling in no dependency, or
//! copy a generated file.
//!
//! Feature `cli` (default) adds [`paramfile`] (TOML parameter sets with named errors),
//! [`export`] (JSON and text output) and the `freightcar` binary.

#![cfg_attr(not(feature = "std"), no_std)]

pub mod generated;
mod model;

#[cfg(feature = "analysis")]
pub mod analysis;
#[cfg(feature = "cli")]
pub mod data;
#[cfg(feature = "cli")]
pub mod export;
#[cfg(feature = "cli")]
pub mod paramfile;
#[cfg(feature = "cli")]
pub mod plot;

pub use model::Model;
