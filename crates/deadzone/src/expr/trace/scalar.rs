//! [`Sym`] as a scalar: the arithmetic operators, the traits of `num-traits` and
//! `num-dual`'s [`DualNum`], by which the generic code of a dual number runs over it. An
//! operation folds constants or records its instruction (by the trace's `arith` and
//! `unary`); an operation no instruction stands for (`%`, `cbrt`, `atan2`, `mul_add`, …)
//! and every question about a value of the graph (a comparison, a sign) makes the trace
//! fail.

use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

use deadzone_core::num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use num_dual::{DualNum, DualStruct, Mappable};

use super::{arith, emit, unary, Arith, Sym};
use crate::expr::tape::Op;

macro_rules! binop {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $arith:expr) => {
        impl $trait for Sym {
            type Output = Sym;
            #[inline]
            fn $method(self, o: Sym) -> Sym {
                arith($arith, self, o)
            }
        }
        impl<'a> $trait<&'a Sym> for Sym {
            type Output = Sym;
            #[inline]
            fn $method(self, o: &'a Sym) -> Sym {
                arith($arith, self, *o)
            }
        }
        impl<'a> $trait<Sym> for &'a Sym {
            type Output = Sym;
            #[inline]
            fn $method(self, o: Sym) -> Sym {
                arith($arith, *self, o)
            }
        }
        impl<'a, 'b> $trait<&'b Sym> for &'a Sym {
            type Output = Sym;
            #[inline]
            fn $method(self, o: &'b Sym) -> Sym {
                arith($arith, *self, *o)
            }
        }
        impl $trait<f64> for Sym {
            type Output = Sym;
            #[inline]
            fn $method(self, o: f64) -> Sym {
                arith($arith, self, Sym::K(o))
            }
        }
        impl $assign for Sym {
            #[inline]
            fn $assign_method(&mut self, o: Sym) {
                *self = arith($arith, *self, o);
            }
        }
        impl $assign<f64> for Sym {
            #[inline]
            fn $assign_method(&mut self, o: f64) {
                *self = arith($arith, *self, Sym::K(o));
            }
        }
    };
}

binop!(Add, add, AddAssign, add_assign, Arith::Add);
binop!(Sub, sub, SubAssign, sub_assign, Arith::Sub);
binop!(Mul, mul, MulAssign, mul_assign, Arith::Mul);
binop!(Div, div, DivAssign, div_assign, Arith::Div);

/// `%` is not an operation of the language: the trace fails.
macro_rules! rem {
    ($($lhs:ty, $rhs:ty);*) => {
        $(
            impl Rem<$rhs> for $lhs {
                type Output = Sym;
                fn rem(self, _: $rhs) -> Sym {
                    Sym::unsupported()
                }
            }
        )*
    };
}

rem!(Sym, Sym; Sym, &Sym; Sym, f64; &Sym, Sym; &Sym, &Sym);

impl RemAssign for Sym {
    fn rem_assign(&mut self, _: Sym) {
        *self = Sym::unsupported();
    }
}

impl RemAssign<f64> for Sym {
    fn rem_assign(&mut self, _: f64) {
        *self = Sym::unsupported();
    }
}

impl Neg for Sym {
    type Output = Sym;
    #[inline]
    fn neg(self) -> Sym {
        unary(self, Op::Neg)
    }
}

impl Neg for &Sym {
    type Output = Sym;
    #[inline]
    fn neg(self) -> Sym {
        unary(*self, Op::Neg)
    }
}

impl Zero for Sym {
    fn zero() -> Self {
        Sym::K(0.0)
    }
    fn is_zero(&self) -> bool {
        self.known().is_some_and(|v| v == 0.0)
    }
}

impl One for Sym {
    fn one() -> Self {
        Sym::K(1.0)
    }
    fn is_one(&self) -> bool {
        self.known().is_some_and(|v| v == 1.0)
    }
}

impl Num for Sym {
    type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        f64::from_str_radix(s, radix).map(Sym::K)
    }
}

impl Signed for Sym {
    fn abs(&self) -> Self {
        unary(*self, Op::Abs)
    }
    fn abs_sub(&self, other: &Self) -> Self {
        match (self.known(), other.known()) {
            (Some(a), Some(b)) => Sym::K(Signed::abs_sub(&a, &b)),
            _ => Sym::K(f64::NAN),
        }
    }
    fn signum(&self) -> Self {
        self.known()
            .map_or(Sym::K(f64::NAN), |v| Sym::K(Signed::signum(&v)))
    }
    fn is_positive(&self) -> bool {
        self.known().is_some_and(|v| Signed::is_positive(&v))
    }
    fn is_negative(&self) -> bool {
        self.known().is_some_and(|v| Signed::is_negative(&v))
    }
}

impl Inv for Sym {
    type Output = Sym;
    fn inv(self) -> Sym {
        unary(self, Op::Recip)
    }
}

/// From `f64`'s own neutral element (its `Sum` starts at `-0.0`, which `-0.0 + x` keeps
/// for every `x`), then left to right, as `f64`'s.
impl Sum for Sym {
    fn sum<I: Iterator<Item = Sym>>(iter: I) -> Self {
        let zero: f64 = core::iter::empty::<f64>().sum();
        iter.fold(Sym::K(zero), |a, b| a + b)
    }
}

/// From `f64`'s own neutral element, then left to right, as `f64`'s.
impl Product for Sym {
    fn product<I: Iterator<Item = Sym>>(iter: I) -> Self {
        let one: f64 = core::iter::empty::<f64>().product();
        iter.fold(Sym::K(one), |a, b| a * b)
    }
}

