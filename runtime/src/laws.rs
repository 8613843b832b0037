//! Amplitude laws in a parameter file: a parameter given as a table instead of a number
//!
//! ```toml
//! [lambda]                      # the parameter
//! of = "y_sf"                   # the coordinate whose amplitude it depends on
//! unit = "m"                    # the unit of the amplitudes (that coordinate's, as a dimension)
//! value_unit = "1"              # optional: the unit of the values (the parameter's)
//! interpolation = "linear"      # how the table is read between its points (the only one)
//! table = [[0.0, 0.05], [0.003, 0.12], [0.006, 0.25]]   # (amplitude, equivalent value)
//! ```
//!
//! read into an [`AmplitudeLaw`]. The parameter's value at rest (the table at zero
//! amplitude) is what every linear analysis takes. Errors name the file, the line and
//! column of the law (or of its offending key) and the fix.

use analysis::Parametric;
use analysis::amplitude::{AmplitudeLaw, Interpolation};

/// A malformed law: the parameter it is given for, where (1-based line and column of the
/// law or of its offending key), and what is wrong with the fix.
#[derive(Debug, Clone, PartialEq)]
pub struct LawError {
    /// The parameter.
    pub key: String,
    /// Line, 1-based.
    pub line: usize,
    /// Column, 1-based.
    pub col: usize,
    /// What is wrong, and the fix.
    pub message: String,
}

/// The keys a law may hold.
const KEYS: [&str; 5] = ["of", "unit", "value_unit", "interpolation", "table"];

/// The laws of `tables` ((parameter index, its table) pairs) for `model`; each
/// parameter's value in `values` becomes its value at rest; `text` is the file's, for
/// the errors' lines and columns.
pub fn read(
    model: &dyn Parametric,
    values: &mut [f64],
    tables: &[(usize, toml::Table)],
    text: &str,
) -> Result<Vec<AmplitudeLaw>, LawError> {
    if tables.is_empty() {
        return Ok(Vec::new());
    }
    let sys = model.assemble_unchecked(values);
    let mut laws = Vec::with_capacity(tables.len());
    for (param, table) in tables {
        let law = one(model, (&sys.coords, &sys.coord_units), *param, table, text)?;
        values[*param] = law.at_rest();
        laws.push(law);
    }
    Ok(laws)
}

/// `laws` of `base` re-indexed into `model` (a model layered on `base`'s set shares its
/// parameter and coordinate names): those whose parameter and coordinate `model` has.
pub fn carried(model: &dyn Parametric, laws: &[AmplitudeLaw]) -> Vec<AmplitudeLaw> {
    if laws.is_empty() {
        return Vec::new();
    }
    let coords = model.assemble_unchecked(&vec![f64::NAN; model.param_names().len()]).coords;
    laws.iter()
        .filter_map(|law| {
            let param = model.param(&law.name).ok()?;
            let coord = coords.iter().position(|c| *c == law.of)?;
            Some(AmplitudeLaw { param, coord, ..law.clone() })
        })
        .collect()
}

