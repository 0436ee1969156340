//! Axis ranges that plotters can always draw, and tick-label formatting.

/// Minimum and maximum of the finite values, if any.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The largest magnitude an axis end may have, `f64::MAX / 128` (about `1.4e306`).
/// plotters computes its ticks from `10^⌊log₁₀(hi − lo)⌋` and ten times that, which
/// overflow (and its tick loop then never ends) for spans near `f64::MAX`; with both ends
/// within this limit every such quantity stays finite. A value beyond it (at most 128 times
/// the limit) lies at most a few hundred plot heights off the axis, so its pixel coordinate
/// still fits the `i32` plotters maps it to.
const AXIS_LIMIT: f64 = f64::MAX / 128.0;
/// The smallest magnitude below which a degenerate range is treated as 0: plotters divides
/// its tick step by 10 a few times, which must stay a normal number.
const AXIS_TINY: f64 = 1e-200;

/// `[lo, hi]` with both ends (infinite ones too) clamped to `±AXIS_LIMIT`, if neither is
/// NaN and `lo ≤ hi`.
fn clamped(range: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (lo, hi) = range?;
    (lo <= hi).then(|| {
        (
            lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
            hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        )
    })
}

/// Whether `[lo, hi]` (finite, within `±AXIS_LIMIT`) spans more than `1e-12` of its
/// magnitude, so its ticks are distinct numbers.
fn spans(lo: f64, hi: f64) -> bool {
    hi - lo > 1e-12 * lo.abs().max(hi.abs()).max(AXIS_TINY)
}

/// An axis range around `[lo, hi]` with 5 % padding, `(lo − 0.05 (hi − lo), hi + 0.05 (hi − lo))`.
///
/// The one place the figures make axis ranges (with [`tight`]); the result is always finite
/// with `lo < hi`, whatever the input: the ends are first clamped to `±f64::MAX / 128` (so the span
/// and the padding stay finite); a degenerate range (span below `1e-12` of the magnitude)
/// becomes `lo ± 10 %`, or `(-1, 1)` around 0 (below `1e-200`); no range, a NaN end or
/// `lo > hi` becomes `(-1, 1)`.
pub(crate) fn padded(range: Option<(f64, f64)>) -> (f64, f64) {
    match clamped(range) {
        None => (-1.0, 1.0),
        Some((lo, hi)) if spans(lo, hi) => {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
        Some((lo, _)) if lo.abs() < AXIS_TINY => (-1.0, 1.0),
        Some((lo, _)) => (lo - 0.1 * lo.abs(), lo + 0.1 * lo.abs()),
    }
}

/// An axis range exactly spanning `[lo, hi]`, with the same guarantees as [`padded`]
/// (clamped to `±f64::MAX / 128`, and as [`padded`] if degenerate or not finite).
pub(crate) fn tight(range: Option<(f64, f64)>) -> (f64, f64) {
    match clamped(range) {
        Some((lo, hi)) if spans(lo, hi) => (lo, hi),
        other => padded(other),
    }
}

/// Decimals needed to tell apart ticks `step` apart.
fn decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 2;
    }
    (-step.log10().floor()).clamp(0.0, 8.0) as usize + 1
}

/// Drops trailing zeros (and a trailing point) from a decimal mantissa.
fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// A tick-label formatter for an axis spanning `[lo, hi]` with about `ticks` labels:
/// plain decimals normally, scientific notation (`2.5e-4`) for very small or large values.
pub(crate) fn tick_formatter(lo: f64, hi: f64, ticks: usize) -> impl Fn(&f64) -> String {
    let mag = lo.abs().max(hi.abs());
    let span = (hi - lo).abs();
    let step = span / ticks.max(1) as f64;
    let sci = mag > 0.0 && !(1e-2..1e4).contains(&mag);
    let exp = if mag > 0.0 { mag.log10().floor() } else { 0.0 };
    move |v: &f64| {
        let v = *v;
        if v == 0.0 || v.abs() < span * 1e-9 {
            return "0".into();
        }
        if sci {
            let d = decimals(step / 10f64.powf(exp));
            let s = format!("{v:.d$e}");
            match s.split_once('e') {
                Some((m, e)) => format!("{}e{e}", trim(m)),
                None => s,
            }
        } else {
            let d = decimals(step);
            trim(&format!("{v:.d$}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whatever the range, the axis is finite, increasing, and its span times 10 (what
    /// plotters' tick search computes) is finite and a normal number; ordinary ranges keep
    /// their 5 % padding exactly.
    #[test]
    fn axis_ranges_are_always_drawable() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            1e17,
            1e300,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -1e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &a in &values {
            for &b in &values {
                for range in [Some((a, b)), Some((b, a)), None] {
                    for (name, (lo, hi)) in [("padded", padded(range)), ("tight", tight(range))] {
                        let span = hi - lo;
                        assert!(
                            lo.is_finite() && hi.is_finite() && hi > lo,
                            "{name}({range:?}) = ({lo}, {hi})"
                        );
                        assert!(
                            (10.0 * span).is_finite() && span.is_normal(),
                            "{name}({range:?}) = ({lo}, {hi})"
                        );
                    }
                }
            }
        }
        assert_eq!(padded(Some((1.0, 3.0))), (1.0 - 0.1, 3.0 + 0.1));
        assert_eq!(tight(Some((1.0, 3.0))), (1.0, 3.0));
        assert_eq!(padded(Some((0.0, 0.0))), (-1.0, 1.0));
        assert_eq!(padded(Some((2.0, 2.0))), (1.8, 2.2));
        assert_eq!(padded(None), (-1.0, 1.0));
    }
}
