//! Conversions between Python objects and the core's types, and the exception tree.

use crate::error::{check_finite, Error};
use crate::model::{InputKind, State, Vec2};
use nalgebra::{Complex, DMatrix};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::IntoPyDict;

// Module `dip`, where the package exports them: pickle finds a class by its module and
// name, and Dask or a process pool sends a worker's error back pickled.
create_exception!(
    dip,
    DipError,
    PyValueError,
    "Base of every error dip raises (a ValueError)."
);
create_exception!(
    dip,
    InvalidParameterError,
    DipError,
    concat!(
        "An argument is outside its valid range or not finite (the message names it, its value\n",
        "and the valid range)."
    )
);
create_exception!(
    dip,
    ShapeError,
    DipError,
    concat!(
        "An array argument has the wrong shape (the message names it, the expected and the given\n",
        "shape)."
    )
);
create_exception!(
    dip,
    MassMatrixError,
    DipError,
    "The mass matrix is not (safely) positive definite for these parameters."
);
create_exception!(
    dip,
    NotStabilizableError,
    DipError,
    "``(A, B)`` has an unstable mode that ``B`` cannot reach."
);
create_exception!(
    dip,
    RiccatiError,
    DipError,
    "The Riccati equation has no accurate stabilizing solution (the residual is given)."
);
create_exception!(
    dip,
    NotEquilibriumError,
    DipError,
    "The point given to ``linearize`` is not an equilibrium (the residual is given)."
);

pub(crate) fn to_py_err(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::InvalidParameter { .. } => InvalidParameterError::new_err(msg),
        Error::DimensionMismatch { .. } => ShapeError::new_err(msg),
        Error::MassMatrixNotPositiveDefinite { .. } => MassMatrixError::new_err(msg),
        Error::NotStabilizable { .. } => NotStabilizableError::new_err(msg),
        Error::Riccati { .. } => RiccatiError::new_err(msg),
        Error::NotEquilibrium { .. } => NotEquilibriumError::new_err(msg),
        Error::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err(msg),
        #[allow(unreachable_patterns)]
        _ => DipError::new_err(msg),
    }
}

pub(crate) trait OrPyErr<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> OrPyErr<T> for crate::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py_err)
    }
}

/// `numpy.asarray(obj, dtype=float64)` with its shape, or an error naming the argument.
pub(crate) fn float_array(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    // numpy would drop an imaginary part with only a warning.
    let complex = np
        .call_method1("iscomplexobj", (obj,))
        .and_then(|v| v.is_truthy())
        .map_err(|e| {
            InvalidParameterError::new_err(format!(
                "invalid {name}: expected an array of real numbers ({e})"
            ))
        })?;
    if complex {
        return Err(InvalidParameterError::new_err(format!(
            "invalid {name}: expected real numbers, got a complex array"
        )));
    }
    let kwargs = [("dtype", np.getattr("float64")?)].into_py_dict(py)?;
    let arr = np
        .call_method("asarray", (obj,), Some(&kwargs))
        .map_err(|e| {
            InvalidParameterError::new_err(format!(
                "invalid {name}: expected an array of real numbers ({e})"
            ))
        })?;
    let arr = arr.cast::<PyArrayDyn<f64>>().map_err(|_| {
        InvalidParameterError::new_err(format!("invalid {name}: expected an array of real numbers"))
    })?;
    let shape = arr.shape().to_vec();
    // Read as a flat C-ordered slice, never as an ndarray view: rust-numpy's views panic on
    // the more than 32 dimensions that numpy 2 allows (the caller checks the shape). A
    // strided, misaligned or foreign-order array is copied to a fresh C-ordered one first.
    let readonly = arr.readonly();
    // as_slice is in memory order: an F-ordered array must be copied, not read.
    let c_slice = if arr.is_c_contiguous() {
        readonly.as_slice().ok()
    } else {
        None
    };
    let values: Vec<f64> = match c_slice {
        Some(v) => v.to_vec(),
        None => {
            let c = arr.call_method0("copy")?;
            let c = c.cast::<PyArrayDyn<f64>>().map_err(|_| {
                InvalidParameterError::new_err(format!(
                    "invalid {name}: expected an array of real numbers"
                ))
            })?;
            c.readonly().as_slice()?.to_vec()
        }
    };
    Ok((shape, values))
}

