//! A command's result as people and spreadsheets read it: one [`Report`] — a title,
//! summary fields and tables whose columns carry units — rendered as an aligned text
//! table or as CSV. (JSON is the result's typed view, [`crate::render`].) Commands build
//! reports and never format numbers themselves, so both formats of every command have
//! units, the same rounding rules, and the same refusal to print a non-finite number.

pub use crate::args::Format;
use std::fmt::Write;

/// One cell of a table or one summary value.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number in the column's unit.
    Num(f64),
    /// A count or an index (mode number).
    Int(i64),
    /// Text (a name, a mode description).
    Text(String),
    /// No value (e.g. no critical speed in the range): empty in CSV, null in JSON.
    Empty(String),
}

impl From<f64> for Cell {
    fn from(x: f64) -> Cell {
        Cell::Num(x)
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Cell {
        Cell::Text(s.into())
    }
}

impl From<String> for Cell {
    fn from(s: String) -> Cell {
        Cell::Text(s)
    }
}

/// A column: its key (CSV header and JSON field) and unit ("" for none).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// `frequency_hz`, `z_f`.
    pub key: String,
    /// `Hz`, `m/s²`; "" for text and pure numbers.
    pub unit: String,
}

/// A named table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Its name (JSON field, CSV block title).
    pub name: String,
    /// Its columns.
    pub columns: Vec<Column>,
    /// Its rows, each as long as `columns`.
    pub rows: Vec<Vec<Cell>>,
    /// The text form shows only the first this many columns (a wide table stays
    /// readable on a terminal; CSV and JSON have all).
    pub text_columns: Option<usize>,
}

impl Table {
    /// An empty table with columns given as `(key, unit)`.
    pub fn new(name: &str, columns: &[(&str, &str)]) -> Table {
        Table {
            name: name.into(),
            columns: columns.iter().map(|(k, u)| Column { key: (*k).into(), unit: (*u).into() }).collect(),
            rows: Vec::new(),
            text_columns: None,
        }
    }

    /// Adds a column.
    pub fn column(&mut self, key: impl Into<String>, unit: impl Into<String>) {
        self.columns.push(Column { key: key.into(), unit: unit.into() });
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<Cell>) {
        self.rows.push(cells);
    }
}

/// A summary value: key, unit, value.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// JSON field and label.
    pub key: String,
    /// Its unit.
    pub unit: String,
    /// Its value.
    pub value: Cell,
}

/// A command's result.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// One line saying what was computed, for the text table.
    pub title: String,
    /// Summary values.
    pub fields: Vec<Field>,
    /// Tables.
    pub tables: Vec<Table>,
    /// At most this many rows of each table in the text form (evenly spaced, the first,
    /// the last and every `keep` row always shown); `None` shows all.
    pub text_rows: Option<usize>,
    /// Rows that the text form must show (e.g. a sweep's peak), by table index.
    pub keep: Vec<(usize, usize)>,
}

impl Report {
    /// A report with a title.
    pub fn new(title: impl Into<String>) -> Report {
        Report { title: title.into(), ..Report::default() }
    }

    /// Adds a summary field.
    pub fn field(&mut self, key: &str, unit: &str, value: impl Into<Cell>) {
        self.fields.push(Field { key: key.into(), unit: unit.into(), value: value.into() });
    }

    /// Renders as text (`Format::Table`) or CSV (`Format::Csv`; JSON is not a report's);
    /// a NaN or infinite number anywhere is an error naming it.
    pub fn render(&self, format: Format) -> Result<String, String> {
        self.check_finite()?;
        match format {
            Format::Table => Ok(self.text()),
            Format::Csv => Ok(self.csv()),
            Format::Json => Err("JSON is rendered from the typed result, not from its tables".into()),
        }
    }

    fn check_finite(&self) -> Result<(), String> {
        let fields = self.fields.iter().map(|f| (f.key.as_str(), &f.value));
        let cells = self.tables.iter().flat_map(|t| t.rows.iter().flat_map(|r| t.columns.iter().map(|c| c.key.as_str()).zip(r)));
        match fields.chain(cells).find(|(_, c)| matches!(c, Cell::Num(x) if !x.is_finite())) {
            Some((key, Cell::Num(x))) => {
                Err(format!("`{key}` came out as {x}: an input overflowed or is outside the model's range; nothing was printed"))
            }
            _ => Ok(()),
        }
    }

