//! The feedback-linearization engine (paper Section 2, eqs. (5)-(9)): [`Engine`], the
//! [`Linearization`] of relative degree `R` of any plant, computed from the plant itself. One
//! chain of Lie derivatives ([`crate::lie`]) gives the normal form `ξ = T(x) = [L_f^k h]_{k<R}`,
//! `β(x) = L_f^R h` and `α(x) = L_g L_f^{R−1} h`, evaluated over dual numbers or traced once
//! into one program in `f64` ([`Engine::compiled`]) that gives the same values bit for bit.

use crate::expr::Program;
use crate::lie::{fields_at, lie_f_and_g, normal_form_program, Output};
use crate::plant::{ControlAffine, Linearization, NormalForm};
use deadzone_core::MAX_RELATIVE_DEGREE;

/// The feedback-linearization engine: [`Linearization`] of relative degree `R` for any plant.
///
/// ```
/// use deadzone::normal_form::Engine;
/// use deadzone::plant::{ArmParams, FlexArm, Linearization};
/// let arm = FlexArm::new(ArmParams::paper(0.0)).unwrap();
/// let engine = Engine::<_, 4, 4>::new(arm);
/// let x = [0.3, -0.2, 0.1, 0.5];
/// let (auto, hand) = (engine.normal_form(&x), Linearization::<4, 4>::normal_form(&arm, &x));
/// assert!((auto.beta - hand.beta).abs() < 1e-12 * hand.beta.abs());
/// assert!((auto.alpha - 10.0 / 0.3).abs() < 1e-12);
/// ```
///
/// [`Engine::compiled`] instead traces the chain once into one program in `f64` (see
/// [`crate::expr`]) and evaluates that: the same values bit for bit, faster for a plant
/// whose own evaluation is interpreted (a text plant: its program run over every jet of
/// the chain becomes a few instructions in `f64`), slower for one written in Rust, whose
/// chain the compiler already reduced.
#[derive(Debug, Clone)]
pub struct Engine<P, const N: usize, const R: usize> {
    plant: P,
    /// The chain traced ([`normal_form_program`]): outputs `ξ`, `β`, `α`, then from
    /// [`fields_at`] `f(x)`, `g(x)`.
    program: Option<Program>,
}

impl<P: ControlAffine<N>, const N: usize, const R: usize> Engine<P, N, R> {
    /// The engine for `plant`, of relative degree `R` (check it with
    /// [`relative_degree`](crate::normal_form::relative_degree)).
    ///
    /// # Panics
    /// If `R` is 0, larger than `N` or than [`MAX_RELATIVE_DEGREE`].
    pub fn new(plant: P) -> Self {
        assert!(
            (1..=N.min(MAX_RELATIVE_DEGREE)).contains(&R),
            "relative degree {R} is not in 1..={}",
            N.min(MAX_RELATIVE_DEGREE)
        );
        Self {
            plant,
            program: None,
        }
    }

    /// The engine for `plant` with its chain compiled: traced once into one program in
    /// `f64` (run as native code where it can be made, as a text plant's own `f + g·u`),
    /// which [`Linearization::normal_form`] evaluates, giving the same values bit for
    /// bit as [`Engine::new`]'s; that also tells the plant the fields at the state
    /// ([`ControlAffine::fields_known`]). A plant whose evaluation branches on a value
    /// (`abs` of a dual number asks for its sign) cannot be traced: the engine then
    /// evaluates the chain over dual numbers, as [`Engine::new`]'s does
    /// ([`Engine::is_compiled`] tells).
    ///
    /// # Panics
    /// As [`Engine::new`].
    pub fn compiled(plant: P) -> Self {
        let mut engine = Self::new(plant);
        engine.program = normal_form_program(&engine.plant, R).map(|mut p| {
            p.make_native();
            p
        });
        engine
    }

    /// Whether [`Linearization::normal_form`] evaluates a compiled program.
    pub fn is_compiled(&self) -> bool {
        self.program.is_some()
    }

    /// Whether that program runs as native code (x86-64 unless `DEADZONE_JIT=off`; the same
    /// values as interpreted).
    pub fn is_native(&self) -> bool {
        self.program.as_ref().is_some_and(Program::is_native)
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }
}

impl<P: ControlAffine<N>, const N: usize, const R: usize> Linearization<N, R> for Engine<P, N, R> {
    /// `ξ = [L_f^k h]_{k<R}`, `β = L_f^R h` and `α = L_g L_f^{R−1} h`, from one chain of
    /// depth `R − 1` over a scalar that carries the directions `f` and `g` together
    /// ([`lie_f_and_g`]), or from that chain [compiled](Engine::compiled).
    #[inline]
    fn normal_form(&self, x: &[f64; N]) -> NormalForm<R> {
        if let Some(program) = &self.program {
            return compiled_normal_form(&self.plant, program, x);
        }
        let (phi, lf, lg) = lie_f_and_g(&self.plant, &Output(&self.plant), x, R);
        NormalForm {
            xi: core::array::from_fn(|i| phi[i]),
            alpha: lg[R - 1],
            beta: lf[R - 1],
        }
    }
}

