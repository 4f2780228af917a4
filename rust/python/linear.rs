//! `dip.LinearModel`, `lqr`, `dlqr`, `c2d`.

use super::convert::*;
use crate::linear::LinearModel as RsLinear;
use crate::{discretize, lqr};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;

/// A linear state-space model.
#[pyclass(name = "LinearModel", module = "dip", frozen)]
pub struct PyLinear {
    pub(crate) inner: RsLinear,
    pub(crate) x_eq: Option<Vec<f64>>,
    pub(crate) u_eq: Option<Vec<f64>>,
    pub(crate) input: Option<&'static str>,
}

#[pymethods]
impl PyLinear {
    #[new]
    #[pyo3(signature = (A, B, C=None, D=None))]
    #[allow(non_snake_case)]
    fn new(
        A: &Bound<'_, PyAny>,
        B: &Bound<'_, PyAny>,
        C: Option<&Bound<'_, PyAny>>,
        D: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let a = matrix(A, "A", None, None)?;
        let n = a.nrows();
        let b = matrix(B, "B", Some(n), None)?;
        let c = match C {
            Some(c) => matrix(c, "C", None, Some(n))?,
            None => DMatrix::identity(n, n),
        };
        let d = match D {
            Some(d) => matrix(d, "D", Some(c.nrows()), Some(b.ncols()))?,
            None => DMatrix::zeros(c.nrows(), b.ncols()),
        };
        Ok(PyLinear {
            inner: RsLinear::new(a, b, c, d).py()?,
            x_eq: None,
            u_eq: None,
            input: None,
        })
    }

    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.a)
    }
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.b)
    }
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.c)
    }
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.d)
    }
    /// The equilibrium state this model was linearized at (None if built from matrices).
    #[getter]
    fn x_eq<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.x_eq.as_deref().map(|v| vec_to_py(py, v))
    }
    /// The equilibrium input (None if built from matrices).
    #[getter]
    fn u_eq<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.u_eq.as_deref().map(|v| vec_to_py(py, v))
    }
    /// Which input convention B refers to ("generalized" or "joint"), None if built from matrices.
    #[getter]
    fn input(&self) -> Option<&'static str> {
        self.input
    }
    #[getter]
    fn nstates(&self) -> usize {
        self.inner.dims().0
    }
    #[getter]
    fn ninputs(&self) -> usize {
        self.inner.dims().1
    }
    #[getter]
    fn noutputs(&self) -> usize {
        self.inner.dims().2
    }

    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<numpy::Complex64>>> {
        Ok(complex_to_py(py, &self.inner.poles().py()?))
    }
    fn ctrb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.ctrb().py()?)
    }
    fn ctrb_rank(&self) -> PyResult<usize> {
        self.inner.ctrb_rank().py()
    }
    fn obsv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.obsv().py()?)
    }
    fn obsv_rank(&self) -> PyResult<usize> {
        self.inner.obsv_rank().py()
    }

    /// `(num, den)`: `num` of shape `(noutputs, ninputs, n + 1)`, `den` of shape `(n + 1,)`,
    /// highest power first.
    fn tf<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray3<f64>>, F64Array1<'py>)> {
        let tf = self.inner.tf().py()?;
        let (n, m, p) = self.inner.dims();
        let flat: Vec<f64> = tf.num.iter().flatten().flatten().copied().collect();
        let num = PyArray1::from_vec(py, flat).reshape([p, m, n + 1])?;
        Ok((num, vec_to_py(py, &tf.den)))
    }

    /// The closed loop under `u = r - K x`: `(A - B K, B, C - D K, D)`.
    #[allow(non_snake_case)]
    fn closed_loop(&self, K: &Bound<'_, PyAny>) -> PyResult<PyLinear> {
        let (n, m, _) = self.inner.dims();
        let k = matrix(K, "K", Some(m), Some(n))?;
        Ok(PyLinear {
            inner: self.inner.closed_loop(&k).py()?,
            x_eq: self.x_eq.clone(),
            u_eq: self.u_eq.clone(),
            input: self.input,
        })
    }

    fn __repr__(&self) -> String {
        let (n, m, p) = self.inner.dims();
        format!("LinearModel(nstates={n}, ninputs={m}, noutputs={p})")
    }
}

pub(crate) type LqrResult<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<numpy::Complex64>>,
);

pub(crate) fn lqr_args(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    r: &Bound<'_, PyAny>,
) -> PyResult<[DMatrix<f64>; 4]> {
    let a = matrix(a, "A", None, None)?;
    let n = a.nrows();
    let b = matrix(b, "B", Some(n), None)?;
    let m = b.ncols();
    Ok([
        a,
        b,
        matrix(q, "Q", Some(n), Some(n))?,
        matrix(r, "R", Some(m), Some(m))?,
    ])
}

pub(crate) fn lqr_to_py<'py>(py: Python<'py>, sol: &lqr::Lqr) -> PyResult<LqrResult<'py>> {
    Ok((
        mat_to_py(py, &sol.k)?,
        mat_to_py(py, &sol.s)?,
        complex_to_py(py, &sol.e),
    ))
}

/// Continuous-time LQR: `(K, S, E)` as python-control's `lqr`.
#[pyfunction(name = "lqr")]
#[allow(non_snake_case)]
pub(crate) fn py_lqr<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
) -> PyResult<LqrResult<'py>> {
    let [a, b, q, r] = lqr_args(A, B, Q, R)?;
    // O(n^3) work that touches no Python object: let other threads run meanwhile.
    let sol = py.detach(|| lqr::lqr(&a, &b, &q, &r));
    lqr_to_py(py, &sol.py()?)
}

/// Discrete-time LQR: `(K, S, E)` as python-control's `dlqr`.
#[pyfunction(name = "dlqr")]
#[allow(non_snake_case)]
pub(crate) fn py_dlqr<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
) -> PyResult<LqrResult<'py>> {
    let [a, b, q, r] = lqr_args(A, B, Q, R)?;
    let sol = py.detach(|| lqr::dlqr(&a, &b, &q, &r));
    lqr_to_py(py, &sol.py()?)
}

/// Zero-order-hold discretization: `(Ad, Bd)`.
#[pyfunction(name = "c2d")]
#[allow(non_snake_case)]
pub(crate) fn py_c2d<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    dt: f64,
) -> PyResult<MatrixPair<'py>> {
    let a = matrix(A, "A", None, None)?;
    let b = matrix(B, "B", Some(a.nrows()), None)?;
    let (ad, bd) = discretize::c2d_zoh(&a, &b, dt).py()?;
    Ok((mat_to_py(py, &ad)?, mat_to_py(py, &bd)?))
}
