//! Parameter sets as TOML: keys are the model's parameter names, plus a `[meta]` table
//! with `name`, `description` and `sources`. Every problem is a named [`ParamFileError`];
//! nothing here panics. [`read`] checks the file against the model's names (every
//! parameter, nothing else, finite numbers) and leaves validation to the caller, who
//! validates once (`analysis::ValidSet`) after any overrides; [`parse`] and [`load`] read
//! and validate (any [`Parametric`] model: a generated kernel or one compiled at run
//! time).

use analysis::Parametric;
use analysis::amplitude::AmplitudeLaw;
use std::fmt;

/// A parameter set read from a file: validated if it came from [`parse`], [`load`] or
/// [`parse_layered`], not yet if from [`read`].
#[derive(Debug, Clone)]
pub struct ParamFile {
    /// `[meta] name`.
    pub name: String,
    /// `[meta] description`.
    pub description: String,
    /// `[meta] sources`.
    pub sources: Vec<String>,
    /// The values in the model's parameter order.
    pub values: Vec<f64>,
    /// What is legal but worth a word: a negative stiffness or damping.
    pub warnings: Vec<String>,
    /// Where it came from, as errors name it (a path, `bundled loaded_100t.toml`).
    pub origin: String,
    /// The amplitude-dependent parameters (a table in place of a number); `values` holds
    /// each one's value at rest (zero amplitude), which the linear analyses take.
    pub laws: Vec<AmplitudeLaw>,
}

/// Why a parameter file was rejected.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamFileError {
    /// The file could not be read.
    Io { path: String, message: String },
    /// Not valid TOML.
    Syntax { path: String, message: String },
    /// A key that is not a parameter of the model.
    UnknownKey { path: String, key: String, suggestion: Option<String> },
    /// Parameters the file does not give.
    MissingKeys { path: String, keys: Vec<String> },
    /// A value that is not a number.
    NotANumber { path: String, key: String, found: String },
    /// NaN or an infinity.
    NotFinite { path: String, key: String },
    /// A malformed `[meta]` table.
    BadMeta { path: String, message: String },
    /// The model's validation failed (non-positive mass, violated relation, …).
    Invalid { path: String, message: String },
    /// A malformed amplitude law (the table given for parameter `key`), at `line`:`col`.
    BadLaw { path: String, line: usize, col: usize, key: String, message: String },
}

impl fmt::Display for ParamFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamFileError::Io { path, message } => write!(f, "{path}: cannot read: {message}"),
            ParamFileError::Syntax { path, message } => write!(f, "{path}: not valid TOML: {}", message.trim_end()),
            ParamFileError::UnknownKey { path, key, suggestion: Some(s) } => {
                write!(f, "{path}: unknown parameter `{key}` (did you mean `{s}`?)")
            }
            ParamFileError::UnknownKey { path, key, suggestion: None } => write!(f, "{path}: unknown parameter `{key}`"),
            ParamFileError::MissingKeys { path, keys } => write!(f, "{path}: missing parameters: {}", keys.join(", ")),
            ParamFileError::NotANumber { path, key, found } => write!(f, "{path}: parameter `{key}` must be a number, found {found}"),
            ParamFileError::NotFinite { path, key } => write!(f, "{path}: parameter `{key}` is not finite"),
            ParamFileError::BadMeta { path, message } => write!(f, "{path}: [meta]: {message}"),
            ParamFileError::Invalid { path, message } => write!(f, "{path}: {message}"),
            ParamFileError::BadLaw { path, line, col, key, message } => {
                write!(f, "{path}:{line}:{col}: the amplitude law of `{key}`: {message}")
            }
        }
    }
}

impl std::error::Error for ParamFileError {}

impl ParamFileError {
    /// A short machine-readable name of the error kind.
    pub fn kind(&self) -> &'static str {
        match self {
            ParamFileError::Io { .. } => "io",
            ParamFileError::Syntax { .. } => "syntax",
            ParamFileError::UnknownKey { .. } => "unknown-key",
            ParamFileError::MissingKeys { .. } => "missing-keys",
            ParamFileError::NotANumber { .. } => "not-a-number",
            ParamFileError::NotFinite { .. } => "not-finite",
            ParamFileError::BadMeta { .. } => "bad-meta",
            ParamFileError::Invalid { .. } => "invalid",
            ParamFileError::BadLaw { .. } => "bad-law",
        }
    }
}

