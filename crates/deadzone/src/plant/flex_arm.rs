//! The single-link flexible-joint arm of the paper, eq. (46), with the corrected normal
//! forms of docs/errata.md part B.
//!
//! State `x = [q₁, q̇₁, q₂, q̇₂]` (link angle rad, link rate rad/s, motor angle rad, motor
//! rate rad/s), input `u` (motor torque, N·m), output `y = q₁`:
//!
//! ```text
//! ẋ₁ = x₂
//! ẋ₂ = −(MgL/I) sin x₁ − (k_e/I)(x₁ − x₃) − (b/I)(x₂ − x₄)
//! ẋ₃ = x₄
//! ẋ₄ = (k_e/J)(x₁ − x₃) + (b/J)(x₂ − x₄) + u/J
//! ```
//!
//! With `b = 0` the relative degree is 4 (full linearization, case (a)); with `b > 0` it is
//! 3 with the zero dynamics `η = x₃` (case (b)).

use super::{ControlAffine, Linearization, NormalForm, PlantError, Scalar};

/// `sin x₁` computed once a control step instead of twice: the normal form at `x_k` and the
/// first RK4 stage of the dynamics at the same `x_k` both need it.
///
/// [`sin_cos`] keeps this thread's last argument (its bits) and its sine; [`sin`] returns the
/// kept sine when asked for the same bits and computes `x.sin()` otherwise. The sine of an
/// argument is a function of its bits, so the values are those of computing it every time
/// (`tests::kept_sine_is_the_sine`: `f64::sin_cos` gives the bits of `f64::sin`). The arm
/// itself stays a plain `Copy + Sync` value; what is kept is one argument a thread.
mod kept_sine {
    use std::cell::Cell;

    thread_local! {
        /// The bits of the last argument of [`sin_cos`] on this thread, and its sine (a NaN
        /// with the bits of `f64::NAN` at first: `f64::NAN.sin()` is NaN too).
        static LAST: Cell<(u64, f64)> = const { Cell::new((f64::NAN.to_bits(), f64::NAN)) };
    }

    /// `(sin x, cos x)`, keeping `x` and `sin x` for [`sin`].
    #[inline(always)]
    pub(super) fn sin_cos(x: f64) -> (f64, f64) {
        let (s, c) = x.sin_cos();
        LAST.set((x.to_bits(), s));
        (s, c)
    }

    /// `sin x`: the kept value if `x` has the bits of the last argument of [`sin_cos`].
    #[inline(always)]
    pub(super) fn sin(x: f64) -> f64 {
        let (bits, s) = LAST.get();
        if bits == x.to_bits() {
            s
        } else {
            x.sin()
        }
    }
}

/// Physical parameters of the arm (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmParams {
    /// Link mass `M` \[kg\].
    #[serde(rename = "M")]
    pub m: f64,
    /// Gravity `g` \[m/s²\].
    pub g: f64,
    /// Distance to the link's centre of mass `L` \[m\].
    #[serde(rename = "L")]
    pub l: f64,
    /// Link inertia `I` \[kg·m²\].
    #[serde(rename = "I")]
    pub i: f64,
    /// Motor inertia `J` \[kg·m²\].
    #[serde(rename = "J")]
    pub j: f64,
    /// Joint stiffness `k_e` \[N·m/rad\].
    pub ke: f64,
    /// Joint damping `b` \[N·m·s/rad\].
    pub b: f64,
}

impl Default for ArmParams {
    /// The paper's values with the damping of case (b), `b = 0.07`.
    fn default() -> Self {
        Self::paper(0.07)
    }
}

impl ArmParams {
    /// The paper's values (Section 5, docs/errata.md E9) with damping `b`.
    pub const fn paper(b: f64) -> Self {
        Self {
            m: 1.0,
            g: 9.8,
            l: 1.0,
            i: 1.5,
            j: 0.2,
            ke: 10.0,
            b,
        }
    }

    /// `MgL` \[N·m\].
    pub fn mgl(&self) -> f64 {
        self.m * self.g * self.l
    }
}

/// The flexible-joint arm (46).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlexArm {
    p: ArmParams,
    c: Coefficients,
}

/// The coefficients of (46), divided once in [`FlexArm::new`] (each is the same quotient the
/// printed formula divides, so the results are those of dividing on every call).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coefficients {
    /// `MgL/I`.
    mgl_i: f64,
    /// `k_e/I`.
    ke_i: f64,
    /// `b/I`.
    b_i: f64,
    /// `k_e/J`.
    ke_j: f64,
    /// `b/J`.
    b_j: f64,
    /// `1/J`.
    inv_j: f64,
    /// `k_e/(I J)`.
    ke_ij: f64,
    /// `b/(I J)`.
    b_ij: f64,
}

