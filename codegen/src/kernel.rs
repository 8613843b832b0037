//! The kernel's items as tokens: constants, `Params`, `ParamError`, `Matrices`, `assemble`.
//!
//! The kernel contract (../shared/DESIGN.md): no dependency, `no_std`, every entry
//! of M, C, K, B0, B1 written, no allocation, a named error for bad parameters.
//!
//! Hygiene: a model's names appear in the emitted code only as fields (`p.k1`,
//! `self.k1`) and inside string literals, never as local variables or items, so no
//! model name can shadow or be shadowed by the kernel's own names (`out`, `N`, `Some`, …).
//! The kernel's temporaries start with `__`, which no model name may. Paths into `core`
//! are absolute (`::core::…`), so the items also expand correctly into a user's module
//! through `include_model!`.

use crate::plan::{Expr, Plan, Printer, inline};
use model_spec::{Compiled, Matrix};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

/// Relative tolerance for `require` relations in `Params::validate`.
pub const REQUIRE_RTOL: f64 = 1e-9;

/// Smallest accepted LDLᵀ pivot of M relative to its diagonal entry in `Params::validate`:
/// below it, M is not positive definite to working precision.
pub const MASS_PIVOT_RTOL: f64 = 1e-12;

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
    /// Arithmetic operations in `assemble`.
    pub ops: usize,
}

