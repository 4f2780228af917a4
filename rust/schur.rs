//! The real Schur form `M = Z T Z'` of a real square matrix: `Z` orthogonal, `T` upper
//! quasi-triangular (1x1 blocks for real eigenvalues, 2x2 blocks for complex pairs).
//!
//! Written for this crate from the textbook algorithm rather than taken from nalgebra,
//! whose `Schur` stalls on the Jacobians a pendulum has off upright (one real and one
//! imaginary pair): Householder reduction to Hessenberg form, then Francis's implicit
//! double-shift QR iteration with deflation of negligible subdiagonal entries, a start of
//! each bulge at the lowest pair of small subdiagonal entries, and exceptional shifts every
//! tenth iteration without deflation, which break the cycles a fixed shift pattern can fall
//! into. References: Golub & Van Loan, *Matrix Computations* (4th ed.), algorithms 7.4.2,
//! 7.5.1 and 7.5.2; the EISPACK routine `hqr2` (Martin, Peters & Wilkinson, Numer. Math.
//! 14, 1970) for the bulge start; LAPACK's `dlahqr` for the exceptional shifts and the
//! iteration bound.

use nalgebra::{Complex, DMatrix};

/// Iterations allowed per deflated eigenvalue (or pair), LAPACK's `30 * max(10, n)`.
fn max_iterations(n: usize) -> usize {
    30 * n.max(10)
}

/// A real Schur decomposition `M = Z T Z'`.
#[derive(Debug, Clone)]
pub(crate) struct RealSchur {
    /// Upper quasi-triangular; entries below the subdiagonal, and the subdiagonal entries
    /// between blocks, are exactly zero.
    pub t: DMatrix<f64>,
    /// Orthogonal; present when asked for.
    pub z: Option<DMatrix<f64>>,
}

impl RealSchur {
    /// Starts of the diagonal blocks and their sizes (1 or 2), top to bottom.
    pub fn blocks(&self) -> Vec<(usize, usize)> {
        let t = &self.t;
        let n = t.nrows();
        let mut out = Vec::with_capacity(n);
        let mut i = 0;
        while i < n {
            let size = if i + 1 < n && t[(i + 1, i)] != 0.0 {
                2
            } else {
                1
            };
            out.push((i, size));
            i += size;
        }
        out
    }

    /// The eigenvalues, block by block (a complex pair as `re - i im`, `re + i im`).
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let t = &self.t;
        let mut e = Vec::with_capacity(t.nrows());
        for (i, size) in self.blocks() {
            if size == 1 {
                e.push(Complex::new(t[(i, i)], 0.0));
            } else {
                let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
                let (l1, l2) = eig2(a, b, c, d);
                e.push(l1);
                e.push(l2);
            }
        }
        e
    }
}

/// Eigenvalues of `[[a, b], [c, d]]`, without the cancellation of the textbook formula:
/// the real pair from the larger root and Vieta's product, the complex pair from the
/// trace and the determinant's remainder.
pub(crate) fn eig2(a: f64, b: f64, c: f64, d: f64) -> (Complex<f64>, Complex<f64>) {
    let p = 0.5 * (a - d);
    let bc = b * c;
    let disc = p * p + bc;
    if disc >= 0.0 {
        let root = disc.sqrt();
        // z is d's distance to the eigenvalue farther from d; the other follows from
        // (l1 - d)(l2 - d) = -bc without subtracting nearly equal numbers.
        let z = p + root.copysign(p);
        if z == 0.0 {
            return (Complex::new(d, 0.0), Complex::new(d, 0.0));
        }
        let (l1, l2) = (d + z, d - bc / z);
        (Complex::new(l1.min(l2), 0.0), Complex::new(l1.max(l2), 0.0))
    } else {
        let re = 0.5 * (a + d);
        let im = (-disc).sqrt();
        (Complex::new(re, -im), Complex::new(re, im))
    }
}

