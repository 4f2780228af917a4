//! Linear state-space models `x' = A x + B u`, `y = C x + D u`: poles, controllability,
//! observability and the transfer-function matrix, for any size.

use crate::dense::pow2_floor;
pub use crate::eigen::eigenvalues;
use crate::error::{check_finite_matrix, Error, Result};
use nalgebra::{Complex, DMatrix, SVD};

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

/// Numerical rank with numpy's default tolerance (`max(sv) * max(rows, cols) * eps`);
/// `None` if an entry is not finite or the SVD exhausts its iteration bound.
///
/// The matrix is first brought to unit size by a power of two (exact, and the rank is
/// scale-invariant): nalgebra's SVD squares entries, so one of 1e200 gave NaN singular
/// values and a panic in its sort, and an unbounded iteration on NaN never returned.
pub fn rank(m: &DMatrix<f64>) -> Option<usize> {
    if m.is_empty() {
        return Some(0);
    }
    if !m.iter().all(|v| v.is_finite()) {
        return None;
    }
    let amax = m.amax();
    if amax == 0.0 {
        return Some(0);
    }
    let unit = m / pow2_floor(amax);
    let sv = SVD::try_new(
        unit,
        false,
        false,
        f64::EPSILON,
        100 * m.nrows().max(m.ncols()) + 1000,
    )?
    .singular_values;
    let tol = sv.max() * (m.nrows().max(m.ncols()) as f64) * f64::EPSILON;
    Some(sv.iter().filter(|&&s| s > tol).count())
}

/// Which Krylov matrix: controllability `[B, AB, ...]` or observability `[C; CA; ...]`.
#[derive(Clone, Copy)]
enum Krylov {
    Ctrb,
    Obsv,
}

/// `[B, AB, ..., A^(n-1) B]` side by side, or `[C; CA; ...; C A^(n-1)]` stacked.
fn krylov(a: &DMatrix<f64>, start: &DMatrix<f64>, kind: Krylov) -> DMatrix<f64> {
    let n = a.nrows();
    if let Krylov::Obsv = kind {
        let p = start.nrows();
        let mut out = DMatrix::zeros(n * p, n);
        let mut block = start.clone();
        for k in 0..n {
            out.view_mut((k * p, 0), (p, n)).copy_from(&block);
            block *= a;
        }
        out
    } else {
        let m = start.ncols();
        let mut out = DMatrix::zeros(n, n * m);
        let mut block = start.clone();
        for k in 0..n {
            out.view_mut((0, k * m), (n, m)).copy_from(&block);
            block = a * block;
        }
        out
    }
}

/// The Krylov matrix of `A / s` and `start / t`, with `s` and `t` powers of two that bring
/// `A` to norm at most 1 and `start` to unit entries: its k-th block is the unscaled one divided
/// by `t s^k`, so its rank is the same, and no power of `A` can overflow or underflow.
fn scaled_krylov(a: &DMatrix<f64>, start: &DMatrix<f64>, kind: Krylov) -> DMatrix<f64> {
    // ||A||_2 <= n max|a_ij|: two exact divisions, neither of which can overflow.
    let s = a.amax();
    let a = if s > 0.0 {
        a / pow2_floor(s) / pow2_floor(a.nrows() as f64) / 2.0
    } else {
        a.clone()
    };
    let t = start.amax();
    let start = if t > 0.0 {
        start / pow2_floor(t)
    } else {
        start.clone()
    };
    krylov(&a, &start, kind)
}

/// The error for a Krylov matrix whose entries overflowed: the powers of `A` did it (the
/// other factor is finite, as every argument was checked).
fn check_krylov(
    out: &DMatrix<f64>,
    a_name: &str,
    a: &DMatrix<f64>,
    other_name: &str,
    other: &DMatrix<f64>,
) -> Result<()> {
    if out.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    Err(Error::invalid(
        a_name,
        format!(
            "a matrix with entries up to {:.6e} ({other_name}'s up to {:.6e})",
            a.amax(),
            other.amax()
        ),
        &format!(
            "entries small enough that every power of {a_name} up to n - 1 times \
             {other_name} is finite in f64 (the rank methods have no such limit)"
        ),
    ))
}

