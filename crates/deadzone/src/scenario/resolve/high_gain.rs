//! What `[estimator] kind = "high_gain"` needs of the plant: a relative degree equal to its
//! number of states, its output, and the size of its output chain over the analysis region.

use crate::analysis::halton_box;
use crate::plant::model::MAX_STATES;
use crate::plant::{FlexArm, ModelPlant};
use crate::scenario::error::invalid;
use crate::scenario::sensing::OutputChain;
use crate::scenario::{EstimatorKind, PlantSpec, Scenario, ScenarioError};
use crate::sensing::chain_peaks;

impl Scenario {
    /// The output chain of `plant` (the nominal plant, of relative degree `rho`) for the
    /// high-gain observer, or `None` for another estimator. Refused, on `estimator.kind`,
    /// for `ρ < n`: the observer estimates `y, ẏ, …, y^(ρ−1)`, and the `n − ρ` states of the
    /// zero dynamics are not in it. The peaks `max |ξ_i|` are over the Halton points of the
    /// analysis box (`analysis.samples` of them) and its centre.
    pub(super) fn output_chain(
        &self,
        plant: &PlantSpec,
        rho: usize,
    ) -> Result<Option<OutputChain>, ScenarioError> {
        if self.estimator.kind != EstimatorKind::HighGain {
            return Ok(None);
        }
        let n = plant.n();
        if rho != n {
            return Err(invalid(
                "estimator.kind",
                format!(
                    "\"high_gain\" needs a relative degree equal to the number of states: {} has rho = {rho} < n = {n}, and the output chain y, ..., y^(rho-1) it estimates does not see its zero dynamics (of dimension n - rho = {}): use \"ekf\"",
                    plant.name(),
                    n - rho
                ),
            ));
        }
        let (lo, hi) = self.analysis_box(n);
        let mut points = halton_box(&lo, &hi, self.analysis.samples);
        points.push(lo.iter().zip(&hi).map(|(l, h)| 0.5 * (l + h)).collect());
        let peaks = match plant {
            PlantSpec::Arm { params, .. } => {
                let arm = FlexArm::new(*params).map_err(|e| invalid("plant", e.to_string()))?;
                chain_peaks(&arm, rho, &points)
            }
            PlantSpec::Model(m) => {
                let model = ModelPlant::new(m).map_err(|e| invalid("model", e.to_string()))?;
                chain_peaks::<_, MAX_STATES>(&model, rho, &points)
            }
        };
        Ok(Some(OutputChain {
            output: plant
                .text_model()
                .h
                .one()
                .map_or_else(String::new, str::to_string),
            ts: self.sim.ts,
            peaks,
        }))
    }
}
