//! Resolution of a validated scenario into typed run specifications; the `[robust]` and
//! `[pid]` tables in `robust`.

use super::error::invalid;
use super::sensing;
use super::spec::{ControllerDesign, DesignParts, Experiment, RunParts};
use super::validate::*;
use super::*;
use crate::design::{self, LinearDesign};
use crate::format::number;
use crate::plant::model::MAX_STATES;
use crate::plant::{FlexArm, Linearization, ModelPlant, ModelSpec};
use crate::sensing::observability::observability;
use crate::sensing::ChannelFunctions;

mod high_gain;
mod robust;

/// A plant as resolution finds it: its relative degree, `α(x₀)`, how it is linearized, the
/// table of overrides that tunes it and its signals.
struct ResolvedPlant<'a> {
    plant: PlantSpec,
    rho: usize,
    alpha: f64,
    linearization: LinearizationKind,
    overrides: &'a CaseOverrides,
    signals: Signals,
}

impl Scenario {
    /// Checks every field and resolves the runs, case by case and condition by condition.
    pub fn runs(&self) -> Result<Vec<RunSpec>, ScenarioError> {
        self.check_common()?;
        let mut out = Vec::new();
        if let Some(model) = &self.model {
            let plant = self.model_plant(model)?;
            for &condition in &self.condition {
                out.push(self.with_truth(self.resolve_model(model, &plant, condition)?)?);
            }
        } else {
            for &case in &self.case {
                for &condition in &self.condition {
                    out.push(self.with_truth(self.resolve_arm(case, condition)?)?);
                }
            }
        }
        Ok(out)
    }

    /// `spec`, designed for the nominal plant, run on the true plant of `[truth]`: the plant
    /// becomes the truth and the designed-for plant its `nominal`. Unchanged (bit for bit)
    /// without `[truth]` or when the truth equals the nominal plant (`truth.scale = 0`).
    fn with_truth(&self, spec: RunSpec) -> Result<RunSpec, ScenarioError> {
        let Some(truth) = &self.truth else {
            return Ok(spec);
        };
        let true_plant = match &spec.plant {
            PlantSpec::Arm { case, params } => PlantSpec::Arm {
                case: *case,
                params: truth.arm(params)?,
            },
            PlantSpec::Model(m) => {
                let mut t = m.clone();
                t.params = truth.params(&m.params)?;
                PlantSpec::Model(t)
            }
        };
        if true_plant == spec.plant {
            return Ok(spec);
        }
        let mut parts = spec.into_parts();
        parts.nominal = Some(std::mem::replace(&mut parts.plant, true_plant));
        RunSpec::new(parts).map_err(|e| invalid("truth", e.to_string()))
    }

    fn resolve_arm(&self, case: Case, condition: Condition) -> Result<RunSpec, ScenarioError> {
        let rho = case.rho();
        let mut plant = self.plant;
        match case {
            Case::Flex => plant.b = 0.0,
            Case::Flexdamp => {
                if plant.b <= 0.0 {
                    return Err(invalid(
                        "plant.b",
                        format!(
                            "case flexdamp needs joint damping b > 0, got {}",
                            number(plant.b)
                        ),
                    ));
                }
            }
        }
        let arm = FlexArm::new(plant).map_err(|e| invalid("plant", e.to_string()))?;
        let x0: [f64; 4] = self.x0(4).try_into().expect("checked length");
        let alpha = match case {
            Case::Flex => Linearization::<4, 4>::normal_form(&arm, &x0).alpha,
            Case::Flexdamp => Linearization::<4, 3>::normal_form(&arm, &x0).alpha,
        };
        let linearization = match self.design.linearization {
            LinearizationKind::Auto => LinearizationKind::Hand,
            k => k,
        };
        self.finish(
            ResolvedPlant {
                plant: PlantSpec::Arm {
                    case,
                    params: plant,
                },
                rho,
                alpha,
                linearization,
                overrides: self.overrides(case),
                signals: Signals::arm(),
            },
            condition,
        )
    }

    fn resolve_model(
        &self,
        model: &ModelSpec,
        plant: &ModelPlant,
        condition: Condition,
    ) -> Result<RunSpec, ScenarioError> {
        let x0 = self.x0(plant.n());
        // A relative degree that holds at x0 only is refused unless the user accepts a plant
        // the method does not apply to; the point's own degree is used then.
        let scale = self.region_scale(plant.n());
        let scale = (!self.analysis.accept_not_applicable).then_some(&scale[..]);
        let degree = plant
            .relative_degree_at(&x0, scale, RELATIVE_DEGREE_TOL)
            .map_err(|e| invalid("model", e.to_string()))?;
        let rho = degree.rho;
        self.finish(
            ResolvedPlant {
                plant: PlantSpec::Model(model.clone()),
                rho,
                alpha: degree.lg_lf[rho - 1],
                linearization: LinearizationKind::Engine,
                overrides: &self.tuning,
                signals: plant.signals().clone(),
            },
            condition,
        )
    }

