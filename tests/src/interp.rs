//! An interpreter of the emitted kernel *text*, independent of codegen's plan.
//!
//! The generated file is parsed with syn (whose expression parser has Rust's precedence
//! and associativity) and its `assemble` is executed statement by statement: `let`
//! bindings with Rust's shadowing (also `let Params { a, .. } = *p;`), writes
//! `out.<matrix>[i][j] = …`, the fill `*out = Matrices::zeros();` (checked against the
//! file's `Matrices::zeros`), and arithmetic on f64 literals, locals and `p.<field>`
//! reads, and calls `__math::sqrt|sin|cos` (the kernel's own functions, after its
//! `mod __math` is checked to be model_spec's `math.rs`, whose compiled code the calls
//! run), in Rust's evaluation order. Indices are literals or the kernel's index
//! constants (`coord::z_f`, `input::u`, read from the file's `mod coord` and `mod input`,
//! and required to be of the right kind for the row or column).
//!
//! A kernel of the sparse layout holds its expressions in `assemble_values` (writes
//! `out.<matrix>[slot] = …`), and a dense one its own copy of them there as well
//! (`out.<matrix> = [e0, e1, …];`, an element per slot)
//! ([`assemble_values`] runs that one in either layout); the slots are mapped to entries through the file's
//! `*_PATTERN` constants, and every entry outside the patterns is zero (what the fixed
//! scatter loop of its `assemble` does, which compiled kernels check). Anything
//! else in the function is an error, so a construct the interpreter does not know cannot
//! be skipped silently. What it computes is what rustc's code computes, bit for bit (no
//! fused multiply–add: Rust does not contract), which the compile test confirms.

use std::collections::HashMap;
use syn::{BinOp, Expr, Item, Lit, Pat, Stmt, UnOp};

/// The matrices an interpreted `assemble` wrote, row-major, with the names the file declares.
#[derive(Debug, Clone, PartialEq)]
pub struct Assembled {
    /// `COORDS` of the file.
    pub coords: Vec<String>,
    /// `INPUTS` of the file.
    pub inputs: Vec<String>,
    /// `PARAMS` of the file.
    pub params: Vec<String>,
    /// M, C, K (N×N) and B0, B1 (N×NU), in that order.
    pub matrices: [Vec<f64>; 5],
}

/// Field names of `Matrices`, in the order of [`Assembled::matrices`].
pub const FIELDS: [&str; 5] = ["m", "c", "k", "b0", "b1"];

