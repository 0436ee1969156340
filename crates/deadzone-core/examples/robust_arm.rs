//! Prototype measurement of the robust mode (issue 11, `docs/robust.md`) on the paper's
//! flexible-joint arm, scenario `main` of docs/scenario.md (72 s, T_s = 1 ms, RK4, r_d = F₀ sin),
//! self-contained: the arm, its nominal normal form and the Monte Carlo draws are written
//! here, the controllers are those of `deadzone-core`.
//!
//! Per draw: the true `I, J, k_e, M` (and `b` for flexdamp) uniform within ±`ERR` of
//! nominal, true widths `d₊, d₋` uniform in [0.05, 0.4] N m; the controllers keep the
//! nominal model. Compared: the paper's adaptive compensator (`Controller`, `Mode::Adaptive`,
//! nominal `T̂(x)`, `β̂`, `α̂`) and the robust mode (`RobustController`).
//!
//! ```sh
//! cargo run --release -p deadzone-core --example robust_arm -- [runs] [omega_o] [err] [seed]
//! ```

use deadzone_core::{
    Controller, Deadzone, InputRegression, Measurement, Mode, ReferenceModel, RobustController,
    RobustMeasurement, WidthEstimator,
};

const TS: f64 = 1e-3;
const N_STEPS: usize = 72_000;
const PERIOD: f64 = 18.0;
const G: f64 = 9.8;
const L: f64 = 1.0;

#[derive(Clone, Copy, Debug)]
struct Arm {
    i: f64,
    j: f64,
    ke: f64,
    m: f64,
    b: f64,
}

const NOMINAL_FLEX: Arm = Arm {
    i: 1.5,
    j: 0.2,
    ke: 10.0,
    m: 1.0,
    b: 0.0,
};
const NOMINAL_DAMP: Arm = Arm {
    b: 0.07,
    ..NOMINAL_FLEX
};

impl Arm {
    fn f(&self, x: &[f64; 4], u: f64) -> [f64; 4] {
        let mgl = self.m * G * L;
        [
            x[1],
            -(mgl / self.i) * x[0].sin()
                - (self.ke / self.i) * (x[0] - x[2])
                - (self.b / self.i) * (x[1] - x[3]),
            x[3],
            (self.ke / self.j) * (x[0] - x[2]) + (self.b / self.j) * (x[1] - x[3]) + u / self.j,
        ]
    }

    /// docs/errata.md part B: ξ = T(x), α, β for ρ = 4 (b = 0) or ρ = 3 (b > 0).
    fn normal_form4(&self, x: &[f64; 4]) -> ([f64; 4], f64, f64) {
        let (i, j, ke) = (self.i, self.j, self.ke);
        let mgl = self.m * G * L;
        let xi = [
            x[0],
            x[1],
            -(mgl / i) * x[0].sin() - (ke / i) * (x[0] - x[2]),
            -(mgl / i) * x[1] * x[0].cos() - (ke / i) * (x[1] - x[3]),
        ];
        let beta = (mgl / i) * x[0].sin() * (x[1] * x[1] + (mgl / i) * x[0].cos() + ke / i)
            + (ke / i) * (x[0] - x[2]) * (ke / i + ke / j + (mgl / i) * x[0].cos());
        (xi, ke / (i * j), beta)
    }

    fn normal_form3(&self, x: &[f64; 4]) -> ([f64; 3], f64, f64) {
        let (i, j, ke, b) = (self.i, self.j, self.ke, self.b);
        let mgl = self.m * G * L;
        let xi = [
            x[0],
            x[1],
            -(mgl / i) * x[0].sin() - (ke / i) * (x[0] - x[2]) - (b / i) * (x[1] - x[3]),
        ];
        let beta = -(mgl / i) * x[1] * x[0].cos()
            + (b / i) * (mgl / i) * x[0].sin()
            + (b / i) * (ke / i + ke / j) * (x[0] - x[2])
            + ((b / i) * (b / i + b / j) - ke / i) * (x[1] - x[3]);
        (xi, b / (i * j), beta)
    }
}

fn rk4_arm(arm: &Arm, x: &[f64; 4], u: f64) -> [f64; 4] {
    deadzone_core::rk4::rk4_step(|_, s: &[f64; 4]| arm.f(s, u), 0.0, x, TS)
}

/// SplitMix64, enough for a prototype's draws.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

#[derive(Clone, Copy, Debug)]
struct Outcome {
    last20: f64,
    dhat: [f64; 2],
    failed: bool,
}