    /// The corners of the analysis region of a plant of `n` states: `[analysis] lo, hi`, or
    /// `x0 ∓ 1` (per state) where the file gives no box of that size.
    /// `design.lambda`, or where it is `"auto"` the plant-scaled default
    /// [`design::default_rate`] from `|α(x₀)|`, `d_nom`, `F₀`, the amplitude of `z_m1`
    /// (`a`, or `amp/F₀`), the reference's period, `p` and `T_s`.
    pub(crate) fn lambda(&self, alpha: f64, f0: f64) -> f64 {
        self.design.lambda.unwrap_or_else(|| {
            let a = self.reference.zm_amplitude(f0);
            let d = &self.design;
            design::default_rate(
                alpha,
                d.d_nom,
                f0,
                a,
                self.reference.period,
                d.p,
                self.sim.ts,
            )
        })
    }

    fn analysis_box(&self, n: usize) -> (Vec<f64>, Vec<f64>) {
        let (x0, scale) = (self.x0(n), self.region_scale(n));
        let lo: Vec<f64> = match &self.analysis.lo {
            Some(lo) if lo.len() == n => lo.clone(),
            _ => x0.iter().zip(&scale).map(|(x, s)| x - s).collect(),
        };
        let hi: Vec<f64> = match &self.analysis.hi {
            Some(hi) if hi.len() == n => hi.clone(),
            _ => x0.iter().zip(&scale).map(|(x, s)| x + s).collect(),
        };
        (lo, hi)
    }

