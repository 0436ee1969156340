//! `manifest.json`, the file that says which study a folder holds ([`Manifest`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::output::write_atomic;
use crate::study::error::StudyError;

use super::identity::StudyKind;

/// `manifest.json`: which study a folder holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Version of the folder layout (1).
    pub format: u32,
    /// The study kind.
    pub kind: StudyKind,
    /// The study's [`Identity`](super::Identity) (hex).
    pub study: String,
}

const MANIFEST: &str = "manifest.json";

/// Reads `dir/manifest.json`, if there is one.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, StudyError> {
    let path = dir.join(MANIFEST);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| StudyError::NotAManifest { path, source }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(StudyError::Io { path, source }),
    }
}

/// Writes `m` as `dir/manifest.json` (pretty-printed), atomically.
pub(super) fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), StudyError> {
    let json = serde_json::to_string_pretty(m).expect("a manifest serializes");
    write_atomic(&dir.join(MANIFEST), json.as_bytes())?;
    Ok(())
}
