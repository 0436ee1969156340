//! [`TwoDir`]: the base scalar of the engine's per-step chain ([`lie_f_and_g`](super::lie_f_and_g)),
//! the nested dual `Dual<Dual<f64>>` with its outer `ε` along `f` and its inner along `g`,
//! without the cross term `eps.eps` (the second mixed derivative), which nothing reads.
//!
//! In forward mode no component of a result depends on an operand's cross term: the real
//! part of every `Dual<T>` operation is computed from the operands' real parts, and the
//! `ε` part's real part from the real parts of the operands' `ε` and real parts. So every
//! operation here lifts its operands to `Dual<Dual<f64>>` with a cross term of 0, applies
//! `num-dual`'s own operation, and keeps the three live components: the results are those of
//! `Dual<Dual<f64>>` bit for bit (by construction: the same code computes them), and once
//! inlined the compiler drops the dead cross-term arithmetic, a third of the components and
//! nearly half of the multiplications of a product. In the jets `Dual`, `Dual2`, `Dual3`
//! over it (a register file of the text plant's tape holds them) it also saves a quarter of
//! the memory.

use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

use deadzone_core::num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use num_dual::{Dual, Dual64, DualNum, DualStruct, Mappable};

/// The nested dual `Dual<Dual<f64>>` with its outer `ε` along `f` and its inner along `g`.
type Full = Dual<Dual64>;

/// `x + ε_g g + ε_f f` to first order in each direction, without the cross term `ε_g ε_f`:
/// a `Dual<Dual<f64>>` whose `eps.eps` is never computed. No other component of a result
/// depends on an operand's cross term, so every operation (the nested dual's own, applied to
/// the operands with a cross term of 0) gives the nested dual's values bit for bit.
#[derive(Clone, Copy, Debug)]
pub struct TwoDir {
    /// The value and its derivative along `g`: the nested dual's real part, `re`.
    pub re: Dual64,
    /// The derivative along `f`: the nested dual's `eps.re`.
    pub f: f64,
}

impl TwoDir {
    /// `x + ε_g g + ε_f f`.
    #[inline(always)]
    pub fn new(x: f64, g: f64, f: f64) -> Self {
        Self {
            re: Dual64::new(x, g),
            f,
        }
    }

    /// The value `x`.
    #[inline(always)]
    pub fn value(&self) -> f64 {
        self.re.re
    }

    /// The derivative along `g`.
    #[inline(always)]
    pub fn along_g(&self) -> f64 {
        self.re.eps
    }

    /// The nested dual, with a cross term of 0 (which no live component reads).
    #[inline(always)]
    fn full(self) -> Full {
        Dual::new(self.re, Dual64::new(self.f, 0.0))
    }

    /// The live components of a nested dual.
    #[inline(always)]
    fn cut(d: Full) -> Self {
        Self {
            re: d.re,
            f: d.eps.re,
        }
    }
}

/// `a op b` for the owned and borrowed forms of both operands, through [`Full`].
macro_rules! binop {
    ($trait:ident, $method:ident) => {
        impl $trait for TwoDir {
            type Output = TwoDir;
            #[inline(always)]
            fn $method(self, o: TwoDir) -> TwoDir {
                TwoDir::cut($trait::$method(self.full(), o.full()))
            }
        }
        impl<'a> $trait<&'a TwoDir> for TwoDir {
            type Output = TwoDir;
            #[inline(always)]
            fn $method(self, o: &'a TwoDir) -> TwoDir {
                TwoDir::cut($trait::$method(self.full(), o.full()))
            }
        }
        impl<'a> $trait<TwoDir> for &'a TwoDir {
            type Output = TwoDir;
            #[inline(always)]
            fn $method(self, o: TwoDir) -> TwoDir {
                TwoDir::cut($trait::$method(self.full(), o.full()))
            }
        }
        impl<'a, 'b> $trait<&'b TwoDir> for &'a TwoDir {
            type Output = TwoDir;
            #[inline(always)]
            fn $method(self, o: &'b TwoDir) -> TwoDir {
                TwoDir::cut($trait::$method(self.full(), o.full()))
            }
        }
        impl $trait<f64> for TwoDir {
            type Output = TwoDir;
            #[inline(always)]
            fn $method(self, o: f64) -> TwoDir {
                TwoDir::cut($trait::$method(self.full(), o))
            }
        }
    };
}