/// Reduces `h` to upper Hessenberg form in place by Householder reflections, accumulating
/// them into `z` when given (Golub & Van Loan, algorithm 7.4.2).
fn hessenberg(h: &mut DMatrix<f64>, mut z: Option<&mut DMatrix<f64>>) {
    let n = h.nrows();
    let mut v = vec![0.0; n];
    for k in 0..n.saturating_sub(2) {
        // The reflector I - 2 v v' / (v' v) that zeroes h[k+2.., k].
        let scale: f64 = (k + 1..n).map(|i| h[(i, k)].abs()).sum();
        if scale == 0.0 {
            continue;
        }
        let mut sigma = 0.0;
        for i in k + 1..n {
            v[i] = h[(i, k)] / scale;
            sigma += v[i] * v[i];
        }
        let alpha = sigma.sqrt().copysign(v[k + 1]);
        // v'v / 2 of the reflector's vector, before v[k+1] takes alpha.
        let vtv = sigma + alpha * v[k + 1];
        v[k + 1] += alpha;
        if vtv == 0.0 {
            continue;
        }
        // h <- P h P with P = I - v v' / (v'v / 2) acting on rows and columns k+1..n.
        for j in 0..n {
            let dot: f64 = (k + 1..n).map(|i| v[i] * h[(i, j)]).sum();
            let f = dot / vtv;
            for i in k + 1..n {
                h[(i, j)] -= f * v[i];
            }
        }
        for i in 0..n {
            let dot: f64 = (k + 1..n).map(|j| h[(i, j)] * v[j]).sum();
            let f = dot / vtv;
            for j in k + 1..n {
                h[(i, j)] -= f * v[j];
            }
        }
        if let Some(z) = z.as_deref_mut() {
            for i in 0..n {
                let dot: f64 = (k + 1..n).map(|j| z[(i, j)] * v[j]).sum();
                let f = dot / vtv;
                for j in k + 1..n {
                    z[(i, j)] -= f * v[j];
                }
            }
        }
        for i in k + 2..n {
            h[(i, k)] = 0.0;
        }
    }
}

/// The real Schur form of `m` (finite entries assumed), with `Z` if `vectors`; `None` if
/// the QR iteration does not converge within its bound.
pub(crate) fn real_schur(m: &DMatrix<f64>, vectors: bool) -> Option<RealSchur> {
    let n = m.nrows();
    let mut h = m.clone();
    let mut z = vectors.then(|| DMatrix::<f64>::identity(n, n));
    hessenberg(&mut h, z.as_mut());
    francis_qr(&mut h, z.as_mut())?;
    Some(RealSchur { t: h, z })
}

