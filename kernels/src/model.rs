//! The interface every generated kernel implements, so analysis can be generic over models.

/// A generated model: names, sizes, parameter handling and `assemble`.
pub trait Model {
    /// Parameter values (fields named as in the model).
    type Params: Copy + Default + core::fmt::Debug;
    /// M, C, K, B0, B1 as fixed-size arrays.
    type Matrices: Copy + Default + core::fmt::Debug;
    /// The non-zero entries of M, C, K, B0, B1, each matrix in the order of its pattern
    /// ([`Model::PATTERNS`]).
    type Values: Copy + Default + core::fmt::Debug;
    /// Why a parameter set was rejected.
    type Error: Copy + core::fmt::Debug + core::fmt::Display;
    /// Model name.
    const NAME: &'static str;
    /// Number of coordinates.
    const N: usize;
    /// Number of inputs.
    const NU: usize;
    /// Coordinate names (rows and columns of M, C, K).
    const COORDS: &'static [&'static str];
    /// Input names (columns of B0, B1).
    const INPUTS: &'static [&'static str];
    /// Coordinate units as written in the model (`m`, `rad`).
    const COORD_UNITS: &'static [&'static str];
    /// Input units as written in the model.
    const INPUT_UNITS: &'static [&'static str];
    /// Parameter names (order of `params_from_slice`).
    const PARAMS: &'static [&'static str];
    /// Parameter units.
    const PARAM_UNITS: &'static [&'static str];
    /// (row, column) of each entry of M, C, K, B0, B1 in `Values`, row-major.
    const PATTERNS: [&'static [(usize, usize)]; 5];
    /// Indices of the parameters that enter the matrices (the others' derivatives are 0).
    const SENSITIVE_PARAMS: &'static [usize];
    /// Indices of the parameters that enter M (M is the same for any value of the others).
    const MASS_PARAMS: &'static [usize];
    /// Output names (rows of the output matrices).
    const OUTPUTS: &'static [&'static str];
    /// Output units.
    const OUTPUT_UNITS: &'static [&'static str];
    /// Each Coulomb friction element's sliding combination (its label); `NF` of them.
    const FRICTIONS: &'static [&'static str];

    /// Checks a parameter set.
    fn validate(p: &Self::Params) -> Result<(), Self::Error>;
    /// Writes every entry of the matrices.
    fn assemble(p: &Self::Params, out: &mut Self::Matrices);
    /// Writes the non-zero entries only, without touching N² memory.
    fn assemble_values(p: &Self::Params, out: &mut Self::Values);
    /// ∂/∂(parameter `param`) of every entry, exact (generated); `false` for an index out
    /// of range.
    fn assemble_derivative(p: &Self::Params, param: usize, out: &mut Self::Matrices) -> bool;
    /// The same, only the non-zero pattern, in the order of [`Model::PATTERNS`].
    fn assemble_derivative_values(p: &Self::Params, param: usize, out: &mut Self::Values) -> bool;
    /// The steady load Q0 (N values; the static deflection solves K q = Q0) into `out`.
    fn assemble_load(p: &Self::Params, out: &mut [f64]);
    /// C_q, C_v, C_a (NY×N) and D (NY×NU) of y = C_q q + C_v q̇ + C_a q̈ + D u, row-major.
    fn assemble_outputs(p: &Self::Params, cq: &mut [f64], cv: &mut [f64], ca: &mut [f64], d: &mut [f64]);
    /// Each friction element's magnitude F (`f`, NF values) and the rows ∂Δ/∂q (`dq`,
    /// NF×N) and ∂Δ/∂u (`du`, NF×NU) of its sliding combination, row-major: element k
    /// adds −f[k]·sgn(Δ̇)·∂Δ/∂q to the generalized forces.
    fn assemble_friction(p: &Self::Params, f: &mut [f64], dq: &mut [f64], du: &mut [f64]);
    /// The non-zero values of M, C, K, B0, B1, in the order of [`Model::PATTERNS`].
    fn values(v: &Self::Values) -> [&[f64]; 5];
    /// Parameters from values in `PARAMS` order.
    fn params_from_slice(v: &[f64]) -> Option<Self::Params>;
    /// Sets one parameter by name; `false` if there is none.
    fn set_param(p: &mut Self::Params, name: &str, value: f64) -> bool;
    /// A parameter by name.
    fn get_param(p: &Self::Params, name: &str) -> Option<f64>;
    /// M, row-major (N×N).
    fn m(x: &Self::Matrices) -> &[f64];
    /// C, row-major (N×N).
    fn c(x: &Self::Matrices) -> &[f64];
    /// K, row-major (N×N).
    fn k(x: &Self::Matrices) -> &[f64];
    /// B0, row-major (N×NU).
    fn b0(x: &Self::Matrices) -> &[f64];
    /// B1, row-major (N×NU).
    fn b1(x: &Self::Matrices) -> &[f64];
}

