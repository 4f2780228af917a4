//! Linear state-space models `x' = A x + B u`, `y = C x + D u`: poles, controllability,
//! observability and the transfer-function matrix, for any size.

use crate::error::{check_finite_matrix, Error, Result};
use crate::schur::real_schur;
use nalgebra::{Complex, DMatrix};

/// A continuous-time linear model. Build with [`LinearModel::new`], which checks shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

/// A transfer-function matrix over one common denominator, coefficients highest power
/// first (numpy's `poly` order): `G[i][j](s) = num[i][j](s) / den(s)` from input `j` to
/// output `i`. Every numerator has `den.len()` coefficients (leading ones may be zero).
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    pub num: Vec<Vec<Vec<f64>>>,
    pub den: Vec<f64>,
}

fn shape_of(m: &DMatrix<f64>) -> String {
    format!("({}, {})", m.nrows(), m.ncols())
}

/// Numerical rank with numpy's default tolerance (`max(sv) * max(rows, cols) * eps`).
pub fn rank(m: &DMatrix<f64>) -> usize {
    if m.is_empty() {
        return 0;
    }
    let sv = m.clone().svd(false, false).singular_values;
    let tol = sv.max() * (m.nrows().max(m.ncols()) as f64) * f64::EPSILON;
    sv.iter().filter(|&&s| s > tol).count()
}

/// Balancing as LAPACK's `dgebal` (job 'S', scaling only): `D^-1 M D` with `D` diagonal,
/// powers of two, so that each row and column have comparable 2-norms. The similarity is
/// exact in floating point (powers of two only shift exponents) and the eigenvalues are the
/// same; the QR iteration's backward error, `eps ||M||`, is then measured against a norm
/// that is no longer dominated by a few entries decades above the rest. Returns the
/// balanced matrix and the diagonal of `D`.
pub(crate) fn balance(m: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    const RADIX: f64 = 2.0;
    const FACTOR: f64 = 0.95;
    // dgebal's guards: never scale an entry past the range where it under- or overflows.
    let sfmin1 = f64::MIN_POSITIVE / (f64::EPSILON / 2.0);
    let sfmax1 = 1.0 / sfmin1;
    let sfmin2 = sfmin1 * RADIX;
    let sfmax2 = 1.0 / sfmin2;
    let n = m.nrows();
    let mut a = m.clone();
    let mut d = vec![1.0; n];
    // dgebal loops until no row changes; the guards make it terminate, the cap keeps a
    // pathological matrix from costing more than a few hundred sweeps of O(n^2).
    for _ in 0..(100 + 10 * n) {
        let mut changed = false;
        for i in 0..n {
            let mut ca = a.column(i).amax();
            let mut ra = a.row(i).amax();
            // 2-norms without squaring the entries: a column of 1e305 is not infinite.
            let mut c = if ca > 0.0 {
                ca * (a.column(i) / ca).norm()
            } else {
                0.0
            };
            let mut r = if ra > 0.0 {
                ra * (a.row(i) / ra).norm()
            } else {
                0.0
            };
            if c == 0.0 || r == 0.0 || !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let s = c + r;
            let mut f: f64 = 1.0;
            let mut g = r / RADIX;
            while c < g && f.max(c).max(ca) < sfmax2 && r.min(g).min(ra) > sfmin2 {
                f *= RADIX;
                c *= RADIX;
                ca *= RADIX;
                r /= RADIX;
                g /= RADIX;
                ra /= RADIX;
            }
            g = c / RADIX;
            while g >= r && r.max(ra) < sfmax2 && f.min(c).min(g).min(ca) > sfmin2 {
                f /= RADIX;
                c /= RADIX;
                g /= RADIX;
                ca /= RADIX;
                r *= RADIX;
                ra *= RADIX;
            }
            if c + r >= FACTOR * s
                || (f < 1.0 && d[i] < 1.0 && f * d[i] <= sfmin1)
                || (f > 1.0 && d[i] > 1.0 && d[i] >= sfmax1 / f)
            {
                continue;
            }
            d[i] *= f;
            changed = true;
            a.row_mut(i).scale_mut(1.0 / f);
            a.column_mut(i).scale_mut(f);
        }
        if !changed {
            break;
        }
    }
    (a, d)
}