    /// The channels of `sensing` determine the state of `plant` at one point at least of the
    /// analysis region (the observability rank, [`observability`]).
    fn check_observable(
        &self,
        plant: &PlantSpec,
        sensing: &Sensing,
        signals: &Signals,
    ) -> Result<(), ScenarioError> {
        const POINTS: usize = 64;
        let (lo, hi) = self.analysis_box(plant.n());
        let functions = ChannelFunctions::new(&sensing.channels, &plant.text_model())
            .map_err(|e| invalid("sensors", e.to_string()))?;
        let o = match plant {
            PlantSpec::Arm { params, .. } => {
                let arm = FlexArm::new(*params).map_err(|e| invalid("plant", e.to_string()))?;
                observability(&arm, &functions, &lo, &hi, POINTS)
            }
            PlantSpec::Model(m) => {
                let model = ModelPlant::new(m).map_err(|e| invalid("model", e.to_string()))?;
                observability::<_, MAX_STATES>(&model, &functions, &lo, &hi, POINTS)
            }
        };
        if o.observable() {
            return Ok(());
        }
        if o.not_finite == o.points {
            return Err(invalid(
                "sensors.channel",
                format!(
                    "estimator.kind = \"ekf\" needs the observability matrix [d(L_f^k c_i)/dx], which is not finite at any of the {} points sampled over the analysis region (a channel or the drift overflows there)",
                    o.points
                ),
            ));
        }
        let names = |idx: &[usize]| {
            idx.iter()
                .map(|&i| signals.states[i].name.clone())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let unseen = if o.unseen.is_empty() {
            String::new()
        } else {
            format!(
                "; no channel nor any of its derivatives depends on {}",
                names(&o.unseen)
            )
        };
        Err(invalid(
            "sensors.channel",
            format!(
                "estimator.kind = \"ekf\" needs a plant observable from its channels: the observability matrix [d(L_f^k c_i)/dx] has rank {} < n = {} at every one of the {} points sampled over the analysis region{}{unseen}",
                o.rank,
                o.n,
                o.points,
                if o.not_finite > 0 {
                    format!(" (not finite at {} of them)", o.not_finite)
                } else {
                    String::new()
                }
            ),
        ))
    }

    /// The design and every number of a run of `resolved` under `condition`.
    fn finish(
        &self,
        resolved: ResolvedPlant<'_>,
        condition: Condition,
    ) -> Result<RunSpec, ScenarioError> {
        let ResolvedPlant {
            plant,
            rho,
            alpha,
            linearization,
            overrides: ov,
            signals,
        } = resolved;
        let cname = plant.name().to_string();
        let table = if matches!(plant, PlantSpec::Model(_)) {
            "tuning"
        } else {
            plant.name()
        }
        .to_string();
        let table = table.as_str();
        let vec_field =
            |name: &str, v: &Option<Vec<f64>>| -> Result<Option<Vec<f64>>, ScenarioError> {
                match v {
                    None => Ok(None),
                    Some(v) if v.len() != rho => Err(invalid(
                        FieldPath::new(table).key(name),
                        format!("{cname} has relative degree {rho}, got {} values", v.len()),
                    )),
                    Some(v) => {
                        for (i, x) in v.iter().enumerate() {
                            finite(FieldPath::new(table).key(name).index(i), *x)?;
                        }
                        Ok(Some(v.clone()))
                    }
                }
            };
        if !(alpha.is_finite() && alpha.abs() > self.design.alpha_min) {
            return Err(invalid(
                "x0",
                format!(
                    "alpha(x0) = {} is singular (design.alpha_min = {})",
                    number(alpha),
                    number(self.design.alpha_min)
                ),
            ));
        }
        let f_override = vec_field("F", &ov.f)?;
        let pb_override = vec_field("Pb", &ov.pb)?;
        let offset = self.reference.offset;
        let zm0 = vec_field("zm0", &ov.zm0)?.unwrap_or_else(|| {
            let mut z = vec![0.0; rho];
            z[0] = offset;
            z
        });
        // P = CᵀC + … with C the coefficients of (s + p)^(ρ−1), and F those of (s + p)^ρ:
        // a p so large that they overflow is named here, not as a singular design.
        let largest = |k: usize| {
            design::repeated_root(self.design.p, k)
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let (c_max, f_max) = (largest(rho - 1), largest(rho));
        if !(c_max * c_max).is_finite() || !f_max.is_finite() {
            return Err(invalid(
                "design.p",
                format!(
                    "{} is too large for relative degree {rho}: F = (s + p)^{rho} reaches {} and P = CᵀC, C = (s + p)^{}, reaches {}; they must be finite",
                    number(self.design.p),
                    number(f_max),
                    rho - 1,
                    number(c_max * c_max)
                ),
            ));
        }
        let design_err =
            |field: String| move |e: design::DesignError| invalid(field, e.to_string());
        // Each override replaces its own value only: with the sigma route, P and Pb follow
        // the recipe from p whatever F is; the Lyapunov route derives P (and Pb) from F.
        let mut lin: LinearDesign = match self.design.route {
            Route::Sigma => {
                design::sigma_design(self.design.p, rho).map_err(design_err("design.p".into()))?
            }
            Route::Lyapunov => {
                let f = f_override
                    .clone()
                    .unwrap_or_else(|| design::repeated_root(self.design.p, rho)[..rho].to_vec());
                let q = nalgebra::DMatrix::identity(rho, rho) * self.design.q;
                design::lyapunov_design(f, &q).map_err(design_err(format!(
                    "{table}.F (with design.route = \"lyapunov\", q = {})",
                    number(self.design.q)
                )))?
            }
        };
        if let Some(f) = f_override {
            if !design::is_hurwitz(&f) {
                return Err(invalid(
                    FieldPath::new(table).key("F"),
                    format!(
                        "{} does not make A - bF stable (a closed-loop pole has Re >= 0)",
                        numbers(&f)
                    ),
                ));
            }
            lin.f = f;
        }
        // The recipe uses |α| so that a plant with α < 0 gets the same positive gains.
        let gamma = match ov.gamma {
            Some(g) => positive(FieldPath::new(table).key("gamma"), g)?,
            None => design::adaptation_gain(self.lambda(alpha, lin.f[0]), self.design.p, alpha),
        };
        let k_e = match ov.k_e {
            Some(k) => non_negative(FieldPath::new(table).key("k_e"), k)?,
            None => design::emod_gain(
                self.design.kappa,
                alpha.abs(),
                lin.f[0],
                self.design.p,
                self.design.d_nom,
            ),
        };
        // The recipe's products can overflow (or underflow to 0) for extreme inputs: name the
        // input of the recipe, not the derived gain the core would reject at run time.
        if !lin.f.iter().chain(&lin.pb).all(|v| v.is_finite())
            || !lin.p.iter().all(|v| v.is_finite())
        {
            return Err(invalid(
                "design.p",
                format!(
                    "{} is too large: F = (s + p)^{rho} (F[0] = p^{rho} = {}) or P is not finite",
                    number(self.design.p),
                    number(lin.f[0])
                ),
            ));
        }
        if !(gamma.is_finite() && gamma > 0.0) {
            let field = if ov.gamma.is_some() {
                format!("{table}.gamma")
            } else {
                "design.lambda".to_string()
            };
            return Err(invalid(
                field,
                format!(
                    "gamma = lambda p / alpha(x0)^2 = {} is not finite and > 0 (lambda = {}, p = {}, alpha(x0) = {})",
                    number(gamma),
                    number(self.lambda(alpha, lin.f[0])),
                    number(self.design.p),
                    number(alpha)
                ),
            ));
        }
        if !k_e.is_finite() {
            return Err(invalid(
                "design.kappa",
                format!(
                    "k_e = kappa alpha F0/(p d_nom) = {} is not finite (kappa = {}, alpha(x0) = {}, F0 = {}, p = {}, d_nom = {})",
                    number(k_e),
                    number(self.design.kappa),
                    number(alpha),
                    number(lin.f[0]),
                    number(self.design.p),
                    number(self.design.d_nom)
                ),
            ));
        }
        let amp = match self.reference.amplitude {
            Amplitude::OfInput(amp) => amp,
            Amplitude::OfOutput(a) => lin.f[0] * a,
        };
        let p_rows = (0..rho)
            .map(|i| (0..rho).map(|j| lin.p[(i, j)]).collect())
            .collect();
        let mut compensator = self.compensator;
        let nominal_widths = compensator.nominal.unwrap_or([self.design.d_nom; 2]);
        compensator.nominal = Some(nominal_widths);
        if condition != Condition::Dzcomp {
            compensator.kind = CompensatorKind::None;
        }
        let d = [self.deadzone.d_plus, self.deadzone.d_minus];
        // d̂(0): the file's for the estimators (dzcomp's adaptive compensator, the robust
        // mode's identifier), the widths a fixed inverse uses, 0 without an inverse.
        let dhat0 = match (condition, compensator.kind) {
            (Condition::Robust, _) | (_, CompensatorKind::Adaptive) => self.dhat0,
            (Condition::Pid, _) | (_, CompensatorKind::FixedNominal) => nominal_widths,
            (Condition::Adrc, _) | (_, CompensatorKind::None) => [0.0; 2],
            (_, CompensatorKind::FixedTrue) => d,
        };
        // The robust mode and its baselines: their tables are checked whenever one of them is
        // run or a table is given, and kept in the runs of those conditions only.
        let robust = if condition.is_robust_family() || self.robust.is_some() || self.pid.is_some()
        {
            Some(self.robust_design(&plant, condition, rho, &lin.f)?)
        } else {
            None
        };
        let robust = robust.filter(|_| condition.is_robust_family());
        let design = ControllerDesign::new(DesignParts {
            alpha,
            f: lin.f.clone(),
            p: p_rows,
            pb: pb_override.unwrap_or(lin.pb),
            gamma,
            k_e,
            d_max: self.design.d_max,
            alpha_min: self.design.alpha_min,
            linearization,
            compensator,
            dhat0,
            amp,
            bias: lin.f[0] * offset,
            zm0,
            robust,
        });
        let text = plant.text_model();
        let params: Vec<&str> = text.params.keys().map(String::as_str).collect();
        let chain = self.output_chain(&plant, rho)?;
        let sensing = sensing::resolve(
            self.sensors.as_ref(),
            &self.actuator,
            &self.estimator,
            &signals,
            &params,
            self.design.d_nom,
            chain.as_ref(),
        )?;
        if matches!(sensing.estimator, Estimator::Ekf { .. }) {
            self.check_observable(&plant, &sensing, &signals)?;
        }
        let experiment = Experiment {
            d,
            omega: 2.0 * std::f64::consts::PI / self.reference.period,
            period: self.reference.period,
            ts: self.sim.ts,
            steps: (self.horizon / self.sim.ts).round() as usize,
            substeps: self.sim.substeps,
            state_bound: self.sim.state_bound,
            alpha_ratio_min: self.design.alpha_ratio_min,
            csv_every: self.sim.csv_every,
            x0: self.x0(plant.n()),
        };
        // The lengths were checked field by field above; a mismatch here is a defect of the
        // resolution, reported against the table whose values it resolved.
        design
            .and_then(|design| {
                RunSpec::new(RunParts {
                    scenario: self.name.clone(),
                    condition,
                    plant,
                    nominal: None,
                    design,
                    experiment,
                    signals,
                    sensing,
                })
            })
            .map_err(|e| invalid(table, e.to_string()))
    }
}
