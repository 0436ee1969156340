//! The relative degree `ρ` as a run-time number and as a const generic: the controller is
//! monomorphized over `ρ` (fixed arrays, no allocation), while a plant read from a file or a
//! Python caller knows its `ρ` only at run time. [`dispatch_rho!`](crate::dispatch_rho) is
//! where the two meet for a function generic over `ρ` (the library's runs, the Python
//! package's normal forms); [`AnyDegree`](crate::AnyDegree) is where they meet for a
//! controller kept from step to step (the C interface's handle, the Python controller).

/// The highest relative degree supported (`1 ≤ ρ ≤ 6`).
pub const MAX_RELATIVE_DEGREE: usize = 6;

/// `dispatch_rho!(rho, otherwise, f[T, …](args…))` calls `f::<T, …, rho>(args…)` for
/// `1 ≤ rho ≤` [`MAX_RELATIVE_DEGREE`] (the generic types before the degree; `f(args…)`
/// without them); any other `rho` evaluates `otherwise`.
///
/// ```
/// fn len<const R: usize>(xi: [f64; R]) -> usize { xi.len() }
/// fn zeros<const R: usize>() -> usize { len([0.0; R]) }
/// assert_eq!(deadzone_core::dispatch_rho!(3, 0, zeros()), 3);
/// assert_eq!(deadzone_core::dispatch_rho!(7, 0, zeros()), 0);
/// ```
#[macro_export]
macro_rules! dispatch_rho {
    ($rho:expr, $otherwise:expr, $f:ident ( $($arg:expr),* )) => {
        $crate::dispatch_rho!($rho, $otherwise, $f[] ( $($arg),* ))
    };
    ($rho:expr, $otherwise:expr, $f:ident [ $($g:ty),* ] ( $($arg:expr),* )) => {
        match $rho {
            1 => $f::<$($g,)* 1>($($arg),*),
            2 => $f::<$($g,)* 2>($($arg),*),
            3 => $f::<$($g,)* 3>($($arg),*),
            4 => $f::<$($g,)* 4>($($arg),*),
            5 => $f::<$($g,)* 5>($($arg),*),
            6 => $f::<$($g,)* 6>($($arg),*),
            _ => $otherwise,
        }
    };
}

#[cfg(test)]
mod tests {
    /// Every supported degree reaches its own instance, and no other number does.
    #[test]
    fn each_degree_reaches_its_instance() {
        fn degree<const R: usize>() -> usize {
            R
        }
        for rho in 0..=super::MAX_RELATIVE_DEGREE + 2 {
            let got = dispatch_rho!(rho, usize::MAX, degree());
            let expected = if (1..=super::MAX_RELATIVE_DEGREE).contains(&rho) {
                rho
            } else {
                usize::MAX
            };
            assert_eq!(got, expected, "rho = {rho}");
        }
    }
}
