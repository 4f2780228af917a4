//! Conversions between Python objects and the core's types, and the exception tree.

use crate::error::{check_finite, Error};
use crate::model::{InputKind, Model, State, Vec2};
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

pub(crate) use crate::batch_spec::shape_text;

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

/// `input=` of a call that designs or runs a controller on `model`: `None` is the model's
/// own inputs, an explicit kind is checked against them ([`Actuation::input`]).
///
/// [`Actuation::input`]: crate::model::Actuation::input
pub(crate) fn control_input(model: &Model, input: Option<&str>) -> PyResult<InputKind> {
    let requested = input.map(input_kind).transpose()?;
    model.actuated().input(requested).py()
}

/// `input=` of a dynamics query on `model` (accelerations, Jacobians, holding torques):
/// `None` is the model's own inputs; an explicit kind is taken as asked, since the links'
/// response to any torque is well defined.
pub(crate) fn query_input(model: &Model, input: Option<&str>) -> PyResult<InputKind> {
    Ok(input
        .map(input_kind)
        .transpose()?
        .unwrap_or_else(|| model.actuated().inputs()))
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

/// How a number too large for the target type is shown: its own repr when short, else its
/// magnitude (`int.__repr__` refuses more than 4300 digits, and 400 digits help nobody).
pub(crate) fn shown_number(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(bits) = obj
        .call_method0("bit_length")
        .and_then(|b| b.extract::<u64>())
    {
        if bits > 64 {
            // log10|n| from its top 53 bits and the shift; exact to the digits shown.
            let shift = bits - 53;
            let top = obj
                .call_method0("__abs__")
                .and_then(|a| a.call_method1("__rshift__", (shift,)))
                .and_then(|t| t.extract::<f64>());
            if let Ok(top) = top {
                let log10 = top.log10() + shift as f64 * std::f64::consts::LOG10_2;
                let (e, m) = (log10.floor(), 10f64.powf(log10 - log10.floor()));
                let negative = obj.lt(0).unwrap_or(false);
                let sign = if negative { "-" } else { "" };
                let m = super::value::short_float(m);
                let m = m.strip_suffix(".0").unwrap_or(&m);
                return format!("{sign}{m}e+{e}");
            }
        }
    }
    match obj.repr() {
        Ok(r) => {
            let r = r.to_string();
            if r.chars().count() > 40 {
                format!("{}...", r.chars().take(37).collect::<String>())
            } else {
                r
            }
        }
        Err(_) => String::from("?"),
    }
}

/// What a number argument must be, said when it is not one or beyond the float range.
pub(crate) const REAL_RANGE: &str = "a real number within the float range (|v| <= 1.8e308)";

/// A Python real number (float, int, numpy scalar, anything with `__float__`) as an `f64`,
/// every failure naming `name`: a value beyond the float range (`10**400`) is an
/// `InvalidParameterError`, a value of the wrong type a `TypeError`. pyo3 itself only adds
/// the name as an exception note, which `str(e)` does not show. The range rule of each
/// parameter stays in the core; this only refuses what no `f64` can hold.
pub(crate) fn real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    let py = obj.py();
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) {
            to_py_err(Error::invalid(name, shown_number(obj), REAL_RANGE))
        } else if e.is_instance_of::<pyo3::exceptions::PyTypeError>(py) {
            type_error(obj, name, "a real number")
        } else {
            e
        }
    })
}

/// `None`, or a real number as in [`real`].
pub(crate) fn opt_real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<f64>> {
    if obj.is_none() {
        Ok(None)
    } else {
        real(obj, name).map(Some)
    }
}

/// A Python integer `>= 0` (anything with `__index__`) as a `usize`, every failure naming
/// `name`: a negative or too large one is an `InvalidParameterError`, a float or another
/// type a `TypeError`.
pub(crate) fn count(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    let py = obj.py();
    obj.extract::<usize>().map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) {
            to_py_err(Error::invalid(
                name,
                shown_number(obj),
                &format!("an integer >= 0 (and <= {})", usize::MAX),
            ))
        } else if e.is_instance_of::<pyo3::exceptions::PyTypeError>(py) {
            type_error(obj, name, "an integer >= 0")
        } else {
            e
        }
    })
}

/// `None`, or a count as in [`count`].
pub(crate) fn opt_count(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<usize>> {
    if obj.is_none() {
        Ok(None)
    } else {
        count(obj, name).map(Some)
    }
}

/// `TypeError: {name} must be {expected}, not {type}`, Python's own wording.
pub(crate) fn type_error(obj: &Bound<'_, PyAny>, name: &str, expected: &str) -> PyErr {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| String::from("?"));
    pyo3::exceptions::PyTypeError::new_err(format!("{name} must be {expected}, not {ty}"))
}

/// One `from_py_with` converter per argument name (`#[pyo3(from_py_with = arg_f64::dt)]`):
/// pyo3 gives a converter only the object, so the name is baked into a function of that
/// name. Add a name here when a binding takes a new number argument.
macro_rules! named_converters {
    ($module:ident, $conv:ident -> $ty:ty: $($name:ident),* $(,)?) => {
        pub(crate) mod $module {
            use pyo3::prelude::*;
            $(
                #[allow(non_snake_case, dead_code)]
                pub(crate) fn $name(obj: &Bound<'_, PyAny>) -> PyResult<$ty> {
                    super::$conv(obj, stringify!($name))
                }
            )*
        }
    };
}

named_converters!(arg_f64, real -> f64:
    m1, m2, l1, l2, g, b1, b2, c1, c2, I1, I2, p1, p2, p3, p4, p5, p6, cf1, cf2, cf_k, height, mass,
    L, R, km, kb, J, B, n, v_max, voltage, t_end, dt, torque, w,
    kp, ki, kd, tf, out_max, a1, a2, control_dt, settle_tol, angle_limit,
    n_lo, n_hi, tol, wc, alpha, n_filter, u_max, hysteresis,
);
named_converters!(arg_opt_f64, opt_real -> Option<f64>: control_dt, angle_limit, tt, pm,
    kp, kd, ke, kick, kick_energy, rho);
named_converters!(arg_count, count -> usize: start, samples);
named_converters!(arg_opt_count, opt_count -> Option<usize>: stop, threads);
