//! The controller of a square plant, `m` inputs and `m` outputs (docs/mimo.md): one step per
//! control period, composing the tracking law of every output, the decoupling law
//! `w = A(x)⁻¹ (r − b(x))`, one fuzzy precompensator per input and the tuning law of every
//! width estimate, whose coupling enters through `A(x)ᵀ`.

use num_traits::Float;

use crate::controller::{bounds, check_widths};
use crate::lu::Lu;
use crate::{Crisp, Error, FuzzyCompensator, Membership, Mode};

/// What the controller of a square plant reads at a control instant `t_k`. `L` bounds the
/// stacked chain length `Σρ_i`; entries beyond it are not read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquareMeasurement<T, const M: usize, const L: usize> {
    /// The stacked coordinates `ξ = (ξ_1, …, ξ_m)`, `ξ_i = (h_i, …, L_f^{ρ_i−1} h_i)`.
    pub xi: [T; L],
    /// The stacked reference-model states `z_m = (z_m,1, …, z_m,m)`.
    pub zm: [T; L],
    /// The decoupling matrix, `a[i][j] = L_gj L_f^{ρ_i−1} h_i(x)`.
    pub a: [[T; M]; M],
    /// `b_i(x) = L_f^{ρ_i} h_i(x)`.
    pub b: [T; M],
    /// The reference inputs `r_d,i(t_k)`.
    pub r_d: [T; M],
}

/// What one step of a [`SquareController`] computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquareStep<T, const M: usize> {
    /// `r_i = −F_i ξ_i + r_d,i`, per output.
    pub r: [T; M],
    /// `w = A(x)⁻¹ (r − b(x))`, per input.
    pub w: [T; M],
    /// `X(w_j)`, per input.
    pub basis: [[T; 2]; M],
    /// `w_F,j = d̂_jᵀ X(w_j)` (0 with [`Mode::Off`]), per input.
    pub w_f: [T; M],
    /// `v_j = w_j + w_F,j`, per input.
    pub v: [T; M],
    /// `s_i = z̃_iᵀ P_i e_i`, per output.
    pub s: [T; M],
    /// `σ = A(x)ᵀ s`, per input: what input `j`'s tuning law sees.
    pub sigma: [T; M],
    /// `‖z̃‖` of the stacked `z̃ = ξ − z_m`.
    pub ztilde_norm: T,
    /// The width estimates `d̂_j` used in this step (before the update), per input.
    pub dhat: [[T; 2]; M],
}

/// The adaptive fuzzy deadzone compensator of a square plant with `M` inputs and outputs and
/// a stacked chain of at most `L` coordinates, the relative degrees `ρ_i` given at run time:
///
/// ```text
/// r_i = −F_i ξ_i + r_d,i                         per output
/// w   = A(x)⁻¹ (r − b(x))                        LU with partial pivoting
/// v_j = w_j + d̂_jᵀ X(w_j)                        per input, the single-input compensator
/// s_i = z̃_iᵀ P_i e_i,   σ = A(x)ᵀ s
/// d̂_j ← d̂_j + T_s (−Γ_j X(w_j) σ_j − Γ_j k_e ‖z̃‖ d̂_j)
/// ```
///
/// Each input's law is a single-input [`WidthEstimator`](crate::WidthEstimator) (in
/// [`Mode::Adaptive`]) fed `σ_j`; for `M = 1` it is fed `α = A_11` and `s_1` instead, the
/// single-input order of the products, so that one input gives the bits of [`Controller`](crate::Controller).
///
/// ```
/// use deadzone_core::{Mode, SquareController, SquareMeasurement, WidthEstimator};
/// let est = WidthEstimator::new([1.0, 1.0], 0.0).unwrap();
/// // Two outputs of relative degree 1: ẏ = A u + b.
/// let mut c = SquareController::<f64, 2, 2>::builder([1, 1], [2.0, 2.0], [1.0, 1.0])
///     .modes([Mode::Adaptive(est); 2])
///     .build()
///     .unwrap();
/// let m = SquareMeasurement {
///     xi: [0.0, 0.0], zm: [0.0, 0.0], a: [[2.0, 0.0], [0.0, 4.0]], b: [0.0, 0.0],
///     r_d: [1.0, -1.0],
/// };
/// let s = c.step(&m, 1e-3).unwrap();
/// assert_eq!(s.w, [0.5, -0.25]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquareController<T, const M: usize, const L: usize, Mb = Crisp> {
    rho: [usize; M],
    f: [T; L],
    pb: [T; L],
    compensator: FuzzyCompensator<Mb>,
    modes: [Mode<T>; M],
    dhat: [[T; 2]; M],
    dhat0: [[T; 2]; M],
    pivot_min: T,
}

