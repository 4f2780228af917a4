//! The algebraic Riccati solvers behind [`crate::lqr`]: the matrix sign function (CARE), the
//! structured doubling algorithm (DARE), and Newton–Kleinman / Hewer refinement. The public
//! entry points ([`care`](crate::lqr::care), [`dare`](crate::lqr::dare), their residuals and
//! the stabilizability test) live in `lqr`; this module solves a validated problem.
//!
//! # Methods, and why these
//! nalgebra has no ordered real Schur form or QZ, so the Schur-vector methods behind SciPy and
//! SLICOT are out of reach. Both solvers below need only LU and QR (and, for the Newton
//! steps, the unordered real Schur form of module `schur`), converge quadratically, and are
//! made accurate to rounding level by a final Newton step:
//!
//! - **CARE** ([`care`](crate::lqr::care)): the matrix sign function of the Hamiltonian
//!   `H = [[A, -G], [-Q, -A']]`, `G = B R^-1 B'`, by Newton's iteration `Z <- (cZ + (cZ)^-1)/2`
//!   with determinant scaling (Byers 1987). `W = sign(H)` maps the stable invariant subspace
//!   `[I; S]` to its negative, so `(W + I) [I; S] = 0`: an overdetermined, consistent system
//!   for `S`, solved by QR. The sign function is only as accurate as `H` is well conditioned,
//!   so one or two Newton–Kleinman steps follow.
//! - **DARE** ([`dare`](crate::lqr::dare)): the structured doubling algorithm (SDA, Chu, Fan
//!   & Lin 2005). It needs neither `A` nor the symplectic matrix to be invertible (a sampled
//!   plant with a pure delay or a zero column is fine) and doubles the horizon of the cost
//!   every step.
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
//! Every solution is checked before it is returned: the relative residual
//! ([`care_residual`](crate::lqr::care_residual), [`dare_residual`](crate::lqr::dare_residual))
//! must be below `1e-8` (it is typically `1e-15`) and `A - B K` must be stable; otherwise
//! [`Error::Riccati`] says why. Stabilizability is checked first, by the PBH test
//! ([`check_stabilizable`](crate::lqr::check_stabilizable), run by `lqr` before solving), so
//! an unreachable unstable mode gets its own error.

use crate::dense::{
    check_all_entries, check_entries, check_input, check_shape, check_square, fmt_matrix,
};
use crate::error::{Error, Result};
use crate::lyapunov::{solve_lyapunov, solve_stein};
use crate::state_space::eigenvalues;
use nalgebra::{Cholesky, Complex, DMatrix, Dyn, SymmetricEigen};

/// Relative symmetry and semidefiniteness tolerance on `Q` and `R`.
const SYM_TOL: f64 = 1e-10;
/// The largest relative residual a returned solution may have.
const RESIDUAL_LIMIT: f64 = 1e-8;
const SIGN_MAX_ITER: usize = 100;
const SDA_MAX_ITER: usize = 100;
/// Hewer iterations from a merely stabilizing gain (each one at least halves the error
/// once it is small; far from the solution, progress is slower but monotone).
const HEWER_MAX_ITER: usize = 100;
/// Newton steps after the sign function or the SDA: one is usually enough, two at most.
const REFINE_STEPS: usize = 2;

/// A validated problem: `Q` and `R` are the symmetric parts of the arguments.
pub(crate) struct Problem<'a> {
    pub(crate) a: &'a DMatrix<f64>,
    pub(crate) b: &'a DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    r_chol: Cholesky<f64, Dyn>,
}

impl<'a> Problem<'a> {
    /// Checks the shapes and entries of the arguments and that `Q` is symmetric positive
    /// semidefinite, `R` symmetric positive definite (stabilizability is the caller's test).
    pub(crate) fn new(
        a: &'a DMatrix<f64>,
        b: &'a DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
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
    pub(crate) fn solve(&self, discrete: bool) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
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

    pub(crate) fn check_solution_arg(&self, s: &DMatrix<f64>) -> Result<()> {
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
    pub(crate) fn care_residual(&self, s: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
        let ats = self.a.transpose() * s;
        let sa = s * self.a;
        let sgs = (self.b.transpose() * s).transpose() * self.care_gain(s);
        let scale = fro(&self.q) + fro(&ats) + fro(&sa) + fro(&sgs);
        (&ats + &sa - &sgs + &self.q, scale)
    }

    /// The DARE residual matrix and its scale; `None` if `R + B'SB` is singular.
    pub(crate) fn dare_residual(&self, s: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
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

pub(crate) fn relative((res, scale): (DMatrix<f64>, f64)) -> f64 {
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

pub(crate) fn riccati(reason: &str, residual: f64) -> Error {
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
