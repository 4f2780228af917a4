//! A fast, deterministic sine/cosine pair for the simulator's hot path, and an arctangent
//! for its smoothed Coulomb friction ([`atan`], generic over [`Real`] like the pair).
//!
//! [`sin_cos`] returns `(sin x, cos x)` within 2 ulp of the standard library's `f64::sin_cos`
//! (measured: at most 1 ulp, see the tests) for `|x| <= FAST_RANGE`, and *is* the standard
//! library's beyond it, for NaN and for the infinities.
//!
//! # Method
//! 1. **Reduction** by `π/2`, Cody–Waite with a three-part constant (fdlibm's
//!    `e_rem_pio2.c`): `k = round(x · 2/π)`, `r = x - k C1 - k C2 - k C3` with
//!    `C1 + C2 + C3 ≈ π/2`. `C1` and `C2` carry 33 significant bits, so `k C1` and `k C2`
//!    are exact for `|k| < 2^20`, and `x - k C1` is exact; the two remaining subtractions
//!    are error-free transformations (Fast2Sum, TwoSum), so `r` is carried as `hi + lo`.
//!    What is left: `|π/2 - (C1 + C2 + C3)| <= 2^-122` (half an ulp of `C3`), times `|k|`,
//!    and the rounding of `k C3`, `<= 2^-54 |k C3|`. At `|x| = 1e5` (`|k| <= 63,662`) that
//!    is `<= 1.9e-32` absolute; at `|x| = 1e3`, `<= 1.9e-34`.
//!    The error matters where `r` is tiny (`x` next to a multiple of `π/2`). By the
//!    continued fraction of `2^e / (π/2)`, no double with `|x| <= 1e5` lies closer than
//!    `6.2e-19` to a multiple of `π/2` (the closest is `x = 6411027962775774 · 2^-47
//!    ≈ 45.553`, `r ≈ 6.19e-19`), and none in `[2^16, 1e5]` closer than `1.36e-16`. So the
//!    reduced argument's relative error is below `2^-52 · 0.65` (0.65 ulp) everywhere in
//!    `|x| <= 1e5`, and below 0.2 ulp for `|x| <= 1e3`, the angles a pendulum visits.
//! 2. **Kernels** on `[-π/4, π/4]`: fdlibm's `__kernel_sin` / `__kernel_cos` minimax
//!    polynomials (degree 13 and 14; fdlibm bounds `|sin x / x - S(x)|` and
//!    `|cos x - C(x)|` by `2^-58`), with the tail `lo` of the argument, no branch, and the
//!    small terms regrouped to shorten the chain of dependent operations (see
//!    `kernel_sin_cos`). Below `|x| = π/4` the reduction is skipped: `k = 0`, and the result
//!    has the same bits as the full path (tested).
//! 3. **Quadrant** `k mod 4`, read from the bits of the rounding sum (no float-to-int
//!    conversion), selects and negates without branches: `q = 0: (s, c)`, `1: (c, -s)`,
//!    `2: (-s, -c)`, `3: (-c, s)`.
//!
//! # Determinism
//! Only IEEE-754 additions and multiplications, in a fixed order, with round-to-nearest: no
//! `mul_add`, no table, no libm call in the fast range (Rust never contracts `a * b + c`
//! into an FMA on its own, whatever the target features). The result is a pure function of
//! the bits of `x`, identical on every x86-64 CPU and in every lane of a SIMD version that
//! performs the same operations — so a vectorised batch can equal its runs one by one, bit
//! for bit. [`sin_cos_lanes`] is that version: each lane has the bits of [`sin_cos`].
//!
//! # Speed (the 2-core Xeon of issue 4; baseline x86-64 code, SSE2)
//! In the closed loop the latency of a sine/cosine pair matters more than its throughput:
//! each RK4 stage waits for it. For `|x| <= π/4` [`sin_cos`] is one short polynomial chain:
//! 11.9 ns from argument to result against 16.1 ns for the standard library's (glibc
//! `sincos`), and twice its throughput, over `[-4π, 4π]` as over `[-0.2, 0.2]`
//! (`cargo bench --bench closed_loop`, group `sin_cos`). Below `2^-27` (a settled pendulum)
//! it returns `(x, 1)` at once, as glibc does.
//! [`sin_cos`] is never inlined on purpose: inlined twice into a caller's RK4 closure, its
//! code made the closure too big for LLVM to inline, and the closure's 32-byte result then
//! returned through memory (a failed store-to-load forwarding per stage): 131 ns per
//! closed-loop step instead of 85. The simulator's hot path instead evaluates both angles
//! with [`sin_cos_lanes`] on a 2-lane vector, inlined, with one test for both: half the
//! polynomial instructions, 60 ns per closed-loop step (74 with two scalar pairs).

use crate::lanes::{Count, Lanes, Real, Width};

/// Beyond this `|x|` (and for NaN and ±∞) [`sin_cos`] calls the standard library.
/// The reduction is exact in its first steps up to `|k| < 2^20` (`|x| ≈ 1.6e6`); the error
/// analysis above is done for `|x| <= 1e5`.
pub const FAST_RANGE: f64 = 1e5;

