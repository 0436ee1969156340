//! The two shapes of a text plant's `g` and `h`: one input and one output (a list of `n`
//! expressions, one expression), or `m` inputs and `m` outputs (a list of `m` columns of `n`
//! expressions each, a list of `m` expressions).
//!
//! ```toml
//! g = ["0", "kp/A1"]                       # one input: the column g(x)
//! h = "h2"
//! g = [["kp1/A1", "0", "0"], ["0", "kp2/A2", "0"]]   # two inputs: the columns g_1, g_2
//! h = ["h1", "h2"]                                   # two outputs h_1, h_2
//! ```
//!
//! A single-input file reads and writes exactly as before: the one-input forms serialize as
//! the plain list and string they were.

use std::fmt;

use serde::de::{self, value, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};

/// `model.g`: the input field `g(x)`, as one column (a single input) or as `m` columns
/// `g_1 … g_m` (`ẋ = f(x) + Σ_j g_j(x) u_j`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum InputField {
    /// One input: `g(x)`, one expression per state.
    One(Vec<String>),
    /// `m` inputs: column `j` is `g_j(x)`, one expression per state.
    Columns(Vec<Vec<String>>),
}

/// `model.h`: the output `y = h(x)`, one expression or `m` of them (`y_i = h_i(x)`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum OutputMap {
    /// One output.
    One(String),
    /// `m` outputs.
    Many(Vec<String>),
}

impl InputField {
    /// The single input's column, `None` for the list-of-columns form.
    pub fn one(&self) -> Option<&[String]> {
        match self {
            Self::One(g) => Some(g),
            Self::Columns(_) => None,
        }
    }
}

impl OutputMap {
    /// The single output, `None` for the list form.
    pub fn one(&self) -> Option<&str> {
        match self {
            Self::One(h) => Some(h),
            Self::Many(_) => None,
        }
    }
}

impl From<Vec<String>> for InputField {
    fn from(g: Vec<String>) -> Self {
        Self::One(g)
    }
}

impl From<Vec<Vec<String>>> for InputField {
    fn from(g: Vec<Vec<String>>) -> Self {
        Self::Columns(g)
    }
}

impl From<&str> for OutputMap {
    fn from(h: &str) -> Self {
        Self::One(h.into())
    }
}

impl From<String> for OutputMap {
    fn from(h: String) -> Self {
        Self::One(h)
    }
}

impl From<Vec<String>> for OutputMap {
    fn from(h: Vec<String>) -> Self {
        Self::Many(h)
    }
}

/// A string or a list of strings, read as [`OutputMap::One`] or [`OutputMap::Many`]; the
/// message of anything else says `expecting`.
fn string_or_list<'de, D: Deserializer<'de>>(
    d: D,
    expecting: &'static str,
) -> Result<OutputMap, D::Error> {
    struct V(&'static str);
    impl<'de> Visitor<'de> for V {
        type Value = OutputMap;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(self.0)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<OutputMap, E> {
            Ok(OutputMap::One(v.into()))
        }
        fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<OutputMap, A::Error> {
            Vec::<String>::deserialize(value::SeqAccessDeserializer::new(seq)).map(OutputMap::Many)
        }
    }
    d.deserialize_any(V(expecting))
}

/// One entry of `g`'s list: an expression (`One`, the one-input form) or a column (`Many`).
struct Entry(OutputMap);

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        string_or_list(
            d,
            "an expression (a string) or a column of g (a list of strings)",
        )
        .map(Entry)
    }
}

impl<'de> Deserialize<'de> for InputField {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let entries = Vec::<Entry>::deserialize(d)?;
        let columns = (entries.iter())
            .filter(|e| matches!(e.0, OutputMap::Many(_)))
            .count();
        if columns == 0 {
            return Ok(Self::One(
                (entries.into_iter())
                    .filter_map(|e| e.0.one().map(str::to_string))
                    .collect(),
            ));
        }
        if columns < entries.len() {
            return Err(de::Error::custom(
                "g mixes expressions and lists: write one list of n expressions (one input) \
                 or a list of m columns, each a list of n expressions (m inputs)",
            ));
        }
        Ok(Self::Columns(
            (entries.into_iter())
                .filter_map(|e| match e.0 {
                    OutputMap::Many(c) => Some(c),
                    OutputMap::One(_) => None,
                })
                .collect(),
        ))
    }
}

impl<'de> Deserialize<'de> for OutputMap {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        string_or_list(
            d,
            "an expression (a string) or a list of them (one per output)",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Deserialize, Serialize, PartialEq)]
    struct Both {
        g: InputField,
        h: OutputMap,
    }

    #[test]
    fn both_shapes_read_and_the_one_input_form_writes_as_before() {
        let one: Both = toml::from_str("g = [\"0\", \"1/J\"]\nh = \"x1\"").unwrap();
        assert_eq!(one.g, InputField::One(vec!["0".into(), "1/J".into()]));
        assert_eq!(one.h, OutputMap::One("x1".into()));
        assert_eq!(
            toml::to_string(&one).unwrap(),
            "g = [\"0\", \"1/J\"]\nh = \"x1\"\n"
        );
        let two: Both =
            toml::from_str("g = [[\"1\", \"0\"], [\"0\", \"x1\"]]\nh = [\"x1\", \"x2\"]").unwrap();
        assert_eq!(
            two.g,
            InputField::Columns(vec![
                vec!["1".into(), "0".into()],
                vec!["0".into(), "x1".into()]
            ])
        );
        assert_eq!(two.h, OutputMap::Many(vec!["x1".into(), "x2".into()]));
        let back: Both = toml::from_str(&toml::to_string(&two).unwrap()).unwrap();
        assert_eq!(back, two);
        let e = toml::from_str::<Both>("g = [\"1\", [\"0\"]]\nh = \"x1\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("g mixes expressions and lists"), "{e}");
        let e = toml::from_str::<Both>("g = [\"1\", 2]\nh = \"x1\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected an expression"), "{e}");
    }
}
