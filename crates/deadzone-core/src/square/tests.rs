use super::*;
use crate::{Controller, Measurement, WidthEstimator};

/// A non-symmetric decoupling matrix (the arm with `q1 + q2` as its second output has one).
const A: [[f64; 2]; 2] = [[1.0, 2.0], [0.5, 3.0]];

fn est(gamma: f64, k_e: f64) -> Mode<f64> {
    Mode::Adaptive(WidthEstimator::new([gamma, gamma], k_e).unwrap())
}

/// ρ = (2, 1): a chain of two and one of one, L = 3.
fn controller(k_e: f64) -> SquareController<f64, 2, 3> {
    SquareController::builder([2, 1], [4.0, 4.0, 3.0], [0.3, 0.7, 0.9])
        .modes([est(2.0, k_e), est(0.5, k_e)])
        .dhat0([[0.1, 0.2], [0.3, 0.05]])
        .build()
        .unwrap()
}

fn meas(xi: [f64; 3], zm: [f64; 3]) -> SquareMeasurement<f64, 2, 3> {
    SquareMeasurement {
        xi,
        zm,
        a: A,
        b: [0.4, -0.2],
        r_d: [1.0, -2.0],
    }
}

/// One input is the single-input controller, bit for bit, over a run of varied measurements
/// (both signs of `w`, of `σ`, the leakage on).
#[test]
fn one_input_gives_the_single_input_bits() {
    let estimator = WidthEstimator::new([3.0, 1.5], 0.2).unwrap();
    let (f, pb) = ([25.0, 10.0], [0.02, 0.07]);
    let mut siso = Controller::<f64, 2>::builder(f, pb)
        .mode(Mode::Adaptive(estimator))
        .dhat0([0.1, 0.05])
        .build()
        .unwrap();
    let mut mimo = SquareController::<f64, 1, 2>::builder([2], f, pb)
        .modes([Mode::Adaptive(estimator)])
        .dhat0([[0.1, 0.05]])
        .build()
        .unwrap();
    for k in 0..200 {
        let t = k as f64 * 0.037;
        let xi = [0.3 * (1.3 * t).sin(), 0.2 * (0.7 * t).cos()];
        let zm = [0.31 * (1.29 * t).sin(), 0.19 * (0.71 * t).cos()];
        let (alpha, beta, r_d) = (1.0 + 0.5 * t.cos(), 0.3 * t.sin(), 2.0 * (0.9 * t).sin());
        let a = siso
            .step(
                &Measurement {
                    xi,
                    zm,
                    alpha,
                    beta,
                    r_d,
                },
                1e-3,
            )
            .unwrap();
        let b = mimo
            .step(
                &SquareMeasurement {
                    xi,
                    zm,
                    a: [[alpha]],
                    b: [beta],
                    r_d: [r_d],
                },
                1e-3,
            )
            .unwrap();
        assert_eq!(
            (
                a.r,
                a.w,
                a.basis,
                a.w_f,
                a.v,
                a.sigma,
                a.ztilde_norm,
                a.dhat
            ),
            (
                b.r[0],
                b.w[0],
                b.basis[0],
                b.w_f[0],
                b.v[0],
                b.s[0],
                b.ztilde_norm,
                b.dhat[0]
            ),
            "step {k}"
        );
    }
    assert_eq!(siso.dhat(), mimo.dhat()[0]);
    assert_ne!(siso.dhat(), [0.1, 0.05]);
}