/// Runs `assemble` of the kernel source `text` with parameter values looked up by name.
///
/// The text is parsed on a short-lived thread: proc-macro2 (with span locations) keeps
/// every parsed source in a per-thread map, which would grow without bound in a fuzzer
/// or a long test run that interprets thousands of kernels on one thread.
pub fn assemble(text: &str, param: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<Assembled, String> {
    std::thread::scope(|s| s.spawn(|| assemble_here(text, param, false)).join()).unwrap_or_else(|_| Err("the interpreter panicked".into()))
}

/// Runs `assemble_values` of the kernel source `text` (in either layout it holds its own
/// expressions), its slots mapped to entries through the file's patterns.
pub fn assemble_values(text: &str, param: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<Assembled, String> {
    std::thread::scope(|s| s.spawn(|| assemble_here(text, param, true)).join()).unwrap_or_else(|_| Err("the interpreter panicked".into()))
}

fn assemble_here(text: &str, param: &dyn Fn(&str) -> Option<f64>, values: bool) -> Result<Assembled, String> {
    let file = parse_kernel(text)?;
    let coords = string_array(&file, "COORDS")?;
    let inputs = string_array(&file, "INPUTS")?;
    let params = string_array(&file, "PARAMS")?;
    let idx = Indices::of(&file)?;
    let dense = function(&file, "assemble")?;
    // The sparse layout's `assemble` is the fixed scatter loop; its expressions are in `assemble_values`.
    let sparse = values || dense.block.stmts.iter().any(|s| matches!(s, Stmt::Expr(Expr::ForLoop(_), _)));
    let f = if sparse { function(&file, "assemble_values")? } else { dense };
    let (n, nu) = (coords.len(), inputs.len());
    let sizes = [n * n, n * n, n * n, n * nu, n * nu];
    let mut out: [Vec<f64>; 5] = sizes.map(|s| vec![f64::NAN; s]);
    let mut written: [Vec<bool>; 5] = sizes.map(|s| vec![false; s]);
    let patterns = if sparse { Some(patterns(&file, &idx)?) } else { None };
    if let Some(pats) = &patterns {
        for k in 0..5 {
            out[k].fill(0.0);
            written[k].fill(true);
            let cols = if k < 3 { n } else { nu };
            for &(i, j) in &pats[k] {
                if i >= n || j >= cols {
                    return Err(format!("{} holds ({i}, {j}), outside a {n}×{cols} matrix", PATTERNS[k]));
                }
                written[k][i * cols + j] = false;
            }
        }
    }
    for block in parts(&file, f)? {
        let mut env: HashMap<String, f64> = HashMap::new();
        for stmt in &block.stmts {
            match stmt {
                Stmt::Local(local) => bind(local, &file, &mut env, param)?,
                Stmt::Expr(Expr::Assign(a), Some(_)) if !sparse && is_zero_fill(a) => {
                    zeros_are_zeros(&file)?;
                    out.iter_mut().for_each(|m| m.fill(0.0));
                    written.iter_mut().for_each(|w| w.fill(true));
                }
                Stmt::Expr(Expr::Assign(a), Some(_)) if sparse && field_of(&a.left).is_some() => {
                    // `out.<field> = [e0, e1, …];`: the whole array of one matrix's slots.
                    if env.contains_key("out") {
                        return Err("`out` is shadowed by a local binding".into());
                    }
                    let which = field_of(&a.left).expect("guarded");
                    let Expr::Array(arr) = &*a.right else {
                        return Err(format!("out.{} is assigned {}, not an array literal", FIELDS[which], quote(&a.right)));
                    };
                    let pats = patterns.as_ref().expect("sparse");
                    if arr.elems.len() != pats[which].len() {
                        return Err(format!("out.{} = [{} elements] for {} slots", FIELDS[which], arr.elems.len(), pats[which].len()));
                    }
                    let cols = if which < 3 { n } else { nu };
                    for (&(i, j), el) in pats[which].iter().zip(&arr.elems) {
                        if written[which][i * cols + j] {
                            return Err(format!("out.{}[{i}][{j}] written twice", FIELDS[which]));
                        }
                        out[which][i * cols + j] = eval(el, &env, param)?;
                        written[which][i * cols + j] = true;
                    }
                }
                Stmt::Expr(Expr::Assign(a), Some(_)) => {
                    if env.contains_key("out") {
                        return Err("`out` is shadowed by a local binding".into());
                    }
                    let (which, i, j) = match &patterns {
                        None => dense_target(&a.left, &idx)?,
                        Some(pats) => {
                            let (which, slot) = slot_target(&a.left)?;
                            let &(i, j) =
                                pats[which].get(slot).ok_or_else(|| format!("write to slot {slot} beyond {}", PATTERNS[which]))?;
                            if written[which][i * if which < 3 { n } else { nu } + j] {
                                return Err(format!("slot {slot} of `{}` written twice", FIELDS[which]));
                            }
                            (which, i, j)
                        }
                    };
                    let cols = if which < 3 { n } else { nu };
                    if i >= n || j >= cols {
                        return Err(format!("write out of bounds: out.{}[{i}][{j}] of a {n}×{cols} matrix", FIELDS[which]));
                    }
                    out[which][i * cols + j] = eval(&a.right, &env, param)?;
                    written[which][i * cols + j] = true;
                }
                other => return Err(format!("unsupported statement in {}: {}", f.sig.ident, quote(other))),
            }
        }
    }
    for (k, w) in written.iter().enumerate() {
        if let Some(e) = w.iter().position(|w| !w) {
            let cols = if k < 3 { n } else { nu };
            return Err(format!("{} never writes out.{}[{}][{}]", f.sig.ident, FIELDS[k], e / cols, e % cols));
        }
    }
    Ok(Assembled { coords, inputs, params, matrices: out })
}

/// A `let`: a plain binding (Rust's shadowing: a later `let` of the same name wins from
/// there on) or `let Params { .. } = *p;`.
fn bind(local: &syn::Local, file: &syn::File, env: &mut HashMap<String, f64>, param: &dyn Fn(&str) -> Option<f64>) -> Result<(), String> {
    if matches!(local.pat, Pat::Struct(_)) {
        return destructure(local, file, env, param);
    }
    let Pat::Ident(pi) = &local.pat else { return Err(format!("unsupported pattern in `let`: {}", quote(&local.pat))) };
    if pi.by_ref.is_some() || pi.mutability.is_some() || pi.subpat.is_some() {
        return Err(format!("unsupported binding `{}`", pi.ident));
    }
    let init = local.init.as_ref().ok_or_else(|| format!("`let {}` without a value", pi.ident))?;
    if init.diverge.is_some() {
        return Err("`let … else` in the kernel".into());
    }
    let v = eval(&init.expr, env, param)?;
    env.insert(pi.ident.to_string(), v);
    Ok(())
}

/// Runs the kernel text's derivative for every parameter index and returns the
/// derivative matrices it writes, one set per parameter, dense and row-major like
/// [`Assembled::matrices`]. The function holding the arms (`assemble_derivative` of the
/// dense layout, writing `out.<matrix>[coord::a][coord::b]`, or `assemble_derivative_values`
/// of the sparse one, writing `out.<matrix>[slot]`) must be exactly: a zero fill, then
/// `match param { <int> => { lets and writes } …, _ => return param < NP, }`, then `true`;
/// each arm's integer below the file's parameter count and used once, each entry written
/// at most once (the others keep the fill's zero). Anything else is an error.
pub fn derivatives(text: &str, param: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<Vec<[Vec<f64>; 5]>, String> {
    std::thread::scope(|s| s.spawn(|| derivatives_here(text, param)).join()).unwrap_or_else(|_| Err("the interpreter panicked".into()))
}

fn derivatives_here(text: &str, param: &dyn Fn(&str) -> Option<f64>) -> Result<Vec<[Vec<f64>; 5]>, String> {
    let file = parse_kernel(text)?;
    let (n, nu, np) = (string_array(&file, "COORDS")?.len(), string_array(&file, "INPUTS")?.len(), string_array(&file, "PARAMS")?.len());
    let idx = Indices::of(&file)?;
    let pats = patterns(&file, &idx)?;
    let holds_arms = |f: &syn::ItemFn| matches!(f.block.stmts.get(1), Some(Stmt::Expr(Expr::Match(_), _)));
    let dense = function(&file, "assemble_derivative")?;
    let (f, sparse) = if holds_arms(dense) { (dense, false) } else { (function(&file, "assemble_derivative_values")?, true) };
    let [Stmt::Expr(Expr::Assign(fill), Some(_)), Stmt::Expr(Expr::Match(m), _), Stmt::Expr(Expr::Lit(t), None)] = f.block.stmts.as_slice()
    else {
        return Err(format!("{} is not fill, match, `true`: {}", f.sig.ident, quote(&f.block)));
    };
    let want_fill = if sparse { "* out = Values :: zeros ()" } else { "* out = Matrices :: zeros ()" };
    if quote(fill) != want_fill || quote(&m.expr) != "param" || quote(t) != "true" {
        return Err(format!("unexpected {}: {}", f.sig.ident, quote(&f.block)));
    }
    if !sparse {
        zeros_are_zeros(&file)?;
    }
    let sizes = [n * n, n * n, n * n, n * nu, n * nu];
    let mut all: Vec<[Vec<f64>; 5]> = (0..np).map(|_| sizes.map(|s| vec![0.0; s])).collect();
    let mut seen = vec![false; np];
    let (last, arms) = m.arms.split_last().ok_or("an empty match")?;
    if quote(last) != "_ => return param < NP ," && quote(last) != "_ => return param < NP" {
        return Err(format!("the last arm is `{}`, not `_ => return param < NP`", quote(last)));
    }
    for arm in arms {
        let Pat::Lit(l) = &arm.pat else { return Err(format!("arm pattern {}", quote(&arm.pat))) };
        let k = match &l.lit {
            Lit::Int(i) if i.suffix().is_empty() => i.base10_parse::<usize>().map_err(|e| e.to_string())?,
            _ => return Err(format!("arm pattern {}", quote(l))),
        };
        if k >= np || std::mem::replace(&mut seen[k], true) {
            return Err(format!("arm {k} of {np} parameters, or twice"));
        }
        let out = &mut all[k];
        let mut written: [Vec<bool>; 5] = sizes.map(|s| vec![false; s]);
        let Expr::Block(b) = &*arm.body else { return Err(format!("arm {k} is not a block")) };
        let mut env = HashMap::new();
        for stmt in &b.block.stmts {
            match stmt {
                Stmt::Local(local) => bind(local, &file, &mut env, param)?,
                Stmt::Expr(Expr::Assign(a), Some(_)) => {
                    let (which, i, j) = if sparse {
                        let (which, slot) = slot_target(&a.left)?;
                        let &(i, j) = pats[which].get(slot).ok_or_else(|| format!("write to slot {slot} beyond {}", PATTERNS[which]))?;
                        (which, i, j)
                    } else {
                        dense_target(&a.left, &idx)?
                    };
                    let cols = if which < 3 { n } else { nu };
                    if i >= n || j >= cols || std::mem::replace(&mut written[which][i * cols + j], true) {
                        return Err(format!("arm {k} writes out.{}[{i}][{j}] twice or out of bounds", FIELDS[which]));
                    }
                    out[which][i * cols + j] = eval(&a.right, &env, param)?;
                }
                other => return Err(format!("unsupported statement in arm {k}: {}", quote(other))),
            }
        }
    }
    Ok(all)
}

/// Runs `assemble_load(p, out)` of the kernel text: `*out = [0.0; N];`, lets, and
/// writes `out[coord::x] = …;`, each coordinate at most once; anything else is an error.
pub fn load(text: &str, param: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<Vec<f64>, String> {
    std::thread::scope(|s| s.spawn(|| load_here(text, param)).join()).unwrap_or_else(|_| Err("the interpreter panicked".into()))
}

fn load_here(text: &str, param: &dyn Fn(&str) -> Option<f64>) -> Result<Vec<f64>, String> {
    let file = parse_kernel(text)?;
    let n = string_array(&file, "COORDS")?.len();
    let idx = Indices::of(&file)?;
    let f = function(&file, "assemble_load")?;
    let Some((first, rest)) = f.block.stmts.split_first() else { return Err("an empty assemble_load".into()) };
    if quote(first) != "* out = [0.0 ; N] ;" {
        return Err(format!("assemble_load does not start with the zero fill: {}", quote(first)));
    }
    let mut out = vec![0.0; n];
    let mut written = vec![false; n];
    let mut env = HashMap::new();
    for stmt in rest {
        match stmt {
            Stmt::Local(local) => bind(local, &file, &mut env, param)?,
            Stmt::Expr(Expr::Assign(a), Some(_)) => {
                let bad = || format!("unsupported target {}", quote(&a.left));
                let Expr::Index(ix) = &*a.left else { return Err(bad()) };
                if quote(&ix.expr) != "out" {
                    return Err(bad());
                }
                let i = idx.resolve(&ix.index, "coord").ok_or_else(bad)?;
                if i >= n || std::mem::replace(&mut written[i], true) {
                    return Err(format!("out[{i}] written twice or out of bounds"));
                }
                out[i] = eval(&a.right, &env, param)?;
            }
            other => return Err(format!("unsupported statement in assemble_load: {}", quote(other))),
        }
    }
    Ok(out)
}

/// Runs `assemble_outputs(p, cq, cv, d)` of the kernel text: the three zero fills, lets,
/// and writes `cq[output::y][coord::x] = …;` (and `cv`, `d[output::y][input::u]`), each
/// entry at most once; returns C_q, C_v (NY×N) and D (NY×NU) row-major.
/// Runs `assemble_outputs`: C_q, C_v, C_a (NY×N) and D (NY×NU), row-major.
pub fn outputs(text: &str, param: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<[Vec<f64>; 4], String> {
    std::thread::scope(|s| s.spawn(|| outputs_here(text, param)).join()).unwrap_or_else(|_| Err("the interpreter panicked".into()))
}

fn outputs_here(text: &str, param: &dyn Fn(&str) -> Option<f64>) -> Result<[Vec<f64>; 4], String> {
    let file = parse_kernel(text)?;
    let (n, nu, ny) = (string_array(&file, "COORDS")?.len(), string_array(&file, "INPUTS")?.len(), string_array(&file, "OUTPUTS")?.len());
    let idx = Indices::of(&file)?;
    let mut rows: HashMap<String, usize> = HashMap::new();
    for item in &file.items {
        let Item::Mod(m) = item else { continue };
        if m.ident != "output" {
            continue;
        }
        for it in m.content.iter().flat_map(|(_, items)| items) {
            let Item::Const(c) = it else { return Err(format!("`mod output` holds {}", quote(it))) };
            rows.insert(c.ident.to_string(), literal_index(&c.expr).ok_or("an output index is not a literal")?);
        }
    }
    let f = function(&file, "assemble_outputs")?;
    let fills = ["* cq = [[0.0 ; N] ; NY] ;", "* cv = [[0.0 ; N] ; NY] ;", "* ca = [[0.0 ; N] ; NY] ;", "* d = [[0.0 ; NU] ; NY] ;"];
    if f.block.stmts.len() < 4 || f.block.stmts[..4].iter().map(quote).collect::<Vec<_>>() != fills {
        return Err(format!("assemble_outputs does not start with its four zero fills: {}", quote(&f.block)));
    }
    let mut out = [vec![0.0; ny * n], vec![0.0; ny * n], vec![0.0; ny * n], vec![0.0; ny * nu]];
    let mut written = [vec![false; ny * n], vec![false; ny * n], vec![false; ny * n], vec![false; ny * nu]];
    let mut env = HashMap::new();
    for stmt in &f.block.stmts[4..] {
        match stmt {
            Stmt::Local(local) => bind(local, &file, &mut env, param)?,
            Stmt::Expr(Expr::Assign(a), Some(_)) => {
                let bad = || format!("unsupported target {}", quote(&a.left));
                let Expr::Index(outer) = &*a.left else { return Err(bad()) };
                let Expr::Index(inner) = &*outer.expr else { return Err(bad()) };
                let which = ["cq", "cv", "ca", "d"].iter().position(|m| quote(&inner.expr) == *m).ok_or_else(bad)?;
                let row_path = quote(&inner.index);
                let row = row_path.strip_prefix("output :: ").and_then(|r| rows.get(r)).copied().ok_or_else(bad)?;
                let (module, cols) = if which < 3 { ("coord", n) } else { ("input", nu) };
                let col = idx.resolve(&outer.index, module).ok_or_else(bad)?;
                if row >= ny || col >= cols || std::mem::replace(&mut written[which][row * cols + col], true) {
                    return Err(format!("{} written twice or out of bounds", quote(&a.left)));
                }
                out[which][row * cols + col] = eval(&a.right, &env, param)?;
            }
            other => return Err(format!("unsupported statement in assemble_outputs: {}", quote(other))),
        }
    }
    Ok(out)
}

/// Friction elements as the kernel gives them: labels, magnitudes, ∂Δ/∂q (NF×N) and
/// ∂Δ/∂u (NF×NU), row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Frictions {
    /// `FRICTIONS`.
    pub labels: Vec<String>,
    /// F of each element.
    pub f: Vec<f64>,
    /// ∂Δ/∂q.
    pub dq: Vec<f64>,
    /// ∂Δ/∂u.
    pub du: Vec<f64>,
}

/// Runs `assemble_friction(p, f, dq, du)` of the kernel text: its three zero fills, lets,
/// and writes `f[k] = …;`, `dq[k][coord::x] = …;`, `du[k][input::u] = …;`, each at most once.
pub fn friction(text: &str, param: &(dyn Fn(&str) -> Option<f64> + Sync)) -> Result<Frictions, String> {
    std::thread::scope(|s| s.spawn(|| friction_here(text, param)).join()).unwrap_or_else(|_| Err("the interpreter panicked".into()))
}

fn friction_here(text: &str, param: &dyn Fn(&str) -> Option<f64>) -> Result<Frictions, String> {
    let file = parse_kernel(text)?;
    let (n, nu) = (string_array(&file, "COORDS")?.len(), string_array(&file, "INPUTS")?.len());
    let labels = string_array(&file, "FRICTIONS")?;
    let nf = labels.len();
    let idx = Indices::of(&file)?;
    let f = function(&file, "assemble_friction")?;
    let fills = ["* f = [0.0 ; NF] ;", "* dq = [[0.0 ; N] ; NF] ;", "* du = [[0.0 ; NU] ; NF] ;"];
    if f.block.stmts.len() < 3 || f.block.stmts[..3].iter().map(quote).collect::<Vec<_>>() != fills {
        return Err(format!("assemble_friction does not start with its three zero fills: {}", quote(&f.block)));
    }
    let mut out = [vec![0.0; nf], vec![0.0; nf * n], vec![0.0; nf * nu]];
    let mut written = [vec![false; nf], vec![false; nf * n], vec![false; nf * nu]];
    let mut env = HashMap::new();
    for stmt in &f.block.stmts[3..] {
        match stmt {
            Stmt::Local(local) => bind(local, &file, &mut env, param)?,
            Stmt::Expr(Expr::Assign(a), Some(_)) => {
                let bad = || format!("unsupported target {}", quote(&a.left));
                let Expr::Index(outer) = &*a.left else { return Err(bad()) };
                let (which, at) = if quote(&outer.expr) == "f" {
                    (0, literal_index(&outer.index).filter(|k| *k < nf).ok_or_else(bad)?)
                } else {
                    let Expr::Index(inner) = &*outer.expr else { return Err(bad()) };
                    let which = ["dq", "du"].iter().position(|m| quote(&inner.expr) == *m).ok_or_else(bad)? + 1;
                    let row = literal_index(&inner.index).filter(|k| *k < nf).ok_or_else(bad)?;
                    let (module, cols) = if which == 1 { ("coord", n) } else { ("input", nu) };
                    let col = idx.resolve(&outer.index, module).filter(|c| *c < cols).ok_or_else(bad)?;
                    (which, row * cols + col)
                };
                if std::mem::replace(&mut written[which][at], true) {
                    return Err(format!("{} written twice", quote(&a.left)));
                }
                out[which][at] = eval(&a.right, &env, param)?;
            }
            other => return Err(format!("unsupported statement in assemble_friction: {}", quote(other))),
        }
    }
    let [f, dq, du] = out;
    Ok(Frictions { labels, f, dq, du })
}

/// Names of the pattern constants, in the order of [`FIELDS`].
const PATTERNS: [&str; 5] = ["M_PATTERN", "C_PATTERN", "K_PATTERN", "B0_PATTERN", "B1_PATTERN"];

/// The kernel parsed, with its `mod __math` (if any) checked to be model_spec's `math.rs`
/// token for token: the interpreter evaluates `__math::f(x)` by calling that code.
fn parse_kernel(text: &str) -> Result<syn::File, String> {
    let file = syn::parse_file(text).map_err(|e| format!("the kernel does not parse as Rust: {e}"))?;
    for item in &file.items {
        if let Item::Mod(m) = item
            && m.ident == "__math"
        {
            let ours = syn::parse_file(model_spec::MATH_SOURCE).map_err(|e| e.to_string())?;
            let body = m.content.as_ref().map(|(_, items)| items.iter().map(quote).collect::<Vec<_>>()).unwrap_or_default();
            let expected: Vec<String> = ours.items.iter().map(quote).collect();
            if body != expected {
                return Err("the kernel's `mod __math` is not model_spec's math.rs".into());
            }
        }
    }
    Ok(file)
}

/// `__math::f(x)` for the kernel's own `sqrt`, `sin` and `cos`.
fn math_call(c: &syn::ExprCall, x: f64) -> Result<f64, String> {
    let Expr::Path(p) = &*c.func else { return Err(format!("unsupported call {}", quote(c))) };
    let segs: Vec<String> = p.path.segments.iter().map(|s| s.ident.to_string()).collect();
    match segs.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["__math", "sqrt"] => Ok(model_spec::math::sqrt(x)),
        ["__math", "sin"] => Ok(model_spec::math::sin(x)),
        ["__math", "cos"] => Ok(model_spec::math::cos(x)),
        _ => Err(format!("unsupported call {}", quote(c))),
    }
}

/// The blocks `f` runs: its own, or, where its body is only calls `assemble_values_part_K(p,
/// out);` (a long function split by codegen), each part's block in order (each with its
/// own locals: the parts share no temporary).
fn parts<'f>(file: &'f syn::File, f: &'f syn::ItemFn) -> Result<Vec<&'f syn::Block>, String> {
    let call = |s: &Stmt| -> Option<String> {
        let Stmt::Expr(Expr::Call(c), Some(_)) = s else { return None };
        let Expr::Path(callee) = &*c.func else { return None };
        let name = callee.path.get_ident()?.to_string();
        let args: Vec<String> = c.args.iter().map(quote).collect();
        (name.starts_with("assemble_values_part_") && args == ["p", "out"]).then_some(name)
    };
    let names: Vec<Option<String>> = f.block.stmts.iter().map(call).collect();
    if names.is_empty() || names.iter().any(Option::is_none) {
        if names.iter().any(Option::is_some) {
            return Err(format!("{} mixes calls of its parts with other statements", f.sig.ident));
        }
        return Ok(vec![&f.block]);
    }
    names.into_iter().flatten().map(|n| function(file, &n).map(|g| &*g.block)).collect()
}

fn function<'f>(file: &'f syn::File, name: &str) -> Result<&'f syn::ItemFn, String> {
    file.items
        .iter()
        .find_map(|i| match i {
            Item::Fn(f) if f.sig.ident == name => Some(f),
            _ => None,
        })
        .ok_or_else(|| format!("no `fn {name}`"))
}

/// The index constants of `mod coord` and `mod input` (`pub const z_f: usize = 10;`).
#[derive(Debug, Default)]
struct Indices {
    coord: HashMap<String, usize>,
    input: HashMap<String, usize>,
}

impl Indices {
    fn of(file: &syn::File) -> Result<Indices, String> {
        let mut idx = Indices::default();
        for item in &file.items {
            let Item::Mod(m) = item else { continue };
            let map = match m.ident.to_string().as_str() {
                "coord" => &mut idx.coord,
                "input" => &mut idx.input,
                _ => continue,
            };
            for it in m.content.iter().flat_map(|(_, items)| items) {
                let Item::Const(c) = it else { return Err(format!("`mod {}` holds {}", m.ident, quote(it))) };
                let v = literal_index(&c.expr).ok_or_else(|| format!("`{}::{}` is not an integer literal", m.ident, c.ident))?;
                map.insert(c.ident.to_string(), v);
            }
        }
        Ok(idx)
    }

    /// A literal, or `module::name` of the module the position needs.
    fn resolve(&self, e: &Expr, module: &str) -> Option<usize> {
        if let Some(v) = literal_index(e) {
            return Some(v);
        }
        let Expr::Path(p) = e else { return None };
        let segs: Vec<String> = p.path.segments.iter().map(|s| s.ident.to_string()).collect();
        match segs.as_slice() {
            [m, name] if m == module && p.path.leading_colon.is_none() => {
                (if module == "coord" { &self.coord } else { &self.input }).get(name).copied()
            }
            _ => None,
        }
    }
}

/// `pub const K_PATTERN: [(usize, usize); _] = [(coord::a, coord::b), …];` for each matrix.
fn patterns(file: &syn::File, idx: &Indices) -> Result<[Vec<(usize, usize)>; 5], String> {
    let one = |k: usize| -> Result<Vec<(usize, usize)>, String> {
        let name = PATTERNS[k];
        let a = const_array(file, name)?;
        let col_mod = if k < 3 { "coord" } else { "input" };
        a.elems
            .iter()
            .map(|e| match e {
                Expr::Tuple(t) if t.elems.len() == 2 => {
                    let i = idx.resolve(&t.elems[0], "coord");
                    let j = idx.resolve(&t.elems[1], col_mod);
                    i.zip(j).ok_or_else(|| format!("`{name}` holds {}", quote(t)))
                }
                other => Err(format!("`{name}` holds {}", quote(other))),
            })
            .collect()
    };
    Ok([one(0)?, one(1)?, one(2)?, one(3)?, one(4)?])
}

/// The tokens of a syntax node, for messages.
fn quote(t: &impl quote::ToTokens) -> String {
    t.to_token_stream().to_string()
}

/// `let Params { a, b, .. } = *p;`: binds each field to a local of its name, as Rust
/// does, except that a name which is a constant, unit struct or enum variant in scope
/// makes Rust read the field pattern as a constant pattern, not a binding: an error.
fn destructure(
    local: &syn::Local,
    file: &syn::File,
    env: &mut HashMap<String, f64>,
    param: &dyn Fn(&str) -> Option<f64>,
) -> Result<(), String> {
    let Pat::Struct(ps) = &local.pat else { return Err("not a struct pattern".into()) };
    let init = local.init.as_ref().ok_or("destructuring without a value")?;
    if quote(&init.expr) != "* p" || !ps.path.is_ident("Params") {
        return Err(format!("unsupported destructuring {}", quote(local)));
    }
    let in_scope = |n: &str| {
        ["None", "Some", "Ok", "Err"].contains(&n)
            || file.items.iter().any(|i| match i {
                Item::Const(c) => c.ident == n,
                Item::Static(s) => s.ident == n,
                Item::Struct(s) => s.ident == n && matches!(s.fields, syn::Fields::Unit),
                _ => false,
            })
    };
    for f in &ps.fields {
        let syn::Member::Named(name) = &f.member else { return Err("tuple field in a pattern".into()) };
        let Pat::Ident(pi) = &*f.pat else { return Err(format!("unsupported field pattern {}", quote(f))) };
        let (field, local) = (name.to_string(), pi.ident.to_string());
        if in_scope(&local) {
            return Err(format!("`{local}` in `let Params {{ .. }}` is a constant pattern in Rust, not a binding"));
        }
        env.insert(local, param(&field).ok_or_else(|| format!("`{field}` is not a parameter"))?);
    }
    Ok(())
}

/// The array literal of the file's `const name`.
fn const_array<'f>(file: &'f syn::File, name: &str) -> Result<&'f syn::ExprArray, String> {
    let c = file
        .items
        .iter()
        .find_map(|i| match i {
            Item::Const(c) if c.ident == name => Some(c),
            _ => None,
        })
        .ok_or_else(|| format!("no `const {name}`"))?;
    match &*c.expr {
        Expr::Array(a) => Ok(a),
        _ => Err(format!("`{name}` is not an array literal")),
    }
}

