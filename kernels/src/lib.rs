//! Generated equation kernels, and (behind `std`) the tools on top of them.
//!
//! Every module of [`generated`] is a self-contained file written by `cargo xtask gen`
//! from a `model_spec/models/*.eom` model: plain Rust with no dependency, usable under
//! `#![no_std]` (this crate is `no_std` unless the `std` feature is on). A tool can
//! depend on this crate with `default-features = false`, or copy a generated file.

#![cfg_attr(not(feature = "std"), no_std)]

mod model;
pub mod generated;

pub use model::Model;
