//! The shims compiled against `coulomb_oscillator`: its kernel, its glue, and the two sources.

#[path = "../../../export/src/shims/c_abi.rs"]
pub mod c_abi;
#[path = "../../../export/src/shims/fmi.rs"]
pub mod fmi;
#[path = "../../shims/coulomb_oscillator.rs"]
// Generated text, byte for byte as committed: rustfmt must not touch it.
#[rustfmt::skip]
#[allow(dead_code, clippy::all)]
pub mod kernel;
#[path = "../../shims/coulomb_oscillator_layout.rs"]
#[rustfmt::skip]
#[allow(clippy::type_complexity)]
pub mod layout;
#[path = "../../shims/coulomb_oscillator_names.rs"]
#[rustfmt::skip]
pub mod names;
