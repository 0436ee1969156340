//! The recorded input sequence of the target tests, and the host's verdict on what a target
//! computed from it. Shared by `examples/replay.rs` (what `.ci/run` calls) and the tests.
//!
//! The sequence is the host simulation of the `main` scenario's `flex` case with the
//! adaptive compensator (`flex_dzcomp`, `ρ = 4`): at each control instant `t_k` the
//! measurement the simulator gave its `f64` controller (`ξ_k = T(x_k)`, `z_m,k`, `α(x_k)`,
//! `β(x_k)`, `r_d(t_k)`), rounded to `f32`. The replay is open loop: the target's controller
//! sees the host's measurements and its outputs are compared, not fed back.
//!
//! File format (`sequence.bin`), little-endian 32-bit words:
//!
//! ```text
//! 0..4      magic "DZSQ" (0x5153_5A44), version 1, steps N, rho (4)
//! 4..13     f32: ts [s], alpha_min, gamma+, gamma-, k_e, dhat0+, dhat0-, d_plus, d_minus [N m]
//! 13..13+2ρ f32: F[0..ρ], Pb[0..ρ]
//! then N records of 2ρ+3 f32: xi[0..ρ], zm[0..ρ], alpha, beta, r_d
//! ```
//!
//! A target prints (semihosting, or stdout of the host C test) one line per step,
//! `v u dhat+ dhat-` as the hexadecimal bits of the `f32` values, `v`, `u = N(v)` and the
//! width estimates after the step's update; a refused step prints `error <code>`. A line
//! `DZOUT <N>` comes first and `END` last; anything else (a banner, the cycle estimate) is
//! passed through.
#![allow(dead_code)]

use deadzone::plant::{FlexArm, Linearization};
use deadzone::run::{execute, RunOptions};
use deadzone::scenario::{Case, CompensatorKind, Condition, PlantSpec, RunSpec, Scenario};
use deadzone::sim::Reference;
use deadzone::trajectory::Trajectory;
use deadzone_core::{Controller, Deadzone, Measurement, Mode, ReferenceModel, WidthEstimator};

/// The relative degree of the recorded case.
pub const RHO: usize = 4;
/// "DZSQ".
pub const MAGIC: u32 = 0x5153_5A44;
/// Steps of the default sequence: 20 s of the 72 s run, both rules adapting (the first
/// reversals of `w`), 880 kB of `f32` in the image.
pub const DEFAULT_STEPS: usize = 20_000;
/// The single-precision bound the host tests for `f32` against `f64`
/// (`deadzone-core`'s `controller::tests::f32_follows_f64`): `|a − b| < 1e-4 (1 + |a|)`.
pub const F32_BOUND: f64 = 1e-4;

/// The host simulation and what its controller was given.
pub struct Recording {
    /// The resolved run (`main`, `flex_dzcomp`).
    pub spec: RunSpec,
    /// The host's `f64` trajectory (72 s).
    pub trajectory: Trajectory,
    /// The measurement at each control instant, as the `f64` controller saw it.
    pub measurements: Vec<Measurement<f64, RHO>>,
}

/// `main`'s `flex_dzcomp` run, resolved (`counts.rs` adds sensors to it).
pub fn flex_dzcomp(scenario: Scenario) -> RunSpec {
    scenario
        .runs()
        .expect("the scenario resolves")
        .into_iter()
        .find(|s| {
            s.case() == "flex"
                && s.condition == Condition::Dzcomp
                && s.design.compensator.kind == CompensatorKind::Adaptive
        })
        .expect("the scenario has flex_dzcomp")
}

/// The run on the host, the arm it ran, and at each control instant the reference model's
/// state `z_m` (by the same RK4 as the simulator) and `r_d` (the same sine).
pub fn simulate(spec: &RunSpec) -> (Trajectory, FlexArm, Vec<([f64; RHO], f64)>) {
    let outcome = execute(
        spec,
        deadzone::recording::Recording::default(),
        &RunOptions::default(),
    )
    .expect("flex_dzcomp runs");
    assert!(outcome.failure.is_none(), "flex_dzcomp completes");
    let arm = match &spec.plant {
        PlantSpec::Arm {
            case: Case::Flex,
            params,
        } => FlexArm::new(*params).expect("valid arm"),
        _ => unreachable!("flex is the arm"),
    };
    assert!(spec.nominal.is_none() && spec.experiment.substeps >= 1);
    let traj = outcome.trajectory;
    let f: [f64; RHO] = spec.design.f.clone().try_into().unwrap();
    let model = ReferenceModel::new(f).unwrap();
    let sine = spec.reference();
    let h = spec.experiment.ts / spec.experiment.substeps as f64;
    let mut zm: [f64; RHO] = spec.design.zm0.clone().try_into().unwrap();
    let mut reference = Vec::with_capacity(traj.len());
    for k in 0..traj.len() {
        let t = k as f64 * spec.experiment.ts;
        reference.push((zm, sine.r_d(t)));
        for j in 0..spec.experiment.substeps {
            zm = model.rk4_step(&zm, t + j as f64 * h, h, |t| sine.r_d(t));
        }
    }
    (traj, arm, reference)
}

