//! What the `freightcar` tool adds to the shared command-line library (`eom`): the car's
//! wheels and mode names ([`car`]) and the bundled parameter sets of the 13-DOF freight
//! car ([`data`]).

pub mod car;
pub mod data;
