//! Linear-quadratic regulators: the gains of the continuous and discrete LQR problems.
//!
//! [`lqr`] and [`dlqr`] return the same triple as python-control: the gain `K` of `u = -K x`,
//! the stabilizing Riccati solution `S` and the closed-loop eigenvalues `E` of `A - B K`.
//! [`care`] and [`dare`] return `S` alone, [`care_residual`] and [`dare_residual`] check a
//! given one. Every entry point validates its arguments (naming the bad one) and runs the PBH
//! test ([`check_stabilizable`]) before solving, so an unreachable unstable mode gets its own
//! error; how the equations are solved, and why that way, is in [`crate::riccati`].
//! Every solution is checked before it is returned: relative residual below `1e-8` and a
//! stable `A - B K`, otherwise [`Error::Riccati`] says why.

use crate::dense::{check_all_entries, check_input, check_square, fmt_matrix};
use crate::error::{Error, Result};
use crate::riccati::{relative, riccati, Problem};
use crate::state_space::eigenvalues;
use nalgebra::{Complex, DMatrix, SVD};

/// A mode is uncontrollable when `sigma_min([A - λI, B]) <= PBH_TOL sigma_max`, and
/// "not stable" when `Re λ >= -PBH_TOL ||A||` (continuous) or `|λ| >= 1 - PBH_TOL` (discrete).
/// Eigenvalues of a non-normal or defective `A` carry errors far above rounding level, so
/// the test has to be looser than `eps`; anything closer to the boundary makes the Riccati
/// equation itself too ill-conditioned to trust.
const PBH_TOL: f64 = 1e-8;

/// The result of an LQR design, as python-control's `lqr` / `dlqr` return it.
#[derive(Debug, Clone, PartialEq)]
pub struct Lqr {
    /// State-feedback gain of `u = -K x`, m x n.
    pub k: DMatrix<f64>,
    /// Stabilizing solution of the Riccati equation, n x n, symmetric positive semidefinite.
    pub s: DMatrix<f64>,
    /// Closed-loop eigenvalues of `A - B K`, sorted by (real part, imaginary part) ascending.
    pub e: Vec<Complex<f64>>,
}

/// Continuous-time LQR: minimizes `∫ x'Qx + u'Ru dt` subject to `x' = A x + B u`.
///
/// `K = R^-1 B' S` with `S` from [`care`].
///
/// # Errors
/// As [`care`], and [`Error::Riccati`] if the closed-loop eigenvalues cannot be computed.
///
/// ```
/// # use nalgebra::DMatrix;
/// // Scalar integrator x' = u: S = sqrt(q r), K = sqrt(q / r), E = [-sqrt(q / r)].
/// let one = |v: f64| DMatrix::from_element(1, 1, v);
/// let d = dip::lqr::lqr(&one(0.0), &one(1.0), &one(4.0), &one(1.0)).unwrap();
/// assert!((d.s[(0, 0)] - 2.0).abs() < 1e-12 && (d.k[(0, 0)] - 2.0).abs() < 1e-12);
/// assert!((d.e[0].re + 2.0).abs() < 1e-12);
/// ```
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr> {
    let (s, k) = solve(a, b, q, r, false)?;
    let e = closed_loop_eigenvalues(a, b, &k)?;
    Ok(Lqr { k, s, e })
}

/// Discrete-time LQR: minimizes `Σ x'Qx + u'Ru` subject to `x[k+1] = A x[k] + B u[k]`.
///
/// `K = (R + B'SB)^-1 B'SA` with `S` from [`dare`].
///
/// # Errors
/// As [`dare`], and [`Error::Riccati`] if the closed-loop eigenvalues cannot be computed.
pub fn dlqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr> {
    let (s, k) = solve(a, b, q, r, true)?;
    let e = closed_loop_eigenvalues(a, b, &k)?;
    Ok(Lqr { k, s, e })
}

