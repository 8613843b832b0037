//! The kernels generated into `kernels::generated`, by name: the registry comes from the
//! generated `bundled_kernels!` list, so a model added by `cargo xtask gen` is here
//! without an edit.

use analysis::{Generated, Parametric};

macro_rules! registry {
    ($($m:ident),* $(,)?) => {
        /// The names of the bundled models, sorted.
        pub const NAMES: &[&str] = &[$(stringify!($m)),*];

        /// The bundled kernel `name`, as a model for the analysis.
        pub fn model(name: &str) -> Option<Box<dyn Parametric + Send>> {
            match name {
                $(stringify!($m) => Some(Box::new(Generated::<kernels::generated::$m::Kernel>::new())),)*
                _ => None,
            }
        }
    };
}

kernels::bundled_kernels!(registry);

/// [`model`], or an error that lists the bundled models and suggests the nearest name.
pub fn find(name: &str) -> Result<Box<dyn Parametric + Send>, String> {
    model(name).ok_or_else(|| {
        let near = NAMES.iter().filter_map(|n| model_spec::edit_distance_within(n, name, 3).map(|d| (d, *n))).min();
        let hint = near.map_or(String::new(), |(_, n)| format!(" (did you mean `{n}`?)"));
        format!("no bundled model `{name}`{hint}; the bundled ones are {}", NAMES.join(", "))
    })
}
