//! Numbers in messages and reports, the way an engineer writes them: `t = 0.3 s` rather than
//! `0.30000000000000004`, `33.33` rather than `3.3333333333333336e1`, `0` rather than `-0`.
//! Files that are read back (CSV, JSON) keep full precision; this is for people.

/// `v` to `digits` significant digits, trailing zeros dropped; scientific notation outside
/// `[1e-4, 1e6)`; `-0` is `0`; non-finite values as `NaN`, `inf`, `-inf`.
pub fn significant(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = digits.clamp(1, 17);
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let s = format!("{:.*e}", digits - 1, v);
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exp}", trim_zeros(mantissa));
    }
    // Decimals so that `digits` significant digits show.
    let magnitude = a.log10().floor() as i32;
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = trim_zeros(&s);
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// A value in a message: 6 significant digits.
pub fn number(v: f64) -> String {
    significant(v, 6)
}

/// A time in a message: 9 significant digits, enough for `k T_s` over 1e8 steps.
pub fn time(t: f64) -> String {
    significant(t, 9)
}

/// A state or other vector in a message: `[0, -0.000666667, 1.5]`.
pub fn vector(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| number(*x)).collect();
    format!("[{}]", parts.join(", "))
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_as_written() {
        assert_eq!(time(0.1 + 0.2), "0.3");
        assert_eq!(time(15.673000000000002), "15.673");
        assert_eq!(number(-0.0), "0");
        assert_eq!(significant(100.0 / 3.0, 4), "33.33");
        assert_eq!(number(-142.857142857), "-142.857");
        assert_eq!(number(1.5e-12), "1.5e-12");
        assert_eq!(number(2.5e7), "2.5e7");
        assert_eq!(number(0.2), "0.2");
        assert_eq!(number(-1e-20 * 0.0), "0");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::NEG_INFINITY), "-inf");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(-0.00001234567), "-1.23457e-5");
        assert_eq!(
            vector(&[0.0005, -0.0006666666666666668, -0.0]),
            "[0.0005, -0.000666667, 0]"
        );
    }
}
