//! Linear-quadratic regulators: the continuous and discrete algebraic Riccati equations.
//!
//! [`lqr`] and [`dlqr`] return the same triple as python-control: the gain `K` of `u = -K x`,
//! the stabilizing Riccati solution `S` and the closed-loop eigenvalues `E` of `A - B K`.
//!
//! # Methods, and why these
//! nalgebra has no ordered real Schur form or QZ, so the Schur-vector methods behind SciPy and
//! SLICOT are out of reach. Both solvers below need only LU and QR (and, for the Newton
//! steps, the unordered real Schur form of module `schur`), converge quadratically, and are
//! made accurate to rounding level by a final Newton step:
//!
//! - **CARE** ([`care`]): the matrix sign function of the Hamiltonian
//!   `H = [[A, -G], [-Q, -A']]`, `G = B R^-1 B'`, by Newton's iteration `Z <- (cZ + (cZ)^-1)/2`
//!   with determinant scaling (Byers 1987). `W = sign(H)` maps the stable invariant subspace
//!   `[I; S]` to its negative, so `(W + I) [I; S] = 0`: an overdetermined, consistent system
//!   for `S`, solved by QR. The sign function is only as accurate as `H` is well conditioned,
//!   so one or two Newton–Kleinman steps follow.
//! - **DARE** ([`dare`]): the structured doubling algorithm (SDA, Chu, Fan & Lin 2005). It
//!   needs neither `A` nor the symplectic matrix to be invertible (a sampled plant with a
//!   pure delay or a zero column is fine) and doubles the horizon of the cost every step.
//!   It can converge to a non-stabilizing solution when `(Q, A)` has an unstable unobservable
//!   mode (e.g. `Q = 0`); then a stabilizing gain from the regularized problem `Q + δI`
//!   starts Hewer's iteration, which converges to the stabilizing solution of the real one.
//! - **Newton steps** (Kleinman for the CARE, Hewer for the DARE) are taken in correction
//!   form: with `Ac = A - B K(S)`, solve `Ac' D + D Ac = -res(S)` (continuous) or
//!   `Ac' D Ac - D = -res(S)` (discrete) for `D` and update `S <- S + D`. This is the same
//!   iterate as solving for the new `S` directly, but the right-hand side is the small
//!   residual, so the update does not lose the digits already won. The Lyapunov and Stein
//!   equations are solved in O(n^3) by Bartels–Stewart on the real Schur form of `Ac`
//!   (module `lyapunov`; the `n^2 x n^2` Kronecker systems solved before were O(n^6)).
//!
//! Every solution is checked before it is returned: the relative residual ([`care_residual`],
//! [`dare_residual`]) must be below `1e-8` (it is typically `1e-15`) and `A - B K` must be
//! stable; otherwise [`Error::Riccati`] says why. Stabilizability is checked first, by the
//! PBH test ([`check_stabilizable`]), so an unreachable unstable mode gets its own error.

use crate::lyapunov::{solve_lyapunov, solve_stein};
use crate::state_space::eigenvalues;
use nalgebra::{Cholesky, Complex, DMatrix, Dyn, SymmetricEigen, SVD};

use crate::error::{Error, Result};

/// Relative symmetry and semidefiniteness tolerance on `Q` and `R`.
const SYM_TOL: f64 = 1e-10;
/// A mode is uncontrollable when `sigma_min([A - λI, B]) <= PBH_TOL sigma_max`, and
/// "not stable" when `Re λ >= -PBH_TOL ||A||` (continuous) or `|λ| >= 1 - PBH_TOL` (discrete).
/// Eigenvalues of a non-normal or defective `A` carry errors far above rounding level, so
/// the test has to be looser than `eps`; anything closer to the boundary makes the Riccati
/// equation itself too ill-conditioned to trust.
const PBH_TOL: f64 = 1e-8;
/// The largest relative residual a returned solution may have.
const RESIDUAL_LIMIT: f64 = 1e-8;
const SIGN_MAX_ITER: usize = 100;
const SDA_MAX_ITER: usize = 100;
/// Hewer iterations from a merely stabilizing gain (each one at least halves the error
/// once it is small; far from the solution, progress is slower but monotone).
const HEWER_MAX_ITER: usize = 100;
/// Newton steps after the sign function or the SDA: one is usually enough, two at most.
const REFINE_STEPS: usize = 2;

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
    let p = Problem::new(a, b, q, r, Some(false))?;
    let (s, k) = p.solve(false)?;
    let e = closed_loop_eigenvalues(&p, &k)?;
    Ok(Lqr { k, s, e })
}

