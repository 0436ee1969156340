//! The recorded encoder counts of the measured-world target tests, and the host's verdict on
//! what a target computed from them. Shared by `examples/replay.rs` and the tests.
//!
//! The counts are those of a host simulation of `main`'s `flex_dzcomp` seen through two
//! 16-bit encoders (link `x1`, motor `x3`; [`SENSORS`]): the controller reads the difference
//! estimator's `x̂` (`ω_f` = 100 rad/s) and its command reaches the plant one period later
//! through a saturation. At each control instant the two counter registers,
//! `r = round(x / q) mod 2¹⁶` with `q = 2π/65 536` (what the simulator's channels read, as
//! counts), and the reference model's `z_m` and `r_d` in `f32`. The replay is open loop.
//!
//! File format (`counts.bin`), little-endian 32-bit words:
//!
//! ```text
//! 0..4       magic "DZSQ" (0x5153_5A44), version 2, steps N, rho (4)
//! 4..13+2ρ   f32 as in version 1 (sequence.rs): ts, alpha_min, gamma±, k_e, dhat0±, d±, F, Pb
//! 13+2ρ..    f32 omega_f [rad/s], f32 v_max [N m] (0: no limit), u32 delay [periods]
//! version 3 only (the Kalman filter, [`record_ekf`]): f32 p0_sd[4], f32 input_sd [N m],
//!            f32 disturbance_sd [N m], u32 substeps
//! then N records of 6 words: link register | motor register << 16, f32 zm[0..ρ], f32 r_d
//! ```
//!
//! Version 2 is the run with the difference estimator ([`record`]); version 3 the same run
//! with `[estimator] kind = "ekf"` ([`SENSORS_EKF`]), whose counts differ because its
//! closed loop does.
//!
//! A target prints `DZCOUNTS <N>`, then one line per step of 7 hexadecimal `f32` bits,
//! `v applied u dhat+ dhat- xhat2 xhat4`: the controller's command (0 for a refused step),
//! the drive's applied command, `u = N(applied)`, the width estimates after the update and
//! the two velocity estimates, then `END`.
#![allow(dead_code)]

#[path = "../../../../embedded/src/arm.rs"]
pub mod arm;

use deadzone::plant::{FlexArm, Linearization};
use deadzone::scenario::{RunSpec, Scenario};
use deadzone::sensing::spec::Estimator;
use deadzone::sensing::{ChannelFunctions, Ekf, EkfSettings, Estimate, MAX_CHANNELS};
use deadzone::trajectory::Trajectory;
use deadzone_core::estimator::Difference;
use deadzone_core::{Controller, Deadzone, Drive, Measurement, Mode, WidthEstimator};

use super::sequence::{self, Params, F32_BOUND, MAGIC, RHO};

/// The sensors, the drive and the estimator added to `main` (scenario TOML).
pub const SENSORS: &str = r#"
[[sensors.channel]]
name = "link encoder"
of = "x1"
counts = 65536
rate = "x2"

[[sensors.channel]]
name = "motor encoder"
of = "x3"
counts = 65536
rate = "x4"

[actuator]
v_max = 8.0
delay = 1

[estimator]
kind = "difference"
omega_f = 100.0
"#;

/// [`SENSORS`] with the Kalman filter on the model (its defaults: `p0 = 1e-3`, `σ_δ =
/// d_nom/200`, no input noise) instead of the difference estimator.
pub const SENSORS_EKF: &str = r#"
[[sensors.channel]]
name = "link encoder"
of = "x1"
counts = 65536

[[sensors.channel]]
name = "motor encoder"
of = "x3"
counts = 65536

[actuator]
v_max = 8.0
delay = 1

[estimator]
kind = "ekf"
"#;

/// The Kalman filter's settings of a run with `kind = "ekf"`, as resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfParams {
    pub p0_sd: [f64; 4],
    pub input_sd: f64,
    pub disturbance_sd: f64,
    pub substeps: usize,
}

impl EkfParams {
    /// The firmware's settings of the filter, in `f32`.
    pub fn firmware(&self, ts: f32) -> arm::EkfSettings {
        arm::EkfSettings {
            p0_sd: self.p0_sd.map(|v| v as f32),
            input_sd: self.input_sd as f32,
            disturbance_sd: self.disturbance_sd as f32,
            ts,
            substeps: self.substeps as u32,
        }
    }
}