fn type_name(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the string {s:?}"),
        toml::Value::Boolean(b) => format!("the boolean {b}"),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Integer(_) | toml::Value::Float(_) => "a number".into(),
    }
}

/// An unknown key, with the closest known name (edit distance ≤ 2) as a suggestion; a key
/// whose length differs from every name's by more than 2 is not compared at all.
fn unknown_key(path: &str, key: &str, known: &[&String]) -> ParamFileError {
    let suggestion =
        known.iter().filter_map(|p| model_spec::edit_distance_within(p, key, 2).map(|d| (d, *p))).min().map(|(_, p)| p.to_string());
    ParamFileError::UnknownKey { path: path.into(), key: key.into(), suggestion }
}

/// A parameter value: a finite TOML float or integer.
fn number(value: &toml::Value, key: &str, path: &str) -> Result<f64, ParamFileError> {
    let x = match value {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(n) => *n as f64,
        other => return Err(ParamFileError::NotANumber { path: path.into(), key: key.into(), found: type_name(other) }),
    };
    if x.is_finite() { Ok(x) } else { Err(ParamFileError::NotFinite { path: path.into(), key: key.into() }) }
}

fn meta_string(t: &toml::Table, key: &str, path: &str) -> Result<String, ParamFileError> {
    match t.get(key) {
        None => Ok(String::new()),
        Some(toml::Value::String(s)) => Ok(s.clone()),
        Some(v) => Err(ParamFileError::BadMeta { path: path.into(), message: format!("`{key}` must be a string, found {}", type_name(v)) }),
    }
}

fn toml_table(text: &str, path: &str) -> Result<toml::Table, ParamFileError> {
    text.parse().map_err(|e: toml::de::Error| ParamFileError::Syntax { path: path.into(), message: e.to_string() })
}

/// The values of the parameters `own` (indices into `model`'s names) from `table`, which
/// may hold nothing else but `[meta]`; `elsewhere(key)` explains a key that belongs to
/// another file. Returns the values by index, the tables given in place of a value (the
/// amplitude laws, read by [`laws`]) and the meta table's contents.
fn read_values(
    table: &toml::Table,
    path: &str,
    model: &dyn Parametric,
    own: &[usize],
    elsewhere: impl Fn(&str) -> Option<String>,
) -> Result<Read, ParamFileError> {
    let names = model.param_names();
    let own_names: Vec<&String> = own.iter().map(|&i| &names[i]).collect();
    let mut values = Vec::with_capacity(own.len());
    let mut laws = Vec::new();
    let mut meta = Meta::default();
    let meta_is_a_parameter = own_names.iter().any(|n| *n == "meta");
    for (key, value) in table {
        // A model may name a parameter `meta`: its number or its law is the parameter, a
        // table of meta keys the [meta] table.
        if key == "meta" && (!meta_is_a_parameter || is_meta_table(value)) {
            meta = parse_meta(value, path, &own_names)?;
            continue;
        }
        let Some(&i) = own.iter().find(|&&i| names[i] == *key) else {
            if let Some(why) = elsewhere(key) {
                return Err(ParamFileError::UnknownKey { path: path.into(), key: why, suggestion: None });
            }
            return Err(unknown_key(path, key, &own_names));
        };
        if let toml::Value::Table(law) = value {
            laws.push((i, law.clone()));
            continue;
        }
        values.push((i, number(value, key, path)?));
    }
    let given = |i: &usize| values.iter().any(|(j, _)| j == i) || laws.iter().any(|(j, _)| j == i);
    let missing: Vec<String> = own.iter().filter(|i| !given(i)).map(|&i| names[i].clone()).collect();
    if !missing.is_empty() {
        return Err(ParamFileError::MissingKeys { path: path.into(), keys: missing });
    }
    Ok((values, laws, meta))
}

/// Whether `value` is a table of `[meta]`'s keys only (name, description, sources).
fn is_meta_table(value: &toml::Value) -> bool {
    matches!(value, toml::Value::Table(t) if t.keys().all(|k| ["name", "description", "sources"].contains(&k.as_str())))
}

/// What [`read_values`] found: the values by index, the tables given in place of a value
/// (by index), and the `[meta]` table.
type Read = (Vec<(usize, f64)>, Vec<(usize, toml::Table)>, Meta);

