//! Reads the equation listing back and evaluates it: the reviewer's view must equal
//! the kernel. Its rows (`x1: m1·ẍ1 + k1·(x1 − u) = F`) are evaluated at a random
//! state and compared with the same row of M q̈ + C q̇ + K q − B0 u − B1 u̇; its
//! non-zero entries (`K[x1, x2] = -k2`) must be exactly the non-zero entries of the
//! system, each with its value. Derived parameters are read as the functions they are
//! (`sin(α)`, `sqrt(k·m)`, `inv(m1 + m2)` = 1/(m1 + m2)), evaluated with std's. The parser and the dotted-name convention are written
//! here from the listing's documented form, not taken from codegen.

use model_spec::Compiled;
use std::collections::HashMap;

/// Greek names the listing writes as letters (prefix followed by `_`, or the whole name).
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

/// How the listing shows a coordinate or input with `dots` time derivatives.
fn shown(name: &str, dots: usize) -> String {
    let greek = GREEK.iter().find(|(g, _)| name == *g || name.strip_prefix(g).is_some_and(|r| r.starts_with('_')));
    let plain = match greek {
        Some((g, letter)) => format!("{letter}{}", &name[g.len()..]),
        None => name.to_string(),
    };
    with_dots(&plain, dots)
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Op(char),
}

fn is_mark(c: char) -> bool {
    ('\u{300}'..='\u{36f}').contains(&c)
}

fn tokens(text: &str) -> Result<Vec<Tok>, String> {
    let mut out = Vec::new();
    let cs: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < cs.len() {
        let c = cs[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() {
            let start = i;
            while i < cs.len() && (cs[i].is_ascii_digit() || cs[i] == '.') {
                i += 1;
            }
            let s: String = cs[start..i].iter().collect();
            out.push(Tok::Num(s.parse().map_err(|_| format!("bad number `{s}`"))?));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < cs.len() && (cs[i].is_alphanumeric() || cs[i] == '_' || is_mark(cs[i])) {
                i += 1;
            }
            out.push(Tok::Name(cs[start..i].iter().collect()));
        } else {
            let op = match c {
                '−' => '-',
                '·' => '*',
                '+' | '-' | '*' | '/' | '^' | '(' | ')' => c,
                _ => return Err(format!("unexpected character `{c}` in `{text}`")),
            };
            out.push(Tok::Op(op));
            i += 1;
        }
    }
    Ok(out)
}

struct Parser<'a> {
    toks: Vec<Tok>,
    pos: usize,
    lookup: &'a dyn Fn(&str) -> Option<f64>,
    /// The largest |x| of a sin(x) or cos(x) met: its rounding, amplified by x, bounds how
    /// closely two correct forms of one entry agree.
    angle: f64,
}