/// `pub const NAME: [&str; _] = ["a", "b"];`
fn string_array(file: &syn::File, name: &str) -> Result<Vec<String>, String> {
    const_array(file, name)?
        .elems
        .iter()
        .map(|e| match e {
            Expr::Lit(l) => match &l.lit {
                Lit::Str(s) => Ok(s.value()),
                _ => Err(format!("`{name}` holds a non-string")),
            },
            _ => Err(format!("`{name}` holds a non-literal")),
        })
        .collect()
}

/// `*out = Matrices::zeros();`
fn is_zero_fill(a: &syn::ExprAssign) -> bool {
    quote(&a.left) == "* out" && quote(&a.right) == "Matrices :: zeros ()"
}

/// The file's `Matrices::zeros` builds every field as `[[0.0; _]; _]`, so a zero fill
/// through it is what the interpreter assumes.
fn zeros_are_zeros(file: &syn::File) -> Result<(), String> {
    let zeros = file
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Impl(imp) if imp.trait_.is_none() && quote(&imp.self_ty) == "Matrices" => Some(imp),
            _ => None,
        })
        .flat_map(|imp| &imp.items)
        .find_map(|i| match i {
            syn::ImplItem::Fn(f) if f.sig.ident == "zeros" => Some(f),
            _ => None,
        })
        .ok_or("`Matrices::zeros` is not defined in the file")?;
    let [Stmt::Expr(Expr::Struct(st), None)] = zeros.block.stmts.as_slice() else {
        return Err("`Matrices::zeros` is not a single struct expression".into());
    };
    let mut fields: Vec<String> = st.fields.iter().map(|f| quote(&f.member)).collect();
    fields.sort();
    let mut want: Vec<String> = FIELDS.iter().map(|f| f.to_string()).collect();
    want.sort();
    let all_zero = st.fields.iter().all(|f| match &f.expr {
        Expr::Repeat(outer) => match &*outer.expr {
            Expr::Repeat(inner) => quote(&inner.expr) == "0.0",
            _ => false,
        },
        _ => false,
    });
    if fields != want || st.rest.is_some() || !all_zero {
        return Err(format!("`Matrices::zeros` is not all zeros: {}", quote(st)));
    }
    Ok(())
}

