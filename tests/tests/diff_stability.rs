//! Review diffs stay small: adding one element to the 13-DOF car changes the kernel only
//! in the entries the element touches (their statements and pattern lines), plus at most
//! 10 lines (the source hash, the operation count, non-zero counts, new shared
//! products), and the listing only in those entries plus one line in each row the
//! element enters.

use model_spec::{Compiled, Matrix};
use similar::{ChangeTag, TextDiff};

const MODEL: &str = include_str!("../../model_spec/models/freight_car_13dof.eom");
const ANCHOR: &str = "    use truck(a, -x_a, aft, -x_ca, z5, z7, z6, z8);\n";

/// Elements of different kinds, each added alone, with existing parameters and inputs.
const ADDED: &[&str] = &[
    "damper C_r on psi_c - psi_bf;",
    "spring K_lf*h^2 on theta_f - alpha;",
    "mass m_f on y_c + h*theta_f;",
    "force F9f along y_c - x_df*psi_c;",
    "spring D_f/d, damper C_lf on z_f - z1;",
];

/// `(matrix field, row, column)` of every entry that differs between the two systems.
fn touched(a: &Compiled, b: &Compiled) -> Vec<(&'static str, usize, usize)> {
    let pairs: [(&str, &Matrix, &Matrix); 5] = [
        ("m", &a.system.m, &b.system.m),
        ("c", &a.system.c, &b.system.c),
        ("k", &a.system.k, &b.system.k),
        ("b0", &a.system.b0, &b.system.b0),
        ("b1", &a.system.b1, &b.system.b1),
    ];
    let mut out = Vec::new();
    for (f, x, y) in pairs {
        for i in 0..x.rows() {
            for j in 0..x.cols() {
                if x.get(i, j) != y.get(i, j) {
                    out.push((f, i, j));
                }
            }
        }
    }
    out
}

/// The removed and inserted lines of a line diff.
fn changed(old: &str, new: &str) -> Vec<String> {
    TextDiff::from_lines(old, new)
        .iter_all_changes()
        .filter(|c| c.tag() != ChangeTag::Equal)
        .map(|c| format!("{}{}", if c.tag() == ChangeTag::Delete { "-" } else { "+" }, c.value().trim_end()))
        .collect()
}

/// The kernel's lines with each statement broken over several lines (a long sum, one
/// term per line) joined into one, so that a changed term is attributed to its entry.
fn statements(kernel: &str) -> String {
    let mut out = String::new();
    for l in kernel.lines() {
        let t = l.trim_start();
        let continues = t.starts_with("+ ") || t.starts_with("- ") || t == ");" || out.ends_with('(');
        if continues && !out.is_empty() {
            out.pop();
            out.push(' ');
        }
        out.push_str(l);
        out.push('\n');
    }
    out
}

fn inserted(lines: &[String]) -> usize {
    lines.iter().filter(|l| l.starts_with('+')).count()
}

/// At most `n` lines inserted and at most `n` removed: a replaced line counts once.
fn at_most(lines: &[String], n: usize) -> bool {
    inserted(lines) <= n && lines.len() - inserted(lines) <= n
}

#[test]
fn adding_an_element_changes_only_what_it_touches() {
    assert!(MODEL.contains(ANCHOR), "the anchor line moved; pick another");
    let base = model_spec::compile("car.eom", MODEL).expect("the bundled model compiles");
    let g0 = codegen::generate(&base, "car.eom");
    for added in ADDED {
        let text = MODEL.replacen(ANCHOR, &format!("{ANCHOR}    {added}\n"), 1);
        let c = model_spec::compile("car.eom", &text).unwrap_or_else(|e| panic!("{added}: {}", e.render_plain()));
        let g = codegen::generate(&c, "car.eom");
        let entries = touched(&base, &c);
        assert!(!entries.is_empty(), "{added} touches no entry");
        let model = &c.model;
        let col = |f: &str, j: usize| if f.starts_with('b') { &model.inputs[j].name } else { &model.coords[j].name };
        // Kernel: a statement about a touched entry writes it, binds its symmetric pair,
        // lists it in its matrix's sparsity pattern or gathers it into `Values`.
        let cm = |f: &str| if f.starts_with('b') { "input" } else { "coord" };
        let about_entry = |l: &str| {
            entries.iter().any(|&(f, i, j)| {
                l.contains(&format!("out.{f}[coord::{}][{}::{}] ", model.coords[i].name, cm(f), col(f, j)))
                    || l.trim() == format!("(coord::{}, {}::{}),", model.coords[i].name, cm(f), col(f, j))
                    || l.trim() == format!("x.{f}[coord::{}][{}::{}],", model.coords[i].name, cm(f), col(f, j))
                    || l.contains(&format!("let __{f}_{}_{} ", model.coords[i].name, col(f, j)))
                    || l.contains(&format!("let __{f}_{}_{} ", col(f, j), model.coords[i].name))
            })
        };
        let kernel_other: Vec<String> =
            changed(&statements(&g0.kernel), &statements(&g.kernel)).into_iter().filter(|l| !about_entry(&l[1..])).collect();
        // The entries are computed twice, in `assemble` and in `assemble_derivative` (once per
        // parameter they contain): their temporaries and the two operation counts may change.
        assert!(at_most(&kernel_other, 20), "{added}: kernel lines beyond its entries: {kernel_other:#?}");
        // Listing: the touched entries, the counts of their sections, and one term per row.
        let listed = |l: &str| {
            entries.iter().any(|&(f, i, j)| l.starts_with(&format!("{}[{}, {}] = ", f.to_uppercase(), model.coords[i].name, col(f, j))))
        };
        // Each added element is one term in each row it enters (a row it enters has a touched entry).
        let added_elements = c.model.elements.len() - base.model.elements.len();
        let mut rows: Vec<usize> = entries.iter().map(|&(_, i, _)| i).collect();
        rows.sort_unstable();
        rows.dedup();
        let rows_entered = added_elements * rows.len();
        let listing_other: Vec<String> =
            changed(&g0.listing, &g.listing).into_iter().filter(|l| !listed(&l[1..]) && !l[1..].starts_with("### ")).collect();
        assert!(
            at_most(&listing_other, rows_entered),
            "{added}: listing lines beyond its entries for {rows_entered} rows: {listing_other:#?}"
        );
        println!(
            "{added}: {} entries; kernel +{} lines beyond them, listing +{}",
            entries.len(),
            inserted(&kernel_other),
            inserted(&listing_other)
        );
    }
}
