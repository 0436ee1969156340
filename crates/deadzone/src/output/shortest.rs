//! The text of an `f64` in the files that are read back (CSV): the shortest decimal that
//! parses back to the same bits, in ryu's layout (`0.001`, `1.5e-7`, `1e16`, `1.0`, `NaN`,
//! `inf`, `-inf`).
//!
//! The digits come from `zmij` (the same shortest round-trip digits as ryu in about 40 %
//! fewer instructions, measured on the paper's CSV values with callgrind), which writes a
//! positive exponent as `e+16`; [`Shortest::format`] drops the `+`, so every file reads as
//! it did with ryu, byte for byte (checked against ryu in this module's tests).

/// A reusable buffer that formats `f64` values (see the module's doc).
#[derive(Default)]
pub struct Shortest {
    digits: zmij::Buffer,
    /// A number with a positive exponent, without the `+`.
    exponent: String,
}

impl Shortest {
    /// A new buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// `v` as its shortest round-trip decimal, in ryu's layout.
    #[inline]
    pub fn format(&mut self, v: f64) -> &str {
        let s = self.digits.format(v);
        // Both write a number in exponent notation when its decimal point would fall past
        // the 16th digit, so a positive exponent (and the `+`) needs |v| ≥ 1e16; smaller
        // numbers (below 1e15, a decade of margin) skip the search, which would cost half as
        // much as the formatting.
        if v.is_nan() || v.abs() < 1e15 {
            return s;
        }
        match s.bytes().position(|b| b == b'+') {
            None => s,
            Some(i) => {
                self.exponent.clear();
                self.exponent.push_str(&s[..i]);
                self.exponent.push_str(&s[i + 1..]);
                &self.exponent
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn same_as_ryu(v: f64) {
        assert_eq!(
            Shortest::new().format(v),
            ryu::Buffer::new().format(v),
            "bits {:#018x}",
            v.to_bits()
        );
    }

    #[test]
    fn special_values_and_boundaries_read_as_ryu_writes_them() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.5,
            0.1,
            1e-4,
            1e-5,
            123456.0,
            1e15,
            9999999999999998.0,
            1e16,
            -1e16,
            1.2345e16,
            -3.439070283483335e35,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -2.2250738585072004e-308,
            1.234e-320,
            f64::EPSILON,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            same_as_ryu(v);
        }
    }

    proptest! {
        #[test]
        fn any_bits_read_as_ryu_writes_them(bits in any::<u64>()) {
            same_as_ryu(f64::from_bits(bits));
        }

        #[test]
        fn decimal_magnitudes_read_as_ryu_writes_them(m in -1e6f64..1e6, e in -30i32..30) {
            same_as_ryu(m * 10f64.powi(e));
        }
    }
}
