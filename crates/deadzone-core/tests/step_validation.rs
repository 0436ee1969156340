//! The controller core never lets a NaN in (issue 8): every input of `Controller::step`,
//! `WidthEstimator::update`, `ReferenceModel::try_rk4_step` and `Controller::set_dhat` is
//! validated; a bad one gives a typed error that names it, and leaves the state bit-identical.
// Index loops mirror the equations, as in the crate.
#![allow(clippy::needless_range_loop)]

use deadzone_core::num_traits::Float;
use deadzone_core::{
    Controller, Crisp, Error, Measurement, Membership, Mode, ReferenceModel, Step, Tanh,
    WidthEstimator,
};
use proptest::prelude::*;

const BAD: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
const F: [f64; 3] = [125.0, 75.0, 15.0];
const PB: [f64; 3] = [25.0, 10.0, 1.0];

fn estimator() -> WidthEstimator<f64> {
    WidthEstimator::new([91.8, 80.0], 0.29).unwrap()
}

/// One controller per mode, with non-zero `d̂` so that a corrupted estimate would show.
fn controllers() -> Vec<(&'static str, Controller<f64, 3>)> {
    let bounded = estimator().with_bounds([0.5, 0.5]).unwrap();
    [
        ("off", Mode::Off),
        ("fixed", Mode::Fixed),
        ("adaptive", Mode::Adaptive(estimator())),
        ("adaptive bounded", Mode::Adaptive(bounded)),
    ]
    .into_iter()
    .map(|(name, mode)| {
        let c = Controller::builder(F, PB)
            .mode(mode)
            .dhat0([0.15, 0.1])
            .alpha_min(1e-9)
            .build()
            .unwrap();
        (name, c)
    })
    .collect()
}

fn measurement() -> Measurement<f64, 3> {
    Measurement {
        xi: [0.01, -0.02, 0.3],
        zm: [0.012, -0.01, 0.25],
        alpha: 0.2333,
        beta: 0.4,
        r_d: 10.0,
    }
}

/// `step` fails, the controller is unchanged, and it still takes a good step afterwards
/// (which `c` then has taken).
fn refused<M: Membership<f64> + Copy + PartialEq + core::fmt::Debug>(
    c: &mut Controller<f64, 3, M>,
    m: &Measurement<f64, 3>,
    ts: f64,
) -> Error {
    let before = *c;
    let e = c.step(m, ts).expect_err("a bad input must be refused");
    assert_eq!(*c, before, "state changed by a refused step ({e})");
    assert_eq!(
        c.dhat().map(f64::to_bits),
        before.dhat().map(f64::to_bits),
        "d̂ not bit-identical"
    );
    let mut fresh = before;
    assert_eq!(
        c.step(&measurement(), 1e-3),
        fresh.step(&measurement(), 1e-3),
        "the next good step differs from one that never saw the bad input"
    );
    e
}

fn same_value(got: f64, want: f64) -> bool {
    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan())
}