/// Stabilizing solution `S` of the continuous algebraic Riccati equation
/// `A'S + SA - SBR^-1B'S + Q = 0`, the one for which `A - BR^-1B'S` is stable.
///
/// Shapes: `A` n x n, `B` n x m, `Q` n x n symmetric positive semidefinite, `R` m x m
/// symmetric positive definite.
///
/// # Errors
/// [`Error::DimensionMismatch`] or [`Error::InvalidParameter`] for a bad argument (named);
/// [`Error::NotStabilizable`] if an unstable mode of `A` cannot be reached through `B`;
/// [`Error::Riccati`] if the Hamiltonian has eigenvalues on or near the imaginary axis
/// (an unobservable mode of `(Q, A)` on it), or if the computed solution fails its residual
/// or stability check. Where no solution was formed, its `residual` is NaN.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    solve(a, b, q, r, false).map(|(s, _)| s)
}

/// Stabilizing solution `S` of the discrete algebraic Riccati equation
/// `S = A'SA - A'SB(R + B'SB)^-1B'SA + Q`, the one for which `A - B K` has all eigenvalues
/// inside the unit circle.
///
/// # Errors
/// As [`care`], with "unit circle" in place of "imaginary axis".
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    solve(a, b, q, r, true).map(|(s, _)| s)
}

/// Relative residual of `S` in the CARE:
/// `||A'S + SA - SBR^-1B'S + Q||_F / (||Q|| + ||A'S|| + ||SA|| + ||SBR^-1B'S||)`.
///
/// # Errors
/// The argument checks of [`care`] (but not stabilizability), and `S` must be n x n, finite.
pub fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Result<f64> {
    let p = Problem::new(a, b, q, r)?;
    p.check_solution_arg(s)?;
    Ok(relative(p.care_residual(s)))
}

/// Relative residual of `S` in the DARE:
/// `||A'SA - F + Q - S||_F / (||Q|| + ||A'SA|| + ||F|| + ||S||)` with `F = A'SB(R + B'SB)^-1B'SA`.
/// Infinite if `R + B'SB` is singular.
///
/// # Errors
/// As [`care_residual`].
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Result<f64> {
    let p = Problem::new(a, b, q, r)?;
    p.check_solution_arg(s)?;
    Ok(p.dare_residual(s).map_or(f64::INFINITY, relative))
}

/// `(S, K)` of the validated, stabilizable problem: the arguments are checked first (so a
/// bad `Q` is named before an unreachable mode is), then the PBH test, then the solver.
fn solve(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    discrete: bool,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let p = Problem::new(a, b, q, r)?;
    check_stabilizable(a, b, discrete)?;
    p.solve(discrete)
}

