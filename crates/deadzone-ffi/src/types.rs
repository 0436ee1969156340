//! The scalars and the plain data of the interface: parameters, measurements, steps.

use deadzone_core::Step;

use crate::status::DzMode;
use crate::DZ_MAX_RHO;

/// The tag that marks a handle filled by `dz_*_init` ("DZCTL" and the scalar's width).
const TAG_F32: u64 = 0x445A_4354_4C00_0020;
const TAG_F64: u64 = 0x445A_4354_4C00_0040;

/// The first `rho` entries of `a` (the vector of a controller of degree `rho`); the empty
/// slice, which the core refuses, for a `rho` beyond the array.
pub(crate) fn first<T>(a: &[T; DZ_MAX_RHO], rho: usize) -> &[T] {
    a.get(..rho).unwrap_or(&[])
}

/// The scalars of the interface: `f32` (tag "DZCTL" 0x20) and `f64` (0x40).
pub trait Scalar: deadzone_core::num_traits::Float + core::fmt::Debug + 'static {
    /// The tag of an initialized handle of this scalar.
    const TAG: u64;
}
impl Scalar for f32 {
    const TAG: u64 = TAG_F32;
}
impl Scalar for f64 {
    const TAG: u64 = TAG_F64;
}

/// The parameters of a controller (see `deadzone_core::ControllerBuilder`); in C
/// `DzConfigF32` / `DzConfigF64`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DzConfig<T> {
    /// The relative degree `ρ` (the length of `ξ`), 1 to `DZ_MAX_RHO`.
    pub rho: u32,
    /// Tracking gains `F` (ascending coefficients of the closed-loop polynomial,
    /// `r = −Fξ + r_d`, eq. (31)); the first `rho` entries are read.
    pub f: [T; DZ_MAX_RHO],
    /// `Pb`, the last column of the Lyapunov matrix `P` (`σ = z̃ᵀPb`).
    pub pb: [T; DZ_MAX_RHO],
    /// The compensation mode.
    pub mode: DzMode,
    /// Adaptation gains `Γ = diag(γ₊, γ₋)` of law (34)/E6 (adaptive mode).
    pub gamma: [T; 2],
    /// The e-modification leakage `k_e` (adaptive mode), `≥ 0`.
    pub k_e: T,
    /// Non-zero: project `d̂` onto `[0, d_max]` after each update (adaptive mode).
    pub use_bounds: u32,
    /// The upper bounds of `d̂` when `use_bounds` is non-zero.
    pub d_max: [T; 2],
    /// Initial width estimates `d̂(0) = [d̂₊, d̂₋]` (actuator command's unit).
    pub dhat0: [T; 2],
    /// The smallest admissible `|α|`; below it a step is `DZ_STATUS_SINGULAR_ALPHA`.
    pub alpha_min: T,
}

/// What the controller reads at a control instant `t_k`; in C `DzMeasurementF32` / `…F64`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DzMeasurement<T> {
    /// Normal-form coordinates `ξ = T(x) = [h, L_f h, …, L_f^{ρ−1} h]` (first `ρ`).
    pub xi: [T; DZ_MAX_RHO],
    /// The reference-model state `z_m` (first `ρ`).
    pub zm: [T; DZ_MAX_RHO],
    /// `α(x) = L_g L_f^{ρ−1} h(x)`.
    pub alpha: T,
    /// `β(x) = L_f^ρ h(x)`.
    pub beta: T,
    /// The reference input `r_d(t_k)`.
    pub r_d: T,
}

/// What one step computed (`deadzone_core::Step`); in C `DzStepF32` / `DzStepF64`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DzStep<T> {
    /// `r = −Fξ + r_d`, eq. (31).
    pub r: T,
    /// `w = (r − β)/α`, eq. (27).
    pub w: T,
    /// `X(w)`, eq. (19).
    pub basis: [T; 2],
    /// `w_F = d̂ᵀX(w)`.
    pub w_f: T,
    /// The actuator command `v = w + w_F`, eq. (21).
    pub v: T,
    /// `σ = z̃ᵀPb`.
    pub sigma: T,
    /// `‖z̃‖`.
    pub ztilde_norm: T,
    /// The `d̂` used in this step (before its update).
    pub dhat: [T; 2],
}

impl<T> From<Step<T>> for DzStep<T> {
    fn from(s: Step<T>) -> Self {
        DzStep {
            r: s.r,
            w: s.w,
            basis: s.basis,
            w_f: s.w_f,
            v: s.v,
            sigma: s.sigma,
            ztilde_norm: s.ztilde_norm,
            dhat: s.dhat,
        }
    }
}

/// `f32` parameters.
pub type DzConfigF32 = DzConfig<f32>;
/// `f64` parameters.
pub type DzConfigF64 = DzConfig<f64>;
/// An `f32` measurement.
pub type DzMeasurementF32 = DzMeasurement<f32>;
/// An `f64` measurement.
pub type DzMeasurementF64 = DzMeasurement<f64>;
/// An `f32` step.
pub type DzStepF32 = DzStep<f32>;
/// An `f64` step.
pub type DzStepF64 = DzStep<f64>;