/// The ideal law makes `V̇ = −Σ z̃ᵢᵀQᵢz̃ᵢ`: the coupling term `Σ_j σ_j ε_j` (with the ideal
/// throughput `ε_j = −d̃_jᵀX(w_j)`, σ = Aᵀs) cancels `−Σ_j d̃_jᵀΓ_j⁻¹ (d/dt)d̂_j` exactly. With
/// the law's sign flipped the sum doubles, and with `A s` in place of `Aᵀ s` it is off by
/// the cross terms of the non-symmetric A: the test fails on either.
#[test]
fn the_law_cancels_the_coupling_term() {
    let d = [[0.5, 0.3], [0.3, 0.2]];
    let gamma = [2.0, 0.5];
    for (xi, zm) in [
        ([0.3, -0.1, 0.2], [0.1, 0.2, -0.4]),
        ([-0.3, 0.4, 0.05], [0.2, -0.1, 0.3]),
        ([0.0, 0.0, -1.0], [0.5, 0.5, 0.0]),
    ] {
        let mut c = controller(0.0);
        let ts = 1e-3;
        let s = c.step(&meas(xi, zm), ts).unwrap();
        let next = c.dhat();
        let mut coupling = 0.0;
        let mut law = 0.0;
        for j in 0..2 {
            let dt = [d[j][0] - s.dhat[j][0], d[j][1] - s.dhat[j][1]];
            let eps = -(dt[0] * s.basis[j][0] + dt[1] * s.basis[j][1]);
            let sigma: f64 = (0..2).map(|i| A[i][j] * s.s[i]).sum();
            coupling += sigma * eps;
            for k in 0..2 {
                law += dt[k] / gamma[j] * (next[j][k] - s.dhat[j][k]) / ts;
            }
        }
        assert!(
            coupling.abs() > 1e-3,
            "a case that tests something: {coupling}"
        );
        assert!((coupling - law).abs() < 1e-12, "{coupling} {law}");
    }
}

/// The sign and the transpose, one number each: with `A = [[1, 2], [0.5, 3]]`, `s = (s₁, 0)`
/// (output 2 on its model) and `s₁ < 0` (output 1 lagging), input 2 sees
/// `σ₂ = A₁₂ s₁ = 2 s₁ < 0` (with `A s` it would see `A₂₁ s₁ = 0.5 s₁`), and with `w₂ ≥ 0`
/// the law must raise `d̂₂₊` by `T_s γ₂ · 2|s₁|`.
#[test]
fn input_two_sees_column_two_of_a() {
    let mut c = controller(0.0);
    // z̃₁ = (−0.1, 0): s₁ = −0.03; z̃₂ = 0.
    let mut m = meas([-0.1, 0.0, 0.0], [0.0, 0.0, 0.0]);
    m.r_d[1] = 5.0;
    let s = c.step(&m, 1e-3).unwrap();
    assert_eq!(s.s[1], 0.0);
    assert!(s.w[1] >= 0.0);
    let s1 = s.s[0];
    assert!(s1 < 0.0);
    assert_eq!(s.sigma, [A[0][0] * s1, A[0][1] * s1]);
    let expected = s.dhat[1][0] + 1e-3 * 0.5 * 2.0 * -s1;
    assert!((c.dhat()[1][0] - expected).abs() < 1e-15);
    assert!(c.dhat()[1][0] > s.dhat[1][0], "the estimate must rise");
    assert_eq!(c.dhat()[1][1], s.dhat[1][1]);
}

/// The e-modification pulls every estimate towards 0 at the rate `Γ_j k_e ‖z̃‖`: a `z̃` with
/// `s = 0` (orthogonal to `P₁e₁`, output 2 on its model) leaves only the leakage.
#[test]
fn the_leakage_shrinks_every_estimate() {
    let mut c = controller(0.4);
    // P₁e₁ = (0.3, 0.7): z̃₁ = (0.7, −0.3) gives s₁ = 0.
    let s = c
        .step(&meas([0.7, -0.3, 0.0], [0.0, 0.0, 0.0]), 1e-3)
        .unwrap();
    assert!(s.s[0].abs() < 1e-16 && s.s[1] == 0.0);
    let n = (0.7f64 * 0.7 + 0.3 * 0.3).sqrt();
    for (j, g) in [(0, 2.0), (1, 0.5)] {
        for k in 0..2 {
            let d0 = s.dhat[j][k];
            let expected = d0 - 1e-3 * g * 0.4 * n * d0;
            assert!((c.dhat()[j][k] - expected).abs() < 1e-15, "{j} {k}");
            assert!(c.dhat()[j][k] < d0);
        }
    }
}

