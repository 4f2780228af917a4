//! `dip.simulate` and `dip.Trajectory`.

use super::actuators::{motor_pair, pid_pair};
use super::convert::*;
use super::model::PyModel;
use crate::error::Error;
use crate::model::InputKind;
use crate::sim::{simulate_with, SimConfig, Status};
use nalgebra::Matrix2x4;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// A logged run.
#[pyclass(name = "Trajectory", module = "dip", frozen)]
pub struct PyTrajectory {
    /// Sample times, s, shape (n,).
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    /// States, shape (n, 4).
    #[pyo3(get)]
    x: Py<PyArray2<f64>>,
    /// Applied inputs, shape (n, 2), in the convention given by `input`.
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
    /// Physical joint torques [t1, t2] acting on the links, shape (n, 2); with motors `n km i`.
    #[pyo3(get)]
    torque: Py<PyArray2<f64>>,
    /// Armature currents, A, shape (n, 2); None without motors.
    #[pyo3(get)]
    current: Option<Py<PyArray2<f64>>>,
    /// Armature voltages, V, shape (n, 2); None without motors.
    #[pyo3(get)]
    voltage: Option<Py<PyArray2<f64>>>,
}

#[pymethods]
impl PyTrajectory {
    fn __len__(&self) -> usize {
        Python::attach(|py| self.t.bind(py).len())
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory(samples={}, steps={}, t_final={}, status={:?})",
            self.__len__(),
            self.steps,
            self.t_final,
            self.status
        )
    }
}

#[pyfunction(name = "simulate")]
#[pyo3(signature = (model, x0, t_end, dt, K=None, control_dt=None, u_max=None, angle_limit=None,
                    x_ref=None, u_ref=None, log_every=None, input="generalized", pid=None, motors=None, i0=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub(crate) fn py_simulate(
    py: Python<'_>,
    model: &PyModel,
    x0: &Bound<'_, PyAny>,
    t_end: f64,
    dt: f64,
    K: Option<&Bound<'_, PyAny>>,
    control_dt: Option<f64>,
    u_max: Option<&Bound<'_, PyAny>>,
    angle_limit: Option<f64>,
    x_ref: Option<&Bound<'_, PyAny>>,
    u_ref: Option<&Bound<'_, PyAny>>,
    log_every: Option<&Bound<'_, PyAny>>,
    input: &str,
    pid: Option<&Bound<'_, PyAny>>,
    motors: Option<&Bound<'_, PyAny>>,
    i0: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyTrajectory> {
    let kind = input_kind(input)?;
    let x0 = state(x0, "x0")?;
    let mut cfg = SimConfig::new(t_end, dt);
    cfg.control_dt = control_dt;
    cfg.input = kind;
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
        let k = matrix(k, "K", Some(2), Some(4))?;
        cfg.k = Some(Matrix2x4::from_iterator(k.iter().copied()));
    }
    if let Some(x) = x_ref {
        cfg.x_ref = state(x, "x_ref")?;
    }
    cfg.u_ref = u_ref.map(|u| vec2(u, "u_ref")).transpose()?;
    cfg.u_max = u_max.map(input_limit).transpose()?;
    cfg.pid = pid.map(pid_pair).transpose()?;
    cfg.motors = motors.map(motor_pair).transpose()?;
    if let Some(i) = i0 {
        if cfg.motors.is_none() {
            return Err(to_py_err(Error::invalid(
                "i0",
                "given",
                "None without motors (there are no currents)",
            )));
        }
        cfg.i0 = vec2(i, "i0")?;
    }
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
    Ok(PyTrajectory {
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
    })
}

/// Generalized torques `[M1, M2]` from physical joint torques `[t1, t2]`.
#[pyfunction]
pub(crate) fn joint_to_generalized<'py>(
    py: Python<'py>,
    u: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let u = vec2(u, "u")?;
    Ok(vec_to_py(py, InputKind::Joint.to_generalized(u).as_slice()))
}

/// Physical joint torques `[t1, t2]` from generalized torques `[M1, M2]`.
#[pyfunction]
pub(crate) fn generalized_to_joint<'py>(
    py: Python<'py>,
    m: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = vec2(m, "m")?;
    Ok(vec_to_py(
        py,
        InputKind::Joint.from_generalized(m).as_slice(),
    ))
}
