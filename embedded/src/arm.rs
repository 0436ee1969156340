//! The flexible-joint arm as the firmware sees it: two 16-bit encoder counters (link `x1`,
//! motor `x3`), the difference estimator of `deadzone-core` for the velocities, and the arm's
//! closed forms `ξ = T(x̂)`, `α`, `β` (case `flex`, `b = 0`), all in `f32`.
//!
//! One file, compiled into the firmware example (`src/main.rs`), the QEMU replay of encoder
//! counts (`src/bin/replay_counts.rs`) and the host's `f32` reference that judges the replay
//! (`crates/deadzone-ffi/tests/common/counts.rs`): the target and the host run the same code.
//! `sin` and `cos` are `libm`'s `sinf`/`cosf` (the same Rust code on every target; the
//! platform's `sinf` may differ from it in the last bit), the rest is `+ − × ÷`.
//!
//! BOARD: for your plant, replace [`measure`] with its forms and [`Encoders`] with its
//! sensors (docs/firmware.md).

use deadzone_core::estimator::Difference;
use deadzone_core::Error;

/// Counts of an encoder in one revolution (16 bits).
pub const COUNTS_PER_REV: u32 = 65_536;
/// The quantum `q = 2π / 65 536` \[rad\] of one count (exact in `f32`: a power of 2 divides).
pub const QUANTUM: f32 = core::f32::consts::TAU / COUNTS_PER_REV as f32;

/// A hardware encoder counter of 16 bits (the register wraps every revolution) unwrapped into
/// a count of whole quanta since reset, `c_k = c_{k−1} + ((r_k − r_{k−1}) mod 2¹⁶ as i16)`,
/// exact while the shaft turns less than half a revolution a period (32 768 counts a
/// millisecond: 3 141 rad/s at 1 kHz). The counter and the count are 0 at reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Encoder {
    register: u16,
    count: i32,
}

impl Encoder {
    /// The count `c_k` after the register reads `r_k`.
    #[inline]
    pub fn read(&mut self, register: u16) -> i32 {
        let delta = register.wrapping_sub(self.register) as i16;
        self.register = register;
        self.count = self.count.wrapping_add(i32::from(delta));
        self.count
    }
}

/// The state estimate of the arm from its two encoders: the angles as counted,
/// `x̂₁ = q c₁`, `x̂₃ = q c₃`, and the velocities by the filtered backward difference of the
/// counts (docs/sensing.md, `kind = "difference"`),
///
/// ```text
/// ċ_k = a ċ_{k−1} + (1 − a)(c_k − c_{k−1})/T_s,   a = exp(−ω_f T_s),   x̂₂ = q ċ₁,  x̂₄ = q ċ₃
/// ```
///
/// the map of `deadzone_core::estimator::Difference` on angles, computed on counts: `c_k` is
/// exact in `f32` (to 2²⁴ counts, 256 revolutions) and so is `c_k − c_{k−1}`, where a
/// difference of angles in `f32` would lose a thousandth of a count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoders {
    link: Encoder,
    motor: Encoder,
    link_rate: Difference<f32>,
    motor_rate: Difference<f32>,
}

impl Encoders {
    /// The estimator at the filter bandwidth `ω_f` \[rad/s\] and the period `T_s` \[s\].
    pub fn new(omega_f: f32, ts: f32) -> Result<Self, Error> {
        Ok(Self {
            link: Encoder::default(),
            motor: Encoder::default(),
            link_rate: Difference::new(omega_f, ts)?,
            motor_rate: Difference::new(omega_f, ts)?,
        })
    }

    /// `x̂ = [q₁, q̇₁, q₂, q̇₂]` \[rad, rad/s\] after the registers read `link`, `motor`.
    #[inline]
    pub fn estimate(&mut self, link: u16, motor: u16) -> [f32; 4] {
        let c1 = self.link.read(link) as f32;
        let c3 = self.motor.read(motor) as f32;
        let v1 = self.link_rate.update(c1);
        let v3 = self.motor_rate.update(c3);
        [QUANTUM * c1, QUANTUM * v1, QUANTUM * c3, QUANTUM * v3]
    }
}

/// What the controller needs of the plant at one control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// `ξ = T(x) = [θ₁, θ̇₁, θ̈₁, θ⃛₁]` of the arm \[rad, rad/s, rad/s², rad/s³\].
    pub xi: [f32; 4],
    /// `α(x) = L_g L_f³ h` \[rad/s⁴ per N m\].
    pub alpha: f32,
    /// `β(x) = L_f⁴ h` \[rad/s⁴\].
    pub beta: f32,
}

/// The arm's parameters (docs/scenario.md, case `flex`, `b = 0`): `MgL/I`, `k_e/I`, `k_e/J`
/// \[1/s²\] and `α = k_e/(I J)` \[1/(kg m² s²)\].
const MGL_I: f32 = 1.0 * 9.8 * 1.0 / 1.5;
const KE_I: f32 = 10.0 / 1.5;
const KE_J: f32 = 10.0 / 0.2;
const KE_IJ: f32 = 10.0 / (1.5 * 0.2);

/// `ξ = T(x)`, `α(x)`, `β(x)` of the flexible-joint arm without damping (relative degree
/// 4), the closed forms of `deadzone::plant::FlexArm` (tested there against the automatic
/// Lie derivatives of the engine, and here against the host's `f64` forms):
///
/// ```text
/// ξ = [x₁, x₂, −a sin x₁ − kᵢ(x₁ − x₃), −a x₂ cos x₁ − kᵢ(x₂ − x₄)],  a = MgL/I, kᵢ = k_e/I
/// α = k_e/(I J)
/// β = a sin x₁ (x₂² + a cos x₁ + kᵢ) + kᵢ (x₁ − x₃)(kᵢ + k_e/J + a cos x₁)
/// ```
#[inline(never)]
pub fn measure(x: &[f32; 4]) -> Sample {
    let (s, c) = (libm::sinf(x[0]), libm::cosf(x[0]));
    Sample {
        xi: [
            x[0],
            x[1],
            -MGL_I * s - KE_I * (x[0] - x[2]),
            -MGL_I * x[1] * c - KE_I * (x[1] - x[3]),
        ],
        alpha: KE_IJ,
        beta: MGL_I * s * (x[1] * x[1] + MGL_I * c + KE_I)
            + KE_I * (x[0] - x[2]) * (KE_I + KE_J + MGL_I * c),
    }
}