/// Runs `main`'s `flex_dzcomp` on the host and reconstructs the controller's inputs: `ξ`,
/// `α`, `β` from the recorded states through the same normal form, `z_m` by the same RK4
/// of the reference model, `r_d` from the same sine. (`tests/replay.rs` checks that the
/// host's `f64` controller on them gives the trajectory's `v` and `d̂` bit for bit.)
pub fn record() -> Recording {
    let spec = flex_dzcomp(Scenario::main());
    let (traj, arm, reference) = simulate(&spec);
    let measurements = reference
        .iter()
        .enumerate()
        .map(|(k, &(zm, r_d))| {
            let x: [f64; 4] = core::array::from_fn(|i| traj.x[i][k]);
            let nf = Linearization::<4, RHO>::normal_form(&arm, &x);
            Measurement {
                xi: nf.xi,
                zm,
                alpha: nf.alpha,
                beta: nf.beta,
                r_d,
            }
        })
        .collect();
    Recording {
        spec,
        trajectory: traj,
        measurements,
    }
}

/// The controller parameters of the sequence, in `f32`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub ts: f32,
    pub alpha_min: f32,
    pub gamma: [f32; 2],
    pub k_e: f32,
    pub dhat0: [f32; 2],
    pub d: [f32; 2],
    pub f: [f32; RHO],
    pub pb: [f32; RHO],
}

/// The controller parameters of a run in `f32`.
pub fn params_of(s: &RunSpec) -> Params {
    assert!(s.design.d_max.is_none(), "main has no bounds on d̂");
    Params {
        ts: s.experiment.ts as f32,
        alpha_min: s.design.alpha_min as f32,
        gamma: [s.design.gamma as f32; 2],
        k_e: s.design.k_e as f32,
        dhat0: s.dhat0().map(|v| v as f32),
        d: s.d().map(|v| v as f32),
        f: core::array::from_fn(|i| s.design.f[i] as f32),
        pb: core::array::from_fn(|i| s.design.pb[i] as f32),
    }
}

impl Params {
    /// The header's parameter words after the 4 of magic, version, steps and `ρ`.
    pub fn words(&self) -> Vec<u32> {
        [
            self.ts,
            self.alpha_min,
            self.gamma[0],
            self.gamma[1],
            self.k_e,
            self.dhat0[0],
            self.dhat0[1],
            self.d[0],
            self.d[1],
        ]
        .into_iter()
        .chain(self.f)
        .chain(self.pb)
        .map(f32::to_bits)
        .collect()
    }

    /// The `f32` controller of these parameters.
    pub fn controller(&self) -> Controller<f32, RHO> {
        let est = WidthEstimator::new(self.gamma, self.k_e).unwrap();
        Controller::<f32, RHO>::builder(self.f, self.pb)
            .mode(Mode::Adaptive(est))
            .dhat0(self.dhat0)
            .alpha_min(self.alpha_min)
            .build()
            .unwrap()
    }
}

impl Recording {
    pub fn params(&self) -> Params {
        params_of(&self.spec)
    }

    /// The first `steps` measurements in `f32`.
    pub fn measurements_f32(&self, steps: usize) -> Vec<Measurement<f32, RHO>> {
        self.measurements[..steps]
            .iter()
            .map(|m| Measurement {
                xi: m.xi.map(|v| v as f32),
                zm: m.zm.map(|v| v as f32),
                alpha: m.alpha as f32,
                beta: m.beta as f32,
                r_d: m.r_d as f32,
            })
            .collect()
    }

    /// `sequence.bin` of the first `steps` control instants.
    pub fn to_bytes(&self, steps: usize) -> Vec<u8> {
        assert!(
            steps < self.measurements.len(),
            "at most {} steps",
            self.measurements.len() - 1
        );
        let mut words: Vec<u32> = vec![MAGIC, 1, steps as u32, RHO as u32];
        words.extend(self.params().words());
        let mut put = |v: f32| words.push(v.to_bits());
        for m in self.measurements_f32(steps) {
            m.xi.into_iter()
                .chain(m.zm)
                .chain([m.alpha, m.beta, m.r_d])
                .for_each(&mut put);
        }
        words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }
}

/// One step's outputs: `v`, `u = N(v)`, `d̂` after the update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Out<T> {
    pub v: T,
    pub u: T,
    pub dhat: [T; 2],
}

/// What the host's `f32` controller (deadzone-core) computes from the sequence: the values
/// a target must reproduce bit for bit.
pub fn host_f32(rec: &Recording, steps: usize) -> Vec<Result<Out<f32>, deadzone_core::Error>> {
    let p = rec.params();
    let mut ctl = p.controller();
    let dz = Deadzone::new(p.d[0], p.d[1]).unwrap();
    rec.measurements_f32(steps)
        .iter()
        .map(|m| {
            ctl.step(m, p.ts).map(|s| Out {
                v: s.v,
                u: dz.apply(s.v),
                dhat: ctl.dhat(),
            })
        })
        .collect()
}