/// Up to this `|x|`, `k = 0`: [`sin_cos`] evaluates the kernels directly, with the same bits
/// as the full path.
const SMALL: f64 = std::f64::consts::FRAC_PI_4;
/// `2^-27`: below it `sin x` rounds to `x` and `cos x` to 1 (`x^2/6 < 2^-55`), which is what
/// the kernels return; [`sin_cos`] returns them at once (also for subnormals, whose squares
/// would take the slow underflow path).
const TINY: f64 = 7.450580596923828e-9;
/// `2/π` rounded (fdlibm `invpio2`).
const INV_PIO2: f64 = f64::from_bits(0x3FE45F306DC9C883); // 6.36619772367581382433e-01
/// First 33 bits of `π/2` (fdlibm `pio2_1`).
const PIO2_1: f64 = f64::from_bits(0x3FF921FB54400000); // 1.57079632673412561417e+00
/// Next 33 bits of `π/2` (fdlibm `pio2_2`).
const PIO2_2: f64 = f64::from_bits(0x3DD0B4611A600000); // 6.07710050630396597660e-11
/// `π/2 - PIO2_1 - PIO2_2` rounded to 53 bits (fdlibm `pio2_2t`).
const PIO2_2T: f64 = f64::from_bits(0x3BA3198A2E037073); // 2.02226624879595063154e-21
/// `1.5 · 2^52`: adding it rounds to an integer (ties to even) and leaves that integer in
/// the low mantissa bits, for `|v| < 2^51`.
const ROUND_SHIFT: f64 = 6755399441055744.0;

// fdlibm k_sin.c: sin(x) ~ x + S1 x^3 + ... + S6 x^13 on [-π/4, π/4].
const S1: f64 = f64::from_bits(0xBFC5555555555549); // -1.66666666666666324348e-01
const S2: f64 = f64::from_bits(0x3F8111111110F8A6); // 8.33333333332248946124e-03
const S3: f64 = f64::from_bits(0xBF2A01A019C161D5); // -1.98412698298579493134e-04
const S4: f64 = f64::from_bits(0x3EC71DE357B1FE7D); // 2.75573137070700676789e-06
const S5: f64 = f64::from_bits(0xBE5AE5E68A2B9CEB); // -2.50507602534068634195e-08
const S6: f64 = f64::from_bits(0x3DE5D93A5ACFD57C); // 1.58969099521155010221e-10

// fdlibm k_cos.c: cos(x) ~ 1 - x^2/2 + C1 x^4 + ... + C6 x^14 on [-π/4, π/4].
const C1: f64 = f64::from_bits(0x3FA555555555554C); // 4.16666666666666019037e-02
const C2: f64 = f64::from_bits(0xBF56C16C16C15177); // -1.38888888888741095749e-03
const C3: f64 = f64::from_bits(0x3EFA01A019CB1590); // 2.48015872894767294178e-05
const C4: f64 = f64::from_bits(0xBE927E4F809C52AD); // -2.75573143513906633035e-07
const C5: f64 = f64::from_bits(0x3E21EE9EBDB4B1C4); // 2.08757232129817482790e-09
const C6: f64 = f64::from_bits(0xBDA8FAE9BE8838D4); // -1.13596475577881948265e-11

/// `(sin x, cos x)`, within 2 ulp of `x.sin_cos()` (see the module notes); exactly
/// `x.sin_cos()` for `|x| > FAST_RANGE`, NaN and ±∞ (both NaN). `sin(-0.0) = -0.0`.
///
/// ```
/// let (s, c) = dip::fastmath::sin_cos(0.5);
/// let (s0, c0) = 0.5f64.sin_cos();
/// assert!((s - s0).abs() <= 2.0 * f64::EPSILON && (c - c0).abs() <= 2.0 * f64::EPSILON);
/// ```
///
/// Not inlined (see the module notes on speed): a call costs about as much as the store and
/// reload that inlining would bring, and keeps the caller small.
#[inline(never)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax < TINY {
        // A pendulum that has settled: the kernels would round to exactly this.
        (x, 1.0)
    } else if ax <= SMALL {
        // The angles of a balancing pendulum: no reduction (k = 0).
        kernel_sin_cos0(x)
    } else {
        // NaN fails both tests and goes on too.
        reduced(x)
    }
}

/// [`sin_cos`] for `|x| > π/4` (and, equally, for any `x`): Cody–Waite reduction, kernels,
/// quadrant; the standard library outside the fast range. Out of line, so that the
/// small-angle path of [`sin_cos`] stays short.
#[inline(never)]
fn reduced(x: f64) -> (f64, f64) {
    // False for NaN too: NaN and ±∞ go to the standard library, which returns (NaN, NaN).
    let in_range = x.abs() <= FAST_RANGE;
    if !in_range {
        return x.sin_cos();
    }
    reduced_in_range(x)
}

