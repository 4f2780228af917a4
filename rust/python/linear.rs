//! `dip.LinearModel`, `lqr`, `dlqr`, `c2d`.

use super::convert::*;
use super::value::{hash_floats, short_float};
use crate::error::Error;
use crate::model::{Actuation, InputKind};
use crate::state_space::LinearModel as RsLinear;
use crate::{discretize, lqr};
use nalgebra::DMatrix;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use std::hash::{Hash, Hasher};

/// ``x' = A x + B u``, ``y = C x + D u`` (C defaults to I, D to 0).
///
/// Immutable values: equal when the matrices, the equilibrium, the input kind and the driven
/// joints are; hashable; picklable.
#[pyclass(name = "LinearModel", module = "dip", frozen, eq, hash)]
#[derive(PartialEq)]
pub struct PyLinear {
    pub(crate) inner: RsLinear,
    pub(crate) x_eq: Option<Vec<f64>>,
    pub(crate) u_eq: Option<Vec<f64>>,
    pub(crate) input: Option<&'static str>,
    /// Which joints `B`'s columns drive, for a model from `Model.linearize`.
    pub(crate) actuated: Option<Actuation>,
}

impl Hash for PyLinear {
    fn hash<H: Hasher>(&self, state: &mut H) {
        let l = &self.inner;
        for m in [&l.a, &l.b, &l.c, &l.d] {
            m.shape().hash(state);
            hash_floats(state, m.iter().copied());
        }
        for v in [&self.x_eq, &self.u_eq] {
            v.as_ref().map(Vec::len).hash(state);
            hash_floats(state, v.iter().flatten().copied());
        }
        self.input.hash(state);
        self.actuated.hash(state);
    }
}

/// What `LinearModel.__reduce__` pickles: `A, B, C, D`, the equilibrium, the input kind and
/// the driven joints.
type LinearState<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Option<Bound<'py, PyArray1<f64>>>,
    Option<Bound<'py, PyArray1<f64>>>,
    Option<&'static str>,
    Option<&'static str>,
);