/// `out.<field>[i][j]`, the row a coordinate, the column a coordinate (M, C, K) or an input (B0, B1).
fn dense_target(e: &Expr, idx: &Indices) -> Result<(usize, usize, usize), String> {
    let bad = || format!("unsupported assignment target {}", quote(e));
    let Expr::Index(outer) = e else { return Err(bad()) };
    let Expr::Index(inner) = &*outer.expr else { return Err(bad()) };
    let which = field_of(&inner.expr).ok_or_else(bad)?;
    let col_mod = if which < 3 { "coord" } else { "input" };
    Ok((which, idx.resolve(&inner.index, "coord").ok_or_else(bad)?, idx.resolve(&outer.index, col_mod).ok_or_else(bad)?))
}

/// `out.<field>[slot]` of the sparse layout.
fn slot_target(e: &Expr) -> Result<(usize, usize), String> {
    let bad = || format!("unsupported assignment target {}", quote(e));
    let Expr::Index(ix) = e else { return Err(bad()) };
    Ok((field_of(&ix.expr).ok_or_else(bad)?, literal_index(&ix.index).ok_or_else(bad)?))
}

/// `out.<field>` as an index into [`FIELDS`].
fn field_of(e: &Expr) -> Option<usize> {
    let Expr::Field(f) = e else { return None };
    let Expr::Path(base) = &*f.base else { return None };
    let syn::Member::Named(field) = &f.member else { return None };
    if !base.path.is_ident("out") {
        return None;
    }
    FIELDS.iter().position(|x| field == x)
}

