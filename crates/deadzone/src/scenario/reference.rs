//! `[reference]`: the reference input `r_d(t) = amp sin(2π t / period)` of the reference
//! model, its amplitude given as that of `z_m1` (`a`) or of `r_d` itself (`amp`).

use serde::{Deserialize, Serialize};

/// The amplitude of the reference: `a = …` or `amp = …` in the file, one of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Amplitude {
    /// `a`: the amplitude of `z_m1` (units of `y`), `amp = F[0]·a`.
    OfOutput(f64),
    /// `amp`: the amplitude of `r_d` itself.
    OfInput(f64),
}

/// The reference input `r_d(t) = amp sin(2π t / period)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ReferenceFile", into = "ReferenceFile")]
pub struct ReferenceSpec {
    /// Period \[s\].
    pub period: f64,
    /// The amplitude (`a = 1` when the file gives neither `a` nor `amp`).
    pub amplitude: Amplitude,
    /// Operating point of `z_m1` (units of `y`): adds `F[0]·offset` to `r_d` and starts
    /// `z_m` at `[offset, 0, …]` unless `zm0` is given.
    pub offset: f64,
}

impl ReferenceSpec {
    /// The amplitude `a` of `z_m1` (units of `y`): the file's `a`, or `amp/F₀` when it gives
    /// `amp` (the DC gain from `r_d` to `z_m1` is `1/F₀`).
    pub fn zm_amplitude(&self, f0: f64) -> f64 {
        match self.amplitude {
            Amplitude::OfOutput(a) => a,
            Amplitude::OfInput(amp) => amp / f0,
        }
    }
}

/// `[reference]` as written in the file: `a` and `amp` exclude each other.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct ReferenceFile {
    period: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    a: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    amp: Option<f64>,
    offset: f64,
}

/// The defaults of the fields the file leaves out: neither amplitude (so that giving one is
/// never "both").
impl Default for ReferenceFile {
    fn default() -> Self {
        Self {
            period: ReferenceSpec::default().period,
            a: None,
            amp: None,
            offset: 0.0,
        }
    }
}

impl TryFrom<ReferenceFile> for ReferenceSpec {
    type Error = &'static str;

    fn try_from(f: ReferenceFile) -> Result<Self, Self::Error> {
        let amplitude = match (f.a, f.amp) {
            (Some(_), Some(_)) => {
                return Err(
                    "reference.amp: give either reference.a (the z_m1 amplitude) or reference.amp, not both",
                )
            }
            (Some(a), None) => Amplitude::OfOutput(a),
            (None, Some(amp)) => Amplitude::OfInput(amp),
            (None, None) => Amplitude::OfOutput(1.0),
        };
        Ok(Self {
            period: f.period,
            amplitude,
            offset: f.offset,
        })
    }
}

impl From<ReferenceSpec> for ReferenceFile {
    fn from(r: ReferenceSpec) -> Self {
        let (a, amp) = match r.amplitude {
            Amplitude::OfOutput(a) => (Some(a), None),
            Amplitude::OfInput(amp) => (None, Some(amp)),
        };
        Self {
            period: r.period,
            a,
            amp,
            offset: r.offset,
        }
    }
}

impl Default for ReferenceSpec {
    fn default() -> Self {
        Self {
            period: 18.0,
            amplitude: Amplitude::OfOutput(1.0),
            offset: 0.0,
        }
    }
}