/// `w` solves `A w = r − b`, `r_i = −F_i ξ_i + r_d,i`; every input gets its own compensator.
#[test]
fn w_decouples() {
    let mut c = controller(0.0);
    let m = meas([0.1, -0.2, 0.3], [0.0; 3]);
    let s = c.step(&m, 1e-3).unwrap();
    let r = [-(4.0 * 0.1 + 4.0 * -0.2) + 1.0, -(3.0 * 0.3) - 2.0];
    assert_eq!(s.r, r);
    for i in 0..2 {
        let aw = A[i][0] * s.w[0] + A[i][1] * s.w[1];
        assert!((aw - (r[i] - m.b[i])).abs() < 1e-14);
    }
    for j in 0..2 {
        let dh = c.dhat0[j];
        let wf = if s.w[j] >= 0.0 { dh[0] } else { -dh[1] };
        assert_eq!(s.v[j], s.w[j] + wf);
    }
}

/// A singular `A(x)` is a typed error, never a NaN, and leaves the estimates as they were;
/// so does a NaN in `A`, reported as the entry it is.
#[test]
fn singular_a_is_an_error() {
    let mut c = controller(0.1);
    let mut m = meas([0.1, 0.0, 0.2], [0.0; 3]);
    m.a = [[1.0, 2.0], [2.0, 4.0]];
    let before = c.dhat();
    assert!(matches!(
        c.step(&m, 1e-3),
        Err(Error::SingularDecoupling { column: 1, .. })
    ));
    m.a[1][0] = f64::NAN;
    assert!(matches!(
        c.step(&m, 1e-3),
        Err(Error::NonFinite {
            signal: "a",
            index: Some(2),
            ..
        })
    ));
    m.a = A;
    m.b[1] = f64::INFINITY;
    assert!(matches!(
        c.step(&m, 1e-3),
        Err(Error::NonFinite {
            signal: "b",
            index: Some(1),
            ..
        })
    ));
    assert!(matches!(
        c.step(&meas([0.0; 3], [0.0; 3]), 0.0),
        Err(Error::InvalidParameter { field: "ts", .. })
    ));
    assert_eq!(c.dhat(), before);
    assert!(c.step(&meas([0.1, 0.0, 0.2], [0.0; 3]), 1e-3).is_ok());
}

/// Bad parameters are refused where they are given.
#[test]
fn parameters_are_checked() {
    let b = |rho, f| SquareController::<f64, 2, 3>::builder(rho, f, [0.1; 3]).build();
    assert!(matches!(
        b([0, 1], [1.0; 3]),
        Err(Error::InvalidParameter { field: "rho", .. })
    ));
    assert!(matches!(
        b([2, 2], [1.0; 3]),
        Err(Error::InvalidParameter { field: "rho", .. })
    ));
    assert!(matches!(
        b([2, 1], [1.0, 0.0, 1.0]),
        Err(Error::InvalidParameter { field: "F", .. })
    ));
    // Entries beyond Σρ are not read.
    assert!(b([1, 1], [1.0, 1.0, f64::NAN]).is_ok());
    let neg = SquareController::<f64, 2, 3>::builder([1, 1], [1.0; 3], [0.1; 3])
        .dhat0([[0.1, -0.1], [0.0, 0.0]])
        .build();
    assert!(matches!(
        neg,
        Err(Error::InvalidParameter { field: "dhat0", .. })
    ));
    let f32c = SquareController::<f32, 2, 2>::builder([1, 1], [1.0; 2], [0.5; 2]).build();
    assert!(f32c.is_ok());
}