/// [`sin_cos`] of every lane of `x`, with the bits of the scalar function in each lane: the
/// same kernels and reduction, lane by lane, and the standard library in the lanes outside
/// the fast range (NaN, ±∞, `|x| > FAST_RANGE`).
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: Lanes<L>) -> (Lanes<L>, Lanes<L>)
where
    Count<L>: Width,
{
    if x.abs().all_le(SMALL) {
        // The common case of a balancing pendulum; the full path with k = 0 has these bits.
        return kernel_sin_cos0(x);
    }
    let (s, c) = reduced_in_range(x);
    // False for NaN too. One test for all lanes, and the standard library out of line:
    // with a call per lane in the path, the compiler evaluates each lane on its own.
    if x.abs().all_le(FAST_RANGE) {
        return (s, c);
    }
    outside_fast_range(x, s, c)
}

/// `(s, c)` with the lanes of `x` outside the fast range (NaN too) from the standard library.
#[cold]
#[inline(never)]
fn outside_fast_range<const L: usize>(
    x: Lanes<L>,
    mut s: Lanes<L>,
    mut c: Lanes<L>,
) -> (Lanes<L>, Lanes<L>)
where
    Count<L>: Width,
{
    for i in 0..L {
        // Written so that NaN takes this branch too.
        let in_range = x.0[i].abs() <= FAST_RANGE;
        if !in_range {
            (s.0[i], c.0[i]) = x.0[i].sin_cos();
        }
    }
    (s, c)
}

/// The sines and cosines the dynamics take, for one run or one lane per run, with the same
/// bits per lane either way.
pub trait Trig: Real {
    /// `(sin a, cos a)` and `(sin b, cos b)`.
    fn sin_cos_pair(a: Self, b: Self) -> ((Self, Self), (Self, Self));
}

impl Trig for f64 {
    /// Both angles in one 2-lane vector: half the polynomial instructions of two calls.
    #[inline(always)]
    fn sin_cos_pair(a: f64, b: f64) -> ((f64, f64), (f64, f64)) {
        let (s, c) = sin_cos_lanes(Lanes::new([a, b]));
        ((s.0[0], c.0[0]), (s.0[1], c.0[1]))
    }
}

impl<const L: usize> Trig for Lanes<L>
where
    Count<L>: Width,
{
    #[inline(always)]
    fn sin_cos_pair(a: Self, b: Self) -> ((Self, Self), (Self, Self)) {
        (sin_cos_lanes(a), sin_cos_lanes(b))
    }
}

/// Cody–Waite reduction, kernels and quadrant, for `|x| <= FAST_RANGE` (any other lane gets
/// a meaningless value).
#[inline(always)]
fn reduced_in_range<T: Real>(x: T) -> (T, T) {
    let t = x * T::splat(INV_PIO2) + T::splat(ROUND_SHIFT);
    // The nearest integer to x 2/π (+0.0 for x = -0.0, which keeps sin(-0.0) = -0.0 below).
    let k = t - T::splat(ROUND_SHIFT);

    let a = x - k * T::splat(PIO2_1); // exact
    let p2 = k * T::splat(PIO2_2); // exact
    let b = a - p2;
    let eb = (a - b) - p2; // Fast2Sum: a - p2 = b + eb exactly
    let p3 = k * T::splat(PIO2_2T);
    let hi = b - p3;
    let bb = hi - b;
    let e3 = (b - (hi - bb)) + (-p3 - bb); // TwoSum: b - p3 = hi + e3 exactly
    let lo = e3 + eb;

    let (s, c) = kernel_sin_cos(hi, lo);
    // The quadrant k mod 4 is in the low bits of the rounding sum `t`: swap for odd q, then
    // negate sin for q in {2, 3}, cos for q in {1, 2}.
    s.per_lane3(c, t, |s, c, t| {
        // Integer selects, no branch: the lane loop vectorises.
        let q = t.to_bits() & 3;
        let odd = 0u64.wrapping_sub(q & 1);
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let sv = (cb & odd) | (sb & !odd);
        let cv = (sb & odd) | (cb & !odd);
        let sin_sign = (q & 2) << 62;
        let cos_sign = ((q + 1) & 2) << 62;
        (f64::from_bits(sv ^ sin_sign), f64::from_bits(cv ^ cos_sign))
    })
}

/// fdlibm's `__kernel_sin(x, y, 1)` and `__kernel_cos(x, y)` for `|x| <~ π/4`,
/// `|y| <~ ulp(x)`: `sin(x + y)`, `cos(x + y)`. The same polynomials and the same final
/// additions as FreeBSD's form, with the small terms grouped so that the longest chain of
/// dependent operations is shorter (about 8 instead of 11 for sin): in the simulator each
/// RK4 stage waits for this result.
#[inline(always)]
fn kernel_sin_cos<T: Real>(x: T, y: T) -> (T, T) {
    let k = T::splat;
    let z = x * x;
    let w = z * z;
    let v = z * x;
    // sin: x + (y (1 - z/2) + S1 v + v z r), fdlibm's
    // `x - ((z (y/2 - v r) - y) - v S1)` regrouped; the early terms wait for no polynomial.
    let rs = k(S2) + z * (k(S3) + z * k(S4)) + z * w * (k(S5) + z * k(S6));
    let early = (k(0.5) * z - k(1.0)) * y - v * k(S1);
    let s = x - (early - (v * z) * rs);
    // cos: 1 - z/2 + z^2 (C1 + C2 z + ... + C6 z^5), the tail of `1 - z/2` kept exactly;
    // the polynomial by Estrin's scheme in w = z^2.
    let w3 = w * w * w;
    let zrc = (w * (k(C1) + z * k(C2)) + (w * w) * (k(C3) + z * k(C4))) + w3 * (k(C5) + z * k(C6));
    let hz = k(0.5) * z;
    let one_minus_hz = k(1.0) - hz;
    let c = one_minus_hz + ((((k(1.0) - one_minus_hz) - hz) - x * y) + zrc);
    (s, c)
}

