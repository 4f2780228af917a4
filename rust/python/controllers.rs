//! `dip.Lqr`, `dip.Schedule`, `dip.Sum` and plain callables: the `controller` argument of
//! `dip.simulate` and `dip.simulate_batch`, each a [`Law`] of the core.
//!
//! A callable becomes a [`Function`] for one run: each call takes the GIL, passes `(t, x)`
//! (a float and a fresh `(4,)` array) and checks what comes back. The first failure (an
//! exception, or an output that is not two finite numbers) is kept in the run's [`Failures`]
//! and ends the run there; `simulate` then raises `dip.ControllerError` from it.

use super::actuators::{pid_pair, PyPid};
use super::convert::*;
use crate::error::Error;
use crate::law::{Function, Hold, Law, Lqr, Schedule};
use crate::model::State;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::create_exception;
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};
use std::sync::{Arc, Mutex};

create_exception!(
    dip,
    ControllerError,
    DipError,
    concat!(
        "A callable controller failed during a run (raised, or returned something other than\n",
        "two finite numbers). Raised from that error (its ``__cause__``, with the traceback);\n",
        "``.trajectory`` holds the run up to the sample where it failed."
    )
);

/// Registers the controller classes and their error.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLqr>()?;
    m.add_class::<PySchedule>()?;
    m.add_class::<PySum>()?;
    m.add("ControllerError", m.py().get_type::<ControllerError>())?;
    Ok(())
}

/// LQR state feedback ``u = u_ref - K (x - x_ref)``, with optional PID on the angles.
///
/// Holds a design, never a run's state: one object can drive any number of runs. Add a
/// ``Schedule`` or a callable to it (``+``) for a feed-forward input.
///
/// Parameters
/// ----------
/// K : (2, 4) or (1, 4)
///     The gain, in the run's input kind; ``(1, 4)`` is the driven joint's row of an
///     underactuated model (``Model.with_actuation``).
/// x_ref : (4,), optional
///     Set point (default upright at rest).
/// u_ref : (2,), optional
///     Feed-forward input at the set point (default: the input holding ``x_ref``).
/// pid : Pid or (Pid, Pid), optional
///     A PID per joint on the angle error ``x_ref - a``, added to the state feedback.
#[pyclass(name = "Lqr", module = "dip", frozen)]
pub struct PyLqr {
    law: Lqr,
}

#[pymethods]
impl PyLqr {
    #[new]
    #[pyo3(signature = (K, *, x_ref=None, u_ref=None, pid=None))]
    #[allow(non_snake_case)]
    fn new(
        K: &Bound<'_, PyAny>,
        x_ref: Option<&Bound<'_, PyAny>>,
        u_ref: Option<&Bound<'_, PyAny>>,
        pid: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let k = matrix(K, "K", None, Some(4))?;
        if !(1..=2).contains(&k.nrows()) {
            return Err(to_py_err(Error::shape(
                "K",
                "(2, 4) or (1, 4)",
                format!("({}, 4)", k.nrows()),
            )));
        }
        let rows = (0..k.nrows())
            .map(|r| std::array::from_fn(|c| k[(r, c)]))
            .collect();
        let x_ref = x_ref.map(|x| state(x, "x_ref")).transpose()?;
        let u_ref = u_ref.map(|u| vec2(u, "u_ref")).transpose()?;
        let pid = pid.map(pid_pair).transpose()?;
        let law = Lqr::new(Some(rows), x_ref.unwrap_or_else(State::zeros), u_ref, pid).py()?;
        Ok(PyLqr { law })
    }

    /// The gain, shape (2, 4) or (1, 4).
    #[getter(K)]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = self.law.k.as_deref().unwrap_or(&[]);
        PyArray1::from_vec(py, rows.as_flattened().to_vec()).reshape([rows.len(), 4])
    }

    /// The set point, shape (4,).
    #[getter]
    fn x_ref<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.law.x_ref.as_slice())
    }

    /// The feed-forward input at the set point, shape (2,); None: the input holding x_ref.
    #[getter]
    fn u_ref<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.law.u_ref.map(|u| vec_to_py(py, u.as_slice()))
    }

    /// The PID per joint, or None.
    #[getter]
    fn pid(&self) -> Option<(PyPid, PyPid)> {
        self.law
            .pid
            .map(|[a, b]| (PyPid { inner: a }, PyPid { inner: b }))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let k = self.k(py)?.call_method0("tolist")?.repr()?.to_string();
        let mut s = format!("Lqr({k}");
        if self.law.x_ref != State::zeros() {
            s += &format!(", x_ref={:?}", self.law.x_ref.as_slice());
        }
        if let Some(u) = self.law.u_ref {
            s += &format!(", u_ref={:?}", u.as_slice());
        }
        if self.law.pid.is_some() {
            s += ", pid=...";
        }
        Ok(s + ")")
    }

    /// Pickled as its constructor's arguments.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let rebuild = py.get_type::<PyLqr>().getattr("_from_state")?;
        let state = (self.k(py)?, self.x_ref(py), self.u_ref(py), self.pid());
        Ok((rebuild, state.into_pyobject(py)?))
    }

    #[staticmethod]
    #[allow(non_snake_case)]
    fn _from_state(
        K: &Bound<'_, PyAny>,
        x_ref: &Bound<'_, PyAny>,
        u_ref: Option<&Bound<'_, PyAny>>,
        pid: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        PyLqr::new(K, Some(x_ref), u_ref, pid)
    }

    fn __add__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PySum> {
        PySum::of(&[slf.as_any().clone(), other.clone()])
    }

    fn __radd__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PySum> {
        PySum::of(&[other.clone(), slf.as_any().clone()])
    }
}

