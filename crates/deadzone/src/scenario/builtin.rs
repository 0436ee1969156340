//! The built-in scenarios `main` and `paper` of docs/scenario.md.

use super::*;
use crate::plant::ArmParams;

impl Scenario {
    /// The `main` scenario of docs/scenario.md.
    pub fn main() -> Self {
        Self {
            name: "main".into(),
            case: Case::ALL.to_vec(),
            condition: Condition::ALL.to_vec(),
            horizon: 72.0,
            x0: None,
            dhat0: [0.0; 2],
            plant: ArmParams::default(),
            deadzone: DeadzoneSpec::default(),
            reference: ReferenceSpec {
                period: 18.0,
                amplitude: Amplitude::OfOutput(1.0),
                offset: 0.0,
            },
            sim: SimSpec::default(),
            design: DesignSpec::default(),
            flex: CaseOverrides::default(),
            flexdamp: CaseOverrides::default(),
            model: None,
            tuning: CaseOverrides::default(),
            analysis: AnalysisSpec::default(),
            compensator: CompensatorSpec::default(),
            truth: None,
            robust: None,
            pid: None,
            sensors: None,
            actuator: Default::default(),
            estimator: Default::default(),
            sweep: Vec::new(),
            montecarlo: None,
            output: OutputSpec::default(),
            theorem: TheoremSpec::default(),
            mimo: None,
        }
    }

    /// The `paper` scenario of docs/scenario.md: `r_d = sin(2πt/1800)` over 1800 s (1.8 M steps a
    /// run); its CSV keeps every 100th control instant.
    pub fn paper() -> Self {
        let mut s = Self::main();
        s.name = "paper".into();
        s.horizon = 1800.0;
        s.reference = ReferenceSpec {
            period: 1800.0,
            amplitude: Amplitude::OfInput(1.0),
            offset: 0.0,
        };
        s.sim.csv_every = 100;
        s
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "main" => Some(Self::main()),
            "paper" => Some(Self::paper()),
            _ => None,
        }
    }
}