/// `[meta]`: name, description, sources.
#[derive(Debug, Default)]
struct Meta {
    name: String,
    description: String,
    sources: Vec<String>,
}

/// A law's error as the file's.
fn bad_law(path: &str, e: crate::laws::LawError) -> ParamFileError {
    ParamFileError::BadLaw { path: path.into(), line: e.line, col: e.col, key: e.key, message: e.message }
}

fn validated(model: &dyn Parametric, file: &ParamFile, path: &str) -> Result<(), ParamFileError> {
    model.validate(&file.values).map_err(|message| ParamFileError::Invalid { path: path.into(), message })
}

/// Reads a parameter set for `model` (every parameter, nothing else, finite numbers;
/// not validated); `path` names it in errors.
pub fn read(model: &dyn Parametric, text: &str, path: &str) -> Result<ParamFile, ParamFileError> {
    let table = toml_table(text, path)?;
    let all: Vec<usize> = (0..model.param_names().len()).collect();
    let (pairs, tables, meta) = read_values(&table, path, model, &all, |_| None)?;
    let mut values = vec![f64::NAN; all.len()];
    for (i, x) in pairs {
        values[i] = x;
    }
    let laws = crate::laws::read(model, &mut values, &tables, text).map_err(|e| bad_law(path, e))?;
    let warnings = negative_springs_and_dampers(model, &values, &all, path);
    Ok(ParamFile {
        name: meta.name,
        description: meta.description,
        sources: meta.sources,
        values,
        warnings,
        origin: path.to_string(),
        laws,
    })
}

/// Reads and validates a parameter set for `model`; `path` names it in errors.
pub fn parse(model: &dyn Parametric, text: &str, path: &str) -> Result<ParamFile, ParamFileError> {
    let file = read(model, text, path)?;
    validated(model, &file, path)?;
    Ok(file)
}

/// The `[meta]` table: `name`, `description` (strings) and `sources` (an array of
/// strings), nothing else. `params` names the file's parameters, for the hint that a
/// parameter written after `[meta]` belongs to it in TOML.
fn parse_meta(value: &toml::Value, path: &str, params: &[&String]) -> Result<Meta, ParamFileError> {
    let toml::Value::Table(meta) = value else {
        return Err(ParamFileError::BadMeta { path: path.into(), message: "`meta` must be a table".into() });
    };
    for k in meta.keys() {
        if !["name", "description", "sources"].contains(&k.as_str()) {
            let hint = if params.contains(&k) {
                "; parameters must come before the [meta] table (in TOML every key after a table header belongs to that table)"
            } else {
                ""
            };
            return Err(ParamFileError::BadMeta {
                path: path.into(),
                message: format!("unknown key `{k}` (expected name, description, sources){hint}"),
            });
        }
    }
    let sources = match meta.get("sources") {
        None => Vec::new(),
        Some(toml::Value::Array(items)) => items
            .iter()
            .map(|v| match v {
                toml::Value::String(s) => Ok(s.clone()),
                other => Err(ParamFileError::BadMeta {
                    path: path.into(),
                    message: format!("`sources` must hold strings, found {}", type_name(other)),
                }),
            })
            .collect::<Result<_, _>>()?,
        Some(v) => {
            return Err(ParamFileError::BadMeta {
                path: path.into(),
                message: format!("`sources` must be an array of strings, found {}", type_name(v)),
            });
        }
    };
    Ok(Meta { name: meta_string(meta, "name", path)?, description: meta_string(meta, "description", path)?, sources })
}

/// A negative stiffness or damping among the parameters `which`: a parameter with the
/// dimension of a stiffness (N/m, N·m/rad) that enters K, or of a damping (N·s/m,
/// N·m·s/rad) that enters C, below zero. Legal (a destabilising spring is a model), but
/// worth a word. Units are compared as dimensions and the role is read from the exact
/// derivative matrices, so `kg/s^2` is a stiffness and a negative moment in N·m is not.
fn negative_springs_and_dampers(model: &dyn Parametric, values: &[f64], which: &[usize], path: &str) -> Vec<String> {
    use model_spec::Dim;
    const STIFFNESS: [Dim; 2] = [Dim::new(1, 0, -2), Dim::new(1, 2, -2)];
    const DAMPING: [Dim; 2] = [Dim::new(1, 0, -1), Dim::new(1, 2, -1)];
    let (names, units) = (model.param_names(), model.param_units());
    let enters = |m: &nalgebra::DMatrix<f64>| m.iter().any(|x| *x != 0.0);
    which
        .iter()
        .filter(|&&i| values[i] < 0.0)
        .filter(|&&i| {
            let Some(dim) = crate::dim(&units[i]) else { return false };
            let d = model.derivative_unchecked(values, i);
            (STIFFNESS.contains(&dim) && enters(&d.k)) || (DAMPING.contains(&dim) && enters(&d.c))
        })
        .map(|&i| {
            format!("{path}: `{}` = {} {} is negative (a destabilising spring or damper); is that meant?", names[i], values[i], units[i])
        })
        .collect()
}

