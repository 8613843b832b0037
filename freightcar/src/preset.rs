//! `freightcar`: the command tree of `eom` on the 13-DOF car of the FRA report, its
//! bundled parameter sets and creep sets, its wheels, mode names and plot defaults.

use crate::car::{self, WHEELS};
use crate::data;
use analysis::{Generated, Parametric};
use cli::error::{Fail, Res};
use cli::preset::{self, Loaded, ModeNamer, Opened, Preset, Purpose};
use kernels::generated::{freight_car_13dof as car_kernel, freight_car_13dof_creep as creep_kernel};
use runtime::params::{self, ParamFile};
use std::path::PathBuf;

/// The bundled cars.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Car {
    /// 100-ton covered hopper, loaded to 263,000 lb (data/loaded_100t.toml).
    Loaded,
    /// The same car empty (data/empty_100t.toml).
    Empty,
}

impl Car {
    /// `(file name, car set)`.
    fn bundled(self) -> (&'static str, &'static str) {
        match self {
            Car::Loaded => ("loaded_100t.toml", data::LOADED_100T),
            Car::Empty => ("empty_100t.toml", data::EMPTY_100T),
        }
    }
}

/// The wheel–rail conicity of the creep set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Conicity {
    /// The bundled creep set's constant λ.
    Constant,
    /// A table of the fore truck's lateral amplitude, new profiles (data/creep_*_new_table.toml, [U]).
    New,
    /// A table of the fore truck's lateral amplitude, worn profiles (data/creep_*_worn_table.toml, [U]).
    Worn,
}

impl Car {
    /// `(file name, creep set)` of the car's bundled creep set with `conicity`.
    fn creep(self, conicity: Conicity) -> (String, &'static str) {
        let (file, text) = match (self, conicity) {
            (Car::Loaded, Conicity::Constant) => ("creep_loaded_100t.toml", data::CREEP_LOADED_100T),
            (Car::Loaded, Conicity::New) => ("creep_loaded_100t_new_table.toml", data::CREEP_LOADED_100T_NEW),
            (Car::Loaded, Conicity::Worn) => ("creep_loaded_100t_worn_table.toml", data::CREEP_LOADED_100T_WORN),
            (Car::Empty, Conicity::Constant) => ("creep_empty_100t.toml", data::CREEP_EMPTY_100T),
            (Car::Empty, Conicity::New) => ("creep_empty_100t_new_table.toml", data::CREEP_EMPTY_100T_NEW),
            (Car::Empty, Conicity::Worn) => ("creep_empty_100t_worn_table.toml", data::CREEP_EMPTY_100T_WORN),
        };
        (format!("bundled {file}"), text)
    }
}

/// Which car's parameters.
#[derive(Debug, Clone, clap::Args)]
pub struct CarSet {
    /// The bundled car.
    #[arg(long, value_enum, default_value_t = Car::Loaded)]
    pub car: Car,
    /// A TOML parameter set instead of the bundled car's.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Creep parameters for stability, study and optimize (default: the bundled car's
    /// creep set; required with --params).
    #[arg(long, value_name = "FILE")]
    pub creep: Option<PathBuf>,
    /// Overrides one parameter, e.g. `--set K_lf=2e6` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub sets: Vec<String>,
    /// The bundled creep set's conicity: constant, or a table of the fore truck's lateral
    /// amplitude for new or worn profiles (for stability --amplitudes: the limit cycles).
    #[arg(long, value_enum, default_value_t = Conicity::Constant)]
    pub conicity: Conicity,
    /// The car with the dry friction of its trucks (wedges, centre plate, side bearings;
    /// models/freight_car_13dof_friction.eom, data/friction_*.toml) instead of viscous
    /// dampers: frf --amplitude, time, track and speed-sweep simulate or linearise it;
    /// stability --amplitude linearises its creep variant at an amplitude.
    #[arg(long)]
    pub friction: bool,
}

/// The freight car tool.
#[derive(Debug)]
pub struct FreightCar;

/// `BODY` as `--body` takes it.
const BODY_LIST: &str = "theta_f,theta_a,psi_c,y_c,z_f,z_a,alpha";

/// A bundled model text compiled at run time (the friction cars).
fn compiled(file: &str, text: &str) -> Res<runtime::Runtime> {
    runtime::Runtime::from_text(file, text).map_err(|r| Fail(format!("the bundled model {file} does not compile:\n{}", r.render_plain())))
}

/// The car's set as it is, for the commands that do not scan speed (no creep set).
fn opened_as_is(model: Loaded, car: ParamFile, set: &CarSet, purpose: Purpose) -> Res<Opened> {
    if let Some(c) = &set.creep {
        cli::fail!("--creep {}: creep parameters are for the commands that scan speed (stability, study, optimize)", c.display());
    }
    if set.conicity != Conicity::Constant {
        cli::fail!("--conicity is the creep set's, for the commands that scan speed (stability, study, optimize)");
    }
    let values = preset::values_with_overrides(model.parametric(), Some(car.values.clone()), &set.sets, purpose)?;
    let name = if car.name.is_empty() { car.origin.clone() } else { car.name.clone() };
    let laws = preset::laws_kept(model.parametric(), &car.laws, &set.sets);
    let origin = preset::with_overrides(&car.origin, &set.sets);
    Ok(Opened { model, values, name, origin, warnings: car.warnings, companion: None, laws })
}

