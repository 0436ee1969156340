//! `f64` in JSON, non-finite values included: finite numbers are written as JSON numbers
//! (the shortest form that parses back to the same bits, with serde_json's
//! `float_roundtrip`), NaN, +∞ and −∞ as the strings `"NaN"`, `"inf"` and `"-inf"`.
//! Plain serde_json writes all three as `null` and cannot read them back.

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// An `f64` that round-trips through JSON whatever its value (NaN reads back as NaN, not
/// necessarily with the same payload or sign bit).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Default)]
pub struct Real(pub f64);

impl From<f64> for Real {
    fn from(x: f64) -> Self {
        Self(x)
    }
}

impl From<Real> for f64 {
    fn from(x: Real) -> Self {
        x.0
    }
}

impl Serialize for Real {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let x = self.0;
        if x.is_finite() {
            s.serialize_f64(x)
        } else if x.is_nan() {
            s.serialize_str("NaN")
        } else if x > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_str("-inf")
        }
    }
}

struct RealVisitor;

impl Visitor<'_> for RealVisitor {
    type Value = Real;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number, or \"NaN\", \"inf\" or \"-inf\"")
    }

    fn visit_f64<E: de::Error>(self, x: f64) -> Result<Real, E> {
        Ok(Real(x))
    }

    fn visit_i64<E: de::Error>(self, x: i64) -> Result<Real, E> {
        Ok(Real(x as f64))
    }

    fn visit_u64<E: de::Error>(self, x: u64) -> Result<Real, E> {
        Ok(Real(x as f64))
    }

    fn visit_str<E: de::Error>(self, s: &str) -> Result<Real, E> {
        match s {
            "NaN" => Ok(Real(f64::NAN)),
            "inf" => Ok(Real(f64::INFINITY)),
            "-inf" => Ok(Real(f64::NEG_INFINITY)),
            _ => Err(E::invalid_value(de::Unexpected::Str(s), &self)),
        }
    }
}

impl<'de> Deserialize<'de> for Real {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(RealVisitor)
    }
}

/// For an `f64` field written and read as a [`Real`]:
/// `#[serde(with = "crate::output::real::as_real")]`.
pub mod as_real {
    use super::Real;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes `x` as [`Real`] writes it.
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        Real(*x).serialize(s)
    }

    /// Reads what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Real::deserialize(d).map(|r| r.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_round_trips() {
        let values = [
            0.0,
            -0.0,
            0.1 + 0.2,
            -2.5e-300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            1e17,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in values {
            let json = serde_json::to_string(&Real(x)).unwrap();
            let back: Real = serde_json::from_str(&json).unwrap();
            assert_eq!(back.0.to_bits(), x.to_bits(), "{x:e} -> {json}");
        }
        let json = serde_json::to_string(&[Real(f64::NAN), Real(1.5)]).unwrap();
        assert_eq!(json, r#"["NaN",1.5]"#);
        let back: [Real; 2] = serde_json::from_str(&json).unwrap();
        assert!(back[0].0.is_nan() && back[1].0 == 1.5);
        assert_eq!(serde_json::from_str::<Real>("3").unwrap(), Real(3.0));
        let e = serde_json::from_str::<Real>("\"nan\"").unwrap_err();
        assert!(
            e.to_string().contains("\"NaN\", \"inf\" or \"-inf\""),
            "{e}"
        );
        assert!(serde_json::from_str::<Real>("null").is_err());
    }
}