/// Discrete-time LQR: minimizes `Σ x'Qx + u'Ru` subject to `x[k+1] = A x[k] + B u[k]`.
///
/// `K = (R + B'SB)^-1 B'SA` with `S` from [`dare`].
///
/// # Errors
/// As [`dare`], and [`Error::Riccati`] if the closed-loop eigenvalues cannot be computed.
pub fn dlqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr> {
    let p = Problem::new(a, b, q, r, Some(true))?;
    let (s, k) = p.solve(true)?;
    let e = closed_loop_eigenvalues(&p, &k)?;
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
    Ok(Problem::new(a, b, q, r, Some(false))?.solve(false)?.0)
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
    Ok(Problem::new(a, b, q, r, Some(true))?.solve(true)?.0)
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
    let p = Problem::new(a, b, q, r, None)?;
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
    let p = Problem::new(a, b, q, r, None)?;
    p.check_solution_arg(s)?;
    Ok(p.dare_residual(s).map_or(f64::INFINITY, relative))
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

/// A validated problem: `Q` and `R` are the symmetric parts of the arguments.
struct Problem<'a> {
    a: &'a DMatrix<f64>,
    b: &'a DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    r_chol: Cholesky<f64, Dyn>,
}

impl<'a> Problem<'a> {
    /// Checks the arguments; `stabilizable` is `Some(discrete)` to run the PBH test too.
    fn new(
        a: &'a DMatrix<f64>,
        b: &'a DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        stabilizable: Option<bool>,
    ) -> Result<Self> {
        let n = check_square("A", a)?;
        let m = check_input(b, n)?;
        check_shape("Q", q, n, n)?;
        check_shape("R", r, m, m)?;
        check_all_entries(&[("A", a), ("B", b), ("Q", q), ("R", r)])?;
        let q = symmetric_part("Q", q, "a symmetric matrix")?;
        let q_min = SymmetricEigen::try_new(q.clone(), f64::EPSILON, 1000)
            .map_or(f64::NAN, |e| e.eigenvalues.min());
        // NaN (no convergence) fails this test too.
        if q_min.is_nan() || q_min < -SYM_TOL * fro(&q) {
            return Err(Error::invalid(
                "Q",
                format!("{} (smallest eigenvalue {q_min:e})", fmt_matrix(&q)),
                "positive semidefinite",
            ));
        }
        let r = symmetric_part("R", r, "symmetric positive definite")?;
        let r_chol = Cholesky::new(r.clone())
            .ok_or_else(|| Error::invalid("R", fmt_matrix(&r), "symmetric positive definite"))?;
        if let Some(discrete) = stabilizable {
            check_stabilizable(a, b, discrete)?;
        }
        Ok(Problem { a, b, q, r, r_chol })
    }

    fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The same problem with `Q` and `R` divided by `sigma`, a power of two (so exactly):
    /// its solution is `S / sigma`, its gain the same `K`.
    fn scaled(&self, sigma: f64) -> Option<Problem<'a>> {
        let r = &self.r / sigma;
        let r_chol = Cholesky::new(r.clone())?;
        Some(Problem {
            a: self.a,
            b: self.b,
            q: &self.q / sigma,
            r,
            r_chol,
        })
    }

    /// The stabilizing `S` and its gain `K`, computed on a copy scaled so that `S` is of
    /// unit size. Both solvers work to a tolerance relative to their iterates, and with
    /// weights near 1e-300 (or 1e+300) the products they form under- or overflow: dlqr with
    /// `Q = R = 3e-304` came out 1.5 % off. Scaling `Q` and `R` together leaves `K` alone and
    /// scales `S`, so a first solve with `R` at unit size gives `S`'s size, and when that is
    /// far from 1 a second solve at that scale gives `S` to rounding level.
    fn solve(&self, discrete: bool) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let attempt = |sigma: f64| -> Result<(f64, Problem<'a>, DMatrix<f64>)> {
            if !(sigma.is_normal() && sigma > 0.0) {
                return Err(riccati(
                    "the weights cannot be scaled to unit size",
                    f64::NAN,
                ));
            }
            let p = self
                .scaled(sigma)
                .ok_or_else(|| riccati("R lost its definiteness when scaled", f64::NAN))?;
            let s = if discrete {
                p.solve_dare()?
            } else {
                p.solve_care()?
            };
            Ok((sigma, p, s))
        };
        let (sigma, p, s_unit) = match attempt(pow2(fro(&self.r))) {
            Ok(first) => {
                let size = fro(&first.2);
                let far = size > 0.0 && !(2f64.powi(-20)..=2f64.powi(20)).contains(&size);
                match far.then(|| attempt(first.0 * pow2(size))) {
                    Some(Ok(second))
                        if self.residual(&(&second.2 * second.0), discrete)
                            <= self.residual(&(&first.2 * first.0), discrete) =>
                    {
                        second
                    }
                    _ => first,
                }
            }
            // R's scale may be the wrong one by many decades (Q >> R): try Q's.
            Err(e) => match fro(&self.q) {
                qs if qs > 0.0 => attempt(pow2(qs)).map_err(|_| e)?,
                _ => return Err(e),
            },
        };
        let k = if discrete {
            p.dare_gain(&s_unit)
                .ok_or_else(|| riccati("R + B'SB is singular", f64::NAN))?
        } else {
            p.care_gain(&s_unit)
        };
        let s = s_unit * sigma;
        // Checked again as given: scaled back, S can under- or overflow and lose its digits.
        let residual = self.residual(&s, discrete);
        if !s.iter().all(|v| v.is_finite()) || residual.is_nan() || residual > RESIDUAL_LIMIT {
            return Err(riccati(
                "the solution, scaled back to the given Q and R, under- or overflows f64",
                residual,
            ));
        }
        Ok((s, k))
    }

    fn residual(&self, s: &DMatrix<f64>, discrete: bool) -> f64 {
        if !s.iter().all(|v| v.is_finite()) {
            return f64::INFINITY;
        }
        if discrete {
            self.dare_residual(s).map_or(f64::INFINITY, relative)
        } else {
            relative(self.care_residual(s))
        }
    }

    fn check_solution_arg(&self, s: &DMatrix<f64>) -> Result<()> {
        check_shape("S", s, self.n(), self.n())?;
        check_entries("S", s)
    }

    /// `G = B R^-1 B'`, exactly symmetric.
    fn g(&self) -> DMatrix<f64> {
        symmetrize(self.b * self.r_chol.solve(&self.b.transpose()))
    }

    fn care_gain(&self, s: &DMatrix<f64>) -> DMatrix<f64> {
        self.r_chol.solve(&(self.b.transpose() * s))
    }

    /// `None` if `R + B'SB` is singular (only for an `S` far from positive semidefinite).
    fn dare_gain(&self, s: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let bts = self.b.transpose() * s;
        (&self.r + &bts * self.b).lu().solve(&(bts * self.a))
    }

    /// The CARE residual matrix and the scale it is measured against.
    fn care_residual(&self, s: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
        let ats = self.a.transpose() * s;
        let sa = s * self.a;
        let sgs = (self.b.transpose() * s).transpose() * self.care_gain(s);
        let scale = fro(&self.q) + fro(&ats) + fro(&sa) + fro(&sgs);
        (&ats + &sa - &sgs + &self.q, scale)
    }

    /// The DARE residual matrix and its scale; `None` if `R + B'SB` is singular.
    fn dare_residual(&self, s: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
        let sa = s * self.a;
        let atsa = self.a.transpose() * &sa;
        let k = self.dare_gain(s)?;
        let f = (self.b.transpose() * &sa).transpose() * k;
        let scale = fro(&self.q) + fro(&atsa) + fro(&f) + fro(s);
        Some((&atsa - &f + &self.q - s, scale))
    }

    fn solve_care(&self) -> Result<DMatrix<f64>> {
        let n = self.n();
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(self.a);
        h.view_mut((0, n), (n, n)).copy_from(&-self.g());
        h.view_mut((n, 0), (n, n)).copy_from(&-&self.q);
        h.view_mut((n, n), (n, n)).copy_from(&-self.a.transpose());
        let w = matrix_sign(&h)?;

        // (W + I) [I; S] = 0, i.e. [W12; W22 + I] S = -[W11 + I; W21].
        let eye = DMatrix::<f64>::identity(n, n);
        let mut lhs = DMatrix::zeros(2 * n, n);
        lhs.view_mut((0, 0), (n, n))
            .copy_from(&w.view((0, n), (n, n)));
        lhs.view_mut((n, 0), (n, n))
            .copy_from(&(w.view((n, n), (n, n)) + &eye));
        let mut rhs = DMatrix::zeros(2 * n, n);
        rhs.view_mut((0, 0), (n, n))
            .copy_from(&-(w.view((0, 0), (n, n)) + &eye));
        rhs.view_mut((n, 0), (n, n))
            .copy_from(&-w.view((n, 0), (n, n)));
        let qr = lhs.qr();
        let r_diag = qr.r().diagonal().abs();
        // The stable subspace is not of the form [I; S]: no stabilizing solution.
        if r_diag.min() <= f64::EPSILON * (n as f64) * r_diag.max() {
            return Err(riccati(
                "the stable invariant subspace of the Hamiltonian has no [I; S] form",
                f64::NAN,
            ));
        }
        let s = qr
            .r()
            .solve_upper_triangular(&(qr.q().transpose() * rhs))
            .filter(|s| s.iter().all(|v| v.is_finite()))
            .ok_or_else(|| riccati("the stable invariant subspace is singular", f64::NAN))?;
        let s = refine(
            symmetrize(s),
            REFINE_STEPS,
            |s| self.kleinman_step(s),
            |s| relative(self.care_residual(s)),
        );
        self.accept(s, false)
    }

    fn solve_dare(&self) -> Result<DMatrix<f64>> {
        let g = self.g();
        let s = match sda(self.a, &g, &self.q) {
            Some(s) if self.is_stabilizing(&s, true) => s,
            _ => {
                // Q + δI is detectable whatever Q is, so its SDA solution gives a stabilizing
                // gain; δ is measured in units of 1/||G||, the scale on which G H matters.
                let delta = 1e-2 * (fro(&self.q) + 1.0 / fro(&g).max(f64::MIN_POSITIVE));
                let n = self.n();
                let s0 = sda(self.a, &g, &(&self.q + DMatrix::identity(n, n) * delta))
                    .ok_or_else(|| on_circle("the doubling iteration did not converge"))?;
                self.hewer(s0)?
            }
        };
        let s = refine(
            s,
            REFINE_STEPS,
            |s| self.hewer_step(s),
            |s| self.dare_residual(s).map_or(f64::INFINITY, relative),
        );
        self.accept(s, true)
    }

    /// Newton–Kleinman step on the CARE, in correction form.
    fn kleinman_step(&self, s: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let ac = self.a - self.b * self.care_gain(s);
        let (res, _) = self.care_residual(s);
        let d = solve_lyapunov(&ac, &-res)?;
        Some(symmetrize(s + d))
    }

    /// Hewer (Newton) step on the DARE, in correction form.
    fn hewer_step(&self, s: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let ac = self.a - self.b * self.dare_gain(s)?;
        let (res, _) = self.dare_residual(s)?;
        let d = solve_stein(&ac, &-res)?;
        Some(symmetrize(s + d))
    }

    /// Hewer's iteration to convergence from an `s0` whose gain is stabilizing.
    fn hewer(&self, s0: DMatrix<f64>) -> Result<DMatrix<f64>> {
        let mut s = s0;
        for _ in 0..HEWER_MAX_ITER {
            let next = self
                .hewer_step(&s)
                .ok_or_else(|| on_circle("Hewer's iteration met a singular Stein equation"))?;
            let change = fro(&(&next - &s));
            s = next;
            if change <= 1e-14 * fro(&s) {
                return Ok(s);
            }
        }
        Err(on_circle("Hewer's iteration did not converge"))
    }

    fn is_stabilizing(&self, s: &DMatrix<f64>, discrete: bool) -> bool {
        let k = if discrete {
            match self.dare_gain(s) {
                Some(k) => k,
                None => return false,
            }
        } else {
            self.care_gain(s)
        };
        eigenvalues(&(self.a - self.b * k)).is_some_and(|e| is_stable(&e, discrete))
    }

    /// The final checks on a solution: small residual, stable closed loop.
    fn accept(&self, s: DMatrix<f64>, discrete: bool) -> Result<DMatrix<f64>> {
        let residual = if discrete {
            self.dare_residual(&s).map_or(f64::INFINITY, relative)
        } else {
            relative(self.care_residual(&s))
        };
        if residual.is_nan() || residual > RESIDUAL_LIMIT {
            return Err(riccati(
                "the computed solution does not satisfy the equation",
                residual,
            ));
        }
        if !self.is_stabilizing(&s, discrete) {
            return Err(riccati(
                "the computed solution does not stabilize A - B K",
                residual,
            ));
        }
        Ok(s)
    }
}

