//! A slice of a study, `--shard i/N`, and the slice a batch system's job array gives
//! (`--shard auto`, `--shard auto/N`).
//!
//! Shards are numbered from 0: shard `i` of `N` runs the indices `k ≡ i (mod N)`. A job array
//! task maps to a shard by its position in the array: `i = (id − first) / step`, with
//! `N = count`, or `(last − first) / step + 1`, or the `N` of `auto/N` when the batch system
//! does not say how many tasks there are. The systems, in the order they are looked for:
//!
//! | system | index | first (default) | count or last | step |
//! |---|---|---|---|---|
//! | Slurm | `SLURM_ARRAY_TASK_ID` | `SLURM_ARRAY_TASK_MIN` (0) | `SLURM_ARRAY_TASK_COUNT`, `SLURM_ARRAY_TASK_MAX` | `SLURM_ARRAY_TASK_STEP` |
//! | SGE | `SGE_TASK_ID` | `SGE_TASK_FIRST` (1) | `SGE_TASK_LAST` | `SGE_TASK_STEPSIZE` |
//! | LSF | `LSB_JOBINDEX` | (1) | `LSB_JOBINDEX_END` | `LSB_JOBINDEX_STEP` |
//! | PBS Pro | `PBS_ARRAY_INDEX` | (0) | — (give `auto/N`) | — |
//! | Torque | `PBS_ARRAYID` | (0) | — (give `auto/N`) | — |
//!
//! SGE sets `SGE_TASK_ID=undefined` and LSF `LSB_JOBINDEX=0` in a job that is not an array:
//! those count as absent. An array given as a list (`--array=1,5,9`) has no position that
//! the environment gives: it is refused, as is a count of `auto/N` that the environment
//! contradicts.

/// A slice of a study: the runs with index `k ≡ index (mod count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `i`, from 0.
    pub index: usize,
    /// `N`.
    pub count: usize,
}

/// Why a `--shard` argument gives no shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// Not `i/N`, `auto` or `auto/N`.
    #[error("expected i/N with 0 <= i < N, auto or auto/N, got {0:?}")]
    Syntax(String),
    /// `auto` outside a job array.
    #[error(
        "auto: no job array index in the environment (none of {}); give i/N",
        INDEX_VARS.join(", ")
    )]
    NoArray,
    /// A variable that is not a whole number.
    #[error("auto: {var}={value:?} is not a whole number")]
    NotANumber {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// The array's size is not in the environment and `auto/N` does not give it.
    #[error(
        "auto: {var}={id} gives this task's index but not the number of tasks; give it as auto/N"
    )]
    NoCount {
        /// The index variable.
        var: &'static str,
        /// Its value.
        id: u64,
    },
    /// The environment and `auto/N` disagree on the number of tasks.
    #[error("auto/{given}: the job array has {found} tasks ({from})")]
    CountMismatch {
        /// The `N` of `auto/N`.
        given: usize,
        /// The count the environment gives.
        found: usize,
        /// The variables it comes from.
        from: String,
    },
    /// The task is not in the array the environment describes, or that array is not a
    /// range (`i = (id − first) / step < N`).
    #[error("auto: {var}={id} is not task 0..{count} of the array {array}{hint}")]
    OutOfRange {
        /// The index variable.
        var: &'static str,
        /// Its value.
        id: u64,
        /// The number of shards.
        count: usize,
        /// The array as the environment gives it (`first..=last`, and its step).
        array: String,
        /// What to do.
        hint: &'static str,
    },
}

/// The index variables `--shard auto` looks for, in order.
const INDEX_VARS: [&str; 5] = [
    "SLURM_ARRAY_TASK_ID",
    "SGE_TASK_ID",
    "LSB_JOBINDEX",
    "PBS_ARRAY_INDEX",
    "PBS_ARRAYID",
];