/// The signals of a line, in order.
pub const NAMES: [&str; 7] = ["v", "applied", "u", "dhat+", "dhat-", "xhat2", "xhat4"];
/// Words of the header and of a record.
pub const HEADER: usize = 4 + 9 + 2 * RHO + 3;
pub const RECORD: usize = 1 + RHO + 1;
/// Words of the Kalman filter's settings after the header in version 3.
pub const EKF_WORDS: usize = 7;

/// The quantum `q = 2π/65 536` \[rad\] in `f64`, as the simulator's channel computes it.
pub fn quantum() -> f64 {
    2.0 * std::f64::consts::PI / 65_536.0
}

/// The host simulation through the encoders and what the target reads of it.
pub struct Counts {
    pub spec: RunSpec,
    pub trajectory: Trajectory,
    pub arm: FlexArm,
    /// The counts `round(x₁/q)`, `round(x₃/q)` at each control instant.
    pub counts: Vec<[i64; 2]>,
    pub reference: Vec<([f64; RHO], f64)>,
    pub omega_f: f64,
    pub v_max: f64,
    pub delay: usize,
    /// The Kalman filter's settings (`None`: the difference estimator at `omega_f`).
    pub ekf: Option<EkfParams>,
}

/// Runs `main`'s `flex_dzcomp` with [`SENSORS`] and reads its encoders.
pub fn record() -> Counts {
    record_with(SENSORS)
}

/// Runs `main`'s `flex_dzcomp` with [`SENSORS_EKF`] and reads its encoders.
pub fn record_ekf() -> Counts {
    record_with(SENSORS_EKF)
}

fn record_with(sensors: &str) -> Counts {
    let mut scenario = Scenario::main();
    let extra = Scenario::from_toml(sensors).expect("the sensors parse");
    scenario.sensors = extra.sensors;
    scenario.actuator = extra.actuator;
    scenario.estimator = extra.estimator;
    let spec = sequence::flex_dzcomp(scenario);
    let (trajectory, arm, reference) = sequence::simulate(&spec);
    assert!(
        spec.experiment.x0.iter().all(|v| *v == 0.0),
        "the firmware starts at rest"
    );
    let ekf = match &spec.sensing.estimator {
        Estimator::Ekf {
            input_sd,
            disturbance_sd,
            param_rel,
            state_sd,
            p0,
            ..
        } => {
            assert!(*param_rel == 0.0 && state_sd.iter().all(|v| *v == 0.0));
            Some(EkfParams {
                p0_sd: p0.clone().try_into().expect("four states"),
                input_sd: *input_sd,
                disturbance_sd: *disturbance_sd,
                substeps: spec.experiment.substeps,
            })
        }
        _ => None,
    };
    let q = quantum();
    let counts = (0..trajectory.len())
        .map(|k| [0, 2].map(|i| (trajectory.x[i][k] / q).round() as i64))
        .collect();
    Counts {
        spec,
        trajectory,
        arm,
        counts,
        reference,
        omega_f: 100.0,
        v_max: 8.0,
        delay: 1,
        ekf,
    }
}

/// One step's outputs (see the module docs).
pub type Line = [f32; 7];

impl Counts {
    pub fn params(&self) -> Params {
        sequence::params_of(&self.spec)
    }

    /// The two counter registers of step `k`, in one word.
    pub fn registers(&self, k: usize) -> u32 {
        let [c1, c3] = self.counts[k];
        u32::from(c1 as u16) | u32::from(c3 as u16) << 16
    }

