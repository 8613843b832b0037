//! Source text → `proc_macro2::TokenStream`, with located errors for what the
//! tokenizer rejects.
//!
//! proc-macro2 reports an unbalanced delimiter without saying which one, so a
//! small pre-scan (aware of comments, strings and character literals) finds the
//! unmatched or mismatched delimiter first and names both ends.

use crate::diag::{Diagnostic, SourceFile, Span};
use proc_macro2::TokenStream;
use std::str::FromStr;

/// Deepest nesting of `( [ {` accepted. The tokenizer and syn build nested groups
/// recursively, so a file of 20,000 `(` would overflow the stack before any parse
/// rule could refuse it; the pre-scan refuses it first, at the delimiter that is too deep.
pub const MAX_NESTING: usize = 128;

/// Largest model file accepted, in bytes (a 2,000-coordinate model is a few hundred kB).
pub const MAX_SOURCE_BYTES: usize = 16 << 20;

/// Runs `f` (which lexes and parses with proc-macro2) on a scoped thread of its own.
///
/// proc-macro2 keeps the text of every parsed source in a thread-local map for the
/// life of the thread; a short-lived thread frees it, so a long-running tool that
/// compiles thousands of models does not grow. A panic there (a bug) comes back as
/// an internal-error diagnostic instead of unwinding through the caller.
pub(crate) fn on_parser_thread<T: Send>(
    file: &SourceFile,
    f: impl FnOnce() -> Result<T, Vec<Diagnostic>> + Send,
) -> Result<T, Vec<Diagnostic>> {
    std::thread::scope(|s| match s.spawn(f).join() {
        Ok(r) => r,
        Err(_) => Err(vec![
            Diagnostic::error(file.end_span(), "internal error: the parser panicked on this input")
                .with_label("while reading this file")
                .with_help("this is a bug in model_spec; please report it with the model file"),
        ]),
    })
}

/// Tokenizes a whole file.
pub fn tokenize(file: &SourceFile) -> Result<TokenStream, Diagnostic> {
    if file.text().len() > MAX_SOURCE_BYTES {
        return Err(Diagnostic::error(Span::new(0, 0), format!("the model file is {} bytes long", file.text().len()))
            .with_label("file starts here")
            .with_help(format!(
                "model files are limited to {} MiB; split generated input or check that this is a model",
                MAX_SOURCE_BYTES >> 20
            )));
    }
    check_delimiters(file)?;
    TokenStream::from_str(file.text()).map_err(|e| {
        let span = file.span_of(e.span());
        let span = if span.lo == 0 && span.hi == 0 { file.end_span() } else { span };
        Diagnostic::error(span, format!("invalid token: {e}"))
            .with_label("the tokenizer stops here")
            .with_help("the DSL is made of Rust tokens: identifiers, numbers, `+ - * / ^ ( ) { } ; : , = ==` and `//` or `///` comments")
    })
}

fn closing(open: u8) -> u8 {
    match open {
        b'(' => b')',
        b'[' => b']',
        _ => b'}',
    }
}

