//! The equation listing: each row of the equations of motion in math-like text,
//! element by element, followed by every non-zero matrix entry. This is what a
//! reviewer reads when a model changes.

use model_spec::poly::{Monomial, Poly};
use model_spec::rational::Rational;
use model_spec::{Compiled, ElementKind, Linear, Model};
use std::fmt::Write;

const GREEK: &[(&str, &str)] = &[
    ("alpha", "α"),
    ("beta", "β"),
    ("gamma", "γ"),
    ("delta", "δ"),
    ("theta", "θ"),
    ("lambda", "λ"),
    ("phi", "φ"),
    ("psi", "ψ"),
    ("omega", "ω"),
];

/// `psi_c` with `dots` Newton dots → `ψ̇_c`; other names get the dots on their first letter.
fn dotted(name: &str, dots: usize) -> String {
    let (head, rest) = GREEK
        .iter()
        .find(|(g, _)| name == *g || name.strip_prefix(g).is_some_and(|r| r.starts_with('_')))
        .map(|(g, l)| (l.to_string(), &name[g.len()..]))
        .unwrap_or_else(|| {
            let mut it = name.char_indices();
            let first = it.next().map_or(String::new(), |(_, c)| c.to_string());
            (first, &name[it.next().map_or(name.len(), |(i, _)| i)..])
        });
    let marks = match dots {
        0 => "",
        1 => "\u{307}",
        _ => "\u{308}",
    };
    format!("{head}{marks}{rest}")
}

/// The terms of `p` in the order the listing shows them: a positive constant first
/// (`1 − x_cf/l`), a negative one last (`x_cf/l − 1`), the rest in canonical order.
fn shown_terms(p: &Poly) -> Vec<(&Monomial, Rational)> {
    let constant = p.terms().find(|(m, _)| m.is_one());
    let rest = p.terms().filter(|(m, _)| !m.is_one());
    match constant {
        Some(c) if !c.1.is_negative() => std::iter::once(c).chain(rest).collect(),
        Some(c) => rest.chain(std::iter::once(c)).collect(),
        None => rest.collect(),
    }
}

/// `p` in Unicode math: `·` for products, `−` for minus, `/` before the denominator,
/// terms in [`shown_terms`] order.
fn math(p: &Poly, names: &[String]) -> String {
    let terms = shown_terms(p);
    if terms.is_empty() {
        return "0".to_string();
    }
    let mut out = String::new();
    for (k, (m, q)) in terms.into_iter().enumerate() {
        out.push_str(sign(k, q.is_negative()));
        let (num, den) = (q.numer().unsigned_abs(), q.denom().unsigned_abs());
        let (mut top, mut bottom) = (Vec::new(), Vec::new());
        if num != 1 || m.factors().iter().all(|&(_, e)| e < 0) {
            top.push(num.to_string());
        }
        if den != 1 {
            bottom.push(den.to_string());
        }
        for &(sym, e) in m.factors() {
            let name = &names[sym as usize];
            let f = if e.unsigned_abs() == 1 { name.clone() } else { format!("{name}^{}", e.unsigned_abs()) };
            if e > 0 { top.push(f) } else { bottom.push(f) }
        }
        out.push_str(&top.join("·"));
        match bottom.len() {
            0 => {}
            1 => {
                out.push('/');
                out.push_str(&bottom[0]);
            }
            _ => {
                let _ = write!(out, "/({})", bottom.join("·"));
            }
        }
    }
    out
}

/// Is the first term the listing shows negative?
fn leading_negative(p: &Poly) -> bool {
    shown_terms(p).first().is_some_and(|(_, q)| q.is_negative())
}

/// `coef·name` terms of Δ with `dots` on every symbol, e.g. `ẏ_c + x_f·ψ̇_c − ẏ_sf`.
/// `first` (a coordinate index) is written first when present: a row reads from its own coordinate.
fn combination(model: &Model, l: &Linear, dots: usize, names: &[String], first: Option<usize>) -> (String, usize) {
    let own = l.coords.iter().filter(|(i, _)| Some(*i) == first);
    let others = l.coords.iter().filter(|(i, _)| Some(*i) != first);
    let vars = own
        .chain(others)
        .map(|(i, c)| (&model.coords[*i].name, c, dots))
        .chain(l.inputs.iter().map(|(j, c)| (&model.inputs[*j].name, c, dots)))
        .chain(l.coord_rates.iter().map(|(i, c)| (&model.coords[*i].name, c, dots + 1)))
        .chain(l.input_rates.iter().map(|(j, c)| (&model.inputs[*j].name, c, dots + 1)));
    let parts: Vec<(bool, String)> = vars.map(|(name, c, dots)| term(c, &dotted(name, dots), 1, names)).collect();
    (join(&parts), parts.len())
}