/// What the host simulation's `f64` controller computed at step `k` (`d̂` after the update
/// is the next row's).
pub fn host_f64(rec: &Recording, k: usize) -> Out<f64> {
    let t = &rec.trajectory;
    Out {
        v: t.v[k],
        u: t.u[k],
        dhat: [t.dhat[0][k + 1], t.dhat[1][k + 1]],
    }
}

/// A target's output, parsed.
#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    Step(Out<f32>),
    Error(i64),
}

/// Parses a target's output (see the module docs); `Err` says what is malformed.
pub fn parse(text: &str) -> Result<Vec<Line>, String> {
    let mut lines = Vec::new();
    let mut declared = None;
    let mut ended = false;
    let hex = |s: &str| {
        u32::from_str_radix(s, 16)
            .map(f32::from_bits)
            .map_err(|e| format!("{s:?}: {e}"))
    };
    for (no, line) in text.lines().enumerate() {
        let line = line.trim();
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            ["DZOUT", n] => {
                declared = Some(
                    n.parse::<usize>()
                        .map_err(|e| format!("line {}: {e}", no + 1))?,
                )
            }
            ["END"] => ended = true,
            ["error", code] if declared.is_some() && !ended => lines.push(Line::Error(
                code.parse().map_err(|e| format!("line {}: {e}", no + 1))?,
            )),
            [a, b, c, d] if declared.is_some() && !ended && a.len() == 8 => {
                lines.push(Line::Step(Out {
                    v: hex(a)?,
                    u: hex(b)?,
                    dhat: [hex(c)?, hex(d)?],
                }))
            }
            _ => {}
        }
    }
    let n = declared.ok_or("no `DZOUT <steps>` line: the target did not start the replay")?;
    if !ended {
        return Err(format!(
            "no `END` line after {} of {n} steps: the target stopped early",
            lines.len()
        ));
    }
    if lines.len() != n {
        return Err(format!(
            "{} step lines, but the target declared {n}",
            lines.len()
        ));
    }
    Ok(lines)
}

/// The verdict on a target's output.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub steps: usize,
    /// Steps whose `v`, `u`, `d̂` differ from the host's `f32` in any bit (first few kept).
    pub mismatches: Vec<String>,
    pub mismatch_count: usize,
    /// The largest `|a − b| / (1 + |a|)` of the target's `f32` against the host's `f64`, per
    /// signal `v`, `u`, `d̂₊`, `d̂₋`, and the step where it occurs.
    pub worst_f64: [(f64, usize); 4],
}

impl Verdict {
    pub fn passed(&self) -> bool {
        self.mismatch_count == 0 && self.worst_f64.iter().all(|(d, _)| *d < F32_BOUND)
    }
}

/// Compares a target's output with the host's `f32` (bit for bit) and `f64` (the bound).
pub fn judge(rec: &Recording, lines: &[Line]) -> Verdict {
    let expected = host_f32(rec, lines.len());
    let mut v = Verdict {
        steps: lines.len(),
        mismatches: Vec::new(),
        mismatch_count: 0,
        worst_f64: [(0.0, 0); 4],
    };
    for (k, (got, want)) in lines.iter().zip(&expected).enumerate() {
        let same = match (got, want) {
            (Line::Step(g), Ok(w)) => {
                g.v.to_bits() == w.v.to_bits()
                    && g.u.to_bits() == w.u.to_bits()
                    && g.dhat.map(f32::to_bits) == w.dhat.map(f32::to_bits)
            }
            (Line::Error(_), Err(_)) => true,
            _ => false,
        };
        if !same {
            v.mismatch_count += 1;
            if v.mismatches.len() < 5 {
                v.mismatches
                    .push(format!("step {k}: target {got:?}, host f32 {want:?}"));
            }
        }
        if let Line::Step(g) = got {
            let h = host_f64(rec, k);
            let pairs = [
                (h.v, g.v),
                (h.u, g.u),
                (h.dhat[0], g.dhat[0]),
                (h.dhat[1], g.dhat[1]),
            ];
            for (i, (a, b)) in pairs.into_iter().enumerate() {
                let d = (a - b as f64).abs() / (1.0 + a.abs());
                if d.is_nan() || d > v.worst_f64[i].0 {
                    v.worst_f64[i] = (d, k);
                }
            }
        }
    }
    v
}

/// The host's `f32` outputs in the target's text format (what a correct target prints).
pub fn expected_text(rec: &Recording, steps: usize) -> String {
    let mut s = format!("DZOUT {steps}\n");
    for o in host_f32(rec, steps) {
        match o {
            Ok(o) => s.push_str(&format!(
                "{:08x} {:08x} {:08x} {:08x}\n",
                o.v.to_bits(),
                o.u.to_bits(),
                o.dhat[0].to_bits(),
                o.dhat[1].to_bits()
            )),
            Err(_) => s.push_str("error 1\n"),
        }
    }
    s.push_str("END\n");
    s
}