/// The normal form from `program` ([`normal_form_program`] of `plant` at relative degree
/// `R`), telling the plant the fields it computed on the way.
#[inline]
fn compiled_normal_form<P: ControlAffine<N>, const N: usize, const R: usize>(
    plant: &P,
    program: &Program,
    x: &[f64; N],
) -> NormalForm<R> {
    // Room for the fields_at(R) + 2N <= R + 3 + 2N outputs in rows of N: R <= N
    // (Engine::new), so at most 6N. No more, as the rows are zeroed at every call.
    let mut rows = [[0.0; N]; 6];
    let out = rows.as_flattened_mut();
    program.eval_f64(x, out);
    let (f, g) = (fields_at(R), fields_at(R) + N);
    plant.fields_known(
        x,
        &core::array::from_fn(|i| out[f + i]),
        &core::array::from_fn(|i| out[g + i]),
    );
    NormalForm {
        xi: core::array::from_fn(|k| out[k]),
        beta: out[R],
        alpha: out[R + 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normal_form::degree::relative_degree_near;
    use crate::normal_form::tests_common::rel;
    use crate::plant::model::MAX_STATES;
    use crate::plant::{ArmParams, FlexArm, ModelPlant};
    use proptest::prelude::*;

    /// States to compare at: ordinary ones, large, negative zero and non-finite.
    fn states<const N: usize>() -> Vec<[f64; N]> {
        let mut rng = 0x2545_f491_4f6c_dd1d_u64;
        let mut states: Vec<[f64; N]> = (0..40)
            .map(|_| {
                core::array::from_fn(|_| {
                    rng ^= rng << 13;
                    rng ^= rng >> 7;
                    rng ^= rng << 17;
                    (rng >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 1.0
                })
            })
            .collect();
        states.push([-0.0; N]);
        states.push([1e6; N]);
        states.push(core::array::from_fn(
            |i| if i == 0 { f64::NAN } else { 0.5 },
        ));
        states.push(core::array::from_fn(|i| {
            if i == N - 1 {
                f64::INFINITY
            } else {
                0.5
            }
        }));
        states
    }

    /// The compiled engine's normal form at `states`, against the engine's over dual
    /// numbers, bit for bit; and the fields it tells the plant (RK4's first stage reads
    /// them) are the plant's own.
    fn same_as_the_engine<const N: usize, const R: usize>(
        name: &str,
        m: &ModelPlant,
        states: &[[f64; N]],
    ) {
        use crate::plant::Remembering;
        let bits = |a: &[f64]| crate::expr::tests::same_bits(a);
        let memory = Remembering::<N>::new(m);
        let compiled = Engine::<_, N, R>::compiled(&memory);
        assert!(compiled.is_compiled(), "{name}: R = {R} not compiled");
        // Native code is made for every program of these plants where it can be (a silent
        // fallback to the interpreter would only show as lost speed).
        if deadzone_jit::SUPPORTED && crate::expr::native_enabled() {
            assert!(compiled.is_native(), "{name}: R = {R} not native");
            assert!(m.is_native(), "{name}: f + g·u not native");
        }
        let engine = Engine::<_, N, R>::new(m);
        for x in states {
            let (a, b) = (compiled.normal_form(x), engine.normal_form(x));
            let at = format!("{name}, R = {R}, x = {x:?}");
            assert_eq!(bits(&a.xi), bits(&b.xi), "{at}");
            assert_eq!(bits(&[a.beta, a.alpha]), bits(&[b.beta, b.alpha]), "{at}");
            assert!(memory.remembers(x), "{at}: fields not told");
            for u in [0.7, -3.0] {
                assert_eq!(
                    bits(&memory.dynamics(x, u)),
                    bits(&m.dynamics(x, u)),
                    "{at}"
                );
            }
        }
    }

    /// [`Engine::compiled`] equals [`Engine::new`] bit for bit for every example text plant
    /// and every relative degree up to its number of states, and for orders 5 and 6 (beyond
    /// the Taylor jets: the nested chain) on a plant whose `g` depends on the state.
    #[test]
    fn the_compiled_engine_is_the_engine_bit_for_bit() {
        use crate::plant::model::tests::{coupled, example_plants};
        fn all<const N: usize>(name: &str, m: &ModelPlant) {
            let s = states::<N>();
            same_as_the_engine::<N, 1>(name, m, &s);
            if N >= 2 {
                same_as_the_engine::<N, 2>(name, m, &s);
            }
            if N >= 3 {
                same_as_the_engine::<N, 3>(name, m, &s);
            }
            if N >= 4 {
                same_as_the_engine::<N, 4>(name, m, &s);
            }
        }
        for (name, m) in example_plants() {
            match m.n() {
                2 => all::<2>(name, &m),
                3 => all::<3>(name, &m),
                4 => all::<4>(name, &m),
                n => panic!("{name}: {n} states"),
            }
        }
        let ring = ModelPlant::new(&crate::plant::ModelSpec {
            f: (1..=6)
                .map(|i| format!("x{} - 0.1*sin(x{i})", i % 6 + 1))
                .collect(),
            g: vec![
                "0".to_string(),
                "0".into(),
                "0".into(),
                "0".into(),
                "0".into(),
                "1 / (2 + cos(x1))".into(),
            ]
            .into(),
            h: "x1".into(),
            ..crate::plant::model::tests::arm_spec(0.0)
        })
        .unwrap();
        same_as_the_engine::<6, 5>("ring", &ring, &states::<6>());
        same_as_the_engine::<6, 6>("ring", &ring, &states::<6>());
        same_as_the_engine::<2, 2>("coupled", &coupled(), &states::<2>());
    }

    /// A text plant carried in the array of [`MAX_STATES`] that runs and the analysis use
    /// ([`ControlAffine::n`]) is the plant in an array of its own size, bit for bit: its
    /// fields and state derivative (the rest of the array 0), the compiled and the dual
    /// engine's normal form at every relative degree up to `n`, and the relative degree.
    #[test]
    fn a_text_plant_in_the_longer_array_is_the_plant() {
        use crate::plant::model::tests::{coupled, example_plants};
        fn check<const N: usize, const R: usize>(name: &str, m: &ModelPlant) {
            let bits = |a: &[f64]| crate::expr::tests::same_bits(a);
            let exact = Engine::<_, N, R>::compiled(m);
            let long = Engine::<_, MAX_STATES, R>::compiled(m);
            let dual = Engine::<_, MAX_STATES, R>::new(m);
            for x in states::<N>() {
                let at = format!("{name}, R = {R}, x = {x:?}");
                let y = m.state(&x);
                assert!(y[N..].iter().all(|v| v.to_bits() == 0), "{at}");
                let ((f, g), (lf, lg)) = (m.fields(&x), m.fields(&y));
                assert_eq!(bits(&lf[..N]), bits(&f), "{at}");
                assert_eq!(bits(&lg[..N]), bits(&g), "{at}");
                let d = m.dynamics(&y, -2.5);
                assert_eq!(bits(&d[..N]), bits(&m.dynamics(&x, -2.5)), "{at}");
                assert!(
                    lf[N..].iter().chain(&lg[N..]).all(|v| v.to_bits() == 0),
                    "{at}"
                );
                assert!(d[N..].iter().all(|v| v.to_bits() == 0), "{at}");
                let a = exact.normal_form(&x);
                for b in [long.normal_form(&y), dual.normal_form(&y)] {
                    assert_eq!(bits(&a.xi), bits(&b.xi), "{at}");
                    assert_eq!(bits(&[a.beta, a.alpha]), bits(&[b.beta, b.alpha]), "{at}");
                }
            }
        }
        fn all<const N: usize>(name: &str, m: &ModelPlant) {
            check::<N, 1>(name, m);
            check::<N, 2>(name, m);
            if N >= 3 {
                check::<N, 3>(name, m);
            }
            if N >= 4 {
                check::<N, 4>(name, m);
            }
            let x = [0.3; N];
            assert_eq!(
                m.relative_degree_at(&x, Some(&[1.0; N]), 1e-9),
                relative_degree_near(m, &x, &[1.0; N], 1e-9),
                "{name}"
            );
        }
        for (name, m) in example_plants() {
            match m.n() {
                2 => all::<2>(name, &m),
                3 => all::<3>(name, &m),
                4 => all::<4>(name, &m),
                n => panic!("{name}: {n} states"),
            }
        }
        all::<2>("coupled", &coupled());
    }

    /// A plant written in Rust compiles too (its `f`, `g`, `h` are generic code over the
    /// scalar like a text plant's program), to the same bits: the arm in both cases.
    #[test]
    fn a_rust_plant_compiles_to_the_same_bits() {
        fn check<const R: usize>(b: f64) {
            let arm = FlexArm::new(ArmParams::paper(b)).unwrap();
            let compiled = Engine::<_, 4, R>::compiled(arm);
            assert!(compiled.is_compiled());
            let engine = Engine::<_, 4, R>::new(arm);
            let bits = |a: &[f64]| crate::expr::tests::same_bits(a);
            for x in states::<4>() {
                let (a, e) = (compiled.normal_form(&x), engine.normal_form(&x));
                assert_eq!(bits(&a.xi), bits(&e.xi), "b = {b}, x = {x:?}");
                assert_eq!(
                    bits(&[a.beta, a.alpha]),
                    bits(&[e.beta, e.alpha]),
                    "b = {b}, x = {x:?}"
                );
            }
        }
        check::<4>(0.0);
        check::<3>(0.07);
    }

    /// A plant whose evaluation branches on a value (`abs` of a dual number asks for its
    /// sign) is not compiled: the engine evaluates its chain over dual numbers.
    #[test]
    fn a_plant_with_abs_is_not_compiled() {
        let m = ModelPlant::new(&crate::plant::ModelSpec {
            f: vec!["x2".into(), "-sin(x1) - c*abs(x2)*x2".into()],
            g: vec!["0".to_string(), "1".into()].into(),
            h: "x1".into(),
            params: [("c".to_string(), 0.3)].into_iter().collect(),
            ..crate::plant::model::tests::arm_spec(0.0)
        })
        .unwrap();
        let e = Engine::<_, 2, 2>::compiled(&m);
        assert!(!e.is_compiled());
        // h = x1, rho = 2: xi = x, beta = f2(x) = -sin x1 - c |x2| x2, alpha = g2 = 1.
        let nf = e.normal_form(&[0.1, -0.2]);
        assert_eq!(nf.xi, [0.1, -0.2]);
        assert!((nf.beta - (-(0.1f64).sin() + 0.3 * 0.2 * 0.2)).abs() < 1e-15);
        assert_eq!(nf.alpha, 1.0);
    }

    /// The arm's normal form (relative degree 3) compiles to a short program: the three
    /// evaluations of its `f` over dual numbers of 3, 6 and 9 components become 18
    /// instructions in `f64`. Its outputs: `ξ`, `β`, `α`, a `0` that puts `f` at an even
    /// output (`fields_at`), `f`, `g`.
    #[test]
    fn the_arms_compiled_normal_form_is_short() {
        let m = ModelPlant::new(&crate::plant::model::tests::arm_spec(0.07)).unwrap();
        let e = Engine::<_, 4, 3>::compiled(&m);
        let p = e.program.as_ref().unwrap();
        assert_eq!((p.code.len(), p.outputs.len()), (18, 3 + 2 + 1 + 8));
        assert_eq!((fields_at(3), fields_at(2)), (6, 4));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(100))]

        /// The engine's T, α, β equal the hand-coded forms of docs/errata.md part B to 1e-12 (relative).
        #[test]
        fn engine_equals_hand_coded(x in prop::array::uniform4(-3.0f64..3.0)) {
            let a = FlexArm::new(ArmParams::paper(0.0)).unwrap();
            let (e, h) = (Engine::<_, 4, 4>::new(a).normal_form(&x), Linearization::<4, 4>::normal_form(&a, &x));
            for k in 0..4 { prop_assert!(rel(e.xi[k], h.xi[k]) < 1e-12 || (e.xi[k] - h.xi[k]).abs() < 1e-14); }
            prop_assert!(rel(e.alpha, h.alpha) < 1e-12);
            prop_assert!(rel(e.beta, h.beta) < 1e-12 || (e.beta - h.beta).abs() < 1e-12);
            let a = FlexArm::new(ArmParams::paper(0.07)).unwrap();
            let (e, h) = (Engine::<_, 4, 3>::new(a).normal_form(&x), Linearization::<4, 3>::normal_form(&a, &x));
            for k in 0..3 { prop_assert!(rel(e.xi[k], h.xi[k]) < 1e-12 || (e.xi[k] - h.xi[k]).abs() < 1e-14); }
            prop_assert!(rel(e.alpha, h.alpha) < 1e-12);
            prop_assert!(rel(e.beta, h.beta) < 1e-12 || (e.beta - h.beta).abs() < 1e-12);
        }
    }

    /// The paper's printed controllers (48) and (50) differ from the engine's
    /// `w = (r − β)/α`: a hand derivation with such an error is caught.
    #[test]
    fn printed_controllers_differ_from_the_engine() {
        use crate::plant::flex_arm::printed::{w_paper_48, w_paper_50};
        let x = [0.7, -0.4, 0.2, 0.9];
        let r = 3.0;
        let a = FlexArm::new(ArmParams::paper(0.0)).unwrap();
        let nf = Engine::<_, 4, 4>::new(a).normal_form(&x);
        let w = (r - nf.beta) / nf.alpha;
        assert!(rel(w_paper_48(&a)(&x, r), w) > 1e-2);
        let a = FlexArm::new(ArmParams::paper(0.07)).unwrap();
        let nf = Engine::<_, 4, 3>::new(a).normal_form(&x);
        let w = (r - nf.beta) / nf.alpha;
        assert!(rel(w_paper_50(&a)(&x, r), w) > 1e-2);
    }
}
