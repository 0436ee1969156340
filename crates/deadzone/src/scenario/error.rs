//! Why a scenario cannot be run, and the path of the field it names.

use std::fmt;

/// One step of a [`FieldPath`]: a table key or a list index.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A key of a table (`plant`, `I`).
    Key(String),
    /// An index into a list (`[2]`).
    Index(usize),
}

/// The path of a field in a scenario file, as written there: `plant.I`, `flex.F[2]`,
/// `montecarlo.vary[0].uniform`. Built from its segments ([`key`](Self::key),
/// [`index`](Self::index)) or parsed from that text ([`From<&str>`]).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct FieldPath(Vec<Segment>);

impl FieldPath {
    /// The path `key`.
    pub fn new(key: &str) -> Self {
        Self(vec![Segment::Key(key.into())])
    }

    /// This path followed by the table key `key`.
    pub fn key(mut self, key: &str) -> Self {
        self.0.push(Segment::Key(key.into()));
        self
    }

    /// This path followed by the list index `i`.
    pub fn index(mut self, i: usize) -> Self {
        self.0.push(Segment::Index(i));
        self
    }

    /// The segments, outermost first.
    pub fn segments(&self) -> &[Segment] {
        &self.0
    }

    /// The first key (the table: `plant` of `plant.I`), if the path starts with one.
    pub fn table(&self) -> Option<&str> {
        match self.0.first() {
            Some(Segment::Key(k)) => Some(k),
            _ => None,
        }
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => f.write_str(k)?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// Parses `a.b[2].c`: keys split at `.`, an index in brackets after a key. Text that is not
/// of that form (a key with other brackets) is kept as one key, so every text has a path that
/// prints as itself.
impl From<&str> for FieldPath {
    fn from(text: &str) -> Self {
        let mut segments = Vec::new();
        for part in text.split('.') {
            match indexed(part) {
                Some((key, indices)) => {
                    segments.push(Segment::Key(key.into()));
                    segments.extend(indices.into_iter().map(Segment::Index));
                }
                None => segments.push(Segment::Key(part.into())),
            }
        }
        Self(segments)
    }
}

/// `key[i][j]…` as the key and its indices; `None` for any other form.
fn indexed(part: &str) -> Option<(&str, Vec<usize>)> {
    let (key, mut tail) = part.split_at(part.find('[').unwrap_or(part.len()));
    let mut indices = Vec::new();
    while !tail.is_empty() {
        let (n, after) = tail.strip_prefix('[')?.split_once(']')?;
        if n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        indices.push(n.parse().ok()?);
        tail = after;
    }
    Some((key, indices))
}

impl From<String> for FieldPath {
    fn from(text: String) -> Self {
        Self::from(text.as_str())
    }
}

/// A scenario that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file is not valid TOML or has an unknown field or a value of the wrong type (the
    /// message of the parser, with line and column).
    #[cfg(feature = "scenario-files")]
    #[error("{}", .0.to_string().trim_end())]
    Parse(#[source] toml::de::Error),
    /// The file is not UTF-8 text.
    #[error("not UTF-8 text: the byte at offset {offset} is not part of a UTF-8 character")]
    NotText {
        /// The offset of the first byte that is not.
        offset: usize,
    },
    /// The analysis says the method does not apply to the plant.
    #[error(
        "the method does not apply to {plant}: {reason} (deadzone analyze shows the analysis; \
         set analysis.accept_not_applicable = true to run it anyway)"
    )]
    NotApplicable {
        /// The plant (case or model name).
        plant: String,
        /// The verdict's reason.
        reason: String,
    },
    /// A field has an impossible value.
    #[error("{field}: {reason}")]
    Invalid {
        /// The field, as written in the file (`plant.I`, `flex.F`, …).
        field: FieldPath,
        /// Why.
        reason: Reason,
    },
}

