//! The kernel's source, written in named stages, in this order: constants and index
//! modules ([`consts`]), `Params` ([`params`]), the storage types and sparsity patterns
//! ([`storage`]), `ParamError` and `Params::validate` ([`validate`]), the assembly
//! functions ([`assemble`]), the exact parameter derivatives ([`sensitivity`]) and the
//! steady load ([`load`]).
//!
//! The kernel contract (../shared/DESIGN.md): no dependency, `no_std`, every entry
//! of M, C, K, B0, B1 written, no allocation, a named error for bad parameters.
//!
//! Hygiene: a model's names appear in the emitted code only as fields (`p.k1`,
//! `self.k1`), as constants inside the modules `coord` and `input` (which hold nothing
//! else), and inside string literals and comments; never as local variables or items
//! beside the kernel's own, so no model name can shadow or be shadowed by the kernel's
//! names (`out`, `N`, `Some`, …). The kernel's temporaries start with `__`, which no
//! model name may. Paths into `core` are absolute (`::core::…`), so the items also
//! expand correctly into a user's module through `include_model!`.

mod assemble;
mod consts;
mod friction;
mod load;
mod outputs;
mod params;
mod sensitivity;
mod shape;
mod storage;
mod validate;

pub(crate) use assemble::store_floor;
pub use shape::{DENSE_MAX_COORDS, Layout};

use crate::text::verbatim_module;
use model_spec::Compiled;
use shape::matrices;

/// What `Params::validate` accepts is the language's rule (model_spec), shared with the
/// run-time evaluator of the `eom` tool.
pub use model_spec::{MASS_PIVOT_RTOL, REQUIRE_RTOL};

/// Counts of what the kernel computes, for the one-line summary of `cargo xtask gen`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Coordinates.
    pub coords: usize,
    /// Parameters.
    pub params: usize,
    /// Inputs.
    pub inputs: usize,
    /// Non-zero entries of M, C, K, B0, B1.
    pub nonzeros: [usize; 5],
    /// Arithmetic operations in the assembly.
    pub ops: usize,
}

/// `mod __math` (model_spec's core-only `sqrt`, `sin`, `cos`, verbatim) when a derived
/// parameter needs one of them: `core` has no such functions, and the kernel stays `no_std`
/// and free of dependencies.
fn math_module(out: &mut String, c: &Compiled) {
    if c.model.derived.iter().all(|d| d.func == model_spec::DerivedFunc::Inv) {
        return;
    }
    verbatim_module(
        out,
        "Square root, sine and cosine in `core` arithmetic, for the derived parameters\n/// (the text of model_spec/src/math.rs).",
        "__math",
        model_spec::MATH_SOURCE,
    );
}

/// The kernel items for a compiled model as Rust source, and their statistics.
pub fn kernel_source(c: &Compiled, layout: Layout) -> (String, Stats) {
    let mats = matrices(c);
    let mut out = String::with_capacity(64 * 1024);
    let assembly = assemble::write(c, &mats, layout);
    consts::write(&mut out, c, assembly.ops);
    params::write(&mut out, c);
    storage::write(&mut out, &mats);
    validate::write(&mut out, c, &mats);
    out.push_str(&assembly.text);
    out.push('\n');
    sensitivity::write(&mut out, c, &mats, layout);
    load::write(&mut out, c);
    outputs::write(&mut out, c);
    friction::write(&mut out, c);
    math_module(&mut out, c);
    let stats = Stats {
        coords: c.model.coords.len(),
        params: c.model.params.len(),
        inputs: c.model.inputs.len(),
        nonzeros: [0, 1, 2, 3, 4].map(|k| mats[k].pattern.len()),
        ops: assembly.ops,
    };
    (out, stats)
}
