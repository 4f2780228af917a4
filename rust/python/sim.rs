//! `dip.simulate` and `dip.Trajectory`.

use super::actuators::{motor_pair, pid_pair};
use super::controllers::{law_of, ControllerError, Failures};
use super::convert::*;
use super::model::PyModel;
use crate::error::Error;
use crate::model::InputKind;
use crate::sim::{simulate_with, SimConfig, Status};
use nalgebra::Matrix2x4;
use numpy::{Ix1, Ix2, PyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::basic::CompareOp;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// A logged run of ``simulate``; time along axis 0.
///
/// Equal when every field is (arrays element by element, NaN equal to NaN); picklable;
/// not hashable (its arrays can be changed in place).
#[pyclass(name = "Trajectory", module = "dip", frozen)]
pub struct PyTrajectory {
    /// Sample times, s, shape (n,).
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// States, shape (n, 4).
    #[pyo3(get)]
    x: Py<PyArray2<f64>>,
    /// Applied inputs, shape (n, 2), in the convention given by ``input``.
    #[pyo3(get)]
    u: Py<PyArray2<f64>>,
    /// "completed", "non_finite", "angle_limit" or "interrupted".
    #[pyo3(get)]
    status: &'static str,
    /// A sentence on how the run ended.
    #[pyo3(get)]
    message: String,
    /// Plant steps taken.
    #[pyo3(get)]
    steps: usize,
    /// Time at which the run ended, s.
    #[pyo3(get)]
    t_final: f64,
    /// State at which the run ended (the last finite one), shape (4,).
    #[pyo3(get)]
    x_final: Py<PyArray1<f64>>,
    /// "generalized" or "joint".
    #[pyo3(get)]
    input: &'static str,
    /// Physical joint torques [t1, t2] acting on the links, shape (n, 2); with motors
    /// ``n km i``.
    #[pyo3(get)]
    torque: Py<PyArray2<f64>>,
    /// Armature currents, A, shape (n, 2); None without motors.
    #[pyo3(get)]
    current: Option<Py<PyArray2<f64>>>,
    /// Armature voltages, V, shape (n, 2); None without motors.
    #[pyo3(get)]
    voltage: Option<Py<PyArray2<f64>>>,
}

/// Whether two float arrays have the same shape and values, NaN equal to NaN (so that a
/// trajectory equals its pickled copy whatever it holds).
fn same_values<D: numpy::ndarray::Dimension>(
    a: &Bound<'_, PyArray<f64, D>>,
    b: &Bound<'_, PyArray<f64, D>>,
) -> PyResult<bool> {
    if a.shape() != b.shape() {
        return Ok(false);
    }
    let (a, b) = (a.try_readonly()?, b.try_readonly()?);
    let same = |(x, y): (&f64, &f64)| x == y || (x.is_nan() && y.is_nan());
    Ok(a.as_array().iter().zip(b.as_array().iter()).all(same))
}

fn same_pairs(
    py: Python<'_>,
    a: &Option<Py<PyArray2<f64>>>,
    b: &Option<Py<PyArray2<f64>>>,
) -> PyResult<bool> {
    match (a, b) {
        (None, None) => Ok(true),
        (Some(a), Some(b)) => same_values(a.bind(py), b.bind(py)),
        _ => Ok(false),
    }
}

/// The status name among the simulator's, as the static string a trajectory holds.
fn status_name(name: &str) -> PyResult<&'static str> {
    let all = [
        Status::Completed,
        Status::NonFinite { t: 0.0 },
        Status::AngleLimit { t: 0.0, joint: 1 },
        Status::Interrupted { t: 0.0 },
    ]
    .map(|s| s.name());
    all.into_iter().find(|n| *n == name).ok_or_else(|| {
        to_py_err(Error::invalid(
            "status",
            format!("{name:?}"),
            &format!("one of {}", all.join(", ")),
        ))
    })
}

/// A float array of exactly `shape`, copied (a fresh C-contiguous array the trajectory owns).
fn owned_array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (got, v) = float_array(obj, name)?;
    if got != shape {
        return Err(to_py_err(Error::shape(
            name,
            crate::batch_spec::shape_text(shape),
            crate::batch_spec::shape_text(&got),
        )));
    }
    Ok(PyArray1::from_vec(obj.py(), v))
}

fn owned_pairs(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    n: usize,
) -> PyResult<Option<Py<PyArray2<f64>>>> {
    obj.map(|o| Ok(owned_array(o, name, &[n, 2])?.reshape([n, 2])?.unbind()))
        .transpose()
}

