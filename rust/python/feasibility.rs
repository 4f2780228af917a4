//! `dip.torque_budget`, `dip.holds`, `dip.min_gear_ratio`, and `_min_holding_map`: the sizing
//! search of `dip.min_gear_ratio_map` and `dip.min_supply_map` over a range of mass points.

use super::actuators::motor_pair;
use super::convert::*;
use super::model::PyModel;
use super::sweep::{watched, write_columns, Column};
use crate::batch_spec::{broadcast_shapes, shape_text};
use crate::error::Error;
use crate::feasibility::{self, HoldTest};
use crate::model::{Model, State};
use crate::sizing::{self, Quantity, Search};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// ``(needed, available)``: joint torques ``|t1|, |t2|`` holding the links at rest at
/// ``(a1, a2)``, and the stall torques ``n km v_max / R``, N m (0 at an underactuated
/// model's passive joint, which has no motor).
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
/// ``r``; default diag(1, 0, 1, 0) and I) through ``motors`` (one for both joints, or a pair)
/// at gear ratio ``n`` brings the arm from ``x0`` (default a1 = 0.1) to ``|x| < settle_tol``:
/// ``(held, x_final, status)``. An underactuated model's passive joint has no motor: the
/// LQR drives the other, ``r`` of the passive joint is not read.
#[pyfunction]
#[pyo3(signature = (model, motors, n, *, x0=None, t_end=10.0, dt=1e-5, control_dt=1e-3, q=None,
                    r=None, settle_tol=1e-3, angle_limit=1.5))]
#[allow(clippy::too_many_arguments)]
fn holds<'py>(
    py: Python<'py>,
    model: &PyModel,
    motors: &Bound<'py, PyAny>,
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
    let motors = motor_pair(motors)?;
    let test = hold_test(x0, t_end, dt, control_dt, q, r, settle_tol, angle_limit)?;
    let m = model.inner;
    let mut poll = SignalPoll::default();
    let result = py.detach(|| feasibility::holds_with(&m, &motors, n, &test, &mut || poll.stop()));
    let (held, x, status): (bool, State, _) = poll.finish(result)?;
    Ok((held, vec_to_py(py, x.as_slice()), status.name()))
}

/// The smallest gear ratio ``n`` in ``[n_lo, n_hi]`` with which ``holds`` is true, to a relative
/// ``tol`` (a geometric scan, then bisection); None if none holds.
#[pyfunction]
#[pyo3(signature = (model, motors, *, n_lo=1.0, n_hi=1000.0, tol=0.01, x0=None, t_end=10.0,
                    dt=1e-5, control_dt=1e-3, q=None, r=None, settle_tol=1e-3, angle_limit=1.5))]
#[allow(clippy::too_many_arguments)]
fn min_gear_ratio(
    py: Python<'_>,
    model: &PyModel,
    motors: &Bound<'_, PyAny>,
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
    let motors = motor_pair(motors)?;
    let test = hold_test(x0, t_end, dt, control_dt, q, r, settle_tol, angle_limit)?;
    let m = model.inner;
    let mut poll = SignalPoll::default();
    let result = py.detach(|| {
        sizing::min_gear_ratio_with(&m, &motors, &test, n_lo, n_hi, tol, &mut || poll.stop())
    });
    poll.finish(result)
}

/// The hold test of a map: `test` holds `x0`, `t_end`, `dt`, `control_dt`, `q`, `r`,
/// `settle_tol` and `angle_limit` (the keyword arguments of ``holds``; missing keys take
/// their defaults there).
fn hold_test_of(test: &Bound<'_, PyDict>) -> PyResult<HoldTest> {
    let d = HoldTest::default();
    let item = |key: &str| test.get_item(key).map(|v| v.filter(|v| !v.is_none()));
    let number = |key: &str, default: f64| -> PyResult<f64> {
        item(key)?.map_or(Ok(default), |v| real(&v, key))
    };
    let (x0, q, r) = (item("x0")?, item("q")?, item("r")?);
    hold_test(
        x0.as_ref(),
        number("t_end", d.t_end)?,
        number("dt", d.dt)?,
        number("control_dt", d.control_dt)?,
        q.as_ref(),
        r.as_ref(),
        number("settle_tol", d.settle_tol)?,
        number("angle_limit", d.angle_limit)?,
    )
}

