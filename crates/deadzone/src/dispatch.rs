//! Runtime dimensions to const generics: a plant read from a file has its state count `n`
//! and relative degree `ρ` only at run time, while the simulator and the engine are
//! monomorphized over them (fixed arrays, no allocation in the hot loop). These macros call
//! `f::<N, R>(…)` or `f::<N>(…)` for every supported pair.

/// `dispatch_nr!(n, rho, f, args…)` calls `f::<n, rho>(args…)` for `1 ≤ ρ ≤ min(n, 6)`,
/// `n ≤ 8`; any other pair evaluates `$otherwise`.
#[macro_export]
#[doc(hidden)]
macro_rules! dispatch_nr {
    ($n:expr, $rho:expr, $otherwise:expr, $f:ident ( $($arg:expr),* )) => {
        $crate::dispatch_nr!($n, $rho, $otherwise, $f[] ( $($arg),* ))
    };
    // `f[T, …](args…)` calls `f::<T, …, n, rho>(args…)`: generic types before the dimensions.
    ($n:expr, $rho:expr, $otherwise:expr, $f:ident [ $($g:ty),* ] ( $($arg:expr),* )) => {
        match ($n, $rho) {
            (1, 1) => $f::<$($g,)* 1, 1>($($arg),*),
            (2, 1) => $f::<$($g,)* 2, 1>($($arg),*),
            (2, 2) => $f::<$($g,)* 2, 2>($($arg),*),
            (3, 1) => $f::<$($g,)* 3, 1>($($arg),*),
            (3, 2) => $f::<$($g,)* 3, 2>($($arg),*),
            (3, 3) => $f::<$($g,)* 3, 3>($($arg),*),
            (4, 1) => $f::<$($g,)* 4, 1>($($arg),*),
            (4, 2) => $f::<$($g,)* 4, 2>($($arg),*),
            (4, 3) => $f::<$($g,)* 4, 3>($($arg),*),
            (4, 4) => $f::<$($g,)* 4, 4>($($arg),*),
            (5, 1) => $f::<$($g,)* 5, 1>($($arg),*),
            (5, 2) => $f::<$($g,)* 5, 2>($($arg),*),
            (5, 3) => $f::<$($g,)* 5, 3>($($arg),*),
            (5, 4) => $f::<$($g,)* 5, 4>($($arg),*),
            (5, 5) => $f::<$($g,)* 5, 5>($($arg),*),
            (6, 1) => $f::<$($g,)* 6, 1>($($arg),*),
            (6, 2) => $f::<$($g,)* 6, 2>($($arg),*),
            (6, 3) => $f::<$($g,)* 6, 3>($($arg),*),
            (6, 4) => $f::<$($g,)* 6, 4>($($arg),*),
            (6, 5) => $f::<$($g,)* 6, 5>($($arg),*),
            (6, 6) => $f::<$($g,)* 6, 6>($($arg),*),
            (7, 1) => $f::<$($g,)* 7, 1>($($arg),*),
            (7, 2) => $f::<$($g,)* 7, 2>($($arg),*),
            (7, 3) => $f::<$($g,)* 7, 3>($($arg),*),
            (7, 4) => $f::<$($g,)* 7, 4>($($arg),*),
            (7, 5) => $f::<$($g,)* 7, 5>($($arg),*),
            (7, 6) => $f::<$($g,)* 7, 6>($($arg),*),
            (8, 1) => $f::<$($g,)* 8, 1>($($arg),*),
            (8, 2) => $f::<$($g,)* 8, 2>($($arg),*),
            (8, 3) => $f::<$($g,)* 8, 3>($($arg),*),
            (8, 4) => $f::<$($g,)* 8, 4>($($arg),*),
            (8, 5) => $f::<$($g,)* 8, 5>($($arg),*),
            (8, 6) => $f::<$($g,)* 8, 6>($($arg),*),
            _ => $otherwise,
        }
    };
}

/// `dispatch_n!(n, f, args…)` calls `f::<n>(args…)` for `1 ≤ n ≤ 8`; any other `n`
/// evaluates `$otherwise`.
#[macro_export]
#[doc(hidden)]
macro_rules! dispatch_n {
    ($n:expr, $otherwise:expr, $f:ident ( $($arg:expr),* )) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            _ => $otherwise,
        }
    };
}