/// One parameter's law.
fn one(
    model: &dyn Parametric,
    (coords, coord_units): (&[String], &[String]),
    param: usize,
    table: &toml::Table,
    text: &str,
) -> Result<AmplitudeLaw, LawError> {
    let name = &model.param_names()[param];
    let bad = |key: Option<&str>, message: String| {
        let (line, col) = locate(text, name, key);
        LawError { key: name.clone(), line, col, message }
    };
    if let Some(k) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(bad(Some(k), format!("unknown key `{k}` (a law holds {})", KEYS.join(", "))));
    }
    let string = |key: &str| -> Result<Option<&str>, LawError> {
        match table.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(_) => Err(bad(Some(key), format!("`{key}` must be a string"))),
        }
    };
    let required = |key: &str, what: &str| -> Result<&str, LawError> {
        string(key)?.ok_or_else(|| bad(None, format!("`{key}` is missing: give {what}")))
    };
    let of = required("of", "the coordinate whose amplitude the value depends on, e.g. of = \"y_sf\"")?;
    let coord = coords
        .iter()
        .position(|c| c == of)
        .ok_or_else(|| bad(Some("of"), format!("`{of}` is not a coordinate of the model (its coordinates: {})", coords.join(", "))))?;
    let unit = required("unit", &format!("the unit of the amplitudes, that of `{of}`: unit = \"{}\"", coord_units[coord]))?;
    same_dimension(unit, &coord_units[coord])
        .map_err(|why| bad(Some("unit"), format!("the amplitudes are in `{unit}` but `{of}` is in `{}`{why}", coord_units[coord])))?;
    if let Some(vu) = string("value_unit")? {
        let own = &model.param_units()[param];
        same_dimension(vu, own)
            .map_err(|why| bad(Some("value_unit"), format!("the values are in `{vu}` but `{name}` is in `{own}`{why}")))?;
    }
    let interpolation = match required("interpolation", "how the table is read between points: interpolation = \"linear\"")? {
        "linear" => Interpolation::Linear,
        other => return Err(bad(Some("interpolation"), format!("unknown interpolation `{other}` (the one there is: \"linear\")"))),
    };
    let points = pairs(table.get("table")).map_err(|m| bad(Some("table"), m))?;
    AmplitudeLaw::new((param, name), (coord, of), points, interpolation).map_err(|m| bad(Some("table"), m))
}

/// Whether `unit` has the dimension of `expected`; the error's tail says why not.
fn same_dimension(unit: &str, expected: &str) -> Result<(), String> {
    match (crate::dim(unit), crate::dim(expected)) {
        (None, _) => Err(format!(" (`{unit}` is not a unit)")),
        (Some(a), Some(b)) if a == b => Ok(()),
        _ => Err(": write them in that unit (SI; no scaling is applied)".into()),
    }
}

/// `table = [[amplitude, value], …]` as pairs of finite numbers.
fn pairs(value: Option<&toml::Value>) -> Result<Vec<(f64, f64)>, String> {
    let example = "table = [[0.0, 0.05], [0.003, 0.12]]";
    let Some(toml::Value::Array(rows)) = value else {
        return Err(format!("`table` must be an array of [amplitude, value] pairs: {example}"));
    };
    let number = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(n) => Some(*n as f64),
        _ => None,
    };
    rows.iter()
        .enumerate()
        .map(|(i, row)| match row {
            toml::Value::Array(p) if p.len() == 2 => match (number(&p[0]), number(&p[1])) {
                (Some(a), Some(v)) => Ok((a, v)),
                _ => Err(format!("pair {} must hold two numbers", i + 1)),
            },
            _ => Err(format!("entry {} must be an [amplitude, value] pair: {example}", i + 1)),
        })
        .collect()
}

/// The name of a `[table]` header line.
fn header(line: &str) -> Option<&str> {
    line.trim_start().strip_prefix('[').and_then(|r| r.split(']').next()).map(str::trim)
}

/// Line and column (1-based) of the law of `name` in `text` — of its `key` line when
/// given and found, else of its `[name]` header or `name =` key.
fn locate(text: &str, name: &str, key: Option<&str>) -> (usize, usize) {
    let starts = |line: &str, k: &str| {
        let t = line.trim_start();
        t.strip_prefix(k).is_some_and(|rest| rest.trim_start().starts_with('='))
    };
    let lines: Vec<&str> = text.lines().collect();
    let own = lines.iter().position(|l| header(l) == Some(name) || starts(l, name));
    let Some(own) = own else { return (1, 1) };
    let column = |l: &str| l.len() - l.trim_start().len() + 1;
    if let Some(k) = key {
        let inline = lines[own].find(&format!("{k} ")).or_else(|| lines[own].find(&format!("{k}=")));
        if let (Some(c), false) = (inline, header(lines[own]).is_some()) {
            return (own + 1, c + 1);
        }
        let end = (own + 1..lines.len()).find(|&i| header(lines[i]).is_some()).unwrap_or(lines.len());
        if let Some(i) = (own + 1..end).find(|&i| starts(lines[i], k)) {
            return (i + 1, column(lines[i]));
        }
    }
    (own + 1, column(lines[own]))
}
