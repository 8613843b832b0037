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
    /// Per line: `None` when the line is ASCII (byte = column), else the byte offset of
    /// each of its characters from the line start. Converting a token's column is then
    /// O(1) however long the line, so a megabyte-long line of tokens stays linear.
    char_offsets: Vec<Option<Vec<u32>>>,
}

impl SourceFile {
    /// Indexes `text`, to be reported as `name`.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let char_offsets = line_starts
            .iter()
            .enumerate()
            .map(|(k, &start)| {
                let end = line_starts.get(k + 1).map_or(text.len(), |&e| e - 1);
                let line = &text[start..end];
                (!line.is_ascii()).then(|| line.char_indices().map(|(i, _)| i as u32).collect())
            })
            .collect();
        SourceFile { name: name.into(), text, line_starts, char_offsets }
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
        let k = line.saturating_sub(1);
        let Some(&start) = self.line_starts.get(k) else {
            return self.text.len();
        };
        let line_len = self.line_starts.get(k + 1).map_or(self.text.len(), |&e| e - 1) - start;
        let byte = match &self.char_offsets[k] {
            None => column.min(line_len),
            Some(offsets) => offsets.get(column).map_or(line_len, |&b| b as usize),
        };
        start + byte
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        let col = match &self.char_offsets[line - 1] {
            None => offset - start,
            Some(offsets) => offsets.partition_point(|&b| (b as usize) < offset - start),
        };
        (line, col + 1)
    }

    /// Does the span start or end on a line longer than [`MAX_LINE_CHARS`] bytes?
    fn on_long_line(&self, s: Span) -> bool {
        [s.lo, s.hi].iter().any(|&b| {
            let k = self.line_col(b).0 - 1;
            let end = self.line_starts.get(k + 1).map_or(self.text.len(), |&e| e - 1);
            end - self.line_starts[k] > MAX_LINE_CHARS
        })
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

    /// The codespan form, with the byte ranges of [`Diagnostic::spans`] in the rendered text.
    fn to_codespan(&self, ranges: Vec<std::ops::Range<usize>>) -> CsDiagnostic<()> {
        let base = match self.severity {
            Severity::Error => CsDiagnostic::error(),
            Severity::Warning => CsDiagnostic::warning(),
        };
        let mut ranges = ranges.into_iter();
        let mut labels = vec![Label::primary((), ranges.next().unwrap_or_default()).with_message(&self.label)];
        labels.extend(self.secondary.iter().zip(ranges).map(|((_, m), r)| Label::secondary((), r).with_message(m)));
        let notes = self.help.iter().map(|h| format!("help: {h}")).collect();
        base.with_message(&self.message).with_labels(labels).with_notes(notes)
    }

    /// Every span it points at, primary first.
    fn spans(&self) -> impl Iterator<Item = Span> + '_ {
        std::iter::once(self.span).chain(self.secondary.iter().map(|(s, _)| *s))
    }
}

/// Most diagnostics rendered per report; the rest are counted in one closing line, so
/// 20,000 errors on one line cost the same to show as 50.
pub const MAX_RENDERED: usize = 50;

/// Longest source line shown whole. A label on a longer line is shown in a window of
/// about this many characters around it, with its true line and column.
pub const MAX_LINE_CHARS: usize = 240;

/// Characters of context kept on each side of a label in a window.
const WINDOW_CONTEXT: usize = 60;

/// Longest part of one label shown in a window; a longer label is cut.
const WINDOW_LABEL: usize = 100;

/// One line of an [`Excerpt`].
#[derive(Debug)]
struct ExcerptLine {
    /// Byte range of the line in the excerpt text, newline included.
    range: std::ops::Range<usize>,
    /// 0-based line in the real file.
    real_line: usize,
    /// The real byte offset shown at excerpt byte `shown`.
    real_lo: usize,
    /// Excerpt byte where the window's own text begins (after a leading `…`).
    shown: usize,
}

/// A diagnostic's labels on long lines, each cut to a window, rendered by codespan with
/// the real line and column numbers (through [`Files`]).
#[derive(Debug)]
struct Excerpt<'a> {
    file: &'a SourceFile,
    text: String,
    lines: Vec<ExcerptLine>,
}