/// Eigenvalues of a square matrix sorted by (real, imaginary) part, so results compare run
/// to run; `None` if the matrix has a non-finite entry, or in the (never observed) case
/// that the QR iteration exhausts its bound.
///
/// The matrix is balanced first (`balance`), as LAPACK's `dgeev` and so numpy's `eigvals`
/// do: the QR iteration's deflation test compares subdiagonal entries with `eps` times
/// their neighbours, and coefficients many decades apart would otherwise cost digits.
/// The iteration itself is this crate's own Francis double-shift QR ([`crate::schur`]):
/// nalgebra's `Schur` stalled on pendulum Jacobians off upright (one real, one imaginary
/// pair), and the simulator's step guard then had no eigenvalues to work with.
pub fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = m.nrows();
    if n == 0 {
        return Some(Vec::new());
    }
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let (mut m, _) = balance(m);
    // Like dgeev: bring the entries to unit size by a power of two before the iteration,
    // whose shifts square them (a motor's 1e258 s^-1 pole overflowed there), and scale the
    // eigenvalues back after; they overflow only if the true ones do.
    let amax = m.amax();
    let unit = if amax == 0.0 || (1e-150..=1e150).contains(&amax) {
        1.0
    } else {
        2f64.powi(amax.log2().round() as i32)
    };
    if unit != 1.0 {
        m /= unit;
    }
    let schur = real_schur(&m, false)?;
    let mut e: Vec<_> = schur.eigenvalues().iter().map(|z| z * unit).collect();
    if e.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return None;
    }
    e.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    Some(e)
}