/// Finds the first unbalanced delimiter, skipping comments, strings and char literals.
fn check_delimiters(file: &SourceFile) -> Result<(), Diagnostic> {
    let b = file.text().as_bytes();
    let mut stack: Vec<(u8, usize)> = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let start = i;
                let mut depth = 0usize;
                loop {
                    if i + 1 >= b.len() {
                        return Err(Diagnostic::error(Span::new(start, start + 2), "unterminated block comment")
                            .with_label("this comment is never closed")
                            .with_help("close it with `*/`"));
                    }
                    if b[i] == b'/' && b[i + 1] == b'*' {
                        depth += 1;
                        i += 2;
                    } else if b[i] == b'*' && b[i + 1] == b'/' {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
                continue;
            }
            b'"' => {
                let start = i;
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                if i >= b.len() {
                    return Err(Diagnostic::error(Span::new(start, start + 1), "unterminated string literal")
                        .with_label("this string is never closed")
                        .with_help("the DSL has no strings; remove it, or close it with `\"`"));
                }
            }
            b'\'' => {
                // A char literal such as '(' must not count as a delimiter; a lifetime has no closing quote.
                let rest = &file.text()[i + 1..];
                let mut chars = rest.char_indices();
                if let (Some((_, c)), Some((j, '\''))) = (chars.next(), chars.next())
                    && c != '\\'
                {
                    i += 1 + j;
                }
            }
            open @ (b'(' | b'[' | b'{') => {
                if stack.len() >= MAX_NESTING {
                    return Err(Diagnostic::error(Span::new(i, i + 1), format!("delimiters nested more than {MAX_NESTING} deep"))
                        .with_label("too deep")
                        .with_secondary(Span::new(stack[0].1, stack[0].1 + 1), "the outermost one opens here")
                        .with_help("name parts of the expression with `let` instead of nesting parentheses"));
                }
                stack.push((open, i));
            }
            close @ (b')' | b']' | b'}') => match stack.pop() {
                Some((open, _)) if closing(open) == close => {}
                Some((open, at)) => {
                    return Err(Diagnostic::error(Span::new(i, i + 1), format!("mismatched closing delimiter `{}`", close as char))
                        .with_label(format!("expected `{}` here", closing(open) as char))
                        .with_secondary(Span::new(at, at + 1), format!("this `{}` is not closed", open as char))
                        .with_help(format!("close the `{}` with `{}` before this point", open as char, closing(open) as char)));
                }
                None => {
                    return Err(Diagnostic::error(Span::new(i, i + 1), format!("unexpected closing delimiter `{}`", close as char))
                        .with_label("nothing is open here")
                        .with_help("remove it, or add the matching opening delimiter before it"));
                }
            },
            _ => {}
        }
        i += 1;
    }
    if let Some(&(open, at)) = stack.last() {
        let end = file.end_span();
        return Err(Diagnostic::error(Span::new(at, at + 1), format!("unclosed delimiter `{}`", open as char))
            .with_label("this delimiter is never closed")
            .with_secondary(end, "the input ends here")
            .with_help(format!(
                "add `{}` at the end of the {}",
                closing(open) as char,
                if open == b'{' { "block" } else { "expression" }
            )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(src: &str) -> Diagnostic {
        tokenize(&SourceFile::new("t.eom", src)).unwrap_err()
    }

    #[test]
    fn unclosed_brace_points_at_opener() {
        let d = err("model m {\n  param a: kg;\n");
        assert_eq!(d.span, Span::new(8, 9));
        assert!(d.message.contains("unclosed"));
    }

    #[test]
    fn mismatch_names_both_ends() {
        let d = err("model m { mass (a on x]; }");
        assert!(d.message.contains("mismatched"), "{}", d.message);
        assert_eq!(d.secondary[0].0, Span::new(15, 16));
    }

    #[test]
    fn deep_nesting_is_refused_at_the_first_delimiter_too_deep() {
        let src = format!("model m {{ mass {}a{} on x; }}", "(".repeat(20_000), ")".repeat(20_000));
        let d = err(&src);
        assert!(d.message.contains("nested more than"), "{}", d.message);
        // `model m {` opens one level, so the (MAX_NESTING)th `(` is the first too deep.
        assert_eq!(d.span.lo, "model m { mass ".len() + MAX_NESTING - 1);
        let ok = format!("model m {{ mass {}a{} on x; }}", "(".repeat(MAX_NESTING - 1), ")".repeat(MAX_NESTING - 1));
        assert!(tokenize(&SourceFile::new("t.eom", ok)).is_ok());
    }

    #[test]
    fn delimiters_in_comments_and_chars_are_ignored() {
        let ok = tokenize(&SourceFile::new("t.eom", "// ( [ {\nmodel m { /* ) */ }\n"));
        assert!(ok.is_ok());
    }
}
