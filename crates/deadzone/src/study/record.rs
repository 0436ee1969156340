//! What is kept of one run of a study, and its JSON form: a line of the folder's record file
//! `runs/records.jsonl` (see [`jsonl`](super::jsonl)).
//!
//! A record holds the identity of its study (`"study"`, see [`Identity`]) beside the record,
//! and every `f64` as a [`Real`]: finite numbers as JSON numbers that read back to the same
//! bits, NaN and ±∞ (the widths of a job that could not be set up, `min_abs_w` of a run
//! without steps) as `"NaN"`, `"inf"`, `"-inf"`. The JSON is compact, on one line (a newline
//! in a failure's text is escaped, `\n`).

use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;
use crate::output::Real;
use crate::run::Status;
use crate::scenario::Condition;

use super::profile::ErrorProfile;
use super::Identity;

/// What is kept of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Index in the study.
    pub index: usize,
    /// The study variables of this run.
    pub values: Vec<(String, f64)>,
    /// Case.
    pub case: String,
    /// Condition.
    pub condition: Condition,
    /// True widths `[d₊, d₋]` of the run (NaN if the run could not be set up).
    pub d: [f64; 2],
    /// Whether it completed.
    pub status: Status,
    /// The failure, in words.
    pub failure: Option<String>,
    /// Metrics of what was computed (absent if nothing was).
    pub metrics: Option<Metrics>,
    /// The RMS of the error over equal time bins (absent if nothing was computed, and in
    /// records written before it existed).
    pub profile: Option<ErrorProfile>,
}

impl RunRecord {
    /// Whether the run completed.
    pub fn ok(&self) -> bool {
        self.status == Status::Ok
    }

    /// The record of study `study` as one line of compact JSON (without the newline).
    pub fn to_json(&self, study: &Identity) -> String {
        let file = RecordFile {
            study: study.as_str().to_string(),
            index: self.index,
            values: self
                .values
                .iter()
                .map(|(n, v)| (n.clone(), Real(*v)))
                .collect(),
            case: self.case.clone(),
            condition: self.condition,
            d: self.d.map(Real),
            status: self.status,
            failure: self.failure.clone(),
            metrics: self.metrics,
            profile: self.profile.clone(),
        };
        serde_json::to_string(&file).expect("a record serializes")
    }

    /// Reads a record (a line of a record file): the identity of its study and the record.
    pub fn from_json(text: &str) -> Result<(Identity, RunRecord), serde_json::Error> {
        let f: RecordFile = serde_json::from_str(text)?;
        let record = RunRecord {
            index: f.index,
            values: f.values.into_iter().map(|(n, v)| (n, v.0)).collect(),
            case: f.case,
            condition: f.condition,
            d: f.d.map(|x| x.0),
            status: f.status,
            failure: f.failure,
            metrics: f.metrics,
            profile: f.profile,
        };
        Ok((Identity::from_hex(f.study), record))
    }
}

/// The form of a record on disk.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordFile {
    study: String,
    index: usize,
    values: Vec<(String, Real)>,
    case: String,
    condition: Condition,
    d: [Real; 2],
    status: Status,
    failure: Option<String>,
    metrics: Option<Metrics>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    profile: Option<ErrorProfile>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 8: NaN widths and an infinite `min_abs_w` read back (serde_json alone writes
    /// `null` and then refuses the file).
    #[test]
    fn non_finite_numbers_round_trip() {
        let m = Metrics {
            rms: 0.1 + 0.2,
            rms_last20: f64::NAN,
            max_abs: -0.0,
            max_abs_last20: 5e-324,
            iae: f64::MAX,
            ise: 1e-300,
            itae: 2.0,
            final_dhat_plus: 0.198,
            final_dhat_minus: f64::NEG_INFINITY,
            min_abs_w: f64::INFINITY,
            samples: 1,
        };
        let r = RunRecord {
            index: 7,
            values: vec![("plant.I".into(), -0.25), ("x".into(), f64::NAN)],
            case: "flex".into(),
            condition: Condition::Dzcomp,
            d: [f64::NAN; 2],
            status: Status::Failed,
            failure: Some("plant.I: must be finite and > 0 (got -0.25)\nsecond line".into()),
            metrics: Some(m),
            profile: Some(ErrorProfile {
                horizon: 72.0,
                rms: vec![1e-3, f64::NAN],
            }),
        };
        let id = Identity::from_hex("ab".repeat(32));
        let json = r.to_json(&id);
        assert!(json.contains("\"NaN\"") && json.contains("\"inf\"") && json.contains("\"-inf\""));
        assert!(!json.contains('\n'), "not one line: {json}");
        let (back_id, back) = RunRecord::from_json(&json).unwrap();
        assert_eq!(back_id, id);
        // Bit patterns, since NaN != NaN (both are the canonical `f64::NAN` here).
        let bits = |r: &RunRecord| {
            let m = r.metrics.unwrap();
            let mut v: Vec<u64> = r.values.iter().map(|x| x.1.to_bits()).collect();
            v.extend(r.d.map(f64::to_bits));
            v.extend(crate::study::Metric::ALL.map(|k| k.of(&m).to_bits()));
            v
        };
        assert_eq!(bits(&back), bits(&r));
        assert_eq!(
            (back.index, &back.failure, back.metrics.unwrap().samples),
            (7, &r.failure, 1)
        );
        assert_eq!(back.to_json(&id), json);
        assert_eq!(back.profile.as_ref().unwrap().rms[0], 1e-3);
        assert!(back.profile.as_ref().unwrap().rms[1].is_nan());
        // A record without a profile (written before it existed) reads back without one.
        let mut old = r.clone();
        old.profile = None;
        let json = old.to_json(&id);
        assert!(!json.contains("profile"));
        assert_eq!(RunRecord::from_json(&json).unwrap().1.profile, None);
    }
}