#[test]
fn every_non_finite_measurement_is_named_and_refused() {
    type Poke = fn(&mut Measurement<f64, 3>, usize, f64);
    let signals: [(&str, bool, Poke); 5] = [
        ("xi", true, |m, i, x| m.xi[i] = x),
        ("zm", true, |m, i, x| m.zm[i] = x),
        ("alpha", false, |m, _, x| m.alpha = x),
        ("beta", false, |m, _, x| m.beta = x),
        ("r_d", false, |m, _, x| m.r_d = x),
    ];
    for (mode, c) in controllers() {
        for bad in BAD {
            for (name, vector, poke) in signals {
                for i in 0..if vector { 3 } else { 1 } {
                    let mut m = measurement();
                    poke(&mut m, i, bad);
                    let e = refused(&mut c.clone(), &m, 1e-3);
                    let want_index = vector.then_some(i);
                    assert!(
                        matches!(e, Error::NonFinite { signal, index, value }
                            if signal == name && index == want_index && same_value(value, bad)),
                        "{mode}: {name}[{i}] = {bad}: got {e:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn ts_must_be_finite_and_positive() {
    for (mode, c) in controllers() {
        for ts in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, -1e-3] {
            let e = refused(&mut c.clone(), &measurement(), ts);
            assert!(
                matches!(e, Error::InvalidParameter { field: "ts", expected: "finite and > 0", value }
                    if same_value(value, ts)),
                "{mode}: ts = {ts}: got {e:?}"
            );
            assert!(e.to_string().starts_with("ts must be finite and > 0, got "));
        }
    }
}

/// A bad measurement is reported before a bad `ts`, which comes before a singular `α`.
#[test]
fn the_error_follows_the_documented_order() {
    let (_, mut c) = controllers().remove(2);
    let mut m = measurement();
    m.beta = f64::NAN;
    m.zm[1] = f64::INFINITY;
    assert!(matches!(
        refused(&mut c, &m, f64::NAN),
        Error::NonFinite {
            signal: "zm",
            index: Some(1),
            ..
        }
    ));
    let mut m = measurement();
    m.alpha = 0.0;
    assert!(matches!(
        refused(&mut c, &m, -1.0),
        Error::InvalidParameter { field: "ts", .. }
    ));
    assert!(matches!(
        refused(&mut c, &m, 1e-3),
        Error::SingularAlpha { alpha, alpha_min } if alpha == 0.0 && alpha_min == 1e-9
    ));
}

/// Huge but finite inputs whose computed signals overflow are refused, each named.
#[test]
fn overflow_of_each_computed_signal_is_refused() {
    let build = |mode, dhat0, gamma: f64| {
        let mode = match mode {
            Mode::Adaptive(_) => Mode::Adaptive(WidthEstimator::new([gamma; 2], 0.0).unwrap()),
            m => m,
        };
        Controller::builder(F, PB)
            .mode(mode)
            .dhat0(dhat0)
            .alpha_min(0.0)
            .build()
            .unwrap()
    };
    let adaptive = Mode::Adaptive(estimator());
    let m0 = Measurement {
        xi: [0.0; 3],
        zm: [0.0; 3],
        alpha: 1.0,
        beta: 0.0,
        r_d: 0.0,
    };
    // (signal, mode, d̂(0), γ, measurement, index)
    let cases = [
        // w = r/α = 1e10 / 1e-300
        (
            "w",
            Mode::Off,
            [0.0; 2],
            1.0,
            Measurement {
                alpha: 1e-300,
                r_d: 1e10,
                ..m0
            },
            None,
        ),
        // v = w + d̂₊ = 1e308 + 1e308
        (
            "v",
            Mode::Fixed,
            [1e308; 2],
            1.0,
            Measurement { r_d: 1e308, ..m0 },
            None,
        ),
        // σ = Pb·z̃ = 25 · 1e307
        (
            "sigma",
            Mode::Off,
            [0.0; 2],
            1.0,
            Measurement {
                zm: [-1e307, 0.0, 0.0],
                ..m0
            },
            None,
        ),
        // ‖z̃‖ = √(z̃ᵀz̃) with z̃ᵀz̃ = 1e400 (σ = −2.5e201 is still finite)
        (
            "ztilde_norm",
            Mode::Off,
            [0.0; 2],
            1.0,
            Measurement {
                zm: [1e200, 0.0, 0.0],
                ..m0
            },
            None,
        ),
        // d̂₊ + T_s (−α γ X₊ σ) with α γ = 1e300, σ = −2.5e11 (w ≥ 0: rule +)
        (
            "dhat_next",
            adaptive,
            [0.0; 2],
            1e150,
            Measurement {
                alpha: 1e150,
                xi: [-1e10, 0.0, 0.0],
                ..m0
            },
            Some(0),
        ),
        // the same on the negative side (w < 0: rule −)
        (
            "dhat_next",
            adaptive,
            [0.0; 2],
            1e150,
            Measurement {
                alpha: 1e150,
                xi: [1e10, 0.0, 0.0],
                ..m0
            },
            Some(1),
        ),
    ];
    for (signal, mode, dhat0, gamma, m, index) in cases {
        let mut c = build(mode, dhat0, gamma);
        let e = refused(&mut c, &m, 1e-3);
        assert!(
            matches!(e, Error::Overflow { signal: s, index: i, value } if s == signal && i == index && !value.is_finite()),
            "{signal}: got {e:?}"
        );
        assert!(
            e.to_string().contains("although every input is finite"),
            "{e}"
        );
    }
}

/// The projection onto `[0, d_max]` would turn the overflowed `d̂` into `d_max` (and a NaN
/// into 0): the overflow is refused before it.
#[test]
fn bounds_do_not_hide_an_overflowing_update() {
    let est = WidthEstimator::new([1e150; 2], 0.0)
        .unwrap()
        .with_bounds([0.5; 2])
        .unwrap();
    let mut c = Controller::builder(F, PB)
        .mode(Mode::Adaptive(est))
        .dhat0([0.2; 2])
        .build()
        .unwrap();
    let m = Measurement {
        xi: [-1e10, 0.0, 0.0],
        zm: [0.0; 3],
        alpha: 1e150,
        beta: 0.0,
        r_d: 0.0,
    };
    assert!(matches!(
        refused(&mut c, &m, 1e-3),
        Error::Overflow {
            signal: "dhat_next",
            index: Some(0),
            ..
        }
    ));
}

/// A membership that returns NaN (a user's, not the crate's) is caught too.
#[test]
fn a_nan_membership_is_refused() {
    #[derive(Debug, Clone, Copy, PartialEq)]
    struct Broken;
    impl Membership<f64> for Broken {
        fn positive(&self, _: f64) -> f64 {
            f64::NAN
        }
    }
    for mode in [Mode::Off, Mode::Fixed, Mode::Adaptive(estimator())] {
        let mut c = Controller::builder(F, PB)
            .membership(Broken)
            .mode(mode)
            .build()
            .unwrap();
        let before = c;
        let e = c.step(&measurement(), 1e-3).unwrap_err();
        assert_eq!(c, before);
        // With compensation the NaN reaches v first; without, only the basis shows it.
        let want = if matches!(mode, Mode::Off) {
            "basis"
        } else {
            "v"
        };
        assert!(
            matches!(e, Error::Overflow { signal, .. } if signal == want),
            "{e:?}"
        );
    }
}

#[test]
fn set_dhat_refuses_non_finite_estimates() {
    for (mode, mut c) in controllers() {
        for bad in BAD {
            for i in 0..2 {
                let mut d = [0.3, 0.4];
                d[i] = bad;
                let before = c;
                let e = c.set_dhat(d).unwrap_err();
                assert_eq!(c, before, "{mode}");
                assert!(matches!(e, Error::InvalidParameter { field: "dhat", .. }));
            }
        }
        c.set_dhat([0.3, 0.4]).unwrap();
        assert_eq!(c.dhat(), [0.3, 0.4]);
    }
}

#[test]
fn estimator_update_names_each_bad_input() {
    let est = estimator().with_bounds([0.5, 0.5]).unwrap();
    let good = ([0.1, 0.2], [1.0, 0.0], -0.3, 0.4, 0.2333, 1e-3);
    let ok = est
        .update(good.0, good.1, good.2, good.3, good.4, good.5)
        .unwrap();
    assert!(ok.iter().all(|d| d.is_finite()) && ok != good.0);
    for bad in BAD {
        let mut cases = Vec::new();
        for i in 0..2 {
            let mut a = good;
            a.0[i] = bad;
            cases.push((a, "dhat", Some(i)));
            let mut a = good;
            a.1[i] = bad;
            cases.push((a, "basis", Some(i)));
        }
        let mut a = good;
        a.2 = bad;
        cases.push((a, "sigma", None));
        let mut a = good;
        a.3 = bad;
        cases.push((a, "ztilde_norm", None));
        let mut a = good;
        a.4 = bad;
        cases.push((a, "alpha", None));
        for ((d, x, s, n, al, ts), name, want) in cases {
            let e = est.update(d, x, s, n, al, ts).unwrap_err();
            assert!(
                matches!(e, Error::NonFinite { signal, index, .. } if signal == name && index == want),
                "{name} = {bad}: {e:?}"
            );
        }
    }
    for ts in [f64::NAN, f64::INFINITY, 0.0, -1e-3] {
        let (d, x, s, n, al, _) = good;
        let e = est.update(d, x, s, n, al, ts).unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { field: "ts", .. }),
            "{e:?}"
        );
    }
}

#[test]
fn reference_model_checked_step() {
    let model = ReferenceModel::new(F).unwrap();
    let zm = [0.1, -0.2, 0.3];
    let r_d = |t: f64| 125.0 * (2.0 * t).sin();
    assert_eq!(
        model.try_rk4_step(&zm, 0.5, 1e-3, r_d),
        Ok(model.rk4_step(&zm, 0.5, 1e-3, r_d))
    );
    for bad in BAD {
        for i in 0..3 {
            let mut z = zm;
            z[i] = bad;
            let e = model.try_rk4_step(&z, 0.5, 1e-3, r_d).unwrap_err();
            assert!(
                matches!(e, Error::NonFinite { signal: "zm", index: Some(j), .. } if j == i),
                "{e:?}"
            );
        }
        let e = model.try_rk4_step(&zm, bad, 1e-3, |_| 1.0).unwrap_err();
        assert!(matches!(e, Error::NonFinite { signal: "t", .. }), "{e:?}");
        let e = model.try_rk4_step(&zm, 0.5, 1e-3, |_| bad).unwrap_err();
        assert!(
            matches!(e, Error::NonFinite { signal: "r_d", value, .. } if same_value(value, bad)),
            "{e:?}"
        );
        // only the last stage's sample is bad
        let e = model
            .try_rk4_step(&zm, 0.5, 1e-3, |t| if t > 0.5005 { bad } else { 1.0 })
            .unwrap_err();
        assert!(matches!(e, Error::NonFinite { signal: "r_d", .. }), "{e:?}");
    }
    for h in [f64::NAN, f64::INFINITY, 0.0, -1e-3] {
        let e = model.try_rk4_step(&zm, 0.5, h, r_d).unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { field: "h", .. }),
            "{e:?}"
        );
    }
    let e = model
        .try_rk4_step(&[1e307, 0.0, 0.0], 0.0, 1.0, |_| 0.0)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::Overflow {
                signal: "zm_next",
                ..
            }
        ),
        "{e:?}"
    );
}

