//! Names and units of a plant's signals: the states `x`, the input `u`, the output `y = h(x)`
//! and time, as a scenario declares them (`[model.units]`) or as the built-in arm has them.
//! CSV headers, JSON reports, figure axes and failure messages take their words from here, so a
//! DC motor's deadzone reads in volts and a tank's level in metres, never in the arm's units.

use serde::{Deserialize, Serialize};

/// One signal: its name (a CSV column, a legend entry) and its unit, if the scenario gave one.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Signal {
    /// The name, e.g. `theta`.
    pub name: String,
    /// The unit, e.g. `rad`; `None` where the scenario declares none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

impl Signal {
    /// A signal with a unit.
    pub fn new(name: &str, unit: Option<&str>) -> Self {
        Self {
            name: name.into(),
            unit: unit.map(Into::into),
        }
    }

    /// The unit in brackets, `[rad]`, or `(no unit given)`.
    pub fn unit_label(&self) -> String {
        unit_label(self.unit.as_deref())
    }

    /// An axis label: `name [unit]`, or `name (no unit given)`.
    pub fn label(&self) -> String {
        format!("{} {}", self.name, self.unit_label())
    }
}

/// `[unit]`, or `(no unit given)` when there is none: a figure says so plainly instead of
/// inventing one.
pub fn unit_label(unit: Option<&str>) -> String {
    match unit {
        Some(u) if !u.is_empty() => format!("[{u}]"),
        _ => "(no unit given)".into(),
    }
}

/// The CSV columns that are not the plant's states, output or input.
pub const RESERVED_COLUMNS: [&str; 6] = ["t", "zm1", "w", "v", "dhat_plus", "dhat_minus"];

/// The signals of a plant.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Signals {
    /// The states `x₁ … x_n`, in order.
    pub states: Vec<Signal>,
    /// The plant input `u` (also the unit of `w`, `v` and the deadzone widths).
    pub input: Signal,
    /// The output `y = h(x)` (also the unit of `z_m1` and of the tracking error).
    pub output: Signal,
    /// Time (the simulator works in seconds; the unit is a label).
    pub time: Signal,
}

impl Signals {
    /// The flexible-joint arm (46): link angle and rate, motor angle and rate, motor torque in
    /// N·m, output the link angle `y = x₁` in rad.
    pub fn arm() -> Self {
        let s = |name: &str, unit: &str| Signal::new(name, Some(unit));
        Self {
            states: vec![
                s("x1", "rad"),
                s("x2", "rad/s"),
                s("x3", "rad"),
                s("x4", "rad/s"),
            ],
            input: s("u", "N m"),
            output: s("y", "rad"),
            time: s("t", "s"),
        }
    }

    /// `n` states named `x1 … xn`, input `u`, output `y`, no units but seconds.
    pub fn unnamed(n: usize) -> Self {
        Self {
            states: (1..=n)
                .map(|i| Signal::new(&format!("x{i}"), None))
                .collect(),
            input: Signal::new("u", None),
            output: Signal::new("y", None),
            time: Signal::new("t", Some("s")),
        }
    }

    /// The CSV column names of the states: their names. A text plant's states cannot be named
    /// like another column (`t`, `zm1`, `w`, `v`, `dhat_plus`, `dhat_minus`, the output's or
    /// the input's: refused when the model is read); the signals of a plant written in Rust
    /// that does name one so have that state written `x_<name>`.
    pub fn state_columns(&self) -> Vec<String> {
        self.states
            .iter()
            .map(|s| {
                let n = s.name.as_str();
                if RESERVED_COLUMNS.contains(&n) || n == self.output.name || n == self.input.name {
                    format!("x_{n}")
                } else {
                    s.name.clone()
                }
            })
            .collect()
    }

    /// The name of state `i` (from 0), or `x{i+1}` past the declared ones.
    pub fn state_name(&self, i: usize) -> String {
        self.states
            .get(i)
            .map_or_else(|| format!("x{}", i + 1), |s| s.name.clone())
    }

    /// A state vector in words: `[theta = 0.1 rad, omega = -2 rad/s]`.
    pub fn describe_state(&self, x: &[f64]) -> String {
        let parts: Vec<String> = x
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let unit = self
                    .states
                    .get(i)
                    .and_then(|s| s.unit.as_deref())
                    .map_or(String::new(), |u| format!(" {u}"));
                format!(
                    "{} = {}{unit}",
                    self.state_name(i),
                    crate::format::number(*v)
                )
            })
            .collect();
        format!("[{}]", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_say_when_a_unit_is_missing() {
        assert_eq!(Signal::new("theta", Some("rad")).label(), "theta [rad]");
        assert_eq!(Signal::new("y", None).label(), "y (no unit given)");
        assert_eq!(Signal::new("y", Some("")).label(), "y (no unit given)");
    }

    #[test]
    fn states_are_described_by_name_and_unit() {
        let mut s = Signals::unnamed(2);
        s.states[0] = Signal::new("theta", Some("rad"));
        assert_eq!(s.describe_state(&[0.1, -2.0]), "[theta = 0.1 rad, x2 = -2]");
        assert_eq!(s.state_name(5), "x6");
    }

    #[test]
    fn state_columns_never_repeat_another_column() {
        let mut s = Signals::unnamed(3);
        for (st, name) in s.states.iter_mut().zip(["y", "v", "i"]) {
            st.name = name.into();
        }
        s.output.name = "gap".into();
        assert_eq!(s.state_columns(), ["y", "x_v", "i"]);
        s.output.name = "y".into();
        assert_eq!(s.state_columns(), ["x_y", "x_v", "i"]);
    }
}