/// [`kernel_sin_cos`] with no tail (`y = +0`), with its bits (tested). For `|x| <= π/4`,
/// `z/2 - 1 < 0`, so `(z/2 - 1) y` is `-0` and `early = -0 - v S1` is `-(v S1)` exactly (also
/// when `v S1` is a zero). In the cosine, `(1 - (1 - z/2)) - z/2` is never `-0` (it is `+0`
/// or not zero), so subtracting the zero `x y` leaves it unchanged. Five operations fewer
/// per pair on the hot path.
#[inline(always)]
fn kernel_sin_cos0<T: Real>(x: T) -> (T, T) {
    let k = T::splat;
    let z = x * x;
    let w = z * z;
    let v = z * x;
    let rs = k(S2) + z * (k(S3) + z * k(S4)) + z * w * (k(S5) + z * k(S6));
    let s = x - (v * k(-S1) - (v * z) * rs);
    let w3 = w * w * w;
    let zrc = (w * (k(C1) + z * k(C2)) + (w * w) * (k(C3) + z * k(C4))) + w3 * (k(C5) + z * k(C6));
    let hz = k(0.5) * z;
    let one_minus_hz = k(1.0) - hz;
    let c = one_minus_hz + (((k(1.0) - one_minus_hz) - hz) + zrc);
    (s, c)
}

// fdlibm s_atan.c: atan(t) ~ t - t^3 (aT0 + aT1 t^2 + ... + aT10 t^20) on |t| <= 7/16.
const AT: [f64; 11] = [
    f64::from_bits(0x3FD555555555550D), // 3.33333333333329318027e-01
    f64::from_bits(0xBFC999999998EBC4), // -1.99999999998764832476e-01
    f64::from_bits(0x3FC24924920083FF), // 1.42857142725034663711e-01
    f64::from_bits(0xBFBC71C6FE231671), // -1.11111104054623557880e-01
    f64::from_bits(0x3FB745CDC54C206E), // 9.09088713343650656196e-02
    f64::from_bits(0xBFB3B0F2AF749A6D), // -7.69187620504482999495e-02
    f64::from_bits(0x3FB10D66A0D03D51), // 6.66107313738753120669e-02
    f64::from_bits(0xBFADDE2D52DEFD9A), // -5.83357013379057348645e-02
    f64::from_bits(0x3FA97B4B24760DEB), // 4.97687799461593236017e-02
    f64::from_bits(0xBFA2B4442C6A6C2F), // -3.65315727442169155270e-02
    f64::from_bits(0x3F90AD3AE322DA11), // 1.62858201153657823623e-02
];
// fdlibm s_atan.c: atan(0.5), atan(1), atan(1.5), atan(inf) = π/2 as a head and a tail.
const ATAN_HI: [f64; 4] = [
    f64::from_bits(0x3FDDAC670561BB4F),
    f64::from_bits(0x3FE921FB54442D18),
    f64::from_bits(0x3FEF730BD281F69B),
    f64::from_bits(0x3FF921FB54442D18),
];
const ATAN_LO: [f64; 4] = [
    f64::from_bits(0x3C7A2B7F222F65E2),
    f64::from_bits(0x3C81A62633145C07),
    f64::from_bits(0x3C7007887AF0CBBD),
    f64::from_bits(0x3C91A62633145C07),
];

/// All ones where `a >= b` for the four breakpoints of [`atan`] (`7/16`, `11/16`, `19/16`,
/// `39/16`), zero otherwise (and for NaN).
#[inline(always)]
fn breakpoint_masks(a: f64) -> (u64, u64, u64, u64) {
    let m = |b: f64| 0u64.wrapping_sub(u64::from(a >= b));
    (m(0.4375), m(0.6875), m(1.1875), m(2.4375))
}

/// `x` where `mask` is all ones, `y` where it is zero.
#[inline(always)]
fn select(mask: u64, x: f64, y: f64) -> f64 {
    f64::from_bits((x.to_bits() & mask) | (y.to_bits() & !mask))
}