fn tf_overflow(name: &str, m: &DMatrix<f64>, what: &str) -> Error {
    Error::invalid(
        name,
        format!("a matrix with entries up to {:.6e}", m.amax()),
        &format!("entries small enough that the coefficients of {what} are finite in f64"),
    )
}

fn svd_failed(other_name: &str) -> Error {
    Error::invalid(
        "A",
        format!("a matrix whose Krylov matrix with {other_name} has no convergent SVD"),
        "a matrix whose singular values can be computed",
    )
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
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `A` if a power of `A` times `B` overflows f64
    /// (`A` of 1e110 with n = 4 does): the matrix cannot be returned, while
    /// [`LinearModel::ctrb_rank`] still can, as it never forms it.
    pub fn ctrb(&self) -> Result<DMatrix<f64>> {
        let out = krylov(&self.a, &self.b, Krylov::Ctrb);
        check_krylov(&out, "A", &self.a, "B", &self.b)?;
        Ok(out)
    }

    /// The observability matrix `[C; CA; ...; C A^(n-1)]` (python-control's `obsv`).
    ///
    /// # Errors
    /// As [`LinearModel::ctrb`], for `C` times powers of `A`.
    pub fn obsv(&self) -> Result<DMatrix<f64>> {
        let out = krylov(&self.a, &self.c, Krylov::Obsv);
        check_krylov(&out, "A", &self.a, "C", &self.c)?;
        Ok(out)
    }

    /// Rank of [`LinearModel::ctrb`]; `n` means controllable.
    ///
    /// Computed on the controllability matrix of `(A / s, B / t)` (`s`, `t` powers of two
    /// that bring `A` to norm at most 1 and `B` to unit entries), whose k-th block is
    /// `A^k B / (t s^k)`: the same rank in exact arithmetic, no overflow whatever the scale
    /// of `A`, and blocks of comparable size, so the rank decision is not dominated by the
    /// highest power of `A`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `A` in the (never observed) case that the SVD
    /// exhausts its iteration bound.
    pub fn ctrb_rank(&self) -> Result<usize> {
        rank(&scaled_krylov(&self.a, &self.b, Krylov::Ctrb)).ok_or_else(|| svd_failed("B"))
    }

    /// Rank of [`LinearModel::obsv`]; `n` means observable. Scaled as
    /// [`LinearModel::ctrb_rank`].
    ///
    /// # Errors
    /// As [`LinearModel::ctrb_rank`].
    pub fn obsv_rank(&self) -> Result<usize> {
        rank(&scaled_krylov(&self.a, &self.c, Krylov::Obsv)).ok_or_else(|| svd_failed("C"))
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
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `A` if a coefficient of the characteristic
    /// polynomial overflows f64 (they grow like `|A|^n`: `A` of 1e110 with n = 4), or the
    /// larger of `B` and `C` (or `D`) if a numerator coefficient does.
    pub fn tf(&self) -> Result<TransferFunction> {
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
        if !den.iter().all(|c| c.is_finite()) {
            return Err(tf_overflow("A", &self.a, "the characteristic polynomial"));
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
        let finite =
            |num: &Vec<Vec<Vec<f64>>>| num.iter().flatten().flatten().all(|c| c.is_finite());
        if !finite(&num) {
            let (name, m) = if self.c.amax() >= self.b.amax() {
                ("C", &self.c)
            } else {
                ("B", &self.b)
            };
            return Err(tf_overflow(name, m, "a numerator"));
        }
        for i in 0..p {
            for j in 0..m {
                for k in 0..=n {
                    num[i][j][k] += self.d[(i, j)] * den[k];
                }
            }
        }
        if !finite(&num) {
            return Err(tf_overflow("D", &self.d, "a numerator"));
        }
        Ok(TransferFunction { num, den })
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
        assert_eq!(lin.ctrb_rank(), Ok(4));
        assert_eq!(lin.obsv_rank(), Ok(4));
    }

    #[test]
    fn paper_open_loop_transfer_functions() {
        let tf = paper().tf().unwrap();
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
        let tf = lin.tf().unwrap();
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
    fn ranks_are_scale_free_and_bounded() {
        // Issue 9: A * 1e110 overflowed A^3 B and the SVD of the inf-laden matrix never
        // returned; a C of 1e308 entries did the same for obsv; a full 1e200 A panicked
        // in nalgebra's SVD (NaN singular values). The ranks are the unscaled ones.
        let lin = paper();
        for scale in [1e-300, 1e-110, 1.0, 1e110, 1e300] {
            let big = LinearModel::new(&lin.a * scale, lin.b.clone(), lin.c.clone(), lin.d.clone())
                .unwrap();
            assert_eq!(big.ctrb_rank(), Ok(4), "A * {scale:e}");
            assert_eq!(big.obsv_rank(), Ok(4), "A * {scale:e}");
        }
        let huge_c = LinearModel::new(
            lin.a.clone(),
            lin.b.clone(),
            DMatrix::from_element(2, 4, 1e308),
            lin.d.clone(),
        )
        .unwrap();
        // Both outputs read the same sum of the states: the rank of one output's.
        let one_c = LinearModel::new(
            lin.a.clone(),
            lin.b.clone(),
            DMatrix::from_element(1, 4, 1.0),
            DMatrix::zeros(1, 2),
        )
        .unwrap();
        assert_eq!(huge_c.obsv_rank(), one_c.obsv_rank());
        assert!(huge_c.obsv_rank().unwrap() >= 1);
        // A = 1e200 everywhere maps B = ones onto itself: rank 1.
        let full = LinearModel::new(
            DMatrix::from_element(3, 3, 1e200),
            DMatrix::from_element(3, 1, 1.0),
            DMatrix::identity(3, 3),
            DMatrix::zeros(3, 1),
        )
        .unwrap();
        assert_eq!(full.ctrb_rank(), Ok(1));
        assert_eq!(full.obsv_rank(), Ok(3));
        // An uncontrollable pair stays uncontrollable at any scale.
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0]);
        let b = DMatrix::from_column_slice(3, 1, &[1.0, 1.0, 0.0]);
        for scale in [1e-200, 1.0, 1e200] {
            let lin = LinearModel::new(
                &a * scale,
                &b * scale,
                DMatrix::identity(3, 3),
                DMatrix::zeros(3, 1),
            )
            .unwrap();
            assert_eq!(lin.ctrb_rank(), Ok(2), "{scale:e}");
        }
        // Entries at the top of the range: no scale factor may round up to inf.
        let top = DMatrix::from_row_slice(2, 2, &[f64::MAX, 0.0, 0.0, f64::MAX]);
        assert_eq!(rank(&top), Some(2));
        let lin = LinearModel::new(top.clone(), top.clone(), top, DMatrix::zeros(2, 2)).unwrap();
        assert_eq!((lin.ctrb_rank(), lin.obsv_rank()), (Ok(2), Ok(2)));
        let e = lin.poles().unwrap();
        assert!(e.iter().all(|z| z.re == f64::MAX && z.im == 0.0), "{e:?}");
        assert_eq!(rank(&DMatrix::from_element(2, 2, f64::NAN)), None);
        assert_eq!(rank(&DMatrix::zeros(2, 3)), Some(0));
    }

    #[test]
    fn overflowing_krylov_matrices_and_transfer_functions_are_errors() {
        let lin = paper();
        let big =
            LinearModel::new(&lin.a * 1e110, lin.b.clone(), lin.c.clone(), lin.d.clone()).unwrap();
        for result in [big.ctrb(), big.obsv()] {
            match result {
                Err(Error::InvalidParameter { name, expected, .. }) => {
                    assert_eq!(name, "A");
                    assert!(expected.contains("finite"), "{expected}");
                }
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(lin.ctrb().unwrap().ncols(), 8);
        // The transfer function too: its denominator grows like |A|^4.
        assert!(matches!(big.tf(), Err(Error::InvalidParameter { ref name, .. }) if name == "A"));
        let huge_c = LinearModel::new(
            lin.a.clone(),
            lin.b.clone(),
            DMatrix::from_element(2, 4, 1e308),
            lin.d.clone(),
        )
        .unwrap();
        assert!(
            matches!(huge_c.tf(), Err(Error::InvalidParameter { ref name, .. }) if name == "C")
        );
        let huge_d = LinearModel::new(
            lin.a.clone(),
            lin.b.clone(),
            lin.c.clone(),
            DMatrix::from_element(2, 2, 1e306),
        )
        .unwrap();
        assert!(
            matches!(huge_d.tf(), Err(Error::InvalidParameter { ref name, .. }) if name == "D")
        );
        assert_eq!(lin.obsv().unwrap().nrows(), 8);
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