#[pymethods]
impl PyTrajectory {
    fn __len__(&self) -> usize {
        Python::attach(|py| self.t.bind(py).len())
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory(samples={}, steps={}, t_final={:?}, status='{}', input='{}')",
            self.__len__(),
            self.steps,
            self.t_final,
            self.status,
            self.input
        )
    }

    /// Equal: the same values everywhere (arrays element by element, NaN equal to NaN).
    /// Not hashable: its arrays can be changed in place.
    fn __richcmp__(
        &self,
        py: Python<'_>,
        other: &Bound<'_, PyAny>,
        op: CompareOp,
    ) -> PyResult<Py<PyAny>> {
        let Ok(other) = other.cast::<PyTrajectory>() else {
            return Ok(py.NotImplemented());
        };
        let equal = self.equals(py, other.get())?;
        match op {
            CompareOp::Eq => Ok(equal.into_pyobject(py)?.to_owned().into_any().unbind()),
            CompareOp::Ne => Ok((!equal).into_pyobject(py)?.to_owned().into_any().unbind()),
            _ => Ok(py.NotImplemented()),
        }
    }

    /// Rebuilds a trajectory from the state `__reduce__` gives (pickle, copy): every array
    /// checked for its shape and copied.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t, x, u, status, message, steps, t_final, x_final, input, torque, current,
                        voltage))]
    fn _from_state(
        t: &Bound<'_, PyAny>,
        x: &Bound<'_, PyAny>,
        u: &Bound<'_, PyAny>,
        status: &str,
        message: String,
        steps: usize,
        t_final: f64,
        x_final: &Bound<'_, PyAny>,
        input: &str,
        torque: &Bound<'_, PyAny>,
        current: Option<&Bound<'_, PyAny>>,
        voltage: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (shape, _) = float_array(t, "t")?;
        let [n] = shape[..] else {
            return Err(to_py_err(Error::shape(
                "t",
                "(n,)",
                crate::batch_spec::shape_text(&shape),
            )));
        };
        Ok(PyTrajectory {
            t: owned_array(t, "t", &[n])?.unbind(),
            x: owned_array(x, "x", &[n, 4])?.reshape([n, 4])?.unbind(),
            u: owned_array(u, "u", &[n, 2])?.reshape([n, 2])?.unbind(),
            status: status_name(status)?,
            message,
            steps,
            t_final,
            x_final: owned_array(x_final, "x_final", &[4])?.unbind(),
            input: input_kind(input)?.name(),
            torque: owned_array(torque, "torque", &[n, 2])?
                .reshape([n, 2])?
                .unbind(),
            current: owned_pairs(current, "current", n)?,
            voltage: owned_pairs(voltage, "voltage", n)?,
        })
    }

    /// Pickled as its fields (the arrays as numpy arrays).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let rebuild = py.get_type::<PyTrajectory>().getattr("_from_state")?;
        let state = (
            self.t.clone_ref(py),
            self.x.clone_ref(py),
            self.u.clone_ref(py),
            self.status,
            self.message.clone(),
            self.steps,
            self.t_final,
            self.x_final.clone_ref(py),
            self.input,
            self.torque.clone_ref(py),
            self.current.as_ref().map(|a| a.clone_ref(py)),
            self.voltage.as_ref().map(|a| a.clone_ref(py)),
        );
        Ok((rebuild, state.into_pyobject(py)?))
    }
}

impl PyTrajectory {
    fn equals(&self, py: Python<'_>, o: &PyTrajectory) -> PyResult<bool> {
        let scalars = self.status == o.status
            && self.message == o.message
            && self.steps == o.steps
            && (self.t_final == o.t_final || (self.t_final.is_nan() && o.t_final.is_nan()))
            && self.input == o.input;
        Ok(scalars
            && same_values::<Ix1>(self.t.bind(py), o.t.bind(py))?
            && same_values::<Ix2>(self.x.bind(py), o.x.bind(py))?
            && same_values::<Ix2>(self.u.bind(py), o.u.bind(py))?
            && same_values::<Ix1>(self.x_final.bind(py), o.x_final.bind(py))?
            && same_values::<Ix2>(self.torque.bind(py), o.torque.bind(py))?
            && same_pairs(py, &self.current, &o.current)?
            && same_pairs(py, &self.voltage, &o.voltage)?)
    }
}