/// A parameter file's text and its name as shown, read no further than
/// [`model_spec::MAX_SOURCE_BYTES`] (a parameter file pointed at `/dev/zero` is refused,
/// not read until memory runs out).
pub fn read_text(path: &std::path::Path) -> Result<(String, String), ParamFileError> {
    let shown = path.display().to_string();
    let text = model_spec::read_text_bounded(path, model_spec::MAX_SOURCE_BYTES)
        .map_err(|message| ParamFileError::Io { path: shown.clone(), message })?;
    Ok((text, shown))
}

/// Reads a parameter file (not validated: see [`read`]).
pub fn read_path(model: &dyn Parametric, path: &std::path::Path) -> Result<ParamFile, ParamFileError> {
    let (text, shown) = read_text(path)?;
    read(model, &text, &shown)
}

/// Reads and validates a parameter file.
pub fn load(model: &dyn Parametric, path: &std::path::Path) -> Result<ParamFile, ParamFileError> {
    let (text, shown) = read_text(path)?;
    parse(model, &text, &shown)
}

/// A parameter set of `model` layered on a set of a `base` model: every parameter the two
/// share comes from `base`, the others from `extra` = `(text, path)`, which may hold
/// nothing else (e.g. the creep model on top of the 13-DOF car's set). Not validated: see
/// [`parse_layered`].
pub fn read_layered(
    (base_model, base): (&dyn Parametric, &ParamFile),
    model: &dyn Parametric,
    extra: (&str, &str),
) -> Result<ParamFile, ParamFileError> {
    let (text, path) = extra;
    let table = toml_table(text, path)?;
    let base_names = base_model.param_names();
    let shared = |n: &String| base_names.iter().position(|b| b == n);
    let own: Vec<usize> = (0..model.param_names().len()).filter(|&i| shared(&model.param_names()[i]).is_none()).collect();
    let elsewhere = |key: &str| base_names.iter().any(|b| b == key).then(|| format!("{key}` belongs in the base set `{}", base.origin));
    // Checked as strictly as a car file's: a mistyped key is an error, not ignored.
    let (pairs, tables, meta) = read_values(&table, path, model, &own, elsewhere)?;
    let mut values: Vec<f64> = model.param_names().iter().map(|n| shared(n).map_or(f64::NAN, |b| base.values[b])).collect();
    for (i, x) in pairs {
        values[i] = x;
    }
    let mut laws = crate::laws::carried(model, &base.laws);
    laws.extend(crate::laws::read(model, &mut values, &tables, text).map_err(|e| bad_law(path, e))?);
    // The shared parameters were looked at with the base set; here only the file's own.
    let mut warnings = base.warnings.clone();
    warnings.extend(negative_springs_and_dampers(model, &values, &own, path));
    let mut sources = base.sources.clone();
    sources.extend(meta.sources);
    Ok(ParamFile {
        name: format!("{} + {}", base.name, path),
        description: base.description.clone(),
        sources,
        values,
        warnings,
        origin: path.to_string(),
        laws,
    })
}

/// [`read_layered`] with both sets validated: the base by the base model first, then the
/// layered set by `model`. Each part is `(text, path)`.
pub fn parse_layered(
    (base_model, base): (&dyn Parametric, (&str, &str)),
    model: &dyn Parametric,
    extra: (&str, &str),
) -> Result<ParamFile, ParamFileError> {
    let base_file = parse(base_model, base.0, base.1)?;
    let file = read_layered((base_model, &base_file), model, extra)?;
    validated(model, &file, extra.1)?;
    Ok(file)
}