// ---- properties over random finite and non-finite inputs ----

/// Mostly ordinary values, some huge ones (that may overflow), some NaN and infinities.
fn scalar() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![
        8 => -10.0f64..10.0,
        1 => prop::num::f64::NORMAL,
        1 => prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0]),
    ]
}

fn period() -> impl Strategy<Value = f64> {
    prop_oneof![
        16 => 1e-4f64..1e-2,
        1 => prop::num::f64::ANY,
        1 => prop::sample::select(vec![0.0, -0.0, -1e-3, f64::NAN, f64::INFINITY, 1e300]),
    ]
}

fn measurement_of<S: Strategy<Value = f64> + Clone>(
    x: S,
) -> impl Strategy<Value = Measurement<f64, 3>> {
    (
        [x.clone(), x.clone(), x.clone()],
        [x.clone(), x.clone(), x.clone()],
        x.clone(),
        x.clone(),
        x,
    )
        .prop_map(|(xi, zm, alpha, beta, r_d)| Measurement {
            xi,
            zm,
            alpha,
            beta,
            r_d,
        })
}

/// Half the measurements ordinary throughout (so that many steps succeed), half mixed.
fn measurements() -> impl Strategy<Value = Measurement<f64, 3>> {
    prop_oneof![measurement_of(-10.0f64..10.0), measurement_of(scalar())]
}