/// Implements [`Model`] for the `Kernel` of a generated module, given the module's path:
/// the bundled kernels use it in the generated `mod.rs`, and a kernel of your own (a file
/// from `cargo xtask gen --model m.eom --out my_kernel.rs`, or the items of
/// `include_model!`) gets the trait, and with it every analysis, the same way:
///
/// ```ignore
/// mod my_kernel; // the generated file
/// kernels::impl_model!(my_kernel);
/// let sys = analysis::System::of::<my_kernel::Kernel>(&my_kernel::Params { /* … */ });
/// ```
#[macro_export]
macro_rules! impl_model {
    ($($m:tt)+) => {
        impl $crate::Model for $($m)+::Kernel {
            type Params = $($m)+::Params;
            type Matrices = $($m)+::Matrices;
            type Values = $($m)+::Values;
            type Error = $($m)+::ParamError;
            const NAME: &'static str = $($m)+::MODEL;
            const N: usize = $($m)+::N;
            const NU: usize = $($m)+::NU;
            const COORDS: &'static [&'static str] = &$($m)+::COORDS;
            const INPUTS: &'static [&'static str] = &$($m)+::INPUTS;
            const COORD_UNITS: &'static [&'static str] = &$($m)+::COORD_UNITS;
            const INPUT_UNITS: &'static [&'static str] = &$($m)+::INPUT_UNITS;
            const PARAMS: &'static [&'static str] = &$($m)+::PARAMS;
            const PARAM_UNITS: &'static [&'static str] = &$($m)+::PARAM_UNITS;
            const PATTERNS: [&'static [(usize, usize)]; 5] = [
                &$($m)+::M_PATTERN,
                &$($m)+::C_PATTERN,
                &$($m)+::K_PATTERN,
                &$($m)+::B0_PATTERN,
                &$($m)+::B1_PATTERN,
            ];
            const SENSITIVE_PARAMS: &'static [usize] = &$($m)+::SENSITIVE_PARAMS;
            const MASS_PARAMS: &'static [usize] = &$($m)+::MASS_PARAMS;
            const OUTPUTS: &'static [&'static str] = &$($m)+::OUTPUTS;
            const OUTPUT_UNITS: &'static [&'static str] = &$($m)+::OUTPUT_UNITS;
            const FRICTIONS: &'static [&'static str] = &$($m)+::FRICTIONS;
            fn validate(p: &Self::Params) -> Result<(), Self::Error> {
                p.validate()
            }
            fn assemble(p: &Self::Params, out: &mut Self::Matrices) {
                $($m)+::assemble(p, out)
            }
            fn assemble_values(p: &Self::Params, out: &mut Self::Values) {
                $($m)+::assemble_values(p, out)
            }
            fn assemble_derivative(p: &Self::Params, param: usize, out: &mut Self::Matrices) -> bool {
                $($m)+::assemble_derivative(p, param, out)
            }
            fn assemble_derivative_values(p: &Self::Params, param: usize, out: &mut Self::Values) -> bool {
                $($m)+::assemble_derivative_values(p, param, out)
            }
            fn assemble_load(p: &Self::Params, out: &mut [f64]) {
                let mut q0 = [0.0; $($m)+::N];
                $($m)+::assemble_load(p, &mut q0);
                for (o, v) in out.iter_mut().zip(q0) {
                    *o = v;
                }
            }
            fn assemble_outputs(p: &Self::Params, cq: &mut [f64], cv: &mut [f64], ca: &mut [f64], d: &mut [f64]) {
                let mut a = [[0.0; $($m)+::N]; $($m)+::NY];
                let mut b = [[0.0; $($m)+::N]; $($m)+::NY];
                let mut e = [[0.0; $($m)+::N]; $($m)+::NY];
                let mut c = [[0.0; $($m)+::NU]; $($m)+::NY];
                $($m)+::assemble_outputs(p, &mut a, &mut b, &mut e, &mut c);
                for (o, v) in cq.iter_mut().zip(a.as_flattened()) {
                    *o = *v;
                }
                for (o, v) in cv.iter_mut().zip(b.as_flattened()) {
                    *o = *v;
                }
                for (o, v) in ca.iter_mut().zip(e.as_flattened()) {
                    *o = *v;
                }
                for (o, v) in d.iter_mut().zip(c.as_flattened()) {
                    *o = *v;
                }
            }
            fn assemble_friction(p: &Self::Params, f: &mut [f64], dq: &mut [f64], du: &mut [f64]) {
                let mut a = [0.0; $($m)+::NF];
                let mut b = [[0.0; $($m)+::N]; $($m)+::NF];
                let mut c = [[0.0; $($m)+::NU]; $($m)+::NF];
                $($m)+::assemble_friction(p, &mut a, &mut b, &mut c);
                for (o, v) in f.iter_mut().zip(a) {
                    *o = v;
                }
                for (o, v) in dq.iter_mut().zip(b.as_flattened()) {
                    *o = *v;
                }
                for (o, v) in du.iter_mut().zip(c.as_flattened()) {
                    *o = *v;
                }
            }
            fn values(v: &Self::Values) -> [&[f64]; 5] {
                [&v.m, &v.c, &v.k, &v.b0, &v.b1]
            }
            fn params_from_slice(v: &[f64]) -> Option<Self::Params> {
                $($m)+::Params::from_slice(v)
            }
            fn set_param(p: &mut Self::Params, name: &str, value: f64) -> bool {
                p.set(name, value)
            }
            fn get_param(p: &Self::Params, name: &str) -> Option<f64> {
                p.get(name)
            }
            fn m(x: &Self::Matrices) -> &[f64] {
                x.m.as_flattened()
            }
            fn c(x: &Self::Matrices) -> &[f64] {
                x.c.as_flattened()
            }
            fn k(x: &Self::Matrices) -> &[f64] {
                x.k.as_flattened()
            }
            fn b0(x: &Self::Matrices) -> &[f64] {
                x.b0.as_flattened()
            }
            fn b1(x: &Self::Matrices) -> &[f64] {
                x.b1.as_flattened()
            }
        }
    };
}
