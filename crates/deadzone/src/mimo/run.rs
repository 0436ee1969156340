//! The runs of a scenario whose plant has several inputs ([`run_square`]): its design, one
//! closed-loop run per condition, the metrics of every output.

use crate::metrics::Metrics;
use crate::plant::model::MAX_STATES;
use crate::scenario::{Condition, Scenario, ScenarioError};
use crate::signals::{Signal, Signals};
use crate::sim::SimConfig;

use super::design::SquareDesign;
use super::plant::MAX_INPUTS;
use super::sim::{simulate, SquareSimError, SquareTrajectory};
use super::text::TextSquarePlant;

/// One condition's run.
#[derive(Debug, Clone)]
pub struct SquareRun {
    /// The condition.
    pub condition: Condition,
    /// What it recorded (up to the failure, if any).
    pub trajectory: SquareTrajectory,
    /// The metrics of output `i` (the tracking error `e_i = y_i − z_m1,i`), with the final
    /// estimates of input `i` ([`SquareTrajectory::channel`]).
    pub metrics: Vec<Metrics>,
    /// Why it stopped early, in words (states named as the file names them).
    pub failure: Option<String>,
}

/// The runs of a scenario with a square plant.
#[derive(Debug, Clone)]
pub struct SquareRuns {
    /// The scenario's name.
    pub name: String,
    /// The plant.
    pub plant: TextSquarePlant,
    /// The design every run shares.
    pub design: SquareDesign,
    /// The sampling.
    pub config: SimConfig,
    /// One per condition, in the file's order.
    pub runs: Vec<SquareRun>,
}

impl SquareRuns {
    /// The signals of output `i` with input `i`: the states, that output, that input, time.
    pub fn channel_signals(&self, i: usize) -> Signals {
        Signals {
            states: self.plant.states().to_vec(),
            input: self.plant.inputs()[i].clone(),
            output: self.plant.outputs()[i].clone(),
            time: Signal::new("t", Some("s")),
        }
    }

    /// The signals of the whole plant, for messages.
    pub fn signals(&self) -> Signals {
        self.channel_signals(0)
    }
}

/// Designs and runs every condition of `scenario`, whose `[model]` has several inputs.
/// A run that stops early is kept with its rows and the reason ([`SquareRun::failure`]).
pub fn run_square(scenario: &Scenario) -> Result<SquareRuns, ScenarioError> {
    let (plant, _analysis, design) = scenario.square_design()?;
    // check_common (through square_design) holds horizon to a whole number of sim.ts.
    let steps = (scenario.horizon / scenario.sim.ts).round() as usize;
    let config = SimConfig {
        ts: scenario.sim.ts,
        steps,
        substeps: scenario.sim.substeps,
        state_bound: scenario.sim.state_bound,
        ..SimConfig::default()
    };
    let mut out = SquareRuns {
        name: scenario.name.clone(),
        plant,
        design,
        config,
        runs: Vec::new(),
    };
    let results = crate::parallel::map(&out.design.conditions, |&c| {
        (c, simulate_m(&out.plant, &out.design, c, &out.config))
    });
    let signals = out.signals();
    for (condition, result) in results {
        let (trajectory, failure) = match result {
            Ok(t) => (t, None),
            Err(e) => {
                let said = e.describe(&signals);
                (*e.partial, Some(said))
            }
        };
        let metrics = (0..out.design.outputs.len())
            .map(|i| Metrics::of(&trajectory.channel(i)))
            .collect();
        out.runs.push(SquareRun {
            condition,
            trajectory,
            metrics,
            failure,
        });
    }
    Ok(out)
}

/// [`simulate`] with the plant's `m` as the controller's size (the one dispatch from the
/// run-time `m` to the core's const generic).
pub fn simulate_m(
    plant: &TextSquarePlant,
    design: &SquareDesign,
    condition: Condition,
    config: &SimConfig,
) -> Result<SquareTrajectory, Box<SquareSimError>> {
    type P = TextSquarePlant;
    const N: usize = MAX_STATES;
    const MP: usize = MAX_INPUTS;
    match design.inputs.len() {
        1 => simulate::<P, N, MP, 1>(plant, design, condition, config),
        2 => simulate::<P, N, MP, 2>(plant, design, condition, config),
        3 => simulate::<P, N, MP, 3>(plant, design, condition, config),
        _ => simulate::<P, N, MP, 4>(plant, design, condition, config),
    }
}