    /// `counts.bin` of the first `steps` control instants.
    pub fn to_bytes(&self, steps: usize) -> Vec<u8> {
        assert!(steps < self.counts.len());
        let version = if self.ekf.is_some() { 3 } else { 2 };
        let mut words: Vec<u32> = vec![MAGIC, version, steps as u32, RHO as u32];
        words.extend(self.params().words());
        words.extend([
            (self.omega_f as f32).to_bits(),
            (self.v_max as f32).to_bits(),
            self.delay as u32,
        ]);
        if let Some(e) = &self.ekf {
            words.extend(e.p0_sd.map(|v| (v as f32).to_bits()));
            words.extend([
                (e.input_sd as f32).to_bits(),
                (e.disturbance_sd as f32).to_bits(),
                e.substeps as u32,
            ]);
        }
        for k in 0..steps {
            let (zm, r_d) = self.reference[k];
            words.push(self.registers(k));
            words.extend(zm.map(|v| (v as f32).to_bits()));
            words.push((r_d as f32).to_bits());
        }
        words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    /// What the host computes in `f32` through `embedded/src/arm.rs`, the file the target
    /// runs: the lines a target must print, bit for bit.
    pub fn host_f32(&self, steps: usize) -> Vec<Line> {
        let p = self.params();
        let mut ctl = p.controller();
        let mut estimator = match &self.ekf {
            Some(e) => arm::Estimator::Kalman(arm::Ekf::new(&e.firmware(p.ts)).unwrap()),
            None => {
                arm::Estimator::Difference(arm::Encoders::new(self.omega_f as f32, p.ts).unwrap())
            }
        };
        let mut drive = Drive::new(Some(self.v_max as f32), self.delay).unwrap();
        let dz = Deadzone::new(p.d[0], p.d[1]).unwrap();
        let mut believed = 0.0;
        (0..steps)
            .map(|k| {
                let w = self.registers(k);
                let x = estimator
                    .estimate(w as u16, (w >> 16) as u16, believed)
                    .expect("the recorded run's filter accepts every reading");
                let s = arm::measure(&x);
                let (zm, r_d) = self.reference[k];
                let m = Measurement {
                    xi: s.xi,
                    zm: zm.map(|v| v as f32),
                    alpha: s.alpha,
                    beta: s.beta,
                    r_d: r_d as f32,
                };
                let v = ctl.step(&m, p.ts).map(|s| s.v).unwrap_or(0.0);
                let applied = drive.command(v);
                let d = ctl.dhat();
                believed = arm::believed(applied, d);
                [v, applied, dz.apply(applied), d[0], d[1], x[1], x[3]]
            })
            .collect()
    }

    /// The same map in `f64` on angles, as the simulator's estimator and its controller
    /// compute it: `m = q c`; the difference estimator
    /// `v_k = a v_{k−1} + (1 − a)(m_k − m_{k−1})/T_s` or the host's Kalman filter
    /// (`deadzone::sensing::Ekf`, with the believed input),
    /// `ξ`, `α`, `β` of `x̂` by the arm's forms, the controller, the drive. (`tests/replay.rs`
    /// checks that it is the simulation's, bit for bit, with the difference estimator;
    /// `tests/replay_ekf.rs` that it follows it within 5e-5 with the Kalman filter.)
    pub fn host_f64(&self, steps: usize) -> Vec<[f64; 7]> {
        let s = &self.spec;
        let est = WidthEstimator::new([s.design.gamma; 2], s.design.k_e).unwrap();
        let mut ctl = Controller::<f64, RHO>::builder(
            s.design.f.clone().try_into().unwrap(),
            s.design.pb.clone().try_into().unwrap(),
        )
        .mode(Mode::Adaptive(est))
        .dhat0(s.dhat0())
        .alpha_min(s.design.alpha_min)
        .build()
        .unwrap();
        let ts = s.experiment.ts;
        let mut rates = [0; 2].map(|_| Difference::new(self.omega_f, ts).unwrap());
        let mut ekf = self.ekf.map(|e| {
            let channels = &s.sensing.channels;
            let functions = ChannelFunctions::new(channels, &s.plant.text_model()).unwrap();
            let settings = EkfSettings {
                x0: [0.0; 4],
                p0_sd: e.p0_sd,
                input_sd: e.input_sd,
                disturbance_sd: e.disturbance_sd,
                state_sd: [0.0; 4],
                param_rel: 0.0,
                ts,
                substeps: e.substeps,
            };
            Ekf::<_, 4, 5>::new(&self.arm, functions, channels, None, &settings).unwrap()
        });
        let mut believed = 0.0;
        let mut drive = Drive::new(Some(self.v_max), self.delay).unwrap();
        let d = s.d();
        let dz = Deadzone::new(d[0], d[1]).unwrap();
        let q = quantum();
        (0..steps)
            .map(|k| {
                let m = self.counts[k].map(|c| q * c as f64);
                let x = match &mut ekf {
                    Some(f) => {
                        // The simulator computes the normal form at the true state before
                        // the law estimates; `FlexArm` keeps the sine of its last `sin_cos`
                        // for `dynamics` (the platform's `sincos` may differ from `sin` in
                        // the last bit), so the filter's model step sees the same sines.
                        let truth: [f64; 4] = core::array::from_fn(|i| self.trajectory.x[i][k]);
                        let _ = Linearization::<4, RHO>::normal_form(&self.arm, &truth);
                        let mut read = [0.0; MAX_CHANNELS];
                        read[..2].copy_from_slice(&m);
                        f.estimate(&read, believed).unwrap()
                    }
                    None => [m[0], rates[0].update(m[0]), m[1], rates[1].update(m[1])],
                };
                let nf = Linearization::<4, RHO>::normal_form(&self.arm, &x);
                let (zm, r_d) = self.reference[k];
                let meas = Measurement {
                    xi: nf.xi,
                    zm,
                    alpha: nf.alpha,
                    beta: nf.beta,
                    r_d,
                };
                let v = ctl.step(&meas, ts).map(|s| s.v).unwrap_or(0.0);
                let applied = drive.command(v);
                let d = ctl.dhat();
                let widths = Deadzone::new(d[0].max(0.0), d[1].max(0.0)).unwrap();
                believed = widths.apply(applied);
                [v, applied, dz.apply(applied), d[0], d[1], x[1], x[3]]
            })
            .collect()
    }
}

/// Parses a target's output (see the module docs); `Err` says what is malformed.
pub fn parse(text: &str) -> Result<Vec<Line>, String> {
    let mut lines = Vec::new();
    let (mut declared, mut ended) = (None, false);
    for (no, line) in text.lines().enumerate() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            ["DZCOUNTS", n] => {
                declared = Some(
                    n.parse::<usize>()
                        .map_err(|e| format!("line {}: {e}", no + 1))?,
                )
            }
            ["END"] => ended = true,
            f if f.len() == 7 && declared.is_some() && !ended && f[0].len() == 8 => {
                let mut out = [0.0f32; 7];
                for (o, s) in out.iter_mut().zip(f) {
                    *o = u32::from_str_radix(s, 16)
                        .map(f32::from_bits)
                        .map_err(|e| format!("line {}: {s:?}: {e}", no + 1))?;
                }
                lines.push(out);
            }
            _ => {}
        }
    }
    let n = declared.ok_or("no `DZCOUNTS <steps>` line: the target did not start the replay")?;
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
    /// Steps where any signal differs from the host's `f32` in any bit (first few kept).
    pub mismatches: Vec<String>,
    pub mismatch_count: usize,
    /// The largest `|a − b| / (1 + |a|)` against the host's `f64`, per signal, and its step.
    pub worst_f64: [(f64, usize); 7],
}

