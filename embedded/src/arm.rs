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

/// The motor's inertia `J` \[kg m²\] (case `flex`): `g = [0, 0, 0, 1/J]`.
const J: f32 = 0.2;

/// `ẋ = f(x) + g u` of the arm without damping, as `deadzone::plant::FlexArm::dynamics`
/// writes it (`u` \[N m\], `x` \[rad, rad/s, rad, rad/s\]):
///
/// ```text
/// ẋ₁ = x₂,   ẋ₂ = −a sin x₁ − kᵢ(x₁ − x₃),   ẋ₃ = x₄,   ẋ₄ = k_J (x₁ − x₃) + u/J
/// a = MgL/I, kᵢ = k_e/I, k_J = k_e/J
/// ```
#[inline]
pub fn dynamics(x: &[f32; 4], u: f32) -> [f32; 4] {
    let dq = x[0] - x[2];
    [
        x[1],
        -libm::sinf(x[0]) * MGL_I - dq * KE_I,
        x[3],
        dq * KE_J + u / J,
    ]
}

/// `A = ∂(f + g u)/∂x` of [`dynamics`] at `x` (`g` is constant, so `u` does not enter):
///
/// ```text
///     [ 0                  1  0    0 ]
/// A = [ −a cos x₁ − kᵢ     0  kᵢ   0 ]
///     [ 0                  0  0    1 ]
///     [ k_J                0  −k_J 0 ]
/// ```
#[inline]
pub fn jacobian(x: &[f32; 4]) -> [[f32; 4]; 4] {
    [
        [0.0, 1.0, 0.0, 0.0],
        [-MGL_I * libm::cosf(x[0]) - KE_I, 0.0, KE_I, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [KE_J, 0.0, -KE_J, 0.0],
    ]
}

/// The states of the Kalman filter: `z = [x₁, x₂, x₃, x₄, δ]`.
pub const EKF_STATES: usize = 5;

/// The settings of [`Ekf`] (those of `[estimator] kind = "ekf"`, docs/sensing.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfSettings {
    /// The standard deviation of `x̂₀ = 0`, per state \[rad, rad/s, rad, rad/s\].
    pub p0_sd: [f32; 4],
    /// `σ_u`: white input noise, period to period \[N m\].
    pub input_sd: f32,
    /// `σ_δ`: the change of the input disturbance `δ` a period \[N m\].
    pub disturbance_sd: f32,
    /// `T_s` \[s\].
    pub ts: f32,
    /// RK4 steps a period (at least 1).
    pub substeps: u32,
}

/// The extended Kalman filter of docs/sensing.md (`kind = "ekf"`, `sensing::Ekf` on the
/// host) on the arm and its two encoders, in `f32`, with the numerics of
/// `deadzone_core::estimator::Kalman<f32, 5>`. The state is `z = [x; δ]`, `δ` \[N m\] the
/// input disturbance, a random walk; at each control instant `k`:
///
/// ```text
/// predict (k > 0)  x̂⁻ = RK4 of [`dynamics`] from x̂ over T_s (`substeps` steps), û + δ̂ held
///                  Φ = [ I + A T_s + (A T_s)²/2   T_s (I + A T_s/2) g ]   A = [`jacobian`](x̂)
///                      [ 0                        1                   ]
///                  Q = [ (T_s σ_u)² g gᵀ   0   ]      δ̂⁻ = δ̂
///                      [ 0                 σ_δ² ]
/// update           m₁ = q c₁, m₂ = q c₃ (the unwrapped counts), H₁ = e₁, H₂ = e₃,
///                  r = q²/12 (the quantization's variance), sequential, Joseph form
/// ```
///
/// `û` \[N m\] is the input the controller believes the plant received over the last period
/// ([`believed`]). It starts at `x̂₀ = 0`, `δ̂₀ = 0` with `P₀ = diag(p0_sd², σ_δ²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ekf {
    link: Encoder,
    motor: Encoder,
    kalman: deadzone_core::estimator::Kalman<f32, EKF_STATES>,
    q: [[f32; EKF_STATES]; EKF_STATES],
    r: f32,
    ts: f32,
    substeps: u32,
    started: bool,
}

impl Ekf {
    /// The filter; refused for a non-positive `T_s`, a non-finite setting or no substep.
    pub fn new(s: &EkfSettings) -> Result<Self, Error> {
        let checks = [
            ("ts", s.ts, s.ts > 0.0, "finite and > 0"),
            ("input_sd", s.input_sd, s.input_sd >= 0.0, "finite and >= 0"),
            (
                "disturbance_sd",
                s.disturbance_sd,
                s.disturbance_sd >= 0.0,
                "finite and >= 0",
            ),
            (
                "p0_sd",
                s.p0_sd[0],
                s.p0_sd.iter().all(|v| v.is_finite()),
                "finite",
            ),
            ("substeps", s.substeps as f32, s.substeps > 0, "at least 1"),
        ];
        for (field, value, ok, expected) in checks {
            if !(ok && value.is_finite()) {
                return Err(Error::InvalidParameter {
                    field,
                    expected,
                    value: f64::from(value),
                });
            }
        }
        let dvar = s.disturbance_sd * s.disturbance_sd;
        let mut p0 = [[0.0; EKF_STATES]; EKF_STATES];
        for (i, sd) in s.p0_sd.iter().enumerate() {
            p0[i][i] = sd * sd;
        }
        p0[4][4] = dvar;
        // Q: g = [0, 0, 0, 1/J], so (T σ_u)² g gᵀ has its one entry at (4, 4).
        let mut q = [[0.0; EKF_STATES]; EKF_STATES];
        q[3][3] = s.ts * s.ts * (s.input_sd * s.input_sd) * ((1.0 / J) * (1.0 / J));
        q[4][4] = dvar;
        Ok(Self {
            link: Encoder::default(),
            motor: Encoder::default(),
            kalman: deadzone_core::estimator::Kalman::new([0.0; EKF_STATES], p0)?,
            q,
            r: QUANTUM * QUANTUM / 12.0,
            ts: s.ts,
            substeps: s.substeps,
            started: false,
        })
    }

