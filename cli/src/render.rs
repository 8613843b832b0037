//! The one renderer: a command's result as an aligned text table, CSV (both from its
//! [`Report`]), or JSON (serde's serialisation of its typed result, inside an envelope
//! that names the tool, the command and what was computed). Model names appear in JSON
//! only as values, never as keys, so no name can collide with the report's own keys.
//! Every number is checked finite first: NaN or an infinity never leaves with exit 0
//! (serde_json would write it as `null`).

use crate::args::Format;
use crate::report::Report;
use serde::Serialize;
use serde::ser;
use std::fmt::Display;
use std::path::Path;

/// What a command computed, ready for every output format.
pub trait Render {
    /// One line saying what was computed.
    fn title(&self) -> String;
    /// The result as JSON: serde's serialisation of a typed view, every number checked
    /// finite ([`crate::render::checked`]); model names only as values, never as keys.
    fn json(&self) -> Result<serde_json::Value, String>;
    /// The result as tables, for the text and CSV formats.
    fn report(&self) -> Report;
    /// Draws the command's charts for `prefix` (each as PREFIX[-suffix].svg and .png), in
    /// memory: the caller writes them all or none ([`crate::plot::write`]). Most commands
    /// draw one chart; some none.
    fn plot(&self, _prefix: &Path) -> Result<Vec<crate::plot::Drawn>, String> {
        Ok(Vec::new())
    }
}

/// `result` in `format`.
pub fn render(out: &dyn Render, format: Format, (tool, command): (&str, &str)) -> Result<String, String> {
    match format {
        Format::Table | Format::Csv => out.report().render(format),
        Format::Json => {
            let envelope = Envelope { tool, command, title: out.title(), result: out.json()? };
            let mut text = serde_json::to_string_pretty(&envelope).map_err(|e| e.to_string())?;
            text.push('\n');
            Ok(text)
        }
    }
}

/// What every JSON output is: the tool, the command, the title, and the typed result.
#[derive(Serialize)]
struct Envelope<'a> {
    tool: &'a str,
    command: &'a str,
    title: String,
    result: serde_json::Value,
}

/// The JSON value of a result, after checking that every number in it is finite; an error
/// names the field (`bands[2].to`).
pub fn checked<T: Serialize>(t: &T) -> Result<serde_json::Value, String> {
    t.serialize(Finite { path: String::new() }).map_err(|e| e.0)?;
    serde_json::to_value(t).map_err(|e| e.to_string())
}

/// Why a value was refused.
#[derive(Debug)]
struct NotFinite(String);

impl Display for NotFinite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NotFinite {}

impl ser::Error for NotFinite {
    fn custom<T: Display>(msg: T) -> Self {
        NotFinite(msg.to_string())
    }
}

/// A serializer that writes nothing and fails at the first non-finite number.
struct Finite {
    path: String,
}

impl Finite {
    fn at(&self, part: impl Display) -> Finite {
        let sep = if self.path.is_empty() { "" } else { "." };
        Finite { path: format!("{}{sep}{part}", self.path) }
    }

    fn index(&self, i: usize) -> Finite {
        Finite { path: format!("{}[{i}]", self.path) }
    }

    fn number(&self, x: f64) -> Result<(), NotFinite> {
        if x.is_finite() {
            Ok(())
        } else {
            let at = if self.path.is_empty() { "a value".to_string() } else { format!("`{}`", self.path) };
            Err(NotFinite(format!("{at} came out as {x}: an input overflowed or is outside the model's range; nothing was printed")))
        }
    }
}

/// A sequence, tuple or map being checked: the next element's index.
struct Elements {
    parent: String,
    next: usize,
}

impl Elements {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NotFinite> {
        let f = Finite { path: self.parent.clone() }.index(self.next);
        self.next += 1;
        value.serialize(f)
    }
}

macro_rules! plain {
    ($($name:ident: $t:ty),*) => {
        $(fn $name(self, _: $t) -> Result<(), NotFinite> { Ok(()) })*
    };
}

impl ser::Serializer for Finite {
    type Ok = ();
    type Error = NotFinite;
    type SerializeSeq = Elements;
    type SerializeTuple = Elements;
    type SerializeTupleStruct = Elements;
    type SerializeTupleVariant = Elements;
    type SerializeMap = Elements;
    type SerializeStruct = Fields;
    type SerializeStructVariant = Fields;