/// PBH test: every eigenvalue `λ` of `A` that is not stable (`Re λ >= 0`, or `|λ| >= 1` if
/// `discrete`, both up to a small tolerance) must leave `[A - λI, B]` with full row rank.
///
/// # Errors
/// [`Error::NotStabilizable`] naming the first offending eigenvalue; shape and finiteness
/// errors for `A` and `B` as in [`care`].
pub fn check_stabilizable(a: &DMatrix<f64>, b: &DMatrix<f64>, discrete: bool) -> Result<()> {
    let n = check_square("A", a)?;
    let m = check_input(b, n)?;
    check_all_entries(&[("A", a), ("B", b)])?;
    let eigs = eigenvalues(a).ok_or_else(|| {
        Error::invalid(
            "A",
            fmt_matrix(a),
            "a matrix whose eigenvalues can be computed (the QR iteration did not converge)",
        )
    })?;
    // Rank decisions on a badly scaled pair (a motor's friction at 1e5 beside unit angles)
    // need balanced rows and columns: the PBH test runs on D^-1 A D, D^-1 B (same
    // eigenvalues, same controllability) with each column of B scaled to the norm of A.
    let (a, b) = &balanced(a, b);
    let re_tol = PBH_TOL * a.norm();
    for lam in eigs {
        let unstable = if discrete {
            lam.norm() >= 1.0 - PBH_TOL
        } else {
            lam.re >= -re_tol
        };
        // [A - conj(λ) I, B] is the conjugate of [A - λI, B], with the same singular
        // values: of a pair (sorted `re - i im` first, the one an error names) test one.
        if !unstable || lam.im > 0.0 {
            continue;
        }
        // One SVD of an n x (n + m) matrix per unstable eigenvalue: real arithmetic for a
        // real one, about a quarter of the cost of the complex SVD.
        let sv = if lam.im == 0.0 {
            let pbh = DMatrix::from_fn(n, n + m, |i, j| {
                if j < n {
                    a[(i, j)] - if i == j { lam.re } else { 0.0 }
                } else {
                    b[(i, j - n)]
                }
            });
            SVD::try_new(pbh, false, false, f64::EPSILON, 1000).map(|s| s.singular_values)
        } else {
            let pbh = DMatrix::from_fn(n, n + m, |i, j| {
                if j < n {
                    Complex::new(a[(i, j)], 0.0) - if i == j { lam } else { Complex::ZERO }
                } else {
                    Complex::new(b[(i, j - n)], 0.0)
                }
            });
            SVD::try_new(pbh, false, false, f64::EPSILON, 1000).map(|s| s.singular_values)
        }
        .ok_or_else(|| riccati("the SVD of the PBH test did not converge", f64::NAN))?;
        if sv.min() <= PBH_TOL * sv.max() {
            return Err(Error::NotStabilizable {
                eigenvalue: format!("{lam}"),
            });
        }
    }
    Ok(())
}

/// Parlett–Reinsch balancing by powers of two, `(D^-1 A D, D^-1 B)` with the columns of the
/// second scaled to the norm of the first.
fn balanced(a: &DMatrix<f64>, b: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let (mut a, mut b) = (a.clone(), b.clone());
    let mut converged = false;
    let mut sweeps = 0;
    while !converged && sweeps < 100 {
        converged = true;
        sweeps += 1;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&k| k != i).map(|k| a[(k, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&k| k != i).map(|k| a[(i, k)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut cc, mut rr, mut f) = (c, r, 1.0);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                converged = false;
                // x_i -> f x_i: row i of A and B divided by f, column i of A multiplied.
                for k in 0..n {
                    a[(i, k)] /= f;
                    a[(k, i)] *= f;
                }
                for k in 0..b.ncols() {
                    b[(i, k)] /= f;
                }
            }
        }
    }
    let scale = a.norm().max(f64::MIN_POSITIVE);
    for mut col in b.column_iter_mut() {
        let norm = col.norm();
        if norm > 0.0 {
            col *= scale / norm;
        }
    }
    (a, b)
}

