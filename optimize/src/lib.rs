//! Truck design optimization: maximise the hunting speed over design variables with
//! bounds, subject to limits on other responses, by L-BFGS (argmin) on exact gradients.
//!
//! The objective is the onset speed of the first band that opens in the scan (with the
//! operating range held stable by a [`Damping`] constraint, that is the truck- or
//! body-hunting speed above it), from [`analysis::bands::scan`]; its gradient is the
//! crossing's implicit-function derivative ([`analysis::sensitivity::crossing_gradient`]),
//! one eigenvector solve per variable instead of a rescan per variable. Bounds are removed
//! by a change of variable (log-scale between positive bounds), constraints by a smooth
//! exterior quadratic penalty; several starts run in parallel and the best feasible one
//! wins ([`solve`]).
//!
//! Modules: [`variable`] (bounds and the change of variable), [`constraint`] (damping over
//! an operating range, RMS on a track class), [`problem`] (objective and penalty),
//! [`request`] (an optimisation as a front end states it, and the rules that make it a
//! problem), [`search`] (L-BFGS runs, starts, the best run, the Pareto trace).

pub mod constraint;
pub mod problem;
pub mod request;
pub mod search;
pub mod variable;

pub use constraint::{Constraint, Damping, TrackRms, WheelLayout, parse_range, speeds};
pub use problem::{Evaluation, FEASIBLE, OverAmplitudes, Problem};
pub use request::{ACTIVE, AT_BOUND, Bound, MAX_OPERATING_SPAN, Objective, Request, RmsLimit, Spelling, constraint_state};
pub use search::{Outcome, Run, best, multistart, pareto_limits, run, solve, starts};
pub use variable::Variable;