/// Both outcomes are exercised: the properties below are not vacuous.
#[test]
fn the_strategies_give_both_outcomes() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut ok, mut err) = (0, 0);
    for _ in 0..4000 {
        let (which, m, ts) = (0usize..4, measurements(), period())
            .new_tree(&mut runner)
            .unwrap()
            .current();
        let (_, mut c) = controllers().remove(which);
        match c.step(&m, ts) {
            Ok(_) => ok += 1,
            Err(_) => err += 1,
        }
    }
    assert!(ok > 1000 && err > 1000, "ok {ok}, err {err}");
}

/// The step computed from the equations of `Controller`'s documentation, independently of
/// the crate (same order of operations), for the crisp membership.
fn by_the_equations<T: Float>(
    f: &[T; 3],
    pb: &[T; 3],
    est: Option<(WidthEstimator<T>, T)>,
    dhat: [T; 2],
    m: &Measurement<T, 3>,
    compensate: bool,
) -> (T, T, [T; 2]) {
    let mut fx = T::zero();
    for i in 0..3 {
        fx = fx + f[i] * m.xi[i];
    }
    let r = -fx + m.r_d;
    let w = (r - m.beta) / m.alpha;
    let x = if w >= T::zero() {
        [T::one(), T::zero()]
    } else {
        [T::zero(), -T::one()]
    };
    let v = if compensate {
        w + (T::zero() + dhat[0] * x[0] + dhat[1] * x[1])
    } else {
        w
    };
    let Some((est, ts)) = est else {
        return (w, v, dhat);
    };
    let z: [T; 3] = core::array::from_fn(|i| m.xi[i] - m.zm[i]);
    let (mut sigma, mut zz) = (T::zero(), T::zero());
    for i in 0..3 {
        sigma = sigma + z[i] * pb[i];
        zz = zz + z[i] * z[i];
    }
    let (g, ke) = (est.gamma(), est.k_e());
    let mut next = [T::zero(); 2];
    for i in 0..2 {
        let rate = -m.alpha * g[i] * x[i] * sigma - g[i] * ke * zz.sqrt() * dhat[i];
        next[i] = dhat[i] + ts * rate;
        if let Some(max) = est.bounds() {
            next[i] = next[i].max(T::zero()).min(max[i]);
        }
    }
    (w, v, next)
}

