//! docs/scenario.md's acceptance table for the `main` scenario, and the check of a run against
//! it to the significant digits the table gives.

use crate::run::RunOutcome;
use crate::scenario::{Case, Condition};

/// One row: the run and its expected metrics, with the significant digits they are given to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Case.
    pub case: Case,
    /// Condition.
    pub condition: Condition,
    /// RMS of `e` over all control instants.
    pub rms: f64,
    /// RMS over the last 20 %.
    pub rms_last20: f64,
    /// `max |e|`.
    pub max_abs: f64,
    /// Final `d̂₊`.
    pub dhat_plus: f64,
    /// Final `d̂₋`.
    pub dhat_minus: f64,
    /// Significant digits of the error columns (the widths have 4).
    pub digits: i32,
}

const fn row(case: Case, condition: Condition, e: [f64; 3], dhat: [f64; 2], digits: i32) -> Row {
    Row {
        case,
        condition,
        rms: e[0],
        rms_last20: e[1],
        max_abs: e[2],
        dhat_plus: dhat[0],
        dhat_minus: dhat[1],
        digits,
    }
}

/// The acceptance table of docs/scenario.md (`main`).
pub const TABLE: [Row; 6] = [
    row(
        Case::Flex,
        Condition::Nodz,
        [5.285e-05, 4.749e-05, 8.608e-05],
        [0.0, 0.0],
        4,
    ),
    row(
        Case::Flex,
        Condition::Dz,
        [1.01e-02, 1.03e-02, 1.07e-02],
        [0.0, 0.0],
        3,
    ),
    row(
        Case::Flex,
        Condition::Dzcomp,
        [1.161e-03, 3.610e-05, 6.423e-03],
        [0.1982, 0.1989],
        4,
    ),
    row(
        Case::Flexdamp,
        Condition::Nodz,
        [1.825e-06, 1.654e-06, 2.964e-06],
        [0.0, 0.0],
        4,
    ),
    row(
        Case::Flexdamp,
        Condition::Dz,
        [3.574e-04, 3.633e-04, 3.755e-04],
        [0.0, 0.0],
        4,
    ),
    row(
        Case::Flexdamp,
        Condition::Dzcomp,
        [4.106e-05, 1.154e-06, 2.379e-04],
        [0.1985, 0.1988],
        4,
    ),
];

/// Whether `value` rounds to `expected` at `digits` significant digits (0 must be exactly 0).
pub fn agrees(value: f64, expected: f64, digits: i32) -> bool {
    if expected == 0.0 {
        return value == 0.0;
    }
    let scale = 10f64.powi(expected.abs().log10().floor() as i32 - (digits - 1));
    (value / scale).round() == (expected / scale).round()
}

/// The mismatches of `outcomes` against the table, in words (empty when every row that
/// `outcomes` holds agrees). Outcomes of other runs are ignored; a missing row is not an error.
pub fn mismatches(outcomes: &[RunOutcome]) -> Vec<String> {
    let mut out = Vec::new();
    for r in TABLE {
        let Some(o) = outcomes
            .iter()
            .find(|o| o.spec.case() == r.case.name() && o.spec.condition == r.condition)
        else {
            continue;
        };
        let m = &o.metrics;
        for (name, v, e, d) in [
            ("RMS e", m.rms, r.rms, r.digits),
            ("RMS e, last 20 %", m.rms_last20, r.rms_last20, r.digits),
            ("max abs e", m.max_abs, r.max_abs, r.digits),
            ("final dhat_plus", m.final_dhat_plus, r.dhat_plus, 4),
            ("final dhat_minus", m.final_dhat_minus, r.dhat_minus, 4),
        ] {
            if o.failure.is_some() || !agrees(v, e, d) {
                out.push(format!(
                    "{}: {name} = {v:.6e}, docs/scenario.md gives {e:e}",
                    o.spec.stem()
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding() {
        assert!(agrees(1.0123e-2, 1.01e-2, 3));
        assert!(!agrees(1.0163e-2, 1.01e-2, 3));
        assert!(agrees(3.754970e-4, 3.755e-4, 4));
        assert!(agrees(0.0, 0.0, 4) && !agrees(1e-300, 0.0, 4));
    }
}