impl Coefficients {
    fn of(p: &ArmParams) -> Self {
        Self {
            mgl_i: p.mgl() / p.i,
            ke_i: p.ke / p.i,
            b_i: p.b / p.i,
            ke_j: p.ke / p.j,
            b_j: p.b / p.j,
            inv_j: 1.0 / p.j,
            ke_ij: p.ke / (p.i * p.j),
            b_ij: p.b / (p.i * p.j),
        }
    }
}

impl FlexArm {
    /// An arm with checked parameters: `M, L, I, J, k_e > 0`, `g, b ≥ 0`, all finite.
    pub fn new(p: ArmParams) -> Result<Self, PlantError> {
        let check = |field, value: f64, zero_ok: bool| {
            let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
            if ok {
                Ok(())
            } else {
                Err(PlantError::Parameter {
                    field,
                    reason: if zero_ok {
                        "must be finite and >= 0"
                    } else {
                        "must be finite and > 0"
                    },
                    value,
                })
            }
        };
        check("M", p.m, false)?;
        check("g", p.g, true)?;
        check("L", p.l, false)?;
        check("I", p.i, false)?;
        check("J", p.j, false)?;
        check("ke", p.ke, false)?;
        check("b", p.b, true)?;
        Ok(Self {
            p,
            c: Coefficients::of(&p),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ArmParams {
        &self.p
    }

    /// The relative degree: 4 without damping, 3 with.
    pub fn relative_degree(&self) -> usize {
        if self.p.b == 0.0 {
            4
        } else {
            3
        }
    }

    /// Case (a), `b = 0`: `x = T⁻¹(z)`, a global diffeomorphism with `det ∂T/∂x = (k_e/I)²`.
    pub fn inverse_undamped(&self, z: &[f64; 4]) -> [f64; 4] {
        let p = &self.p;
        [
            z[0],
            z[1],
            z[0] + (p.i * z[2] + p.mgl() * z[0].sin()) / p.ke,
            z[1] + (p.i * z[3] + p.mgl() * z[1] * z[0].cos()) / p.ke,
        ]
    }

    /// Case (b), `b > 0`: `x` from `ξ` and the zero-dynamics coordinate `η = x₃`
    /// (`det ∂(ξ, η)/∂x = −b/I`).
    pub fn inverse_damped(&self, xi: &[f64; 3], eta: f64) -> [f64; 4] {
        let p = &self.p;
        [
            xi[0],
            xi[1],
            eta,
            xi[1] + (p.i * xi[2] + p.mgl() * xi[0].sin() + p.ke * (xi[0] - eta)) / p.b,
        ]
    }

    /// The zero-dynamics coordinate of case (b), `η = x₃` (the motor angle).
    pub fn eta(&self, x: &[f64; 4]) -> f64 {
        x[2]
    }

    /// The internal dynamics of case (b), eq. (51):
    /// `η̇ = −(k_e/b) η + (I/b) ξ₃ + (MgL/b) sin ξ₁ + (k_e/b) ξ₁ + ξ₂` \[rad/s\].
    pub fn zero_dynamics(&self, xi: &[f64; 3], eta: f64) -> f64 {
        let p = &self.p;
        -(p.ke / p.b) * eta
            + (p.i / p.b) * xi[2]
            + (p.mgl() / p.b) * xi[0].sin()
            + (p.ke / p.b) * xi[0]
            + xi[1]
    }
}

impl ControlAffine<4> for FlexArm {
    #[inline(always)]
    fn f<D: Scalar>(&self, x: &[D; 4]) -> [D; 4] {
        let c = &self.c;
        let dq = x[0] - x[2];
        let dv = x[1] - x[3];
        [
            x[1],
            -x[0].sin() * c.mgl_i - dq * c.ke_i - dv * c.b_i,
            x[3],
            dq * c.ke_j + dv * c.b_j,
        ]
    }

    #[inline]
    fn g<D: Scalar>(&self, _x: &[D; 4]) -> [D; 4] {
        let z = D::from(0.0);
        [z, z, z, D::from(self.c.inv_j)]
    }

    #[inline]
    fn h<D: Scalar>(&self, x: &[D; 4]) -> D {
        x[0]
    }

    /// `f(x) + g(x) u` as [`f`](ControlAffine::f) and [`g`](ControlAffine::g) write it; the
    /// sine of `x₁` is the one the normal form at the same `x` computed, if it did (`kept_sine`).
    #[inline]
    fn dynamics(&self, x: &[f64; 4], u: f64) -> [f64; 4] {
        let c = &self.c;
        let dq = x[0] - x[2];
        let dv = x[1] - x[3];
        [
            x[1],
            -kept_sine::sin(x[0]) * c.mgl_i - dq * c.ke_i - dv * c.b_i,
            x[3],
            dq * c.ke_j + dv * c.b_j + u / self.p.j,
        ]
    }
}

/// The zero-dynamics coordinate of case (b), `η = x₃` (none in case (a)).
impl super::InternalCoordinates<4> for FlexArm {
    fn count(&self) -> usize {
        usize::from(self.p.b != 0.0)
    }

    fn eta<D: Scalar>(&self, x: &[D; 4], _j: usize) -> D {
        x[2]
    }
}

/// Case (a), `b = 0`, relative degree 4 (docs/errata.md part B, the corrected (47)-(48)):
///
/// ```text
/// T(x) = [x₁, x₂, −(MgL/I) sin x₁ − (k_e/I)(x₁ − x₃), −(MgL/I) x₂ cos x₁ − (k_e/I)(x₂ − x₄)]
/// α = k_e/(I J)
/// β = (MgL/I) sin x₁ (x₂² + (MgL/I) cos x₁ + k_e/I) + (k_e/I)(x₁ − x₃)(k_e/I + k_e/J + (MgL/I) cos x₁)
/// ```
///
/// Valid only for `b = 0`; [`FlexArm::relative_degree`] tells which map applies.
impl Linearization<4, 4> for FlexArm {
    #[inline]
    fn normal_form(&self, x: &[f64; 4]) -> NormalForm<4> {
        let p = &self.p;
        debug_assert!(p.b == 0.0, "the relative-degree-4 form needs b = 0");
        let a = self.c.mgl_i;
        let ki = self.c.ke_i;
        let (s, c) = kept_sine::sin_cos(x[0]);
        NormalForm {
            xi: [
                x[0],
                x[1],
                -a * s - ki * (x[0] - x[2]),
                -a * x[1] * c - ki * (x[1] - x[3]),
            ],
            alpha: self.c.ke_ij,
            beta: a * s * (x[1] * x[1] + a * c + ki)
                + ki * (x[0] - x[2]) * (ki + self.c.ke_j + a * c),
        }
    }
}

/// Case (b), `b > 0`, relative degree 3 (docs/errata.md part B, the corrected (49)-(50)):
///
/// ```text
/// ξ = [x₁, x₂, −(MgL/I) sin x₁ − (k_e/I)(x₁ − x₃) − (b/I)(x₂ − x₄)]
/// α = b/(I J)
/// β = −(MgL/I) x₂ cos x₁ + (b/I)(MgL/I) sin x₁ + (b/I)(k_e/I + k_e/J)(x₁ − x₃)
///     + ((b/I)(b/I + b/J) − k_e/I)(x₂ − x₄)
/// ```
impl Linearization<4, 3> for FlexArm {
    #[inline]
    fn normal_form(&self, x: &[f64; 4]) -> NormalForm<3> {
        let p = &self.p;
        debug_assert!(p.b > 0.0, "the relative-degree-3 form needs b > 0");
        let (a, ki, bi) = (self.c.mgl_i, self.c.ke_i, self.c.b_i);
        let (s, c) = kept_sine::sin_cos(x[0]);
        let dq = x[0] - x[2];
        let dv = x[1] - x[3];
        NormalForm {
            xi: [x[0], x[1], -a * s - ki * dq - bi * dv],
            alpha: self.c.b_ij,
            beta: -a * x[1] * c
                + bi * a * s
                + bi * (ki + self.c.ke_j) * dq
                + (bi * (bi + self.c.b_j) - ki) * dv,
        }
    }
}

/// The controllers as the paper prints them, (48) and (50), kept to show that the tests
/// catch their errors (docs/errata.md E1, E2). Never use them for control.
#[cfg(test)]
pub(crate) mod printed {
    use super::FlexArm;

    /// The paper's printed (48): the last term with + (docs/errata.md E1).
    pub(crate) fn w_paper_48(a: &FlexArm) -> impl Fn(&[f64; 4], f64) -> f64 + '_ {
        move |x, r| {
            let p = a.params();
            let (mi, ki, kj) = (p.mgl() / p.i, p.ke / p.i, p.ke / p.j);
            p.i * p.j / p.ke
                * (r - mi * x[0].sin() * (x[1] * x[1] + mi * x[0].cos() + ki)
                    + ki * (x[0] - x[2]) * (ki + kj + mi * x[0].cos()))
        }
    }

    /// The paper's printed (50): the (x₂ − x₄) term outside the factor IJ/b, and the
    /// −(b/I)(MgL/I) sin x₁ term missing (docs/errata.md E2).
    pub(crate) fn w_paper_50(a: &FlexArm) -> impl Fn(&[f64; 4], f64) -> f64 + '_ {
        move |x, r| {
            let p = a.params();
            let (mi, ki, kj, bi, bj) =
                (p.mgl() / p.i, p.ke / p.i, p.ke / p.j, p.b / p.i, p.b / p.j);
            p.i * p.j / p.b * (r + mi * x[1] * x[0].cos() - bi * (ki + kj) * (x[0] - x[2]))
                + (ki - bi * (bi + bj)) * (x[1] - x[3])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arm(b: f64) -> FlexArm {
        FlexArm::new(ArmParams::paper(b)).unwrap()
    }

    /// ẋ under u = w = (r − β)/α.
    fn xdot<const R: usize>(
        a: &FlexArm,
        x: &[f64; 4],
        r: f64,
        w: impl Fn(&[f64; 4], f64) -> f64,
    ) -> [f64; 4]
    where
        FlexArm: Linearization<4, R>,
    {
        a.dynamics(x, w(x, r))
    }

    /// Central difference of T along the closed-loop flow: d/dt T(x) ≈ (T(x + hẋ) − T(x − hẋ))/2h.
    fn dt_xi<const R: usize>(a: &FlexArm, x: &[f64; 4], xd: &[f64; 4]) -> [f64; R]
    where
        FlexArm: Linearization<4, R>,
    {
        let h = 1e-6;
        let xp: [f64; 4] = core::array::from_fn(|i| x[i] + h * xd[i]);
        let xm: [f64; 4] = core::array::from_fn(|i| x[i] - h * xd[i]);
        let (tp, tm) = (
            Linearization::<4, R>::normal_form(a, &xp).xi,
            Linearization::<4, R>::normal_form(a, &xm).xi,
        );
        core::array::from_fn(|i| (tp[i] - tm[i]) / (2.0 * h))
    }

    /// Relative error of d/dt T(x) against A T(x) + b r.
    fn chain_error<const R: usize>(
        a: &FlexArm,
        x: &[f64; 4],
        r: f64,
        w: impl Fn(&[f64; 4], f64) -> f64,
    ) -> f64
    where
        FlexArm: Linearization<4, R>,
    {
        let xd = xdot::<R>(a, x, r, &w);
        let d = dt_xi::<R>(a, x, &xd);
        let xi = Linearization::<4, R>::normal_form(a, x).xi;
        let mut expected = [0.0; R];
        expected[..R - 1].copy_from_slice(&xi[1..]);
        expected[R - 1] = r;
        let scale = 1.0 + expected.iter().map(|v| v.abs()).fold(0.0, f64::max);
        d.iter()
            .zip(expected.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale
    }

    fn w_engine<const R: usize>(a: &FlexArm) -> impl Fn(&[f64; 4], f64) -> f64 + '_
    where
        FlexArm: Linearization<4, R>,
    {
        move |x, r| {
            let nf = Linearization::<4, R>::normal_form(a, x);
            (r - nf.beta) / nf.alpha
        }
    }

    use printed::{w_paper_48, w_paper_50};

    fn state() -> impl Strategy<Value = [f64; 4]> {
        prop::array::uniform4(-2.0f64..2.0)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// Case (a): with u = w, d/dt T(x) = A T(x) + b r.
        #[test]
        fn undamped_chain(x in state(), r in -50.0f64..50.0) {
            let a = arm(0.0);
            prop_assert!(chain_error::<4>(&a, &x, r, w_engine::<4>(&a)) < 1e-7);
        }

        /// Case (b): with u = w, d/dt ξ = A ξ + b r.
        #[test]
        fn damped_chain(x in state(), r in -50.0f64..50.0) {
            let a = arm(0.07);
            prop_assert!(chain_error::<3>(&a, &x, r, w_engine::<3>(&a)) < 1e-7);
        }

        /// ξ, η of case (b) and z of case (a) invert exactly.
        #[test]
        fn inverses(x in state()) {
            let a = arm(0.0);
            let z = Linearization::<4, 4>::normal_form(&a, &x).xi;
            let back = a.inverse_undamped(&z);
            for i in 0..4 { prop_assert!((back[i] - x[i]).abs() < 1e-12); }
            let a = arm(0.07);
            let xi = Linearization::<4, 3>::normal_form(&a, &x).xi;
            let back = a.inverse_damped(&xi, a.eta(&x));
            for i in 0..4 { prop_assert!((back[i] - x[i]).abs() < 1e-9 * (1.0 + x[i].abs())); }
        }

        /// η̇ = ẋ₃ = x₄ equals the zero dynamics (51) written in (ξ, η).
        #[test]
        fn zero_dynamics_matches(x in state()) {
            let a = arm(0.07);
            let xi = Linearization::<4, 3>::normal_form(&a, &x).xi;
            let zd = a.zero_dynamics(&xi, a.eta(&x));
            prop_assert!((zd - x[3]).abs() < 1e-9 * (1.0 + x[3].abs()));
        }
    }

    /// The chain test catches the paper's sign error in (48) and bracket error in (50).
    #[test]
    fn printed_controllers_fail_the_chain_test() {
        let x = [0.7, -0.4, 0.2, 0.9];
        let a = arm(0.0);
        assert!(chain_error::<4>(&a, &x, 3.0, w_engine::<4>(&a)) < 1e-7);
        assert!(chain_error::<4>(&a, &x, 3.0, w_paper_48(&a)) > 1e-2);
        let a = arm(0.07);
        assert!(chain_error::<3>(&a, &x, 3.0, w_engine::<3>(&a)) < 1e-7);
        assert!(chain_error::<3>(&a, &x, 3.0, w_paper_50(&a)) > 1e-2);
    }

    /// What `kept_sine` relies on: `f64::sin_cos` (libm's `sincos`, once LLVM fuses the two
    /// calls) gives the bits of `f64::sin`, over the arm's range, tiny arguments (the runs
    /// start at `x₁ = 0`), both zeros and large ones; and the kept sine is returned only for
    /// the same bits.
    #[test]
    fn kept_sine_is_the_sine() {
        use std::hint::black_box;
        let mut args = vec![0.0, -0.0, 1e-300, -5e-324, 3.0, -1e6, 1e22, f64::MAX];
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            // uniform in [-4, 4], and log-uniform magnitudes from 2^-60 to 2^4
            let unit = (seed >> 11) as f64 / (1u64 << 53) as f64;
            args.push(8.0 * unit - 4.0);
            let mag = (2f64).powf(-60.0 + 64.0 * unit);
            args.push(if seed & 1 == 0 { mag } else { -mag });
        }
        for x in args {
            let (s, _) = kept_sine::sin_cos(black_box(x));
            assert_eq!(s.to_bits(), black_box(x).sin().to_bits(), "sin {x:e}");
            assert_eq!(kept_sine::sin(black_box(x)).to_bits(), s.to_bits());
        }
        // Another argument is computed, not taken from the memory: also -0 after +0.
        kept_sine::sin_cos(0.0);
        assert_eq!(kept_sine::sin(-0.0).to_bits(), (-0.0f64).to_bits());
        kept_sine::sin_cos(0.5);
        assert_eq!(kept_sine::sin(0.25), 0.25f64.sin());
    }

    #[test]
    fn alpha_constants() {
        let nf = Linearization::<4, 4>::normal_form(&arm(0.0), &[0.3, 0.1, -0.2, 0.4]);
        assert!((nf.alpha - 10.0 / 0.3).abs() < 1e-12);
        let nf = Linearization::<4, 3>::normal_form(&arm(0.07), &[0.3, 0.1, -0.2, 0.4]);
        assert!((nf.alpha - 0.07 / 0.3).abs() < 1e-14);
    }

    #[test]
    fn generic_f_g_equal_fast_dynamics() {
        for b in [0.0, 0.07] {
            let a = arm(b);
            let x = [0.3, -1.1, 0.5, 2.0];
            let f = a.f(&x);
            let g = a.g(&x);
            let fast = a.dynamics(&x, 0.7);
            for i in 0..4 {
                assert!((f[i] + g[i] * 0.7 - fast[i]).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        let mut p = ArmParams::paper(0.0);
        p.i = -1.5;
        assert!(matches!(
            FlexArm::new(p),
            Err(PlantError::Parameter { field: "I", .. })
        ));
        let mut p = ArmParams::paper(0.0);
        p.b = f64::NAN;
        assert!(FlexArm::new(p).is_err());
        assert_eq!(arm(0.0).relative_degree(), 4);
        assert_eq!(arm(0.07).relative_degree(), 3);
    }
}
