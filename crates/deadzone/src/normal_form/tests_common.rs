//! Test fixtures shared by the files of `normal_form`.

/// The error of `a` relative to `b`: `|a − b| / |b|`, with `|b|` taken as at least `1e-300`.
pub(super) fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}