/// `atan x` in every lane, within 1 ulp of `f64::atan` (measured over the whole range, see
/// the tests); `atan(±0) = ±0`, `atan(±∞) = ±π/2` rounded, NaN for NaN. Generic over
/// [`Real`], so one run and a lane of a batch get the same bits: the smoothed Coulomb
/// friction of [`crate::model`] calls it on the hot path, where a libm `atan` would tie the
/// bits to the C library.
///
/// # Method (fdlibm's `s_atan.c`, FreeBSD `lib/msun/src/s_atan.c`)
/// `atan(-x) = -atan(x)`, so work on `a = |x|` and copy the sign back at the end (bits, so
/// that `-0` stays `-0`). Four breakpoints reduce `a` to `|t| <= 7/16` with
/// `atan a = atan c + atan t`, `t = (a - c) / (1 + c a)` for `c = 1/2, 1, 3/2` (written
/// `(2a - 1)/(2 + a)`, `(a - 1)/(a + 1)`, `(a - 1.5)/(1 + 1.5 a)`), and
/// `atan a = π/2 + atan(-1/a)` beyond `39/16`; `atan c` is carried as a head and a tail.
/// Then `atan t = t - t (s1 + s2)` with fdlibm's degree-11 minimax polynomial in `t^2`
/// split in odd and even powers of `t^4`, and the result `hi - ((t (s1 + s2) - lo) - t)`.
/// Below the first breakpoint `hi = lo = 0` and that expression rounds exactly as
/// `t - t (s1 + s2)` (one subtraction, the same rounding), so no lane needs a branch of its
/// own: the region picks numbers (by bit masks), not code.
#[inline(always)]
pub fn atan<T: Real>(x: T) -> T {
    let a = x.abs();
    // Integer selects on the breakpoint tests, no branch (as in the quadrant of
    // `reduced_in_range`): the lane loops vectorise. NaN fails every test and stays in the
    // first region, where t = NaN.
    let (num, den) = a.per_lane3(a, a, |a, _, _| {
        let (m0, m1, m2, m3) = breakpoint_masks(a);
        let num = select(
            m3,
            -1.0,
            select(
                m2,
                a - 1.5,
                select(m1, a - 1.0, select(m0, 2.0 * a - 1.0, a)),
            ),
        );
        let den = select(
            m3,
            a,
            select(
                m2,
                1.0 + 1.5 * a,
                select(m1, a + 1.0, select(m0, 2.0 + a, 1.0)),
            ),
        );
        (num, den)
    });
    let (hi, lo) = a.per_lane3(a, a, |a, _, _| {
        let (m0, m1, m2, m3) = breakpoint_masks(a);
        let pick = |t: &[f64; 4]| {
            select(
                m3,
                t[3],
                select(m2, t[2], select(m1, t[1], select(m0, t[0], 0.0))),
            )
        };
        (pick(&ATAN_HI), pick(&ATAN_LO))
    });
    let k = T::splat;
    let t = num / den;
    let z = t * t;
    let w = z * z;
    let s1 = z
        * (k(AT[0])
            + w * (k(AT[2]) + w * (k(AT[4]) + w * (k(AT[6]) + w * (k(AT[8]) + w * k(AT[10]))))));
    let s2 = w * (k(AT[1]) + w * (k(AT[3]) + w * (k(AT[5]) + w * (k(AT[7]) + w * k(AT[9])))));
    let r = hi - ((t * (s1 + s2) - lo) - t);
    // r >= +0 here (or NaN): or-ing in the sign bit of x is atan's odd symmetry.
    r.per_lane3(x, x, |r, x, _| {
        (f64::from_bits(r.to_bits() | (x.to_bits() & (1 << 63))), 0.0)
    })
    .0
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Distance in units in the last place: how many doubles lie between `a` and `b`
    /// (0 for `+0.0` vs `-0.0`).
    fn ulps(a: f64, b: f64) -> u64 {
        fn ordered(x: f64) -> i64 {
            let i = x.to_bits() as i64;
            if i < 0 {
                i64::MIN - i
            } else {
                i
            }
        }
        ordered(a).abs_diff(ordered(b))
    }

    struct Stats {
        n: usize,
        max: [u64; 2],
        worst: [f64; 2],
        hist: [[usize; 3]; 2],
    }

    impl Stats {
        fn new() -> Self {
            Stats {
                n: 0,
                max: [0; 2],
                worst: [0.0; 2],
                hist: [[0; 3]; 2],
            }
        }

        fn add(&mut self, x: f64) {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            self.n += 1;
            for (i, d) in [ulps(s, s0), ulps(c, c0)].into_iter().enumerate() {
                self.hist[i][d.min(2) as usize] += 1;
                if d > self.max[i] {
                    self.max[i] = d;
                    self.worst[i] = x;
                }
            }
        }

        fn check(&self, what: &str) {
            println!(
                "{what}: {} points; sin: max {} ulp (at x = {:e}), {} at 0 / {} at 1 / {} at >= 2; \
                 cos: max {} ulp (at x = {:e}), {} at 0 / {} at 1 / {} at >= 2",
                self.n,
                self.max[0],
                self.worst[0],
                self.hist[0][0],
                self.hist[0][1],
                self.hist[0][2],
                self.max[1],
                self.worst[1],
                self.hist[1][0],
                self.hist[1][1],
                self.hist[1][2],
            );
            assert!(
                self.max[0] <= 2 && self.max[1] <= 2,
                "{what}: sin {} ulp at {:e}, cos {} ulp at {:e}",
                self.max[0],
                self.worst[0],
                self.max[1],
                self.worst[1]
            );
        }
    }

    /// xorshift64*: a deterministic stream of uniform numbers in [0, 1).
    struct XorShift(u64);

    impl XorShift {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let r = self.0.wrapping_mul(0x2545F4914F6CDD1D);
            (r >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn constants_are_fdlibms_values() {
        // The bit patterns above are the decimal values printed in fdlibm, rounded.
        for (c, printed) in [
            (INV_PIO2, "6.36619772367581382433e-01"),
            (PIO2_1, "1.57079632673412561417e+00"),
            (PIO2_2, "6.07710050630396597660e-11"),
            (PIO2_2T, "2.02226624879595063154e-21"),
            (S1, "-1.66666666666666324348e-01"),
            (S2, "8.33333333332248946124e-03"),
            (S3, "-1.98412698298579493134e-04"),
            (S4, "2.75573137070700676789e-06"),
            (S5, "-2.50507602534068634195e-08"),
            (S6, "1.58969099521155010221e-10"),
            (C1, "4.16666666666666019037e-02"),
            (C2, "-1.38888888888741095749e-03"),
            (C3, "2.48015872894767294178e-05"),
            (C4, "-2.75573143513906633035e-07"),
            (C5, "2.08757232129817482790e-09"),
            (C6, "-1.13596475577881948265e-11"),
        ] {
            assert_eq!(
                c.to_bits(),
                printed.parse::<f64>().unwrap().to_bits(),
                "{printed}"
            );
        }
        assert_eq!(INV_PIO2, std::f64::consts::FRAC_2_PI);
        // 33 significant bits: k C1 and k C2 are exact for |k| < 2^20.
        assert!(PIO2_1.to_bits().trailing_zeros() >= 20);
        assert!(PIO2_2.to_bits().trailing_zeros() >= 20);
    }

    #[test]
    fn dense_grid_on_four_turns_is_within_two_ulp() {
        // 2,000,001 evenly spaced points on [-4π, 4π].
        let n = 2_000_000;
        let mut st = Stats::new();
        for i in 0..=n {
            st.add(-4.0 * PI + 8.0 * PI * i as f64 / n as f64);
        }
        st.check("grid [-4π, 4π]");
    }

    #[test]
    fn random_angles_are_within_two_ulp() {
        let mut rng = XorShift(0x9E3779B97F4A7C15);
        let mut st = Stats::new();
        // Pendulum angles, the range the tests ask for, and the whole fast range.
        for _ in 0..400_000 {
            st.add((2.0 * rng.next() - 1.0) * 4.0 * PI);
        }
        for _ in 0..400_000 {
            st.add((2.0 * rng.next() - 1.0) * 1e3);
        }
        for _ in 0..200_000 {
            st.add((2.0 * rng.next() - 1.0) * FAST_RANGE);
        }
        // Small angles at every scale, down to subnormals: log-uniform magnitudes.
        for _ in 0..100_000 {
            let x = (-700.0 * rng.next()).exp2() * 0.8;
            st.add(if rng.next() < 0.5 { -x } else { x });
        }
        st.check("random");
    }

    #[test]
    fn arguments_next_to_multiples_of_half_pi_are_within_two_ulp() {
        let mut st = Stats::new();
        // The doubles closest to k π/2, for k up to the end of the fast range, and their
        // neighbours: here the reduction cancels most of the argument's bits.
        let mut k = 1.0f64;
        while k * std::f64::consts::FRAC_PI_2 < FAST_RANGE {
            let x0 = k * std::f64::consts::FRAC_PI_2;
            for d in -3i64..=3 {
                let x = f64::from_bits((x0.to_bits() as i64 + d) as u64);
                st.add(x);
                st.add(-x);
            }
            k += if k < 2000.0 { 1.0 } else { 97.0 };
        }
        // The hardest cases per binade (from the continued fractions of 2^e / (π/2)):
        // x = m 2^e, with |x - k π/2| down to 6.2e-19.
        for (m, e) in [
            (7074237752028440u64, -52),
            (7074237752028440, -51),
            (5305678314021330, -50),
            (5305678314021330, -49),
            (5305678314021330, -48),
            (6411027962775774, -47),
            (6411027962775774, -46),
            (6411027962775774, -45),
            (6411027962775774, -44),
            (6411027962775774, -43),
            (6411027962775774, -42),
            (6411027962775774, -41),
            (6411027962775774, -40),
            (6411027962775774, -39),
            (6411027962775774, -38),
            (6331365068168276, -37),
            (6331365068168276, -36),
        ] {
            let x = m as f64 * (e as f64).exp2();
            for d in -2i64..=2 {
                let y = f64::from_bits((x.to_bits() as i64 + d) as u64);
                st.add(y);
                st.add(-y);
            }
        }
        st.check("near k π/2");
    }

    #[test]
    fn special_values() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}: ({s}, {c})");
        }
        let (s, c) = sin_cos(-0.0);
        assert!(s == 0.0 && s.is_sign_negative() && c == 1.0, "({s}, {c})");
        let (s, c) = sin_cos(0.0);
        assert!(s == 0.0 && s.is_sign_positive() && c == 1.0, "({s}, {c})");
        // Tiny and subnormal: sin x = x exactly, cos x = 1.
        for x in [1e-300, -1e-300, 5e-324, -5e-324, f64::MIN_POSITIVE, 1e-9] {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), x.sin().to_bits(), "{x:e}");
            assert_eq!(c, 1.0);
        }
        // Beyond the fast range: the standard library's bits.
        for x in [1e5 + 1.0, -3e7, 1e22, f64::MAX, -f64::MAX] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (s0.to_bits(), c0.to_bits()),
                "{x:e}"
            );
        }
        // Exact quadrant boundaries of the fast range are within it.
        for x in [FAST_RANGE, -FAST_RANGE] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(ulps(s, s0) <= 2 && ulps(c, c0) <= 2);
        }
    }

    #[test]
    fn pythagoras_and_symmetry() {
        let mut rng = XorShift(12345);
        for _ in 0..200_000 {
            let x = (2.0 * rng.next() - 1.0) * 1e3;
            let (s, c) = sin_cos(x);
            assert!((s * s + c * c - 1.0).abs() <= 4.0 * f64::EPSILON, "{x}");
            // Odd sine, even cosine, exactly: the reduction is symmetric in x.
            let (sn, cn) = sin_cos(-x);
            assert_eq!((sn.to_bits(), cn.to_bits()), ((-s).to_bits(), c.to_bits()));
            assert!(s.abs() <= 1.0 && c.abs() <= 1.0);
        }
    }

    #[test]
    fn the_pair_and_the_small_path_have_the_bits_of_the_full_path() {
        let mut rng = XorShift(777);
        for i in 0..200_000 {
            // Both small, one small, none small, and exactly at the ±π/4 switch.
            let w = [0.2, 1.0, 4.0, 1e3][i % 4];
            let a = (2.0 * rng.next() - 1.0) * w;
            let b = (2.0 * rng.next() - 1.0) * w;
            let (s, c) = sin_cos_lanes(Lanes::new([a, b]));
            let (p, q) = ((s.0[0], c.0[0]), (s.0[1], c.0[1]));
            let bits = |v: (f64, f64)| (v.0.to_bits(), v.1.to_bits());
            assert_eq!((bits(p), bits(q)), (bits(sin_cos(a)), bits(sin_cos(b))));
            // The small path (k = 0, no reduction) is the full path with k = 0.
            if a.abs() <= SMALL {
                assert_eq!(bits(sin_cos(a)), bits(reduced(a)), "{a:e}");
            }
        }
        // The tiny path (x, 1) is what the kernels give.
        for i in 0..100_000 {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            let x = (-1100.0 * rng.next()).exp2() * TINY * sign;
            let bits = |v: (f64, f64)| (v.0.to_bits(), v.1.to_bits());
            assert_eq!(
                bits(kernel_sin_cos(x, 0.0)),
                (x.to_bits(), 1f64.to_bits()),
                "{x:e}"
            );
            assert_eq!(bits(sin_cos(x)), bits(reduced(x)), "{x:e}");
        }
        assert_eq!(TINY, (-27f64).exp2());
        let below_tiny = f64::from_bits(TINY.to_bits() - 1);
        for x in [
            SMALL,
            -SMALL,
            f64::from_bits(SMALL.to_bits() + 1),
            0.0,
            -0.0,
            TINY,
            below_tiny,
        ] {
            let bits = |v: (f64, f64)| (v.0.to_bits(), v.1.to_bits());
            assert_eq!(bits(sin_cos(x)), bits(reduced(x)), "{x:e}");
        }
        let (s, c) = sin_cos_lanes(Lanes::new([f64::NAN, 0.5]));
        assert!(s.0[0].is_nan() && c.0[0].is_nan() && (s.0[1], c.0[1]) == sin_cos(0.5));
    }

    #[test]
    fn the_tail_free_kernel_has_the_bits_of_the_full_kernel() {
        let mut rng = XorShift(99);
        let bits = |v: (f64, f64)| (v.0.to_bits(), v.1.to_bits());
        for i in 0..400_000 {
            let x = match i % 4 {
                0 => (2.0 * rng.next() - 1.0) * SMALL,
                1 => (2.0 * rng.next() - 1.0) * 1e-3,
                2 => (2.0 * rng.next() - 1.0) * (-60.0 * rng.next()).exp2(),
                _ => (2.0 * rng.next() - 1.0) * (-1074.0 * rng.next()).exp2(),
            };
            assert_eq!(
                bits(kernel_sin_cos0(x)),
                bits(kernel_sin_cos(x, 0.0)),
                "{x:e}"
            );
        }
        for x in [0.0, -0.0, SMALL, -SMALL, TINY, -TINY, f64::from_bits(1)] {
            assert_eq!(
                bits(kernel_sin_cos0(x)),
                bits(kernel_sin_cos(x, 0.0)),
                "{x:e}"
            );
        }
    }

    #[test]
    fn lanes_have_the_bits_of_the_scalar_function() {
        let mut rng = XorShift(4242);
        let bits = |v: (f64, f64)| (v.0.to_bits(), v.1.to_bits());
        let specials = [
            0.0,
            -0.0,
            TINY,
            -TINY,
            f64::from_bits(1),
            SMALL,
            -f64::from_bits(SMALL.to_bits() + 1),
            FAST_RANGE,
            -f64::from_bits(FAST_RANGE.to_bits() + 1),
            1e300,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            6411027962775774.0 * (-47f64).exp2(),
        ];
        for i in 0..100_000 {
            let w = [0.2, 1.0, 4.0, 1e3, 2e5][i % 5];
            let mut x = [0.0; 8];
            for v in &mut x {
                *v = (2.0 * rng.next() - 1.0) * w;
            }
            // Now and then a special value in a random lane, among ordinary ones.
            if i % 7 == 0 {
                x[i % 8] = specials[(i / 7) % specials.len()];
            }
            let (s, c) = sin_cos_lanes(Lanes::new(x));
            for j in 0..8 {
                assert_eq!(
                    bits((s.0[j], c.0[j])),
                    bits(sin_cos(x[j])),
                    "lane {j}: {:e}",
                    x[j]
                );
            }
            let (s, c) = sin_cos_lanes(Lanes::new([x[0], x[1]]));
            assert_eq!(bits((s.0[1], c.0[1])), bits(sin_cos(x[1])), "{:e}", x[1]);
        }
    }

    #[test]
    fn deterministic_bits() {
        // The same bits every call, and from a differently ordered batch.
        let xs: Vec<f64> = (0..10_000).map(|i| (i as f64 - 5000.0) * 1.37e-3).collect();
        let once: Vec<(u64, u64)> = xs
            .iter()
            .map(|&x| {
                let (s, c) = sin_cos(x);
                (s.to_bits(), c.to_bits())
            })
            .collect();
        for (i, &x) in xs.iter().enumerate().rev() {
            let (s, c) = sin_cos(std::hint::black_box(x));
            assert_eq!((s.to_bits(), c.to_bits()), once[i]);
        }
    }

    #[test]
    fn atan_is_within_one_ulp_of_std() {
        // Dense near the breakpoints and zero, log-uniform over the whole range, and the
        // smoothed-friction arguments k w of a pendulum (|k w| up to a few thousand).
        let mut rng = XorShift(2718);
        let mut worst = (0u64, 0.0);
        let mut check = |x: f64| {
            let got = atan(x);
            let d = ulps(got, x.atan());
            if d > worst.0 {
                worst = (d, x);
            }
        };
        for b in [0.0f64, 0.4375, 0.6875, 1.1875, 2.4375, 1.0] {
            let mut v = f64::from_bits(b.to_bits().saturating_sub(2000));
            for _ in 0..4000 {
                check(v);
                check(-v);
                v = f64::from_bits(v.to_bits() + 1);
            }
        }
        for _ in 0..400_000 {
            let e = 140.0 * rng.next() - 70.0;
            check((2.0 * rng.next() - 1.0) * e.exp2());
            check((2.0 * rng.next() - 1.0) * 5000.0);
        }
        for e in [-1074.0f64, -1022.0, -600.0, 600.0, 1023.0] {
            check(e.exp2());
        }
        check(f64::MAX);
        assert!(worst.0 <= 1, "{} ulp at {:e}", worst.0, worst.1);
    }

    #[test]
    fn atan_special_values() {
        assert_eq!(atan(0.0f64).to_bits(), 0.0f64.to_bits());
        assert_eq!(atan(-0.0f64).to_bits(), (-0.0f64).to_bits());
        assert_eq!(atan(f64::INFINITY), std::f64::consts::FRAC_PI_2);
        assert_eq!(atan(-f64::INFINITY), -std::f64::consts::FRAC_PI_2);
        assert!(atan(f64::NAN).is_nan());
        assert_eq!(atan(1.0f64), std::f64::consts::FRAC_PI_4);
        let tiny = f64::from_bits(1);
        assert_eq!(atan(tiny), tiny);
        assert_eq!(atan(-tiny), -tiny);
    }

    #[test]
    fn atan_lanes_have_the_bits_of_the_scalar_function() {
        let mut rng = XorShift(31337);
        let specials = [
            0.0,
            -0.0,
            0.4375,
            -0.6875,
            1.1875,
            2.4375,
            f64::from_bits(1),
            f64::MAX,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ];
        for i in 0..50_000 {
            let w = [0.5, 3.0, 100.0, 1e8][i % 4];
            let mut x = [0.0; 8];
            for v in &mut x {
                *v = (2.0 * rng.next() - 1.0) * w;
            }
            if i % 5 == 0 {
                x[i % 8] = specials[(i / 5) % specials.len()];
            }
            let got = atan(Lanes::new(x));
            for j in 0..8 {
                assert_eq!(
                    got.0[j].to_bits(),
                    atan(x[j]).to_bits(),
                    "lane {j}: {:e}",
                    x[j]
                );
            }
        }
    }
}
