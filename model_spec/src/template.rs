//! Components: a part written once and instantiated with predictable names.
//!
//! ```text
//! component truck(s) {
//!     body bolster$s: mass m_b, inertia (0, 0, J_b$s), free (y = y_b$s, yaw = psi_b$s);
//!     spring K_l$s between bolster$s and ground along y;
//! }
//! use truck(f);   // y_bf, psi_bf, K_lf …
//! use truck(a);
//! ```
//!
//! Expansion is textual, on the tokens of the model body, before parsing: `name$p` becomes
//! the name with the argument of parameter `p` appended, and `$p` alone the argument; a
//! `use` is replaced by the component's body so substituted. The substituted tokens keep
//! the spans of the component's text, so an error inside an instance points at the line
//! of the component that produced it. Components may use other components, to a bounded
//! depth (a cycle is an error, not a hang).

use proc_macro2::{Delimiter, Group, Ident, Span, TokenStream, TokenTree};
use std::collections::HashMap;

/// Deepest nesting of `use` inside components.
const MAX_DEPTH: usize = 8;

/// Most tokens the expansion may produce: a component that uses another one a hundred
/// times, eight deep, would otherwise expand without bound.
const MAX_TOKENS: usize = 1 << 21;

/// An error of the expansion: where, message, label, help.
pub(crate) type TemplateError = (Span, String, String, String);

struct Component {
    params: Vec<String>,
    body: TokenStream,
}

/// Expands the components of a model body; a body without them comes back unchanged.
pub(crate) fn expand(body: TokenStream) -> Result<TokenStream, TemplateError> {
    let tokens: Vec<TokenTree> = body.into_iter().collect();
    let has = |w: &str| tokens.iter().any(|t| matches!(t, TokenTree::Ident(i) if i == w));
    if !has("component") && !has("use") {
        return Ok(tokens.into_iter().collect());
    }
    let (rest, components) = collect(tokens)?;
    let mut budget = MAX_TOKENS;
    instantiate(rest, &components, 0, &mut budget)
}

/// Token trees in a stream, groups counted with their contents.
fn size(stream: &TokenStream) -> usize {
    stream.clone().into_iter().map(|t| if let TokenTree::Group(g) = &t { 1 + size(&g.stream()) } else { 1 }).sum()
}

/// Takes the `component NAME(PARAMS) { … }` definitions out of the token list.
fn collect(tokens: Vec<TokenTree>) -> Result<(Vec<TokenTree>, HashMap<String, Component>), TemplateError> {
    let mut out = Vec::new();
    let mut components = HashMap::new();
    let mut i = 0;
    while i < tokens.len() {
        if matches!(&tokens[i], TokenTree::Ident(w) if w == "component") {
            let kw = tokens[i].span();
            let help = "write `component NAME(p, q) { … }` and instantiate it with `use NAME(x, y);`";
            let name = match tokens.get(i + 1) {
                Some(TokenTree::Ident(n)) => n.to_string(),
                _ => return Err((kw, "expected a component name".into(), "after `component`".into(), help.into())),
            };
            let params = match tokens.get(i + 2) {
                Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Parenthesis => names(g.stream())?,
                _ => return Err((kw, format!("component `{name}` needs its parameters in `( … )`"), "expected `(`".into(), help.into())),
            };
            let body = match tokens.get(i + 3) {
                Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => g.stream(),
                _ => return Err((kw, format!("component `{name}` needs a body in `{{ … }}`"), "expected `{`".into(), help.into())),
            };
            if components.insert(name.clone(), Component { params, body }).is_some() {
                return Err((kw, format!("component `{name}` is defined twice"), "second definition".into(), "rename one".into()));
            }
            i += 4;
            continue;
        }
        out.push(tokens[i].clone());
        i += 1;
    }
    Ok((out, components))
}

/// `a, b, c` as names.
fn names(stream: TokenStream) -> Result<Vec<String>, TemplateError> {
    let mut out = Vec::new();
    for t in stream {
        match t {
            TokenTree::Ident(i) => out.push(i.to_string()),
            TokenTree::Punct(p) if p.as_char() == ',' => {}
            other => {
                return Err((
                    other.span(),
                    format!("`{other}` is not a parameter name"),
                    "expected a name".into(),
                    "parameters are names: `(side, n)`".into(),
                ));
            }
        }
    }
    Ok(out)
}

/// `a, 12, -l/2` as arguments, each the tokens between commas.
fn arguments(stream: TokenStream) -> Vec<Vec<TokenTree>> {
    let mut out = vec![Vec::new()];
    for t in stream {
        match &t {
            TokenTree::Punct(p) if p.as_char() == ',' => out.push(Vec::new()),
            _ => out.last_mut().map_or((), |a| a.push(t.clone())),
        }
    }
    if out.len() == 1 && out[0].is_empty() {
        out.clear();
    }
    out
}