/// Eigenvalues of `A - B K`, sorted, and the error if they cannot be computed.
fn closed_loop_eigenvalues(p: &Problem, k: &DMatrix<f64>) -> Result<Vec<Complex<f64>>> {
    eigenvalues(&(p.a - p.b * k)).ok_or_else(|| {
        riccati(
            "the closed-loop eigenvalues could not be computed",
            f64::NAN,
        )
    })
}

/// `sign(H)` by the scaled Newton iteration. The determinant scaling equalizes the
/// eigenvalue magnitudes early on, which cuts the iteration count from ~log2(|λ|max/|λ|min)
/// to a handful; once the iterate has settled, one unscaled step finishes it.
fn matrix_sign(h: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let dim = h.nrows();
    let on_axis = |why: &str| {
        riccati(
            &format!("the Hamiltonian has eigenvalues on or near the imaginary axis ({why})"),
            f64::NAN,
        )
    };
    let mut z = h.clone();
    let mut prev_change = f64::INFINITY;
    let mut settled = false;
    for _ in 0..SIGN_MAX_ITER {
        let lu = z.clone().lu();
        let log_det: f64 = lu.u().diagonal().iter().map(|d| d.abs().ln()).sum();
        let inv = lu
            .try_inverse()
            .filter(|_| log_det.is_finite())
            .ok_or_else(|| on_axis("singular iterate"))?;
        let c = if settled {
            1.0
        } else {
            (-log_det / dim as f64).exp()
        };
        let next = (&z * c + inv / c) * 0.5;
        let change = fro(&(&next - &z)) / fro(&next);
        z = next;
        if !change.is_finite() {
            return Err(on_axis("the sign iteration diverged"));
        }
        if settled {
            // sign(H) has eigenvalues ±1, n of each for a Hamiltonian without eigenvalues on
            // the axis: W² = I and trace W = 0.
            let sq = (&z * &z - DMatrix::<f64>::identity(dim, dim)).norm();
            if sq > 1e-6 * dim as f64 || z.trace().abs() > 0.5 {
                return Err(on_axis("sign(H) is not an involution with trace 0"));
            }
            return Ok(z);
        }
        // Quadratic convergence makes 1e-10 a converged iterate; the second test catches the
        // rounding floor of an ill-conditioned H, which Newton's refinement then corrects.
        settled = change <= 1e-10 || (change <= 1e-6 && change >= prev_change);
        prev_change = change;
    }
    Err(on_axis("the sign iteration did not converge"))
}