/// The quantity a map varies, by the name of the motors' parameter.
fn quantity(name: &str) -> PyResult<Quantity> {
    match name {
        "n" => Ok(Quantity::GearRatio),
        "v_max" => Ok(Quantity::Supply),
        other => Err(to_py_err(Error::invalid(
            "quantity",
            format!("{other:?}"),
            "\"n\" (the gear ratio) or \"v_max\" (the supply limit)",
        ))),
    }
}

/// The C-order multi-index of flat position `i` in `shape`.
fn unravel(mut i: usize, shape: &[usize]) -> Vec<usize> {
    let mut index = vec![0; shape.len()];
    for d in (0..shape.len()).rev() {
        index[d] = i % shape[d];
        i /= shape[d];
    }
    index
}

/// The flat position, in an argument of shape `own`, of the element that broadcasts to
/// `index` of the (longer or equal) broadcast shape.
fn broadcast_offset(own: &[usize], index: &[usize]) -> usize {
    let pad = index.len() - own.len();
    own.iter()
        .zip(&index[pad..])
        .fold(0, |at, (&n, &i)| at * n + if n == 1 { 0 } else { i })
}

/// `name[i, j]` for the element of an argument of shape `own` used at `index`.
fn element(name: &str, own: &[usize], index: &[usize]) -> String {
    if own.is_empty() {
        return name.to_owned();
    }
    let at = unravel(broadcast_offset(own, index), own);
    let text = shape_text(&at);
    format!(
        "{name}[{}]",
        text.trim_start_matches('(').trim_end_matches([')', ','])
    )
}

/// The sizing search of ``quantity`` (``"n"``: the gear ratio, ``"v_max"``: the supply
/// limit) over ``[lo, hi]`` for points ``start..stop`` (flat, C order) of the uniform rods of
/// masses ``m1``, ``m2`` (broadcast; ``m2`` None: ``m1``) and lengths ``l1``, ``l2``, through
/// ``motors``, with the hold test ``test`` (a dict of the keyword arguments of ``holds``), the
/// points in parallel on ``threads`` threads with the GIL released. Returns
/// ``{"shape", "lower", "upper", "done"}`` (the broadcast shape of the masses, then
/// ``stop - start`` entries each; NaN for None; no ``shape`` with ``out``).
/// ``progress(points_done)`` is called as points finish (returning False stops); with
/// ``out`` it writes ``lower``, ``upper`` and ``done`` into those arrays in place. Ctrl-C
/// stops the searches still going, writes the finished ones and raises KeyboardInterrupt.
#[pyfunction(name = "_min_holding_map")]
#[pyo3(signature = (quantity, m1, m2, *, l1, l2, motors, lo, hi, tol, test, start=0, stop=None,
                    threads=None, progress=None, out=None))]