/// Builder of a [`SquareController`]; see [`SquareController::builder`].
#[derive(Debug, Clone, Copy)]
pub struct SquareBuilder<T, const M: usize, const L: usize, Mb> {
    rho: [usize; M],
    f: [T; L],
    pb: [T; L],
    membership: Mb,
    modes: [Mode<T>; M],
    dhat0: [[T; 2]; M],
    pivot_min: T,
}

impl<T: Float, const M: usize, const L: usize> SquareController<T, M, L, Crisp> {
    /// Starts a controller for the relative degrees `rho` (each `≥ 1`, `Σρ_i ≤ L`), the
    /// stacked gains `F = (F_1, …, F_m)` (each the ascending coefficients of output `i`'s
    /// closed-loop polynomial) and `Pb = (P_1 e_1, …, P_m e_m)` (the last column of each
    /// Lyapunov matrix). Defaults: crisp memberships, [`Mode::Off`] on every input,
    /// `d̂(0) = 0`, the pivot threshold `ε` of `T`.
    pub fn builder(rho: [usize; M], f: [T; L], pb: [T; L]) -> SquareBuilder<T, M, L, Crisp> {
        SquareBuilder {
            rho,
            f,
            pb,
            membership: Crisp,
            modes: [Mode::Off; M],
            dhat0: [[T::zero(); 2]; M],
            pivot_min: T::epsilon(),
        }
    }
}

impl<T: Float, const M: usize, const L: usize, Mb> SquareBuilder<T, M, L, Mb> {
    /// The membership functions of every precompensator.
    pub fn membership<M2: Membership<T>>(self, membership: M2) -> SquareBuilder<T, M, L, M2> {
        SquareBuilder {
            rho: self.rho,
            f: self.f,
            pb: self.pb,
            membership,
            modes: self.modes,
            dhat0: self.dhat0,
            pivot_min: self.pivot_min,
        }
    }

    /// The compensation mode of every input.
    pub fn modes(mut self, modes: [Mode<T>; M]) -> Self {
        self.modes = modes;
        self
    }

    /// The initial width estimates `d̂_j(0) = [d̂₊, d̂₋]` of every input.
    pub fn dhat0(mut self, dhat0: [[T; 2]; M]) -> Self {
        self.dhat0 = dhat0;
        self
    }

    /// The smallest admissible pivot `|U_kk|` of `A(x)`'s elimination; below it a step fails
    /// with [`Error::SingularDecoupling`] (for `M = 1`, the single-input `α_min`).
    pub fn pivot_min(mut self, pivot_min: T) -> Self {
        self.pivot_min = pivot_min;
        self
    }

    /// Checks the parameters and builds the controller.
    pub fn build(self) -> Result<SquareController<T, M, L, Mb>, Error> {
        let len: usize = self.rho.iter().sum();
        if let Some(&r) = self
            .rho
            .iter()
            .find(|r| **r == 0)
            .or((len > L).then_some(&len))
        {
            return Err(Error::InvalidParameter {
                field: "rho",
                expected: ">= 1 each, summing to at most L (the stacked chain length)",
                value: r as f64,
            });
        }
        for (field, v) in [("F", &self.f), ("Pb", &self.pb)] {
            if let Some(&x) = v[..len].iter().find(|x| !x.is_finite()) {
                return Err(Error::InvalidParameter {
                    field,
                    expected: "finite",
                    value: crate::to_f64(x),
                });
            }
        }
        if let Some(&f) = self.f[..len].iter().find(|f| **f <= T::zero()) {
            return Err(Error::InvalidParameter {
                field: "F",
                expected: "> 0 (every coefficient of a stable s^rho_i + ... + F_i[0])",
                value: crate::to_f64(f),
            });
        }
        for (d, mode) in self.dhat0.iter().zip(self.modes.iter()) {
            if let Some(&x) = d.iter().find(|x| !x.is_finite()) {
                return Err(Error::InvalidParameter {
                    field: "dhat0",
                    expected: "finite",
                    value: crate::to_f64(x),
                });
            }
            check_widths("dhat0", *d, bounds(mode))?;
        }
        Error::check_positive("pivot_min", self.pivot_min, true)?;
        Ok(SquareController {
            rho: self.rho,
            f: self.f,
            pb: self.pb,
            compensator: FuzzyCompensator::new(self.membership),
            modes: self.modes,
            dhat: self.dhat0,
            dhat0: self.dhat0,
            pivot_min: self.pivot_min,
        })
    }
}