/// Replaces every `use NAME(ARGS);` in `tokens` by the component's substituted body.
fn instantiate(
    tokens: Vec<TokenTree>,
    components: &HashMap<String, Component>,
    depth: usize,
    budget: &mut usize,
) -> Result<TokenStream, TemplateError> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        if matches!(&tokens[i], TokenTree::Ident(w) if w == "use") {
            let kw = tokens[i].span();
            let help = "write `use NAME(arguments);` for a component defined with `component NAME(…) { … }`";
            let (name, span) = match tokens.get(i + 1) {
                Some(TokenTree::Ident(n)) => (n.to_string(), n.span()),
                _ => return Err((kw, "expected a component name after `use`".into(), "here".into(), help.into())),
            };
            let Some(c) = components.get(&name) else {
                let mut known: Vec<&String> = components.keys().collect();
                known.sort();
                let known: Vec<String> = known.iter().map(|k| format!("`{k}`")).collect();
                let help = if known.is_empty() { help.to_string() } else { format!("the components are {}", known.join(", ")) };
                return Err((span, format!("unknown component `{name}`"), "not defined".into(), help));
            };
            let args = match tokens.get(i + 2) {
                Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Parenthesis => arguments(g.stream()),
                _ => return Err((span, format!("`use {name}` needs its arguments in `( … )`"), "expected `(`".into(), help.into())),
            };
            if !matches!(tokens.get(i + 3), Some(TokenTree::Punct(p)) if p.as_char() == ';') {
                return Err((span, "expected `;` after `use …( … )`".into(), "here".into(), help.into()));
            }
            if args.len() != c.params.len() {
                return Err((
                    span,
                    format!("component `{name}` takes {} argument(s), {} given", c.params.len(), args.len()),
                    "wrong number of arguments".into(),
                    format!("its parameters are ({})", c.params.join(", ")),
                ));
            }
            if depth >= MAX_DEPTH {
                return Err((
                    span,
                    format!("components nested more than {MAX_DEPTH} deep (a cycle?)"),
                    "here".into(),
                    "a component must not use itself".into(),
                ));
            }
            let map: HashMap<&str, &[TokenTree]> = c.params.iter().map(String::as_str).zip(args.iter().map(Vec::as_slice)).collect();
            let n = size(&c.body);
            if n > *budget {
                return Err((
                    span,
                    format!("the components expand to more than {MAX_TOKENS} tokens"),
                    "here".into(),
                    "use fewer or smaller instances".into(),
                ));
            }
            *budget -= n;
            let body = substitute(c.body.clone(), &map)?;
            out.extend(instantiate(body.into_iter().collect(), components, depth + 1, budget)?);
            i += 4;
            continue;
        }
        out.push(tokens[i].clone());
        i += 1;
    }
    Ok(out.into_iter().collect())
}

/// `name$p` → name + argument, `$p` → the argument, inside groups too.
fn substitute(stream: TokenStream, map: &HashMap<&str, &[TokenTree]>) -> Result<TokenStream, TemplateError> {
    let tokens: Vec<TokenTree> = stream.into_iter().collect();
    let mut out: Vec<TokenTree> = Vec::new();
    // Where the last splice into a name ended: a `$` right there splices into the same
    // name again (`y_w$t$a`), though the name's token keeps the span of its first part.
    let mut spliced_to: Option<Span> = None;
    let mut i = 0;
    while i < tokens.len() {
        match &tokens[i] {
            TokenTree::Punct(p) if p.as_char() == '$' => {
                let Some(TokenTree::Ident(param)) = tokens.get(i + 1) else {
                    return Err((
                        p.span(),
                        "`$` must be followed by a component parameter".into(),
                        "here".into(),
                        "write `name$param`".into(),
                    ));
                };
                let Some(arg) = map.get(param.to_string().as_str()) else {
                    return Err((
                        param.span(),
                        format!("`{param}` is not a parameter of this component"),
                        "unknown parameter".into(),
                        "splice a parameter of the component: `name$param`".into(),
                    ));
                };
                // Glued to a preceding name (no space between): a suffix, one token.
                let glued = matches!(out.last(), Some(TokenTree::Ident(prev)) if adjacent(prev.span(), p.span()) || spliced_to.is_some_and(|end| adjacent(end, p.span())));
                if glued && let Some(TokenTree::Ident(prev)) = out.pop() {
                    let arg_text = match arg {
                        [one] => one.to_string(),
                        _ => String::new(),
                    };
                    if arg_text.is_empty() || !arg_text.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                        return Err((
                            param.span(),
                            format!("the argument of `{param}` cannot be spliced into a name"),
                            "not a name or a whole number".into(),
                            "arguments spliced into names are names or whole numbers: `use truck(f);`, `use wheelset(1);`".into(),
                        ));
                    }
                    if prev.to_string().starts_with("r#") {
                        return Err((prev.span(), "raw identifiers are not allowed".into(), "raw identifier".into(), "rename it".into()));
                    }
                    let text = format!("{prev}{arg_text}");
                    out.push(TokenTree::Ident(Ident::new(&text, prev.span().join(param.span()).unwrap_or(prev.span()))));
                    spliced_to = Some(param.span());
                } else if let [one] = arg {
                    spliced_to = None;
                    let mut t = one.clone();
                    t.set_span(param.span());
                    out.push(t);
                } else {
                    spliced_to = None;
                    // An expression argument stands in parentheses: `($x, 0, 0)` with x = -l/2.
                    let mut g = Group::new(Delimiter::Parenthesis, arg.iter().cloned().collect());
                    g.set_span(param.span());
                    out.push(TokenTree::Group(g));
                }
                i += 2;
            }
            TokenTree::Group(g) => {
                spliced_to = None;
                let mut ng = Group::new(g.delimiter(), substitute(g.stream(), map)?);
                ng.set_span(g.span());
                out.push(TokenTree::Group(ng));
                i += 1;
            }
            t => {
                spliced_to = None;
                out.push(t.clone());
                i += 1;
            }
        }
    }
    Ok(out.into_iter().collect())
}

/// Does `b` start where `a` ends (no space between)?
fn adjacent(a: Span, b: Span) -> bool {
    let (e, s) = (a.end(), b.start());
    e.line == s.line && e.column == s.column
}