    plain!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32, serialize_i64: i64, serialize_u8: u8,
        serialize_u16: u16, serialize_u32: u32, serialize_u64: u64, serialize_char: char, serialize_str: &str, serialize_bytes: &[u8]);

    fn serialize_f32(self, v: f32) -> Result<(), NotFinite> {
        self.number(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), NotFinite> {
        self.number(v)
    }
    fn serialize_none(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), NotFinite> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), NotFinite> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, value: &T) -> Result<(), NotFinite> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), NotFinite> {
        value.serialize(self.at(variant))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Elements, NotFinite> {
        Ok(Elements { parent: self.path, next: 0 })
    }
    fn serialize_tuple(self, _: usize) -> Result<Elements, NotFinite> {
        Ok(Elements { parent: self.path, next: 0 })
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Elements, NotFinite> {
        Ok(Elements { parent: self.path, next: 0 })
    }
    fn serialize_tuple_variant(self, _: &'static str, _: u32, variant: &'static str, _: usize) -> Result<Elements, NotFinite> {
        Ok(Elements { parent: self.at(variant).path, next: 0 })
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Elements, NotFinite> {
        Ok(Elements { parent: self.path, next: 0 })
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Fields, NotFinite> {
        Ok(Fields { parent: self })
    }
    fn serialize_struct_variant(self, _: &'static str, _: u32, variant: &'static str, _: usize) -> Result<Fields, NotFinite> {
        Ok(Fields { parent: self.at(variant) })
    }
}

/// A struct being checked: each field by its name.
struct Fields {
    parent: Finite,
}

macro_rules! fields {
    ($($tr:ident),*) => {
        $(impl ser::$tr for Fields {
            type Ok = ();
            type Error = NotFinite;
            fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, value: &T) -> Result<(), NotFinite> {
                value.serialize(self.parent.at(key))
            }
            fn end(self) -> Result<(), NotFinite> {
                Ok(())
            }
        })*
    };
}

fields!(SerializeStruct, SerializeStructVariant);

macro_rules! elements {
    ($($tr:ident: $method:ident),*) => {
        $(impl ser::$tr for Elements {
            type Ok = ();
            type Error = NotFinite;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NotFinite> {
                self.element(value)
            }
            fn end(self) -> Result<(), NotFinite> {
                Ok(())
            }
        })*
    };
}

elements!(SerializeSeq: serialize_element, SerializeTuple: serialize_element, SerializeTupleStruct: serialize_field, SerializeTupleVariant: serialize_field);

impl ser::SerializeMap for Elements {
    type Ok = ();
    type Error = NotFinite;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), NotFinite> {
        key.serialize(Finite { path: self.parent.clone() })
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), NotFinite> {
        self.element(value)
    }
    fn end(self) -> Result<(), NotFinite> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row {
        speed: f64,
        to: Option<f64>,
    }

    #[derive(Serialize)]
    struct Out {
        name: String,
        bands: Vec<Row>,
        grid: Vec<Vec<f64>>,
    }

    #[test]
    fn a_non_finite_number_is_refused_by_its_path() {
        let ok = Out { name: "x".into(), bands: vec![Row { speed: 1.0, to: None }], grid: vec![vec![0.1]] };
        assert_eq!(checked(&ok).unwrap()["bands"][0]["speed"], 1.0);
        let bad = Out { name: "x".into(), bands: vec![Row { speed: 1.0, to: None }, Row { speed: 2.0, to: Some(f64::NAN) }], grid: vec![] };
        assert!(checked(&bad).unwrap_err().contains("`bands[1].to` came out as NaN"));
        let bad = Out { name: "x".into(), bands: vec![], grid: vec![vec![0.0, f64::INFINITY]] };
        assert!(checked(&bad).unwrap_err().contains("`grid[0][1]` came out as inf"));
    }

    #[test]
    fn numbers_are_written_in_their_shortest_round_trip_form() {
        let v = checked(&Row { speed: 0.1 + 0.2, to: Some(1e-300) }).unwrap();
        let text = serde_json::to_string(&v).unwrap();
        assert_eq!(text, r#"{"speed":0.30000000000000004,"to":1e-300}"#);
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back["speed"].as_f64(), Some(0.1 + 0.2));
    }
}
