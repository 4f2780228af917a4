//! The continuous Lyapunov equation `A' X + X A = C` and the discrete Stein equation
//! `A' X A - X = C`, in O(n^3) by the Bartels–Stewart method.
//!
//! With the real Schur form `A = Z T Z'` (module `schur`) both become triangular in
//! `Y = Z' X Z`: `T' Y + Y T = F` and `T' Y T - Y = F` with `F = Z' C Z`, solved block by
//! block (1x1 and 2x2 diagonal blocks of `T`) from the top left, each block a Sylvester
//! equation of at most four unknowns. Bartels & Stewart, "Solution of the matrix equation
//! AX + XB = C", CACM 15 (1972); for the Stein form, Barraud, "A numerical algorithm to
//! solve A'XA - X = Q", IEEE TAC 22 (1977), whose column-by-column accumulation of `Y T`
//! keeps it O(n^3) where summing every earlier block anew would be O(n^4).
//!
//! These replace the `n^2 x n^2` Kronecker systems the Newton steps of the Riccati solvers
//! used to solve by LU: O(n^6) time and O(n^4) memory, 0.8 s at n = 32 and an abort
//! beyond 1.5 GB at n = 100.

use crate::schur::real_schur;
use nalgebra::{DMatrix, DMatrixView};

/// Solves `a' X + X a = c`; `None` if `a` has eigenvalues `λ`, `μ` with `λ + μ = 0` (no
/// unique solution), the Schur form does not converge, or the solution is not finite.
pub(crate) fn solve_lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    solve(a, c, Kind::Continuous)
}

/// Solves `a' X a - X = c`; `None` if `a` has eigenvalues with `λ μ = 1`, or as
/// [`solve_lyapunov`].
pub(crate) fn solve_stein(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    solve(a, c, Kind::Discrete)
}

#[derive(Clone, Copy)]
enum Kind {
    Continuous,
    Discrete,
}

fn solve(a: &DMatrix<f64>, c: &DMatrix<f64>, kind: Kind) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let schur = real_schur(a, true)?;
    let (t, z) = (&schur.t, schur.z.as_ref()?);
    let f = z.transpose() * c * z;
    let blocks = schur.blocks();
    let mut y = DMatrix::<f64>::zeros(n, n);
    for &(j, q) in &blocks {
        let tjj = t.view((j, j), (q, q));
        // The part of column block j of Y T that the columns already solved contribute.
        let g = y.view((0, 0), (n, j)) * t.view((0, j), (j, q));
        // Discrete only: rows of (Y T)[:, j] finished so far.
        let mut h = DMatrix::<f64>::zeros(n, q);
        for &(i, p) in &blocks {
            let tii = t.view((i, i), (p, p));
            let above = t.view((0, i), (i, p)).transpose();
            let rhs = match kind {
                // T_ii' Y_ij + Y_ij T_jj = F_ij - sum_{k<i} T_ki' Y_kj - sum_{l<j} Y_il T_lj
                Kind::Continuous => {
                    f.view((i, j), (p, q)) - above * y.view((0, j), (i, q)) - g.view((i, 0), (p, q))
                }
                // T_ii' Y_ij T_jj - Y_ij = F_ij - T_ii' G_i - sum_{k<i} T_ki' (Y T)_kj
                Kind::Discrete => {
                    f.view((i, j), (p, q))
                        - tii.transpose() * g.view((i, 0), (p, q))
                        - above * h.view((0, 0), (i, q))
                }
            };
            let yij = solve_block(tii, tjj, &rhs, kind)?;
            y.view_mut((i, j), (p, q)).copy_from(&yij);
            if let Kind::Discrete = kind {
                let row = g.view((i, 0), (p, q)) + &yij * tjj;
                h.view_mut((i, 0), (p, q)).copy_from(&row);
            }
        }
    }
    let x = z * y * z.transpose();
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The p x q block `Y` of `Tii' Y + Y Tjj = R` or `Tii' Y Tjj - Y = R`, through its
/// `pq x pq` Kronecker form (`vec` column-major):
/// `(I ⊗ Tii' + Tjj' ⊗ I) vec Y` or `(Tjj' ⊗ Tii' - I) vec Y`.
fn solve_block(
    tii: DMatrixView<f64>,
    tjj: DMatrixView<f64>,
    r: &DMatrix<f64>,
    kind: Kind,
) -> Option<DMatrix<f64>> {
    let (p, q) = (tii.nrows(), tjj.nrows());
    let dim = p * q;
    let mut m = [[0.0; 4]; 4];
    // Row (a, b) of the system is the equation for Y[a, b]; column (c, d) the unknown Y[c, d].
    for b in 0..q {
        for a in 0..p {
            for d in 0..q {
                for c in 0..p {
                    let (row, col) = (a + p * b, c + p * d);
                    m[row][col] = match kind {
                        Kind::Continuous => {
                            (if b == d { tii[(c, a)] } else { 0.0 })
                                + (if a == c { tjj[(d, b)] } else { 0.0 })
                        }
                        Kind::Discrete => {
                            tii[(c, a)] * tjj[(d, b)] - if row == col { 1.0 } else { 0.0 }
                        }
                    };
                }
            }
        }
    }
    let mut rhs = [0.0; 4];
    for b in 0..q {
        for a in 0..p {
            rhs[a + p * b] = r[(a, b)];
        }
    }
    let v = gauss_complete(&mut m, &mut rhs, dim)?;
    Some(DMatrix::from_fn(p, q, |a, b| v[a + p * b]))
}

