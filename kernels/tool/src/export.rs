//! M, C, K, B0, B1 of a model as JSON or as a text table, in the model's name order.

use kernels::Model;
use std::fmt::Write;

/// JSON string literal, escaped per RFC 8259.
pub fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// JSON number; a non-finite value (which JSON cannot hold) is `null`.
pub fn json_number(x: f64) -> String {
    if x.is_finite() { format!("{x:?}") } else { "null".into() }
}

fn json_matrix(a: &[f64], cols: usize) -> String {
    let rows: Vec<String> =
        a.chunks(cols.max(1)).map(|r| format!("[{}]", r.iter().map(|x| json_number(*x)).collect::<Vec<_>>().join(", "))).collect();
    if cols == 0 { format!("[{}]", vec!["[]"; a.len()].join(", ")) } else { format!("[\n    {}\n  ]", rows.join(",\n    ")) }
}

/// `{"model", "coords", "inputs", "params", "M", "C", "K", "B0", "B1"}`.
pub fn matrices_json<M: Model>(p: &M::Params, m: &M::Matrices) -> String {
    let list = |names: &[&str]| format!("[{}]", names.iter().map(|n| json_string(n)).collect::<Vec<_>>().join(", "));
    let params: Vec<String> =
        M::PARAMS.iter().map(|n| format!("{}: {}", json_string(n), json_number(M::get_param(p, n).unwrap_or(f64::NAN)))).collect();
    let mut s = String::from("{\n");
    let _ = writeln!(s, "  \"model\": {},", json_string(M::NAME));
    let _ = writeln!(s, "  \"coords\": {},", list(M::COORDS));
    let _ = writeln!(s, "  \"inputs\": {},", list(M::INPUTS));
    let _ = writeln!(s, "  \"params\": {{{}}},", params.join(", "));
    let _ = writeln!(s, "  \"M\": {},", json_matrix(M::m(m), M::N));
    let _ = writeln!(s, "  \"C\": {},", json_matrix(M::c(m), M::N));
    let _ = writeln!(s, "  \"K\": {},", json_matrix(M::k(m), M::N));
    let _ = writeln!(s, "  \"B0\": {},", if M::NU == 0 { json_matrix(&vec![0.0; M::N], 0) } else { json_matrix(M::b0(m), M::NU) });
    let _ = writeln!(s, "  \"B1\": {}", if M::NU == 0 { json_matrix(&vec![0.0; M::N], 0) } else { json_matrix(M::b1(m), M::NU) });
    s.push_str("}\n");
    s
}

fn text_matrix(out: &mut String, title: &str, a: &[f64], rows: &[&str], cols: &[&str]) {
    let _ = writeln!(out, "{title} ({}×{})", rows.len(), cols.len());
    let _ = write!(out, "{:>8}", "");
    for c in cols {
        let _ = write!(out, " {c:>11}");
    }
    out.push('\n');
    for (i, r) in rows.iter().enumerate() {
        let _ = write!(out, "{r:>8}");
        for j in 0..cols.len() {
            let x = a[i * cols.len() + j];
            if x == 0.0 {
                let _ = write!(out, " {:>11}", "0");
            } else {
                let _ = write!(out, " {x:>11.4e}");
            }
        }
        out.push('\n');
    }
    out.push('\n');
}

/// The five matrices as aligned text tables with row and column names.
pub fn matrices_text<M: Model>(m: &M::Matrices) -> String {
    let mut s = format!("model {}: M q̈ + C q̇ + K q = B0 u + B1 u̇ (SI units)\n\n", M::NAME);
    text_matrix(&mut s, "M", M::m(m), M::COORDS, M::COORDS);
    text_matrix(&mut s, "C", M::c(m), M::COORDS, M::COORDS);
    text_matrix(&mut s, "K", M::k(m), M::COORDS, M::COORDS);
    text_matrix(&mut s, "B0", M::b0(m), M::COORDS, M::INPUTS);
    text_matrix(&mut s, "B1", M::b1(m), M::COORDS, M::INPUTS);
    s
}

#[cfg(test)]
mod tests {
    use super::{json_number, json_string};

    #[test]
    fn json_escapes_and_non_finite_numbers() {
        assert_eq!(json_string("a\"b\\c\u{1b}\n"), "\"a\\\"b\\\\c\\u001b\\u000a\"");
        assert_eq!(json_string("ψ_c"), "\"ψ_c\"");
        assert_eq!(json_number(f64::NAN), "null");
        assert_eq!(json_number(f64::INFINITY), "null");
        assert_eq!(json_number(2.5e-20), "2.5e-20");
    }
}
