//! Joining shard folders into one ([`merge`](merge())): the same study in each, none being
//! written, every run there; the output is the folder of one machine's run.

use std::path::{Path, PathBuf};

use crate::scenario::Scenario;

use super::error::StudyError;
use super::folder::{
    lock_holder, read_manifest, read_records, Identity, Manifest, Start, StudyFolder,
};
use super::record::RunRecord;

/// Shard folders joined by [`merge`]: the output folder (locked until dropped), the study
/// and all its records by index.
#[derive(Debug)]
pub struct Merged {
    /// The output folder, holding the merged records.
    pub folder: StudyFolder,
    /// The study definition.
    pub scenario: Scenario,
    /// Every record, by index.
    pub records: Vec<RunRecord>,
}

/// Joins the records of shard folders into `out`. Every shard must hold the same study (the
/// identity of its manifest, its `study.toml` and each of its records), none may be being
/// written, and together they must hold every run.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<Merged, StudyError> {
    let mut first: Option<(PathBuf, Manifest, String)> = None;
    let mut all = Vec::new();
    for dir in shards {
        if let Some(pid) = lock_holder(dir) {
            return Err(StudyError::Locked {
                dir: dir.clone(),
                pid,
            });
        }
        let manifest = read_manifest(dir)?.ok_or_else(|| {
            StudyError::Invalid(format!(
                "{} has no manifest.json: not the folder of a sweep or Monte Carlo study",
                dir.display()
            ))
        })?;
        let path = dir.join("study.toml");
        let text =
            std::fs::read_to_string(&path).map_err(|source| StudyError::Io { path, source })?;
        let identity = Identity::of(manifest.kind, &text);
        if identity.as_str() != manifest.study {
            return Err(StudyError::Invalid(format!(
                "{}: study.toml (identity {identity}) is not the study of manifest.json ({})",
                dir.display(),
                manifest.study
            )));
        }
        match &first {
            None => first = Some((dir.clone(), manifest, text)),
            Some((first_dir, m, _)) if *m != manifest => {
                return Err(StudyError::Foreign {
                    dir: dir.clone(),
                    what: "the shard".into(),
                    found: manifest.study,
                    expected: format!("{}, that of {}", m.study, first_dir.display()),
                    hint: "merge joins the shards of one study",
                })
            }
            Some(_) => {}
        }
        all.extend(read_records(dir, &identity)?);
    }
    let (_, manifest, text) =
        first.ok_or_else(|| StudyError::Invalid("no shard folder given".into()))?;
    let scenario = Scenario::from_toml(&text)?;
    let planned = manifest.kind.plan(&scenario)?.len();
    all.sort_by_key(|r| r.index);
    all.dedup_by_key(|r| r.index);
    if all.len() != planned || all.last().is_some_and(|r| r.index >= planned) {
        return Err(StudyError::Invalid(format!(
            "the shards hold {} of the study's {planned} runs; run the missing shards (or --resume them) first",
            all.len()
        )));
    }
    let folder = StudyFolder::open_defined(out, manifest.kind, &text, Start::Fresh)?;
    folder.replace_records(&all)?;
    Ok(Merged {
        folder,
        scenario,
        records: all,
    })
}