/// Why a field's value is impossible: the kinds a program can act on, each with the values
/// its message shows, and [`Reason::Other`] for the checks particular to one field.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Reason {
    /// Not a finite number.
    NotFinite(f64),
    /// Not finite and `> 0`.
    NotPositive(f64),
    /// Not finite and `≥ 0`.
    Negative(f64),
    /// Outside the values the field takes (`allowed`, in words: "1 to 10000"); the value
    /// is shown in full (a count of 10000001 is not rounded to 1e+07).
    OutOfRange {
        /// The value given.
        got: f64,
        /// The values allowed.
        allowed: &'static str,
    },
    /// `value` is not a whole number (at least 1) of the field `of_field`, whose value is `of`.
    NotWholeMultiple {
        /// The value given.
        value: f64,
        /// The field it must be a multiple of.
        of_field: &'static str,
        /// That field's value.
        of: f64,
    },
    /// A whole-number field given a value that is not a whole number `≥ 0`.
    NotWhole(f64),
    /// A name the field does not know, with those it does: "`name` is not `what`;
    /// `known_as` are `known`".
    UnknownName {
        /// The name given.
        name: String,
        /// What it should be ("a parameter of the arm").
        what: &'static str,
        /// What the known names are ("its parameters").
        known_as: &'static str,
        /// The names there are.
        known: Vec<String>,
    },
    /// A list entry past the list's end.
    Index {
        /// The index given.
        index: usize,
        /// The list's length.
        len: usize,
    },
    /// A list the file does not give, so it has no entries to name.
    AbsentList,
    /// A field in a table the file does not give (`[robust]`, `[pid]`, `[model]`).
    AbsentTable(&'static str),
    /// A list where a number is needed.
    List,
    /// A field that is not a number.
    NotANumber,
    /// Any other reason, in words.
    Other(String),
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::format::number;
        match self {
            Self::NotFinite(v) => write!(f, "must be finite, got {}", number(*v)),
            Self::NotPositive(v) => write!(f, "must be finite and > 0, got {}", number(*v)),
            Self::Negative(v) => write!(f, "must be finite and >= 0, got {}", number(*v)),
            Self::OutOfRange { got, allowed } => write!(f, "must be {allowed}, got {got}"),
            Self::NotWholeMultiple {
                value,
                of_field,
                of,
            } => write!(
                f,
                "{} is not a whole number of {of_field} = {} ({} of them)",
                number(*value),
                number(*of),
                number(value / of)
            ),
            Self::NotWhole(v) => write!(f, "is a whole number (at least 0); {} is not", number(*v)),
            Self::UnknownName {
                name,
                what,
                known_as,
                known,
            } => {
                let known = if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                };
                write!(f, "{name:?} is not {what}; {known_as} are {known}")
            }
            Self::Index { index, len } => {
                write!(f, "has {len} entries; there is no entry {index}")
            }
            Self::AbsentList => f.write_str("the file gives no such list: give it first"),
            Self::AbsentTable(t) => {
                write!(f, "the file has no [{t}] table: give it to set its fields")
            }
            Self::List => f.write_str("is a list: name one of its entries ([0], [1], …)"),
            Self::NotANumber => f.write_str("is not a number"),
            Self::Other(s) => f.write_str(s),
        }
    }
}

impl From<String> for Reason {
    fn from(s: String) -> Self {
        Self::Other(s)
    }
}

impl From<&str> for Reason {
    fn from(s: &str) -> Self {
        Self::Other(s.into())
    }
}

/// [`ScenarioError::Invalid`] for `field`.
pub(crate) fn invalid(field: impl Into<FieldPath>, reason: impl Into<Reason>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_print_as_written() {
        for text in [
            "plant.I",
            "flex.F[2]",
            "montecarlo.vary[0].uniform",
            "x0[3]",
            "name",
        ] {
            assert_eq!(FieldPath::from(text).to_string(), text);
        }
        let built = FieldPath::new("montecarlo")
            .key("vary")
            .index(0)
            .key("uniform");
        assert_eq!(built, FieldPath::from("montecarlo.vary[0].uniform"));
        assert_eq!(built.table(), Some("montecarlo"));
        // Not of the form key[n]: one key, printed back as given.
        assert_eq!(FieldPath::from("a[x]").segments().len(), 1);
        assert_eq!(FieldPath::from("a[x]").to_string(), "a[x]");
    }

    /// A program can act on why a field is invalid: the reason is data, and its message
    /// the words people read.
    #[test]
    fn reasons_are_data_rendered_as_messages() {
        use crate::scenario::{Scenario, TruthSpec};
        let mut s = Scenario::main();
        s.sim.substeps = 0;
        let e = s.runs().unwrap_err();
        assert_eq!(
            e,
            ScenarioError::Invalid {
                field: "sim.substeps".into(),
                reason: Reason::OutOfRange {
                    got: 0.0,
                    allowed: "1 to 10000"
                },
            }
        );
        assert_eq!(e.to_string(), "sim.substeps: must be 1 to 10000, got 0");
        let mut s = Scenario::main();
        s.sim.ts = -1e-3;
        let e = s.runs().unwrap_err();
        assert!(matches!(
            &e,
            ScenarioError::Invalid { field, reason: Reason::NotPositive(v) }
                if field.to_string() == "sim.ts" && *v == -1e-3
        ));
        assert_eq!(e.to_string(), "sim.ts: must be finite and > 0, got -0.001");
        let mut s = Scenario::main();
        s.truth = Some(TruthSpec {
            rel: [("Q".to_string(), 0.1)].into_iter().collect(),
            ..TruthSpec::default()
        });
        let e = s.runs().unwrap_err();
        let ScenarioError::Invalid {
            reason: Reason::UnknownName { name, known, .. },
            ..
        } = &e
        else {
            panic!("{e:?}");
        };
        assert_eq!((name.as_str(), known.len()), ("Q", 7));
        assert_eq!(
            e.to_string(),
            "truth.rel.Q: \"Q\" is not a parameter of the arm; its parameters are M, g, L, I, J, ke, b"
        );
    }

    /// The parser's error is kept as the source, not flattened to text.
    #[cfg(feature = "scenario-files")]
    #[test]
    fn parse_error_keeps_its_source() {
        let e = crate::scenario::Scenario::from_toml("[plant]\ninertia = 1.0").unwrap_err();
        assert!(matches!(e, ScenarioError::Parse(_)));
        let source = std::error::Error::source(&e).expect("a source");
        assert!(source.is::<toml::de::Error>());
        assert_eq!(e.to_string(), source.to_string().trim_end());
    }
}