/// An open-loop input: ``u[i]`` from time ``t[i]`` on (``hold="zoh"``), or linear between
/// the times (``hold="linear"``); before the first time and after the last, the end input.
///
/// Times are seconds from the run's start, the inputs in the run's input kind (joint
/// torques for an underactuated model, the passive column zero). A schedule whose times are
/// a run's control instants and whose inputs are its ``Trajectory.u`` replays it exactly.
///
/// Parameters
/// ----------
/// t : (n,)
///     Times, s, finite and strictly increasing (n >= 1).
/// u : (n, 2)
///     Inputs, finite.
/// hold : "zoh" or "linear"
///     Zero-order hold (the default) or linear interpolation.
#[pyclass(name = "Schedule", module = "dip", frozen)]
pub struct PySchedule {
    law: Arc<Schedule>,
}

#[pymethods]
impl PySchedule {
    #[new]
    #[pyo3(signature = (t, u, *, hold="zoh"))]
    fn new(t: &Bound<'_, PyAny>, u: &Bound<'_, PyAny>, hold: &str) -> PyResult<Self> {
        let hold = Hold::parse(hold).py()?;
        let (ts, tv) = float_array(t, "t")?;
        if ts.len() != 1 {
            return Err(to_py_err(Error::shape(
                "t",
                "(n,)",
                crate::batch_spec::shape_text(&ts),
            )));
        }
        let (us, uv) = float_array(u, "u")?;
        if us.len() != 2 || us[1] != 2 || us[0] != ts[0] {
            return Err(to_py_err(Error::shape(
                "u",
                format!("({}, 2): one input per time", ts[0]),
                crate::batch_spec::shape_text(&us),
            )));
        }
        let inputs = uv.chunks(2).map(|c| [c[0], c[1]]).collect();
        Ok(PySchedule {
            law: Arc::new(Schedule::new(tv, inputs, hold).py()?),
        })
    }

    /// The times, s, shape (n,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.law.times())
    }

    /// The inputs, shape (n, 2).
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v = self.law.inputs();
        PyArray1::from_vec(py, v.as_flattened().to_vec()).reshape([v.len(), 2])
    }

    /// How the input holds between the times: "zoh" or "linear".
    #[getter]
    fn hold(&self) -> &'static str {
        self.law.hold().name()
    }

    /// The input at time ``t`` (what a run samples at ``t``), shape (2,).
    fn at<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = real(t, "t")?;
        Ok(vec_to_py(py, &self.law.at(t)))
    }

    fn __len__(&self) -> usize {
        self.law.times().len()
    }

    fn __repr__(&self) -> String {
        let t = self.law.times();
        format!(
            "Schedule(n={}, t=[{:?}, {:?}], hold='{}')",
            t.len(),
            t[0],
            t[t.len() - 1],
            self.hold()
        )
    }

    /// Pickled as its constructor's arguments.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let rebuild = py.get_type::<PySchedule>().getattr("_from_state")?;
        Ok((
            rebuild,
            (self.t(py), self.u(py)?, self.hold()).into_pyobject(py)?,
        ))
    }

    #[staticmethod]
    fn _from_state(t: &Bound<'_, PyAny>, u: &Bound<'_, PyAny>, hold: &str) -> PyResult<Self> {
        PySchedule::new(t, u, hold)
    }

    fn __add__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PySum> {
        PySum::of(&[slf.as_any().clone(), other.clone()])
    }

    fn __radd__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PySum> {
        PySum::of(&[other.clone(), slf.as_any().clone()])
    }
}

/// The sum of controllers (``a + b``): at most one ``Lqr`` (the feedback) plus any
/// ``Schedule`` or callable (feed-forward inputs added to its ``u_ref`` at each sample):
/// ``u = u_ref + f1(t) + ... - K (x - x_ref) + PID``, then the run's ``u_max``. Without an
/// ``Lqr``, the sum of the feed-forward inputs alone.
///
/// Parameters
/// ----------
/// parts : sequence of Lqr, Schedule, Sum or callable
///     Nested sums are flattened.
#[pyclass(name = "Sum", module = "dip", frozen)]
pub struct PySum {
    parts: Vec<Py<PyAny>>,
}

