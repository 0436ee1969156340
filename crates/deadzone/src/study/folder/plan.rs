//! The jobs of a kind of study: [`StudyKind::plan`] and [`StudyKind::plan_shard`], by the
//! planners of [`sweep`] and [`montecarlo`].

use crate::scenario::Scenario;
use crate::study::error::StudyError;
use crate::study::job::Job;
use crate::study::shard::Shard;
use crate::study::{montecarlo, sweep};

use super::identity::StudyKind;

impl StudyKind {
    /// The jobs of `scenario` for this kind of study.
    pub fn plan(self, scenario: &Scenario) -> Result<Vec<Job>, StudyError> {
        Ok(match self {
            StudyKind::Sweep => sweep::plan(scenario)?,
            StudyKind::MonteCarlo => montecarlo::plan(scenario)?,
        })
    }

    /// The jobs of `shard` only, the same as [`plan`](Self::plan)'s of that shard: a Monte
    /// Carlo shard sets up only its own draws ([`plan_shard`](montecarlo::plan_shard)),
    /// a sweep's grid is planned whole and filtered.
    pub fn plan_shard(self, scenario: &Scenario, shard: Shard) -> Result<Vec<Job>, StudyError> {
        Ok(match self {
            StudyKind::Sweep => {
                let mut jobs = sweep::plan(scenario)?;
                jobs.retain(|j| shard.owns(j.index));
                jobs
            }
            StudyKind::MonteCarlo => montecarlo::plan_shard(scenario, shard)?,
        })
    }
}