/// Gaussian elimination with complete pivoting on the leading `dim x dim` part (at most
/// 4): stable for the small, possibly badly conditioned blocks; `None` if singular.
fn gauss_complete(m: &mut [[f64; 4]; 4], rhs: &mut [f64; 4], dim: usize) -> Option<[f64; 4]> {
    let mut perm = [0, 1, 2, 3];
    for k in 0..dim {
        let (mut pr, mut pc, mut best) = (k, k, 0.0);
        for i in k..dim {
            for j in k..dim {
                if m[i][j].abs() > best {
                    (pr, pc, best) = (i, j, m[i][j].abs());
                }
            }
        }
        if best == 0.0 {
            return None;
        }
        m.swap(k, pr);
        rhs.swap(k, pr);
        for row in m.iter_mut() {
            row.swap(k, pc);
        }
        perm.swap(k, pc);
        for i in k + 1..dim {
            let f = m[i][k] / m[k][k];
            for j in k..dim {
                m[i][j] -= f * m[k][j];
            }
            rhs[i] -= f * rhs[k];
        }
    }
    let mut x = [0.0; 4];
    for k in (0..dim).rev() {
        let s: f64 = (k + 1..dim).map(|j| m[k][j] * x[j]).sum();
        x[k] = (rhs[k] - s) / m[k][k];
    }
    let mut out = [0.0; 4];
    for k in 0..dim {
        out[perm[k]] = x[k];
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schur::tests::Rng;

    /// The Kronecker-product solutions the solvers replaced: independent, O(n^6).
    fn kronecker(a: &DMatrix<f64>, c: &DMatrix<f64>, kind: Kind) -> DMatrix<f64> {
        let n = a.nrows();
        let (eye, at) = (DMatrix::<f64>::identity(n, n), a.transpose());
        let op = match kind {
            Kind::Continuous => eye.kronecker(&at) + at.kronecker(&eye),
            Kind::Discrete => at.kronecker(&at) - DMatrix::identity(n * n, n * n),
        };
        let v = op
            .lu()
            .solve(&DMatrix::from_column_slice(n * n, 1, c.as_slice()))
            .unwrap();
        DMatrix::from_column_slice(n, n, v.as_slice())
    }

    fn residual(a: &DMatrix<f64>, x: &DMatrix<f64>, c: &DMatrix<f64>, kind: Kind) -> f64 {
        let r = match kind {
            Kind::Continuous => a.transpose() * x + x * a - c,
            Kind::Discrete => a.transpose() * x * a - x - c,
        };
        r.norm() / (c.norm() + 2.0 * a.norm() * x.norm() + a.norm().powi(2) * x.norm())
    }

    #[test]
    fn agree_with_the_kronecker_solutions() {
        let mut rng = Rng(0xdead_beef);
        for n in 1..=12 {
            for trial in 0..6 {
                // Stable A (a continuous closed loop) for the Lyapunov, spectral radius < 1
                // for the Stein equation: the Riccati solvers' cases. Non-symmetric C too.
                let raw = rng.matrix(n, n);
                let shift = if trial % 2 == 0 { 3.0 } else { 0.5 };
                let a = &raw - DMatrix::identity(n, n) * (shift * (n as f64).sqrt());
                let c = rng.matrix(n, n);
                for (a, kind) in [
                    (a.clone(), Kind::Continuous),
                    (&raw / (2.0 * (n as f64).sqrt()), Kind::Discrete),
                ] {
                    let x = solve(&a, &c, kind).expect("solvable");
                    let want = kronecker(&a, &c, kind);
                    let err = (&x - &want).norm() / want.norm();
                    assert!(err < 1e-10, "n={n}: {err:e}");
                    assert!(residual(&a, &x, &c, kind) < 1e-14, "n={n}");
                }
            }
        }
    }

    #[test]
    fn complex_blocks_meet_complex_blocks() {
        // Rotations (2x2 Schur blocks) against each other and against real eigenvalues.
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(5, 5, &[
            -0.5, 2.0, 0.3, 0.0, 1.0,
            -2.0, -0.5, 0.0, 0.7, 0.0,
            0.0, 0.0, -1.0, 5.0, 0.2,
            0.0, 0.0, -5.0, -1.0, 0.0,
            0.1, 0.0, 0.0, 0.0, -3.0,
        ]);
        let c = DMatrix::from_fn(5, 5, |i, j| (i * 5 + j) as f64 - 12.0);
        for kind in [Kind::Continuous, Kind::Discrete] {
            let a = match kind {
                Kind::Continuous => a.clone(),
                Kind::Discrete => &a / 6.0,
            };
            let x = solve(&a, &c, kind).unwrap();
            let want = kronecker(&a, &c, kind);
            assert!((&x - &want).norm() <= 1e-12 * want.norm());
        }
    }

    #[test]
    fn singular_equations_have_no_solution() {
        // Eigenvalues 1 and -1: λ + μ = 0 for the Lyapunov, λ μ = 1 for the Stein equation.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let c = DMatrix::identity(2, 2);
        assert!(solve_lyapunov(&a, &c).is_none());
        assert!(solve_stein(&a, &c).is_none());
    }
}