#[allow(clippy::too_many_arguments)]
fn min_holding_map<'py>(
    py: Python<'py>,
    quantity: &str,
    m1: &Bound<'py, PyAny>,
    m2: Option<&Bound<'py, PyAny>>,
    #[pyo3(from_py_with = arg_f64::l1)] l1: f64,
    #[pyo3(from_py_with = arg_f64::l2)] l2: f64,
    motors: &Bound<'py, PyAny>,
    lo: &Bound<'py, PyAny>,
    hi: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = arg_f64::tol)] tol: f64,
    test: &Bound<'py, PyDict>,
    #[pyo3(from_py_with = arg_count::start)] start: usize,
    #[pyo3(from_py_with = arg_opt_count::stop)] stop: Option<usize>,
    #[pyo3(from_py_with = arg_opt_count::threads)] threads: Option<usize>,
    progress: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let quantity = self::quantity(quantity)?;
    let (lo_name, hi_name) = quantity.bound_names();
    let search = Search {
        quantity,
        lo: real(lo, lo_name)?,
        hi: real(hi, hi_name)?,
        tol,
    };
    let motors = motor_pair(motors)?;
    let test = hold_test_of(test)?;
    let (s1, v1) = float_array(m1, "m1")?;
    let (s2, v2, name2) = match m2 {
        Some(m2) => {
            let (s, v) = float_array(m2, "m2")?;
            (s, v, "m2")
        }
        None => (s1.clone(), v1.clone(), "m1"),
    };
    let shape = broadcast_shapes(&[("m1", &s1), (name2, &s2)]).py()?;
    let points: usize = shape.iter().product();
    let stop = stop.unwrap_or(points);
    if start > stop || stop > points {
        return Err(to_py_err(Error::invalid(
            "start, stop",
            format!("({start}, {stop})"),
            &format!("0 <= start <= stop <= {points} (the number of mass points)"),
        )));
    }
    // Every point's links are built before any search starts: a bad mass is named by its
    // element, as the caller passed it.
    let models = (start..stop)
        .map(|i| {
            let index = unravel(i, &shape);
            let (a, b) = (
                v1[broadcast_offset(&s1, &index)],
                v2[broadcast_offset(&s2, &index)],
            );
            Model::uniform_rods(a, b, l1, l2).map_err(|e| {
                e.renamed("m1", || element("m1", &s1, &index))
                    .renamed("m2", || element(name2, &s2, &index))
            })
        })
        .collect::<crate::Result<Vec<_>>>()
        .py()?;
    let (halt, finished) = (AtomicBool::new(false), AtomicUsize::new(0));
    let mut reported = 0;
    let tick = || {
        let Some(cb) = progress else { return Ok(()) };
        let now = finished.load(Ordering::Relaxed);
        if now != reported {
            reported = now;
            if cb.call1((now,))?.is(pyo3::types::PyBool::new(py, false)) {
                halt.store(true, Ordering::Relaxed);
            }
        }
        Ok(())
    };
    let work =
        || sizing::min_holding_map(&models, &motors, &test, &search, threads, &halt, &finished);
    let (result, interrupt) = watched(py, &halt, work, tick)?;
    let brackets = result.map_err(|e| {
        let Some(point) = e.point else {
            return to_py_err(e.error);
        };
        let index = unravel(start + point, &shape);
        let typed = to_py_err(e.error.clone());
        let (a, b) = (
            v1[broadcast_offset(&s1, &index)],
            v2[broadcast_offset(&s2, &index)],
        );
        let masses = match m2 {
            Some(_) => format!("m1 = {a}, m2 = {b}"),
            None => format!("m1 = m2 = {a}"),
        };
        let at = format!("mass point {} ({masses})", shape_text(&index));
        PyErr::from_type(typed.get_type(py), format!("{at}: {}", e.error))
    })?;
    let n = brackets.len();
    let column = |f: fn(&sizing::Bracket) -> Option<f64>| {
        brackets
            .iter()
            .map(|b| b.as_ref().and_then(f).unwrap_or(f64::NAN))
            .collect::<Vec<f64>>()
    };
    let cols = vec![
        Column::F64("lower", Vec::new(), column(|b| b.lower)),
        Column::F64("upper", Vec::new(), column(|b| b.upper)),
        Column::Bool("done", brackets.iter().map(|b| b.is_some()).collect()),
    ];
    let d = write_columns(py, n, cols, out)?;
    if out.is_none() {
        d.set_item("shape", pyo3::types::PyTuple::new(py, &shape)?)?;
    }
    match interrupt {
        Some(e) => Err(e),
        None => Ok(d),
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(torque_budget, m)?)?;
    m.add_function(wrap_pyfunction!(holds, m)?)?;
    m.add_function(wrap_pyfunction!(min_gear_ratio, m)?)?;
    m.add_function(wrap_pyfunction!(min_holding_map, m)?)?;
    Ok(())
}
