//! The grammar of `.eom` files, parsed with syn from a `proc_macro2::TokenStream`.
//!
//! One small parse function per grammar node. Errors are typed [`SyntaxError`]s (message,
//! label, help; syn's own errors convert into them); the body is parsed statement by
//! statement with recovery at `;`, so independent syntax errors are all reported in one run.

use crate::ast::*;
use crate::diag::{Diagnostic, SourceFile, Span};
use crate::rational::Rational;
use proc_macro2::{Delimiter, TokenStream, TokenTree};
use std::cell::Cell;
use syn::ext::IdentExt;
use syn::parse::{ParseStream, Parser};
use syn::{Ident, LitFloat, LitInt, LitStr, Token};

/// Words of the model language that cannot name a symbol.
pub const DSL_KEYWORDS: &[&str] = &[
    "model",
    "param",
    "coord",
    "input",
    "let",
    "mass",
    "spring",
    "damper",
    "force",
    "friction",
    "along",
    "on",
    "require",
    "der",
    "body",
    "point",
    "between",
    "ground",
    "potential",
    "sin",
    "cos",
    "sqrt",
    "component",
    "load",
    "output",
];

/// Rust's keywords (strict and reserved): names become Rust identifiers in the kernel.
const RUST_KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in", "let", "loop",
    "match", "mod", "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type", "unsafe",
    "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof",
    "unsized", "virtual", "yield", "try", "gen", "union",
];

/// A statement of the language: its keyword and the parser of what follows it (up to
/// the `;`). The one table of statements: dispatch, error recovery (a skip stops before
/// a keyword that starts a line) and the help text all read it.
struct Statement {
    keyword: &'static str,
    parse: fn(ParseStream, &Cx, &Ident) -> PResult<ItemKind>,
}

const STATEMENTS: &[Statement] = &[
    Statement { keyword: "param", parse: |input, cx, _| parse_decl(input, cx, DeclKind::Param) },
    Statement { keyword: "coord", parse: |input, cx, _| parse_decl(input, cx, DeclKind::Coord) },
    Statement { keyword: "input", parse: |input, cx, _| parse_decl(input, cx, DeclKind::Input) },
    Statement { keyword: "let", parse: |input, cx, _| parse_let(input, cx) },
    Statement { keyword: "mass", parse: |input, cx, _| parse_mass(input, cx) },
    Statement { keyword: "spring", parse: parse_spring_damper },
    Statement { keyword: "damper", parse: parse_spring_damper },
    Statement { keyword: "force", parse: |input, cx, _| parse_force(input, cx) },
    Statement { keyword: "friction", parse: |input, cx, _| parse_friction(input, cx) },
    Statement { keyword: "require", parse: |input, cx, _| parse_require(input, cx) },
    Statement { keyword: "body", parse: |input, cx, _| parse_rigid_body(input, cx) },
    Statement { keyword: "point", parse: |input, cx, _| parse_point(input, cx) },
    Statement { keyword: "potential", parse: |input, cx, _| Ok(ItemKind::Potential { value: parse_expr(input, cx)? }) },
    Statement { keyword: "load", parse: |input, cx, _| parse_load(input, cx) },
    Statement { keyword: "output", parse: |input, cx, _| parse_output(input, cx) },
];

fn is_statement_keyword(word: &str) -> bool {
    STATEMENTS.iter().any(|s| s.keyword == word)
}

/// "statements are `param`, `coord`, … and `require`, each ending with `;`"
fn statement_help() -> String {
    let words: Vec<String> = STATEMENTS.iter().map(|s| format!("`{}`", s.keyword)).collect();
    let (last, rest) = words.split_last().map(|(l, r)| (l.clone(), r.join(", "))).unwrap_or_default();
    format!("statements are {rest} and {last}, each ending with `;`")
}

/// Deepest nesting of parentheses accepted (keeps recursion bounded).
const MAX_DEPTH: usize = 64;

/// Syntax errors collected before the parser gives up on the rest of the body.
const MAX_SYNTAX_ERRORS: usize = 100;

/// A syntax error: where, what, the label under the offending tokens and the help.
#[derive(Debug)]
struct SyntaxError {
    span: proc_macro2::Span,
    message: String,
    label: String,
    help: Option<String>,
}

type PResult<T> = Result<T, SyntaxError>;

/// An error of syn's own ("expected identifier"), labelled "here", without a help.
impl From<syn::Error> for SyntaxError {
    fn from(e: syn::Error) -> SyntaxError {
        SyntaxError { span: e.span(), message: e.to_string(), label: "here".to_string(), help: None }
    }
}

/// An error with its label and help.
fn fail(span: proc_macro2::Span, message: impl AsRef<str>, label: impl AsRef<str>, help: impl AsRef<str>) -> SyntaxError {
    let help = help.as_ref();
    SyntaxError {
        span,
        message: message.as_ref().to_string(),
        label: label.as_ref().to_string(),
        help: (!help.is_empty()).then(|| help.to_string()),
    }
}

/// `{ … }`, `( … )`, `[ … ]`: syn's `braced!` and friends return syn's error type.
fn braces<'a>(input: ParseStream<'a>) -> syn::Result<(syn::token::Brace, syn::parse::ParseBuffer<'a>)> {
    let content;
    let b = syn::braced!(content in input);
    Ok((b, content))
}

fn parens<'a>(input: ParseStream<'a>) -> syn::Result<(syn::token::Paren, syn::parse::ParseBuffer<'a>)> {
    let content;
    let p = syn::parenthesized!(content in input);
    Ok((p, content))
}

fn brackets<'a>(input: ParseStream<'a>) -> syn::Result<(syn::token::Bracket, syn::parse::ParseBuffer<'a>)> {
    let content;
    let b = syn::bracketed!(content in input);
    Ok((b, content))
}

