//! Numeric analysis over any generated kernel (the `kernels::Model` trait): modes,
//! frequency response, track input at speed, time response, hunting stability.
//!
//! Conventions: M q̈ + C q̇ + K q = B0 u + B1 u̇; frequencies in Hz at the interface,
//! rad/s inside; complex numbers are `nalgebra::Complex<f64>`.
//!
//! The analysis knows no particular model: a [`System`] carries the names and units of
//! its coordinates and inputs, and a [`Parametric`] model (a generated kernel through
//! [`Generated`], or a model compiled at run time) assembles one from parameter values.

pub mod amplitude;
pub mod bands;
mod error;
pub mod frf;
pub mod friction;
pub mod harmonic;
pub mod limit_cycle;
pub mod modes;
mod outputs;
pub mod parallel;
mod parametric;
pub mod quasi_linear;
pub mod request;
mod roots;
pub mod scan;
pub mod sensitivity;
mod set;
pub mod spectrum;
mod spelling;
pub mod stability;
pub mod statistical;
pub mod stick_slip;
pub mod study;
mod system;
pub mod time;
pub mod track;

pub use error::{AnalysisError, MIN_MASS_RCOND, distinct, short_number};
pub use friction::Friction;
pub use nalgebra::Complex;
pub use outputs::Outputs;
pub use parametric::{Generated, Parametric};
pub use set::ValidSet;
pub use spelling::Spelling;
pub use system::{Checkable, Checked, System};