fn last20(e: &[f64]) -> f64 {
    let n = e.len() - 1;
    let from = (0.8 * n as f64).round() as usize;
    let tail = &e[from..];
    (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt()
}

/// The paper's adaptive compensator with the nominal model (flex: ρ = 4, flexdamp: ρ = 3).
fn paper(truth: &Arm, nominal: &Arm, dz: &Deadzone<f64>, damp: bool) -> Outcome {
    let mut e = Vec::with_capacity(N_STEPS + 1);
    let mut x = [0.0; 4];
    macro_rules! go {
        ($R:literal, $nf:ident, $f:expr, $pb:expr, $gamma:expr, $ke:expr) => {{
            let f: [f64; $R] = $f;
            let est = WidthEstimator::new([$gamma; 2], $ke).unwrap();
            let mut c = Controller::<f64, $R>::builder(f, $pb)
                .mode(Mode::Adaptive(est))
                .build()
                .unwrap();
            let model = ReferenceModel::new(f).unwrap();
            let mut zm = [0.0; $R];
            let amp = f[0];
            let omega = 2.0 * std::f64::consts::PI / PERIOD;
            for k in 0..=N_STEPS {
                let t = k as f64 * TS;
                e.push(x[0] - zm[0]);
                if k == N_STEPS {
                    break;
                }
                let (xi, alpha, beta) = nominal.$nf(&x);
                let m = Measurement {
                    xi,
                    zm,
                    alpha,
                    beta,
                    r_d: amp * (omega * t).sin(),
                };
                let Ok(s) = c.step(&m, TS) else {
                    return Outcome {
                        last20: f64::NAN,
                        dhat: c.dhat(),
                        failed: true,
                    };
                };
                let u = dz.apply(s.v);
                x = rk4_arm(truth, &x, u);
                zm = model.rk4_step(&zm, t, TS, |t| amp * (omega * t).sin());
                if !x.iter().all(|v| v.is_finite() && v.abs() < 1e6) {
                    return Outcome {
                        last20: f64::NAN,
                        dhat: c.dhat(),
                        failed: true,
                    };
                }
            }
            Outcome {
                last20: last20(&e),
                dhat: c.dhat(),
                failed: false,
            }
        }};
    }
    if damp {
        go!(
            3,
            normal_form3,
            [125.0, 75.0, 15.0],
            [25.0, 10.0, 1.0],
            91.83673469387757,
            0.29166666666666663
        )
    } else {
        go!(
            4,
            normal_form4,
            [625.0, 500.0, 150.0, 20.0],
            [125.0, 75.0, 15.0, 1.0],
            0.004500000000000001,
            208.33333333333331
        )
    }
}

#[derive(Clone, Copy)]
struct RobustCfg {
    omega_o: f64,
    identify: bool,
    d0: [f64; 2],
    k_i: f64,
}

fn robust(truth: &Arm, nominal: &Arm, dz: &Deadzone<f64>, damp: bool, cfg: RobustCfg) -> Outcome {
    let mut e = Vec::with_capacity(N_STEPS + 1);
    let mut x = [0.0; 4];
    let id = InputRegression::new([nominal.j, nominal.ke, nominal.b], cfg.d0, [0.5, 0.5])
        .unwrap()
        .covariance([1e-2, 1.0, 1e-2], [1.0, 1.0])
        .unwrap();
    macro_rules! go {
        ($R:literal, $N:literal, $nf:ident, $f:expr) => {{
            let f: [f64; $R] = $f;
            let mut c = RobustController::<f64, $R, $N, 3>::builder(f, cfg.omega_o, TS, id)
                .identify(cfg.identify)
                .integral(cfg.k_i)
                .build()
                .unwrap();
            let model = ReferenceModel::new(f).unwrap();
            let mut zm = [0.0; $R];
            let amp = f[0];
            let omega = 2.0 * std::f64::consts::PI / PERIOD;
            let mut phi_prev = [0.0; 3];
            for k in 0..=N_STEPS {
                let t = k as f64 * TS;
                e.push(x[0] - zm[0]);
                if k == N_STEPS {
                    break;
                }
                let (_, alpha, beta) = nominal.$nf(&x);
                let m = RobustMeasurement {
                    y: x[0],
                    alpha,
                    beta,
                    zm,
                    r_d: amp * (omega * t).sin(),
                    phi_prev,
                };
                let Ok(s) = c.step(&m) else {
                    return Outcome {
                        last20: f64::NAN,
                        dhat: c.dhat(),
                        failed: true,
                    };
                };
                let u = dz.apply(s.v);
                let xn = rk4_arm(truth, &x, u);
                // Input equation of the motor side over [t_k, t_{k+1}):
                // u = J Δx4/T_s − k_e δ̄ − b ε̄ (trapezoid averages).
                phi_prev = [
                    (xn[3] - x[3]) / TS,
                    -0.5 * ((x[0] - x[2]) + (xn[0] - xn[2])),
                    -0.5 * ((x[1] - x[3]) + (xn[1] - xn[3])),
                ];
                x = xn;
                zm = model.rk4_step(&zm, t, TS, |t| amp * (omega * t).sin());
                if !x.iter().all(|v| v.is_finite() && v.abs() < 1e6) {
                    return Outcome {
                        last20: f64::NAN,
                        dhat: c.dhat(),
                        failed: true,
                    };
                }
            }
            Outcome {
                last20: last20(&e),
                dhat: c.dhat(),
                failed: false,
            }
        }};
    }
    if damp {
        go!(3, 4, normal_form3, [125.0, 75.0, 15.0])
    } else {
        go!(4, 5, normal_form4, [625.0, 500.0, 150.0, 20.0])
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(40);
    let omega_o: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(150.0);
    let err: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let seed: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let k_i: f64 = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    // A sixth argument fixes both true widths (e.g. 0.2, the canonical scenario).
    let fixed_d: Option<f64> = args.get(6).and_then(|s| s.parse().ok());
    println!(
        "runs {runs}, omega_o {omega_o} rad/s, model error ±{err}, seed {seed}, k_I {k_i}, widths {}",
        fixed_d.map_or("uniform [0.05, 0.4]".to_string(), |d| format!("{d}/{d}"))
    );
    println!(
        "| case | method | median last-20% RMS e | 5 % | 95 % | widths within 10 % | failed |"
    );
    println!("|---|---|---|---|---|---|---|");
    for damp in [false, true] {
        let nominal = if damp { NOMINAL_DAMP } else { NOMINAL_FLEX };
        let mut rng = Rng(seed.wrapping_mul(0x1234_5678_9ABC_DEF1) ^ damp as u64);
        let mut draws = Vec::new();
        for _ in 0..runs {
            let mut s = |v: f64| v * rng.uniform(1.0 - err, 1.0 + err);
            let truth = Arm {
                i: s(nominal.i),
                j: s(nominal.j),
                ke: s(nominal.ke),
                m: s(nominal.m),
                b: s(nominal.b),
            };
            let d = [rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.4)];
            let d = fixed_d.map_or(d, |v| [v, v]);
            draws.push((truth, d));
        }
        let methods: [(&str, Option<RobustCfg>); 3] = [
            ("paper (adaptive)", None),
            (
                "ADRC + fixed nominal inverse 0.2",
                Some(RobustCfg {
                    omega_o,
                    identify: false,
                    d0: [0.2, 0.2],
                    k_i: 0.0,
                }),
            ),
            (
                "robust",
                Some(RobustCfg {
                    omega_o,
                    identify: true,
                    d0: [0.0, 0.0],
                    k_i,
                }),
            ),
        ];
        for (name, cfg) in methods {
            let mut errs = Vec::new();
            let mut within = 0;
            let mut failed = 0;
            let mut worst_rel: f64 = 0.0;
            for (truth, d) in &draws {
                let dz = Deadzone::new(d[0], d[1]).unwrap();
                let o = match cfg {
                    None => paper(truth, &nominal, &dz, damp),
                    Some(c) => robust(truth, &nominal, &dz, damp, c),
                };
                if o.failed {
                    failed += 1;
                    continue;
                }
                errs.push(o.last20);
                let rel = ((o.dhat[0] - d[0]) / d[0])
                    .abs()
                    .max(((o.dhat[1] - d[1]) / d[1]).abs());
                worst_rel = worst_rel.max(rel);
                if rel <= 0.1 {
                    within += 1;
                }
            }
            let med = median(&mut errs);
            println!(
                "| {} | {name} | {med:.3e} | {:.3e} | {:.3e} | {within}/{runs} (worst {:.1} %) | {failed} |",
                if damp { "flexdamp" } else { "flex" },
                pct(&mut errs, 0.05),
                pct(&mut errs, 0.95),
                100.0 * worst_rel
            );
        }
    }
}