fn all_finite<T: Float>(s: &Step<T>, dhat: [T; 2]) -> bool {
    [s.r, s.w, s.w_f, s.v, s.sigma, s.ztilde_norm]
        .iter()
        .chain(&s.basis)
        .chain(&s.dhat)
        .chain(&dhat)
        .all(|x| x.is_finite())
}

/// Either `Ok` with every output finite and equal, bit for bit, to the equations; or `Err`
/// with the controller bit-identical to before.
fn check<T: Float + core::fmt::Debug>(
    c: &mut Controller<T, 3, Crisp>,
    m: &Measurement<T, 3>,
    ts: T,
) -> Result<bool, TestCaseError> {
    let before = *c;
    match c.step(m, ts) {
        Ok(s) => {
            prop_assert!(all_finite(&s, c.dhat()), "{s:?} {:?}", c.dhat());
            let est = match before.mode() {
                Mode::Adaptive(e) => Some((*e, ts)),
                _ => None,
            };
            let compensate = !matches!(before.mode(), Mode::Off);
            let (w, v, next) = by_the_equations(
                before.gains(),
                before.pb(),
                est,
                before.dhat(),
                m,
                compensate,
            );
            prop_assert_eq!(
                s.w.to_f64().unwrap().to_bits(),
                w.to_f64().unwrap().to_bits()
            );
            prop_assert_eq!(
                s.v.to_f64().unwrap().to_bits(),
                v.to_f64().unwrap().to_bits()
            );
            for i in 0..2 {
                prop_assert_eq!(
                    c.dhat()[i].to_f64().unwrap().to_bits(),
                    next[i].to_f64().unwrap().to_bits()
                );
            }
            Ok(true)
        }
        Err(e) => {
            prop_assert_eq!(*c, before, "{}", e);
            Ok(false)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn step_is_ok_and_finite_or_refused_unchanged(
        which in 0usize..4,
        m in measurements(),
        ts in period(),
    ) {
        let (_, mut c) = controllers().remove(which);
        check(&mut c, &m, ts)?;
    }

    /// Sequences: errors in between never corrupt the steps that follow.
    #[test]
    fn sequences_stay_finite(
        which in 0usize..4,
        steps in prop::collection::vec((measurements(), period()), 1..30),
    ) {
        let (_, mut c) = controllers().remove(which);
        for (m, ts) in &steps {
            check(&mut c, m, *ts)?;
        }
        prop_assert!(c.dhat().iter().all(|d| d.is_finite()));
    }

    /// The same in `f32`, where overflow starts at 3.4e38 (a firmware's scalar).
    #[test]
    fn f32_step_is_ok_and_finite_or_refused_unchanged(
        which in 0usize..4,
        m in measurements(),
        ts in period(),
    ) {
        let (_, c64) = controllers().remove(which);
        let mode = match c64.mode() {
            Mode::Off => Mode::Off,
            Mode::Fixed => Mode::Fixed,
            Mode::Adaptive(e) => {
                let e32 = WidthEstimator::new(e.gamma().map(|g| g as f32), e.k_e() as f32).unwrap();
                Mode::Adaptive(match e.bounds() {
                    Some(b) => e32.with_bounds(b.map(|b| b as f32)).unwrap(),
                    None => e32,
                })
            }
        };
        let mut c = Controller::<f32, 3>::builder(F.map(|v| v as f32), PB.map(|v| v as f32))
            .mode(mode)
            .dhat0([0.15, 0.1])
            .alpha_min(1e-9)
            .build()
            .unwrap();
        let m32 = Measurement {
            xi: m.xi.map(|v| v as f32),
            zm: m.zm.map(|v| v as f32),
            alpha: m.alpha as f32,
            beta: m.beta as f32,
            r_d: m.r_d as f32,
        };
        check(&mut c, &m32, ts as f32)?;
    }

    /// A smooth membership: Ok with finite outputs, or refused with the state unchanged.
    #[test]
    fn tanh_step_is_ok_and_finite_or_refused_unchanged(m in measurements(), ts in period()) {
        let mut c = Controller::builder(F, PB)
            .membership(Tanh::new(1e-3).unwrap())
            .mode(Mode::Adaptive(estimator()))
            .dhat0([0.15, 0.1])
            .build()
            .unwrap();
        let before = c;
        match c.step(&m, ts) {
            Ok(s) => prop_assert!(all_finite(&s, c.dhat())),
            Err(_) => prop_assert_eq!(c, before),
        }
    }
}