/// `#[doc = "…"]` attributes, one per line; the text is a string literal, never code.
fn doc_attrs(lines: &[String]) -> TokenStream {
    let attrs = lines.iter().map(|l| {
        let l = format!(" {}", crate::comment_text(l));
        quote!(#[doc = #l])
    });
    quote!(#(#attrs)*)
}

fn strs<'a>(it: impl Iterator<Item = &'a str>) -> TokenStream {
    let v: Vec<&str> = it.collect();
    quote!([#(#v),*])
}

/// One matrix of the system as the kernel writes it.
struct Mat<'a> {
    poly: &'a Matrix,
    /// Field of `Matrices`.
    field: Ident,
    /// Written as symmetric pairs?
    symmetric: bool,
    /// Column names (coordinates or inputs).
    cols: Vec<&'a str>,
}

fn mat<'a>(poly: &'a Matrix, field: &str, symmetric: bool, cols: &[&'a str]) -> Mat<'a> {
    Mat { poly, field: format_ident!("{}", field), symmetric: symmetric && poly.is_symmetric(), cols: cols.to_vec() }
}

fn matrices(c: &Compiled) -> [Mat<'_>; 5] {
    let sys = &c.system;
    let coords: Vec<&str> = c.model.coords.iter().map(|s| s.name.as_str()).collect();
    let inputs: Vec<&str> = c.model.inputs.iter().map(|s| s.name.as_str()).collect();
    [
        mat(&sys.m, "m", true, &coords),
        mat(&sys.c, "c", true, &coords),
        mat(&sys.k, "k", true, &coords),
        mat(&sys.b0, "b0", false, &inputs),
        mat(&sys.b1, "b1", false, &inputs),
    ]
}

/// The kernel items for a compiled model, and their statistics.
pub fn kernel_items(c: &Compiled) -> (TokenStream, Stats) {
    let model = &c.model;
    let sys = &c.system;
    let (assemble_fn, ops) = assemble(c);
    let stats = Stats {
        coords: model.coords.len(),
        params: model.params.len(),
        inputs: model.inputs.len(),
        nonzeros: [sys.m.nonzeros(), sys.c.nonzeros(), sys.k.nonzeros(), sys.b0.nonzeros(), sys.b1.nonzeros()],
        ops,
    };
    let consts = constants(c, ops);
    let params = params_struct(c);
    let errors = param_error();
    let validate = validate(c);
    let matrices = matrices_struct();
    let items = quote! {
        #consts
        #params
        #errors
        #validate
        #matrices
        #assemble_fn
    };
    (items, stats)
}

fn constants(c: &Compiled, ops: usize) -> TokenStream {
    let model = &c.model;
    let model_name = &model.name;
    let coord_names = strs(model.coords.iter().map(|s| s.name.as_str()));
    let coord_units = strs(model.coords.iter().map(|s| s.unit.as_str()));
    let input_names = strs(model.inputs.iter().map(|s| s.name.as_str()));
    let input_units = strs(model.inputs.iter().map(|s| s.unit.as_str()));
    let param_names = strs(model.params.iter().map(|s| s.name.as_str()));
    let param_units = strs(model.params.iter().map(|s| s.unit.as_str()));
    let joined: Vec<String> = model.params.iter().map(|s| s.doc.join(" ")).collect();
    let param_docs = strs(joined.iter().map(String::as_str));
    let ops = Literal::usize_unsuffixed(ops);
    let (n, nu, np) = (
        Literal::usize_unsuffixed(model.coords.len()),
        Literal::usize_unsuffixed(model.inputs.len()),
        Literal::usize_unsuffixed(model.params.len()),
    );
    let (rtol, pivot_rtol) = (REQUIRE_RTOL, MASS_PIVOT_RTOL);
    let model_doc = doc_attrs(&model.doc);
    quote! {
        /// Model name.
        pub const MODEL: &str = #model_name;
        /// Number of generalized coordinates.
        pub const N: usize = #n;
        /// Number of inputs.
        pub const NU: usize = #nu;
        /// Number of parameters.
        pub const NP: usize = #np;
        /// Coordinate names, in the order of the rows and columns of M, C, K.
        pub const COORDS: [&str; N] = #coord_names;
        /// Coordinate units.
        pub const COORD_UNITS: [&str; N] = #coord_units;
        /// Input names, in the order of the columns of B0, B1.
        pub const INPUTS: [&str; NU] = #input_names;
        /// Input units.
        pub const INPUT_UNITS: [&str; NU] = #input_units;
        /// Parameter names, in the order of [`Params::to_array`].
        pub const PARAMS: [&str; NP] = #param_names;
        /// Parameter units.
        pub const PARAM_UNITS: [&str; NP] = #param_units;
        /// Parameter documentation.
        pub const PARAM_DOCS: [&str; NP] = #param_docs;
        /// Arithmetic operations performed by [`assemble`].
        pub const ASSEMBLE_OPS: usize = #ops;
        /// Relative tolerance of the parameter relations checked by [`Params::validate`].
        pub const REQUIRE_RTOL: f64 = #rtol;
        /// Smallest LDLᵀ pivot of M, relative to its diagonal entry, that [`Params::validate`] accepts.
        pub const MASS_PIVOT_RTOL: f64 = #pivot_rtol;

        /// Marker type of this model (the `kernels::Model` trait is implemented on it).
        #model_doc
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq, ::core::cmp::Eq, ::core::default::Default)]
        pub struct Kernel;
    }
}

fn field(name: &str) -> Ident {
    format_ident!("{}", name)
}

fn params_struct(c: &Compiled) -> TokenStream {
    let model = &c.model;
    let fields: Vec<Ident> = model.params.iter().map(|s| field(&s.name)).collect();
    let field_defs = model.params.iter().zip(&fields).map(|(s, f)| {
        let mut doc = s.doc.clone();
        doc.push(format!("Unit: `{}`.", s.unit));
        let doc = doc_attrs(&doc);
        quote!(#doc pub #f: f64,)
    });
    let indices: Vec<Literal> = (0..fields.len()).map(Literal::usize_unsuffixed).collect();
    let field_names: Vec<&str> = model.params.iter().map(|s| s.name.as_str()).collect();
    quote! {
        /// Parameter values, SI units.
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq, ::core::default::Default)]
        #[allow(non_snake_case)]
        pub struct Params {
            #(#field_defs)*
        }

        impl Params {
            /// Values in the order of [`PARAMS`].
            pub fn to_array(&self) -> [f64; NP] {
                [#(self.#fields),*]
            }

            /// From values in the order of [`PARAMS`]; `None` unless exactly [`NP`] are given.
            pub fn from_slice(v: &[f64]) -> ::core::option::Option<Params> {
                if v.len() != NP {
                    return ::core::option::Option::None;
                }
                ::core::option::Option::Some(Params { #(#fields: v[#indices],)* })
            }

            /// The value of a parameter by name.
            pub fn get(&self, name: &str) -> ::core::option::Option<f64> {
                match name {
                    #(#field_names => ::core::option::Option::Some(self.#fields),)*
                    _ => ::core::option::Option::None,
                }
            }

            /// Sets a parameter by name; `false` if there is no such parameter.
            pub fn set(&mut self, name: &str, value: f64) -> bool {
                match name {
                    #(#field_names => { self.#fields = value; true })*
                    _ => false,
                }
            }
        }
    }
}

fn param_error() -> TokenStream {
    quote! {
        /// Why a parameter set was rejected.
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
        pub enum ParamError {
            /// A value is NaN or infinite.
            NotFinite { name: &'static str, value: f64 },
            /// A parameter that divides terms of the equations is zero.
            ZeroDivisor { name: &'static str },
            /// A `require` relation of the model does not hold.
            Violated { relation: &'static str, lhs: f64, rhs: f64 },
            /// An entry of the assembled matrices overflowed (the values are too large).
            NotFiniteEntry { matrix: &'static str, row: &'static str, col: &'static str },
            /// The mass matrix is not positive definite; the LDLᵀ factorisation failed at `coordinate`.
            MassNotPositiveDefinite { coordinate: &'static str, pivot: f64 },
        }

        impl ::core::fmt::Display for ParamError {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                match self {
                    ParamError::NotFinite { name, value } => ::core::write!(f, "parameter `{}` is not finite ({})", name, value),
                    ParamError::ZeroDivisor { name } => ::core::write!(f, "parameter `{}` divides terms of the equations and must not be zero", name),
                    ParamError::Violated { relation, lhs, rhs } => ::core::write!(f, "relation `{}` does not hold: {} vs {}", relation, lhs, rhs),
                    ParamError::NotFiniteEntry { matrix, row, col } => ::core::write!(f, "{}[{}, {}] is not finite for these values (overflow)", matrix, row, col),
                    ParamError::MassNotPositiveDefinite { coordinate, pivot } => ::core::write!(f, "the mass matrix is not positive definite: its LDLT pivot at `{}` is {}; check the masses and inertias acting on it", coordinate, pivot),
                }
            }
        }
    }
}

/// Parameters that appear with a negative power anywhere: they must not be zero.
fn divisors(c: &Compiled) -> Vec<usize> {
    let mut seen = vec![false; c.model.params.len()];
    let sys = &c.system;
    let polys = [&sys.m, &sys.c, &sys.k, &sys.b0, &sys.b1]
        .into_iter()
        .flat_map(|m| (0..m.rows()).flat_map(move |i| (0..m.cols()).map(move |j| m.get(i, j))))
        .chain(c.model.requires.iter().flat_map(|r| [&r.lhs, &r.rhs]));
    for p in polys {
        for (m, _) in p.terms() {
            for &(s, e) in m.factors() {
                if e < 0 {
                    seen[s as usize] = true;
                }
            }
        }
    }
    (0..seen.len()).filter(|&i| seen[i]).collect()
}

fn validate(c: &Compiled) -> TokenStream {
    let model = &c.model;
    let fields: Vec<Ident> = model.params.iter().map(|s| field(&s.name)).collect();
    let finite = model.params.iter().zip(&fields).map(|(s, f)| {
        let name = &s.name;
        quote!(if !self.#f.is_finite() { return ::core::result::Result::Err(ParamError::NotFinite { name: #name, value: self.#f }); })
    });
    let nonzero = divisors(c).into_iter().map(|i| {
        let (f, name) = (&fields[i], &model.params[i].name);
        quote!(if self.#f == 0.0 { return ::core::result::Result::Err(ParamError::ZeroDivisor { name: #name }); })
    });
    let access = |s: u32| {
        let f = &fields[s as usize];
        quote!(self.#f)
    };
    let pr = Printer { param: &access, temps: &[] };
    let relations: Vec<TokenStream> = model
        .requires
        .iter()
        .map(|r| {
            let (lhs, rhs, text) = (inline(&r.lhs).tokens(&pr), inline(&r.rhs).tokens(&pr), &r.text);
            quote! {
                let (lhs, rhs) = (#lhs, #rhs);
                if !__close(lhs, rhs) { return ::core::result::Result::Err(ParamError::Violated { relation: #text, lhs, rhs }); }
            }
        })
        .collect();
    let close_fn = if relations.is_empty() {
        quote!()
    } else {
        quote! {
            /// |a − b| ≤ REQUIRE_RTOL·max(|a|, |b|), written without `f64::abs` (std-only before Rust 1.85 in core).
            fn __close(a: f64, b: f64) -> bool {
                let d = if a > b { a - b } else { b - a };
                let s = if a < 0.0 { -a } else { a };
                let t = if b < 0.0 { -b } else { b };
                d <= REQUIRE_RTOL * if s > t { s } else { t }
            }
        }
    };
    quote! {
        #close_fn

        /// Every entry finite, and M positive definite by an LDLᵀ factorisation without
        /// square roots (which `core` lacks).
        #[allow(clippy::all)]
        fn __check_assembled(x: &Matrices) -> ::core::result::Result<(), ParamError> {
            for (matrix, a) in [("M", &x.m), ("C", &x.c), ("K", &x.k)] {
                for i in 0..N {
                    for j in 0..N {
                        if !a[i][j].is_finite() {
                            return ::core::result::Result::Err(ParamError::NotFiniteEntry { matrix, row: COORDS[i], col: COORDS[j] });
                        }
                    }
                }
            }
            for (matrix, b) in [("B0", &x.b0), ("B1", &x.b1)] {
                for i in 0..N {
                    for j in 0..NU {
                        if !b[i][j].is_finite() {
                            return ::core::result::Result::Err(ParamError::NotFiniteEntry { matrix, row: COORDS[i], col: INPUTS[j] });
                        }
                    }
                }
            }
            // a[k][k] becomes the pivot D_k, a[i][k] (i > k) the factor L_ik.
            let mut a = x.m;
            for k in 0..N {
                let mut d = a[k][k];
                for j in 0..k {
                    d -= a[k][j] * a[k][j] * a[j][j];
                }
                let scale = if x.m[k][k] < 0.0 { -x.m[k][k] } else { x.m[k][k] };
                if !(d > MASS_PIVOT_RTOL * scale) {
                    return ::core::result::Result::Err(ParamError::MassNotPositiveDefinite { coordinate: COORDS[k], pivot: d });
                }
                a[k][k] = d;
                for i in k + 1..N {
                    let mut s = a[i][k];
                    for j in 0..k {
                        s -= a[i][j] * a[k][j] * a[j][j];
                    }
                    a[i][k] = s / d;
                }
            }
            ::core::result::Result::Ok(())
        }

        impl Params {
            /// Rejects non-finite values, zero divisors, violated relations, values for
            /// which an entry of the matrices overflows, and a mass matrix that is not
            /// positive definite. Assembles into a scratch [`Matrices`] on the stack.
            pub fn validate(&self) -> ::core::result::Result<(), ParamError> {
                #(#finite)*
                #(#nonzero)*
                #(#relations)*
                let mut x = Matrices::zeros();
                assemble(self, &mut x);
                __check_assembled(&x)
            }
        }
    }
}

fn matrices_struct() -> TokenStream {
    quote! {
        /// M, C, K (N×N) and B0, B1 (N×NU) of  M q̈ + C q̇ + K q = B0 u + B1 u̇.
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
        pub struct Matrices {
            /// Mass matrix.
            pub m: [[f64; N]; N],
            /// Damping matrix.
            pub c: [[f64; N]; N],
            /// Stiffness matrix.
            pub k: [[f64; N]; N],
            /// Input matrix of u.
            pub b0: [[f64; NU]; N],
            /// Input matrix of u̇.
            pub b1: [[f64; NU]; N],
        }

        impl Matrices {
            /// All zeros.
            pub const fn zeros() -> Matrices {
                Matrices { m: [[0.0; N]; N], c: [[0.0; N]; N], k: [[0.0; N]; N], b0: [[0.0; NU]; N], b1: [[0.0; NU]; N] }
            }
        }

        impl ::core::default::Default for Matrices {
            fn default() -> Matrices {
                Matrices::zeros()
            }
        }
    }
}

/// Outputs of at most this many entries (512 bytes) are written entry by entry: there a
/// call to memset and a second pass cost more than the stores of the zeros (measured:
/// the 20-entry two-mass chain took 7.7 ns zero-filled, 2.9 ns written entry by entry).
const SMALL_OUTPUT: usize = 64;

/// `assemble` and its number of arithmetic operations.
fn assemble(c: &Compiled) -> (TokenStream, usize) {
    let model = &c.model;
    let names = model.param_names();
    let mats = matrices(c);
    let all_entries: Vec<&model_spec::Poly> = mats
        .iter()
        .flat_map(|m| {
            let sym = m.symmetric;
            let p = m.poly;
            (0..p.rows()).flat_map(move |i| (0..p.cols()).filter(move |&j| !sym || j >= i).map(move |j| p.get(i, j)))
        })
        .collect();
    let mut plan = Plan::new(&names, all_entries);
    // An entry written once (or, when it is a constant or a name, twice), or a symmetric
    // pair bound to a temporary and written to both places.
    enum Write {
        One(Ident, usize, usize, Expr),
        Pair(Ident, usize, usize, usize, Expr),
    }
    let mut writes = Vec::new();
    // A large output is zero-filled at once (a memset) and then gets only its non-zeros; a
    // small one is cheaper written entry by entry, zeros included (no call, no second pass).
    let entries: usize = mats.iter().map(|m| m.poly.rows() * m.poly.cols()).sum();
    let zero_fill = entries > SMALL_OUTPUT;
    for m in &mats {
        let f = &m.field;
        for i in 0..m.poly.rows() {
            for j in 0..m.poly.cols() {
                if (m.symmetric && j < i) || (zero_fill && m.poly.get(i, j).is_zero()) {
                    continue;
                }
                let wish = format!("__{f}_{}_{}", model.coords[i].name, m.cols[j]);
                let e = plan.entry(m.poly.get(i, j), &wish);
                if !m.symmetric || i == j {
                    writes.push(Write::One(f.clone(), i, j, e));
                } else if matches!(e, Expr::Lit(_)) || e.is_name() {
                    // Constants and names cost nothing to write twice.
                    writes.push(Write::One(f.clone(), i, j, e.clone()));
                    writes.push(Write::One(f.clone(), j, i, e));
                } else {
                    let k = plan.name(&wish);
                    writes.push(Write::Pair(f.clone(), i, j, k, e));
                }
            }
        }
    }
    let temps = plan.temps().to_vec();
    let access = |s: u32| {
        let f = field(&names[s as usize]);
        quote!(p.#f)
    };
    let pr = Printer { param: &access, temps: &temps };
    let mut ops = 0;
    let lets: Vec<TokenStream> = plan
        .lets()
        .iter()
        .map(|(k, e)| {
            ops += e.ops();
            let (n, v) = (&temps[*k], e.tokens(&pr));
            quote!(let #n = #v;)
        })
        .collect();
    let assigns: Vec<TokenStream> = writes
        .iter()
        .map(|w| match w {
            Write::One(f, i, j, e) => {
                ops += e.ops();
                let (li, lj, v) = (Literal::usize_unsuffixed(*i), Literal::usize_unsuffixed(*j), e.tokens(&pr));
                quote!(out.#f[#li][#lj] = #v;)
            }
            Write::Pair(f, i, j, k, e) => {
                ops += e.ops();
                let (li, lj, n, v) = (Literal::usize_unsuffixed(*i), Literal::usize_unsuffixed(*j), &temps[*k], e.tokens(&pr));
                quote!(let #n = #v; out.#f[#li][#lj] = #n; out.#f[#lj][#li] = #n;)
            }
        })
        .collect();
    let sys = &c.system;
    let symmetric_note = format!(
        " M, C and K are {}symmetric; each symmetric pair is computed once.",
        if sys.m.is_symmetric() && sys.c.is_symmetric() && sys.k.is_symmetric() { "" } else { "not all " }
    );
    let fill = if zero_fill { quote!(*out = Matrices::zeros();) } else { quote!() };
    let how = if zero_fill { " one fill of zeros, then each non-zero entry once." } else { " each entry once." };
    let body = quote! {
        /// Writes every entry of M, C, K, B0, B1 for `p`, without allocating:
        #[doc = #how]
        #[doc = #symmetric_note]
        /// Call [`Params::validate`] first: `assemble` trusts its input.
        #[allow(non_snake_case, clippy::all)]
        pub fn assemble(p: &Params, out: &mut Matrices) {
            #fill
            #(#lets)*
            #(#assigns)*
        }
    };
    (body, ops)
}