/// One signed term `factor·(Δ)` of a row, with the sign normalised so that the factor leads positively.
fn term(factor: &Poly, body: &str, body_terms: usize, names: &[String]) -> (bool, String) {
    let (neg, mag) = signed(factor);
    let body = if body_terms > 1 { format!("({body})") } else { body.to_string() };
    let text = if mag == Poly::int(1) {
        body
    } else if mag.len() == 1 {
        format!("{}·{body}", math(&mag, names))
    } else {
        format!("({})·{body}", math(&mag, names))
    };
    (neg, text)
}

/// Is the first term shown negative, and `p` with its sign so that it is not.
fn signed(p: &Poly) -> (bool, Poly) {
    let neg = leading_negative(p);
    (neg, if neg { p.neg().unwrap_or_else(|_| p.clone()) } else { p.clone() })
}

/// The sign written before term `k`: none or `−` before the first, ` + ` or ` − ` between.
fn sign(k: usize, negative: bool) -> &'static str {
    match (k, negative) {
        (0, false) => "",
        (0, true) => "−",
        (_, true) => " − ",
        (_, false) => " + ",
    }
}

fn join(terms: &[(bool, String)]) -> String {
    if terms.is_empty() {
        return "0".into();
    }
    terms.iter().enumerate().map(|(k, (neg, t))| format!("{}{t}", sign(k, *neg))).collect()
}

/// One row, one element per line, so that adding an element adds a line to the diff
/// instead of rewriting the row:
///
/// ```text
/// x2:
///       m2·ẍ2
///     + k2·(x2 − x1)
///   = F
/// ```
fn row(coord: &str, lhs: &[(bool, String)], rhs: &[(bool, String)]) -> String {
    let mut s = format!("{coord}:\n");
    let side = |s: &mut String, terms: &[(bool, String)], first: &str| {
        if terms.is_empty() {
            let _ = writeln!(s, "{first}0");
        }
        for (k, (neg, t)) in terms.iter().enumerate() {
            // The first term follows `first`; the others start their own line, signed.
            let lead = if k == 0 { first } else { "   " };
            let _ = writeln!(s, "{lead}{}{t}", sign(k, *neg));
        }
    };
    side(&mut s, lhs, "      ");
    side(&mut s, rhs, "  = ");
    s
}

/// `coef·∂Δ/∂qᵢ·body` for a Δ shown by its name: `m_f·(1 − x_cf/l)·z̈_cf`, the sign
/// of the two factors in front.
fn named_term(coef: &Poly, li: &Poly, body: &str, names: &[String]) -> Option<(bool, String)> {
    if li.len() == 1 {
        // A monomial ∂Δ/∂qᵢ merges with the coefficient: `K_of/2·z_of`.
        return Some(term(&li.mul(coef).ok()?, body, 1, names));
    }
    let ((nc, c), (nl, l)) = (signed(coef), signed(li));
    let neg = nc != nl;
    let mut parts = Vec::new();
    if c != Poly::int(1) {
        parts.push(if c.len() > 1 { format!("({})", math(&c, names)) } else { math(&c, names) });
    }
    parts.push(format!("({})", math(&l, names)));
    parts.push(body.to_string());
    Some((neg, parts.join("·")))
}

/// `name = combination` for each `let` an element acts on by name, in source order.
fn definitions(model: &Model, names: &[String]) -> Vec<String> {
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for e in &model.elements {
        if let Some(n) = &e.delta_name
            && seen.insert(n.clone())
        {
            out.push(format!("{} = {}", dotted(n, 0), combination(model, &e.delta, 0, names, None).0));
        }
    }
    out
}

/// Row `i`'s term of a force: `factor·(magnitude)` on the right-hand side.
fn force_term(model: &Model, e: &model_spec::Element, i: usize, names: &[String]) -> Option<(bool, String)> {
    let ElementKind::Force(mag) = &e.kind else { return None };
    let (_, li) = e.delta.coords.iter().find(|(k, _)| *k == i)?;
    let factor = li.mul(&e.coef).ok()?;
    let (body, n) = combination(model, mag, 0, names, None);
    Some(term(&factor, &body, n, names))
}

