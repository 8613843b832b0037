//! Bundled parameter sets of the 13-DOF freight car (kernels/data/*.toml), compiled in
//! so that `freightcar` works without any file at hand.

/// 100-ton covered hopper, loaded to 263,000 lb gross rail load.
pub const LOADED_100T: &str = include_str!("../../data/loaded_100t.toml");
/// The same car empty.
pub const EMPTY_100T: &str = include_str!("../../data/empty_100t.toml");

/// `(name, TOML text)` of every bundled set.
pub const BUNDLED: [(&str, &str); 2] = [("loaded_100t", LOADED_100T), ("empty_100t", EMPTY_100T)];

/// Creep parameters of the loaded car, layered on [`LOADED_100T`].
pub const CREEP_LOADED_100T: &str = include_str!("../../data/creep_loaded_100t.toml");
/// Creep parameters of the empty car, layered on [`EMPTY_100T`].
pub const CREEP_EMPTY_100T: &str = include_str!("../../data/creep_empty_100t.toml");
