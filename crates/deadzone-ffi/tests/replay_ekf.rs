//! The Kalman filter of the firmware (`embedded/src/arm.rs`, `arm::Ekf`): its model and
//! Jacobian against the host's arm, and the recorded run with `[estimator] kind = "ekf"`
//! (`counts_ekf.bin`): what the simulation read, and the firmware's `f32` path against the
//! host's `f64` filter.

mod common;

use common::counts;
use common::sequence::DEFAULT_STEPS;
use deadzone::plant::{ArmParams, FlexArm};

/// States over the working region `|x₁|, |x₃| < 1.5` rad, `|x₂|, |x₄| < 5` rad/s (a
/// Halton-like spread).
fn states() -> impl Iterator<Item = [f64; 4]> {
    (0..400).map(|i| {
        let u = |p: f64| ((i as f64 + 1.0) * p).fract() * 2.0 - 1.0;
        [
            1.5 * u(0.618_034),
            5.0 * u(0.414_214),
            1.5 * u(0.732_051),
            5.0 * u(0.236_068),
        ]
    })
}

/// The firmware's `f + g u` is the host arm's `dynamics` within single precision, and its
/// closed-form `A = ∂(f + g u)/∂x` is the central difference of the host's `dynamics` at 400
/// states (each entry within `1e-5 (1 + |a|)`, the exact zeros exactly): a flipped sign or a
/// missing term in any entry is far outside.
#[test]
fn the_firmware_jacobian_is_the_models_derivative() {
    use deadzone::plant::ControlAffine;
    let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    let (h, u) = (1e-6, 0.7);
    let mut nonzero = 0;
    for x in states() {
        let xf = x.map(|v| v as f32);
        let f32_rate = counts::arm::dynamics(&xf, u as f32);
        for (a, b) in arm.dynamics(&x, u).iter().zip(f32_rate) {
            assert!(
                (a - b as f64).abs() < 1e-5 * (1.0 + a.abs()),
                "at {x:?}: {a} {b}"
            );
        }
        let a = counts::arm::jacobian(&xf);
        for j in 0..4 {
            let (mut plus, mut minus) = (x, x);
            plus[j] += h;
            minus[j] -= h;
            let (fp, fm) = (arm.dynamics(&plus, u), arm.dynamics(&minus, u));
            for i in 0..4 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                let got = f64::from(a[i][j]);
                if fd.abs() < 1e-9 {
                    assert_eq!(got, 0.0, "A[{i}][{j}] at {x:?}");
                } else {
                    nonzero += 1;
                    assert!(
                        (got - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                        "A[{i}][{j}] at {x:?}: {got} against {fd}"
                    );
                }
            }
        }
    }
    assert_eq!(nonzero, 400 * 6);
}

/// The counts of the run with the Kalman filter are what its encoders read: the host's `f64`
/// map on them (`deadzone::sensing::Ekf` on `q c` with the believed input, the arm's forms,
/// the controller, the drive) follows the trajectory's applied `v`, `u` and `d̂` over the
/// whole 72 s within `5e-5 (1 + |a|)` (measured 1.5e-5). Not in every bit, as the
/// difference estimator's map does: from step 3 on `d̂₊` differs in its last digits and the
/// closed loop carries that over the 72 s; where the two `f64` filters part was not found.
#[test]
fn the_ekf_counts_are_what_the_simulation_read() {
    let rec = counts::record_ekf();
    assert!(rec.ekf.is_some());
    let t = &rec.trajectory;
    let n = t.len() - 1;
    let lines = rec.host_f64(n);
    let mut worst = [(0.0f64, 0usize); 4];
    for (k, l) in lines.iter().enumerate() {
        let sim = [t.v[k], t.u[k], t.dhat[0][k + 1], t.dhat[1][k + 1]];
        for (i, (a, b)) in sim.iter().zip(&l[1..5]).enumerate() {
            let d = (a - b).abs() / (1.0 + a.abs());
            if d.is_nan() || d > worst[i].0 {
                worst[i] = (d, k);
            }
        }
    }
    eprintln!("f64 map against the simulation (applied v, u, dhat+, dhat-): {worst:?}");
    assert!(worst.iter().all(|(d, _)| *d < 5e-5), "{worst:?}");
}

/// The firmware's `f32` filter on the recorded counts follows the host's `f64` one within
/// the bound the judge applies, and the judge fails on one flipped bit.
#[test]
fn the_ekf_check_passes_the_host_and_fails_on_one_bit() {
    let rec = counts::record_ekf();
    let good = counts::expected_text(&rec, DEFAULT_STEPS);
    let mut lines = counts::parse(&good).unwrap();
    let v = counts::judge(&rec, &lines);
    eprintln!("{:?}", v.worst_f64);
    assert!(v.passed(), "{v:?}");
    lines[777][5] = f32::from_bits(lines[777][5].to_bits() ^ 1);
    let v = counts::judge(&rec, &lines);
    assert!(!v.passed() && v.mismatch_count == 1, "{v:?}");
    let bytes = rec.to_bytes(10);
    assert_eq!(
        bytes.len(),
        4 * (counts::HEADER + counts::EKF_WORDS + 10 * counts::RECORD)
    );
}

/// The firmware's `Φ` (`arm::transition`, `f32`) is the derivative of the host arm's `f64`
/// RK4 step over `T_s` in `[x; u]`, by central differences, at 400 states: the `x` block
/// (`I + AT + (AT)²/2`) and the input column (`T(I + AT/2)g`, the disturbance's) within
/// `1e-6 + T² (MgL/I) |x₂|` (the expansion holds `A` at `x̂` over the period, so it leaves out
/// `(T²/2)(∂A/∂x₁) ẋ₁`: at `|x₂| = 5` rad/s 1.6e-5), the last row `[0, 0, 0, 0, 1]`. A
/// flipped sign in `A T` (its smallest nonzero term 1e-3) or in `T g` (5e-3), or `g` left
/// out, is far outside.
#[test]
fn the_firmware_transition_is_the_steps_derivative() {
    use deadzone::plant::ControlAffine;
    use deadzone_core::rk4::rk4_step;
    let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
    let (ts, u, d) = (1e-3, 0.7, 1e-5);
    let step = |x: &[f64; 4], u: f64| rk4_step(|_, x| arm.dynamics(x, u), 0.0, x, ts);
    let mut worst = 0.0f64;
    for x in states() {
        let (next, phi) = counts::arm::transition(&x.map(|v| v as f32), u as f32, ts as f32, 1);
        let exact = step(&x, u);
        for i in 0..4 {
            assert!((f64::from(next[i]) - exact[i]).abs() < 1e-5 * (1.0 + exact[i].abs()));
        }
        for j in 0..5 {
            let (mut xp, mut xm, mut up, mut um) = (x, x, u, u);
            if j < 4 {
                xp[j] += d;
                xm[j] -= d;
            } else {
                up += d;
                um -= d;
            }
            let (fp, fm) = (step(&xp, up), step(&xm, um));
            for i in 0..4 {
                let fd = (fp[i] - fm[i]) / (2.0 * d);
                let e = (f64::from(phi[i][j]) - fd).abs();
                worst = worst.max(e);
                let bound = 1e-6 + ts * ts * (9.8 / 1.5) * x[1].abs();
                assert!(
                    e < bound,
                    "phi[{i}][{j}] at {x:?}: {} against {fd}",
                    phi[i][j]
                );
            }
        }
        assert_eq!(phi[4], [0.0, 0.0, 0.0, 0.0, 1.0]);
    }
    assert!(worst > 0.0);
}
