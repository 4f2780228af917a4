//! Numbers that are one `f64` or `L` of them side by side, for code written once and run
//! either on one run or on `L` runs in lock-step (structure of arrays).
//!
//! The hot arithmetic of the crate (the sine/cosine kernels, `Model`'s accelerations, the
//! controller's feedback) is generic over [`Real`]. [`f64`] is one run; [`Lanes`] is `L`
//! runs, each lane doing exactly the IEEE-754 operations the scalar code does, in the same
//! order. So a lane's result has the same bits as the scalar result: a vectorised batch
//! equals its runs one by one by construction, not by a tolerance.
//!
//! `Lanes` is plain arrays and loops. Inlined into a function compiled for a wider
//! instruction set (see `lockstep`), LLVM turns each loop into one or a few vector
//! instructions; nothing here names an instruction set, except that on x86-64 one run's
//! [`Real::opaque`] names the register its value stays in. There is no `mul_add`: Rust never
//! fuses `a * b + c` on its own, so enabling AVX2 or AVX-512 changes speed, never bits.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// What the generic hot paths need of a number.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The same value in every lane.
    fn splat(v: f64) -> Self;
    /// Lane `i` is `f(i)` (`f(0)` for `f64`).
    fn from_fn(f: impl Fn(usize) -> f64) -> Self;
    /// `|x|`, lane-wise.
    fn abs(self) -> Self;
    /// Whether every lane is `<= bound` (false for NaN).
    fn all_le(self, bound: f64) -> bool;
    /// `f64::clamp(self, -lim, lim)` lane-wise (NaN stays NaN). `lim >= 0`, not NaN.
    fn clamp_sym(self, lim: Self) -> Self;
    /// `f` applied lane by lane to `(self, b, c)`.
    fn per_lane3(self, b: Self, c: Self, f: impl Fn(f64, f64, f64) -> (f64, f64)) -> (Self, Self);

    /// Runs side by side: 1 for `f64`, `L` for `Lanes<L>`.
    const LANES: usize;
    /// Lane `i`'s value.
    fn lane(self, i: usize) -> f64;
    /// Sets lane `i` to `v`.
    fn set_lane(&mut self, i: usize, v: f64);
    /// Lane-wise `if a < b { x } else { y }`.
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self;
    /// `f64::max` lane-wise: a NaN on either side gives the other.
    fn max(self, v: Self) -> Self;
    /// Whether some lane is `> bound` (NaN is not).
    fn any_gt(self, bound: Self) -> bool;
    /// Whether every lane of every value is finite.
    fn all_finite(values: &[Self]) -> bool;
    /// `x + k * c` for whole states, `c` the same in every lane. For lanes, one loop over
    /// every lane of every component in memory order: a loop over components, each a loop
    /// over lanes, has its lanes unrolled first and is then vectorized across the
    /// components, with gathers (AVX-512 masks a 6-component state into 8-wide vectors).
    fn add_scaled<const N: usize>(x: &[Self; N], k: &[Self; N], c: f64) -> [Self; N];
    /// The value itself, through a wall the optimiser cannot see across: no instruction, no
    /// change of value. For one run (`f64`), LLVM's SLP vectorizer would pack the two links'
    /// formulas into 2-lane vectors; wherever the links meet (`a2' - a1'`, `t1 - t2`, the 2x2
    /// solve) the packs cross lanes, a shuffle each, and a shuffle between two arithmetic
    /// operations waits out bypass delays too. A single run is one chain of dependent
    /// operations (each RK4 stage waits for the last), so every such shuffle lengthens its
    /// step. For lanes, the value itself: lanes never cross.
    fn opaque(self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_fn(f: impl Fn(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn all_le(self, bound: f64) -> bool {
        self <= bound
    }
    #[inline(always)]
    fn clamp_sym(self, lim: Self) -> Self {
        self.clamp(-lim, lim)
    }
    #[inline(always)]
    fn per_lane3(self, b: Self, c: Self, f: impl Fn(f64, f64, f64) -> (f64, f64)) -> (Self, Self) {
        f(self, b, c)
    }
    const LANES: usize = 1;
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a < b {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn max(self, v: Self) -> Self {
        f64::max(self, v)
    }
    #[inline(always)]
    fn any_gt(self, bound: Self) -> bool {
        self > bound
    }
    #[inline(always)]
    fn all_finite(values: &[Self]) -> bool {
        values.iter().all(|v| v.is_finite())
    }
    /// The angles (components 0 and 2 of every plant's state) [`opaque`](Real::opaque): they
    /// go to the sine/cosine kernel as a pair, and packed with their rates instead, as
    /// components 0, 1 and 2, 3 lie in memory, every RK4 stage would unpack them.
    #[inline(always)]
    fn add_scaled<const N: usize>(x: &[Self; N], k: &[Self; N], c: f64) -> [Self; N] {
        std::array::from_fn(|j| {
            let v = x[j] + k[j] * c;
            if j == 0 || j == 2 {
                v.opaque()
            } else {
                v
            }
        })
    }
    #[inline(always)]
    fn opaque(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let mut v = self;
            // SAFETY: an empty template: `v` stays in its register; no memory, stack or flags.
            unsafe {
                std::arch::asm!(
                    "/* {0} */",
                    inout(xmm_reg) v,
                    options(pure, nomem, nostack, preserves_flags)
                );
            }
            v
        }
        #[cfg(not(target_arch = "x86_64"))]
        self
    }
}

/// `L` values, one per run, aligned to their size ([`Width`]); build one with
/// [`Lanes::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Lanes<const L: usize>(pub [f64; L], [<Count<L> as Width>::Align; 0])
where
    Count<L>: Width;

/// The lane counts `Lanes` comes in: 1, 2, 4 and 8.
pub struct Count<const L: usize>;

/// The alignment of `Lanes<L>`: its size, so that a value never straddles two cache lines.
/// At `f64`'s 8 bytes, most stack slots of an 8-lane value (64 bytes) straddle two, and so
/// does one of its AVX2 halves in every other placement: the loops' spills and reloads
/// then pay for two lines each.
pub trait Width {
    /// A zero-sized type of that alignment.
    type Align: Copy + std::fmt::Debug + PartialEq + Send + Sync + 'static;
}

macro_rules! width {
    ($l:literal, $name:ident, $align:literal) => {
        #[doc(hidden)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[repr(align($align))]
        pub struct $name;
        impl Width for Count<$l> {
            type Align = $name;
        }
    };
}
width!(1, Align8, 8);
width!(2, Align16, 16);
width!(4, Align32, 32);
width!(8, Align64, 64);

impl<const L: usize> Lanes<L>
where
    Count<L>: Width,
{
    /// The lanes `v`.
    #[inline(always)]
    pub const fn new(v: [f64; L]) -> Self {
        Lanes(v, [])
    }

    /// Lane-wise `self > bound`, for the rare paths.
    #[inline(always)]
    pub fn gt(self, bound: Self) -> [bool; L] {
        let mut out = [false; L];
        for i in 0..L {
            out[i] = self.0[i] > bound.0[i];
        }
        out
    }

    /// Whether every lane is `0`.
    #[inline(always)]
    pub fn all_zero(self) -> bool {
        self.0.iter().fold(true, |all, &v| all & (v == 0.0))
    }
}

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        #[allow(clippy::assign_op_pattern)]
        impl<const L: usize> $trait for Lanes<L>
        where
            Count<L>: Width,
        {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                let mut out = self.0;
                for i in 0..L {
                    out[i] = out[i] $op o.0[i];
                }
                Lanes::new(out)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const L: usize> Neg for Lanes<L>
where
    Count<L>: Width,
{
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut out = self.0;
        for v in &mut out {
            *v = -*v;
        }
        Lanes::new(out)
    }
}

impl<const L: usize> Real for Lanes<L>
where
    Count<L>: Width,
{
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Lanes::new([v; L])
    }
    #[inline(always)]
    fn from_fn(f: impl Fn(usize) -> f64) -> Self {
        Lanes::new(std::array::from_fn(f))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let mut out = self.0;
        for v in &mut out {
            *v = v.abs();
        }
        Lanes::new(out)
    }
    #[inline(always)]
    fn all_le(self, bound: f64) -> bool {
        // `&`, not `&&`: no branch per lane.
        self.0.iter().fold(true, |all, &v| all & (v <= bound))
    }
    #[inline(always)]
    fn clamp_sym(self, lim: Self) -> Self {
        // f64::clamp's two tests in its order, as selects.
        let lo = -lim;
        let x = Lanes::select_lt(self, lo, lo, self);
        Lanes::select_lt(lim, x, lim, x)
    }
    #[inline(always)]
    fn per_lane3(self, b: Self, c: Self, f: impl Fn(f64, f64, f64) -> (f64, f64)) -> (Self, Self) {
        let (mut x, mut y) = (self.0, b.0);
        for i in 0..L {
            (x[i], y[i]) = f(x[i], b.0[i], c.0[i]);
        }
        (Lanes::new(x), Lanes::new(y))
    }
    const LANES: usize = L;
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        let mut out = y.0;
        for i in 0..L {
            // A select on values, not a mask kept in memory: this vectorises.
            out[i] = if a.0[i] < b.0[i] { x.0[i] } else { y.0[i] };
        }
        Lanes::new(out)
    }
    #[inline(always)]
    fn max(self, v: Self) -> Self {
        let mut out = self.0;
        for i in 0..L {
            out[i] = self.0[i].max(v.0[i]);
        }
        Lanes::new(out)
    }
    #[inline(always)]
    fn any_gt(self, bound: Self) -> bool {
        self.0
            .iter()
            .zip(&bound.0)
            .fold(false, |any, (v, b)| any | (v > b))
    }
    /// `x - x` is `0` for a finite `x` and NaN otherwise, so one sum and one test cover them
    /// all.
    #[inline(always)]
    #[allow(clippy::eq_op)]
    fn all_finite(values: &[Self]) -> bool {
        let mut z = Lanes::new([0.0; L]);
        for v in values {
            z = z + (*v - *v);
        }
        z.all_zero()
    }
    #[inline(always)]
    fn add_scaled<const N: usize>(x: &[Self; N], k: &[Self; N], c: f64) -> [Self; N] {
        let mut out = x.map(|v| v.0);
        let k = k.map(|v| v.0);
        for (o, k) in out.as_flattened_mut().iter_mut().zip(k.as_flattened()) {
            *o += *k * c;
        }
        out.map(Lanes::new)
    }
    #[inline(always)]
    fn opaque(self) -> Self {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamp_matches_f64_clamp_lane_by_lane() {
        let xs = [
            -3.0,
            -0.0,
            0.0,
            2.5,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            1.0,
        ];
        let lims = [1.0, 0.0, 0.0, 2.5, 1.0, f64::INFINITY, 2.0, 0.5];
        let got = Lanes::new(xs).clamp_sym(Lanes::new(lims));
        for i in 0..8 {
            let want = xs[i].clamp(-lims[i], lims[i]);
            assert_eq!(got.0[i].to_bits(), want.to_bits(), "lane {i}");
        }
    }

    #[test]
    fn opaque_and_add_scaled_keep_every_bit() {
        let xs = [
            -0.0,
            f64::MIN_POSITIVE / 3.0,
            f64::from_bits(0x7ff8_0000_dead_beef),
            f64::from_bits(0xfff0_0000_0000_0001),
            -f64::INFINITY,
            f64::MAX,
            1.0 / 3.0,
            -2.5e-300,
        ];
        for x in xs {
            assert_eq!(x.opaque().to_bits(), x.to_bits(), "{x:e}");
            assert_eq!(Lanes::new([x; 2]).opaque().0[1].to_bits(), x.to_bits());
        }
        // The components that go through the wall and those that do not: the same sums
        // (inputs hidden from constant folding, which need not keep a NaN's payload).
        let x: [f64; 6] = std::hint::black_box(std::array::from_fn(|j| xs[j]));
        let k: [f64; 6] = std::hint::black_box(std::array::from_fn(|j| xs[j + 2]));
        let got = f64::add_scaled(&x, &k, 0.37);
        for j in 0..6 {
            assert_eq!(
                got[j].to_bits(),
                (x[j] + k[j] * 0.37).to_bits(),
                "component {j}"
            );
        }
    }

    #[test]
    fn max_matches_f64_max_lane_by_lane() {
        let a = Lanes::new([0.0, 1.0, 2.0, 2.0, -1.0, 5.0, f64::NAN, f64::NAN]);
        let b = Lanes::new([f64::NAN, 3.0, 1.0, -1.0, f64::INFINITY, 5.0, 2.0, f64::NAN]);
        let got = Real::max(a, b);
        for i in 0..8 {
            assert_eq!(got.0[i].to_bits(), a.0[i].max(b.0[i]).to_bits(), "lane {i}");
        }
    }

    #[test]
    fn reductions() {
        assert!(Lanes::new([1.0, 3.0]).any_gt(Lanes::new([1.5, 2.5])));
        assert!(!Lanes::new([1.0, 2.0]).any_gt(Lanes::new([1.5, 2.5])));
        assert!(!Lanes::new([f64::NAN, 2.0]).any_gt(Lanes::new([1.5, 2.5])));
        let x = Lanes::new([1.0, -3.0, f64::MAX, 0.0]);
        assert!(Lanes::all_finite(&[x, x]));
        let y = Lanes::new([1.0, f64::INFINITY, 0.0, 0.0]);
        assert!(!Lanes::all_finite(&[x, y]));
        assert!(!Lanes::all_finite(&[Lanes::new([-f64::INFINITY])]));
        assert!(!Lanes::all_finite(&[Lanes::new([f64::NAN])]));
    }
}
