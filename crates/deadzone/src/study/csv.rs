//! The records of a study as CSV ([`records_csv`]): one row a run.

use super::metric::Metric;
use super::record::RunRecord;

/// The records as CSV: index, the study variables, case, condition, true widths, status,
/// every metric, and the failure reason.
pub fn records_csv(records: &[RunRecord]) -> String {
    records_csv_with(records, &[], |_| Vec::new())
}

/// As [`records_csv`], with the columns `extra` before the failure reason, their cells of a
/// record given by `cells` (one a column, written as given: text that may hold a comma must
/// come quoted).
pub fn records_csv_with(
    records: &[RunRecord],
    extra: &[&str],
    cells: impl Fn(&RunRecord) -> Vec<String>,
) -> String {
    let names: Vec<&str> = records
        .first()
        .map(|r| r.values.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let mut s = String::from("index");
    for n in &names {
        s += &format!(",{n}");
    }
    s += ",case,condition,d_plus,d_minus,status";
    for m in Metric::ALL {
        s += &format!(",{m}");
    }
    for e in extra {
        s += &format!(",{e}");
    }
    s += ",failure\n";
    let mut buf = crate::output::Shortest::new();
    for r in records {
        s += &r.index.to_string();
        for (_, v) in &r.values {
            s.push(',');
            s += buf.format(*v);
        }
        s += &format!(",{},{},", r.case, r.condition);
        s += buf.format(r.d[0]);
        s.push(',');
        s += buf.format(r.d[1]);
        s += &format!(",{}", r.status);
        for m in Metric::ALL {
            s.push(',');
            if let Some(x) = r.metrics.as_ref().map(|mm| m.of(mm)) {
                s += buf.format(x);
            }
        }
        for c in cells(r)
            .iter()
            .chain(std::iter::repeat(&String::new()))
            .take(extra.len())
        {
            s.push(',');
            s += c;
        }
        s.push(',');
        if let Some(f) = &r.failure {
            s += &format!("\"{}\"", f.replace('"', "'"));
        }
        s.push('\n');
    }
    s
}
