//! The classical fourth-order Runge–Kutta step on fixed-size arrays.
//!
//! Written by hand: the crates that integrate ODEs rebuild their solver state each call or
//! allocate, while a sampled-data loop needs one allocation-free step per hold interval.

use num_traits::Float;

/// One classical RK4 step of `ẏ = f(t, y)` from `(t, y)` over `h`:
///
/// ```text
/// k1 = f(t, y)             k2 = f(t + h/2, y + h/2 k1)
/// k3 = f(t + h/2, y + h/2 k2)  k4 = f(t + h, y + h k3)
/// y₁ = y + h/6 (k1 + 2 k2 + 2 k3 + k4)
/// ```
///
/// ```
/// use deadzone_core::rk4::rk4_step;
/// // ẏ = y from y(0) = 1: RK4 is exact to fourth order.
/// let y = rk4_step(|_, y: &[f64; 1]| *y, 0.0, &[1.0], 0.1);
/// assert!((y[0] - 0.1f64.exp()).abs() < 1e-6);
/// ```
#[inline]
pub fn rk4_step<T: Float, const N: usize>(
    mut f: impl FnMut(T, &[T; N]) -> [T; N],
    t: T,
    y: &[T; N],
    h: T,
) -> [T; N] {
    let two = T::one() + T::one();
    let half = h / two;
    let k1 = f(t, y);
    let k2 = f(t + half, &axpy(y, half, &k1));
    let k3 = f(t + half, &axpy(y, half, &k2));
    let k4 = f(t + h, &axpy(y, h, &k3));
    let sixth = h / (two * (two + T::one()));
    let mut out = *y;
    for i in 0..N {
        out[i] = y[i] + sixth * (k1[i] + two * k2[i] + two * k3[i] + k4[i]);
    }
    out
}

/// `y + a x`.
#[inline]
fn axpy<T: Float, const N: usize>(y: &[T; N], a: T, x: &[T; N]) -> [T; N] {
    let mut out = *y;
    for i in 0..N {
        out[i] = y[i] + a * x[i];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fourth order: halving h divides the error of one step of ÿ = −y by about 32.
    #[test]
    fn local_error_is_fifth_order() {
        let f = |_t: f64, y: &[f64; 2]| [y[1], -y[0]];
        let err = |h: f64| {
            let y = rk4_step(f, 0.0, &[1.0, 0.0], h);
            (y[0] - h.cos()).abs() + (y[1] + h.sin()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((28.0..36.0).contains(&ratio), "{ratio}");
    }

    /// Stage times are t, t + h/2, t + h/2, t + h.
    #[test]
    fn time_dependent_rhs() {
        // ẏ = 3t², exact y = t³: RK4 is exact for polynomials of degree ≤ 3 in t.
        let y = rk4_step(|t: f64, _: &[f64; 1]| [3.0 * t * t], 1.0, &[1.0], 0.5);
        assert!((y[0] - 1.5f64.powi(3)).abs() < 1e-14);
    }
}