fn literal_index(e: &Expr) -> Option<usize> {
    match e {
        Expr::Lit(l) => match &l.lit {
            Lit::Int(i) if i.suffix().is_empty() => i.base10_parse().ok(),
            _ => None,
        },
        _ => None,
    }
}

fn eval(e: &Expr, env: &HashMap<String, f64>, param: &dyn Fn(&str) -> Option<f64>) -> Result<f64, String> {
    Ok(match e {
        Expr::Lit(l) => match &l.lit {
            Lit::Float(f) if f.suffix().is_empty() || f.suffix() == "f64" => f.base10_parse::<f64>().map_err(|e| e.to_string())?,
            Lit::Int(i) if i.suffix().is_empty() || i.suffix() == "f64" => i.base10_parse::<f64>().map_err(|e| e.to_string())?,
            other => return Err(format!("unsupported literal {}", quote(other))),
        },
        Expr::Path(p) => {
            let id = p.path.get_ident().ok_or_else(|| format!("unsupported path {}", quote(p)))?.to_string();
            *env.get(&id).ok_or_else(|| format!("`{id}` is read before any `let` binds it"))?
        }
        Expr::Field(f) => {
            let Expr::Path(base) = &*f.base else { return Err(format!("unsupported field read {}", quote(f))) };
            let syn::Member::Named(name) = &f.member else { return Err(format!("unsupported field read {}", quote(f))) };
            if !base.path.is_ident("p") {
                return Err(format!("field read from `{}`, not the parameters `p`", quote(base)));
            }
            if env.contains_key("p") {
                return Err("`p` is shadowed by a local binding".into());
            }
            let name = name.to_string();
            param(&name).ok_or_else(|| format!("`p.{name}` is not a parameter"))?
        }
        Expr::Unary(u) if matches!(u.op, UnOp::Neg(_)) => -eval(&u.expr, env, param)?,
        Expr::Paren(p) => eval(&p.expr, env, param)?,
        Expr::Group(g) => eval(&g.expr, env, param)?,
        Expr::Binary(b) => {
            let (l, r) = (eval(&b.left, env, param)?, eval(&b.right, env, param)?);
            match b.op {
                BinOp::Add(_) => l + r,
                BinOp::Sub(_) => l - r,
                BinOp::Mul(_) => l * r,
                BinOp::Div(_) => l / r,
                _ => return Err(format!("unsupported operator in {}", quote(b))),
            }
        }
        Expr::Call(c) if c.args.len() == 1 => math_call(c, eval(&c.args[0], env, param)?)?,
        other => return Err(format!("unsupported expression {}", quote(other))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str =
        "pub const COORDS: [&str; N] = [\"x\", \"y\"]; pub const INPUTS: [&str; NU] = []; pub const PARAMS: [&str; NP] = [\"a\", \"b\"];";

    fn run(body: &str) -> Result<Assembled, String> {
        run_with("", body)
    }

    /// `assemble` with `body`, after the file's other `items`.
    fn run_with(items: &str, body: &str) -> Result<Assembled, String> {
        let text = format!("{HEAD} {items} pub fn assemble(p: &Params, out: &mut Matrices) {{ {body} }}");
        assemble(&text, &|n| match n {
            "a" => Some(2.0),
            "b" => Some(3.0),
            _ => None,
        })
    }

    fn all_written(extra: &str) -> String {
        let mut s = String::from(extra);
        for f in ["m", "c", "k"] {
            for i in 0..2 {
                for j in 0..2 {
                    if !extra.contains(&format!("out.{f}[{i}][{j}] =")) {
                        s.push_str(&format!("out.{f}[{i}][{j}] = 0.0;"));
                    }
                }
            }
        }
        s
    }

    #[test]
    fn precedence_and_shadowing_are_rusts() {
        let r = run(&all_written("let t = p.a; let t = t * 2.0; out.m[0][0] = -(p.a + p.b); out.m[0][1] = -p.a + p.b; out.m[1][0] = t - p.b * 2.0; out.m[1][1] = p.a - p.b - p.a / p.b / 2.0;")).unwrap();
        assert_eq!(r.matrices[0], vec![-5.0, 1.0, -2.0, 2.0 - 3.0 - 2.0 / 3.0 / 2.0]);
        assert_eq!(r.coords, vec!["x", "y"]);
    }

    const ZEROS: &str = "impl Matrices { pub const fn zeros() -> Matrices { Matrices { m: [[0.0; N]; N], c: [[0.0; N]; N], k: [[0.0; N]; N], b0: [[0.0; NU]; N], b1: [[0.0; NU]; N] } } }";

    #[test]
    fn a_zero_fill_writes_every_entry_once_zeros_is_checked() {
        let text = |zeros: &str, body: &str| format!("{HEAD} {zeros} pub fn assemble(p: &Params, out: &mut Matrices) {{ {body} }}");
        let param = |n: &str| (n == "a").then_some(2.0);
        let r = assemble(&text(ZEROS, "*out = Matrices::zeros(); out.k[1][0] = p.a;"), &param).unwrap();
        assert_eq!(r.matrices[2], vec![0.0, 0.0, 2.0, 0.0]);
        assert_eq!(r.matrices[0], vec![0.0; 4]);
        // A fill after a write wipes it, as in Rust.
        let r = assemble(&text(ZEROS, "out.k[1][0] = p.a; *out = Matrices::zeros();"), &param).unwrap();
        assert_eq!(r.matrices[2], vec![0.0; 4]);
        let ones = ZEROS.replacen("[[0.0; N]; N]", "[[1.0; N]; N]", 1);
        assert!(assemble(&text(&ones, "*out = Matrices::zeros();"), &param).unwrap_err().contains("not all zeros"));
        assert!(assemble(&text("", "*out = Matrices::zeros();"), &param).unwrap_err().contains("not defined"));
    }

    /// `__math::f` runs model_spec's functions, and only beside model_spec's own `mod __math`.
    #[test]
    fn math_calls_run_the_kernels_own_functions() {
        let math = |src: &str| format!("mod __math {{ {src} }}");
        let body = "out.m[0][0] = __math::sin(p.a); out.m[1][1] = __math::sqrt(p.a); out.m[0][1] = __math::cos(p.a);";
        let r = run_with(&math(model_spec::MATH_SOURCE), &all_written(body)).unwrap();
        let param = 2.0;
        assert_eq!(r.matrices[0][0].to_bits(), model_spec::math::sin(param).to_bits());
        assert_eq!(r.matrices[0][3].to_bits(), model_spec::math::sqrt(param).to_bits());
        assert_eq!(r.matrices[0][1].to_bits(), model_spec::math::cos(param).to_bits());
        let altered = model_spec::MATH_SOURCE.replacen("0.5 * (r + y / r)", "0.5 * (r + y / r) + 0.0", 1);
        assert_ne!(altered, model_spec::MATH_SOURCE);
        let err = run_with(&math(&altered), &all_written(body)).unwrap_err();
        assert!(err.contains("not model_spec's math.rs"), "{err}");
    }

    #[test]
    fn unknown_constructs_and_missing_writes_are_errors() {
        assert!(run(&all_written("out.m[0][0] = f(p.a);")).unwrap_err().contains("unsupported call"));
        assert!(run(&all_written("out.m[0][0] = __math::tan(p.a);")).unwrap_err().contains("unsupported call"));
        assert!(run(&all_written("out.m[0][0] = q.a;")).unwrap_err().contains("not the parameters"));
        assert!(run(&all_written("out.m[0][0] = p.z;")).unwrap_err().contains("not a parameter"));
        assert!(run(&all_written("out.m[0][0] = t;")).unwrap_err().contains("read before"));
        assert!(run(&all_written("out.m[2][0] = 1.0;")).unwrap_err().contains("out of bounds"));
        assert!(run("out.m[0][0] = 1.0;").unwrap_err().contains("never writes"));
        assert!(run(&all_written("if true { out.m[0][0] = 1.0; }")).unwrap_err().contains("unsupported statement"));
    }
}
