//! The metrics a study tabulates and plots, by name.

use std::fmt;
use std::str::FromStr;

use crate::metrics::Metrics;

/// One column of [`Metrics`] (see there for the definitions and units).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// `rms`: RMS of `e` \[rad\].
    Rms,
    /// `rms_last20`: RMS of `e` over the last 20 % \[rad\].
    RmsLast20,
    /// `max_abs`: `max |e|` \[rad\].
    MaxAbs,
    /// `max_abs_last20`: `max |e|` over the last 20 % \[rad\].
    MaxAbsLast20,
    /// `iae`: `T_s Σ |e_k|` \[rad·s\].
    Iae,
    /// `ise`: `T_s Σ e_k²` \[rad²·s\].
    Ise,
    /// `itae`: `T_s Σ t_k |e_k|` \[rad·s²\].
    Itae,
    /// `final_dhat_plus`: `d̂₊` at the end \[N·m\].
    FinalDhatPlus,
    /// `final_dhat_minus`: `d̂₋` at the end \[N·m\].
    FinalDhatMinus,
    /// `min_abs_w`: `min |w_k|`, `k ≥ 1` \[N·m\].
    MinAbsW,
}

/// A name that is not one of [`Metric::NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown metric {name:?}; the metrics are {}", Metric::NAMES.join(", "))]
pub struct UnknownMetric {
    /// The name given.
    pub name: String,
}

impl Metric {
    /// Every metric, in the order of the summary columns.
    pub const ALL: [Metric; 10] = [
        Metric::Rms,
        Metric::RmsLast20,
        Metric::MaxAbs,
        Metric::MaxAbsLast20,
        Metric::Iae,
        Metric::Ise,
        Metric::Itae,
        Metric::FinalDhatPlus,
        Metric::FinalDhatMinus,
        Metric::MinAbsW,
    ];

    /// The names of [`ALL`](Self::ALL), as in files and on the command line.
    pub const NAMES: [&'static str; 10] = [
        "rms",
        "rms_last20",
        "max_abs",
        "max_abs_last20",
        "iae",
        "ise",
        "itae",
        "final_dhat_plus",
        "final_dhat_minus",
        "min_abs_w",
    ];

    /// The metric's name (a column of `summary.csv`).
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// Its value in `m`.
    pub fn of(self, m: &Metrics) -> f64 {
        match self {
            Metric::Rms => m.rms,
            Metric::RmsLast20 => m.rms_last20,
            Metric::MaxAbs => m.max_abs,
            Metric::MaxAbsLast20 => m.max_abs_last20,
            Metric::Iae => m.iae,
            Metric::Ise => m.ise,
            Metric::Itae => m.itae,
            Metric::FinalDhatPlus => m.final_dhat_plus,
            Metric::FinalDhatMinus => m.final_dhat_minus,
            Metric::MinAbsW => m.min_abs_w,
        }
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Metric {
    type Err = UnknownMetric;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| Self::ALL[i])
            .ok_or_else(|| UnknownMetric { name: s.into() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_a_typo_lists_them() {
        for m in Metric::ALL {
            assert_eq!(m.name().parse::<Metric>().unwrap(), m);
        }
        let e = "rms_lsat20".parse::<Metric>().unwrap_err().to_string();
        assert!(
            e.contains("\"rms_lsat20\"") && e.contains("rms_last20, max_abs"),
            "{e}"
        );
    }
}
