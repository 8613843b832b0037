//! `freightcar`: the 13-DOF freight car of the FRA report, from the command line — the
//! commands of `eom` on the bundled car.
//!
//! Exit codes: 0 success, 2 bad arguments or a bad parameter set (a named error on
//! stderr, nothing on stdout).

fn main() -> std::process::ExitCode {
    cli::main::<freightcar::FreightCar>()
}
