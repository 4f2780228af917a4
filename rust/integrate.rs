//! The classical fourth-order Runge–Kutta step, fixed step size, no allocation.
//!
//! Fixed steps (not adaptive) on purpose: the controller samples on a fixed grid, logs are
//! decimated by an integer factor, and a batch of runs stays in lock-step.

use crate::lanes::Real;
use nalgebra::Complex;

/// The largest `h` with `|R(h λ)| <= 1` for RK4 on the negative real axis: `h |λ| <= 2.785`.
pub const RK4_REAL_AXIS_LIMIT: f64 = 2.785_293_563_405_282;

/// One RK4 step of `x' = f(x)` from `x` over `h`, component by component: the one step of
/// single runs and of runs in lock-step (`T` = [`Lanes`](crate::lanes::Lanes)), with the
/// same operations in each lane.
#[inline(always)]
pub fn rk4_step<T: Real, const N: usize, F>(f: F, x: &[T; N], h: f64) -> [T; N]
where
    F: Fn(&[T; N]) -> [T; N],
{
    let half = 0.5 * h;
    let k1 = f(x);
    let k2 = f(&T::add_scaled(x, &k1, half));
    let k3 = f(&T::add_scaled(x, &k2, half));
    let k4 = f(&T::add_scaled(x, &k3, h));
    // x + (k1 + (k2 + k3) 2 + k4) h/6, in that order (a product by 1 is exact).
    let sum = T::add_scaled(
        &T::add_scaled(&k1, &T::add_scaled(&k2, &k3, 1.0), 2.0),
        &k4,
        1.0,
    );
    T::add_scaled(x, &sum, h / 6.0)
}

/// `|R(z)|²` of RK4, `R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24` (squared: no `hypot`, which
/// was most of the cost of setting up each run of a batch).
fn rk4_amplification2(z: Complex<f64>) -> f64 {
    (((z / 24.0 + 1.0 / 6.0) * z + 0.5) * z * z + z + 1.0).norm_sqr()
}

/// `|R|² > GROWTH2` is `|R| > 1 + 1e-12`: growth beyond rounding.
const GROWTH2: f64 = (1.0 + 1e-12) * (1.0 + 1e-12);

/// The largest `h` with `|R(h λ)| <= 1` for every eigenvalue `λ` with `Re λ <= 0` (decaying
/// or oscillating modes; growing ones are physics, not a step-size limit). Infinite when
/// there is none.
pub fn rk4_step_limit(eigenvalues: &[Complex<f64>]) -> f64 {
    let mut limit = f64::INFINITY;
    for &lam in eigenvalues {
        let mag = lam.norm();
        if lam.re > 0.0 || mag == 0.0 {
            continue;
        }
        if lam.im == 0.0 {
            // A decaying real mode (friction, a motor's electrical pole): the closed form.
            limit = limit.min(RK4_REAL_AXIS_LIMIT / mag);
            continue;
        }
        limit = limit.min(ray_limit(lam / mag) / mag);
    }
    limit
}

/// Where the ray `r dir` (`|dir| = 1`, `Re dir <= 0`) leaves RK4's stability region: infinite
/// if it does not before `|z| = 3.2` (the region lies inside `|z| < 3`).
fn ray_limit(dir: Complex<f64>) -> f64 {
    // The region is star-shaped about 0 along these rays: scan for the first growth, then
    // bisect to a relative 2^-45.
    let (mut lo, mut hi) = (0.0, 0.0);
    let mut r = 0.0;
    while r < 3.2 {
        r += 0.05;
        if rk4_amplification2(dir * r) > GROWTH2 {
            hi = r;
            break;
        }
        lo = r;
    }
    if hi == 0.0 {
        return f64::INFINITY;
    }
    for _ in 0..45 {
        let mid = 0.5 * (lo + hi);
        if rk4_amplification2(dir * mid) > GROWTH2 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_oscillator_error_is_fourth_order() {
        // x'' = -x from (1, 0): exact solution (cos t, -sin t).
        let f = |x: &[f64; 2]| [x[1], -x[0]];
        let error = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = [1.0, 0.0];
            for _ in 0..n {
                x = rk4_step(f, &x, h);
            }
            (x[0] - 1f64.cos()).hypot(x[1] + 1f64.sin())
        };
        let ratio = error(50) / error(100);
        assert!((14.0..18.0).contains(&ratio), "error ratio {ratio}");
    }

    #[test]
    fn step_limit_along_the_axes() {
        let real = rk4_step_limit(&[Complex::new(-100.0, 0.0)]);
        assert!((real * 100.0 - RK4_REAL_AXIS_LIMIT).abs() < 1e-9, "{real}");
        let imag = rk4_step_limit(&[Complex::new(0.0, 10.0)]);
        assert!((imag * 10.0 - 8f64.sqrt()).abs() < 1e-9, "{imag}");
        assert_eq!(rk4_step_limit(&[Complex::new(5.0, 0.0)]), f64::INFINITY);
    }

    #[test]
    fn the_coarse_scan_finds_the_boundary_a_fine_scan_finds() {
        // Along 2,000 rays of the left half-plane, the first growth seen by a 0.001 scan is
        // where `ray_limit` puts the boundary (so no thin excursion of the region is skipped).
        for i in 0..2000 {
            let theta = std::f64::consts::FRAC_PI_2 * (1.0 + i as f64 / 2000.0);
            let dir = Complex::new(theta.cos(), theta.sin());
            let fine = (1..3200)
                .map(|k| k as f64 * 0.001)
                .find(|&r| rk4_amplification2(dir * r) > GROWTH2)
                .unwrap_or(f64::INFINITY);
            let coarse = ray_limit(dir);
            assert!(
                (fine - coarse).abs() <= 0.001 + 1e-12
                    || (fine.is_infinite() && coarse.is_infinite()),
                "theta {theta}: fine {fine}, coarse {coarse}"
            );
        }
    }

    #[test]
    fn real_axis_stability_limit() {
        let amplification = |z: f64| 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!((amplification(-RK4_REAL_AXIS_LIMIT).abs() - 1.0).abs() < 1e-12);
        assert!(amplification(-RK4_REAL_AXIS_LIMIT * 1.01).abs() > 1.0);
    }
}