/// Row `i`'s term of a mass, spring or damper: `factor·(Δ)` with Δ dotted for its rate
/// and oriented so that the row's own coordinate enters positively.
fn element_term(model: &Model, e: &model_spec::Element, i: usize, names: &[String]) -> Option<(bool, String)> {
    let (_, li) = e.delta.coords.iter().find(|(k, _)| *k == i)?;
    let dots = match e.kind {
        ElementKind::Mass => 2,
        ElementKind::Damper => 1,
        _ => 0,
    };
    if let Some(name) = &e.delta_name {
        // Δ as the model names it (`z̈_cf`, defined once under "Definitions").
        return named_term(&e.coef, li, &dotted(name, dots), names);
    }
    let factor = li.mul(&e.coef).ok()?;
    let (delta, factor) =
        if leading_negative(li) { (negated(&e.delta), factor.neg().unwrap_or(factor)) } else { (e.delta.clone(), factor) };
    if delta.coords.len() == 1 && delta.inputs.is_empty() {
        // A single-coordinate Δ folds into the factor: `m1·w^2/4·ψ̈_b`, not `m1·w/2·w/2·ψ̈_b`.
        let (k, ck) = &delta.coords[0];
        let f = factor.mul(ck).ok()?;
        Some(term(&f, &dotted(&model.coords[*k].name, dots), 1, names))
    } else {
        let (body, n) = combination(model, &delta, dots, names, Some(i));
        Some(term(&factor, &body, n, names))
    }
}

/// Row `i`'s term of a friction element: `F·∂Δ/∂qᵢ·sgn(Δ̇)`, oriented like a damper's
/// term (sgn is odd, so the sign moves with Δ) but never folded into the factor, since
/// sgn(c·ẋ) is sgn(c)·sgn(ẋ), not c·sgn(ẋ).
fn friction_term(model: &Model, e: &model_spec::Element, i: usize, names: &[String]) -> Option<(bool, String)> {
    let (_, li) = e.delta.coords.iter().find(|(k, _)| *k == i)?;
    if let Some(name) = &e.delta_name {
        return named_term(&e.coef, li, &format!("sgn({})", dotted(name, 1)), names);
    }
    let factor = li.mul(&e.coef).ok()?;
    let (delta, factor) = if leading_negative(li) { (negated(&e.delta), factor.neg().ok()?) } else { (e.delta.clone(), factor) };
    let (body, _) = combination(model, &delta, 1, names, Some(i));
    Some(term(&factor, &format!("sgn({body})"), 1, names))
}

/// Δ with every coordinate and input coefficient negated.
fn negated(l: &Linear) -> Linear {
    Linear {
        coords: l.coords.iter().map(|(k, p)| (*k, p.neg().unwrap_or_else(|_| p.clone()))).collect(),
        inputs: l.inputs.iter().map(|(k, p)| (*k, p.neg().unwrap_or_else(|_| p.clone()))).collect(),
        ..Linear::default()
    }
}

/// `## Friction`: the Coulomb elements, which are outside the matrices.
fn friction_section(s: &mut String, model: &Model, names: &[String]) {
    let frictions: Vec<&model_spec::Element> = model.frictions().collect();
    if frictions.is_empty() {
        return;
    }
    let _ = writeln!(s, "## Friction");
    let _ = writeln!(s);
    let _ = writeln!(s, "Coulomb elements, outside M, C and K (`assemble_friction` gives each F, ∂Δ/∂q and ∂Δ/∂u):");
    let _ = writeln!(s, "each adds F·sgn(Δ̇)·∂Δ/∂q to the rows; while Δ̇ = 0 it holds any force up to F.");
    let _ = writeln!(s);
    let _ = writeln!(s, "```text");
    for (k, e) in frictions.iter().enumerate() {
        let (delta, _) = combination(model, &e.delta, 0, names, None);
        let _ = writeln!(s, "friction {k}: F = {} on Δ = {delta}", math(&e.coef, names));
    }
    let _ = writeln!(s, "```");
    let _ = writeln!(s);
}

/// Parameter names, then each derived parameter as `func(argument)` in the listing's notation.
fn symbol_names(model: &Model) -> Vec<String> {
    let mut names = model.param_names();
    for d in &model.derived {
        let shown = format!("{}({})", d.func.name(), math(&d.arg, &names));
        names.push(shown);
    }
    names
}

/// `## Derived parameters`: what the kernel computes once per call before the matrices,
/// with its unit and the domain its `validate` enforces.
fn derived_section(s: &mut String, model: &Model, names: &[String]) {
    if model.derived.is_empty() {
        return;
    }
    let np = model.params.len();
    let _ = writeln!(s, "## Derived parameters");
    let _ = writeln!(s);
    let _ = writeln!(s, "Functions of the parameters, computed once per call of each kernel function (the rows use");
    let _ = writeln!(s, "them by these names); `validate` refuses a parameter set outside their domain.");
    let _ = writeln!(s);
    let _ = writeln!(s, "```text");
    for (i, d) in model.derived.iter().enumerate() {
        let arg = math(&d.arg, names);
        let domain = match d.func {
            model_spec::DerivedFunc::Sqrt => format!("{arg} ≥ 0"),
            model_spec::DerivedFunc::Inv => format!("{arg} ≠ 0"),
            _ => format!("|{arg}| ≤ 1e6"),
        };
        let _ = writeln!(s, "{}  [{}]  where {domain}", crate::text::comment_text(&names[np + i]), d.dim.written());
    }
    let _ = writeln!(s, "```");
    let _ = writeln!(s);
}