impl Parser<'_> {
    fn peek_op(&self, op: char) -> bool {
        self.toks.get(self.pos) == Some(&Tok::Op(op))
    }

    fn expr(&mut self) -> Result<f64, String> {
        let mut v = self.term()?;
        loop {
            if self.peek_op('+') {
                self.pos += 1;
                v += self.term()?;
            } else if self.peek_op('-') {
                self.pos += 1;
                v -= self.term()?;
            } else {
                return Ok(v);
            }
        }
    }

    fn term(&mut self) -> Result<f64, String> {
        let mut v = self.unary()?;
        loop {
            if self.peek_op('*') {
                self.pos += 1;
                v *= self.unary()?;
            } else if self.peek_op('/') {
                self.pos += 1;
                v /= self.unary()?;
            } else {
                return Ok(v);
            }
        }
    }

    fn unary(&mut self) -> Result<f64, String> {
        if self.peek_op('-') {
            self.pos += 1;
            return Ok(-self.unary()?);
        }
        let base = self.atom()?;
        if self.peek_op('^') {
            self.pos += 1;
            let neg = self.peek_op('-');
            if neg {
                self.pos += 1;
            }
            let Some(Tok::Num(e)) = self.toks.get(self.pos).cloned() else { return Err("exponent expected after `^`".into()) };
            self.pos += 1;
            return Ok(base.powi(if neg { -(e as i32) } else { e as i32 }));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<f64, String> {
        let t = self.toks.get(self.pos).cloned().ok_or("unexpected end of expression")?;
        self.pos += 1;
        match t {
            Tok::Num(x) => Ok(x),
            // A derived parameter `f(…)`: a name directly followed by `(` (a product is `n·(…)`).
            // `sgn(Δ̇)`: a friction element's direction (0 at rest).
            Tok::Name(n) if self.peek_op('(') && ["sin", "cos", "sqrt", "inv", "sgn"].contains(&n.as_str()) => {
                let x = self.atom()?;
                if n == "sin" || n == "cos" {
                    self.angle = self.angle.max(x.abs());
                }
                Ok(match n.as_str() {
                    "sin" => x.sin(),
                    "cos" => x.cos(),
                    "sqrt" => x.sqrt(),
                    "sgn" if x == 0.0 => 0.0,
                    "sgn" => x.signum(),
                    _ => 1.0 / x,
                })
            }
            Tok::Name(n) => (self.lookup)(&n).ok_or_else(|| format!("unknown name `{n}` in the listing")),
            Tok::Op('(') => {
                let v = self.expr()?;
                if !self.peek_op(')') {
                    return Err("`)` expected".into());
                }
                self.pos += 1;
                Ok(v)
            }
            Tok::Op(c) => Err(format!("unexpected `{c}`")),
        }
    }
}

/// Evaluates one expression of the listing, names resolved by `lookup`.
pub fn eval(text: &str, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<f64, String> {
    Ok(eval_with_angle(text, lookup)?.0)
}

/// [`eval`], and the largest |x| of the sines and cosines in it.
pub fn eval_with_angle(text: &str, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<(f64, f64), String> {
    let mut p = Parser { toks: tokens(text)?, pos: 0, lookup, angle: 0.0 };
    let v = p.expr()?;
    if p.pos != p.toks.len() {
        return Err(format!("trailing tokens in `{text}`"));
    }
    Ok((v, p.angle))
}

/// A state at which the rows are evaluated.
#[derive(Debug, Clone)]
pub struct State {
    /// q, q̇, q̈ (each N).
    pub q: [Vec<f64>; 3],
    /// u, u̇ (each NU).
    pub u: [Vec<f64>; 2],
}

/// The lines of a `## title` section.
fn section<'a>(listing: &'a str, title: &str) -> impl Iterator<Item = &'a str> {
    listing.lines().skip_while(move |l| !l.starts_with(&format!("## {title}"))).skip(1).take_while(|l| !l.starts_with("## "))
}

/// The rows of the `## Rows` section, each joined onto one line `label: lhs = rhs`: a
/// row starts with `label:` alone on a line, and its terms follow on indented lines.
fn rows(listing: &str) -> Result<Vec<String>, String> {
    let mut rows: Vec<String> = Vec::new();
    for line in section(listing, "Rows").filter(|l| !l.trim().is_empty() && !l.starts_with("```")) {
        if line.starts_with(char::is_whitespace) {
            let row = rows.last_mut().ok_or_else(|| format!("a term before any row label: {line}"))?;
            row.push(' ');
            row.push_str(line.trim());
        } else {
            let label = line.strip_suffix(':').ok_or_else(|| format!("row label without `:`: {line}"))?;
            rows.push(format!("{label}:"));
        }
    }
    Ok(rows)
}

/// `shown` (a name as the listing writes it) with `dots` marks after its first letter.
fn with_dots(shown: &str, dots: usize) -> String {
    let marks = ["", "\u{307}", "\u{308}"][dots.min(2)];
    let mut chars = shown.chars();
    let first = chars.next().map(String::from).unwrap_or_default();
    format!("{first}{marks}{}", chars.as_str())
}

/// A defined name as shown, and its `(derivative order, value)` where they exist.
type Definition = (String, Vec<(usize, f64)>);

/// The `## Definitions` section (`z_cf = z_f − x_cf·α_f`): each name as shown, with its
/// value at the state and, where they exist, its rate and acceleration: the combination
/// evaluated with parameters as they are and the coordinates' and inputs' names read as
/// their d-th derivatives (an input has no second derivative in the model form, so a
/// definition with inputs has no acceleration).
fn definitions(listing: &str, names: &HashMap<String, f64>, is_param: &dyn Fn(&str) -> bool) -> Result<Vec<Definition>, String> {
    let mut out = Vec::new();
    for line in section(listing, "Definitions").filter(|l| l.contains(" = ")) {
        let (name, expr) = line.split_once(" = ").ok_or_else(|| format!("bad definition {line}"))?;
        let mut values = Vec::new();
        for d in 0..3 {
            let at = |n: &str| if is_param(n) { names.get(n).copied() } else { names.get(&with_dots(n, d)).copied() };
            match eval(expr, &at) {
                Ok(v) => values.push((d, v)),
                Err(e) if d == 0 => return Err(format!("definition `{name}`: {e}")),
                Err(_) => {}
            }
        }
        out.push((name.to_string(), values));
    }
    Ok(out)
}

/// Checks the listing's rows and non-zero entries against the symbolic system at
/// parameter values `p` (indexed like the model's parameters) and state `s`.
pub fn check(c: &Compiled, listing: &str, p: &[f64], s: &State) -> Result<(), String> {
    let model = &c.model;
    let mut names: HashMap<String, f64> = HashMap::new();
    let mut bind = |k: String, v: f64| -> Result<(), String> {
        if names.insert(k.clone(), v).is_some() { Err(format!("the listing name `{k}` stands for two things")) } else { Ok(()) }
    };
    for (i, sym) in model.params.iter().enumerate() {
        bind(sym.name.clone(), p[i])?;
    }
    for (i, sym) in model.coords.iter().enumerate() {
        for d in 0..3 {
            bind(shown(&sym.name, d), s.q[d][i])?;
        }
    }
    for (j, sym) in model.inputs.iter().enumerate() {
        for d in 0..2 {
            bind(shown(&sym.name, d), s.u[d][j])?;
        }
    }
    let is_param = |n: &str| model.param_index(n).is_some();
    for (shown_name, values) in definitions(listing, &names, &is_param)? {
        for (d, v) in values {
            names
                .insert(with_dots(&shown_name, d), v)
                .map_or(Ok(()), |_| Err(format!("the listing name `{shown_name}` stands for two things")))?;
        }
    }
    let lookup = |n: &str| names.get(n).copied();
    // The system's entries hold derived parameters too: every symbol's value.
    let symbols = model.symbol_values(p);
    check_rows(c, listing, &symbols, s, &lookup)?;
    check_entries(c, listing, &symbols)
}

fn check_rows(c: &Compiled, listing: &str, p: &[f64], s: &State, lookup: &dyn Fn(&str) -> Option<f64>) -> Result<(), String> {
    let model = &c.model;
    let (n, nu) = (model.coords.len(), model.inputs.len());
    let mats = [&c.system.m, &c.system.c, &c.system.k].map(|m| m.eval(p));
    let [b0, b1] = [&c.system.b0, &c.system.b1].map(|m| m.eval(p));
    // Scales: Σ|term| of each entry, so that cancellation inside an entry is allowed for.
    let abs =
        |m: &model_spec::Matrix| (0..m.rows() * m.cols()).map(|e| m.get(e / m.cols(), e % m.cols()).eval_abs(p)).collect::<Vec<f64>>();
    let mats_abs = [&c.system.m, &c.system.c, &c.system.k].map(abs);
    let [b0_abs, b1_abs] = [&c.system.b0, &c.system.b1].map(abs);
    let mut seen = vec![false; n];
    for line in rows(listing)? {
        let line = line.as_str();
        let (label, eq) = line.split_once(": ").ok_or_else(|| format!("row without a label: {line}"))?;
        let i = model.coord_index(label).ok_or_else(|| format!("row of unknown coordinate `{label}`"))?;
        if std::mem::replace(&mut seen[i], true) {
            return Err(format!("row `{label}` appears twice"));
        }
        let (lhs, rhs) = eq.split_once(" = ").ok_or_else(|| format!("row without `=`: {line}"))?;
        let got = eval(lhs, lookup)? - eval(rhs, lookup)?;
        // Row i of M q̈ + C q̇ + K q − B0 u − B1 u̇, and the scale of its terms.
        let (mut want, mut scale) = (0.0, 0.0);
        for ((m, ma), x) in [((&mats[0], &mats_abs[0]), &s.q[2]), ((&mats[1], &mats_abs[1]), &s.q[1]), ((&mats[2], &mats_abs[2]), &s.q[0])]
        {
            for j in 0..n {
                want += m[i * n + j] * x[j];
                scale += ma[i * n + j] * x[j].abs();
            }
        }
        for ((b, ba), x) in [((&b0, &b0_abs), &s.u[0]), ((&b1, &b1_abs), &s.u[1])] {
            for j in 0..nu {
                want -= b[i * nu + j] * x[j];
                scale += ba[i * nu + j] * x[j].abs();
            }
        }
        // Friction: + F·sgn(Δ̇)·∂Δ/∂qᵢ, from the model's elements (not from the matrices).
        for e in model.frictions() {
            let Some((_, li)) = e.delta.coords.iter().find(|(k, _)| *k == i) else { continue };
            let rate = e.delta.eval(p, &s.q[1], &s.u[1]);
            let sgn = if rate == 0.0 { 0.0 } else { rate.signum() };
            want += e.coef.eval(p) * sgn * li.eval(p);
            scale += e.coef.eval_abs(p) * li.eval_abs(p);
        }
        if (got - want).abs() > 1e-9 * scale.max(1e-300) {
            return Err(format!("row `{label}` evaluates to {got}, the system's row to {want}\n{}", shorten(line)));
        }
    }
    match seen.iter().position(|s| !s) {
        Some(i) => Err(format!("no row for `{}`", model.coords[i].name)),
        None => Ok(()),
    }
}

fn check_entries(c: &Compiled, listing: &str, p: &[f64]) -> Result<(), String> {
    let model = &c.model;
    let by_name = |n: &str| model.param_index(n).map(|i| p[i]);
    let mats = [
        ("M", &c.system.m, false),
        ("C", &c.system.c, false),
        ("K", &c.system.k, false),
        ("B0", &c.system.b0, true),
        ("B1", &c.system.b1, true),
    ];
    let mut listed: HashMap<(usize, usize, usize), ()> = HashMap::new();
    for line in section(listing, "Non-zero entries").filter(|l| l.contains("] = ")) {
        let (head, value) = line.split_once(" = ").ok_or_else(|| format!("bad entry line {line}"))?;
        let (label, idx) = head.split_once('[').ok_or_else(|| format!("bad entry line {line}"))?;
        let (row, col) = idx.trim_end_matches(']').split_once(", ").ok_or_else(|| format!("bad entry line {line}"))?;
        let which = mats.iter().position(|m| m.0 == label).ok_or_else(|| format!("unknown matrix in {line}"))?;
        let (_, m, inputs) = mats[which];
        let i = model.coord_index(row).ok_or_else(|| format!("unknown row in {line}"))?;
        let j = if inputs { model.input_index(col) } else { model.coord_index(col) }.ok_or_else(|| format!("unknown column in {line}"))?;
        if listed.insert((which, i, j), ()).is_some() {
            return Err(format!("entry listed twice: {line}"));
        }
        let e = m.get(i, j);
        if e.is_zero() {
            return Err(format!("a zero entry is listed: {line}"));
        }
        // The listing's sin(r/n) and the kernel's may round their argument apart by an ulp,
        // which the function multiplies by up to |x|: the tolerance grows with the angle.
        let (got, angle) = eval_with_angle(value, &by_name)?;
        let (want, scale) = (e.eval(p), e.eval_abs(p));
        if (got - want).abs() > 1e-12 * scale * (1.0 + angle) {
            return Err(format!("{}: evaluates to {got}, the entry is {want}", shorten(line)));
        }
    }
    for (which, (label, m, inputs)) in mats.iter().enumerate() {
        for i in 0..m.rows() {
            for j in 0..m.cols() {
                if !m.get(i, j).is_zero() && !listed.contains_key(&(which, i, j)) {
                    let col = if *inputs { &model.inputs[j].name } else { &model.coords[j].name };
                    return Err(format!("non-zero entry {label}[{}, {col}] is not listed", model.coords[i].name));
                }
            }
        }
    }
    Ok(())
}

/// A line cut to 300 characters for a message.
fn shorten(line: &str) -> String {
    if line.chars().count() <= 300 { line.to_string() } else { format!("{}…", line.chars().take(300).collect::<String>()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_through_a_named_combination_are_read_through_its_definition() {
        let text = "model d { param m: kg; param k: N/m; param c: N*s/m; param a: m; coord x1: m; coord th: rad; input u: m;
            let stretch = x1 + a*th - u; mass m on x1 + a*th; spring k, damper c on stretch; mass m*a^2 on th; }";
        let c = model_spec::compile("d.eom", text).unwrap();
        let listing = codegen::generate(&c, "d.eom").listing;
        assert!(listing.contains("\nstretch = ") && listing.contains("k·stretch") && listing.contains("c·s\u{307}tretch"), "{listing}");
        let s = State { q: [vec![0.3, -0.7], vec![1.1, 0.2], vec![-0.4, 0.9]], u: [vec![0.25], vec![-1.5]] };
        let p = [2.0, 3.0, 5.0, 0.7];
        check(&c, &listing, &p, &s).unwrap();
        // A wrong definition makes every row that uses it wrong.
        let wrong = listing.replace("\nstretch = x1 + a·th − u", "\nstretch = x1 − a·th − u");
        assert_ne!(wrong, listing);
        assert!(check(&c, &wrong, &p, &s).unwrap_err().contains("evaluates to"));
    }

    #[test]
    fn names_and_precedence() {
        assert_eq!(shown("psi_c", 1), "ψ\u{307}_c");
        assert_eq!(shown("x1", 2), "x\u{308}1");
        assert_eq!(shown("psis", 0), "psis");
        let v = |n: &str| match n {
            "a" => Some(2.0),
            "ψ\u{307}_c" => Some(3.0),
            _ => None,
        };
        assert_eq!(eval("−a^2/4·ψ̇_c + (a − 1)·2", &v), Ok(-3.0 + 2.0));
        assert_eq!(eval("a/(4*a) - 2*a^-1", &v), Ok(0.25 - 1.0));
        assert!(eval("a +", &v).is_err() && eval("b", &v).is_err() && eval("a a", &v).is_err());
    }

    #[test]
    fn rows_are_joined_from_their_lines() {
        let listing = "## Rows\n\n```text\nx:\n      m·ẍ\n    − k·(y − x)\n  = F\n\ny:\n      0\n  = 0\n```\n\n## Non-zero entries\nx:\n";
        assert_eq!(rows(listing).unwrap(), vec!["x: m·ẍ − k·(y − x) = F", "y: 0 = 0"]);
        assert!(rows("## Rows\n  + a\n").unwrap_err().contains("before any row"));
        assert!(rows("## Rows\nx = 1\n").unwrap_err().contains("without `:`"));
    }
}