impl Verdict {
    pub fn passed(&self) -> bool {
        self.mismatch_count == 0 && self.worst_f64.iter().all(|(d, _)| *d < F32_BOUND)
    }
}

/// Compares a target's output with the host's `f32` (bit for bit) and `f64` (the bound).
pub fn judge(rec: &Counts, lines: &[Line]) -> Verdict {
    let (expected, reference) = (rec.host_f32(lines.len()), rec.host_f64(lines.len()));
    let mut v = Verdict {
        steps: lines.len(),
        mismatches: Vec::new(),
        mismatch_count: 0,
        worst_f64: [(0.0, 0); 7],
    };
    for (k, ((got, want), r)) in lines.iter().zip(&expected).zip(&reference).enumerate() {
        if got.map(f32::to_bits) != want.map(f32::to_bits) {
            v.mismatch_count += 1;
            if v.mismatches.len() < 5 {
                v.mismatches
                    .push(format!("step {k}: target {got:?}, host f32 {want:?}"));
            }
        }
        for i in 0..7 {
            let d = (r[i] - got[i] as f64).abs() / (1.0 + r[i].abs());
            if d.is_nan() || d > v.worst_f64[i].0 {
                v.worst_f64[i] = (d, k);
            }
        }
    }
    v
}

/// The host's `f32` lines in the target's text format (what a correct target prints).
pub fn expected_text(rec: &Counts, steps: usize) -> String {
    let mut s = format!("DZCOUNTS {steps}\n");
    for line in rec.host_f32(steps) {
        let hex: Vec<String> = line
            .iter()
            .map(|x| format!("{:08x}", x.to_bits()))
            .collect();
        s.push_str(&hex.join(" "));
        s.push('\n');
    }
    s.push_str("END\n");
    s
}