/// The variables of one batch system's job array.
struct System {
    /// The task's index.
    id: &'static str,
    /// The first index, and its value when the variable is absent.
    first: (Option<&'static str>, u64),
    /// The number of tasks.
    count: Option<&'static str>,
    /// The last index.
    last: Option<&'static str>,
    /// The step between indices.
    step: Option<&'static str>,
    /// What to do when the index is out of range.
    hint: &'static str,
    /// A value of `id` that means "not an array job".
    not_an_array: Option<&'static str>,
}

const SYSTEMS: [System; 5] = [
    System {
        id: "SLURM_ARRAY_TASK_ID",
        first: (Some("SLURM_ARRAY_TASK_MIN"), 0),
        count: Some("SLURM_ARRAY_TASK_COUNT"),
        last: Some("SLURM_ARRAY_TASK_MAX"),
        step: Some("SLURM_ARRAY_TASK_STEP"),
        hint: " (an array given as a list, --array=1,5,9, has no such position: use a range, --array=0-15)",
        not_an_array: None,
    },
    System {
        id: "SGE_TASK_ID",
        first: (Some("SGE_TASK_FIRST"), 1),
        count: None,
        last: Some("SGE_TASK_LAST"),
        step: Some("SGE_TASK_STEPSIZE"),
        hint: "",
        not_an_array: Some("undefined"),
    },
    System {
        id: "LSB_JOBINDEX",
        first: (None, 1),
        count: None,
        last: Some("LSB_JOBINDEX_END"),
        step: Some("LSB_JOBINDEX_STEP"),
        hint: " (number the array from 1: -J \"name[1-N]\")",
        not_an_array: Some("0"),
    },
    System {
        id: "PBS_ARRAY_INDEX",
        first: (None, 0),
        count: None,
        last: None,
        step: None,
        hint: " (number the array from 0: #PBS -J 0-<N-1>)",
        not_an_array: None,
    },
    System {
        id: "PBS_ARRAYID",
        first: (None, 0),
        count: None,
        last: None,
        step: None,
        hint: " (number the array from 0: #PBS -t 0-<N-1>)",
        not_an_array: None,
    },
];

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/N` (`0 ≤ i < N`), `auto` or `auto/N` (the job array index of the batch
    /// system, read from this process's environment; see the module).
    pub fn parse(s: &str) -> Result<Self, ShardError> {
        Self::parse_with(s, |var| std::env::var(var).ok())
    }

    /// [`parse`](Self::parse) with the environment given by `env` (the value of a
    /// variable, `None` when it is not set).
    pub fn parse_with(s: &str, env: impl Fn(&str) -> Option<String>) -> Result<Self, ShardError> {
        let bad = || ShardError::Syntax(s.to_string());
        let (i, n) = match s.split_once('/') {
            Some((i, n)) => (i.trim(), Some(n.trim())),
            None => (s.trim(), None),
        };
        let count = n
            .map(|n| n.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(bad))
            .transpose()?;
        if i == "auto" {
            return Self::from_array(count, env);
        }
        let (index, count) = (
            i.parse::<usize>().map_err(|_| bad())?,
            count.ok_or_else(bad)?,
        );
        if index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// The shard of this job array task, `count` the number of shards if given (`auto/N`).
    fn from_array(
        count: Option<usize>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, ShardError> {
        let var = |name: &'static str| env(name).map(|v| v.trim().to_string());
        let number = |name: &'static str, value: String| {
            value.parse::<u64>().map_err(|_| ShardError::NotANumber {
                var: name,
                value: value.clone(),
            })
        };
        let optional = |name: Option<&'static str>| -> Result<Option<u64>, ShardError> {
            match name.and_then(|n| var(n).map(|v| (n, v))) {
                Some((n, v)) => number(n, v).map(Some),
                None => Ok(None),
            }
        };
        let Some((sys, id)) = SYSTEMS.iter().find_map(|sys| {
            var(sys.id)
                .filter(|v| Some(v.as_str()) != sys.not_an_array)
                .map(|v| (sys, v))
        }) else {
            return Err(ShardError::NoArray);
        };
        let id = number(sys.id, id)?;
        let first = optional(sys.first.0)?.unwrap_or(sys.first.1);
        let step = optional(sys.step)?.unwrap_or(1).max(1);
        let last = optional(sys.last)?;
        let from_last = last
            .and_then(|l| l.checked_sub(first))
            .map(|d| d / step + 1);
        let listed = optional(sys.count)?;
        // A list (`--array=1,5,9`) has a count that is not the size of its range.
        let irregular = matches!((listed, from_last), (Some(c), Some(r)) if c != r);
        let found = listed.or(from_last).map(|c| c as usize);
        let names = [sys.count, sys.last]
            .into_iter()
            .flatten()
            .filter(|n| var(n).is_some())
            .collect::<Vec<_>>()
            .join(", ");
        let count = match (found, count) {
            (Some(f), Some(g)) if f != g => {
                return Err(ShardError::CountMismatch {
                    given: g,
                    found: f,
                    from: names,
                })
            }
            (Some(c), _) | (None, Some(c)) => c,
            (None, None) => return Err(ShardError::NoCount { var: sys.id, id }),
        };
        let last = last.unwrap_or(first + (count as u64).saturating_sub(1) * step);
        let array = match step {
            1 => format!("{first}..={last}"),
            _ => format!("{first}..={last} in steps of {step}"),
        };
        let out_of_range = || ShardError::OutOfRange {
            var: sys.id,
            id,
            count,
            array: array.clone(),
            hint: sys.hint,
        };
        let offset = id.checked_sub(first).ok_or_else(out_of_range)?;
        if irregular || offset % step != 0 || offset / step >= count as u64 {
            return Err(out_of_range());
        }
        Ok(Self {
            index: (offset / step) as usize,
            count,
        })
    }

    /// Whether run `k` belongs to this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Shard::parse_with` in the environment `vars`.
    fn with(s: &str, vars: &[(&str, &str)]) -> Result<Shard, ShardError> {
        Shard::parse_with(s, |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        })
    }

    fn shard(index: usize, count: usize) -> Result<Shard, ShardError> {
        Ok(Shard { index, count })
    }

    #[test]
    fn shards_partition() {
        let s = Shard::parse("1/3").unwrap();
        assert!(s.owns(4) && !s.owns(3));
        for bad in ["3/3", "x", "1", "0/0", "-1/2", "auto/0", "auto/x", "1/auto"] {
            assert_eq!(with(bad, &[]), Err(ShardError::Syntax(bad.into())), "{bad}");
        }
        assert_eq!(with(" 2 / 5 ", &[]), shard(2, 5));
    }

    #[test]
    fn slurm_ranges_from_zero_or_one_with_a_step() {
        let zero = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "15"),
            ("SLURM_ARRAY_TASK_COUNT", "16"),
        ];
        assert_eq!(with("auto", &zero), shard(7, 16));
        assert_eq!(with("auto/16", &zero), shard(7, 16));
        // `--array=1-16`: task 16 is shard 15.
        let one = [
            ("SLURM_ARRAY_TASK_ID", "16"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "16"),
        ];
        assert_eq!(with("auto", &one), shard(15, 16));
        // `--array=10-40:10`: 4 tasks.
        let step = [
            ("SLURM_ARRAY_TASK_ID", "30"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_MAX", "40"),
            ("SLURM_ARRAY_TASK_STEP", "10"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(with("auto", &step), shard(2, 4));
        // Only the index: the count from auto/N, the array from 0.
        let bare = [("SLURM_ARRAY_TASK_ID", "3")];
        assert_eq!(with("auto/4", &bare), shard(3, 4));
        let e = with("auto", &bare).unwrap_err();
        assert_eq!(
            e,
            ShardError::NoCount {
                var: "SLURM_ARRAY_TASK_ID",
                id: 3
            }
        );
        assert!(e.to_string().contains("give it as auto/N"), "{e}");
    }

    #[test]
    fn slurm_errors_name_the_variable_and_its_value() {
        let e = with("auto", &[("SLURM_ARRAY_TASK_ID", "x1")]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "auto: SLURM_ARRAY_TASK_ID=\"x1\" is not a whole number"
        );
        let e = with(
            "auto",
            &[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_MAX", "-3")],
        )
        .unwrap_err();
        assert!(e.to_string().contains("SLURM_ARRAY_TASK_MAX=\"-3\""), "{e}");
        // The environment says 16 tasks, the command line 8.
        let e = with(
            "auto/8",
            &[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "15"),
                ("SLURM_ARRAY_TASK_COUNT", "16"),
            ],
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "auto/8: the job array has 16 tasks (SLURM_ARRAY_TASK_COUNT, SLURM_ARRAY_TASK_MAX)"
        );
        // Beyond the count of auto/N.
        let e = with("auto/4", &[("SLURM_ARRAY_TASK_ID", "4")]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("auto: SLURM_ARRAY_TASK_ID=4 is not task 0..4 of the array 0..=3"),
            "{e}"
        );
        // A list, `--array=1,5,9`: 3 tasks but the range 1..=9.
        let e = with(
            "auto",
            &[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "9"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                ShardError::OutOfRange {
                    id: 5,
                    count: 3,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("--array=0-15"), "{e}");
        // Below the first index.
        let e = with(
            "auto",
            &[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "4"),
            ],
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                ShardError::OutOfRange {
                    id: 0,
                    count: 4,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn sge_lsf_and_pbs() {
        // SGE `-t 1-16`, and `-t 2-10:4` (tasks 2, 6, 10).
        let sge = [
            ("SGE_TASK_ID", "1"),
            ("SGE_TASK_FIRST", "1"),
            ("SGE_TASK_LAST", "16"),
            ("SGE_TASK_STEPSIZE", "1"),
        ];
        assert_eq!(with("auto", &sge), shard(0, 16));
        let sge = [
            ("SGE_TASK_ID", "10"),
            ("SGE_TASK_FIRST", "2"),
            ("SGE_TASK_LAST", "10"),
            ("SGE_TASK_STEPSIZE", "4"),
        ];
        assert_eq!(with("auto", &sge), shard(2, 3));
        let off_step = [
            ("SGE_TASK_ID", "7"),
            ("SGE_TASK_FIRST", "2"),
            ("SGE_TASK_LAST", "10"),
            ("SGE_TASK_STEPSIZE", "4"),
        ];
        assert!(matches!(
            with("auto", &off_step),
            Err(ShardError::OutOfRange { id: 7, .. })
        ));
        // Not an array job: SGE says "undefined", LSF 0.
        for (var, value) in [("SGE_TASK_ID", "undefined"), ("LSB_JOBINDEX", "0")] {
            let e = with("auto/4", &[(var, value)]).unwrap_err();
            assert_eq!(e, ShardError::NoArray);
            assert!(
                e.to_string().contains(
                    "SLURM_ARRAY_TASK_ID, SGE_TASK_ID, LSB_JOBINDEX, PBS_ARRAY_INDEX, PBS_ARRAYID"
                ),
                "{e}"
            );
        }
        // LSF `-J "s[1-8]"`, numbered from 1.
        let lsf = [("LSB_JOBINDEX", "8"), ("LSB_JOBINDEX_END", "8")];
        assert_eq!(with("auto", &lsf), shard(7, 8));
        assert_eq!(with("auto/8", &[("LSB_JOBINDEX", "1")]), shard(0, 8));
        // PBS Pro and Torque give the index only, from 0.
        assert_eq!(with("auto/16", &[("PBS_ARRAY_INDEX", "15")]), shard(15, 16));
        assert_eq!(with("auto/2", &[("PBS_ARRAYID", "0")]), shard(0, 2));
        let e = with("auto/16", &[("PBS_ARRAY_INDEX", "16")]).unwrap_err();
        assert!(e.to_string().contains("#PBS -J 0-<N-1>"), "{e}");
        let e = with("auto", &[("PBS_ARRAYID", "3")]).unwrap_err();
        assert_eq!(
            e,
            ShardError::NoCount {
                var: "PBS_ARRAYID",
                id: 3
            }
        );
        // Slurm first when several are set.
        let both = [("PBS_ARRAYID", "1"), ("SLURM_ARRAY_TASK_ID", "0")];
        assert_eq!(with("auto/2", &both), shard(0, 2));
        assert_eq!(with("auto", &[]), Err(ShardError::NoArray));
    }
}
