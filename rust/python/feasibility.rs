//! `dip.torque_budget`, `dip.holds`, `dip.min_gear_ratio`.

use super::actuators::{motor_pair, PyMotor};
use super::convert::*;
use super::model::PyModel;
use crate::feasibility::{self, HoldTest};
use crate::model::State;
use pyo3::prelude::*;

/// ``(needed, available)``: joint torques ``|t1|, |t2|`` holding the links at rest at
/// ``(a1, a2)``, and the stall torques ``n km v_max / R``, N m.
#[pyfunction]
fn torque_budget<'py>(
    py: Python<'py>,
    model: &PyModel,
    motors: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = arg_f64::a1)] a1: f64,
    #[pyo3(from_py_with = arg_f64::a2)] a2: f64,
) -> PyResult<(F64Array1<'py>, F64Array1<'py>)> {
    let motors = motor_pair(motors)?;
    let b = feasibility::torque_budget(&model.inner, &motors, a1, a2).py()?;
    Ok((
        vec_to_py(py, b.needed.as_slice()),
        vec_to_py(py, b.available.as_slice()),
    ))
}

#[allow(clippy::too_many_arguments)]
fn hold_test(
    x0: Option<&Bound<'_, PyAny>>,
    t_end: f64,
    dt: f64,
    control_dt: f64,
    q: Option<&Bound<'_, PyAny>>,
    r: Option<&Bound<'_, PyAny>>,
    settle_tol: f64,
    angle_limit: f64,
) -> PyResult<HoldTest> {
    let d = HoldTest::default();
    Ok(HoldTest {
        x0: x0.map(|x| state(x, "x0")).transpose()?.unwrap_or(d.x0),
        t_end,
        dt,
        control_dt,
        q: q.map(|v| vector::<4>(v, "q")).transpose()?.unwrap_or(d.q),
        r: r.map(|v| vector::<2>(v, "r")).transpose()?.unwrap_or(d.r),
        settle_tol,
        angle_limit,
    })
}

/// Whether an LQR loop (designed on the links with the motors folded in, weights ``q``,
/// ``r``; default diag(1, 0, 1, 0) and I) through two copies of ``motor`` at gear ratio ``n``
/// brings the arm from ``x0`` (default a1 = 0.1) to ``|x| < settle_tol``:
/// ``(held, x_final, status)``.
#[pyfunction]
#[pyo3(signature = (model, motor, n, x0=None, t_end=10.0, dt=1e-5, control_dt=1e-3, q=None, r=None,
                    settle_tol=1e-3, angle_limit=1.5))]
#[allow(clippy::too_many_arguments)]
fn holds<'py>(
    py: Python<'py>,
    model: &PyModel,
    motor: &PyMotor,
    #[pyo3(from_py_with = arg_f64::n)] n: f64,
    x0: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = arg_f64::t_end)] t_end: f64,
    #[pyo3(from_py_with = arg_f64::dt)] dt: f64,
    #[pyo3(from_py_with = arg_f64::control_dt)] control_dt: f64,
    q: Option<&Bound<'py, PyAny>>,
    r: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = arg_f64::settle_tol)] settle_tol: f64,
    #[pyo3(from_py_with = arg_f64::angle_limit)] angle_limit: f64,
) -> PyResult<(bool, F64Array1<'py>, &'static str)> {
    let test = hold_test(x0, t_end, dt, control_dt, q, r, settle_tol, angle_limit)?;
    let (m, mot) = (model.inner, motor.inner);
    let mut poll = SignalPoll::default();
    let result = py.detach(|| feasibility::holds_with(&m, &mot, n, &test, &mut || poll.stop()));
    let (held, x, status): (bool, State, _) = poll.finish(result)?;
    Ok((held, vec_to_py(py, x.as_slice()), status.name()))
}

/// The smallest gear ratio in ``[n_lo, n_hi]`` with which ``holds`` is true, to a relative
/// ``tol`` (a geometric scan, then bisection); None if none holds.
#[pyfunction]
#[pyo3(signature = (model, motor, n_lo=1.0, n_hi=1000.0, tol=0.01, x0=None, t_end=10.0, dt=1e-5,
                    control_dt=1e-3, q=None, r=None, settle_tol=1e-3, angle_limit=1.5))]
#[allow(clippy::too_many_arguments)]
fn min_gear_ratio(
    py: Python<'_>,
    model: &PyModel,
    motor: &PyMotor,
    #[pyo3(from_py_with = arg_f64::n_lo)] n_lo: f64,
    #[pyo3(from_py_with = arg_f64::n_hi)] n_hi: f64,
    #[pyo3(from_py_with = arg_f64::tol)] tol: f64,
    x0: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = arg_f64::t_end)] t_end: f64,
    #[pyo3(from_py_with = arg_f64::dt)] dt: f64,
    #[pyo3(from_py_with = arg_f64::control_dt)] control_dt: f64,
    q: Option<&Bound<'_, PyAny>>,
    r: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = arg_f64::settle_tol)] settle_tol: f64,
    #[pyo3(from_py_with = arg_f64::angle_limit)] angle_limit: f64,
) -> PyResult<Option<f64>> {
    let test = hold_test(x0, t_end, dt, control_dt, q, r, settle_tol, angle_limit)?;
    let (m, mot) = (model.inner, motor.inner);
    let mut poll = SignalPoll::default();
    let result = py.detach(|| {
        feasibility::min_gear_ratio_with(&m, &mot, &test, n_lo, n_hi, tol, &mut || poll.stop())
    });
    poll.finish(result)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(torque_budget, m)?)?;
    m.add_function(wrap_pyfunction!(holds, m)?)?;
    m.add_function(wrap_pyfunction!(min_gear_ratio, m)?)?;
    Ok(())
}
