//! Writing Rust source as text: string literals, doc comments, statements broken before
//! the operators of a long sum, and lists wrapped at the line width.
//!
//! The kernel is printed directly, not built as tokens and formatted by prettyplease:
//! formatting was 92 % of the generator's time, and a direct printer keeps generation
//! linear in the size of the kernel. The printer's output is checked as Rust by every
//! compiled kernel and by the interpreter of the emitted text (tests/src/interp.rs).

use crate::plan::{Expr, Printer};
use std::fmt::Write;

/// Lines are broken beyond this many characters where the printer can (sums, lists).
pub const WIDTH: usize = 100;

/// A Rust string literal for `s`: `"` and `\\` escaped, control and bidirectional
/// formatting characters as `\u{…}`, everything else (`ψ̇`, `½`) as written.
pub fn str_lit(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if needs_escape(c) => {
                let _ = write!(out, "\\u{{{:x}}}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `///` lines at `indent`, each text made safe for a comment line.
pub fn doc(out: &mut String, indent: &str, lines: &[String]) {
    for l in lines {
        let l = comment_text(l);
        if l.is_empty() {
            let _ = writeln!(out, "{indent}///");
        } else {
            let _ = writeln!(out, "{indent}/// {l}");
        }
    }
}

/// `lhs = e;` (or `let lhs = e;` when `lhs` says so) at `indent`, with a trailing `// note`.
/// Too long for one line, a sum is broken before each of its top-level `+`/`−`, one term
/// per line (inside the parentheses of `a · (sum)`), so that a changed term changes one
/// line of a review diff.
pub fn statement(out: &mut String, indent: &str, lhs: &str, e: &Expr, pr: &Printer<'_>, note: Option<&str>) {
    let one = e.text(pr);
    let note = note.map(|n| format!(" // {}", comment_text(n))).unwrap_or_default();
    if indent.len() + lhs.len() + one.len() + 4 + note.len() <= WIDTH {
        let _ = writeln!(out, "{indent}{lhs} = {one};{note}");
        return;
    }
    if let Some((factor, sum)) = e.scaled_sum(pr) {
        let _ = writeln!(out, "{indent}{lhs} = {factor} * (");
        for (op, t) in sum.sum_terms(pr) {
            let _ = writeln!(out, "{indent}    {}{t}", op.map(|o| format!("{o} ")).unwrap_or_default());
        }
        let _ = writeln!(out, "{indent});{note}");
        return;
    }
    let terms = e.sum_terms(pr);
    let last = terms.len() - 1;
    for (k, (op, t)) in terms.iter().enumerate() {
        let end = if k == last { ";" } else { "" };
        match op {
            None => {
                let _ = writeln!(out, "{indent}{lhs} = {t}{end}{}", if k == last { note.as_str() } else { "" });
            }
            Some(op) => {
                let _ = writeln!(out, "{indent}    {op} {t}{end}{}", if k == last { note.as_str() } else { "" });
            }
        }
    }
}

/// `[a, b, …]` items at `indent`: on the opening line when they fit, else one per line,
/// so that a new item adds one line to a review diff.
pub fn list(out: &mut String, indent: &str, open: &str, items: &[String], close: &str) {
    let joined = items.join(", ");
    if indent.len() + open.len() + joined.len() + close.len() + 2 <= WIDTH {
        let _ = writeln!(out, "{indent}{open}[{joined}]{close}");
        return;
    }
    let _ = writeln!(out, "{indent}{open}[");
    for it in items {
        let _ = writeln!(out, "{indent}    {it},");
    }
    let _ = writeln!(out, "{indent}]{close}");
}

/// Text that is safe inside a `//` or `///` comment line: line breaks and other control
/// characters are written as `\u{…}` escapes, so comment text can never end its
/// comment and become code (model_spec already cleans doc text; this also covers paths).
pub fn comment_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if needs_escape(c) && c != '\t' {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

/// Control characters, line and paragraph separators and bidirectional formatting
/// characters: written as escapes in comments and string literals, so that no model text
/// can end a comment or make the source read differently from what it is.
pub(crate) fn needs_escape(c: char) -> bool {
    c.is_control() || matches!(c, '\u{2028}' | '\u{2029}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `mod NAME { SOURCE }` with `doc`, the source indented but otherwise verbatim: the
/// kernel carries model_spec's own code, so kernel and run time compute (and say) the same.
pub(crate) fn verbatim_module(out: &mut String, doc: &str, name: &str, source: &str) {
    let _ = writeln!(out, "/// {doc}\n#[allow(dead_code, clippy::all)]\nmod {name} {{");
    for line in source.lines() {
        if line.is_empty() {
            out.push('\n');
        } else {
            let _ = writeln!(out, "    {line}");
        }
    }
    out.push_str("}\n");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Op;
    use model_spec::rational::Rational;

    #[test]
    fn string_literals_escape_what_rust_needs() {
        assert_eq!(str_lit("a\"b\\c\n"), r#""a\"b\\c\u{a}""#);
        assert_eq!(str_lit("ψ̇ — ½"), "\"ψ̇ — ½\"");
        assert_eq!(str_lit("\u{202e}\t"), r#""\u{202e}\u{9}""#);
    }

    #[test]
    fn a_long_sum_is_broken_before_its_operators_and_a_short_one_is_not() {
        let names: Vec<String> = (0..12).map(|k| format!("parameter_{k}")).collect();
        let param = |s: u32| format!("p.{}", names[s as usize]);
        let pr = Printer { param: &param, temps: &[] };
        let sum = (1..12).fold(Expr::Param(0), |a, k| Expr::bin(if k % 3 == 0 { Op::Sub } else { Op::Add }, a, Expr::Param(k)));
        let mut out = String::new();
        statement(&mut out, "    ", "out.k[0][0]", &sum, &pr, Some("K[x, x]"));
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), 12, "{out}");
        assert_eq!(lines[0], "    out.k[0][0] = p.parameter_0");
        assert_eq!(lines[3], "        - p.parameter_3");
        assert_eq!(lines[11], "        + p.parameter_11; // K[x, x]");
        let mut short = String::new();
        statement(&mut short, "    ", "let __t", &Expr::bin(Op::Mul, Expr::Lit(Rational::int(2)), Expr::Param(1)), &pr, None);
        assert_eq!(short, "    let __t = 2.0 * p.parameter_1;\n");
        let mut scaled = String::new();
        statement(&mut scaled, "", "let __t", &Expr::bin(Op::Mul, Expr::Lit(Rational::int(-2)), sum), &pr, None);
        let lines: Vec<&str> = scaled.lines().collect();
        assert_eq!((lines[0], lines[1], lines[4], lines[13]), ("let __t = -2.0 * (", "    p.parameter_0", "    - p.parameter_3", ");"));
    }
}
