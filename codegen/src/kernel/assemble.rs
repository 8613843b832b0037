//! Stage 5: the assembly functions. One of them holds the model's expressions, chosen by
//! the [`Layout`]; the other is derived from it by a loop over the sparsity patterns.

use super::shape::{Layout, Mat};
use crate::plan::{Expr, Plan, Printer};
use crate::text::statement;
use model_spec::Compiled;
use std::collections::HashMap;
use std::fmt::Write;

/// Outputs of at most this many entries (512 bytes) are written entry by entry: there a
/// call to memset and a second pass cost more than the stores of the zeros (measured:
/// the 20-entry two-mass chain took 7.7 ns zero-filled, 2.9 ns written entry by entry).
const SMALL_OUTPUT: usize = 64;

/// The assembly functions' source and the arithmetic operations of one assembly.
pub(super) struct Assembly {
    pub text: String,
    pub ops: usize,
}

/// An entry written once (or, when it is a constant or a name, twice), or a symmetric
/// pair bound to a temporary and written to both places; (matrix, row, column).
enum Store {
    One(usize, usize, usize, Expr),
    Pair(usize, usize, usize, usize, Expr),
}

/// Does the dense `assemble` start with a zero fill (an output of more than [`SMALL_OUTPUT`]
/// entries), rather than write its zeros entry by entry?
fn zero_fills(mats: &[Mat<'_>; 5]) -> bool {
    mats.iter().map(|m| m.poly.rows() * m.poly.cols()).sum::<usize>() > SMALL_OUTPUT
}

pub(super) fn write(c: &Compiled, mats: &[Mat<'_>; 5], layout: Layout) -> Assembly {
    let zero_fill = zero_fills(mats);
    let sym = mats[..3].iter().all(|m| m.symmetric);
    let symmetric_note = format!("M, C and K are {}symmetric; each symmetric pair is computed once.", if sym { "" } else { "not all " });
    // `assemble_values` has its own expressions in every layout: through a dense scratch it
    // kept the scratch's zero fill (a 9 KB memset on the car) and a load and store per entry.
    let (text, ops) = match layout {
        Layout::Dense => {
            // Zeros are written only by a small dense output; elsewhere the fill does it.
            let (dense_body, ops) = body(c, mats, Layout::Dense, !zero_fill);
            let values = Parts { body: value_arrays(c, mats), functions: String::new() };
            (dense(&dense_body, &symmetric_note, zero_fill) + &values_function(&values, &symmetric_note, Layout::Dense), ops)
        }
        Layout::Sparse => {
            let (values_units, values_ops) = units(c, mats, Layout::Sparse, false);
            let values = in_parts(parts(values_units));
            (values_function(&values, &symmetric_note, Layout::Sparse) + "\n" + &scatter(), values_ops)
        }
    };
    Assembly { text, ops }
}

/// The statements of one assembly function writing into `layout`'s places (zeros too,
/// when `with_zeros`), and its arithmetic operations.
fn body(c: &Compiled, mats: &[Mat<'_>; 5], layout: Layout, with_zeros: bool) -> (String, usize) {
    let (units, ops) = units(c, mats, layout, with_zeros);
    (units.iter().map(|u| u.text.as_str()).collect(), ops)
}

/// The dense layout's `assemble_values` body: the shared `let`s, a `let` of its own for each
/// entry that is not a literal or a name (the plan's names, as `assemble` has them), then
/// each `Values` array as one literal, an element per line in pattern order with a comment
/// naming its entry: a new entry adds its lines and shifts no other (slot stores would
/// renumber every later slot of its matrix in the committed kernel's diff).
fn value_arrays(c: &Compiled, mats: &[Mat<'_>; 5]) -> String {
    let names = c.model.symbol_labels();
    let (mut plan, writes) = plan_writes(c, &names, mats, false);
    let mut own: Vec<(usize, Expr)> = Vec::new();
    let mut element: Vec<HashMap<(usize, usize), Element>> = (0..5).map(|_| HashMap::new()).collect();
    for w in writes {
        match w {
            Store::One(k, i, j, e) if matches!(e, Expr::Lit(_)) || e.is_name() => {
                element[k].insert((i, j), Element::Inline(e));
            }
            Store::One(k, i, j, e) => {
                let t = plan.name(&format!("__{}_{}_{}", mats[k].field, mats[k].rows[i], mats[k].cols[j]));
                own.push((t, e));
                element[k].insert((i, j), Element::Temp(t));
            }
            Store::Pair(k, i, j, t, e) => {
                own.push((t, e));
                element[k].insert((i, j), Element::Temp(t));
                element[k].insert((j, i), Element::Temp(t));
            }
        }
    }
    let temps = plan.temps().to_vec();
    let access = |s: u32| format!("p.{}", names[s as usize]);
    let pr = Printer { param: &access, temps: &temps };
    let mut body = String::new();
    for (k, e) in plan.lets().iter().chain(&own) {
        statement(&mut body, "    ", &format!("let {}", temps[*k]), e, &pr, None);
    }
    for (k, m) in mats.iter().enumerate() {
        if m.pattern.is_empty() {
            let _ = writeln!(body, "    out.{} = [];", m.field);
            continue;
        }
        let _ = writeln!(body, "    out.{} = [", m.field);
        for &(i, j) in &m.pattern {
            let text = match &element[k][&(i, j)] {
                Element::Inline(e) => e.text(&pr),
                Element::Temp(t) => temps[*t].clone(),
            };
            let _ =
                writeln!(body, "        {text}, // {}", crate::text::comment_text(&format!("{}[{}, {}]", m.label, m.rows[i], m.cols[j])));
        }
        let _ = writeln!(body, "    ];");
    }
    body
}

/// An element of a `Values` literal: an expression written in place, or a `let`'s name.
enum Element {
    Inline(Expr),
    Temp(usize),
}

/// One statement of an assembly function (a shared `let`, a write, or a symmetric pair's
/// `let` and its two writes), the temporary it defines and those it reads.
struct Unit {
    text: String,
    defines: Option<usize>,
    reads: Vec<usize>,
}

/// The temporaries `e` reads.
fn temps_in(e: &Expr, out: &mut Vec<usize>) {
    match e {
        Expr::Temp(k) => out.push(*k),
        Expr::Neg(a) | Expr::Call(_, a) => temps_in(a, out),
        Expr::Bin(_, a, b) => {
            temps_in(a, out);
            temps_in(b, out);
        }
        Expr::Lit(_) | Expr::Param(_) => {}
    }
}

/// The statements of [`body`], the shared `let`s first (in dependency order), and the operations.
fn units(c: &Compiled, mats: &[Mat<'_>; 5], layout: Layout, with_zeros: bool) -> (Vec<Unit>, usize) {
    let names = c.model.symbol_labels();
    let (plan, writes) = plan_writes(c, &names, mats, with_zeros);
    let temps = plan.temps().to_vec();
    let access = |s: u32| format!("p.{}", names[s as usize]);
    let pr = Printer { param: &access, temps: &temps };
    let target = Target::new(mats, layout);
    let reads = |e: &Expr| {
        let mut r = Vec::new();
        temps_in(e, &mut r);
        r
    };
    let mut units = Vec::new();
    let mut ops = 0;
    for (k, e) in plan.lets() {
        ops += e.ops();
        let mut text = String::new();
        statement(&mut text, "    ", &format!("let {}", temps[*k]), e, &pr, None);
        units.push(Unit { text, defines: Some(*k), reads: reads(e) });
    }
    for w in &writes {
        let mut text = String::new();
        match w {
            Store::One(m, i, j, e) => {
                ops += e.ops();
                let (lhs, note) = target.at(*m, *i, *j);
                statement(&mut text, "    ", &lhs, e, &pr, note.as_deref());
                units.push(Unit { text, defines: None, reads: reads(e) });
            }
            Store::Pair(m, i, j, k, e) => {
                ops += e.ops();
                let name = &temps[*k];
                statement(&mut text, "    ", &format!("let {name}"), e, &pr, None);
                for (a, b) in [(*i, *j), (*j, *i)] {
                    let (lhs, note) = target.at(*m, a, b);
                    let note = note.map(|n| format!(" // {n}")).unwrap_or_default();
                    let _ = writeln!(text, "    {lhs} = {name};{note}");
                }
                units.push(Unit { text, defines: None, reads: reads(e) });
            }
        }
    }
    (units, ops)
}

/// A function longer than this many statements is split into parts: rustc -O's time in
/// one function grows faster than its length (a 1,000-coordinate chain's 7,700-store
/// `assemble_values` took 48 of its kernel's 54 s; the rest of the kernel 6 s).
const PART_STATEMENTS: usize = 1_000;

/// `units` in parts of about [`PART_STATEMENTS`] that share no temporary: each shared
/// `let` moved to just before its first reader, and a part ended only where no temporary
/// of it is read later. One part (the statements as they were) when the function is
/// short or its temporaries are read throughout.
fn parts(units: Vec<Unit>) -> Vec<Vec<Unit>> {
    if units.len() <= PART_STATEMENTS {
        return vec![units];
    }
    let order = readers_first(units);
    let last_read: HashMap<usize, usize> = order.iter().enumerate().flat_map(|(i, u)| u.reads.iter().map(move |&t| (t, i))).collect();
    let (mut parts, mut here): (Vec<Vec<Unit>>, Vec<Unit>) = (Vec::new(), Vec::new());
    let mut live_until = 0;
    for (i, u) in order.into_iter().enumerate() {
        if let Some(t) = u.defines {
            live_until = live_until.max(last_read.get(&t).copied().unwrap_or(i));
        }
        here.push(u);
        if here.len() >= PART_STATEMENTS && live_until <= i {
            parts.push(std::mem::take(&mut here));
        }
    }
    parts.push(here);
    parts.retain(|p| !p.is_empty());
    parts
}

/// The statements with each `let` moved to just before the first statement that reads it
/// (its own reads placed before it in turn): the values are the same, computed later.
fn readers_first(units: Vec<Unit>) -> Vec<Unit> {
    let (lets, rest): (Vec<Unit>, Vec<Unit>) = units.into_iter().partition(|u| u.defines.is_some());
    let mut pending: HashMap<usize, Unit> = lets.into_iter().filter_map(|u| Some((u.defines?, u))).collect();
    let mut out = Vec::new();
    fn place(t: usize, pending: &mut HashMap<usize, Unit>, out: &mut Vec<Unit>) {
        if let Some(u) = pending.remove(&t) {
            for &r in &u.reads {
                place(r, pending, out);
            }
            out.push(u);
        }
    }
    for u in rest {
        for &t in &u.reads {
            place(t, &mut pending, &mut out);
        }
        out.push(u);
    }
    out
}

/// The shared `let`s and the writes, in the order of the entries (row-major; the upper
/// triangle of a symmetric matrix, whose pairs are written together).
fn plan_writes<'n>(c: &'n Compiled, names: &'n [String], mats: &[Mat<'_>; 5], with_zeros: bool) -> (Plan<'n>, Vec<Store>) {
    let upper = |m: &Mat<'_>, i: usize, j: usize| !m.symmetric || j >= i;
    // Zeros are constants, which the plan never shares: the non-zeros are all it needs to count.
    let all = mats.iter().flat_map(|m| m.poly.nonzero_entries().filter(|&((i, j), _)| upper(m, i, j)).map(|(_, p)| p));
    let mut plan = Plan::new(names, all).with_derived(c.model.params.len(), &c.model.derived);
    let mut writes = Vec::new();
    for (k, m) in mats.iter().enumerate() {
        let cells: Vec<(usize, usize)> =
            if with_zeros { (0..m.poly.rows()).flat_map(|i| (0..m.poly.cols()).map(move |j| (i, j))).collect() } else { m.pattern.clone() };
        for (i, j) in cells.into_iter().filter(|&(i, j)| upper(m, i, j)) {
            let wish = format!("__{}_{}_{}", m.field, m.rows[i], m.cols[j]);
            let e = plan.entry(m.poly.get(i, j), &wish);
            if !m.symmetric || i == j {
                writes.push(Store::One(k, i, j, e));
            } else if matches!(e, Expr::Lit(_)) || e.is_name() {
                // Constants and names cost nothing to write twice.
                writes.push(Store::One(k, i, j, e.clone()));
                writes.push(Store::One(k, j, i, e));
            } else {
                let t = plan.name(&wish);
                writes.push(Store::Pair(k, i, j, t, e));
            }
        }
    }
    (plan, writes)
}

/// How an entry is addressed: by its names in `Matrices`, or by its slot in `Values`.
pub(super) struct Target<'a> {
    mats: &'a [Mat<'a>; 5],
    slots: Option<Vec<HashMap<(usize, usize), usize>>>,
}

impl<'a> Target<'a> {
    pub(super) fn new(mats: &'a [Mat<'a>; 5], layout: Layout) -> Target<'a> {
        let slots = (layout == Layout::Sparse)
            .then(|| mats.iter().map(|m| m.pattern.iter().enumerate().map(|(s, &ij)| (ij, s)).collect()).collect());
        Target { mats, slots }
    }

    /// The place written, and a note naming the entry where the place does not.
    pub(super) fn at(&self, k: usize, i: usize, j: usize) -> (String, Option<String>) {
        let m = &self.mats[k];
        match &self.slots {
            None => (format!("out.{}[coord::{}][{}::{}]", m.field, m.rows[i], m.col_mod, m.cols[j]), None),
            Some(slots) => (format!("out.{}[{}]", m.field, slots[k][&(i, j)]), Some(format!("{}[{}, {}]", m.label, m.rows[i], m.cols[j]))),
        }
    }
}