/// Structured doubling: `H_k -> S` quadratically when `(Q, A)` is detectable. `None` if it
/// breaks down or does not converge; the caller checks that the limit is stabilizing.
fn sda(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), q.clone());
    let mut prev_change = f64::INFINITY;
    for _ in 0..SDA_MAX_ITER {
        let lu = (&eye + &gk * &hk).lu();
        let wa = lu.solve(&ak)?;
        let wg = lu.solve(&gk)?;
        let h_next = symmetrize(&hk + ak.transpose() * &hk * &wa);
        gk = symmetrize(&gk + &ak * wg * ak.transpose());
        ak = &ak * wa;
        let change = fro(&(&h_next - &hk)) / fro(&h_next).max(f64::MIN_POSITIVE);
        hk = h_next;
        if !change.is_finite() {
            return None;
        }
        // A_k -> 0 like ρ(A - BK)^(2^k), so the change drops to rounding level abruptly;
        // a change that stops shrinking near it is the rounding floor.
        if change <= 1e-15 || (change <= 1e-10 && change >= prev_change) {
            return Some(hk);
        }
        prev_change = change;
    }
    None
}

/// Up to `steps` Newton steps, each kept only if it lowers the residual (a step from an
/// already rounding-level solution can only add noise).
fn refine(
    mut s: DMatrix<f64>,
    steps: usize,
    step: impl Fn(&DMatrix<f64>) -> Option<DMatrix<f64>>,
    residual: impl Fn(&DMatrix<f64>) -> f64,
) -> DMatrix<f64> {
    let mut res = residual(&s);
    for _ in 0..steps {
        let Some(next) = step(&s) else { break };
        let next_res = residual(&next);
        if next_res.is_nan() || next_res >= res {
            break;
        }
        (s, res) = (next, next_res);
    }
    s
}

fn is_stable(e: &[Complex<f64>], discrete: bool) -> bool {
    if discrete {
        e.iter().all(|z| z.norm() < 1.0)
    } else {
        e.iter().all(|z| z.re < 0.0)
    }
}