    fn text(&self) -> String {
        let mut s = String::new();
        if !self.title.is_empty() {
            let _ = writeln!(s, "{}\n", self.title);
        }
        for f in &self.fields {
            let unit = if f.unit.is_empty() || matches!(f.value, Cell::Text(_)) { String::new() } else { format!(" {}", f.unit) };
            let _ = writeln!(s, "{}: {}{unit}", f.key, text_cell(&f.value));
        }
        if !self.fields.is_empty() {
            s.push('\n');
        }
        for (t, table) in self.tables.iter().enumerate() {
            let keep: Vec<usize> = self.keep.iter().filter(|(i, _)| *i == t).map(|(_, r)| *r).collect();
            text_table(&mut s, table, self.text_rows, &keep);
        }
        s
    }

    fn csv(&self) -> String {
        let mut s = String::new();
        for (k, t) in self.tables.iter().enumerate() {
            if self.tables.len() > 1 {
                if k > 0 {
                    s.push('\n');
                }
                let _ = writeln!(s, "# {}", t.name);
            }
            let header: Vec<String> = t.columns.iter().map(|c| csv_text(&header(c))).collect();
            let _ = writeln!(s, "{}", header.join(","));
            for r in &t.rows {
                let cells: Vec<String> = r.iter().map(csv_cell).collect();
                let _ = writeln!(s, "{}", cells.join(","));
            }
        }
        s
    }
}

/// `key (unit)`, or the key alone.
fn header(c: &Column) -> String {
    if c.unit.is_empty() { c.key.clone() } else { format!("{} ({})", c.key, c.unit) }
}

/// A number in running text (titles, verdicts): [`analysis::short_number`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&analysis::short_number(self.0))
    }
}

/// Numbers to 5 significant digits for reading: see [`significant`].
pub fn readable(x: f64) -> String {
    significant(x, 5)
}

/// `x` to `digits` significant digits without trailing zeros: fixed notation from 1e-3
/// up to 10^(digits + 1), else scientific (`1e-4`, `5.075e6`); exact zero as `0`. Tables
/// and plot ticks read alike.
pub fn significant(x: f64, digits: usize) -> String {
    let a = x.abs();
    let trim = |s: &str| if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s.to_string() };
    if x == 0.0 {
        "0".into()
    } else if a >= 1e-3 && a < 10f64.powi(digits as i32 + 1) {
        let decimals = (digits as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        trim(&format!("{x:.decimals$}"))
    } else {
        let s = format!("{x:.*e}", digits - 1);
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", trim(m))
    }
}

/// Miles per hour of a speed in m/s.
pub fn mph(v: f64) -> f64 {
    v / 0.44704
}

fn text_cell(c: &Cell) -> String {
    match c {
        Cell::Num(x) => readable(*x),
        Cell::Int(n) => n.to_string(),
        Cell::Text(s) | Cell::Empty(s) => s.clone(),
    }
}

fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

fn csv_cell(c: &Cell) -> String {
    match c {
        // Rust's shortest representation that reads back as the same double.
        Cell::Num(x) => format!("{x:?}"),
        Cell::Int(n) => n.to_string(),
        Cell::Text(s) => csv_text(s),
        Cell::Empty(_) => String::new(),
    }
}

/// The rows a text table shows: all, or about `max` evenly spaced plus the last and `keep`.
fn shown_rows(n: usize, max: Option<usize>, keep: &[usize]) -> Vec<usize> {
    match max {
        Some(m) if n > m => {
            let stride = n.div_ceil(m.max(1));
            let mut rows: Vec<usize> = (0..n).step_by(stride).chain([n - 1]).chain(keep.iter().copied().filter(|&r| r < n)).collect();
            rows.sort_unstable();
            rows.dedup();
            rows
        }
        _ => (0..n).collect(),
    }
}