impl LinearModel {
    /// Checks that `A` is n x n, `B` n x m, `C` p x n, `D` p x m, all finite.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n || n == 0 {
            return Err(Error::shape(
                "A",
                "a square (n, n) matrix with n >= 1",
                shape_of(&a),
            ));
        }
        if b.nrows() != n {
            return Err(Error::shape("B", format!("({n}, m)"), shape_of(&b)));
        }
        if c.ncols() != n {
            return Err(Error::shape("C", format!("(p, {n})"), shape_of(&c)));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(Error::shape(
                "D",
                format!("({}, {})", c.nrows(), b.ncols()),
                shape_of(&d),
            ));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            check_finite_matrix(name, m)?;
        }
        Ok(LinearModel { a, b, c, d })
    }

    /// Number of states, inputs, outputs.
    pub fn dims(&self) -> (usize, usize, usize) {
        (self.a.nrows(), self.b.ncols(), self.c.nrows())
    }

    /// Eigenvalues of `A`, sorted by real part then imaginary part.
    pub fn poles(&self) -> Result<Vec<Complex<f64>>> {
        eigenvalues(&self.a).ok_or_else(|| {
            Error::invalid(
                "A",
                "a matrix whose QR iteration did not converge",
                "a matrix with computable eigenvalues",
            )
        })
    }

    /// The controllability matrix `[B, AB, ..., A^(n-1) B]` (python-control's `ctrb`).
    pub fn ctrb(&self) -> DMatrix<f64> {
        let (n, m, _) = self.dims();
        let mut out = DMatrix::zeros(n, n * m);
        let mut block = self.b.clone();
        for k in 0..n {
            out.view_mut((0, k * m), (n, m)).copy_from(&block);
            block = &self.a * block;
        }
        out
    }

    /// The observability matrix `[C; CA; ...; C A^(n-1)]` (python-control's `obsv`).
    pub fn obsv(&self) -> DMatrix<f64> {
        let (n, _, p) = self.dims();
        let mut out = DMatrix::zeros(n * p, n);
        let mut block = self.c.clone();
        for k in 0..n {
            out.view_mut((k * p, 0), (p, n)).copy_from(&block);
            block *= &self.a;
        }
        out
    }

    /// Rank of [`LinearModel::ctrb`]; `n` means controllable.
    pub fn ctrb_rank(&self) -> usize {
        rank(&self.ctrb())
    }

    /// Rank of [`LinearModel::obsv`]; `n` means observable.
    pub fn obsv_rank(&self) -> usize {
        rank(&self.obsv())
    }

    /// The closed loop under `u = r - K x` with the new input `r`:
    /// `(A - B K, B, C - D K, D)`.
    pub fn closed_loop(&self, k: &DMatrix<f64>) -> Result<LinearModel> {
        let (n, m, _) = self.dims();
        if k.nrows() != m || k.ncols() != n {
            return Err(Error::shape("K", format!("({m}, {n})"), shape_of(k)));
        }
        check_finite_matrix("K", k)?;
        let (a, c) = (&self.a - &self.b * k, &self.c - &self.d * k);
        // A finite K can still overflow B K; the caller passed K, not the inner A - B K.
        if !(a.iter().all(|v| v.is_finite()) && c.iter().all(|v| v.is_finite())) {
            return Err(Error::invalid(
                "K",
                format!("a gain with entries up to {:e}", k.amax()),
                "a gain small enough that A - B K and C - D K are finite",
            ));
        }
        LinearModel::new(a, self.b.clone(), c, self.d.clone())
    }

    /// The transfer-function matrix `C (sI - A)^-1 B + D` over the characteristic polynomial
    /// of `A`.
    ///
    /// Faddeev–LeVerrier gives the characteristic polynomial and the adjugate
    /// `adj(sI - A) = sum_k N_k s^(n-1-k)` with only matrix products, exactly for the small
    /// systems this library builds; for large or badly scaled `A` (n beyond ~10) its
    /// coefficients lose accuracy.
    pub fn tf(&self) -> TransferFunction {
        let (n, m, p) = self.dims();
        let identity = DMatrix::<f64>::identity(n, n);
        let mut den = vec![0.0; n + 1];
        den[0] = 1.0;
        let mut adjugate_terms = Vec::with_capacity(n);
        let mut nk = identity.clone();
        for k in 1..=n {
            let an = &self.a * &nk;
            let ck = -an.trace() / k as f64;
            den[k] = ck;
            adjugate_terms.push(nk);
            nk = an + &identity * ck;
        }
        let mut num = vec![vec![vec![0.0; n + 1]; m]; p];
        for (k, adj) in adjugate_terms.iter().enumerate() {
            let g = &self.c * adj * &self.b;
            for i in 0..p {
                for j in 0..m {
                    num[i][j][k + 1] = g[(i, j)];
                }
            }
        }
        for i in 0..p {
            for j in 0..m {
                for k in 0..=n {
                    num[i][j][k] += self.d[(i, j)] * den[k];
                }
            }
        }
        TransferFunction { num, den }
    }
}