/// The power of two nearest `x > 0` (scaling by it is exact).
fn pow2(x: f64) -> f64 {
    2f64.powi(x.log2().round() as i32)
}

/// The Frobenius norm without the underflow (and overflow) of its squares: with weights
/// near 1e-188 the plain norm of Q is 0, and a 4 % error in S had a residual of 0.
fn fro(m: &DMatrix<f64>) -> f64 {
    let big = m.amax();
    if big == 0.0 || !big.is_finite() {
        return big;
    }
    big * (m / big).norm()
}

fn relative((res, scale): (DMatrix<f64>, f64)) -> f64 {
    let num = fro(&res);
    if scale > 0.0 {
        num / scale
    } else {
        num
    }
}

/// The DARE failure once the doubling result was not stabilizing and the fallback failed too.
fn on_circle(why: &str) -> Error {
    riccati(
        &format!(
            "no stabilizing solution found, the symplectic pencil has eigenvalues on or near \
             the unit circle ({why})"
        ),
        f64::NAN,
    )
}

fn riccati(reason: &str, residual: f64) -> Error {
    Error::Riccati {
        reason: reason.to_owned(),
        residual,
    }
}

fn symmetrize(m: DMatrix<f64>) -> DMatrix<f64> {
    (&m + m.transpose()) * 0.5
}

/// The symmetric part of `m`, after checking that `m` is symmetric to `SYM_TOL`.
fn symmetric_part(name: &str, m: &DMatrix<f64>, expected: &str) -> Result<DMatrix<f64>> {
    let asym = fro(&(m - m.transpose()));
    if asym > SYM_TOL * fro(m) {
        return Err(Error::invalid(
            name,
            format!("{} (||{name} - {name}'|| = {asym:e})", fmt_matrix(m)),
            expected,
        ));
    }
    Ok(symmetrize(m.clone()))
}

// Argument checks shared with `discretize`.

fn shape_of(m: &DMatrix<f64>) -> String {
    format!("({}, {})", m.nrows(), m.ncols())
}

/// `[[a, b], [c, d]]`, row by row, for error messages.
fn fmt_matrix(m: &DMatrix<f64>) -> String {
    let rows: Vec<String> = m
        .row_iter()
        .map(|row| {
            let v: Vec<String> = row.iter().map(|x| x.to_string()).collect();
            format!("[{}]", v.join(", "))
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

/// `A` must be square and non-empty; returns n.
pub(crate) fn check_square(name: &str, m: &DMatrix<f64>) -> Result<usize> {
    if m.nrows() == 0 || m.nrows() != m.ncols() {
        return Err(Error::shape(name, "(n, n) with n >= 1", shape_of(m)));
    }
    Ok(m.nrows())
}

/// `B` must be n x m with m >= 1; returns m.
pub(crate) fn check_input(b: &DMatrix<f64>, n: usize) -> Result<usize> {
    if b.nrows() != n || b.ncols() == 0 {
        return Err(Error::shape(
            "B",
            format!("({n}, m) with m >= 1"),
            shape_of(b),
        ));
    }
    Ok(b.ncols())
}

fn check_shape(name: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.shape() != (rows, cols) {
        return Err(Error::shape(name, format!("({rows}, {cols})"), shape_of(m)));
    }
    Ok(())
}

pub(crate) fn check_entries(name: &str, m: &DMatrix<f64>) -> Result<()> {
    crate::error::check_finite_matrix(name, m)?;
    check_norm(name, m)
}

/// Checks every argument's entries for finiteness before any argument's size: a NaN or inf
/// is wrong whatever the problem, while "too large" is only this library's limit, so with
/// several bad arguments the error names the one that is wrong by any standard.
pub(crate) fn check_all_entries(args: &[(&str, &DMatrix<f64>)]) -> Result<()> {
    for (name, m) in args {
        crate::error::check_finite_matrix(name, m)?;
    }
    for (name, m) in args {
        check_norm(name, m)?;
    }
    Ok(())
}

fn check_norm(name: &str, m: &DMatrix<f64>) -> Result<()> {
    // Finite entries whose squares overflow make every factorisation return NaN.
    if !m.norm().is_finite() {
        return Err(Error::invalid(
            name,
            format!("a matrix with entries up to {:e}", m.amax()),
            "entries small enough that its norm is finite (|entries| < 1e150)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
