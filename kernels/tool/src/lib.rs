//! What the `freightcar` tool needs beside the kernels and their analysis: the car's
//! wheels ([`car`]), the bundled parameter sets of the 13-DOF freight car ([`data`]), TOML parameter files with named
//! errors ([`paramfile`]), JSON and text output ([`export`]) and plots ([`plot`]).

pub mod car;
pub mod data;
pub mod export;
pub mod paramfile;
pub mod plot;