/// An equilibrium vector of `len` entries (`x_eq` or `u_eq`), finite.
fn equilibrium(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    len: usize,
) -> PyResult<Option<Vec<f64>>> {
    let Some(obj) = obj else { return Ok(None) };
    let (shape, v) = float_array(obj, name)?;
    if shape != [len] {
        return Err(to_py_err(Error::shape(
            name,
            format!("({len},)"),
            crate::batch_spec::shape_text(&shape),
        )));
    }
    crate::error::check_finite(name, &v).py()?;
    Ok(Some(v))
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
            actuated: None,
        })
    }

    /// The state matrix, shape (n, n).
    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.a)
    }
    /// The input matrix, shape (n, m).
    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.b)
    }
    /// The output matrix, shape (p, n).
    #[getter(C)]
    fn c<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.c)
    }
    /// The feedthrough matrix, shape (p, m).
    #[getter(D)]
    fn d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.d)
    }
    /// The equilibrium state this model was linearized at (None if built from matrices).
    #[getter]
    fn x_eq<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.x_eq.as_deref().map(|v| vec_to_py(py, v))
    }
    /// The equilibrium input, shape (2,) in the convention of ``input`` (for an
    /// underactuated model both joint torques, the passive one 0); None if built from
    /// matrices.
    #[getter]
    fn u_eq<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.u_eq.as_deref().map(|v| vec_to_py(py, v))
    }
    /// Which input convention B refers to ("generalized" or "joint"), None if built from
    /// matrices.
    #[getter]
    fn input(&self) -> Option<&'static str> {
        self.input
    }
    /// Which joints the inputs drive (``"both"``, ``"shoulder"`` or ``"elbow"``: one column
    /// of ``B`` per driven joint), None if built from matrices.
    #[getter]
    fn actuated(&self) -> Option<&'static str> {
        self.actuated.map(Actuation::name)
    }
    /// n, the number of states.
    #[getter]
    fn nstates(&self) -> usize {
        self.inner.dims().0
    }
    /// m, the number of inputs.
    #[getter]
    fn ninputs(&self) -> usize {
        self.inner.dims().1
    }
    /// p, the number of outputs.
    #[getter]
    fn noutputs(&self) -> usize {
        self.inner.dims().2
    }

    /// Eigenvalues of A, sorted by real part then imaginary part.
    fn poles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<numpy::Complex64>>> {
        Ok(complex_to_py(py, &self.inner.poles().py()?))
    }
    /// The controllability matrix ``[B, A B, ..., A^(n-1) B]``, shape (n, n m).
    fn ctrb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.ctrb().py()?)
    }
    /// The numerical rank of ``ctrb()`` (n: controllable).
    fn ctrb_rank(&self) -> PyResult<usize> {
        self.inner.ctrb_rank().py()
    }
    /// The observability matrix ``[C; C A; ...; C A^(n-1)]``, shape (n p, n).
    fn obsv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.inner.obsv().py()?)
    }
    /// The numerical rank of ``obsv()`` (n: observable).
    fn obsv_rank(&self) -> PyResult<usize> {
        self.inner.obsv_rank().py()
    }

    /// ``(num (noutputs, ninputs, n+1), den (n+1,))``, highest power first, over the
    /// characteristic polynomial of A.
    fn tf<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyArray3<f64>>, F64Array1<'py>)> {
        let tf = self.inner.tf().py()?;
        let (n, m, p) = self.inner.dims();
        let flat: Vec<f64> = tf.num.iter().flatten().flatten().copied().collect();
        let num = PyArray1::from_vec(py, flat).reshape([p, m, n + 1])?;
        Ok((num, vec_to_py(py, &tf.den)))
    }

    /// ``(A - B K, B, C - D K, D)``: the loop ``u = r - K x`` with new input r.
    #[allow(non_snake_case)]
    fn closed_loop(&self, K: &Bound<'_, PyAny>) -> PyResult<PyLinear> {
        let (n, m, _) = self.inner.dims();
        let k = matrix(K, "K", Some(m), Some(n))?;
        Ok(PyLinear {
            inner: self.inner.closed_loop(&k).py()?,
            x_eq: self.x_eq.clone(),
            u_eq: self.u_eq.clone(),
            input: self.input,
            actuated: self.actuated,
        })
    }

    /// Rebuilds a model from the state `__reduce__` gives (pickle, copy), validated as the
    /// constructor and `Model.linearize` validate.
    #[staticmethod]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    #[pyo3(signature = (A, B, C, D, x_eq, u_eq, input, actuated=None))]
    fn _from_state(
        A: &Bound<'_, PyAny>,
        B: &Bound<'_, PyAny>,
        C: &Bound<'_, PyAny>,
        D: &Bound<'_, PyAny>,
        x_eq: Option<&Bound<'_, PyAny>>,
        u_eq: Option<&Bound<'_, PyAny>>,
        input: Option<&str>,
        actuated: Option<&str>,
    ) -> PyResult<Self> {
        let mut lin = Self::new(A, B, Some(C), Some(D))?;
        let (n, m, _) = lin.inner.dims();
        lin.actuated = actuated.map(Actuation::parse).transpose().py()?;
        lin.x_eq = equilibrium(x_eq, "x_eq", n)?;
        // Model.linearize's equilibrium input is the joint pair, also with one input.
        let u_len = if lin.actuated.is_some() { 2 } else { m };
        lin.u_eq = equilibrium(u_eq, "u_eq", u_len)?;
        lin.input = input.map(input_kind).transpose()?.map(InputKind::name);
        if let Some(a) = lin.actuated {
            if a.driven().len() != m {
                return Err(to_py_err(Error::shape(
                    "B",
                    format!(
                        "({n}, {}): one column per driven joint ({})",
                        a.driven().len(),
                        a.name()
                    ),
                    format!("({n}, {m})"),
                )));
            }
        }
        Ok(lin)
    }

    /// Pickled as its exact matrices, equilibrium, input kind and driven joints.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, LinearState<'py>)> {
        let rebuild = py.get_type::<PyLinear>().getattr("_from_state")?;
        let state = (
            self.a(py)?,
            self.b(py)?,
            self.c(py)?,
            self.d(py)?,
            self.x_eq(py),
            self.u_eq(py),
            self.input,
            self.actuated(),
        );
        Ok((rebuild, state))
    }

    fn __repr__(&self) -> String {
        let (n, m, p) = self.inner.dims();
        let mut r = format!("LinearModel(nstates={n}, ninputs={m}, noutputs={p}");
        if let Some(input) = self.input {
            r += &format!(", input='{input}'");
        }
        if let Some(a) = self.actuated.filter(|&a| a != Actuation::Both) {
            r += &format!(", actuated='{}'", a.name());
        }
        if let Some(x) = &self.x_eq {
            let x: Vec<String> = x.iter().map(|&v| short_float(v)).collect();
            r += &format!(", x_eq=[{}]", x.join(", "));
        }
        r + ")"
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

/// Continuous LQR ``(K, S, E)`` as python-control's ``lqr``: ``u = -K x``.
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

/// Discrete LQR ``(K, S, E)`` as python-control's ``dlqr``.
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

/// Zero-order-hold discretization ``(Ad, Bd)``.
#[pyfunction(name = "c2d")]
#[allow(non_snake_case)]
pub(crate) fn py_c2d<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = arg_f64::dt)] dt: f64,
) -> PyResult<MatrixPair<'py>> {
    let a = matrix(A, "A", None, None)?;
    let b = matrix(B, "B", Some(a.nrows()), None)?;
    let (ad, bd) = discretize::c2d_zoh(&a, &b, dt).py()?;
    Ok((mat_to_py(py, &ad)?, mat_to_py(py, &bd)?))
}