fn dense(body: &str, symmetric_note: &str, zero_fill: bool) -> String {
    let how = if zero_fill { "one fill of zeros, then each non-zero entry once" } else { "each entry once" };
    let fill = if zero_fill { "    *out = Matrices::zeros();\n" } else { "" };
    format!(
        "/// Writes every entry of M, C, K, B0, B1 for `p`, without allocating: {how}.\n\
         /// {symmetric_note}\n\
         /// Call [`Params::validate`] first: `assemble` trusts its input.\n\
         #[allow(non_snake_case, clippy::all)]\n\
         pub fn assemble(p: &Params, out: &mut Matrices) {{\n{fill}{body}}}\n\n"
    )
}

/// A function body of `parts`: the statements themselves, or one call per part (each part
/// a function of its own, after the body's function, [`PART_FNS`]).
struct Parts {
    body: String,
    functions: String,
}

/// The name prefix of `assemble_values`' parts: no user name can be an item at the top
/// level of the kernel (user names are fields and index constants).
const PART_FNS: &str = "assemble_values_part_";

fn in_parts(parts: Vec<Vec<Unit>>) -> Parts {
    let text = |p: &[Unit]| p.iter().map(|u| u.text.as_str()).collect::<String>();
    if parts.len() == 1 {
        return Parts { body: text(&parts[0]), functions: String::new() };
    }
    let mut body = String::new();
    let mut functions = String::new();
    for (k, p) in parts.iter().enumerate() {
        let _ = writeln!(body, "    {PART_FNS}{k}(p, out);");
        let _ = write!(
            functions,
            "\n/// Part {k} of [`assemble_values`] ({} statements): split so that rustc's time stays\n\
             /// linear in the non-zeros; never inlined back into one long function.\n\
             #[inline(never)]\n\
             #[allow(non_snake_case, clippy::all)]\n\
             fn {PART_FNS}{k}(p: &Params, out: &mut Values) {{\n{}}}\n",
            p.len(),
            text(p)
        );
    }
    Parts { body, functions }
}