impl PySum {
    /// The sum of `parts`, checked (each a controller, at most one Lqr).
    fn of(parts: &[Bound<'_, PyAny>]) -> PyResult<PySum> {
        let mut flat = Vec::new();
        for p in parts {
            match p.cast::<PySum>() {
                Ok(s) => flat.extend(s.get().parts.iter().map(|q| q.clone_ref(p.py()))),
                Err(_) => flat.push(p.clone().unbind()),
            }
        }
        let sum = PySum { parts: flat };
        sum.law(parts[0].py(), &mut Failures::default())?;
        Ok(sum)
    }

    fn law(&self, py: Python<'_>, failures: &mut Failures) -> PyResult<Law> {
        let laws = self
            .parts
            .iter()
            .map(|p| law_of(p.bind(py), failures))
            .collect::<PyResult<Vec<_>>>()?;
        Law::sum(laws).py()
    }
}

#[pymethods]
impl PySum {
    #[new]
    fn new(parts: &Bound<'_, PyAny>) -> PyResult<Self> {
        let parts: Vec<Bound<'_, PyAny>> = parts.try_iter()?.collect::<PyResult<_>>()?;
        if parts.is_empty() {
            return Err(to_py_err(Error::invalid(
                "parts",
                "()",
                "at least one controller",
            )));
        }
        PySum::of(&parts)
    }

    /// The summed controllers, in order.
    #[getter]
    fn parts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.parts.iter().map(|p| p.bind(py)))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let parts = self
            .parts
            .iter()
            .map(|p| p.bind(py).repr().map(|r| r.to_string()))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(parts.join(" + "))
    }

    /// Pickled as its parts (picklable when they are).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyType>, Bound<'py, PyTuple>)> {
        Ok((py.get_type::<PySum>(), PyTuple::new(py, [self.parts(py)?])?))
    }

    fn __add__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PySum> {
        PySum::of(&[slf.as_any().clone(), other.clone()])
    }

    fn __radd__(slf: &Bound<'_, Self>, other: &Bound<'_, PyAny>) -> PyResult<PySum> {
        PySum::of(&[other.clone(), slf.as_any().clone()])
    }
}

/// Where the callables of one run keep their first failure.
#[derive(Default)]
pub(crate) struct Failures {
    slots: Vec<Arc<Mutex<Option<PyErr>>>>,
}

impl Failures {
    /// The first failure of the run, if any (taken out).
    pub(crate) fn take(&self) -> Option<PyErr> {
        self.slots
            .iter()
            .find_map(|s| s.lock().map_or(None, |mut e| e.take()))
    }
}

/// What `f` returned, as two finite numbers, or an error naming the controller.
fn checked_output(out: &Bound<'_, PyAny>, t: f64) -> PyResult<[f64; 2]> {
    let (shape, v) = float_array(out, "controller(t, x)")?;
    if shape != [2] {
        return Err(to_py_err(Error::shape(
            "controller(t, x)",
            format!("(2,), the input in the run's input kind (at t = {t})"),
            crate::batch_spec::shape_text(&shape),
        )));
    }
    if let Some(j) = v.iter().position(|x| !x.is_finite()) {
        return Err(to_py_err(Error::invalid(
            &format!("controller(t, x)[{j}]"),
            v[j],
            &format!("a finite input (at t = {t})"),
        )));
    }
    Ok([v[0], v[1]])
}

/// A callable as a [`Function`] whose failures go to `failures`.
fn function_of(f: &Bound<'_, PyAny>, failures: &mut Failures) -> Function {
    let slot = Arc::new(Mutex::new(None::<PyErr>));
    failures.slots.push(slot.clone());
    let f = f.clone().unbind();
    Function(Arc::new(move |t: f64, x: &[f64; 4]| {
        Python::attach(|py| {
            let out = f
                .bind(py)
                .call1((t, vec_to_py(py, x)))
                .and_then(|out| checked_output(&out, t));
            match out {
                Ok(u) => Some(u),
                Err(e) => {
                    if let Ok(mut s) = slot.lock() {
                        s.get_or_insert(e);
                    }
                    None
                }
            }
        })
    }))
}

/// The law of a `controller` argument: a dip controller, or any callable `f(t, x) -> u`.
pub(crate) fn law_of(obj: &Bound<'_, PyAny>, failures: &mut Failures) -> PyResult<Law> {
    if let Ok(l) = obj.cast::<PyLqr>() {
        return Ok(Law::Lqr(l.get().law.clone()));
    }
    if let Ok(s) = obj.cast::<PySchedule>() {
        return Ok(Law::Schedule(s.get().law.clone()));
    }
    if let Ok(s) = obj.cast::<PySum>() {
        return s.get().law(obj.py(), failures);
    }
    if let Ok(s) = obj.cast::<super::swing_up::PySwingUp>() {
        return Ok(Law::SwingUp(s.get().design));
    }
    if obj.is_callable() {
        return Ok(Law::Function(function_of(obj, failures)));
    }
    let shown = obj.repr().map(|r| r.to_string()).unwrap_or_default();
    Err(to_py_err(Error::invalid(
        "controller",
        shown,
        "a dip.Lqr, dip.Schedule, a sum of them, a dip.swing_up, or a callable f(t, x) -> u",
    )))
}
