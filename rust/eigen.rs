//! Eigenvalues of a real square matrix: balancing (LAPACK's `dgebal`), scaling to unit size,
//! and the diagonal blocks of the real Schur form from the crate's `schur` module.

use crate::dense::pow2_floor;
use crate::schur::real_schur;
use nalgebra::{Complex, DMatrix};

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
/// The iteration itself is this crate's own Francis double-shift QR (module `schur`):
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
        pow2_floor(amax)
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