binop!(Add, add);
binop!(Sub, sub);
binop!(Mul, mul);
binop!(Div, div);
binop!(Rem, rem);

/// `a op= b` for a [`TwoDir`] and an `f64` right operand, through [`Full`].
macro_rules! assign {
    ($trait:ident, $method:ident) => {
        impl $trait for TwoDir {
            #[inline(always)]
            fn $method(&mut self, o: TwoDir) {
                let mut d = self.full();
                $trait::$method(&mut d, o.full());
                *self = TwoDir::cut(d);
            }
        }
        impl $trait<f64> for TwoDir {
            #[inline(always)]
            fn $method(&mut self, o: f64) {
                let mut d = self.full();
                $trait::$method(&mut d, o);
                *self = TwoDir::cut(d);
            }
        }
    };
}

assign!(AddAssign, add_assign);
assign!(SubAssign, sub_assign);
assign!(MulAssign, mul_assign);
assign!(DivAssign, div_assign);
assign!(RemAssign, rem_assign);

impl Neg for TwoDir {
    type Output = TwoDir;
    #[inline(always)]
    fn neg(self) -> TwoDir {
        TwoDir::cut(-self.full())
    }
}

impl Neg for &TwoDir {
    type Output = TwoDir;
    #[inline(always)]
    fn neg(self) -> TwoDir {
        TwoDir::cut(-self.full())
    }
}

impl Zero for TwoDir {
    #[inline(always)]
    fn zero() -> Self {
        TwoDir::cut(Full::zero())
    }
    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.full().is_zero()
    }
}

impl One for TwoDir {
    #[inline(always)]
    fn one() -> Self {
        TwoDir::cut(Full::one())
    }
    #[inline(always)]
    fn is_one(&self) -> bool {
        self.full().is_one()
    }
}

impl Num for TwoDir {
    type FromStrRadixErr = <Full as Num>::FromStrRadixErr;
    fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
        Full::from_str_radix(s, radix).map(TwoDir::cut)
    }
}

impl Signed for TwoDir {
    #[inline(always)]
    fn abs(&self) -> Self {
        TwoDir::cut(Signed::abs(&self.full()))
    }
    #[inline(always)]
    fn abs_sub(&self, other: &Self) -> Self {
        TwoDir::cut(self.full().abs_sub(&other.full()))
    }
    #[inline(always)]
    fn signum(&self) -> Self {
        TwoDir::cut(Signed::signum(&self.full()))
    }
    #[inline(always)]
    fn is_positive(&self) -> bool {
        Signed::is_positive(&self.full())
    }
    #[inline(always)]
    fn is_negative(&self) -> bool {
        Signed::is_negative(&self.full())
    }
}

impl Inv for TwoDir {
    type Output = TwoDir;
    #[inline(always)]
    fn inv(self) -> TwoDir {
        TwoDir::cut(self.full().inv())
    }
}

impl Sum for TwoDir {
    fn sum<I: Iterator<Item = TwoDir>>(iter: I) -> Self {
        TwoDir::cut(iter.map(TwoDir::full).sum())
    }
}

impl Product for TwoDir {
    fn product<I: Iterator<Item = TwoDir>>(iter: I) -> Self {
        TwoDir::cut(iter.map(TwoDir::full).product())
    }
}

