//! Which study a folder holds: its [`StudyKind`] and its [`Identity`], the SHA-256 of the
//! kind and the resolved `study.toml`.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// What kind of study a folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StudyKind {
    /// A grid over `[[sweep]]` axes.
    Sweep,
    /// Draws of `[montecarlo]`.
    MonteCarlo,
}

impl StudyKind {
    /// `sweep` or `montecarlo` (also the folder's name).
    pub fn name(self) -> &'static str {
        match self {
            StudyKind::Sweep => "sweep",
            StudyKind::MonteCarlo => "montecarlo",
        }
    }
}

/// The identity of a study: SHA-256 (hex) of `"deadzone study\n" + kind + "\n" + study.toml`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Identity(String);

impl Identity {
    /// The identity of the study of `kind` defined by `toml` (a resolved `study.toml`).
    pub fn of(kind: StudyKind, toml: &str) -> Self {
        let mut h = Sha256::new();
        h.update(b"deadzone study\n");
        h.update(kind.name().as_bytes());
        h.update(b"\n");
        h.update(toml.as_bytes());
        Self(
            h.finalize()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect::<String>(),
        )
    }

    /// An identity as stored in a file (not checked: a foreign one simply differs).
    pub fn from_hex(hex: String) -> Self {
        Self(hex)
    }

    /// The hex digits.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for Identity {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_names_the_kind_and_the_definition() {
        let a = Identity::of(StudyKind::MonteCarlo, "x = 1\n");
        assert_eq!(a.as_str().len(), 64);
        assert_eq!(a, Identity::of(StudyKind::MonteCarlo, "x = 1\n"));
        assert_ne!(a, Identity::of(StudyKind::Sweep, "x = 1\n"));
        assert_ne!(a, Identity::of(StudyKind::MonteCarlo, "x = 2\n"));
    }
}