/// Runs a parser over all of `tokens`; what it leaves unread is an error of its own.
fn run<T>(tokens: TokenStream, f: impl FnOnce(ParseStream) -> PResult<T>) -> PResult<T> {
    let mut ours = None;
    let r = (|input: ParseStream| {
        let out = f(input);
        if out.is_err() {
            // The error is reported; what follows it is not read.
            input.step(|c| {
                let mut c = *c;
                while let Some((_, next)) = c.token_tree() {
                    c = next;
                }
                Ok(((), c))
            })?;
        }
        ours = Some(out);
        Ok(())
    })
    .parse2(tokens);
    match (r, ours) {
        (Ok(()), Some(out)) => out,
        (Err(e), _) => Err(e.into()),
        (Ok(()), None) => unreachable!("the parser ran"),
    }
}

struct Cx<'a> {
    file: &'a SourceFile,
    depth: Cell<usize>,
}

impl Cx<'_> {
    fn sp(&self, s: proc_macro2::Span) -> Span {
        self.file.span_of(s)
    }
}

/// Converts a syntax error; an empty span at 1:1 is syn's "end of input" and goes to `end`.
fn to_diagnostic(e: SyntaxError, file: &SourceFile, end: Span) -> Diagnostic {
    let (a, b) = (e.span.start(), e.span.end());
    let span = if a == b && a.line == 1 && a.column == 0 { end } else { file.span_of(e.span) };
    let mut d = Diagnostic::error(span, e.message).with_label(e.label);
    d.help = e.help;
    d
}

/// Parses a tokenized file. Returns the model, or every syntax error found.
pub fn parse_file(file: &SourceFile, tokens: TokenStream) -> Result<Model, Vec<Diagnostic>> {
    let cx = Cx { file, depth: Cell::new(0) };
    let mut errors: Vec<SyntaxError> = Vec::new();
    let result = run(tokens, |input| parse_model(input, &cx, &mut errors));
    let mut diags: Vec<Diagnostic> = errors.into_iter().map(|e| to_diagnostic(e, file, file.end_span())).collect();
    match result {
        Ok(model) if diags.is_empty() => Ok(model),
        Ok(_) => Err(diags),
        Err(e) => {
            diags.push(to_diagnostic(e, file, file.end_span()));
            Err(diags)
        }
    }
}