impl FromPrimitive for TwoDir {
    fn from_i64(n: i64) -> Option<Self> {
        Full::from_i64(n).map(TwoDir::cut)
    }
    fn from_u64(n: u64) -> Option<Self> {
        Full::from_u64(n).map(TwoDir::cut)
    }
    fn from_i32(n: i32) -> Option<Self> {
        Full::from_i32(n).map(TwoDir::cut)
    }
    fn from_f32(n: f32) -> Option<Self> {
        Full::from_f32(n).map(TwoDir::cut)
    }
    fn from_f64(n: f64) -> Option<Self> {
        Full::from_f64(n).map(TwoDir::cut)
    }
}

impl From<f64> for TwoDir {
    #[inline(always)]
    fn from(x: f64) -> Self {
        TwoDir::cut(Full::from(x))
    }
}

impl DualStruct for TwoDir {
    type Real = f64;
    type Inner = Dual64;
    #[inline(always)]
    fn re(&self) -> f64 {
        self.re.re
    }
    #[inline(always)]
    fn from_inner(inner: &Dual64) -> Self {
        TwoDir::cut(Full::from_inner(inner))
    }
}

impl Mappable<Self> for TwoDir {
    type Output<O> = O;
    #[inline]
    fn map_dual<G: Fn(Self) -> O, O>(self, g: G) -> O {
        g(self)
    }
}

impl fmt::Display for TwoDir {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} + {}ε_f", self.re, self.f)
    }
}

/// As `Dual`'s: by the real part only.
impl PartialEq for TwoDir {
    #[inline(always)]
    fn eq(&self, other: &Self) -> bool {
        self.full().eq(&other.full())
    }
}

impl PartialEq<f64> for TwoDir {
    #[inline(always)]
    fn eq(&self, other: &f64) -> bool {
        self.full().eq(other)
    }
}

/// As `Dual`'s: by the real part only.
impl PartialOrd for TwoDir {
    #[inline(always)]
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        self.full().partial_cmp(&other.full())
    }
}

impl PartialOrd<f64> for TwoDir {
    #[inline(always)]
    fn partial_cmp(&self, other: &f64) -> Option<std::cmp::Ordering> {
        self.full().partial_cmp(other)
    }
}

/// `self.method(args)` of [`Full`], cut back to the live components.
macro_rules! unary {
    ($($method:ident),*) => {
        $(
            #[inline(always)]
            fn $method(&self) -> Self {
                TwoDir::cut(DualNum::$method(&self.full()))
            }
        )*
    };
}

impl DualNum for TwoDir {
    type Primitive = f64;
    const NDERIV: usize = Full::NDERIV;
    type InnerDual = Dual64;

    #[inline(always)]
    fn from_re(re: Dual64) -> Self {
        TwoDir::cut(<Full as DualNum>::from_re(re))
    }

    #[inline(always)]
    fn scale(self, factor: &Dual64) -> Self {
        TwoDir::cut(self.full().scale(factor))
    }

    unary!(
        recip, sqrt, cbrt, exp, exp2, exp_m1, ln, log2, log10, ln_1p, sin, cos, tan, asin, acos,
        atan, sinh, cosh, tanh, asinh, acosh, atanh, sph_j0, sph_j1, sph_j2
    );

    #[inline(always)]
    fn powi(&self, n: i32) -> Self {
        TwoDir::cut(self.full().powi(n))
    }

    #[inline(always)]
    fn powf(&self, n: f64) -> Self {
        TwoDir::cut(self.full().powf(n))
    }

    #[inline(always)]
    fn log(&self, base: f64) -> Self {
        TwoDir::cut(self.full().log(base))
    }

    #[inline(always)]
    fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.full().sin_cos();
        (TwoDir::cut(s), TwoDir::cut(c))
    }

    #[inline(always)]
    fn atan2(&self, other: Self) -> Self {
        TwoDir::cut(self.full().atan2(other.full()))
    }

    #[inline(always)]
    fn mul_add(&self, a: Self, b: Self) -> Self {
        TwoDir::cut(self.full().mul_add(a.full(), b.full()))
    }

    #[inline(always)]
    fn powd(&self, exp: Self) -> Self {
        TwoDir::cut(self.full().powd(exp.full()))
    }
}
