//! Small dense-matrix helpers shared by the linear-algebra modules (`state_space`, `eigen`,
//! `riccati`, `lqr`, `discretize`): the argument checks every matrix entry point runs (shape,
//! finite entries, a norm that does not overflow) with their error texts, and exact
//! power-of-two scaling.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// A power of two within a factor 2 of `x > 0`, kept a normal number (dividing by it is
/// exact). Rounding `log2` up could give 2^1024 = inf for entries near `f64::MAX`, and
/// everything divided by it 0.
pub(crate) fn pow2_floor(x: f64) -> f64 {
    2f64.powi((x.log2().floor() as i32).clamp(-1022, 1023))
}

pub(crate) fn shape_of(m: &DMatrix<f64>) -> String {
    format!("({}, {})", m.nrows(), m.ncols())
}

/// `[[a, b], [c, d]]`, row by row, for error messages.
pub(crate) fn fmt_matrix(m: &DMatrix<f64>) -> String {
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

/// `m` must be `rows x cols`.
pub(crate) fn check_shape(name: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<()> {
    if m.shape() != (rows, cols) {
        return Err(Error::shape(name, format!("({rows}, {cols})"), shape_of(m)));
    }
    Ok(())
}

/// Finite entries, and a finite norm.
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

pub(crate) fn check_norm(name: &str, m: &DMatrix<f64>) -> Result<()> {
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