/// The listing text for a compiled model.
pub fn listing(c: &Compiled, source_path: &str) -> String {
    let model = &c.model;
    let names = symbol_names(model);
    let mut s = String::new();
    let _ = writeln!(s, "# `{}`: equations of motion", model.name);
    let _ = writeln!(s);
    let _ = writeln!(s, "@generated by eom from {source_path}; do not edit by hand.");
    if model.frictions().next().is_some() {
        let _ = writeln!(s, "Form: M q̈ + C q̇ + K q + Σ F·sgn(Δ̇)·∂Δ/∂q = B0 u + B1 u̇, one row per coordinate, element by element.");
    } else {
        let _ = writeln!(s, "Form: M q̈ + C q̇ + K q = B0 u + B1 u̇, one row per coordinate, element by element.");
    }
    let _ = writeln!(s);
    let defs = definitions(model, &names);
    if !defs.is_empty() {
        let _ = writeln!(s, "## Definitions");
        let _ = writeln!(s);
        let _ = writeln!(s, "The `let`s that elements act on by name; the rows use them with dots for their rates.");
        let _ = writeln!(s);
        let _ = writeln!(s, "```text");
        for d in &defs {
            let _ = writeln!(s, "{d}");
        }
        let _ = writeln!(s, "```");
        let _ = writeln!(s);
    }
    derived_section(&mut s, model, &names);
    friction_section(&mut s, model, &names);
    if !model.linearised.is_empty() {
        let _ = writeln!(s, "## Linearised");
        let _ = writeln!(s);
        let _ = writeln!(s, "Statements written with sines, cosines or products of coordinates, expanded about q = 0");
        let _ = writeln!(s, "to the order a linear model keeps (sin θ ≈ θ, cos θ ≈ 1 − θ²/2, third order dropped).");
        let _ = writeln!(s);
        let _ = writeln!(s, "```text");
        for l in &model.linearised {
            let text = model.source.text().get(l.span.lo..l.span.hi).unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ");
            let line = model.source.line_col(l.span.lo).0;
            let _ = writeln!(s, "line {line}: {}", crate::text::comment_text(&text));
            let _ = writeln!(s, "    {}", crate::text::comment_text(&l.result));
        }
        let _ = writeln!(s, "```");
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Rows");
    let _ = writeln!(s);
    let _ = writeln!(s, "```text");
    // Each row lists the elements that act on its coordinate, in source order.
    let mut acting: Vec<Vec<&model_spec::Element>> = vec![Vec::new(); model.coords.len()];
    for e in &model.elements {
        for &(k, _) in &e.delta.coords {
            acting[k].push(e);
        }
    }
    for (i, coord) in model.coords.iter().enumerate() {
        let (mut lhs, mut rhs) = (Vec::new(), Vec::new());
        for e in &acting[i] {
            match &e.kind {
                ElementKind::Force(_) => rhs.extend(force_term(model, e, i, &names)),
                ElementKind::Friction => lhs.extend(friction_term(model, e, i, &names)),
                _ => lhs.extend(element_term(model, e, i, &names)),
            }
        }
        if i > 0 {
            let _ = writeln!(s);
        }
        let _ = write!(s, "{}", row(&coord.name, &lhs, &rhs));
    }
    let _ = writeln!(s, "```");
    let _ = writeln!(s);
    if !model.requires.is_empty() {
        let _ = writeln!(s, "## Parameter relations (checked by `Params::validate`)");
        let _ = writeln!(s);
        for r in &model.requires {
            let _ = writeln!(s, "- {}", r.text);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Non-zero entries");
    for (label, m, cols) in [
        ("M", &c.system.m, &model.coords),
        ("C", &c.system.c, &model.coords),
        ("K", &c.system.k, &model.coords),
        ("B0", &c.system.b0, &model.inputs),
        ("B1", &c.system.b1, &model.inputs),
    ] {
        let _ = writeln!(s);
        let _ = writeln!(s, "### {label} ({} non-zero)", m.nonzeros());
        let _ = writeln!(s);
        let _ = writeln!(s, "```text");
        for ((i, j), p) in m.nonzero_entries() {
            let _ = writeln!(s, "{label}[{}, {}] = {}", model.coords[i].name, cols[j].name, math(p, &names));
        }
        let _ = writeln!(s, "```");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::dotted;

    #[test]
    fn greek_names_get_letters_and_dots() {
        assert_eq!(dotted("psi_c", 1), "ψ\u{307}_c");
        assert_eq!(dotted("y_sf", 2), "y\u{308}_sf");
        assert_eq!(dotted("alpha", 0), "α");
        assert_eq!(dotted("psis", 0), "psis");
        assert_eq!(dotted("z1", 1), "z\u{307}1");
    }
}