/// `Σ_k a_k b_k` summed in ascending order from zero (as [`crate::dot`], on slices).
#[inline(always)]
fn dot<T: Float>(a: &[T], b: &[T]) -> T {
    let mut s = T::zero();
    for (x, y) in a.iter().zip(b) {
        s = s + *x * *y;
    }
    s
}

/// `acc + Σ (x − x)`: still `0` exactly when every `x` is finite (see `crate::all_finite`).
#[inline(always)]
#[allow(clippy::eq_op)]
fn finite_into<T: Float>(acc: T, xs: &[T]) -> T {
    xs.iter().fold(acc, |a, x| a + (*x - *x))
}

impl<T: Float, const M: usize, const L: usize, Mb: Membership<T>> SquareController<T, M, L, Mb> {
    /// One control step at `t_k` with period `ts` seconds: returns the step's signals and
    /// advances every adaptive input's `d̂_j` to `d̂_{j,k+1}`.
    ///
    /// On an error the controller is left exactly as it was. The error, in this order:
    /// [`Error::NonFinite`] for the first non-finite `xi[i]`, `zm[i]`, `a[i·M + j]`, `b[i]`,
    /// `r_d[i]`; [`Error::InvalidParameter`] (`"ts"`); [`Error::SingularDecoupling`] when a
    /// pivot of `A(x)` is below the threshold; [`Error::Overflow`] for `w`, `v`, `s`,
    /// `sigma`, `ztilde_norm` or `dhat_next` (the first input whose update is not finite).
    pub fn step(
        &mut self,
        m: &SquareMeasurement<T, M, L>,
        ts: T,
    ) -> Result<SquareStep<T, M>, Error> {
        let Ok(lu) = Lu::factor(&m.a, self.pivot_min) else {
            return Err(self.step_error(m, ts, None));
        };
        let s = self.outputs(m, &lu);
        let mut next = self.dhat;
        let mut acc = finite_into(T::zero(), &s.v);
        acc = finite_into(acc, &s.sigma);
        acc = finite_into(acc, &[s.ztilde_norm, ts]);
        for j in 0..M {
            acc = finite_into(acc, &s.basis[j]);
            if let Mode::Adaptive(est) = &self.modes[j] {
                // For one input, α = A_11 and s_1 in the single-input order (see the type).
                let (alpha, sigma) = if M == 1 {
                    (m.a[0][0], s.s[0])
                } else {
                    (T::one(), s.sigma[j])
                };
                next[j] = est.euler(s.dhat[j], s.basis[j], sigma, s.ztilde_norm, alpha, ts);
                acc = finite_into(acc, &next[j]);
            }
        }
        if !((acc == T::zero()) & (ts > T::zero())) {
            return Err(self.step_error(m, ts, Some(&next)));
        }
        for j in 0..M {
            if let Mode::Adaptive(est) = &self.modes[j] {
                self.dhat[j] = est.project(next[j]);
            }
        }
        Ok(s)
    }