/// Shared by the crate's unit tests.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;

    /// The paper's printed `A`, `B` with `C` = both angles, `D` = 0.
    pub(crate) fn paper_printed() -> LinearModel {
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            44.145, 0.0, -14.715, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -44.145, 0.0, 29.43, 0.0,
        ]);
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 6.0, -6.0, 0.0, 0.0, -6.0, 12.0]);
        let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        LinearModel::new(a, b, c, DMatrix::zeros(2, 2)).unwrap()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use fixtures::paper_printed as paper;

    #[test]
    fn paper_poles_and_controllability() {
        let lin = paper();
        let p = lin.poles().unwrap();
        let want = [-7.9571, -3.2031, 3.2031, 7.9571];
        for (got, want) in p.iter().zip(want) {
            assert!((got.re - want).abs() < 5e-5 && got.im.abs() < 1e-9, "{p:?}");
        }
        assert_eq!(lin.ctrb_rank(), 4);
        assert_eq!(lin.obsv_rank(), 4);
    }

    #[test]
    fn paper_open_loop_transfer_functions() {
        let tf = paper().tf();
        let den = [1.0, 0.0, -73.575, 0.0, 44.145 * 14.715];
        for (g, w) in tf.den.iter().zip(den) {
            assert!((g - w).abs() < 1e-9, "{:?}", tf.den);
        }
        let want = [
            [[0.0, 0.0, 6.0, 0.0, -88.29], [0.0, 0.0, -6.0, 0.0, 0.0]],
            [[0.0, 0.0, -6.0, 0.0, 0.0], [0.0, 0.0, 12.0, 0.0, -264.87]],
        ];
        for i in 0..2 {
            for j in 0..2 {
                for k in 0..5 {
                    assert!(
                        (tf.num[i][j][k] - want[i][j][k]).abs() < 1e-9,
                        "{i}{j}: {:?}",
                        tf.num[i][j]
                    );
                }
            }
        }
    }

    #[test]
    fn transfer_function_evaluates_like_the_resolvent() {
        let lin = paper();
        let tf = lin.tf();
        let s = Complex::new(0.3, 1.7);
        let eval = |c: &[f64]| c.iter().fold(Complex::new(0.0, 0.0), |acc, &x| acc * s + x);
        let ac = lin.a.map(|v| Complex::new(v, 0.0));
        let resolvent = (DMatrix::<Complex<f64>>::identity(4, 4) * s - ac)
            .try_inverse()
            .unwrap();
        let g =
            lin.c.map(|v| Complex::new(v, 0.0)) * resolvent * lin.b.map(|v| Complex::new(v, 0.0));
        for i in 0..2 {
            for j in 0..2 {
                let v = eval(&tf.num[i][j]) / eval(&tf.den);
                assert!((v - g[(i, j)]).norm() < 1e-12, "{v} vs {}", g[(i, j)]);
            }
        }
    }

    #[test]
    fn eigenvalues_of_a_structured_matrix_on_which_plain_qr_cycles() {
        // The undamped pendulum's Jacobian off upright: lambda^2 are the eigenvalues of the
        // 2x2 block [[a, b], [c, d]], one positive and one negative here.
        let (a, b, c, d) = (30.0, -12.0, -40.0, 35.0);
        #[rustfmt::skip]
        let m = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            a, 0.0, b, 0.0,
            0.0, 0.0, 0.0, 1.0,
            c, 0.0, d, 0.0,
        ]);
        let e = eigenvalues(&m).expect("eigenvalues");
        let (tr, det) = (a + d, a * d - b * c);
        let disc = (tr * tr / 4.0 - det).sqrt();
        for mu in [tr / 2.0 + disc, tr / 2.0 - disc] {
            let root = Complex::new(mu, 0.0).sqrt();
            for lam in [root, -root] {
                assert!(
                    e.iter()
                        .any(|z| (z - lam).norm() < 1e-9 * (1.0 + lam.norm())),
                    "{e:?} {lam}"
                );
            }
        }
    }

    /// Every eigenvalue in `want` has a distinct match in `got` within `tol`.
    fn assert_spectrum(got: &[Complex<f64>], want: &[Complex<f64>], tol: f64) {
        assert_eq!(got.len(), want.len());
        let mut used = vec![false; got.len()];
        for w in want {
            let best = (0..got.len())
                .filter(|&i| !used[i])
                .min_by(|&i, &j| (got[i] - w).norm().total_cmp(&(got[j] - w).norm()))
                .unwrap();
            assert!((got[best] - w).norm() <= tol, "{w} not in {got:?}");
            used[best] = true;
        }
    }

    #[test]
    fn eigenvalues_of_known_spectra_under_rotation_and_scaling() {
        // Q D Q' with D block diagonal of known eigenvalues and Q a random rotation, then
        // S^-1 (Q D Q') S with S spanning twelve decades: +- pairs (a frictionless
        // pendulum's), imaginary pairs, repeated eigenvalues, zeros, complex pairs.
        let mut rng = crate::schur::tests::Rng(42);
        let spectra: [&[(f64, f64)]; 5] = [
            &[(3.04, 0.0), (-3.04, 0.0), (0.0, 4.05), (0.0, -4.05)],
            &[
                (2.0, 0.0),
                (2.0, 0.0),
                (2.0, 0.0),
                (-1.0, 0.5),
                (-1.0, -0.5),
                (0.0, 0.0),
            ],
            &[(0.0, 1.0), (0.0, -1.0), (0.0, 1.0), (0.0, -1.0)],
            &[
                (1e-3, 0.0),
                (-1e3, 0.0),
                (5.0, 7.0),
                (5.0, -7.0),
                (0.0, 0.0),
                (-2.0, 0.0),
            ],
            &[(0.0, 0.0), (0.0, 0.0), (0.0, 0.0)],
        ];
        for spectrum in spectra {
            let n = spectrum.len();
            let mut d = DMatrix::<f64>::zeros(n, n);
            let mut i = 0;
            while i < n {
                let (re, im) = spectrum[i];
                if im == 0.0 {
                    d[(i, i)] = re;
                    i += 1;
                } else {
                    // [[re, im * k], [-im / k, re]] has eigenvalues re +- i im for any k.
                    d[(i, i)] = re;
                    d[(i + 1, i + 1)] = re;
                    d[(i, i + 1)] = im * 2.0;
                    d[(i + 1, i)] = -im / 2.0;
                    i += 2;
                }
            }
            let want: Vec<_> = spectrum
                .iter()
                .map(|&(re, im)| Complex::new(re, im))
                .collect();
            let size = want.iter().map(|z| z.norm()).fold(1.0, f64::max);
            for trial in 0..20 {
                let q = rng.matrix(n, n).qr().q();
                let mut m = &q * &d * q.transpose();
                if trial % 2 == 1 {
                    let scale: Vec<f64> = (0..n)
                        .map(|i| 10f64.powi(12 * i as i32 / n as i32 - 6))
                        .collect();
                    m = DMatrix::from_fn(n, n, |i, j| m[(i, j)] * scale[j] / scale[i]);
                }
                let got = eigenvalues(&m).expect("eigenvalues");
                // Repeated eigenvalues of a normal matrix stay well conditioned; the
                // scaled copies are still similar to it.
                assert_spectrum(&got, &want, 1e-9 * size);
            }
        }
        // A Jordan block: its eigenvalue is only determined to eps^(1/3).
        let mut rng = crate::schur::tests::Rng(7);
        for _ in 0..20 {
            let j = DMatrix::from_fn(3, 3, |i, k| {
                if i == k {
                    -1.5
                } else if k == i + 1 {
                    1.0
                } else {
                    0.0
                }
            });
            let q = rng.matrix(3, 3).qr().q();
            let got = eigenvalues(&(&q * j * q.transpose())).expect("eigenvalues");
            assert_spectrum(&got, &[Complex::new(-1.5, 0.0); 3], 1e-4);
        }
    }

    #[test]
    fn shapes_are_checked() {
        let lin = paper();
        let bad = LinearModel::new(
            lin.a.clone(),
            DMatrix::zeros(3, 2),
            lin.c.clone(),
            lin.d.clone(),
        );
        assert!(matches!(bad, Err(Error::DimensionMismatch { ref name, .. }) if name == "B"));
        assert!(matches!(
            lin.closed_loop(&DMatrix::zeros(4, 2)),
            Err(Error::DimensionMismatch { .. })
        ));
    }
}
