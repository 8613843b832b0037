//! `stability`: the linear speed scan ([`linear`]: every unstable band, each crossing
//! polished), or with friction and amplitude laws the scan harmonically linearised at one
//! amplitude ([`quasi`], `--amplitude A --of COORD`) or the bifurcation diagram over many
//! ([`limit_cycle`], `--amplitudes A1:A2:N`). This file is the command: its arguments and
//! which of the three runs; the three share their arguments from [`crate::args`].

pub mod limit_cycle;
pub mod linear;
pub mod quasi;

use crate::args::{AmplitudeArgs, GridArgs, ScanArgs};
use crate::error::Res;
use crate::render::Render;
use crate::session::Session;

/// The grid and the bisection, and the amplitudes of a model with friction or laws.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub grid: GridArgs,
    #[command(flatten)]
    pub amplitude: AmplitudeArgs,
}

/// The linear scan, or with `--amplitude` the harmonically linearised one, or with
/// `--amplitudes` the limit cycles.
pub fn dispatch(s: &Session, scan: &ScanArgs, a: &Args) -> Res<Box<dyn Render>> {
    let amp = &a.amplitude;
    Ok(match (amp.amplitude, &amp.amplitudes, &amp.of) {
        (Some(at), _, Some(of)) => Box::new(quasi::run(s, scan, &a.grid, at, of)?),
        (None, Some(amps), _) => Box::new(limit_cycle::run(s, scan, &a.grid, &amps.0, amp.of.as_deref())?),
        (None, None, Some(_)) => {
            crate::fail!("--of states whose amplitude --amplitude or --amplitudes gives: give one of them, or drop --of")
        }
        _ => Box::new(linear::run(s, scan, &a.grid)?),
    })
}
