//! The shims compiled against `two_mass_chain`: its kernel, its glue, and the two sources.

#[path = "../../../export/src/shims/c_abi.rs"]
pub mod c_abi;
#[path = "../../../export/src/shims/fmi.rs"]
pub mod fmi;
#[path = "../../../kernels/src/generated/two_mass_chain.rs"]
// Generated text, byte for byte as committed: rustfmt must not touch it.
#[rustfmt::skip]
#[allow(dead_code, clippy::all)]
pub mod kernel;
#[path = "../../shims/two_mass_chain_layout.rs"]
#[rustfmt::skip]
#[allow(clippy::type_complexity)]
pub mod layout;
#[path = "../../shims/two_mass_chain_names.rs"]
#[rustfmt::skip]
pub mod names;