    /// The outputs of a step, unchecked (no update of `d̂`).
    #[inline(always)]
    fn outputs(&self, m: &SquareMeasurement<T, M, L>, lu: &Lu<T, M>) -> SquareStep<T, M> {
        let mut r = [T::zero(); M];
        let mut c = [T::zero(); M];
        let mut s = [T::zero(); M];
        let mut ztilde = [T::zero(); L];
        let mut start = 0;
        for i in 0..M {
            let chain = start..start + self.rho[i];
            r[i] = -dot(&self.f[chain.clone()], &m.xi[chain.clone()]) + m.r_d[i];
            c[i] = r[i] - m.b[i];
            for k in chain.clone() {
                ztilde[k] = m.xi[k] - m.zm[k];
            }
            s[i] = dot(&ztilde[chain.clone()], &self.pb[chain]);
            start += self.rho[i];
        }
        let ztilde_norm = dot(&ztilde[..start], &ztilde[..start]).sqrt();
        let w = lu.solve(&c);
        let mut sigma = [T::zero(); M];
        for j in 0..M {
            for i in 0..M {
                sigma[j] = sigma[j] + m.a[i][j] * s[i];
            }
        }
        let mut basis = [[T::zero(); 2]; M];
        let mut w_f = [T::zero(); M];
        let mut v = w;
        for j in 0..M {
            match self.modes[j] {
                Mode::Off => basis[j] = self.compensator.membership().basis(w[j]),
                Mode::Fixed | Mode::Adaptive(_) => {
                    let p = self.compensator.compensate(w[j], &self.dhat[j]);
                    (basis[j], w_f[j], v[j]) = (p.basis, p.w_f, p.v);
                }
            }
        }
        SquareStep {
            r,
            w,
            basis,
            w_f,
            v,
            s,
            sigma,
            ztilde_norm,
            dhat: self.dhat,
        }
    }

    /// Why [`step`](Self::step) refused, in the order its documentation lists.
    #[cold]
    #[inline(never)]
    fn step_error(
        &self,
        m: &SquareMeasurement<T, M, L>,
        ts: T,
        next: Option<&[[T; 2]; M]>,
    ) -> Error {
        let len: usize = self.rho.iter().sum();
        let flat = |a: &[[T; M]; M]| -> Option<Error> {
            (0..M * M)
                .find(|k| !a[k / M][k % M].is_finite())
                .map(|k| Error::NonFinite {
                    signal: "a",
                    index: Some(k),
                    value: crate::to_f64(a[k / M][k % M]),
                })
        };
        let lu = Lu::factor(&m.a, self.pivot_min);
        Error::non_finite("xi", &m.xi[..len], true)
            .or_else(|| Error::non_finite("zm", &m.zm[..len], true))
            .or_else(|| flat(&m.a))
            .or_else(|| Error::non_finite("b", &m.b, true))
            .or_else(|| Error::non_finite("r_d", &m.r_d, true))
            .or_else(|| Error::check_positive("ts", ts, false).err())
            .or_else(|| lu.err())
            .or_else(|| {
                let s = self.outputs(m, lu.as_ref().ok()?);
                Error::overflow("w", &s.w, true)
                    .or_else(|| Error::overflow("v", &s.v, true))
                    .or_else(|| Error::overflow("s", &s.s, true))
                    .or_else(|| Error::overflow("sigma", &s.sigma, true))
                    .or_else(|| Error::overflow("ztilde_norm", &[s.ztilde_norm], false))
                    .or_else(|| {
                        (0..2 * M)
                            .find(|&k| !s.basis[k / 2][k % 2].is_finite())
                            .map(|k| Error::Overflow {
                                signal: "basis",
                                index: Some(k),
                                value: crate::to_f64(s.basis[k / 2][k % 2]),
                            })
                    })
            })
            .or_else(|| {
                let next = next?;
                (0..M)
                    .find(|&j| !(next[j][0].is_finite() && next[j][1].is_finite()))
                    .map(|j| Error::Overflow {
                        signal: "dhat_next",
                        index: Some(j),
                        value: crate::to_f64(next[j][usize::from(next[j][0].is_finite())]),
                    })
            })
            .unwrap_or(Error::Overflow {
                signal: "dhat_next",
                index: None,
                value: f64::NAN,
            })
    }

    /// The current width estimates `d̂_j`, per input.
    pub fn dhat(&self) -> [[T; 2]; M] {
        self.dhat
    }

    /// Back to the builder's `d̂(0)`.
    pub fn reset(&mut self) {
        self.dhat = self.dhat0;
    }

    /// The relative degrees `ρ_i`.
    pub fn rho(&self) -> &[usize; M] {
        &self.rho
    }

    /// The compensation mode of every input.
    pub fn modes(&self) -> &[Mode<T>; M] {
        &self.modes
    }
}

#[cfg(test)]
mod tests;
