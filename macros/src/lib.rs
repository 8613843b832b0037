//! `include_model!("models/x.eom")`: compiles a model at build time and expands to
//! exactly the items `cargo xtask gen` writes for it (the same `codegen::items_source`).
//! `include_store_floor!("models/x.eom")` expands to the benchmark floor of its dense
//! `assemble` (`codegen::store_floor_source`), for use beside the model's kernel.
//!
//! The path is relative to the invoking crate's `CARGO_MANIFEST_DIR`. A model error
//! becomes a compile error carrying the model's `file:line:col` and the full diagnostic.

use proc_macro::TokenStream;
use quote::{quote, quote_spanned};
use std::path::PathBuf;

/// Expands to the kernel items of the model at the given path.
#[proc_macro]
pub fn include_model(input: TokenStream) -> TokenStream {
    expand(input, |c| codegen::items_source(c).0)
}

/// Expands to `fn store_floor(out: &mut Matrices)`: the zero fill and the stores of the
/// model's dense `assemble`, of a constant (expand it where the kernel's `Matrices` and
/// `coord`/`input` modules are in scope).
#[proc_macro]
pub fn include_store_floor(input: TokenStream) -> TokenStream {
    expand(input, codegen::store_floor_source)
}

/// Compiles the model at the path in `input` and expands to the source `emit` makes of it.
fn expand(input: TokenStream, emit: fn(&model_spec::Compiled) -> String) -> TokenStream {
    let lit: syn::LitStr = match syn::parse(input) {
        Ok(l) => l,
        Err(e) => return e.to_compile_error().into(),
    };
    let rel = lit.value();
    let base = std::env::var("CARGO_MANIFEST_DIR").map(PathBuf::from).unwrap_or_default();
    let path = base.join(&rel);
    let shown = rel.clone();
    let read_path = path.clone();
    let lit_span = lit.span();
    // The front end runs on proc-macro2's fallback lexer, as it does under xtask: its
    // spans then carry line and column within the .eom file. Compiler tokens are made
    // again only after switching back.
    proc_macro2::fallback::force();
    let outcome = std::panic::catch_unwind(move || -> Result<String, String> {
        let text = std::fs::read_to_string(&read_path).map_err(|e| format!("cannot read model `{}`: {e}", read_path.display()))?;
        match model_spec::compile(&shown, &text) {
            Ok(c) => Ok(emit(&c)),
            Err(r) => {
                let first = r.errors().next().map(|d| format!("{}: {}", r.location(d), d.message)).unwrap_or_default();
                Err(format!("model error at {first}\n\n{}", r.render_plain()))
            }
        }
    });
    proc_macro2::fallback::unforce();
    let span = lit_span;
    match outcome {
        Ok(Ok(src)) => match src.parse::<proc_macro2::TokenStream>() {
            Ok(items) => {
                let abs = path.display().to_string();
                // include_bytes! makes cargo rebuild when the model changes.
                quote!(const _: &[u8] = include_bytes!(#abs); #items).into()
            }
            Err(e) => {
                let msg = format!("generated kernel did not tokenize: {e}");
                quote_spanned!(span=> compile_error!(#msg);).into()
            }
        },
        Ok(Err(msg)) => quote_spanned!(span=> compile_error!(#msg);).into(),
        Err(_) => quote_spanned!(span=> compile_error!("the model compiler panicked; please report this with the model file");).into(),
    }
}
