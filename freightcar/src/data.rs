//! Bundled parameter sets of the 13-DOF freight car (freightcar/data/*.toml), compiled in
//! so that `freightcar` works without any file at hand.

/// 100-ton covered hopper, loaded to 263,000 lb gross rail load.
pub const LOADED_100T: &str = include_str!("../data/loaded_100t.toml");
/// The same car empty.
pub const EMPTY_100T: &str = include_str!("../data/empty_100t.toml");

/// `(name, TOML text)` of every bundled set.
pub const BUNDLED: [(&str, &str); 2] = [("loaded_100t", LOADED_100T), ("empty_100t", EMPTY_100T)];

/// The car with the dry friction of its trucks (compiled at run time).
pub const FRICTION_MODEL: &str = include_str!("../models/freight_car_13dof_friction.eom");
/// The friction car with linear creep forces, for the speed scans (compiled at run time).
pub const CREEP_FRICTION_MODEL: &str = include_str!("../models/freight_car_13dof_creep_friction.eom");
/// The loaded car's set for [`FRICTION_MODEL`]: friction instead of the viscous truck dampers.
pub const FRICTION_LOADED_100T: &str = include_str!("../data/friction_loaded_100t.toml");
/// The empty car's set for [`FRICTION_MODEL`].
pub const FRICTION_EMPTY_100T: &str = include_str!("../data/friction_empty_100t.toml");

/// Creep parameters of the loaded car, layered on [`LOADED_100T`].
pub const CREEP_LOADED_100T: &str = include_str!("../data/creep_loaded_100t.toml");
/// Creep parameters of the empty car, layered on [`EMPTY_100T`].
pub const CREEP_EMPTY_100T: &str = include_str!("../data/creep_empty_100t.toml");
/// [`CREEP_LOADED_100T`] with the conicity a table of the fore truck's lateral amplitude:
/// new profiles ([U], see the file).
pub const CREEP_LOADED_100T_NEW: &str = include_str!("../data/creep_loaded_100t_new_table.toml");
/// The same, worn profiles ([U]).
pub const CREEP_LOADED_100T_WORN: &str = include_str!("../data/creep_loaded_100t_worn_table.toml");
/// [`CREEP_EMPTY_100T`] with the new profiles' conicity table ([U]).
pub const CREEP_EMPTY_100T_NEW: &str = include_str!("../data/creep_empty_100t_new_table.toml");
/// The same, worn profiles ([U]).
pub const CREEP_EMPTY_100T_WORN: &str = include_str!("../data/creep_empty_100t_worn_table.toml");

use analysis::Generated;
use kernels::Model;
use runtime::params::{self, ParamFileError};

/// A validated parameter set of kernel `M` from TOML text; `origin` names it in errors.
pub fn params<M: Model>(text: &str, origin: &str) -> Result<M::Params, ParamFileError> {
    let file = params::parse(&Generated::<M>::new(), text, origin)?;
    typed::<M>(&file.values, origin)
}

/// A validated set of kernel `M` layered on a set of kernel `B`, each `(text, origin)`
/// (e.g. the creep model's set on the car's).
pub fn layered<B: Model, M: Model>(base: (&str, &str), extra: (&str, &str)) -> Result<M::Params, ParamFileError> {
    let file = params::parse_layered((&Generated::<B>::new(), base), &Generated::<M>::new(), extra)?;
    typed::<M>(&file.values, extra.1)
}

fn typed<M: Model>(values: &[f64], origin: &str) -> Result<M::Params, ParamFileError> {
    Generated::<M>::params(values).ok_or_else(|| ParamFileError::Invalid { path: origin.into(), message: "wrong number of values".into() })
}