/// Francis's double-shift QR iteration on the Hessenberg matrix `h`, to quasi-triangular
/// form, the similarity accumulated into `z`.
fn francis_qr(h: &mut DMatrix<f64>, mut z: Option<&mut DMatrix<f64>>) -> Option<()> {
    let n = h.nrows();
    let eps = f64::EPSILON;
    // The deflation test compares a subdiagonal entry with its diagonal neighbours; where
    // both are zero, with the norm of the whole matrix instead.
    let norm = h.iter().fold(0.0f64, |s, v| s + v.abs());
    if norm == 0.0 {
        return Some(());
    }
    let Some(mut hi) = n.checked_sub(1) else {
        return Some(());
    };
    let mut its = 0;
    loop {
        // The lowest l whose subdiagonal entry is negligible bounds the active window l..=hi.
        let mut l = hi;
        while l > 0 {
            let mut s = h[(l - 1, l - 1)].abs() + h[(l, l)].abs();
            if s == 0.0 {
                s = norm;
            }
            if h[(l, l - 1)].abs() <= eps * s {
                h[(l, l - 1)] = 0.0;
                break;
            }
            l -= 1;
        }
        if l + 1 >= hi {
            // A 1x1 or 2x2 block has converged.
            if l == 0 {
                break;
            }
            hi = l - 1;
            its = 0;
            continue;
        }
        its += 1;
        if its > max_iterations(n) {
            return None;
        }
        // The shifts: the eigenvalues of the trailing 2x2 block, as their sum and product,
        // or exceptional ones to break a cycle.
        let (mut x, mut y, mut w) = (
            h[(hi, hi)],
            h[(hi - 1, hi - 1)],
            h[(hi, hi - 1)] * h[(hi - 1, hi)],
        );
        if its % 10 == 0 {
            // dlahqr's: a complex pair about a diagonal entry, at distance of the size of
            // the nearby subdiagonal, from the top of the window and from its bottom in turn.
            let (d, s) = if its % 20 == 10 {
                (h[(l, l)], h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs())
            } else {
                (
                    h[(hi, hi)],
                    h[(hi, hi - 1)].abs() + h[(hi - 1, hi - 2)].abs(),
                )
            };
            x = d + 0.75 * s;
            y = x;
            w = -0.4375 * s * s;
        }
        // Start the bulge at the lowest m where two consecutive small subdiagonal entries
        // make the part above it decouple to working precision.
        let mut m = hi - 2;
        let (mut p, mut q, mut r);
        loop {
            let zz = h[(m, m)];
            let (rr, ss) = (x - zz, y - zz);
            p = (rr * ss - w) / h[(m + 1, m)] + h[(m, m + 1)];
            q = h[(m + 1, m + 1)] - zz - rr - ss;
            r = h[(m + 2, m + 1)];
            let s = p.abs() + q.abs() + r.abs();
            p /= s;
            q /= s;
            r /= s;
            if m == l {
                break;
            }
            let lhs = h[(m, m - 1)].abs() * (q.abs() + r.abs());
            let rhs =
                eps * p.abs() * (h[(m - 1, m - 1)].abs() + zz.abs() + h[(m + 1, m + 1)].abs());
            if lhs <= rhs {
                break;
            }
            m -= 1;
        }
        // Chase the bulge from m to hi with 3x3 (last one 2x2) reflectors.
        for k in m..hi {
            let last = k == hi - 1;
            let mut size = 1.0;
            if k != m {
                p = h[(k, k - 1)];
                q = h[(k + 1, k - 1)];
                r = if last { 0.0 } else { h[(k + 2, k - 1)] };
                let s = p.abs() + q.abs() + r.abs();
                if s == 0.0 {
                    continue;
                }
                p /= s;
                q /= s;
                r /= s;
                size = s;
            }
            let s = (p * p + q * q + r * r).sqrt().copysign(p);
            if s == 0.0 {
                continue;
            }
            if k != m {
                h[(k, k - 1)] = -s * size;
                h[(k + 1, k - 1)] = 0.0;
                if !last {
                    h[(k + 2, k - 1)] = 0.0;
                }
            } else if l != m {
                // The reflector also flips the entry that couples the bulge to the rows above.
                h[(k, k - 1)] = -h[(k, k - 1)];
            }
            // The reflector is I - u u' / u1 with u = [p + s, q, r] / s scaled as below.
            p += s;
            let (vx, vy, vz) = (p / s, q / s, r / s);
            let (q, r) = (q / p, r / p);
            for j in k..n {
                let mut f = h[(k, j)] + q * h[(k + 1, j)];
                if !last {
                    f += r * h[(k + 2, j)];
                    h[(k + 2, j)] -= f * vz;
                }
                h[(k, j)] -= f * vx;
                h[(k + 1, j)] -= f * vy;
            }
            let rows = hi.min(k + 3);
            for i in 0..=rows {
                let mut f = vx * h[(i, k)] + vy * h[(i, k + 1)];
                if !last {
                    f += vz * h[(i, k + 2)];
                    h[(i, k + 2)] -= f * r;
                }
                h[(i, k)] -= f;
                h[(i, k + 1)] -= f * q;
            }
            if let Some(z) = z.as_deref_mut() {
                for i in 0..n {
                    let mut f = vx * z[(i, k)] + vy * z[(i, k + 1)];
                    if !last {
                        f += vz * z[(i, k + 2)];
                        z[(i, k + 2)] -= f * r;
                    }
                    z[(i, k)] -= f;
                    z[(i, k + 1)] -= f * q;
                }
            }
        }
        // What the chase leaves below the subdiagonal is rounding: the form is Hessenberg.
        for i in m + 2..=hi {
            for j in m..i - 1 {
                h[(i, j)] = 0.0;
            }
        }
    }
    Some(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// xorshift64*, for reproducible test matrices.
    pub(crate) struct Rng(pub u64);
    impl Rng {
        pub fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        pub fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
            DMatrix::from_fn(r, c, |_, _| self.uniform())
        }
    }

    fn check_decomposition(m: &DMatrix<f64>) -> RealSchur {
        let s = real_schur(m, true).expect("converges");
        let (t, z) = (&s.t, s.z.as_ref().unwrap());
        let n = m.nrows();
        let scale = m.norm().max(f64::MIN_POSITIVE);
        let orth = (z.transpose() * z - DMatrix::<f64>::identity(n, n)).amax();
        assert!(orth < 1e-13 * n as f64, "Z'Z - I = {orth:e}");
        let back = (z * t * z.transpose() - m).amax() / scale;
        assert!(back < 1e-13 * n as f64, "||Z T Z' - M|| / ||M|| = {back:e}");
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(t[(i, j)], 0.0);
            }
        }
        // No two consecutive nonzero subdiagonal entries: blocks are 1x1 or 2x2.
        for i in 1..n.saturating_sub(1) {
            assert!(t[(i, i - 1)] == 0.0 || t[(i + 1, i)] == 0.0, "{t}");
        }
        s
    }

    #[test]
    fn random_matrices_decompose() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        for n in 1..=40 {
            for _ in 0..3 {
                check_decomposition(&rng.matrix(n, n));
            }
        }
    }

    #[test]
    fn structured_matrices_decompose() {
        // Cases where shifts built from the trailing block alone go round in circles: a
        // cyclic permutation (eigenvalues on the unit circle, all of one modulus), the
        // pendulum Jacobian off upright (a real and an imaginary pair), a Jordan block,
        // an already triangular matrix, zero.
        let n = 6;
        let perm = DMatrix::from_fn(n, n, |i, j| if (i + 1) % n == j { 1.0 } else { 0.0 });
        let s = check_decomposition(&perm);
        let mut e = s.eigenvalues();
        e.sort_by(|a, b| a.arg().total_cmp(&b.arg()));
        for (k, z) in e.iter().enumerate() {
            let want = Complex::from_polar(
                1.0,
                -std::f64::consts::PI + (k + 1) as f64 * 2.0 * std::f64::consts::PI / n as f64,
            );
            assert!((z - want).norm() < 1e-12, "{e:?}");
        }
        #[rustfmt::skip]
        let jac = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            30.0, 0.0, -12.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -40.0, 0.0, 35.0, 0.0,
        ]);
        check_decomposition(&jac);
        let jordan = DMatrix::from_fn(5, 5, |i, j| {
            if i == j {
                2.0
            } else if j == i + 1 {
                1.0
            } else {
                0.0
            }
        });
        check_decomposition(&jordan);
        check_decomposition(&DMatrix::from_fn(5, 5, |i, j| {
            if i <= j {
                (i + j) as f64
            } else {
                0.0
            }
        }));
        check_decomposition(&DMatrix::zeros(3, 3));
    }

    #[test]
    fn two_by_two_eigenvalues_are_accurate() {
        // Real pair with a tiny and a large root: Vieta keeps the tiny one's digits.
        let (l1, l2) = eig2(1e8, 1.0, 1.0, 0.0);
        assert!(
            (l1.re + 1e-8).abs() < 1e-22 && (l2.re - 1e8).abs() < 1e-6,
            "{l1} {l2}"
        );
        let (l1, l2) = eig2(0.0, 1.0, -4.0, 0.0);
        assert_eq!((l1, l2), (Complex::new(0.0, -2.0), Complex::new(0.0, 2.0)));
    }
}