impl<'a> Excerpt<'a> {
    /// One excerpt line per span; returns the excerpt and each span's range in it.
    fn new(file: &'a SourceFile, spans: &[Span]) -> (Excerpt<'a>, Vec<std::ops::Range<usize>>) {
        let t = file.text();
        let floor = |mut i: usize| {
            while !t.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let back = |i: usize, n: usize| floor(t[..i].char_indices().rev().nth(n.saturating_sub(1)).map_or(0, |(b, _)| b));
        let fwd = |i: usize, n: usize, end: usize| t[i..end].char_indices().nth(n).map_or(end, |(b, _)| i + b);
        let mut order: Vec<usize> = (0..spans.len()).collect();
        order.sort_by_key(|&k| (spans[k].lo, k));
        let mut ex = Excerpt { file, text: String::new(), lines: Vec::new() };
        let mut ranges = vec![0..0; spans.len()];
        for k in order {
            let sp = spans[k];
            let lo = floor(sp.lo.min(t.len()));
            let (line, _) = file.line_col(lo);
            let line_start = file.line_starts[line - 1];
            let line_end = file.line_starts.get(line).map_or(t.len(), |&e| e - 1);
            let hi = floor(sp.hi.clamp(lo, line_end.max(lo)));
            let hi = hi.min(fwd(lo, WINDOW_LABEL, line_end.max(lo)));
            let w_lo = back(lo, WINDOW_CONTEXT).max(line_start);
            let w_hi = fwd(hi, WINDOW_CONTEXT, line_end.max(hi));
            let start = ex.text.len();
            if w_lo > line_start {
                ex.text.push('…');
            }
            let shown = ex.text.len();
            ex.text.push_str(&t[w_lo..w_hi]);
            if w_hi < line_end {
                ex.text.push('…');
            }
            ex.text.push('\n');
            ranges[k] = shown + (lo - w_lo)..shown + (hi - w_lo);
            ex.lines.push(ExcerptLine { range: start..ex.text.len(), real_line: line - 1, real_lo: w_lo, shown });
        }
        (ex, ranges)
    }

    fn line(&self, id: usize) -> Result<&ExcerptLine, codespan_reporting::files::Error> {
        self.lines.get(id).ok_or(codespan_reporting::files::Error::LineTooLarge { given: id, max: self.lines.len() })
    }
}

impl<'a> codespan_reporting::files::Files<'a> for Excerpt<'a> {
    type FileId = ();
    type Name = &'a str;
    type Source = &'a str;

    fn name(&'a self, (): ()) -> Result<&'a str, codespan_reporting::files::Error> {
        Ok(self.file.name())
    }

    fn source(&'a self, (): ()) -> Result<&'a str, codespan_reporting::files::Error> {
        Ok(&self.text)
    }

    fn line_index(&'a self, (): (), byte_index: usize) -> Result<usize, codespan_reporting::files::Error> {
        Ok(self.lines.partition_point(|l| l.range.end <= byte_index).min(self.lines.len().saturating_sub(1)))
    }

    fn line_number(&'a self, (): (), line_index: usize) -> Result<usize, codespan_reporting::files::Error> {
        Ok(self.line(line_index)?.real_line + 1)
    }

    fn column_number(&'a self, (): (), line_index: usize, byte_index: usize) -> Result<usize, codespan_reporting::files::Error> {
        let l = self.line(line_index)?;
        let real = l.real_lo + byte_index.saturating_sub(l.shown);
        Ok(self.file.line_col(real.min(self.file.text().len())).1)
    }

    fn line_range(&'a self, (): (), line_index: usize) -> Result<std::ops::Range<usize>, codespan_reporting::files::Error> {
        Ok(self.line(line_index)?.range.clone())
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
        let mut out = String::new();
        self.render(&mut Sink::Text(&mut out));
        out
    }

    /// Writes to standard error, in colour only when it is a terminal.
    pub fn eprint(&self) {
        use term::termcolor::{ColorChoice, StandardStream};
        if std::io::stderr().is_terminal() {
            let mut w = StandardStream::stderr(ColorChoice::Auto);
            self.render(&mut Sink::Color(&mut w));
        } else {
            eprint!("{}", self.render_plain());
        }
    }

    /// The first [`MAX_RENDERED`] diagnostics in full, then a count of the rest.
    fn render(&self, sink: &mut Sink<'_>) {
        let simple = SimpleFile::new(self.file.name(), self.file.text());
        let shown = self.diagnostics.len().min(MAX_RENDERED);
        for d in &self.diagnostics[..shown] {
            let spans: Vec<Span> = d.spans().collect();
            let r = if spans.iter().any(|s| self.file.on_long_line(*s)) {
                let (excerpt, ranges) = Excerpt::new(&self.file, &spans);
                sink.emit(&excerpt, &d.to_codespan(ranges))
            } else {
                sink.emit(&simple, &d.to_codespan(spans.iter().map(|s| s.lo..s.hi).collect()))
            };
            if r.is_err() {
                sink.line(&format!("{}: {}: {}", self.location(d), severity_word(d.severity), d.message));
            }
        }
        let rest = &self.diagnostics[shown..];
        if !rest.is_empty() {
            let errors = rest.iter().filter(|d| d.is_error()).count();
            sink.line(&format!(
                "note: {errors} more errors and {} more warnings are not shown; fix the ones above and run again",
                rest.len() - errors
            ));
        }
    }
}

/// Where a report is rendered: plain text, or a colour terminal.
enum Sink<'w> {
    Text(&'w mut String),
    Color(&'w mut term::termcolor::StandardStream),
}

impl Sink<'_> {
    fn emit<'f, F: codespan_reporting::files::Files<'f, FileId = ()>>(
        &mut self,
        files: &'f F,
        d: &CsDiagnostic<()>,
    ) -> Result<(), codespan_reporting::files::Error> {
        let config = term::Config::default();
        match self {
            Sink::Text(s) => term::emit_to_string(s, &config, files, d),
            Sink::Color(w) => term::emit_to_write_style(*w, &config, files, d),
        }
    }

    fn line(&mut self, text: &str) {
        match self {
            Sink::Text(s) => {
                s.push_str(text);
                s.push('\n');
            }
            Sink::Color(_) => eprintln!("{text}"),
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