impl FromPrimitive for Sym {
    fn from_i64(n: i64) -> Option<Self> {
        f64::from_i64(n).map(Sym::K)
    }
    fn from_u64(n: u64) -> Option<Self> {
        f64::from_u64(n).map(Sym::K)
    }
    fn from_i32(n: i32) -> Option<Self> {
        f64::from_i32(n).map(Sym::K)
    }
    fn from_f32(n: f32) -> Option<Self> {
        f64::from_f32(n).map(Sym::K)
    }
    fn from_f64(n: f64) -> Option<Self> {
        Some(Sym::K(n))
    }
}

impl From<f64> for Sym {
    fn from(x: f64) -> Self {
        Sym::K(x)
    }
}

impl DualStruct for Sym {
    type Real = f64;
    type Inner = Sym;
    /// The value, which only a constant has (for a value of the graph the trace fails).
    fn re(&self) -> f64 {
        self.known().unwrap_or(f64::NAN)
    }
    fn from_inner(inner: &Sym) -> Self {
        *inner
    }
}

impl Mappable<Self> for Sym {
    type Output<O> = O;
    fn map_dual<G: Fn(Self) -> O, O>(self, g: G) -> O {
        g(self)
    }
}

impl fmt::Display for Sym {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Sym::K(v) => write!(f, "{v}"),
            Sym::N(i) => write!(f, "v{i}"),
        }
    }
}

/// Comparisons need values: on a value of the graph the trace fails.
impl PartialEq for Sym {
    fn eq(&self, other: &Self) -> bool {
        matches!((self.known(), other.known()), (Some(a), Some(b)) if a == b)
    }
}

impl PartialEq<f64> for Sym {
    fn eq(&self, other: &f64) -> bool {
        self.known().is_some_and(|a| a == *other)
    }
}

impl PartialOrd for Sym {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.known()?.partial_cmp(&other.known()?)
    }
}

impl PartialOrd<f64> for Sym {
    fn partial_cmp(&self, other: &f64) -> Option<std::cmp::Ordering> {
        self.known()?.partial_cmp(other)
    }
}

/// The functions the evaluator has an instruction for: recorded.
macro_rules! recorded {
    ($($method:ident => $op:ident),*) => {
        $(
            fn $method(&self) -> Self {
                unary(*self, Op::$op)
            }
        )*
    };
}

/// The functions it has none for (no expression or derivative of one calls them): the
/// trace fails.
macro_rules! unsupported {
    ($($method:ident),*) => {
        $(
            fn $method(&self) -> Self {
                Sym::unsupported()
            }
        )*
    };
}

/// `f64`'s own operations (`num-dual`'s `DualNum for f64`), recorded: each instruction's
/// step in `f64` is that method (`powf` and `powd` are both `f64::powf`).
impl DualNum for Sym {
    type Primitive = f64;
    const NDERIV: usize = 0;
    type InnerDual = Sym;

    fn from_re(re: Sym) -> Self {
        re
    }

    fn scale(self, factor: &Sym) -> Self {
        self * *factor
    }

    recorded!(
        recip => Recip, sqrt => Sqrt, exp => Exp, ln => Ln, sin => Sin, cos => Cos,
        tan => Tan, atan => Atan, sinh => Sinh, cosh => Cosh, tanh => Tanh
    );

    unsupported!(
        cbrt, exp2, exp_m1, log2, log10, ln_1p, asin, acos, asinh, acosh, atanh, sph_j0, sph_j1,
        sph_j2
    );

    fn powi(&self, n: i32) -> Self {
        unary(*self, |a| Op::Powi(a, n))
    }

    fn powf(&self, n: f64) -> Self {
        unary(*self, |a| Op::PowK(a, n))
    }

    fn powd(&self, exp: Self) -> Self {
        match (*self, exp) {
            (a, Sym::K(k)) => a.powf(k),
            (Sym::K(k), Sym::N(b)) => emit(Op::KPow(k, b)),
            (Sym::N(a), Sym::N(b)) => emit(Op::Pow(a, b)),
        }
    }

    fn log(&self, _: f64) -> Self {
        Sym::unsupported()
    }

    /// `f64::sin_cos`, which is `(sin, cos)`.
    fn sin_cos(&self) -> (Self, Self) {
        (DualNum::sin(self), DualNum::cos(self))
    }

    fn atan2(&self, _: Self) -> Self {
        Sym::unsupported()
    }

    /// `f64::mul_add` is one rounding, which no instruction has.
    fn mul_add(&self, _: Self, _: Self) -> Self {
        Sym::unsupported()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::trace;

    /// Plain `f64` arithmetic on the traced scalar, as a plant written in Rust does it: a
    /// constant over a value (a true quotient), sums and products of iterators (from
    /// `f64`'s neutral elements: a sum of `-0.0` is `-0.0`), functions, bit for bit.
    #[test]
    fn plain_arithmetic_equals_f64_bit_for_bit() {
        fn f<S: DualNum<Primitive = f64> + Copy>(x: [S; 2]) -> [S; 6] {
            [
                S::from(2.0) / x[0],
                x.into_iter().sum(),
                [x[1]].into_iter().sum(),
                core::iter::empty::<S>().sum::<S>() + x[1],
                x.into_iter().product::<S>() - x[1] * 0.25,
                x[0].sinh() / x[1].cosh() + x[0].recip(),
            ]
        }
        let tape = trace(|x: &[Sym; 2]| f(*x).to_vec()).unwrap();
        for x in [
            [0.7, -0.0],
            [-0.0, -0.0],
            [0.0, 3.0],
            [f64::INFINITY, -2.0],
            [f64::NAN, 1.0],
        ] {
            let mut got = [0.0; 6];
            tape.eval_f64(&x, &mut got);
            let bits = crate::expr::tests::same_bits;
            assert_eq!(bits(&got), bits(&f(x)), "at {x:?}");
        }
    }
}
