//! The `freightcar` tool: the one command tree of the `cli` crate as a preset of the
//! 13-DOF freight car ([`FreightCar`]), with what the car adds — its wheels and mode
//! names ([`car`]) — and its bundled parameter sets ([`data`]).

pub mod car;
pub mod data;
mod preset;

pub use preset::{Car, CarSet, FreightCar};
