//! `L<W>`: W f64 values, one per trajectory, with lane-wise IEEE operations.
//!
//! Every operation is the scalar operation applied per lane (`+ − × ÷ √` are correctly rounded
//! in IEEE 754, so a vector instruction gives the bits the scalar one gives); the compiler maps
//! the fixed-size loops onto the vector registers of the instruction set the enclosing function
//! is compiled for (chosen at run time by `pulp`, see `crate::engine`). Functions with no
//! vector instruction (`sin`, `cos`, `powf`) are called per lane: the same libm routine as the
//! scalar path, so the same bits. Branches of the scalar code become [`Mask`] selects that pick
//! per lane the value the branch would have computed.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// W values, one per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct L<const W: usize>(pub [f64; W]);

/// A per-lane condition: all bits set (true) or clear (false).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask<const W: usize>(pub [u64; W]);

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for L<W> {
            type Output = L<W>;
            #[inline(always)]
            fn $f(self, o: L<W>) -> L<W> {
                let mut r = [0.0; W];
                for i in 0..W {
                    r[i] = self.0[i] $op o.0[i];
                }
                L(r)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl<const W: usize> Neg for L<W> {
    type Output = L<W>;
    #[inline(always)]
    fn neg(self) -> L<W> {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = -self.0[i];
        }
        L(r)
    }
}

macro_rules! cmp {
    ($name:ident, $op:tt) => {
        /// Lane-wise comparison (false where either side is NaN, as in scalar code).
        #[inline(always)]
        pub fn $name(self, o: L<W>) -> Mask<W> {
            let mut r = [0u64; W];
            for i in 0..W {
                r[i] = if self.0[i] $op o.0[i] { !0 } else { 0 };
            }
            Mask(r)
        }
    };
}

impl<const W: usize> L<W> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        L([x; W])
    }
    /// Lane-wise correctly rounded square root.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = self.0[i].sqrt();
        }
        L(r)
    }
    /// Lane-wise `|x|`.
    #[inline(always)]
    pub fn abs(self) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = self.0[i].abs();
        }
        L(r)
    }
    /// `f` applied per lane (libm routines: one call per lane).
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = f(self.0[i]);
        }
        L(r)
    }
    /// Lanes that are finite.
    #[inline(always)]
    pub fn finite(self) -> Mask<W> {
        let mut r = [0u64; W];
        for i in 0..W {
            r[i] = if self.0[i].is_finite() { !0 } else { 0 };
        }
        Mask(r)
    }
    cmp!(lt, <);
    cmp!(le, <=);
    cmp!(gt, >);
    cmp!(ge, >=);
    cmp!(eq, ==);
    cmp!(ne, !=);
}

impl<const W: usize> Mask<W> {
    /// Per lane: `a` where the mask is set, else `b`.
    #[inline(always)]
    pub fn select(self, a: L<W>, b: L<W>) -> L<W> {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = f64::from_bits((a.0[i].to_bits() & self.0[i]) | (b.0[i].to_bits() & !self.0[i]));
        }
        L(r)
    }
    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: Mask<W>) -> Mask<W> {
        let mut r = [0u64; W];
        for i in 0..W {
            r[i] = self.0[i] & o.0[i];
        }
        Mask(r)
    }
    /// Every lane set.
    #[inline(always)]
    pub fn all(self) -> bool {
        let mut a = !0u64;
        for i in 0..W {
            a &= self.0[i];
        }
        a != 0
    }
    /// Lane `i` set.
    #[inline(always)]
    pub fn get(self, i: usize) -> bool {
        self.0[i] != 0
    }
}