/// Eigenvalues of `A - B K`, sorted, and the error if they cannot be computed.
fn closed_loop_eigenvalues(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<Vec<Complex<f64>>> {
    eigenvalues(&(a - b * k)).ok_or_else(|| {
        riccati(
            "the closed-loop eigenvalues could not be computed",
            f64::NAN,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lyapunov::solve_lyapunov;

    fn one(v: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, v)
    }

    fn paper() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, 44.145, 0.0, -14.715, 0.0, 0.0, 0.0, 0.0, 1.0, -44.145, 0.0,
                29.43, 0.0,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 6.0, -6.0, 0.0, 0.0, -6.0, 12.0]);
        let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        (a, b, c.transpose() * &c, DMatrix::identity(2, 2))
    }

    /// xorshift64*: deterministic, dependency-free, good enough for test matrices.
    struct Rng(u64);
    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
            DMatrix::from_fn(r, c, |_, _| self.uniform())
        }
    }

    /// Coefficients of prod (s - λ), highest power first, leading 1.
    fn char_poly(e: &[Complex<f64>]) -> Vec<f64> {
        let mut c = vec![Complex::new(1.0, 0.0)];
        for &lam in e {
            let mut next = c.clone();
            next.push(Complex::ZERO);
            for (i, &ci) in c.iter().enumerate() {
                next[i + 1] -= ci * lam;
            }
            c = next;
        }
        c.iter().map(|z| z.re).collect()
    }

    fn assert_err_name<T: std::fmt::Debug>(r: Result<T>, want: &str) {
        match r {
            Err(Error::InvalidParameter { name, .. })
            | Err(Error::DimensionMismatch { name, .. }) => {
                assert_eq!(name, want)
            }
            other => panic!("expected an error naming {want}, got {other:?}"),
        }
    }

    #[test]
    fn scalar_integrator_closed_form() {
        for &(q, r) in &[
            (1.0, 1.0),
            (4.0, 1.0),
            (1.0, 9.0),
            (1e-6, 1e3),
            (250.0, 0.01),
        ] {
            let d = lqr(&one(0.0), &one(1.0), &one(q), &one(r)).unwrap();
            let (s, k) = ((q * r).sqrt(), (q / r).sqrt());
            assert!(
                (d.s[(0, 0)] - s).abs() <= 1e-13 * s,
                "q={q} r={r}: S={}",
                d.s
            );
            assert!(
                (d.k[(0, 0)] - k).abs() <= 1e-13 * k,
                "q={q} r={r}: K={}",
                d.k
            );
            assert!((d.e[0] - Complex::new(-k, 0.0)).norm() <= 1e-13 * k);
        }
    }

    #[test]
    fn scalar_continuous_general_and_q_zero() {
        // a s + s a - s² b²/r + q = 0  =>  s = r (a + sqrt(a² + b² q / r)) / b².
        for &(a, b, q, r) in &[
            (2.0, 1.0, 0.0, 1.0),
            (-1.0, 2.0, 3.0, 0.5),
            (3.0, -0.5, 1.0, 2.0),
        ] {
            let s = care(&one(a), &one(b), &one(q), &one(r)).unwrap()[(0, 0)];
            let exact = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
            assert!(
                (s - exact).abs() <= 1e-13 * exact.abs().max(1.0),
                "{s} vs {exact}"
            );
        }
    }

    #[test]
    fn scalar_discrete_closed_form() {
        // b² s² + (r - a² r - q b²) s - q r = 0, positive root.
        for &(a, b, q, r) in &[
            (1.0, 1.0, 1.0, 1.0),
            (0.5, 1.0, 2.0, 1.0),
            (1.2, 0.3, 1.0, 0.1),
            (-3.0, 2.0, 0.5, 4.0),
            (2.0, 1.0, 0.0, 1.0), // Q = 0 with unstable A: the fallback path, s = 3
            (0.0, 1.0, 1.0, 1.0), // A = 0: s = q
        ] {
            let d = dlqr(&one(a), &one(b), &one(q), &one(r)).unwrap();
            let p = r - a * a * r - q * b * b;
            let s = (-p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
            let k = b * s * a / (r + b * b * s);
            assert!(
                (d.s[(0, 0)] - s).abs() <= 1e-13 * s.max(1.0),
                "{a} {b}: {} vs {s}",
                d.s
            );
            assert!(
                (d.k[(0, 0)] - k).abs() <= 1e-13 * k.abs().max(1.0),
                "{} vs {k}",
                d.k
            );
            assert!((d.e[0].re - (a - b * k)).abs() <= 1e-13 && d.e[0].im == 0.0);
        }
    }

    #[test]
    fn tiny_and_huge_weights_keep_the_closed_forms() {
        // Issue 5: with Q = R = 3.06e-304 dlqr returned S 1.5 % off (5.93e-304 for 6.02e-304)
        // and lqr with Q = 1.26e-188 4 % off, the residual check blind to it (its squares
        // underflowed). The closed forms are written in Q / R and S / R, which stay finite.
        for &(a, b, q, r) in &[
            (3.91415437, 3.91415437, 3.05997111e-304, 3.05997111e-304),
            (3.91415437, 3.91415437, 3.05997111e+149, 3.05997111e+149),
            (0.5, 1.0, 1e-200, 1e-100),
            (1.2, 0.3, 1e140, 1e149),
        ] {
            let d = dlqr(&one(a), &one(b), &one(q), &one(r)).unwrap();
            let qr = q / r;
            let p = 1.0 - a * a - qr * b * b;
            let disc = (p * p + 4.0 * b * b * qr).sqrt();
            // The root without cancellation on either sign of p.
            let s_r = if p > 0.0 {
                2.0 * qr / (p + disc)
            } else {
                (disc - p) / (2.0 * b * b)
            };
            let k = b * s_r * a / (1.0 + b * b * s_r);
            let got = d.s[(0, 0)] / r;
            assert!(
                (got - s_r).abs() <= 1e-12 * s_r,
                "dlqr q={q:e} r={r:e}: S/R {got} vs {s_r}"
            );
            assert!((d.k[(0, 0)] - k).abs() <= 1e-12 * k.abs(), "{} vs {k}", d.k);
        }
        for &(a, b, q, r) in &[
            (-2.7050371, 1.0956935, 1.26122271e-188, 1.0956935),
            (-2.7050371, 1.0956935, 1.0, 1e-250),
            (0.7, 2.0, 1e-290, 1e-280),
            (0.0, 1.0, 1e140, 1e-5),
        ] {
            let d = lqr(&one(a), &one(b), &one(q), &one(r)).unwrap();
            // The stabilizing root of 2 a S - S^2 b^2 / r + q = 0, S = r (a + root) / b^2 =
            // q / (root - a), each form where it does not cancel.
            let root = (a * a + b * b * (q / r)).sqrt();
            let s = if a > 0.0 {
                r * (a + root) / (b * b)
            } else {
                q / (root - a)
            };
            assert!(
                (d.s[(0, 0)] - s).abs() <= 1e-12 * s,
                "lqr q={q:e} r={r:e}: {} vs {s:e}",
                d.s
            );
            assert!((d.e[0].re + root).abs() <= 1e-12 * root, "{:?}", d.e);
        }
    }

    #[test]
    fn paper_gain_and_closed_loop_polynomial() {
        let (a, b, q, r) = paper();
        let d = lqr(&a, &b, &q, &r).unwrap();
        let k_paper = DMatrix::from_row_slice(
            2,
            4,
            &[
                14.0666, 2.8816, 1.1348, 1.0010, -3.1814, 0.1161, 4.8456, 0.9957,
            ],
        );
        assert!((&d.k - &k_paper).amax() <= 5e-5, "K = {}", d.k);
        let poly = char_poly(&d.e);
        // The printed digits, each to half a unit of its last place.
        for (c, (printed, half_ulp)) in poly[1..].iter().zip([
            (22.536, 5e-4),
            (180.36, 5e-3),
            (598.66, 5e-3),
            (707.97, 5e-3),
        ]) {
            assert!((c - printed).abs() <= half_ulp, "{poly:?}");
        }
        assert!(care_residual(&a, &b, &q, &r, &d.s).unwrap() < 1e-14);
        assert!((&d.s - d.s.transpose()).amax() == 0.0);
        assert!(d
            .e
            .windows(2)
            .all(|w| (w[0].re, w[0].im) <= (w[1].re, w[1].im)));
    }

    #[test]
    fn random_systems_have_tiny_residuals() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut worst = (0.0f64, 0.0f64);
        for n in 1..=8 {
            for m in 1..=3 {
                for _ in 0..4 {
                    // Unstable A (spectral radius ~1.5 sqrt(n)/sqrt(3)), generic B (so
                    // controllable), Q of rank possibly below n, R well away from singular.
                    let a = rng.matrix(n, n) * 1.5;
                    let b = rng.matrix(n, m);
                    let l = rng.matrix(n, n.div_ceil(2));
                    let q = &l * l.transpose();
                    let rm = rng.matrix(m, m);
                    let r = &rm * rm.transpose() + DMatrix::identity(m, m) * 0.1;

                    let c = lqr(&a, &b, &q, &r).unwrap();
                    let res = care_residual(&a, &b, &q, &r, &c.s).unwrap();
                    assert!(res < 1e-12, "care n={n} m={m}: {res:e}");
                    assert!(c.e.iter().all(|z| z.re < 0.0));
                    worst.0 = worst.0.max(res);

                    let d = dlqr(&a, &b, &q, &r).unwrap();
                    let res = dare_residual(&a, &b, &q, &r, &d.s).unwrap();
                    assert!(res < 1e-12, "dare n={n} m={m}: {res:e}");
                    assert!(d.e.iter().all(|z| z.norm() < 1.0));
                    worst.1 = worst.1.max(res);
                }
            }
        }
        eprintln!(
            "worst relative residuals: care {:e}, dare {:e}",
            worst.0, worst.1
        );
    }

    #[test]
    fn gains_are_optimal_against_perturbation() {
        // The LQR cost x0' S x0 of K is not beaten by nearby stabilizing gains: check through
        // the closed-loop Lyapunov equation, independent of the Riccati solver.
        let (a, b, q, r) = paper();
        let d = lqr(&a, &b, &q, &r).unwrap();
        let cost = |k: &DMatrix<f64>| {
            let ac = &a - &b * k;
            solve_lyapunov(&ac, &-(&q + k.transpose() * &r * k))
                .unwrap()
                .trace()
        };
        let best = cost(&d.k);
        assert!((best - d.s.trace()).abs() <= 1e-10 * best);
        let mut rng = Rng(7);
        for _ in 0..20 {
            let k = &d.k + rng.matrix(2, 4) * 1e-3;
            assert!(cost(&k) >= best);
        }
    }

    #[test]
    fn not_stabilizable() {
        // The unstable mode x2' = x2 is not reached by B.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let q = DMatrix::identity(2, 2);
        let r = one(1.0);
        for result in [
            lqr(&a, &b, &q, &r).err(),
            dlqr(&(&a * 2.0), &b, &q, &r).err(),
        ] {
            match result {
                Some(Error::NotStabilizable { eigenvalue }) => {
                    assert!(
                        ["1+0i", "2+0i"].contains(&eigenvalue.as_str()),
                        "{eigenvalue}"
                    )
                }
                other => panic!("{other:?}"),
            }
        }
        // An uncontrollable but stable mode is fine.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        assert!(lqr(&a, &b, &q, &r).is_ok());
        assert!(check_stabilizable(&(&a * 0.5), &b, true).is_ok());
        // Marginal modes count as unstable: an unreachable integrator.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        assert!(matches!(
            check_stabilizable(&a, &b, false),
            Err(Error::NotStabilizable { .. })
        ));
        // A complex pair that B cannot reach (rotation block decoupled from the input).
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 0.0, 0.0, 0.0, 0.1, 2.0, 0.0, -2.0, 0.1]);
        let b = DMatrix::from_row_slice(3, 1, &[1.0, 0.0, 0.0]);
        match check_stabilizable(&a, &b, false) {
            Err(Error::NotStabilizable { eigenvalue }) => assert!(eigenvalue.contains('i')),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unobservable_mode_on_the_boundary_is_a_riccati_error() {
        // A = 0, Q = 0: the Hamiltonian is nilpotent, no stabilizing solution exists.
        let r = lqr(&one(0.0), &one(1.0), &one(0.0), &one(1.0));
        assert!(matches!(r, Err(Error::Riccati { .. })), "{r:?}");
        // An undamped oscillator with Q = 0: eigenvalues ±i of the Hamiltonian.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let r = care(&a, &b, &DMatrix::zeros(2, 2), &one(1.0));
        assert!(matches!(r, Err(Error::Riccati { .. })), "{r:?}");
        // Discrete: a unit-circle mode with Q = 0.
        let r = dare(&one(1.0), &one(1.0), &one(0.0), &one(1.0));
        assert!(matches!(r, Err(Error::Riccati { .. })), "{r:?}");
    }

    #[test]
    fn bad_arguments_are_named() {
        let (a, b, q, r) = paper();
        // Shapes.
        assert_err_name(lqr(&DMatrix::zeros(4, 3), &b, &q, &r), "A");
        assert_err_name(
            lqr(&DMatrix::zeros(0, 0), &DMatrix::zeros(0, 1), &q, &r),
            "A",
        );
        assert_err_name(lqr(&a, &DMatrix::zeros(3, 2), &q, &r), "B");
        assert_err_name(lqr(&a, &b, &DMatrix::identity(3, 3), &r), "Q");
        assert_err_name(dlqr(&a, &b, &q, &DMatrix::identity(3, 3)), "R");
        match lqr(&a, &b, &q, &DMatrix::identity(3, 3)) {
            Err(Error::DimensionMismatch { expected, got, .. }) => {
                assert_eq!((expected.as_str(), got.as_str()), ("(2, 2)", "(3, 3)"))
            }
            other => panic!("{other:?}"),
        }
        // Non-finite entries, named by position.
        let mut bad = a.clone();
        bad[(2, 1)] = f64::NAN;
        assert_err_name(lqr(&bad, &b, &q, &r), "A[2, 1]");
        let mut bad = b.clone();
        bad[(3, 0)] = f64::INFINITY;
        assert_err_name(dlqr(&a, &bad, &q, &r), "B[3, 0]");
        let mut bad = r.clone();
        bad[(0, 0)] = f64::NAN;
        assert_err_name(care(&a, &b, &q, &bad), "R[0, 0]");
        // Q not symmetric, not PSD; R not PD, not symmetric.
        let mut bad = q.clone();
        bad[(0, 1)] = 0.5;
        let expect_invalid = |res: Result<Lqr>, name: &str, what: &str| match res {
            Err(Error::InvalidParameter {
                name: n, expected, ..
            }) => {
                assert_eq!((n.as_str(), expected.as_str()), (name, what))
            }
            other => panic!("{other:?}"),
        };
        expect_invalid(lqr(&a, &b, &bad, &r), "Q", "a symmetric matrix");
        expect_invalid(lqr(&a, &b, &(-&q), &r), "Q", "positive semidefinite");
        let indefinite = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        expect_invalid(
            lqr(&a, &b, &q, &indefinite),
            "R",
            "symmetric positive definite",
        );
        expect_invalid(
            dlqr(&a, &b, &q, &DMatrix::zeros(2, 2)),
            "R",
            "symmetric positive definite",
        );
        let asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        expect_invalid(dlqr(&a, &b, &q, &asym), "R", "symmetric positive definite");
        // Residual helpers check S.
        assert_err_name(care_residual(&a, &b, &q, &r, &DMatrix::zeros(3, 3)), "S");
        // A tiny asymmetry (rounding) in Q is accepted.
        let mut near = q.clone();
        near[(0, 2)] = 1e-14;
        assert!(lqr(&a, &b, &near, &r).is_ok());
    }

    #[test]
    fn error_messages_read_well() {
        let (a, b, q, _) = paper();
        let msg = lqr(&a, &b, &q, &DMatrix::zeros(2, 2))
            .unwrap_err()
            .to_string();
        assert_eq!(
            msg,
            "invalid R = [[0, 0], [0, 0]]: expected symmetric positive definite"
        );
    }
}