pub(crate) use crate::sweep::shape_text;

pub(crate) fn vector<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let (shape, v) = float_array(obj, name)?;
    if shape != [N] {
        return Err(to_py_err(Error::shape(
            name,
            format!("({N},)"),
            shape_text(&shape),
        )));
    }
    // Every fixed-size vector argument (a state, an input, weights) must be finite; limits
    // that may be infinite (`u_max`) are read with `float_array` instead.
    check_finite(name, &v).py()?;
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(out)
}

pub(crate) fn state(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<State> {
    Ok(State::from(vector::<4>(obj, name)?))
}

pub(crate) fn vec2(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec2> {
    Ok(Vec2::from(vector::<2>(obj, name)?))
}

/// A symmetric input limit: a scalar for both inputs, or one per input.
pub(crate) fn input_limit(obj: &Bound<'_, PyAny>) -> PyResult<Vec2> {
    let (shape, v) = float_array(obj, "u_max")?;
    match shape.as_slice() {
        [] => Ok(Vec2::new(v[0], v[0])),
        [2] => Ok(Vec2::new(v[0], v[1])),
        _ => Err(to_py_err(Error::shape(
            "u_max",
            "a scalar or (2,)",
            shape_text(&shape),
        ))),
    }
}

/// A 2-D array as a matrix; `rows`/`cols` of `None` accept any size.
pub(crate) fn matrix(
    obj: &Bound<'_, PyAny>,
    name: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let (shape, v) = float_array(obj, name)?;
    let ok = shape.len() == 2
        && rows.is_none_or(|r| shape[0] == r)
        && cols.is_none_or(|c| shape[1] == c);
    if !ok {
        let dim = |d: Option<usize>, s: &str| d.map_or(s.to_owned(), |d| d.to_string());
        return Err(to_py_err(Error::shape(
            name,
            format!("({}, {})", dim(rows, "rows"), dim(cols, "cols")),
            shape_text(&shape),
        )));
    }
    Ok(DMatrix::from_row_slice(shape[0], shape[1], &v))
}

pub(crate) fn input_kind(name: &str) -> PyResult<InputKind> {
    InputKind::parse(name).py()
}

pub(crate) fn mat_to_py<'py>(
    py: Python<'py>,
    m: &DMatrix<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<f64> = m.transpose().as_slice().to_vec();
    PyArray1::from_vec(py, rows).reshape([m.nrows(), m.ncols()])
}

pub(crate) fn vec_to_py<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

pub(crate) fn complex_to_py<'py>(
    py: Python<'py>,
    e: &[Complex<f64>],
) -> Bound<'py, PyArray1<numpy::Complex64>> {
    PyArray1::from_iter(py, e.iter().map(|c| numpy::Complex64::new(c.re, c.im)))
}

pub(crate) type MatrixPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);
pub(crate) type F64Array1<'py> = Bound<'py, PyArray1<f64>>;

/// Polled by long Rust work that runs without the GIL (`simulate_with`, the feasibility
/// search): takes the GIL for a moment and asks Python whether a signal handler raised
/// (Ctrl-C). The exception is kept, to be raised as it is once the work has stopped.
#[derive(Default)]
pub(crate) struct SignalPoll {
    pending: Option<PyErr>,
}

impl SignalPoll {
    /// True once a signal handler has raised.
    pub(crate) fn stop(&mut self) -> bool {
        if self.pending.is_none() {
            self.pending = Python::attach(|py| py.check_signals().err());
        }
        self.pending.is_some()
    }

    /// `result`, unless a signal handler raised during the work: then its exception.
    pub(crate) fn finish<T>(self, result: crate::Result<T>) -> PyResult<T> {
        match self.pending {
            Some(e) => Err(e),
            None => result.py(),
        }
    }
}
