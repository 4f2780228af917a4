//! Continuous-to-discrete conversion of a linear model for a sampled controller.
//!
//! [`c2d_zoh`] assumes a zero-order hold: the input is constant over each sample of length
//! `dt`, as it is for the sampled controllers of [`crate::sim`]. Then, exactly,
//! `x[k+1] = Ad x[k] + Bd u[k]` with `Ad = e^{A dt}` and `Bd = ∫_0^dt e^{A s} ds B`. Both come
//! out of one matrix exponential of the augmented matrix `[[A, B], [0, 0]] dt` (Van Loan's
//! trick), which stays exact when `A` is singular (integrators), where the textbook
//! `A^{-1} (Ad - I) B` does not exist. This is what `scipy.signal.cont2discrete(method="zoh")`
//! and python-control's `sample_system` compute.

use nalgebra::DMatrix;

use crate::dense::{check_all_entries, check_input, check_square};
use crate::error::{check_finite_matrix, check_positive, Error, Result};

/// Zero-order-hold discretization of `x' = A x + B u` with sample time `dt` (seconds).
///
/// Returns `(Ad, Bd)` with `Ad = e^{A dt}` (n x n) and `Bd = ∫_0^dt e^{A s} ds B` (n x m).
///
/// # Errors
/// [`Error::InvalidParameter`] if `dt` is not finite and `> 0`, if an entry of `A` or `B`
/// is not finite, or if `A dt` is so large that the exponential overflows;
/// [`Error::DimensionMismatch`] unless `A` is square and `B` has as many rows as `A`.
///
/// ```
/// # use nalgebra::DMatrix;
/// // Double integrator: Ad = [[1, dt], [0, 1]], Bd = [dt^2 / 2, dt].
/// let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
/// let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
/// let (ad, bd) = dip::discretize::c2d_zoh(&a, &b, 0.1).unwrap();
/// assert!((ad[(0, 1)] - 0.1).abs() < 1e-15 && (bd[(0, 0)] - 0.005).abs() < 1e-15);
/// ```
pub fn c2d_zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    // In signature order, and non-finite before too large (see `check_all_entries`), so
    // that with several bad arguments the first that is wrong by any standard is named.
    let n = check_square("A", a)?;
    let m = check_input(b, n)?;
    check_finite_matrix("A", a)?;
    check_finite_matrix("B", b)?;
    check_positive("dt", dt)?;
    check_all_entries(&[("A", a), ("B", b)])?;

    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    // Beyond this the exponential overflows for any unstable mode, and nalgebra's scaling
    // loop runs for a very long time: refuse it up front.
    const MAX_NORM: f64 = 1e9;
    if aug.norm() > MAX_NORM {
        return Err(Error::invalid(
            "dt",
            dt,
            &format!(
                "a sample time with ||[A, B] dt|| <= {MAX_NORM:e} (it is {:e})",
                aug.norm()
            ),
        ));
    }
    // nalgebra's `exp` is scaling-and-squaring with Padé approximants up to degree 13
    // (Al-Mohy & Higham 2009), the same algorithm as scipy.linalg.expm.
    let e = aug.exp();
    if e.iter().any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "dt",
            dt,
            "a sample time small enough that exp(A dt) is finite",
        ));
    }
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lqr::{dlqr, lqr};

    fn close(x: f64, y: f64, rel: f64) -> bool {
        (x - y).abs() <= rel * y.abs().max(1e-300)
    }

    #[test]
    fn scalar_closed_form() {
        for &(a, b, dt) in &[
            (-2.0, 3.0, 0.1),
            (0.7, -1.5, 0.01),
            (5.0, 2.0, 1.0),
            (-40.0, 1.0, 0.5),
            (1e-9, 1.0, 1e-3),
        ] {
            let (ad, bd) = c2d_zoh(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                dt,
            )
            .unwrap();
            let ead = (a * dt).exp();
            // (e^{a dt} - 1) / a, written with exp_m1 so that a -> 0 stays accurate.
            let bd_exact = (a * dt).exp_m1() / a * b;
            assert!(
                close(ad[(0, 0)], ead, 1e-14),
                "a={a} dt={dt}: {ad} vs {ead}"
            );
            assert!(
                close(bd[(0, 0)], bd_exact, 1e-13),
                "a={a} dt={dt}: {bd} vs {bd_exact}"
            );
        }
    }

    #[test]
    fn double_integrator_closed_form() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        for &dt in &[1e-4, 0.01, 0.3, 2.0, 50.0] {
            let (ad, bd) = c2d_zoh(&a, &b, dt).unwrap();
            let ad_exact = DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]);
            let bd_exact = DMatrix::from_row_slice(2, 1, &[dt * dt / 2.0, dt]);
            assert!((&ad - &ad_exact).norm() <= 1e-14 * ad_exact.norm(), "{ad}");
            assert!((&bd - &bd_exact).norm() <= 1e-14 * bd_exact.norm(), "{bd}");
        }
    }

    #[test]
    fn semigroup_property() {
        // Two half steps equal one full step: Ad(dt) = Ad(dt/2)^2, Bd(dt) = (Ad(dt/2) + I) Bd(dt/2).
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, 44.145, 0.0, -14.715, 0.0, 0.0, 0.0, 0.0, 1.0, -44.145, 0.0,
                29.43, 0.0,
            ],
        );
        let b = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 6.0, -6.0, 0.0, 0.0, -6.0, 12.0]);
        let (ad, bd) = c2d_zoh(&a, &b, 0.02).unwrap();
        let (ah, bh) = c2d_zoh(&a, &b, 0.01).unwrap();
        assert!((&ad - &ah * &ah).norm() <= 1e-13 * ad.norm());
        let bd2 = (&ah + DMatrix::identity(4, 4)) * &bh;
        assert!((&bd - bd2).norm() <= 1e-13 * bd.norm());
    }

    #[test]
    fn dlqr_of_sampled_system_approaches_lqr() {
        // The discrete cost sum(x'Qx + u'Ru) is (1/dt) times the continuous one as dt -> 0,
        // and a common factor does not change the gain: K_d(dt) -> K with error O(dt).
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
        let q = c.transpose() * &c;
        let r = DMatrix::identity(2, 2);
        let k = lqr(&a, &b, &q, &r).unwrap().k;
        let mut last = f64::INFINITY;
        for &dt in &[1e-2, 1e-3, 1e-4] {
            let (ad, bd) = c2d_zoh(&a, &b, dt).unwrap();
            let kd = dlqr(&ad, &bd, &q, &r).unwrap().k;
            let err = (&kd - &k).norm() / k.norm();
            assert!(err < 10.0 * dt, "dt={dt}: relative gain error {err}");
            assert!(
                err < last / 5.0,
                "dt={dt}: {err} did not shrink from {last}"
            );
            last = err;
        }
    }

    #[test]
    fn errors_name_the_argument() {
        let a = DMatrix::from_element(2, 2, 0.0);
        let b = DMatrix::from_element(2, 1, 1.0);
        for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            match c2d_zoh(&a, &b, dt) {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "dt"),
                other => panic!("dt={dt}: {other:?}"),
            }
        }
        match c2d_zoh(&DMatrix::zeros(2, 3), &b, 0.1) {
            Err(Error::DimensionMismatch { name, got, .. }) => {
                assert_eq!((name.as_str(), got.as_str()), ("A", "(2, 3)"))
            }
            other => panic!("{other:?}"),
        }
        match c2d_zoh(&a, &DMatrix::zeros(3, 1), 0.1) {
            Err(Error::DimensionMismatch { name, expected, .. }) => {
                assert_eq!(
                    (name.as_str(), expected.as_str()),
                    ("B", "(2, m) with m >= 1")
                )
            }
            other => panic!("{other:?}"),
        }
        let mut bad = a.clone();
        bad[(1, 0)] = f64::NAN;
        match c2d_zoh(&bad, &b, 0.1) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "A[1, 0]"),
            other => panic!("{other:?}"),
        }
        let huge = DMatrix::from_element(2, 2, 1e3);
        match c2d_zoh(&huge, &b, 10.0) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "dt"),
            other => panic!("{other:?}"),
        }
    }
}