/// Nonlinear closed loop: RK4 at ``dt``, ``u = u_ref - K (x - x_ref)`` sampled every
/// ``control_dt`` and held, saturated at ``u_max``; stops on a non-finite state or
/// ``|a_i| > angle_limit``. Releases the GIL; Ctrl-C raises KeyboardInterrupt.
///
/// Parameters
/// ----------
/// model : Model
///     The plant (the links; with ``motors``, the motors are added as states).
/// x0 : (4,)
///     Initial state ``[a1, a1', a2, a2']``.
/// t_end, dt : float
///     Run length (a multiple of ``dt``) and RK4 step, s. With ``motors`` a ``dt`` above
///     the largest stable RK4 step of the plant is refused (the error names the limit).
/// K : (2, 4), optional
///     State-feedback gain (none: open loop, ``u = u_ref``); ``(1, 4)`` for an underactuated
///     model (``Model.with_actuation``), whose driven joint it feeds: the passive joint's
///     torque is exactly zero, whatever ``u_max`` says.
/// control_dt : float, optional
///     Controller period, a multiple of ``dt`` (default ``dt``).
/// u_max : float or (2,), optional
///     Input limit per channel (none by default).
/// angle_limit : float, optional
///     Stop when ``|a1|`` or ``|a2|`` exceeds it, rad.
/// x_ref, u_ref : (4,), (2,), optional
///     Set point and feed-forward input (default zero, and the input holding ``x_ref``).
/// log_every : int, optional
///     Log every that many plant steps (default 1).
/// input : "generalized" or "joint", optional
///     The convention of ``u``, ``K``, ``u_ref`` and ``u_max``; default the model's own:
///     generalized torques, or joint torques for an underactuated model (which refuses
///     ``"generalized"``).
/// pid : Pid or (Pid, Pid), optional
///     A PID per joint on the angle error ``x_ref - a``, added to the state feedback; all
///     gains zero at an underactuated model's passive joint (as ``tune_pid`` gives).
/// motors : Motor or (Motor, Motor), optional
///     The armature currents become states; the controller's torque becomes a voltage
///     through the motors' static inverse model, saturated at ``v_max``. An underactuated
///     model's passive joint has none (whatever the pair says there): no rotor, current,
///     voltage or torque.
/// i0 : (2,), optional
///     Initial armature currents, A (only with ``motors``; default zero).
/// controller : Lqr, Schedule, Sum, SwingUp or callable, optional
///     What drives the run, instead of ``K``, ``x_ref``, ``u_ref`` and ``pid`` (giving both
///     is an error). A callable ``f(t, x) -> u`` gets the sample time and the mechanical
///     state ``(4,)`` and returns the input ``(2,)``, under the GIL at every sample (slow).
///     ``u_max``, ``input`` and the motors apply to every controller.
///
/// Returns
/// -------
/// Trajectory
///     The logged run; ``status`` and ``message`` say how it ended.
///
/// Raises
/// ------
/// ControllerError
///     A callable controller raised or returned something other than two finite numbers;
///     raised from that error, with ``.trajectory`` the run up to that sample (its last
///     sample is the state the callable got, its input NaN).
#[pyfunction(name = "simulate")]
#[pyo3(signature = (model, x0, t_end, dt, *, K=None, control_dt=None, u_max=None, angle_limit=None,
                    x_ref=None, u_ref=None, log_every=None, input=None, pid=None, motors=None, i0=None,
                    controller=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn py_simulate(
    py: Python<'_>,
    model: &PyModel,
    x0: &Bound<'_, PyAny>,
    #[pyo3(from_py_with = arg_f64::t_end)] t_end: f64,
    #[pyo3(from_py_with = arg_f64::dt)] dt: f64,
    K: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = arg_opt_f64::control_dt)] control_dt: Option<f64>,
    u_max: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = arg_opt_f64::angle_limit)] angle_limit: Option<f64>,
    x_ref: Option<&Bound<'_, PyAny>>,
    u_ref: Option<&Bound<'_, PyAny>>,
    log_every: Option<&Bound<'_, PyAny>>,
    input: Option<&str>,
    pid: Option<&Bound<'_, PyAny>>,
    motors: Option<&Bound<'_, PyAny>>,
    i0: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyTrajectory> {
    let kind = control_input(&model.inner, input)?;
    let mut cfg_law = None;
    let mut failures = Failures::default();
    if let Some(c) = controller {
        let given = [("K", K), ("x_ref", x_ref), ("u_ref", u_ref), ("pid", pid)];
        if let Some((name, _)) = given.iter().find(|(_, v)| v.is_some()) {
            return Err(to_py_err(Error::invalid(
                name,
                "given",
                "None when controller is given (the controller holds its own)",
            )));
        }
        cfg_law = Some(law_of(c, &mut failures)?);
    }
    let x0 = state(x0, "x0")?;
    let mut cfg = SimConfig::new(t_end, dt);
    cfg.controller = cfg_law;
    cfg.control_dt = control_dt;
    cfg.input = Some(kind);
    cfg.angle_limit = angle_limit;
    // Taken as any object so that 1.5 or 2**70 get the named error, not a TypeError.
    cfg.log_every = match log_every.map(|v| v.extract::<usize>()) {
        None => 1,
        Some(Ok(n)) if n >= 1 => n,
        Some(_) => {
            let shown = log_every.map_or(Ok(String::new()), |v| v.repr().map(|r| r.to_string()))?;
            return Err(to_py_err(Error::invalid(
                "log_every",
                shown,
                "an integer >= 1",
            )));
        }
    };
    if let Some(k) = K {
        cfg.k = Some(gain_of(&model.inner, k)?);
    }
    if let Some(x) = x_ref {
        cfg.x_ref = state(x, "x_ref")?;
    }
    cfg.u_ref = u_ref.map(|u| vec2(u, "u_ref")).transpose()?;
    cfg.u_max = u_max.map(input_limit).transpose()?;
    cfg.pid = pid.map(pid_pair).transpose()?;
    cfg.motors = motors.map(motor_pair).transpose()?;
    cfg.i0 = i0.map(|i| vec2(i, "i0")).transpose()?;
    let m = model.inner;
    let mut poll = SignalPoll::default();
    let result = py.detach(|| simulate_with(&m, &x0, &cfg, &mut || poll.stop()));
    let traj = poll.finish(result)?;
    let n = traj.len();
    let pairs = |v: Vec<f64>| -> PyResult<Option<Py<PyArray2<f64>>>> {
        if v.is_empty() && n > 0 {
            return Ok(None);
        }
        Ok(Some(PyArray1::from_vec(py, v).reshape([n, 2])?.unbind()))
    };
    let t_final = traj.steps as f64 * dt;
    let status = traj.status;
    let failure = failures.take();
    let out = PyTrajectory {
        t: PyArray1::from_vec(py, traj.t).unbind(),
        x: PyArray1::from_vec(py, traj.x).reshape([n, 4])?.unbind(),
        u: PyArray1::from_vec(py, traj.u).reshape([n, 2])?.unbind(),
        status: status.name(),
        message: status.message(),
        steps: traj.steps,
        t_final: match status {
            Status::NonFinite { t } => t,
            _ => t_final,
        },
        x_final: vec_to_py(py, traj.x_final.as_slice()).unbind(),
        input: kind.name(),
        torque: PyArray1::from_vec(py, traj.torque)
            .reshape([n, 2])?
            .unbind(),
        current: pairs(traj.current)?,
        voltage: pairs(traj.voltage)?,
    };
    match failure {
        None => Ok(out),
        Some(cause) => Err(controller_error(py, out, cause)),
    }
}