fn text_table(s: &mut String, t: &Table, max: Option<usize>, keep: &[usize]) {
    let _ = writeln!(s, "{}", t.name);
    let rows = shown_rows(t.rows.len(), max, keep);
    let ncols = t.text_columns.unwrap_or(t.columns.len()).min(t.columns.len());
    let cells: Vec<Vec<String>> = rows.iter().map(|&r| t.rows[r].iter().take(ncols).map(text_cell).collect()).collect();
    let heads: Vec<String> = t.columns.iter().take(ncols).map(header).collect();
    let width: Vec<usize> = (0..heads.len())
        .map(|j| cells.iter().map(|r| r.get(j).map_or(0, |c| c.chars().count())).chain([heads[j].chars().count()]).max().unwrap_or(0))
        .collect();
    let numeric: Vec<bool> = (0..heads.len()).map(|j| t.rows.iter().all(|r| !matches!(r.get(j), Some(Cell::Text(_))))).collect();
    let line = |cells: &[String]| {
        let parts: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let pad = width[j].saturating_sub(c.chars().count());
                if numeric[j] { format!("{}{c}", " ".repeat(pad)) } else { format!("{c}{}", " ".repeat(pad)) }
            })
            .collect();
        format!("  {}", parts.join("  ").trim_end())
    };
    let _ = writeln!(s, "{}", line(&heads));
    for r in &cells {
        let _ = writeln!(s, "{}", line(r));
    }
    if rows.len() < t.rows.len() {
        let _ = writeln!(s, "  ({} of {} rows shown, evenly spaced; every row in --format csv or json)", rows.len(), t.rows.len());
    }
    if ncols < t.columns.len() {
        let _ = writeln!(s, "  ({} more columns in --format csv or json)", t.columns.len() - ncols);
    }
    s.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_without_noise() {
        assert_eq!(readable(9.999999999999999e-5), "1e-4");
        assert_eq!(readable(1_000_000.0), "1e6");
        assert_eq!(readable(5.075e6), "5.075e6");
        assert_eq!(readable(123.456789), "123.46");
        assert_eq!(readable(0.5), "0.5");
        assert_eq!(readable(-0.0012345), "-0.0012345");
    }

    /// Numbers written for machines read back as the same double (issue 23, item 5: CSV
    /// rounded to 15 significant digits lost bits); text tables keep their rounding.
    #[test]
    fn csv_numbers_round_trip_bit_for_bit() {
        let xs = [0.1 + 0.2, 1e-300, 123456789.12345678, f64::MIN_POSITIVE, -2.0 / 3.0, 5e-324, 1.0];
        let mut r = Report::new("t");
        let mut t = Table::new("x", &[("x", "")]);
        for x in xs {
            t.row(vec![Cell::Num(x)]);
        }
        r.tables.push(t);
        let csv = r.render(Format::Csv).unwrap();
        let back: Vec<f64> = csv.lines().skip(1).map(|l| l.parse().unwrap()).collect();
        assert_eq!(back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), xs.map(f64::to_bits));
        let text = r.render(Format::Table).unwrap();
        assert!(text.lines().any(|l| l.trim() == "0.3"), "text tables still round: {text}");
    }

    #[test]
    fn non_finite_numbers_are_refused_in_every_format() {
        let mut r = Report::new("t");
        let mut t = Table::new("rows", &[("x", "m")]);
        t.row(vec![Cell::Num(f64::NAN)]);
        r.tables.push(t);
        // (JSON, the typed result's, is checked by crate::render::checked.)
        for f in [Format::Table, Format::Csv] {
            let e = r.render(f).unwrap_err();
            assert!(e.contains("`x`") && e.contains("NaN"), "{e}");
        }
    }

    #[test]
    fn units_reach_text_and_csv() {
        let mut r = Report::new("t");
        r.field("critical_speed", "m/s", 5.25);
        let mut t = Table::new("sweep", &[("speed", "m/s"), ("mode", "")]);
        t.row(vec![Cell::Num(1.0), "a, \"b\"".into()]);
        r.tables.push(t);
        let csv = r.render(Format::Csv).unwrap();
        assert_eq!(csv, "speed (m/s),mode\n1.0,\"a, \"\"b\"\"\"\n");
        let text = r.render(Format::Table).unwrap();
        assert!(text.contains("critical_speed: 5.25 m/s") && text.contains("speed (m/s)"), "{text}");
    }

    #[test]
    fn long_tables_keep_first_last_and_marked_rows() {
        assert_eq!(shown_rows(10, Some(3), &[5]), vec![0, 4, 5, 8, 9]);
        // A thinned table says so, with the counts.
        let mut t = Table::new("t", &[("x", "")]);
        (0..10).for_each(|i| t.row(vec![Cell::Int(i)]));
        let mut thinned = String::new();
        text_table(&mut thinned, &t, Some(3), &[5]);
        assert!(thinned.contains("(5 of 10 rows shown, evenly spaced; every row in --format csv or json)"), "{thinned}");
        let mut whole = String::new();
        text_table(&mut whole, &t, None, &[]);
        assert!(!whole.contains("rows shown"), "{whole}");
        assert_eq!(shown_rows(3, Some(30), &[]), vec![0, 1, 2]);
    }
}
