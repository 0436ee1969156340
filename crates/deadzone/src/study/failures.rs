//! The failed runs of a study, summarized for people: how many, how many for each kind of
//! reason, and the first few in full (every one is in the record file and `records.csv`).

use super::RunRecord;

/// How many failed runs a summary shows in full.
pub const SHOWN: usize = 3;

/// The failed runs of a study (see the module).
#[derive(Debug, Clone, PartialEq)]
pub struct Failures<'a> {
    /// All runs.
    pub total: usize,
    /// The failed ones, by index.
    pub failed: Vec<&'a RunRecord>,
    /// Each kind of reason ([`kind`]) with its count, the most frequent first.
    pub by_kind: Vec<(String, usize)>,
}

impl<'a> Failures<'a> {
    /// The failed runs among `records`.
    pub fn of(records: &'a [RunRecord]) -> Self {
        let failed: Vec<&RunRecord> = records.iter().filter(|r| !r.ok()).collect();
        let mut by_kind: Vec<(String, usize)> = Vec::new();
        for r in &failed {
            let k = kind(r.failure.as_deref().unwrap_or("no reason recorded"));
            match by_kind.iter_mut().find(|(name, _)| *name == k) {
                Some((_, n)) => *n += 1,
                None => by_kind.push((k, 1)),
            }
        }
        // Stable: kinds of equal count stay in the order of their first run.
        by_kind.sort_by_key(|(_, n)| std::cmp::Reverse(*n));
        Self {
            total: records.len(),
            failed,
            by_kind,
        }
    }

    /// The summary as Markdown: the counts, a table of the kinds, and the first
    /// [`SHOWN`] failed runs with their values and reason; empty without a failed run.
    pub fn markdown(&self) -> String {
        if self.failed.is_empty() {
            return String::new();
        }
        let mut md = format!(
            "\n## Failed runs\n\n{} of {} runs failed (every one is in records.csv).\n\n| runs | reason |\n|---|---|\n",
            self.failed.len(),
            self.total
        );
        for (k, n) in &self.by_kind {
            md += &format!("| {n} | {} |\n", cell(k));
        }
        md += "\nThe first:\n\n| index | case | condition | values | reason |\n|---|---|---|---|---|\n";
        for r in self.failed.iter().take(SHOWN) {
            md += &format!(
                "| {} | {} | {} | {} | {} |\n",
                r.index,
                r.case,
                r.condition,
                values(r),
                cell(r.failure.as_deref().unwrap_or(""))
            );
        }
        md
    }
}

/// `text` in a Markdown table cell: its `|` (as in `|x1|`) escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// `field = value, …` of a run's study variables.
fn values(r: &RunRecord) -> String {
    let items: Vec<String> = (r.values.iter())
        .map(|(f, v)| format!("{f} = {}", crate::format::number(*v)))
        .collect();
    items.join(", ")
}

/// The kind of a failure's reason: its cause without the run's numbers (when, where, the
/// state), so that runs stopped for the same cause count together. "simulation stopped at
/// t = 1.2 s (control step 1200): |x1| = 7e4 exceeds the bound 1e6 (sim.state_bound); x =
/// […]" is "|x1| = … exceeds the bound … (sim.state_bound)".
pub fn kind(reason: &str) -> String {
    let cause = reason.split_once("): ").map_or(reason, |(_, c)| c);
    let cause: Vec<char> = cause
        .split_once("; x = ")
        .map_or(cause, |(c, _)| c)
        .chars()
        .collect();
    let digit = |k: usize| cause.get(k).is_some_and(char::is_ascii_digit);
    let mut out = String::with_capacity(cause.len());
    let mut k = 0;
    while k < cause.len() {
        let c = cause[k];
        // A number starts with a digit, or a sign or point before one, not inside a name
        // (`x1`, `zm1` keep their digits).
        let in_name = k > 0 && (cause[k - 1].is_alphanumeric() || cause[k - 1] == '_');
        let starts = c.is_ascii_digit() || matches!(c, '-' | '+' | '.') && digit(k + 1);
        if in_name || !starts {
            out.push(c);
            k += 1;
            continue;
        }
        // Its digits, points and exponent (`7.5e4`, `2e+05`).
        k += 1;
        while k < cause.len() {
            let exponent = matches!(cause[k], 'e' | 'E')
                && (digit(k + 1) || matches!(cause.get(k + 1), Some('-' | '+')) && digit(k + 2));
            if exponent {
                k += 2;
            } else if cause[k].is_ascii_digit() || cause[k] == '.' {
                k += 1;
            } else {
                break;
            }
        }
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_leave_out_the_numbers_of_a_run() {
        let a = "simulation stopped at t = 1.2 s (control step 1200): |x1| = 7.5e4 exceeds the bound 1e6 (sim.state_bound); x = [1, 2]";
        let b = "simulation stopped at t = 3 s (control step 3000): |x1| = 2e+05 exceeds the bound 1e6 (sim.state_bound); x = [3, 4]";
        assert_eq!(kind(a), "|x1| = … exceeds the bound … (sim.state_bound)");
        assert_eq!(kind(a), kind(b));
        // Names with digits keep them; a reason without the simulator's prefix stays whole.
        assert_eq!(kind("zm1 = NaN is not finite"), "zm1 = NaN is not finite");
        assert_eq!(
            kind("plant.I: must be finite and > 0, got -1.5"),
            "plant.I: must be finite and > …, got …"
        );
    }

    fn record(index: usize, failure: Option<&str>) -> RunRecord {
        RunRecord {
            index,
            values: vec![("design.p".into(), index as f64)],
            case: "flex".into(),
            condition: crate::scenario::Condition::Dzcomp,
            d: [0.2, 0.2],
            status: crate::run::Status::of(failure.as_ref()),
            failure: failure.map(str::to_string),
            metrics: None,
            profile: None,
        }
    }

    /// The failures counted by kind, the most frequent first, the first few in full, and a
    /// `|` of a reason escaped in its table cell.
    #[test]
    fn failures_are_counted_by_kind_and_the_first_shown() {
        let stop = |t: &str, v: &str| {
            format!("simulation stopped at t = {t} s (control step 1): |x1| = {v} exceeds the bound 1e6 (sim.state_bound); x = [0]")
        };
        let (a, b) = (stop("1", "2e6"), stop("3", "5e6"));
        let records = [
            record(0, None),
            record(1, Some("zm1 = NaN is not finite")),
            record(2, Some(&a)),
            record(3, Some(&b)),
            record(4, None),
        ];
        let f = Failures::of(&records);
        assert_eq!((f.total, f.failed.len()), (5, 3));
        assert_eq!(
            f.by_kind,
            [
                (
                    "|x1| = … exceeds the bound … (sim.state_bound)".to_string(),
                    2
                ),
                ("zm1 = NaN is not finite".to_string(), 1)
            ]
        );
        let md = f.markdown();
        assert!(md.contains("3 of 5 runs failed"), "{md}");
        assert!(md.contains("| 2 | \\|x1\\| = … exceeds"), "{md}");
        assert!(
            md.contains("| 1 | flex | dzcomp | design.p = 1 | zm1 = NaN is not finite |"),
            "{md}"
        );
        assert_eq!(Failures::of(&records[..1]).markdown(), "");
    }
}
