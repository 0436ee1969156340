//! The resolution of the `[robust]` and `[pid]` tables into a run's [`RobustDesign`]: the
//! observer's bandwidth, the integral gain, the projection bounds of the identified widths,
//! the identifier's margin, priors and parameters, and the PID baseline's pole, every field
//! checked and named, the defaults from `[design]`.

use crate::design;
use crate::format::number;
use crate::scenario::error::invalid;
use crate::scenario::validate::{non_negative, numbers, positive};
use crate::scenario::{Condition, FieldPath, PlantSpec, RobustDesign, Scenario, ScenarioError};

impl Scenario {
    /// The resolved `[robust]` and `[pid]` tables for a run of `condition` on `plant` (the
    /// nominal plant: the controller's), every field checked and named.
    pub(super) fn robust_design(
        &self,
        plant: &PlantSpec,
        condition: Condition,
        rho: usize,
        f: &[f64],
    ) -> Result<RobustDesign, ScenarioError> {
        let spec = self.robust.clone().unwrap_or_default();
        let ts = self.sim.ts;
        let omega_o = match spec.omega_o {
            Some(w) => positive("robust.omega_o", w)?,
            None => design::observer_bandwidth(self.design.p, ts),
        };
        if !(omega_o.is_finite() && omega_o > 0.0) {
            return Err(invalid(
                "design.p",
                format!(
                    "the default robust.omega_o = min(50 p, 0.25/sim.ts) = {} is not finite and > 0",
                    number(omega_o)
                ),
            ));
        }
        if omega_o * ts > 0.5 {
            let given = if spec.omega_o.is_some() {
                ""
            } else {
                " (the default, min(50 design.p, 0.25/sim.ts))"
            };
            return Err(invalid(
                "robust.omega_o",
                format!(
                    "{}{given} gives omega_o*sim.ts = {} > 0.5: the observer's correction gain grows like (omega_o*ts)^(rho+1)/ts^rho and amplifies the rounding of y; use omega_o <= {} or a smaller sim.ts",
                    number(omega_o),
                    number(omega_o * ts),
                    number(0.5 / ts)
                ),
            ));
        }
        let k_i = non_negative("robust.k_i", spec.k_i)?;
        if k_i > 0.0 {
            let mut poly = vec![k_i];
            poly.extend_from_slice(f);
            if !design::is_hurwitz(&poly) {
                return Err(invalid(
                    "robust.k_i",
                    format!(
                        "{} makes s^{} + F s... + k_i unstable with F = {} (the integral loop needs s^(rho+1) + F[rho-1] s^rho + ... + F[0] s + k_i Hurwitz)",
                        number(k_i),
                        rho + 1,
                        numbers(f)
                    ),
                ));
            }
        }
        let d_max = match spec.d_max.or(self.design.d_max) {
            Some(m) => m,
            None => [2.5 * self.design.d_nom; 2],
        };
        for (i, v) in d_max.iter().enumerate() {
            let field = if spec.d_max.is_some() {
                FieldPath::new("robust").key("d_max").index(i)
            } else if self.design.d_max.is_some() {
                FieldPath::new("design").key("d_max").index(i)
            } else {
                FieldPath::new("design").key("d_nom")
            };
            positive(field, *v)?;
        }
        let margin = match spec.margin {
            Some(m) => non_negative("robust.margin", m)?,
            None => d_max[0].max(d_max[1]),
        };
        let prior = positive("robust.prior", spec.prior)?;
        let prior_d = positive("robust.prior_d", spec.prior_d)?;
        let pid_p = match self.pid.and_then(|p| p.p) {
            Some(p) => positive("pid.p", p)?,
            None => self.design.p,
        };
        if !crate::design::repeated_root(pid_p, rho + 1)
            .iter()
            .all(|c| c.is_finite())
        {
            return Err(invalid(
                "pid.p",
                format!(
                    "{} is too large: (s + p)^{} is not finite",
                    number(pid_p),
                    rho + 1
                ),
            ));
        }
        let design = RobustDesign {
            omega_o,
            k_i,
            identify: condition == Condition::Robust && spec.identify,
            d_max,
            margin,
            prior,
            prior_d,
            params: spec.params,
            pid_p,
        };
        design
            .sensitivity(plant)
            .map_err(|e| invalid("robust.params", e.reason))?;
        Ok(design)
    }
}
