//! The kernel's items as tokens: constants, `Params`, `ParamError`, `Matrices`, `assemble`.
//!
//! The kernel contract (../shared/DESIGN.md): no dependency, `no_std`, every entry
//! of M, C, K, B0, B1 written, no allocation, a named error for bad parameters.

use crate::plan::{Plan, inline_expr};
use model_spec::units::Dim;
use model_spec::{Compiled, Matrix, Symbol};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// Relative tolerance for `require` relations in `Params::validate`.
pub const REQUIRE_RTOL: f64 = 1e-9;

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

fn doc_attrs(lines: &[String]) -> TokenStream {
    let attrs = lines.iter().map(|l| {
        let l = format!(" {l}");
        quote!(#[doc = #l])
    });
    quote!(#(#attrs)*)
}

fn strs<'a>(it: impl Iterator<Item = &'a str>) -> TokenStream {
    let v: Vec<&str> = it.collect();
    quote!([#(#v),*])
}

/// Is this parameter a mass or an inertia (must be positive)?
fn is_inertia(s: &Symbol) -> bool {
    s.dim == Dim::new(1, 0, 0) || s.dim == Dim::new(1, 2, 0)
}

/// The kernel items for a compiled model, and their statistics.
pub fn kernel_items(c: &Compiled) -> (TokenStream, Stats) {
    let model = &c.model;
    let sys = &c.system;
    let names = model.param_names();
    let (n, nu, np) = (model.coords.len(), model.inputs.len(), model.params.len());
    let model_name = &model.name;

    let coord_names = strs(model.coords.iter().map(|s| s.name.as_str()));
    let coord_units = strs(model.coords.iter().map(|s| s.unit.as_str()));
    let input_names = strs(model.inputs.iter().map(|s| s.name.as_str()));
    let input_units = strs(model.inputs.iter().map(|s| s.unit.as_str()));
    let param_names = strs(model.params.iter().map(|s| s.name.as_str()));
    let param_units = strs(model.params.iter().map(|s| s.unit.as_str()));
    let joined: Vec<String> = model.params.iter().map(|s| s.doc.join(" ")).collect();
    let param_docs = strs(joined.iter().map(String::as_str));

    let fields: Vec<_> = model.params.iter().map(|s| format_ident!("{}", s.name)).collect();
    let field_defs = model.params.iter().zip(&fields).map(|(s, f)| {
        let mut doc = s.doc.clone();
        doc.push(format!("Unit: `{}`.", s.unit));
        let doc = doc_attrs(&doc);
        quote!(#doc pub #f: f64,)
    });
    let indices: Vec<Literal> = (0..np).map(Literal::usize_unsuffixed).collect();
    let field_names: Vec<&str> = model.params.iter().map(|s| s.name.as_str()).collect();

    // validate(): finiteness, positive inertias, relations.
    let finite = fields
        .iter()
        .zip(&field_names)
        .map(|(f, name)| quote!(if !self.#f.is_finite() { return Err(ParamError::NotFinite { name: #name, value: self.#f }); }));
    let positive = model.params.iter().zip(&fields).filter(|(s, _)| is_inertia(s)).map(|(s, f)| {
        let name = &s.name;
        quote!(if self.#f <= 0.0 { return Err(ParamError::NotPositive { name: #name, value: self.#f }); })
    });
    let access = |s: u32| {
        let f = &fields[s as usize];
        quote!(self.#f)
    };
    let relations = model.requires.iter().map(|r| {
        let (lhs, rhs, text) = (inline_expr(&r.lhs, &access), inline_expr(&r.rhs, &access), &r.text);
        quote! {
            let (lhs, rhs) = (#lhs, #rhs);
            if !close(lhs, rhs) { return Err(ParamError::Violated { relation: #text, lhs, rhs }); }
        }
    });
    let rtol = REQUIRE_RTOL;
    let close_fn = if model.requires.is_empty() {
        quote!()
    } else {
        quote! {
            /// |a − b| ≤ REQUIRE_RTOL·max(|a|, |b|), written without `f64::abs` (std-only before Rust 1.85 in core).
            fn close(a: f64, b: f64) -> bool {
                let d = if a > b { a - b } else { b - a };
                let s = if a < 0.0 { -a } else { a };
                let t = if b < 0.0 { -b } else { b };
                d <= REQUIRE_RTOL * if s > t { s } else { t }
            }
        }
    };

    // assemble(): every entry written; symmetric pairs and repeats once.
    let mats: [(&Matrix, proc_macro2::Ident, bool); 5] = [
        (&sys.m, format_ident!("m"), true),
        (&sys.c, format_ident!("c"), true),
        (&sys.k, format_ident!("k"), true),
        (&sys.b0, format_ident!("b0"), false),
        (&sys.b1, format_ident!("b1"), false),
    ];
    let all_entries: Vec<&model_spec::Poly> = mats
        .iter()
        .flat_map(|(m, _, sym)| {
            let sym = *sym && m.is_symmetric();
            (0..m.rows()).flat_map(move |i| (0..m.cols()).filter(move |&j| !sym || j >= i).map(move |j| m.get(i, j)))
        })
        .collect();
    let mut plan = Plan::new(&names, all_entries);
    let mut assigns = Vec::new();
    for (m, field, sym) in &mats {
        let sym = *sym && m.is_symmetric();
        for i in 0..m.rows() {
            for j in 0..m.cols() {
                if sym && j < i {
                    continue;
                }
                let p = m.get(i, j);
                let e = plan.entry(p);
                let (li, lj) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                if !sym || i == j {
                    assigns.push(quote!(out.#field[#li][#lj] = #e;));
                } else if p.as_constant().is_some() || plan.is_name(&e) {
                    // Constants and names cost nothing to write twice.
                    assigns.push(quote!(out.#field[#li][#lj] = #e; out.#field[#lj][#li] = #e;));
                } else {
                    let v = format_ident!("__{}_{}_{}", field, i, j);
                    assigns.push(quote!(let #v = #e; out.#field[#li][#lj] = #v; out.#field[#lj][#li] = #v;));
                }
            }
        }
    }
    let lets = plan.lets();
    let used: Vec<_> = {
        let mut used = vec![false; np];
        for (m, _, _) in &mats {
            for i in 0..m.rows() {
                for j in 0..m.cols() {
                    m.get(i, j).symbols().into_iter().for_each(|s| used[s as usize] = true);
                }
            }
        }
        fields.iter().zip(used).filter(|(_, u)| *u).map(|(f, _)| f.clone()).collect()
    };
    let destructure = if used.is_empty() { quote!() } else { quote!(let Params { #(#used,)* .. } = *p;) };
    let symmetric_note = format!(
        " M, C and K are {}symmetric; each symmetric pair is computed once.",
        if sys.m.is_symmetric() && sys.c.is_symmetric() && sys.k.is_symmetric() { "" } else { "not all " }
    );

    let stats = Stats {
        coords: n,
        params: np,
        inputs: nu,
        nonzeros: [sys.m.nonzeros(), sys.c.nonzeros(), sys.k.nonzeros(), sys.b0.nonzeros(), sys.b1.nonzeros()],
        ops: plan.ops,
    };
    let ops = Literal::usize_unsuffixed(stats.ops);
    let (n, nu, np) = (Literal::usize_unsuffixed(n), Literal::usize_unsuffixed(nu), Literal::usize_unsuffixed(np));
    let model_doc = doc_attrs(&model.doc);

    let items = quote! {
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

        /// Marker type of this model (the `kernels::Model` trait is implemented on it).
        #model_doc
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub struct Kernel;

        /// Parameter values, SI units.
        #[derive(Debug, Clone, Copy, PartialEq, Default)]
        #[allow(non_snake_case)]
        pub struct Params {
            #(#field_defs)*
        }

        /// Why a parameter set was rejected.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum ParamError {
            /// A value is NaN or infinite.
            NotFinite { name: &'static str, value: f64 },
            /// A mass or inertia is zero or negative.
            NotPositive { name: &'static str, value: f64 },
            /// A `require` relation of the model does not hold.
            Violated { relation: &'static str, lhs: f64, rhs: f64 },
        }

        impl core::fmt::Display for ParamError {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                match self {
                    ParamError::NotFinite { name, value } => write!(f, "parameter `{}` is not finite ({})", name, value),
                    ParamError::NotPositive { name, value } => write!(f, "parameter `{}` is a mass or inertia and must be positive, got {}", name, value),
                    ParamError::Violated { relation, lhs, rhs } => write!(f, "relation `{}` does not hold: {} vs {}", relation, lhs, rhs),
                }
            }
        }

        #close_fn

        impl Params {
            /// Values in the order of [`PARAMS`].
            pub fn to_array(&self) -> [f64; NP] {
                [#(self.#fields),*]
            }

            /// From values in the order of [`PARAMS`]; `None` unless exactly [`NP`] are given.
            pub fn from_slice(v: &[f64]) -> Option<Params> {
                if v.len() != NP {
                    return None;
                }
                Some(Params { #(#fields: v[#indices],)* })
            }

            /// The value of a parameter by name.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    #(#field_names => Some(self.#fields),)*
                    _ => None,
                }
            }

            /// Sets a parameter by name; `false` if there is no such parameter.
            pub fn set(&mut self, name: &str, value: f64) -> bool {
                match name {
                    #(#field_names => { self.#fields = value; true })*
                    _ => false,
                }
            }

            /// Rejects non-finite values, non-positive masses and inertias, and violated relations.
            pub fn validate(&self) -> Result<(), ParamError> {
                #(#finite)*
                // Values are finite from here on, so `<= 0.0` also catches nothing else.
                #(#positive)*
                #(#relations)*
                Ok(())
            }
        }

        /// M, C, K (N×N) and B0, B1 (N×NU) of  M q̈ + C q̇ + K q = B0 u + B1 u̇.
        #[derive(Debug, Clone, Copy, PartialEq)]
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

        impl Default for Matrices {
            fn default() -> Matrices {
                Matrices::zeros()
            }
        }

        /// Writes every entry of M, C, K, B0, B1 for `p`, without allocating.
        #[doc = #symmetric_note]
        /// Call [`Params::validate`] first: `assemble` trusts its input.
        #[allow(non_snake_case, clippy::all)]
        pub fn assemble(p: &Params, out: &mut Matrices) {
            #destructure
            #lets
            #(#assigns)*
        }
    };
    (items, stats)
}
