//! A scenario given as a Python dict: its JSON text turned into TOML text, parsed by the one
//! scenario parser, and a refusal of the parser named by its path in the dict.
//!
//! The TOML text is the one `toml::to_string` writes of a table: the top level's
//! `key = value` lines, then a `[table]` or `[[array.of.tables]]` header for each table,
//! arrays of values on one line. A parser error's span points into that text: at a key (an
//! unknown field) or a value (the wrong type, an unknown variant); [`path_at`] reads the
//! path back from the headers above it, the key of its line and the commas before it in the
//! line's arrays. Nothing is deserialized a second time: a second deserialization (through
//! `serde_path_to_error`) would monomorphize the scenario's whole `Deserialize` again for
//! another deserializer, a quarter of this crate's LLVM IR.

use std::collections::HashMap;

use deadzone::scenario::{Scenario, ScenarioError};

use crate::error::BindingError;

/// The scenario of a dict's JSON text (see the module).
pub fn scenario(json: &str) -> Result<Scenario, BindingError> {
    let table: toml::Table = serde_json::from_str(json).map_err(BindingError::DictJson)?;
    let text = toml::to_string(&table).map_err(BindingError::DictToml)?;
    Scenario::from_toml(&text).map_err(|e| match e {
        ScenarioError::Parse(p) => field(&text, &p).unwrap_or(ScenarioError::Parse(p).into()),
        e => e.into(),
    })
}

/// The parser's error `e` of the dict's TOML text `text` as the dict's field and the reason;
/// `None` where its span names no field (the whole text, or a form of text [`path_at`] does
/// not read).
fn field(text: &str, e: &toml::de::Error) -> Option<BindingError> {
    let span = e.span()?;
    if span.start == 0 && span.end >= text.len() {
        return None;
    }
    let path = path_at(text, span.start)?;
    let mut reason = e.message().trim_end().to_owned();
    // `case` and `condition` name themselves in their reason ("case: unknown variant …"):
    // the path says it already.
    let key = path.split(['.', '[']).next().unwrap_or_default();
    if let Some(rest) = reason.strip_prefix(&format!("{key}: ")) {
        reason = rest.to_owned();
    }
    Some(BindingError::DictField { path, reason })
}

/// The path (`deadzone.d_plus`, `montecarlo.vary[1].normal[0][1]`) of what is at byte
/// `offset` of `text`, written by `toml::to_string` (see the module).
fn path_at(text: &str, offset: usize) -> Option<String> {
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line = &text[line_start..line_end];
    // The table the line is in: the last header above it, arrays of tables by their index.
    let mut arrays: HashMap<String, usize> = HashMap::new();
    let mut table = String::new();
    for l in text[..line_start].lines() {
        if let Some(name) = l.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
            // One more element of this array (an array inside an element of another has
            // that element's index in its name: it starts again in the next element).
            let name = header(name, &arrays)?;
            let n = arrays.entry(name.clone()).or_insert(0);
            *n += 1;
            table = format!("{name}[{}]", *n - 1);
        } else if let Some(name) = l.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = header(name, &arrays)?;
        }
    }
    let join = |key: &str| match table.as_str() {
        "" => key.to_owned(),
        t => format!("{t}.{key}"),
    };
    // The offset on a header: the table itself (an unknown table).
    if let Some(name) = line.strip_prefix('[') {
        let name = name.trim_start_matches('[').trim_end_matches(']');
        return header(name, &arrays);
    }
    let eq = key_end(line)?;
    let key = unquote(line[..eq].trim());
    let at = offset - line_start;
    if at <= eq {
        return Some(join(&key));
    }
    // In the value: the index in each array it is inside.
    let mut path = join(&key);
    for i in indices(&line[eq + 1..at])? {
        path.push_str(&format!("[{i}]"));
    }
    Some(path)
}

/// A header's dotted name as a path: each key unquoted, and each key but the last that is
/// an array of tables (in `arrays`, by its path, with its count) followed by the index of
/// its last element.
fn header(name: &str, arrays: &HashMap<String, usize>) -> Option<String> {
    let keys = split_dotted(name)?;
    let mut path = String::new();
    for (i, key) in keys.iter().enumerate() {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(key);
        if i + 1 < keys.len() {
            if let Some(n) = arrays.get(&path) {
                path.push_str(&format!("[{}]", n - 1));
            }
        }
    }
    Some(path)
}

/// The keys of a dotted name (`model.params."g x"`), unquoted.
fn split_dotted(name: &str) -> Option<Vec<String>> {
    let mut keys = Vec::new();
    let mut rest = name.trim();
    while !rest.is_empty() {
        let end = if rest.starts_with(['"', '\'']) {
            1 + closing_quote(&rest[1..], rest.as_bytes()[0])? + 1
        } else {
            rest.find('.').unwrap_or(rest.len())
        };
        keys.push(unquote(rest[..end].trim()));
        rest = rest[end..].trim_start();
        rest = rest.strip_prefix('.').unwrap_or(rest).trim_start();
    }
    Some(keys)
}

/// The byte of the `=` that ends the key of a `key = value` line (a quoted key may hold one).
fn key_end(line: &str) -> Option<usize> {
    let q = line.as_bytes().first().copied()?;
    if q == b'"' || q == b'\'' {
        let close = 1 + closing_quote(&line[1..], q)?;
        return line[close..].find('=').map(|i| close + i);
    }
    line.find('=')
}

/// The offset in `s` of the quote `q` that closes a string begun just before `s`.
fn closing_quote(s: &str, q: u8) -> Option<usize> {
    let b = s.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'\\' if q == b'"' => i += 1,
            c if c == q => return Some(i),
            _ => {}
        }
        i += 1;
    }
    None
}

/// A key without its quotes (a quoted key that holds escapes is shown as written).
fn unquote(key: &str) -> String {
    let bare = key
        .strip_prefix('"')
        .and_then(|k| k.strip_suffix('"'))
        .or_else(|| key.strip_prefix('\'').and_then(|k| k.strip_suffix('\'')));
    bare.unwrap_or(key).to_owned()
}

/// The index in each array open at the end of `value` (the text of a value up to the
/// offset): `[1, [2, ` gives `[1, 1]`. `None` for an inline table, which `toml::to_string`
/// does not write for a dict's tables.
fn indices(value: &str) -> Option<Vec<usize>> {
    let b = value.as_bytes();
    let mut open = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'[' => open.push(0),
            b']' => {
                open.pop();
            }
            b',' => *open.last_mut()? += 1,
            b'{' => return None,
            q @ (b'"' | b'\'') => i += 1 + closing_quote(&value[i + 1..], q)?,
            _ => {}
        }
        i += 1;
    }
    Some(open)
}