    /// `x̂ = [q₁, q̇₁, q₂, q̇₂]` \[rad, rad/s\] after the registers read `link`, `motor`, with
    /// `believed` \[N m\] the input believed applied since the last reading (unused the first
    /// time). The counts advance even when the filter refuses (a non-finite `believed`, an
    /// overflow); the filter is then left as it was.
    #[inline(never)]
    pub fn estimate(&mut self, link: u16, motor: u16, believed: f32) -> Result<[f32; 4], Error> {
        let m = [
            QUANTUM * self.link.read(link) as f32,
            QUANTUM * self.motor.read(motor) as f32,
        ];
        if self.started {
            let (next, phi) = self.transition(believed + self.disturbance());
            self.kalman.try_predict(next, &phi, &self.q)?;
        }
        self.started = true;
        let z = self.kalman.state();
        let residual = [m[0] - z[0], m[1] - z[2]];
        let h = [[1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0]];
        self.kalman.update(&residual, &h, &[self.r; 2])?;
        Ok(self.state())
    }

    /// The estimate `x̂` \[rad, rad/s, rad, rad/s\].
    pub fn state(&self) -> [f32; 4] {
        let z = self.kalman.state();
        [z[0], z[1], z[2], z[3]]
    }

    /// The input disturbance estimate `δ̂` \[N m\].
    pub fn disturbance(&self) -> f32 {
        self.kalman.state()[4]
    }

    /// The model's step from `x̂` with `u` \[N m\] held and `δ̂` kept, and `Φ` (see [`Ekf`]).
    fn transition(&self, u: f32) -> ([f32; EKF_STATES], [[f32; EKF_STATES]; EKF_STATES]) {
        let (next, phi) = transition(&self.state(), u, self.ts, self.substeps);
        let z = [next[0], next[1], next[2], next[3], self.disturbance()];
        (z, phi)
    }
}

/// The arm's step over `T_s` = `ts` \[s\] from `x` with `u` \[N m\] held (RK4 of
/// [`dynamics`], `substeps` steps), and the transition Jacobian of `z = [x; δ]` there,
///
/// ```text
/// Φ = [ I + A T_s + (A T_s)²/2   T_s (I + A T_s/2) g ]     A = jacobian(x), g = [0, 0, 0, 1/J]
///     [ 0                        1                   ]
/// ```
///
/// the second-order expansion of `∂(step)/∂[x; u]` that the host filter builds.
pub fn transition(
    x: &[f32; 4],
    u: f32,
    ts: f32,
    substeps: u32,
) -> ([f32; 4], [[f32; EKF_STATES]; EKF_STATES]) {
    let h = ts / substeps as f32;
    let mut next = *x;
    for j in 0..substeps {
        next = deadzone_core::rk4::rk4_step(|_, x| dynamics(x, u), j as f32 * h, &next, h);
    }
    let a = jacobian(x);
    let g = [0.0, 0.0, 0.0, 1.0 / J];
    let at = a.map(|row| row.map(|v| v * ts));
    let mut phi = [[0.0; EKF_STATES]; EKF_STATES];
    for i in 0..4 {
        let mut ag = 0.0;
        for j in 0..4 {
            let mut sq = 0.0;
            for (ail, row) in at[i].iter().zip(&at) {
                sq += ail * row[j];
            }
            phi[i][j] = f32::from(u8::from(i == j)) + at[i][j] + 0.5 * sq;
            ag += at[i][j] * g[j];
        }
        phi[i][4] = ts * (g[i] + 0.5 * ag);
    }
    phi[4][4] = 1.0;
    (next, phi)
}

/// The input \[N m\] the controller believes the plant received from the applied command
/// `applied` \[N m\]: the deadzone of its width estimates `d̂` (each at least 0) applied to it,
/// `N(v) = v − d̂₊` above `d̂₊`, `v + d̂₋` below `−d̂₋`, 0 between; 0 for widths the core
/// refuses (NaN).
pub fn believed(applied: f32, dhat: [f32; 2]) -> f32 {
    deadzone_core::Deadzone::new(dhat[0].max(0.0), dhat[1].max(0.0))
        .map(|d| d.apply(applied))
        .unwrap_or(0.0)
}

/// The arm's state estimator, chosen in the firmware: the difference filter of the counts
/// ([`Encoders`], a few dozen instructions) or the Kalman filter on the model ([`Ekf`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimator {
    /// `kind = "difference"`.
    Difference(Encoders),
    /// `kind = "ekf"`.
    Kalman(Ekf),
}

impl Estimator {
    /// `x̂` from the two registers and the input believed applied over the last period (the
    /// difference filter does not use it).
    #[inline]
    pub fn estimate(&mut self, link: u16, motor: u16, believed: f32) -> Result<[f32; 4], Error> {
        match self {
            Self::Difference(e) => Ok(e.estimate(link, motor)),
            Self::Kalman(e) => e.estimate(link, motor, believed),
        }
    }
}
