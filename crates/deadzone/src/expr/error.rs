//! Errors in an expression's text ([`ExprError`]), the limits the parser enforces, and how
//! a message quotes names and text.

/// Maximum nesting of parentheses, signs, powers and function calls accepted by the parser.
/// Chains of `+ - * /` are flat nodes and do not nest, so the parsed tree is at most about
/// three times this deep, whatever the length of the text: the recursive compiler then needs
/// well under 100 kB of stack.
pub(crate) const MAX_NESTING: usize = 100;
/// The most terms (numbers and names) an expression may have: generous for any plant, it
/// bounds the work of one evaluation.
pub const MAX_TERMS: usize = 100_000;
/// The most characters of an expression, a token or a name that an error message quotes.
const QUOTE_CHARS: usize = 60;
/// The function names, as listed in error messages.
const FUNCTION_LIST: &str = "sin, cos, tan, exp, ln, sqrt, tanh, atan, abs";

/// An error in an expression's text. Its `Display` starts with `column N: ` (1-based,
/// in characters) and does not name the field the text came from; callers prefix it,
/// e.g. `format!("plant.f[1]: {err}")`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExprError {
    /// The text is empty or only whitespace.
    #[error("column 1: empty expression")]
    Empty,
    /// An unexpected token (or character, or end of input).
    #[error("column {column}: expected {expected}, found {found}")]
    Syntax {
        /// 1-based column of the offending token.
        column: usize,
        /// What would have been accepted there.
        expected: String,
        /// What was found: a quoted token or `end of input`.
        found: String,
    },
    /// A complete expression is followed by more input.
    #[error("column {column}: expected an operator or end of input, found {found}")]
    Trailing {
        /// 1-based column of the first token after the expression.
        column: usize,
        /// That token, quoted.
        found: String,
    },
    /// A name that is neither a variable, a parameter nor a constant.
    #[error(
        "column {column}: unknown symbol '{}' (variables: {}; parameters: {})",
        clip(.name),
        list(.variables),
        list(.parameters)
    )]
    UnknownSymbol {
        /// 1-based column of the name.
        column: usize,
        /// The name.
        name: String,
        /// The known variable names.
        variables: Vec<String>,
        /// The known parameter names.
        parameters: Vec<String>,
    },
    /// A call of a name that is not a function.
    #[error("column {column}: unknown function '{}' (functions: {FUNCTION_LIST})", clip(.name))]
    UnknownFunction {
        /// 1-based column of the name.
        column: usize,
        /// The name.
        name: String,
    },
    /// A function called with other than exactly one argument.
    #[error("column {column}: '{name}' takes exactly 1 argument, found {found}")]
    ArgumentCount {
        /// 1-based column of the function name.
        column: usize,
        /// The function.
        name: String,
        /// The number of arguments given.
        found: usize,
    },
    /// Parentheses, signs or powers nested more deeply than the parser accepts.
    #[error("column {column}: expression nested more than {MAX_NESTING} levels deep")]
    TooDeep {
        /// 1-based column where the limit was exceeded.
        column: usize,
    },
    /// More than [`MAX_TERMS`] numbers and names.
    #[error("column {column}: expression has {terms} terms; at most {MAX_TERMS}")]
    TooLarge {
        /// 1-based column of the first term beyond the limit.
        column: usize,
        /// The number of terms.
        terms: usize,
    },
    /// Expressions compiled with fewer parameter values than they name parameters.
    #[error("column 1: the expressions name {named} parameters, but {given} values are given")]
    ParameterValues {
        /// The number of parameter names.
        named: usize,
        /// The number of values given to [`Program::new`](super::Program::new).
        given: usize,
    },
}

impl ExprError {
    /// The 1-based column (in characters) the error refers to.
    pub fn column(&self) -> usize {
        match self {
            ExprError::Empty | ExprError::ParameterValues { .. } => 1,
            ExprError::Syntax { column, .. }
            | ExprError::Trailing { column, .. }
            | ExprError::UnknownSymbol { column, .. }
            | ExprError::UnknownFunction { column, .. }
            | ExprError::ArgumentCount { column, .. }
            | ExprError::TooDeep { column }
            | ExprError::TooLarge { column, .. } => *column,
        }
    }
}

/// The names for an error message: `none`, or the first 20 (each clipped by [`clip`]) and
/// how many more there are.
fn list(names: &[String]) -> String {
    const MOST: usize = 20;
    if names.is_empty() {
        return "none".to_owned();
    }
    let shown: Vec<String> = names.iter().take(MOST).map(|n| clip(n)).collect();
    let mut s = shown.join(", ");
    if names.len() > MOST {
        s += &format!(" and {} more", names.len() - MOST);
    }
    s
}

/// `s` if it has at most [`QUOTE_CHARS`] characters, else its first [`QUOTE_CHARS`] and `…`.
pub(crate) fn clip(s: &str) -> String {
    match s.char_indices().nth(QUOTE_CHARS) {
        None => s.to_owned(),
        Some((end, _)) => format!("{}…", &s[..end]),
    }
}

/// `src` quoted (escaped as by `{:?}`) for an error message: whole if it has at most 60
/// characters, else the 60 around the 1-based `column` (in characters) with `…` where it
/// is cut, e.g. `"…x1 + x1 + x1 $ x1 + …"`. Callers quote an expression with this, so a
/// 200 kB expression does not end up whole in a message.
pub fn excerpt(src: &str, column: usize) -> String {
    let chars: Vec<char> = src.chars().collect();
    if chars.len() <= QUOTE_CHARS {
        return format!("{src:?}");
    }
    let at = column.saturating_sub(1).min(chars.len());
    let start = at
        .saturating_sub(QUOTE_CHARS / 2)
        .min(chars.len() - QUOTE_CHARS);
    let end = start + QUOTE_CHARS;
    let window: String = chars[start..end].iter().collect();
    format!(
        "\"{}{}{}\"",
        if start > 0 { "…" } else { "" },
        window.escape_debug(),
        if end < chars.len() { "…" } else { "" }
    )
}