fn parse_docs(input: ParseStream, inner: bool) -> PResult<Vec<(String, proc_macro2::Span)>> {
    let mut docs = Vec::new();
    loop {
        let fork = input.fork();
        let ok = fork.parse::<Token![#]>().is_ok() && (!inner || fork.parse::<Token![!]>().is_ok()) && fork.peek(syn::token::Bracket);
        if !ok {
            return Ok(docs);
        }
        let pound: Token![#] = input.parse()?;
        if inner {
            input.parse::<Token![!]>()?;
        }
        let (_, content) = brackets(input)?;
        let key = Ident::parse_any(&content)?;
        if key != "doc" {
            return Err(fail(
                key.span(),
                "attributes are not part of the model language",
                "unexpected attribute",
                "write documentation as `///` comments; remove other `#[...]` attributes",
            ));
        }
        content.parse::<Token![=]>()?;
        let text: LitStr = content.parse()?;
        docs.push((text.value(), pound.span));
    }
}

/// Doc text as single lines that are safe to emit as `///` comments: a block comment
/// `/** … */` or `#[doc = "a\nb"]` holding line breaks becomes several lines (a line
/// break inside a `//!` comment would end it and let the rest become code), and control
/// and text-direction characters are written as `\u{…}` escapes (a bare CR is an error
/// in a Rust doc comment, and direction overrides trip a deny-by-default lint).
fn clean_doc(lines: Vec<(String, proc_macro2::Span)>) -> Vec<String> {
    lines
        .into_iter()
        .flat_map(|(t, _)| t.replace("\r\n", "\n").split(['\n', '\r']).map(str::to_string).collect::<Vec<_>>())
        .map(|l| escape_doc_char(l.strip_prefix(' ').unwrap_or(&l).trim_end()))
        .collect()
}

fn escape_doc_char(line: &str) -> String {
    let unsafe_char = |c: char| {
        (c.is_control() && c != '\t')
            || matches!(c, '\u{61c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{2028}' | '\u{2029}')
    };
    let mut out = String::with_capacity(line.len());
    for c in line.chars() {
        if unsafe_char(c) {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

fn parse_model(input: ParseStream, cx: &Cx, errors: &mut Vec<SyntaxError>) -> PResult<Model> {
    let mut doc = clean_doc(parse_docs(input, true)?);
    doc.extend(clean_doc(parse_docs(input, false)?));
    if input.is_empty() {
        return Err(fail(
            input.span(),
            "empty model file",
            "expected `model <name> { … }` here",
            "a model file holds one `model name { … }` block; see model_spec/models/ for examples",
        ));
    }
    let kw = Ident::parse_any(input).map_err(|_| {
        fail(input.span(), "expected `model <name> { … }`", "expected the keyword `model`", "a model file starts with `model name {`")
    })?;
    if kw != "model" {
        return Err(fail(
            kw.span(),
            format!("expected `model`, found `{kw}`"),
            "expected the keyword `model`",
            "wrap the declarations in `model name { … }`",
        ));
    }
    let name = parse_name(input, cx, "the model")?;
    if !input.peek(syn::token::Brace) {
        return Err(fail(
            input.span(),
            "expected `{` after the model name",
            "expected `{`",
            format!("write `model {} {{ … }}`", name.text),
        ));
    }
    let (_, body) = braces(input)?;
    // Components are expanded on the tokens (template.rs) before the body is parsed.
    let stream: TokenStream = body.parse()?;
    let expanded = crate::template::expand(stream).map_err(|(span, m, l, h)| fail(span, m, l, h))?;
    let items = run(expanded, |inner| Ok(parse_body(inner, cx, errors)))?;
    if !input.is_empty() {
        return Err(fail(
            input.span(),
            "unexpected tokens after the model",
            "only one model per file",
            "remove everything after the model's closing `}`",
        ));
    }
    Ok(Model { name, doc, items })
}

fn first_on_line(tt: &TokenTree, prev_line: usize) -> bool {
    tt.span().start().line > prev_line
}

/// Parses statements until the end of the body, recovering after each error.
fn parse_body(input: ParseStream, cx: &Cx, errors: &mut Vec<SyntaxError>) -> Vec<Item> {
    let mut items: Vec<Item> = Vec::new();
    let mut last_line = 0usize;
    while !input.is_empty() {
        let start = input.span().start();
        match parse_item(input, cx, &mut items, last_line) {
            Ok(Some((item, end_line))) => {
                items.push(item);
                last_line = end_line;
            }
            Ok(None) => {}
            Err(e) => {
                errors.push(e);
                if errors.len() >= MAX_SYNTAX_ERRORS {
                    // The rest is not read: a report shows the first errors only anyway.
                    let _ = input.step(|c| {
                        let mut c = *c;
                        while let Some((_, next)) = c.token_tree() {
                            c = next;
                        }
                        Ok(((), c))
                    });
                    break;
                }
                let no_progress = input.span().start() == start;
                skip_statement(input, no_progress);
            }
        }
    }
    items
}

/// Skips to just after the next `;`, or to just before a statement keyword that starts a line.
fn skip_statement(input: ParseStream, must_advance: bool) {
    let _ = input.step(|cursor| {
        let mut c = *cursor;
        let mut advanced = false;
        let mut prev_line = 0usize;
        while let Some((tt, next)) = c.token_tree() {
            if let TokenTree::Punct(p) = &tt
                && p.as_char() == ';'
            {
                return Ok(((), next));
            }
            if let TokenTree::Ident(i) = &tt {
                let is_kw = is_statement_keyword(&i.to_string());
                if is_kw && (advanced || !must_advance) && first_on_line(&tt, prev_line) {
                    return Ok(((), c));
                }
            }
            prev_line = tt.span().end().line;
            advanced = true;
            c = next;
        }
        Ok(((), c))
    });
}

/// One statement with its docs. `None` when only trailing docs of the previous one were read.
fn parse_item(input: ParseStream, cx: &Cx, items: &mut [Item], last_line: usize) -> PResult<Option<(Item, usize)>> {
    let mut doc = Vec::new();
    for (text, span) in parse_docs(input, false)? {
        if span.start().line == last_line
            && last_line > 0
            && let Some(prev) = items.last_mut()
        {
            prev.doc.extend(clean_doc(vec![(text, span)]));
            continue;
        }
        doc.push((text, span));
    }
    if input.is_empty() {
        if let Some((_, span)) = doc.first() {
            return Err(fail(
                *span,
                "doc comment documents nothing",
                "nothing follows this comment",
                "put `///` comments before a declaration, or use `//` for a plain comment",
            ));
        }
        return Ok(None);
    }
    let start = input.span();
    let kw = match Ident::parse_any(input) {
        Ok(kw) => kw,
        Err(_) => {
            return Err(fail(input.span(), "expected a declaration or an element", "expected a keyword", statement_help()));
        }
    };
    let word = kw.to_string();
    let Some(statement) = STATEMENTS.iter().find(|s| s.keyword == word) else {
        return Err(fail(kw.span(), format!("unknown statement `{word}`"), "expected a keyword", statement_help()));
    };
    let kind = (statement.parse)(input, cx, &kw)?;
    let semi_span = input.span();
    if !input.peek(Token![;]) {
        let found = if input.is_empty() {
            "the end of the block".to_string()
        } else {
            format!("`{}`", input.cursor().token_tree().map(|(t, _)| t.to_string()).unwrap_or_default())
        };
        return Err(fail(semi_span, format!("expected `;`, found {found}"), "expected `;` here", "end every statement with `;`"));
    }
    let semi: Token![;] = input.parse()?;
    let span = cx.sp(start).join(cx.sp(semi.span));
    Ok(Some((Item { kind, span, doc: clean_doc(doc) }, semi.span.end().line)))
}

fn parse_let(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let name = parse_name(input, cx, "a `let`")?;
    expect_punct::<Token![=]>(
        input,
        input.peek(Token![=]) && !input.peek(Token![==]),
        "`=`",
        &format!("write `let {} = <expression>;`", name.text),
    )?;
    let value = parse_expr(input, cx)?;
    Ok(ItemKind::Let { name, value })
}

fn parse_mass(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let coef = parse_expr(input, cx)?;
    expect_word(input, "on", "write `mass <coefficient> on <combination of coordinates>;`")?;
    let on = parse_expr(input, cx)?;
    Ok(ItemKind::Mass { coef, on })
}

fn parse_force(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let magnitude = parse_expr(input, cx)?;
    expect_word(input, "along", "write `force <input> along <combination of coordinates>;`")?;
    let along = parse_expr(input, cx)?;
    Ok(ItemKind::Force { magnitude, along })
}

fn parse_friction(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let magnitude = parse_expr(input, cx)?;
    expect_word(input, "on", "write `friction <force or moment> on <sliding combination>;`, e.g. `friction mu*N on z_b - z_s;`")?;
    let on = parse_expr(input, cx)?;
    Ok(ItemKind::Friction { magnitude, on })
}

fn parse_require(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let lhs = parse_expr(input, cx)?;
    expect_punct::<Token![==]>(input, input.peek(Token![==]), "`==`", "write `require <expression> == <expression>;`")?;
    let rhs = parse_expr(input, cx)?;
    Ok(ItemKind::Require { lhs, rhs })
}

fn expect_punct<T: syn::parse::Parse>(input: ParseStream, present: bool, what: &str, help: &str) -> PResult<T> {
    if present {
        return Ok(input.parse()?);
    }
    Err(fail(input.span(), format!("expected {what}"), format!("expected {what} here"), help))
}

fn expect_word(input: ParseStream, word: &str, help: &str) -> PResult<()> {
    let fork = input.fork();
    if let Ok(i) = Ident::parse_any(&fork)
        && i == word
    {
        Ident::parse_any(input)?;
        return Ok(());
    }
    Err(fail(input.span(), format!("expected `{word}`"), format!("expected `{word}` here"), help))
}

fn parse_spring_damper(input: ParseStream, cx: &Cx, first: &Ident) -> PResult<ItemKind> {
    let (mut spring, mut damper) = (None, None);
    let mut kw = first.clone();
    loop {
        let coef = parse_expr(input, cx)?;
        let slot = if kw == "spring" { &mut spring } else { &mut damper };
        if slot.is_some() {
            return Err(fail(
                kw.span(),
                format!("`{kw}` given twice"),
                "second coefficient",
                "give each of `spring` and `damper` at most once",
            ));
        }
        *slot = Some(coef);
        if input.peek(Token![,]) {
            input.parse::<Token![,]>()?;
            let next = Ident::parse_any(input).ok().filter(|i| i == "spring" || i == "damper").ok_or_else(|| {
                fail(
                    input.span(),
                    "expected `spring` or `damper` after `,`",
                    "expected `spring` or `damper`",
                    "write `spring K, damper C on <deflection>;`",
                )
            })?;
            kw = next;
            continue;
        }
        break;
    }
    if peek_word(input, "between") {
        Ident::parse_any(input)?;
        let a = parse_end(input, cx, "the first end (a point, `ground`, an input or `(expression of inputs)`)")?;
        expect_word(input, "and", "write `spring K between <point> and <point, `ground`, input or (expression)> along <axis>;`")?;
        let b = parse_end(input, cx, "the second end (a point, `ground`, an input or `(expression of inputs)`)")?;
        expect_word(input, "along", "write `… between A and B along x` (or `y`, `z`, or a unit vector `(a, b, c)`)")?;
        let axis = parse_axis(input, cx)?;
        return Ok(ItemKind::Link { spring, damper, a, b, axis });
    }
    expect_word(
        input,
        "on",
        "write `spring K, damper C on <deflection>;` (a comma separates spring and damper), or `… between A and B along AXIS;`",
    )?;
    let on = parse_expr(input, cx)?;
    Ok(ItemKind::SpringDamper { spring, damper, on })
}

fn peek_word(input: ParseStream, word: &str) -> bool {
    let fork = input.fork();
    Ident::parse_any(&fork).is_ok_and(|i| i == word)
}

/// `ground` (a keyword, so not a name) as an end of a link.
/// A link's end: `ground`, a name, or a parenthesised expression (of inputs).
fn parse_end(input: ParseStream, cx: &Cx, what: &str) -> PResult<End> {
    if let Some(g) = ground(input, cx) {
        return Ok(End::Name(g));
    }
    if input.peek(syn::token::Paren) {
        return Ok(End::Expr(parse_term(input, cx)?));
    }
    Ok(End::Name(parse_name(input, cx, what)?))
}

fn ground(input: ParseStream, cx: &Cx) -> Option<Name> {
    if !peek_word(input, "ground") {
        return None;
    }
    let i = Ident::parse_any(input).ok()?;
    Some(Name { text: "ground".into(), span: cx.sp(i.span()) })
}

const AXIS_HELP: &str = "an axis is `x`, `y`, `z` or a unit vector of numbers `(a, b, c)`, e.g. `(0.6, 0, 0.8)`";

/// `x | y | z | (a, b, c)` with constant components.
fn parse_axis(input: ParseStream, cx: &Cx) -> PResult<Axis> {
    if input.peek(syn::token::Paren) {
        let (p, inner) = parens(input)?;
        let [a, b, c] = parse_triple(&inner, cx, "an axis")?;
        let span = cx.sp(p.span.join());
        let comp = |e: &Expr| constant(e).ok_or_else(|| fail(p.span.join(), "axis components must be numbers", "not a number", AXIS_HELP));
        return Ok(Axis { n: [comp(&a)?, comp(&b)?, comp(&c)?], span });
    }
    let i =
        Ident::parse_any(input).map_err(|_| fail(input.span(), "expected an axis", "expected `x`, `y`, `z` or `(a, b, c)`", AXIS_HELP))?;
    let k = ["x", "y", "z"]
        .iter()
        .position(|w| i == w)
        .ok_or_else(|| fail(i.span(), format!("`{i}` is not an axis"), "not an axis", AXIS_HELP))?;
    let mut n = [Rational::ZERO; 3];
    n[k] = Rational::ONE;
    Ok(Axis { n, span: cx.sp(i.span()) })
}

/// `a, b, c` inside parentheses: exactly three expressions.
fn parse_triple(inner: ParseStream, cx: &Cx, what: &str) -> PResult<[Expr; 3]> {
    let mut out = Vec::new();
    loop {
        out.push(parse_expr(inner, cx)?);
        if inner.is_empty() {
            break;
        }
        expect_punct::<Token![,]>(inner, inner.peek(Token![,]), "`,`", &format!("write {what} as `(x, y, z)`"))?;
    }
    let n = out.len();
    out.try_into().map_err(|_| {
        fail(inner.span(), format!("{what} has {n} components, not 3"), "expected (x, y, z)", format!("write {what} as `(x, y, z)`"))
    })
}

/// The value of an expression of numbers only.
fn constant(e: &Expr) -> Option<Rational> {
    match &e.kind {
        ExprKind::Number(q) => Some(*q),
        ExprKind::Neg(a) => constant(a)?.checked_neg().ok(),
        ExprKind::Pow(a, n) => constant(a)?.checked_pow(*n).ok(),
        ExprKind::Chain(first, rest) => rest.iter().try_fold(constant(first)?, |acc, (op, _, x)| {
            let x = constant(x)?;
            match op {
                BinOp::Add => acc.checked_add(x).ok(),
                BinOp::Sub => acc.checked_sub(x).ok(),
                BinOp::Mul => acc.checked_mul(x).ok(),
                BinOp::Div => acc.checked_div(x).ok(),
            }
        }),
        ExprKind::Name(_) | ExprKind::Der(_) | ExprKind::Call(..) => None,
    }
}

const BODY_HELP: &str = "write `body NAME: mass M, inertia (Jx, Jy, Jz), free (y = y_c, yaw = psi_c);` (inertia about x, y, z; any of x y z roll pitch yaw free), or `moves (z = <expression of coordinates>, …)` for motions of declared coordinates";

/// `body NAME: mass M, inertia (Jx, Jy, Jz), free (dof = coord, …)`; `mass` and
/// `inertia` may be left out when no translation or no rotation is free.
fn parse_rigid_body(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let name = parse_name(input, cx, "a body")?;
    expect_punct::<Token![:]>(input, input.peek(Token![:]) && !input.peek(Token![::]), "`:`", BODY_HELP)?;
    let (mut mass, mut inertia, mut free, mut moves) = (None, None, None, None);
    loop {
        let word = Ident::parse_any(input)
            .map_err(|_| fail(input.span(), "expected `mass`, `inertia`, `free` or `moves`", "expected a word", BODY_HELP))?;
        let twice = || fail(word.span(), format!("`{word}` given twice"), "again", BODY_HELP);
        match word.to_string().as_str() {
            "mass" if mass.is_none() => mass = Some(parse_term(input, cx)?),
            "inertia" if inertia.is_none() => {
                let (_, inner) = parens(input).map_err(|_| fail(input.span(), "expected `(Jx, Jy, Jz)`", "expected `(`", BODY_HELP))?;
                inertia = Some(parse_triple(&inner, cx, "the inertias")?);
            }
            "free" if free.is_none() => free = Some(parse_motions(input, cx, |i| parse_name(i, cx, "a coordinate"))?),
            "moves" if moves.is_none() => moves = Some(parse_motions(input, cx, |i| parse_expr(i, cx))?),
            "mass" | "inertia" | "free" | "moves" => return Err(twice()),
            other => {
                return Err(fail(
                    word.span(),
                    format!("unknown body property `{other}`"),
                    "expected `mass`, `inertia`, `free` or `moves`",
                    BODY_HELP,
                ));
            }
        }
        if !input.peek(Token![,]) {
            break;
        }
        input.parse::<Token![,]>()?;
    }
    if free.is_none() && moves.is_none() {
        return Err(fail(
            input.span(),
            format!("body `{}` says nothing of its motions", name.text),
            "no `free (…)` or `moves (…)`",
            BODY_HELP,
        ));
    }
    Ok(ItemKind::Body { name, mass, inertia, free: free.unwrap_or_default(), moves: moves.unwrap_or_default() })
}

/// `(dof = X, …)`: a new coordinate's name (`free`) or an expression (`moves`) per motion.
fn parse_motions<T>(input: ParseStream, cx: &Cx, value: impl Fn(ParseStream) -> PResult<T>) -> PResult<Vec<(Dof, Span, T)>> {
    let (_, inner) = parens(input).map_err(|_| fail(input.span(), "expected `(dof = coordinate, …)`", "expected `(`", BODY_HELP))?;
    let mut out = Vec::new();
    while !inner.is_empty() {
        let w = Ident::parse_any(&inner)
            .map_err(|_| fail(inner.span(), "expected a motion", "expected x, y, z, roll, pitch or yaw", BODY_HELP))?;
        let dof = Dof::ALL.into_iter().find(|d| w == d.word()).ok_or_else(|| {
            fail(w.span(), format!("`{w}` is not a rigid-body motion"), "expected x, y, z, roll, pitch or yaw", BODY_HELP)
        })?;
        expect_punct::<Token![=]>(&inner, inner.peek(Token![=]), "`=`", &format!("write `{w} = <coordinate>`"))?;
        let v = value(&inner)?;
        out.push((dof, cx.sp(w.span()), v));
        if inner.is_empty() {
            break;
        }
        expect_punct::<Token![,]>(&inner, inner.peek(Token![,]), "`,`", BODY_HELP)?;
    }
    Ok(out)
}

/// `output NAME = EXPR;`
fn parse_output(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let name = parse_name(input, cx, "an output")?;
    let unit = if input.peek(Token![:]) && !input.peek(Token![::]) {
        input.parse::<Token![:]>()?;
        Some(parse_unit(input, cx)?)
    } else {
        None
    };
    expect_punct::<Token![=]>(
        input,
        input.peek(Token![=]) && !input.peek(Token![==]),
        "`=`",
        &format!("write `output {}[: <unit>] = <combination of coordinates, der(…) and inputs>;`", name.text),
    )?;
    let value = parse_expr(input, cx)?;
    Ok(ItemKind::Output { name, unit, value })
}

/// `load V;` or `load F along D;`
fn parse_load(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let value = parse_expr(input, cx)?;
    let along = if peek_word(input, "along") {
        Ident::parse_any(input)?;
        Some(parse_expr(input, cx)?)
    } else {
        None
    };
    Ok(ItemKind::Load { value, along })
}

const POINT_HELP: &str = "write `point NAME on BODY at (x, y, z);`, the offset from the body's reference point";

/// `point NAME on BODY at (x, y, z)`
fn parse_point(input: ParseStream, cx: &Cx) -> PResult<ItemKind> {
    let name = parse_name(input, cx, "a point")?;
    expect_word(input, "on", POINT_HELP)?;
    let body = parse_name(input, cx, "the body the point is on")?;
    expect_word(input, "at", POINT_HELP)?;
    let (_, inner) = parens(input).map_err(|_| fail(input.span(), "expected `(x, y, z)`", "expected `(`", POINT_HELP))?;
    let at = parse_triple(&inner, cx, "the offset")?;
    Ok(ItemKind::Point { name, body, at })
}

fn parse_decl(input: ParseStream, cx: &Cx, kind: DeclKind) -> PResult<ItemKind> {
    let name = parse_name(input, cx, &format!("a {}", kind.noun()))?;
    expect_punct::<Token![:]>(
        input,
        input.peek(Token![:]) && !input.peek(Token![::]),
        "`:` and a unit",
        &format!("write `{} {}: <unit>;`, e.g. `: kg` or `: N*m/rad`", kind.keyword(), name.text),
    )?;
    let unit = parse_unit(input, cx)?;
    Ok(ItemKind::Decl { kind, name, unit })
}

/// A declared or bound name: an identifier that is neither a Rust nor a DSL keyword.
fn parse_name(input: ParseStream, cx: &Cx, what: &str) -> PResult<Name> {
    let ident = Ident::parse_any(input).map_err(|_| {
        fail(input.span(), format!("expected a name for {what}"), "expected an identifier", "names are identifiers such as `m_s` or `K_lf`")
    })?;
    let text = ident.to_string();
    if let Some(bare) = text.strip_prefix("r#") {
        return Err(fail(ident.span(), "raw identifiers are not allowed", "raw identifier", format!("rename it, e.g. `{bare}_`")));
    }
    if RUST_KEYWORDS.contains(&text.as_str()) {
        return Err(fail(
            ident.span(),
            format!("`{text}` is a Rust keyword and cannot name {what}"),
            "Rust keyword",
            format!("the name becomes a Rust identifier in the generated kernel; rename it, e.g. `{text}_`"),
        ));
    }
    if DSL_KEYWORDS.contains(&text.as_str()) {
        return Err(fail(
            ident.span(),
            format!("`{text}` is a keyword of the model language and cannot name {what}"),
            "keyword",
            format!("rename it, e.g. `{text}_`"),
        ));
    }
    if text.starts_with("__") {
        return Err(fail(
            ident.span(),
            format!("`{text}`: names starting with `__` are reserved"),
            "reserved prefix",
            "the generated kernel uses `__` names for its temporaries; rename it",
        ));
    }
    if text == "_" {
        return Err(fail(ident.span(), "`_` cannot be a name", "placeholder", "give it a descriptive name"));
    }
    if !text.is_ascii() {
        return Err(fail(
            ident.span(),
            format!("`{text}`: names are ASCII letters, digits and `_`"),
            "not ASCII",
            format!(
                "names become identifiers in Rust, C, Python and FMI, where only ASCII is portable; write e.g. `{}` (the equation listing shows Greek names as letters)",
                transliterate(&text)
            ),
        ));
    }
    if text.len() > MAX_NAME_LEN {
        return Err(fail(
            ident.span(),
            format!("a name of {} characters", text.len()),
            "too long",
            format!("names are at most {MAX_NAME_LEN} characters (C compilers need only distinguish 63); shorten it"),
        ));
    }
    Ok(Name { text, span: cx.sp(ident.span()) })
}

/// Longest name accepted.
pub const MAX_NAME_LEN: usize = 64;

/// An ASCII spelling of a name for the help text: Greek letters by their names, other
/// characters as `_`.
fn transliterate(text: &str) -> String {
    const GREEK: &str =
        "alpha beta gamma delta epsilon zeta eta theta iota kappa lambda mu nu xi omicron pi rho sigma tau upsilon phi chi psi omega";
    let names: Vec<&str> = GREEK.split(' ').collect();
    let mut out = String::new();
    for c in text.chars() {
        let lower = c.to_lowercase().next().unwrap_or(c);
        let k = match lower {
            'ς' => Some(17),
            'α'..='ρ' => Some(lower as usize - 'α' as usize),
            'σ'..='ω' => Some(lower as usize - 'α' as usize - 1),
            _ => None,
        };
        match k.and_then(|k| names.get(k)) {
            Some(n) => out.push_str(n),
            None if c.is_ascii_alphanumeric() || c == '_' => out.push(c),
            None => out.push('_'),
        }
    }
    out
}

fn parse_unit(input: ParseStream, cx: &Cx) -> PResult<Unit> {
    let first = parse_unit_power(input, cx)?;
    let mut rest = Vec::new();
    loop {
        let divides = if input.peek(Token![*]) {
            input.parse::<Token![*]>()?;
            false
        } else if input.peek(Token![/]) {
            input.parse::<Token![/]>()?;
            true
        } else {
            return Ok(if rest.is_empty() { first } else { Unit::Product(Box::new(first), rest) });
        };
        rest.push((divides, parse_unit_power(input, cx)?));
    }
}

fn parse_unit_power(input: ParseStream, cx: &Cx) -> PResult<Unit> {
    let base = parse_unit_atom(input, cx)?;
    if input.peek(Token![^]) {
        input.parse::<Token![^]>()?;
        let (n, span) = parse_exponent(input, cx)?;
        return Ok(Unit::Pow(Box::new(base), n, span));
    }
    Ok(base)
}

const UNIT_HELP: &str = "units are built from kg, m, s, N, J, W, Pa and rad with `*`, `/`, `^n` and parentheses, or `1` for dimensionless";

fn parse_unit_atom(input: ParseStream, cx: &Cx) -> PResult<Unit> {
    if input.peek(syn::token::Paren) {
        let (_, inner) = parens(input)?;
        let u = nested(cx, &inner, |i| parse_unit(i, cx))?;
        if !inner.is_empty() {
            return Err(fail(inner.span(), "unexpected token in unit", "expected `*`, `/` or `)`", UNIT_HELP));
        }
        return Ok(u);
    }
    if input.peek(LitInt) {
        let lit: LitInt = input.parse()?;
        if lit.base10_digits() == "1" && lit.suffix().is_empty() {
            return Ok(Unit::One(cx.sp(lit.span())));
        }
        return Err(fail(lit.span(), "a unit cannot contain a number other than 1", "number in unit", UNIT_HELP));
    }
    match Ident::parse_any(input) {
        Ok(i) => Ok(Unit::Named(Name { text: i.to_string(), span: cx.sp(i.span()) })),
        Err(_) => Err(fail(input.span(), "expected a unit", "expected a unit here", UNIT_HELP)),
    }
}

/// `n`, `-n` or `(-n)` after `^`.
fn parse_exponent(input: ParseStream, cx: &Cx) -> PResult<(i32, Span)> {
    let start = input.span();
    let body = |input: ParseStream| -> PResult<(i32, proc_macro2::Span)> {
        let neg = input.peek(Token![-]);
        if neg {
            input.parse::<Token![-]>()?;
        }
        let lit: LitInt = input.parse().map_err(|_| {
            fail(
                input.span(),
                "expected an integer exponent after `^`",
                "expected an integer",
                "exponents are integers, e.g. `^2` or `^-1`",
            )
        })?;
        if !lit.suffix().is_empty() {
            return Err(fail(lit.span(), "numeric suffixes are not allowed", "suffix", "write the plain integer"));
        }
        let n: i32 = lit
            .base10_parse()
            .map_err(|_| fail(lit.span(), "exponent out of range", "too large", "use an exponent between -1000 and 1000"))?;
        if n.abs() > 1000 {
            return Err(fail(lit.span(), "exponent out of range", "too large", "use an exponent between -1000 and 1000"));
        }
        Ok((if neg { -n } else { n }, lit.span()))
    };
    let (n, end) = if input.peek(syn::token::Paren) {
        let (p, inner) = parens(input)?;
        let (n, _) = body(&inner)?;
        (n, p.span.close())
    } else {
        body(input)?
    };
    Ok((n, cx.sp(start).join(cx.sp(end))))
}

fn nested<T>(cx: &Cx, input: ParseStream, f: impl FnOnce(ParseStream) -> PResult<T>) -> PResult<T> {
    let d = cx.depth.get() + 1;
    if d > MAX_DEPTH {
        return Err(fail(
            input.span(),
            "expression nested too deeply",
            "too deep",
            format!("use at most {MAX_DEPTH} levels of parentheses; name parts with `let`"),
        ));
    }
    cx.depth.set(d);
    let r = f(input);
    cx.depth.set(d - 1);
    r
}

/// Parses a standalone expression (e.g. a parameter relation given by a tool or a test).
pub fn parse_standalone_expr(file: &SourceFile, tokens: TokenStream) -> Result<Expr, Vec<Diagnostic>> {
    let cx = Cx { file, depth: Cell::new(0) };
    let r = run(tokens, |input| {
        let e = parse_expr(input, &cx)?;
        if !input.is_empty() {
            return Err(fail(input.span(), "unexpected token after the expression", "expected the end", EXPR_HELP));
        }
        Ok(e)
    });
    r.map_err(|e| vec![to_diagnostic(e, file, file.end_span())])
}

/// Parses a standalone unit as a model writes it (`N*m/rad`, `kg*m^2`): kernels carry
/// units as text, and tools compare them as dimensions.
pub fn parse_standalone_unit(file: &SourceFile, tokens: TokenStream) -> Result<Unit, Vec<Diagnostic>> {
    let cx = Cx { file, depth: Cell::new(0) };
    let r = run(tokens, |input| {
        let u = parse_unit(input, &cx)?;
        if !input.is_empty() {
            return Err(fail(input.span(), "unexpected token after the unit", "expected the end", UNIT_HELP));
        }
        Ok(u)
    });
    r.map_err(|e| vec![to_diagnostic(e, file, file.end_span())])
}

/// `term (('+' | '-') term)*`, as one [`ExprKind::Chain`].
fn parse_expr(input: ParseStream, cx: &Cx) -> PResult<Expr> {
    let first = parse_term(input, cx)?;
    let mut rest = Vec::new();
    loop {
        let op = if input.peek(Token![+]) {
            (BinOp::Add, cx.sp(input.parse::<Token![+]>()?.span))
        } else if input.peek(Token![-]) && !input.peek(Token![->]) {
            (BinOp::Sub, cx.sp(input.parse::<Token![-]>()?.span))
        } else {
            return Ok(chain(first, rest));
        };
        rest.push((op.0, op.1, parse_term(input, cx)?));
    }
}

/// `unary (('*' | '/') unary)*`, as one [`ExprKind::Chain`].
fn parse_term(input: ParseStream, cx: &Cx) -> PResult<Expr> {
    let first = parse_unary(input, cx)?;
    let mut rest = Vec::new();
    loop {
        let op = if input.peek(Token![*]) {
            (BinOp::Mul, cx.sp(input.parse::<Token![*]>()?.span))
        } else if input.peek(Token![/]) {
            (BinOp::Div, cx.sp(input.parse::<Token![/]>()?.span))
        } else {
            return Ok(chain(first, rest));
        };
        rest.push((op.0, op.1, parse_unary(input, cx)?));
    }
}

/// One operand stays itself; several become a chain spanning all of them.
fn chain(first: Expr, rest: Vec<(BinOp, Span, Expr)>) -> Expr {
    match rest.last() {
        None => first,
        Some((_, _, last)) => {
            let span = first.span.join(last.span);
            Expr { kind: ExprKind::Chain(Box::new(first), rest), span }
        }
    }
}

/// `'-' unary | power`
fn parse_unary(input: ParseStream, cx: &Cx) -> PResult<Expr> {
    if input.peek(Token![-]) {
        let minus = cx.sp(input.parse::<Token![-]>()?.span);
        let inner = nested(cx, input, |i| parse_unary(i, cx))?;
        let span = minus.join(inner.span);
        return Ok(Expr { kind: ExprKind::Neg(Box::new(inner)), span });
    }
    let base = parse_atom(input, cx)?;
    if input.peek(Token![^]) {
        input.parse::<Token![^]>()?;
        let (n, span) = parse_exponent(input, cx)?;
        let span = base.span.join(span);
        return Ok(Expr { kind: ExprKind::Pow(Box::new(base), n), span });
    }
    Ok(base)
}

const EXPR_HELP: &str =
    "expressions combine names and numbers with `+ - * /`, integer powers `^n`, parentheses, `der(…)`, `sin(…)`, `cos(…)` and `sqrt(…)`";

/// The language's function names as syn keywords: a call is recognised by its tokens
/// (`sin` followed by parentheses), not by comparing identifier text.
mod kw {
    syn::custom_keyword!(sin);
    syn::custom_keyword!(cos);
    syn::custom_keyword!(sqrt);
    syn::custom_keyword!(der);
}

/// The function of a call `sin(…)`, `cos(…)` or `sqrt(…)` starting here, if any.
fn peek_func(input: ParseStream) -> Option<Func> {
    if !input.peek2(syn::token::Paren) {
        return None;
    }
    if input.peek(kw::sin) {
        Some(Func::Sin)
    } else if input.peek(kw::cos) {
        Some(Func::Cos)
    } else if input.peek(kw::sqrt) {
        Some(Func::Sqrt)
    } else {
        None
    }
}

fn parse_atom(input: ParseStream, cx: &Cx) -> PResult<Expr> {
    if input.peek(syn::token::Paren) {
        let (p, inner) = parens(input)?;
        if inner.is_empty() {
            return Err(fail(p.span.join(), "empty parentheses", "expected an expression inside", EXPR_HELP));
        }
        let e = nested(cx, &inner, |i| parse_expr(i, cx))?;
        if !inner.is_empty() {
            return Err(fail(inner.span(), "unexpected token in expression", "expected an operator or `)`", EXPR_HELP));
        }
        return Ok(Expr { kind: e.kind, span: cx.sp(p.span.join()) });
    }
    if input.peek(LitInt) || input.peek(LitFloat) {
        let (digits, suffix, span) = if input.peek(LitInt) {
            let l: LitInt = input.parse()?;
            (l.base10_digits().to_string(), l.suffix().to_string(), l.span())
        } else {
            let l: LitFloat = input.parse()?;
            (l.base10_digits().to_string(), l.suffix().to_string(), l.span())
        };
        if !suffix.is_empty() {
            return Err(fail(
                span,
                format!("numeric suffix `{suffix}` is not allowed"),
                "suffix",
                "numbers are exact rationals: write `2`, `0.5` or `1e-3` without a type suffix",
            ));
        }
        let q = Rational::parse_decimal(&digits).map_err(|_| {
            fail(
                span,
                "number too large or too precise for exact arithmetic",
                "out of range",
                "numbers must fit a 128-bit exact fraction; use a parameter for very large or small values",
            )
        })?;
        return Ok(Expr { kind: ExprKind::Number(q), span: cx.sp(span) });
    }
    if let Some(func) = peek_func(input) {
        let head = Ident::parse_any(input)?;
        let text = head.to_string();
        let (p, inner) = parens(input)?;
        if inner.is_empty() {
            return Err(fail(p.span.join(), format!("empty `{text}()`"), "expected an angle inside", EXPR_HELP));
        }
        let arg = nested(cx, &inner, |i| parse_expr(i, cx))?;
        if !inner.is_empty() {
            return Err(fail(inner.span(), "unexpected token", format!("`{text}` takes one argument"), EXPR_HELP));
        }
        let span = cx.sp(head.span()).join(cx.sp(p.span.close()));
        return Ok(Expr { kind: ExprKind::Call(func, Box::new(arg)), span });
    }
    if input.peek(kw::der) && input.peek2(syn::token::Paren) {
        let head = input.parse::<kw::der>()?;
        let (p, inner) = parens(input)?;
        if inner.is_empty() {
            return Err(fail(
                p.span.join(),
                "empty `der()`",
                "expected a combination inside",
                "write `der(y)` for the rate of a coordinate, e.g. `der(y_sf + a/2*psi_sf)`",
            ));
        }
        let e = nested(cx, &inner, |i| parse_expr(i, cx))?;
        if !inner.is_empty() {
            return Err(fail(inner.span(), "unexpected token in `der()`", "expected an operator or `)`", EXPR_HELP));
        }
        let span = cx.sp(head.span).join(cx.sp(p.span.close()));
        return Ok(Expr { kind: ExprKind::Der(Box::new(e)), span });
    }
    if input.peek(Ident::peek_any) {
        let ident = input.fork().call(Ident::parse_any)?;
        let text = ident.to_string();
        if DSL_KEYWORDS.contains(&text.as_str()) || text.starts_with("r#") || text == "_" {
            return Err(fail(ident.span(), format!("expected an expression, found `{text}`"), "expected a name or a number", EXPR_HELP));
        }
        Ident::parse_any(input)?;
        return Ok(Expr { kind: ExprKind::Name(text), span: cx.sp(ident.span()) });
    }
    let found = match input.cursor().token_tree() {
        Some((TokenTree::Group(g), _)) if g.delimiter() == Delimiter::Brace => "`{`".to_string(),
        Some((t, _)) => format!("`{t}`"),
        None => "the end of the statement".to_string(),
    };
    Err(fail(input.span(), format!("expected an expression, found {found}"), "expected a name, a number or `(`", EXPR_HELP))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_statement_keyword_is_reserved_and_named_in_the_help() {
        let help = statement_help();
        for s in STATEMENTS {
            assert!(DSL_KEYWORDS.contains(&s.keyword), "`{}` can name a symbol", s.keyword);
            assert!(help.contains(&format!("`{}`", s.keyword)), "{help}");
        }
        assert_eq!(
            help,
            "statements are `param`, `coord`, `input`, `let`, `mass`, `spring`, `damper`, `force`, `friction`, `require`, `body`, `point`, `potential`, `load` and `output`, each ending with `;`"
        );
    }
}