/// `assemble_values` around `values`, its doc saying what `layout` makes of it.
fn values_function(values: &Parts, symmetric_note: &str, layout: Layout) -> String {
    let body = &values.body;
    let touch = match layout {
        Layout::Sparse => "without touching N² memory",
        Layout::Dense => "with its own expressions (no dense scratch)",
    };
    format!(
        "/// Writes the non-zero entries of M, C, K, B0, B1 for `p` in pattern order, without\n\
         /// allocating and {touch}; each entry once.\n\
         /// {symmetric_note}\n\
         /// Call [`Params::validate`] first: `assemble_values` trusts its input.\n\
         #[allow(non_snake_case, clippy::all)]\n\
         pub fn assemble_values(p: &Params, out: &mut Values) {{\n{body}}}\n{}",
        values.functions
    )
}

/// The floor of the dense `assemble`, for benchmarks: its zero fill (when it has one) and
/// a store of a constant at every place it writes, in the same order, without the
/// arithmetic. What the kernel costs beyond it is its arithmetic and its loads.
pub(crate) fn store_floor(c: &Compiled) -> String {
    let mats = super::shape::matrices(c);
    let names = c.model.symbol_labels();
    let zero_fill = zero_fills(&mats);
    // The places and their order are `assemble`'s own: those of its writes.
    let (_, writes) = plan_writes(c, &names, &mats, !zero_fill);
    let target = Target::new(&mats, Layout::Dense);
    let mut out = String::from(
        "/// The zero fill and the stores of the dense `assemble`, of a constant.\n#[allow(clippy::all)]\npub fn store_floor(out: &mut Matrices) {\n",
    );
    if zero_fill {
        out.push_str("    *out = Matrices::zeros();\n");
    }
    for w in &writes {
        let places = match *w {
            Store::One(k, i, j, _) => vec![(k, i, j)],
            Store::Pair(k, i, j, _, _) => vec![(k, i, j), (k, j, i)],
        };
        for (k, i, j) in places {
            let _ = writeln!(out, "    {} = 1.0;", target.at(k, i, j).0);
        }
    }
    out.push_str("}\n");
    out
}

/// `assemble` of the sparse layout.
fn scatter() -> String {
    format!(
        "/// Writes every entry of M, C, K, B0, B1 for `p`, without allocating: zeros, then the\n\
         /// non-zero entries from [`assemble_values`] (a scratch [`Values`] on the stack). For a\n\
         /// model this large, prefer `assemble_values`. Call [`Params::validate`] first.\n\
         #[allow(clippy::all)]\n\
         pub fn assemble(p: &Params, out: &mut Matrices) {{\n    \
         let mut v = Values::zeros();\n    \
         assemble_values(p, &mut v);\n    \
         for row in out.m.iter_mut().chain(out.c.iter_mut()).chain(out.k.iter_mut()) {{\n        row.fill(0.0);\n    }}\n    \
         for row in out.b0.iter_mut().chain(out.b1.iter_mut()) {{\n        row.fill(0.0);\n    }}\n{}}}\n",
        super::shape::pattern_loops("out", "v", true)
    )
}
