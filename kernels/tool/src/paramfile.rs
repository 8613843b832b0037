//! Parameter sets as TOML: keys are the model's parameter names, plus a `[meta]` table
//! with `name`, `description` and `sources`. Every problem is a named [`ParamFileError`];
//! nothing here panics, and nothing is returned unless the whole set is valid.

use kernels::Model;
use std::fmt;

/// A loaded, validated parameter set.
#[derive(Debug, Clone)]
pub struct ParamFile<M: Model> {
    /// `[meta] name`.
    pub name: String,
    /// `[meta] description`.
    pub description: String,
    /// `[meta] sources`.
    pub sources: Vec<String>,
    /// The values, validated by the model's `validate`.
    pub params: M::Params,
    /// What is legal but worth a word: a negative stiffness or damping.
    pub warnings: Vec<String>,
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
fn unknown_key(path: &str, key: &str, known: &[&str]) -> ParamFileError {
    let len = key.chars().count();
    let suggestion = known
        .iter()
        .filter(|p| p.chars().count().abs_diff(len) <= 2)
        .map(|p| (strsim::levenshtein(p, key), *p))
        .filter(|(d, _)| *d <= 2)
        .min()
        .map(|(_, p)| p.to_string());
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

/// Parses and validates a parameter set for model `M`; `path` names it in errors.
pub fn parse<M: Model>(text: &str, path: &str) -> Result<ParamFile<M>, ParamFileError> {
    let table: toml::Table =
        text.parse().map_err(|e: toml::de::Error| ParamFileError::Syntax { path: path.into(), message: e.to_string() })?;
    let mut params = M::Params::default();
    let mut seen = vec![false; M::PARAMS.len()];
    let (mut name, mut description, mut sources) = (String::new(), String::new(), Vec::new());
    for (key, value) in &table {
        if key == "meta" {
            (name, description, sources) = parse_meta(value, path, M::PARAMS)?;
            continue;
        }
        let Some(i) = M::PARAMS.iter().position(|p| p == key) else {
            return Err(unknown_key(path, key, M::PARAMS));
        };
        let x = number(value, key, path)?;
        M::set_param(&mut params, key, x);
        seen[i] = true;
    }
    let missing: Vec<String> = M::PARAMS.iter().zip(&seen).filter(|(_, s)| !**s).map(|(p, _)| p.to_string()).collect();
    if !missing.is_empty() {
        return Err(ParamFileError::MissingKeys { path: path.into(), keys: missing });
    }
    M::validate(&params).map_err(|e| ParamFileError::Invalid { path: path.into(), message: e.to_string() })?;
    let warnings = negative_springs_and_dampers::<M>(&params, path);
    Ok(ParamFile { name, description, sources, params, warnings })
}

/// The `[meta]` table: `name`, `description` (strings) and `sources` (an array of
/// strings), nothing else. `params` names the file's parameters, for the hint that a
/// parameter written after `[meta]` belongs to it in TOML.
fn parse_meta(value: &toml::Value, path: &str, params: &[&str]) -> Result<(String, String, Vec<String>), ParamFileError> {
    let toml::Value::Table(meta) = value else {
        return Err(ParamFileError::BadMeta { path: path.into(), message: "`meta` must be a table".into() });
    };
    for k in meta.keys() {
        if !["name", "description", "sources"].contains(&k.as_str()) {
            let hint = if params.contains(&k.as_str()) {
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
    Ok((meta_string(meta, "name", path)?, meta_string(meta, "description", path)?, sources))
}

/// A stiffness or damping (a parameter in N/m, N·s/m, N·m/rad or N·m·s/rad) below zero:
/// legal (a destabilising spring is a model), but worth a word.
fn negative_springs_and_dampers<M: Model>(p: &M::Params, path: &str) -> Vec<String> {
    const UNITS: [&str; 4] = ["N/m", "N*s/m", "N*m/rad", "N*m*s/rad"];
    M::PARAMS
        .iter()
        .zip(M::PARAM_UNITS)
        .filter(|(_, u)| UNITS.contains(u))
        .filter_map(|(name, unit)| {
            let v = M::get_param(p, name)?;
            (v < 0.0).then(|| format!("{path}: `{name}` = {v} {unit} is negative (a destabilising spring or damper); is that meant?"))
        })
        .collect()
}

/// Reads and parses a parameter file.
pub fn load<M: Model>(path: &std::path::Path) -> Result<ParamFile<M>, ParamFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| ParamFileError::Io { path: shown.clone(), message: e.to_string() })?;
    parse(&text, &shown)
}

/// A parameter set of model `M` layered on a validated set of a base model `B`: every
/// parameter `M` shares with `B` comes from `base` (checked by `B`'s validation first),
/// the others from `extra`, which may hold nothing else. E.g. the creep model on top of
/// the 13-DOF car's set.
pub fn parse_layered<B: Model, M: Model>(base: (&str, &str), extra: (&str, &str)) -> Result<ParamFile<M>, ParamFileError> {
    let base_file = parse::<B>(base.0, base.1)?;
    let (text, path) = extra;
    let table: toml::Table =
        text.parse().map_err(|e: toml::de::Error| ParamFileError::Syntax { path: path.into(), message: e.to_string() })?;
    let mut params = M::Params::default();
    let own: Vec<&str> = M::PARAMS.iter().copied().filter(|p| !B::PARAMS.contains(p)).collect();
    let mut seen = vec![false; own.len()];
    let mut sources = base_file.sources.clone();
    for (key, value) in &table {
        if key == "meta" {
            // Checked as strictly as a car file's: a mistyped key is an error, not ignored.
            sources.extend(parse_meta(value, path, &own)?.2);
            continue;
        }
        let Some(i) = own.iter().position(|p| p == key) else {
            if B::PARAMS.contains(&key.as_str()) {
                return Err(ParamFileError::UnknownKey {
                    path: path.into(),
                    key: format!("{key}` belongs in the base set `{}", base.1),
                    suggestion: None,
                });
            }
            return Err(unknown_key(path, key, &own));
        };
        let x = number(value, key, path)?;
        M::set_param(&mut params, key, x);
        seen[i] = true;
    }
    let missing: Vec<String> = own.iter().zip(&seen).filter(|(_, s)| !**s).map(|(p, _)| p.to_string()).collect();
    if !missing.is_empty() {
        return Err(ParamFileError::MissingKeys { path: path.into(), keys: missing });
    }
    for name in M::PARAMS.iter().filter(|p| B::PARAMS.contains(p)) {
        let v = B::get_param(&base_file.params, name).unwrap_or(f64::NAN);
        M::set_param(&mut params, name, v);
    }
    M::validate(&params).map_err(|e| ParamFileError::Invalid { path: path.into(), message: e.to_string() })?;
    // The shared parameters were looked at with the base set; here only the file's own.
    let mut warnings = base_file.warnings;
    warnings.extend(
        negative_springs_and_dampers::<M>(&params, path).into_iter().filter(|w| own.iter().any(|p| w.contains(&format!("`{p}` ")))),
    );
    Ok(ParamFile { name: format!("{} + {}", base_file.name, path), description: base_file.description, sources, params, warnings })
}
