//! Located diagnostics for `.eom` files, rendered with codespan-reporting.
//!
//! Every error carries a byte span into the source, a message saying what is
//! wrong, labels on the offending tokens, and a `help` saying how to fix it.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label};
use codespan_reporting::files::SimpleFile;
use codespan_reporting::term;
use std::fmt;
use std::io::IsTerminal;

/// A half-open byte range `lo..hi` into one source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// First byte.
    pub lo: usize,
    /// One past the last byte.
    pub hi: usize,
}

impl Span {
    /// `lo..hi`.
    pub fn new(lo: usize, hi: usize) -> Span {
        Span { lo, hi: hi.max(lo) }
    }

    /// The smallest span covering both.
    pub fn join(self, o: Span) -> Span {
        Span::new(self.lo.min(o.lo), self.hi.max(o.hi))
    }
}

/// A source file: its name, text and line index.
#[derive(Debug, Clone)]
pub struct SourceFile {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    /// Indexes `text`, to be reported as `name`.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        SourceFile { name: name.into(), text, line_starts }
    }

    /// The name used in reports.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The full text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The empty span just past the last character that is not whitespace
    /// (where "unexpected end of input" belongs).
    pub fn end_span(&self) -> Span {
        let end = self.text.trim_end().len();
        Span::new(end, end)
    }

    /// Byte offset of a 1-based line and a 0-based column counted in characters,
    /// as proc-macro2 reports them. Out-of-range positions clamp to the text.
    pub fn offset(&self, line: usize, column: usize) -> usize {
        let Some(&start) = self.line_starts.get(line.saturating_sub(1)) else {
            return self.text.len();
        };
        let line_text = &self.text[start..];
        let line_end = line_text.find('\n').unwrap_or(line_text.len());
        let byte = line_text[..line_end].char_indices().nth(column).map_or(line_end, |(i, _)| i);
        start + byte
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        let col = self.text.get(start..offset).map_or(0, |s| s.chars().count());
        (line, col + 1)
    }

    /// Converts a proc-macro2 span of a token lexed from this file.
    pub fn span_of(&self, s: proc_macro2::Span) -> Span {
        let (a, b) = (s.start(), s.end());
        Span::new(self.offset(a.line, a.column), self.offset(b.line, b.column))
    }
}

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The model is rejected.
    Error,
    /// The model is accepted, but probably not what was meant.
    Warning,
}

/// One located message about a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// What is wrong, in one line.
    pub message: String,
    /// Where.
    pub span: Span,
    /// Text under the primary underline.
    pub label: String,
    /// Further places, each with its own text.
    pub secondary: Vec<(Span, String)>,
    /// How to fix it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// An error at `span`.
    pub fn error(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Error, message: message.into(), span, label: String::new(), secondary: Vec::new(), help: None }
    }

    /// A warning at `span`.
    pub fn warning(span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic { severity: Severity::Warning, ..Diagnostic::error(span, message) }
    }

    /// Sets the primary label.
    pub fn with_label(mut self, label: impl Into<String>) -> Diagnostic {
        self.label = label.into();
        self
    }

    /// Adds a secondary label.
    pub fn with_secondary(mut self, span: Span, label: impl Into<String>) -> Diagnostic {
        self.secondary.push((span, label.into()));
        self
    }

    /// Sets the fix.
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    /// Is this an error?
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    fn to_codespan(&self) -> CsDiagnostic<()> {
        let base = match self.severity {
            Severity::Error => CsDiagnostic::error(),
            Severity::Warning => CsDiagnostic::warning(),
        };
        let mut labels = vec![Label::primary((), self.span.lo..self.span.hi).with_message(&self.label)];
        labels.extend(self.secondary.iter().map(|(s, m)| Label::secondary((), s.lo..s.hi).with_message(m)));
        let notes = self.help.iter().map(|h| format!("help: {h}")).collect();
        base.with_message(&self.message).with_labels(labels).with_notes(notes)
    }
}

/// The diagnostics of one source file, renderable as text.
#[derive(Debug, Clone)]
pub struct Report {
    /// The file they are about.
    pub file: SourceFile,
    /// In source order, errors and warnings interleaved.
    pub diagnostics: Vec<Diagnostic>,
}

impl Report {
    /// Any error among them?
    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }

    /// Only the errors.
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.diagnostics.iter().filter(|d| d.is_error())
    }

    /// `file:line:col` of a diagnostic's primary span.
    pub fn location(&self, d: &Diagnostic) -> String {
        let (l, c) = self.file.line_col(d.span.lo);
        format!("{}:{l}:{c}", self.file.name())
    }

    /// Plain-text rendering (no colour codes), as used in files, snapshots and pipes.
    pub fn render_plain(&self) -> String {
        let file = SimpleFile::new(self.file.name(), self.file.text());
        let config = term::Config::default();
        let mut out = String::new();
        for d in &self.diagnostics {
            // Writing to a String cannot fail for in-range spans; spans are clamped on creation.
            if term::emit_to_string(&mut out, &config, &file, &d.to_codespan()).is_err() {
                out.push_str(&format!("{}: {}: {}\n", self.location(d), severity_word(d.severity), d.message));
            }
        }
        out
    }

    /// Writes to standard error, in colour only when it is a terminal.
    pub fn eprint(&self) {
        use term::termcolor::{ColorChoice, StandardStream};
        if std::io::stderr().is_terminal() {
            let file = SimpleFile::new(self.file.name(), self.file.text());
            let config = term::Config::default();
            let mut w = StandardStream::stderr(ColorChoice::Auto);
            for d in &self.diagnostics {
                if term::emit_to_write_style(&mut w, &config, &file, &d.to_codespan()).is_err() {
                    eprintln!("{}: {}", self.location(d), d.message);
                }
            }
        } else {
            eprint!("{}", self.render_plain());
        }
    }
}

fn severity_word(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render_plain())
    }
}

impl std::error::Error for Report {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_and_positions_round_trip() {
        let f = SourceFile::new("x.eom", "ab\nçd e\n");
        assert_eq!(f.offset(2, 0), 3);
        assert_eq!(f.offset(2, 1), 5); // 'ç' is two bytes
        assert_eq!(f.line_col(5), (2, 2));
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.offset(99, 0), f.text().len());
        assert_eq!(f.end_span(), Span::new(8, 8));
    }

    #[test]
    fn plain_rendering_has_location_and_help() {
        let f = SourceFile::new("x.eom", "param a: q;\n");
        let r = Report {
            file: f,
            diagnostics: vec![Diagnostic::error(Span::new(9, 10), "unknown unit `q`").with_label("here").with_help("use kg")],
        };
        let text = r.render_plain();
        assert!(text.contains("x.eom:1:10"), "{text}");
        assert!(text.contains("help: use kg"), "{text}");
        assert!(!text.contains('\u{1b}'), "no colour codes in plain text");
    }
}