/// The creep model `creep_model` with the car's set `car` of `car_model` under the creep
/// set (the bundled car's, or --creep), for the commands that scan speed; the car itself
/// is the companion a track drives.
fn opened_with_creep(
    (car_model, car): (Box<dyn Parametric + Send>, ParamFile),
    creep_model: Loaded,
    set: &CarSet,
    purpose: Purpose,
) -> Res<Opened> {
    // A car set of the user's own with the bundled car's creep set would mix two cars silently.
    if set.creep.is_some() && set.conicity != Conicity::Constant {
        cli::fail!("--conicity chooses a bundled creep set; with --creep FILE give the conicity in that file (a table: see README)");
    }
    let (creep_text, creep_origin) = match &set.creep {
        Some(path) => params::read_text(path).map_err(|e| Fail(format!("{e} [io]")))?,
        None if set.params.is_some() => cli::fail!(
            "--params {} needs its creep set: give --creep FILE (the bundled ones are freightcar/data/creep_loaded_100t.toml and creep_empty_100t.toml)",
            car.origin
        ),
        None => {
            let (origin, text) = set.car.creep(set.conicity);
            (text.to_string(), origin)
        }
    };
    // The car's own set judged as the run will take it: with the --set overrides of its parameters.
    let car_values = preset::overridden(car_model.as_ref(), &car.values, &set.sets);
    car_model.validate(&car_values).map_err(|message| {
        preset::tagged(params::ParamFileError::Invalid { path: preset::with_overrides(&car.origin, &set.sets), message })
    })?;
    let creep =
        params::read_layered((car_model.as_ref(), &car), creep_model.parametric(), (&creep_text, &creep_origin)).map_err(preset::tagged)?;
    let values = preset::values_with_overrides(creep_model.parametric(), Some(creep.values.clone()), &set.sets, purpose)?;
    let laws = preset::laws_kept(creep_model.parametric(), &creep.laws, &set.sets);
    Ok(Opened {
        laws,
        model: creep_model,
        values,
        name: creep.name,
        origin: creep.origin,
        warnings: creep.warnings,
        companion: Some((car_model, car_values)),
    })
}

/// The friction car (compiled from its bundled text) with its bundled or given set; for
/// the speed scans, its creep variant under the creep set.
fn open_friction(set: &CarSet, purpose: Purpose) -> Res<Opened> {
    let rt = compiled("freight_car_13dof_friction.eom", data::FRICTION_MODEL)?;
    let bundled = match set.car {
        Car::Loaded => ("friction_loaded_100t.toml", data::FRICTION_LOADED_100T),
        Car::Empty => ("friction_empty_100t.toml", data::FRICTION_EMPTY_100T),
    };
    let car = preset::read_set(&rt, set.params.as_deref(), bundled)?;
    if purpose != Purpose::Speed {
        return opened_as_is(Loaded::File(Box::new(rt)), car, set, purpose);
    }
    let creep = compiled("freight_car_13dof_creep_friction.eom", data::CREEP_FRICTION_MODEL)?;
    opened_with_creep((Box::new(rt), car), Loaded::File(Box::new(creep)), set, purpose)
}

impl Preset for FreightCar {
    type Set = CarSet;
    const TOOL: &'static str = "freightcar";
    const ABOUT: &'static str = "The 13-DOF freight car of the FRA report (Vol. V): matrices, modes, frequency and track responses, \
        time response, hunting stability, design studies and truck design optimization, on its bundled parameter sets.";
    const PLOT_DIR: Option<&'static str> = Some("freightcar-plots");
    /// The bundled kernels carry no model text to export: `eom export` takes the .eom file.
    const WITHOUT: &'static [&'static str] = &["export"];
    const DEFAULTS: &'static [(&'static str, &'static str, &'static str)] = &[
        ("frf", "input", "z1"),
        ("frf", "output", "z_f,theta_f"),
        ("frf", "to", "30"),
        ("frf", "points", "400"),
        ("time", "signal", "joint"),
        ("time", "duration", "6"),
        ("time", "dt", "0.002"),
        ("time", "show", "z_f,z_a"),
        ("time", "wheels", WHEELS),
        ("track", "wheels", WHEELS),
        ("speed-sweep", "wheels", WHEELS),
        ("speed-sweep", "roll", "theta_f,theta_a"),
        ("stability", "body", BODY_LIST),
        ("study", "body", BODY_LIST),
        ("study", "steps", "21"),
        ("optimize", "body", BODY_LIST),
        ("optimize", "operating", "1:30"),
        ("optimize", "rms_output", "acc_centre"),
        ("optimize", "wheels", WHEELS),
    ];

    fn open(set: &CarSet, purpose: Purpose) -> Res<Opened> {
        if set.friction {
            return open_friction(set, purpose);
        }
        let (file, text) = set.car.bundled();
        let car_model = Generated::<car_kernel::Kernel>::new();
        let car = preset::read_set(&car_model, set.params.as_deref(), (file, text))?;
        if purpose != Purpose::Speed {
            return opened_as_is(Loaded::Kernel(Box::new(car_model)), car, set, purpose);
        }
        opened_with_creep((Box::new(car_model), car), Loaded::Kernel(Box::new(Generated::<creep_kernel::Kernel>::new())), set, purpose)
    }

    fn mode_name() -> ModeNamer {
        car::mode_name
    }

    fn track_charts() -> &'static [(&'static str, &'static str, &'static str)] {
        &[
            ("m/s^2", "vertical", "carbody vertical acceleration"),
            ("rad/s^2", "roll", "carbody roll acceleration"),
            ("m", "deflection", "spring deflection"),
        ]
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_body_list_is_the_body_coordinates() {
        assert_eq!(super::BODY_LIST.split(',').collect::<Vec<_>>(), crate::car::BODY);
    }
}