/// The error of a run whose callable controller failed: raised from `cause`, carrying the
/// run up to the failing sample (said there in its status and message). A Ctrl-C that
/// reached the callable is raised as it is.
fn controller_error(py: Python<'_>, mut traj: PyTrajectory, cause: PyErr) -> PyErr {
    if cause.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
        return cause;
    }
    let t = traj.t_final;
    traj.status = Status::Interrupted { t }.name();
    traj.message = format!("the controller failed at t = {t} s: {cause}");
    let err = ControllerError::new_err(traj.message.clone());
    let value = err.value(py);
    let attached = Py::new(py, traj).and_then(|tr| value.setattr("trajectory", tr));
    if let Err(e) = attached {
        return e;
    }
    err.set_cause(py, Some(cause));
    err
}

/// Generalized torques ``[M1, M2] = [t1 - t2, t2]`` from joint torques ``u = [t1, t2]``.
#[pyfunction]
pub(crate) fn joint_to_generalized<'py>(
    py: Python<'py>,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let u = vec2(u, "u")?;
    let m = InputKind::Joint.to_generalized_checked(u, "u").py()?;
    Ok(vec_to_py(py, m.as_slice()))
}

/// Joint torques ``[t1, t2] = [M1 + M2, M2]`` from generalized torques ``m = [M1, M2]``.
#[pyfunction]
pub(crate) fn generalized_to_joint<'py>(
    py: Python<'py>,
    m: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = vec2(m, "m")?;
    let u = InputKind::Joint.from_generalized_checked(m, "m").py()?;
    Ok(vec_to_py(py, u.as_slice()))
}

/// A state-feedback gain for `model`: `(2, 4)`, or `(1, 4)` (the driven joint's row) for an
/// underactuated model, laid into the joint-torque gain with the passive row zero.
pub(crate) fn gain_of(
    model: &crate::model::Model,
    k: &Bound<'_, PyAny>,
) -> PyResult<Matrix2x4<f64>> {
    let driven = model.actuated().driven();
    let k = matrix(k, "K", Some(driven.len()), Some(4))?;
    let mut full = Matrix2x4::zeros();
    for (r, &j) in driven.iter().enumerate() {
        for c in 0..4 {
            full[(j, c)] = k[(r, c)];
        }
    }
    Ok(full)
}
