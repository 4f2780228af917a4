//! `dip.batch_spec` and `dip.run_batch`: the batch runner under `dip.simulate_batch`.
//!
//! A batch is described by a plain dict (numpy arrays, numbers, strings: picklable, so a
//! chunk of it can run in another process or on another machine). `batch_spec` builds that
//! dict from Python objects, checks it (broadcasting, value ranges) and adds the batch shape;
//! `run_batch` runs a range of its runs with the GIL released, on a rayon pool, and writes
//! the per-run summaries into arrays (fresh ones, or the caller's `out`, in place).
//!
//! Ctrl-C: while the runs go, this thread wakes every 20 ms to check for signals. On one it
//! stops the runs still going, writes every finished run (with `done` set) and then raises
//! what the signal handler raised (KeyboardInterrupt), so with `out` nothing finished is lost.

use super::actuators::{motor_pair, pid_pair};
use super::controllers::{law_of, Failures};
use super::convert::*;
use super::model::PyModel;
use crate::batch_spec::{shape_text, BatchSpec, Links, Simd, Swept};
use crate::error::Error;
use crate::lockstep::Isa;
use crate::model::{Actuation, InputKind, Model, State, Vec2};
use crate::motor::{Motor, Mounting};
use crate::pid::Pid;
use crate::sim::SimConfig;
use crate::summary::Outcome;
use crate::sweep::{Batch, RunError};
use nalgebra::Matrix2x4;
use numpy::{
    Element, IxDyn, PyArray1, PyArrayDyn, PyArrayMethods, PyReadwriteArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// Registers the sweep's Python functions.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(batch_spec, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simd_isa, m)?)?;
    m.add_function(wrap_pyfunction!(design_lqr, m)?)?;
    m.add_function(wrap_pyfunction!(as_float_array, m)?)?;
    m.add_function(wrap_pyfunction!(as_real, m)?)?;
    m.add(
        "DEFAULT_Q",
        PyTuple::new(m.py(), crate::batch_spec::DEFAULT_Q)?,
    )?;
    m.add(
        "DEFAULT_R",
        PyTuple::new(m.py(), crate::batch_spec::DEFAULT_R)?,
    )?;
    m.add(
        "STATUS_NAMES",
        PyTuple::new(m.py(), crate::sim::STATUS_NAMES)?,
    )?;
    let layout = COLUMNS
        .iter()
        .map(|c| column_entry(m.py(), c))
        .collect::<PyResult<Vec<_>>>()?;
    m.add("RESULT_COLUMNS", PyTuple::new(m.py(), layout)?)?;
    Ok(())
}

// The bindings' array conversion (a fresh C-ordered copy), for the Python-side functions.
/// ``numpy.asarray(obj, dtype=float64)``, every failure an error naming ``name``.
#[pyfunction(name = "_as_float_array")]
fn as_float_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (shape, v) = float_array(obj, name)?;
    PyArray1::from_vec(py, v).reshape(shape)
}

// The bindings' conversion of number arguments, for the Python-side functions.
/// A real number as a float, every failure an error naming ``name``.
#[pyfunction(name = "_as_real")]
fn as_real(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<f64> {
    real(obj, name)
}

// What dip.sweep.tuned_pid designs on (upright, generalized torques, the batch's default
// weights), so that its errors name q and r as the caller passed them.
/// The batch's LQR gain ``lqr(A, B, diag(q), diag(r))`` of ``model.linearize()``, errors
/// naming ``q`` and ``r``.
#[pyfunction(name = "_design_lqr")]
#[pyo3(signature = (model, q=None, r=None))]
fn design_lqr<'py>(
    py: Python<'py>,
    model: &PyModel,
    q: Option<&Bound<'py, PyAny>>,
    r: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let q = q.map(|v| vector::<4>(v, "q")).transpose()?;
    let r = r.map(|v| vector::<2>(v, "r")).transpose()?;
    let k = crate::sweep::design_lqr(
        &model.inner,
        None,
        &State::zeros(),
        None,
        q.unwrap_or(crate::batch_spec::DEFAULT_Q),
        r.unwrap_or(crate::batch_spec::DEFAULT_R),
    )
    .py()?;
    // One row per driven joint, as dip.lqr gives on model.linearize().
    let driven = model.inner.actuated().driven();
    let rows: Vec<f64> = driven
        .iter()
        .flat_map(|&i| (0..4).map(move |j| k[(i, j)]))
        .collect();
    PyArray1::from_vec(py, rows).reshape([driven.len(), 4])
}

/// Version of the spec dict's layout.
const SPEC_VERSION: i64 = 1;

/// The arguments a spec takes.
const ARGS: &[&str] = &[
    "model",
    "x0",
    "t_end",
    "dt",
    "K",
    "control_dt",
    "u_max",
    "angle_limit",
    "x_ref",
    "u_ref",
    "log_every",
    "input",
    "pid",
    "motors",
    "i0",
    "q",
    "r",
    "m1",
    "m2",
    "l1",
    "l2",
    "n",
    "v_max",
    "settle_tol",
    "simd",
    "controller",
    // Each model's driven joints, when some run's model is underactuated (the model
    // parameters alone do not say it).
    "actuated",
];

/// What `batch_spec` adds.
const DERIVED: &[&str] = &["version", "shape", "runs", "n_steps", "samples"];

/// How often the calling thread looks for Ctrl-C while the runs go.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// The widest vector instruction set of this CPU, which ``simulate_batch(simd="auto")``
/// uses: ``"avx512"``, ``"avx2"`` or ``"sse2"``.
#[pyfunction]
fn simd_isa() -> &'static str {
    Isa::detect().name()
}

/// The value of `key`, `None` when missing or None.
fn get<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    Ok(d.get_item(key)?.filter(|v| !v.is_none()))
}

fn get_f64(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<f64>> {
    get(d, key)?
        .map(|v| {
            v.extract::<f64>()
                .map_err(|_| to_py_err(Error::invalid(key, shown_number(&v), REAL_RANGE)))
        })
        .transpose()
}

/// A swept float argument: its batch shape (the leading axes) and its values, `core` being
/// the trailing axes every value has.
fn swept_raw(obj: &Bound<'_, PyAny>, name: &str, core: &[usize]) -> PyResult<Swept<Vec<f64>>> {
    let (shape, v) = float_array(obj, name)?;
    let nb = shape.len().checked_sub(core.len());
    let ok = nb.is_some_and(|nb| shape[nb..] == *core);
    if !ok {
        let want = if core.is_empty() {
            "a scalar or an array of any shape".to_owned()
        } else {
            format!(
                "(..., {})",
                core.iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        return Err(to_py_err(Error::shape(name, want, shape_text(&shape))));
    }
    let nb = nb.expect("checked");
    let size: usize = core.iter().product();
    let values = if size == 0 {
        Vec::new()
    } else {
        v.chunks(size).map(|c| c.to_vec()).collect()
    };
    Swept::new(name, shape[..nb].to_vec(), values).py()
}

fn swept_map<T>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    core: &[usize],
    f: impl Fn(&[f64]) -> T,
) -> PyResult<Swept<T>> {
    let raw = swept_raw(obj, name, core)?;
    Ok(Swept {
        name: raw.name,
        shape: raw.shape,
        values: raw.values.iter().map(|v| f(v)).collect(),
    })
}

fn swept_scalar(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Swept<f64>> {
    swept_map(obj, name, &[], |v| v[0])
}

/// A model, a (nested) sequence of models, or model parameters `(..., 11)`.
fn swept_models(obj: &Bound<'_, PyAny>) -> PyResult<Swept<Model>> {
    if let Ok(m) = obj.cast::<PyModel>() {
        return Ok(Swept::scalar("model", m.get().inner));
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    // numpy refuses a ragged nesting (`[[m, [m]]]`) with a plain ValueError.
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        let shown = e.value(py).to_string();
        to_py_err(Error::shape(
            "model",
            "a dip.Model, a rectangular (nested) sequence of them, or parameters (..., 11)",
            format!("ragged ({shown})"),
        ))
    })?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if matches!(kind.as_str(), "f" | "i" | "u") {
        let raw = swept_raw(obj, "model", &[Model::PARAMS])?;
        let values = raw
            .values
            .iter()
            .map(|p| {
                let p: [f64; Model::PARAMS] = p.as_slice().try_into().expect("PARAMS values");
                crate::model::Model::from_params(&p)
            })
            .collect::<crate::Result<Vec<_>>>()
            .py()?;
        return Swept::new("model", raw.shape, values).py();
    }
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let flat = arr.call_method1("reshape", (-1,))?;
    let mut values = Vec::new();
    for (i, item) in flat.try_iter()?.enumerate() {
        let item = item?;
        match item.cast::<PyModel>() {
            Ok(m) => values.push(m.get().inner),
            Err(_) => {
                let shown = item.repr().map(|r| r.to_string()).unwrap_or_default();
                return Err(to_py_err(Error::invalid(
                    &format!("model (element {i})"),
                    shown,
                    "a dip.Model, an array of them, or model parameters of shape (..., 11)",
                )));
            }
        }
    }
    Swept::new("model", shape, values).py()
}

/// A dip.Motor, a pair, or their parameters `(2, 9)`: `[L, R, km, kb, J, B, n, v_max, s]`
/// (`s`: the mounting's sign, +1 same, -1 opposite).
fn motors_of(obj: &Bound<'_, PyAny>) -> PyResult<[Motor; 2]> {
    if let Ok(m) = motor_pair(obj) {
        return Ok(m);
    }
    let (shape, v) = float_array(obj, "motors").map_err(|_| motor_pair(obj).unwrap_err())?;
    if shape != [2, 9] || v.iter().skip(8).step_by(9).any(|s| s.abs() != 1.0) {
        return Err(motor_pair(obj).unwrap_err());
    }
    let one = |p: &[f64]| {
        let mounting = if p[8] < 0.0 {
            Mounting::Opposite
        } else {
            Mounting::Same
        };
        Motor::new(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7])
            .map(|m| m.with_mounting(mounting))
    };
    Ok([one(&v[..9]).py()?, one(&v[9..]).py()?])
}

/// A dip.Pid, a pair, or their parameters `(2, 6)`: `[kp, ki, kd, tf, out_max, tt]` (tt NaN:
/// anti-windup off).
fn pids_of(obj: &Bound<'_, PyAny>) -> PyResult<[Pid; 2]> {
    if let Ok(p) = pid_pair(obj) {
        return Ok(p);
    }
    let (shape, v) = float_array(obj, "pid").map_err(|_| pid_pair(obj).unwrap_err())?;
    if shape != [2, 6] {
        return Err(pid_pair(obj).unwrap_err());
    }
    let one = |p: &[f64]| -> crate::Result<Pid> {
        let pid = Pid {
            kp: p[0],
            ki: p[1],
            kd: p[2],
            tf: p[3],
            out_max: p[4],
            tt: if p[5].is_nan() { None } else { Some(p[5]) },
        };
        pid.validate()?;
        Ok(pid)
    };
    Ok([one(&v[..6]).py()?, one(&v[6..]).py()?])
}

/// The batch a spec dict (or `batch_spec`'s keyword arguments) describes.
fn parse_spec(d: &Bound<'_, PyDict>, derived_ok: bool) -> PyResult<BatchSpec> {
    for key in d.keys() {
        let k: String = key.extract()?;
        let known = ARGS.contains(&k.as_str()) || (derived_ok && DERIVED.contains(&k.as_str()));
        if !known {
            return Err(PyTypeError::new_err(format!(
                "unexpected batch argument {k:?}; expected one of {}",
                ARGS.join(", ")
            )));
        }
    }
    if derived_ok {
        if let Some(v) = get(d, "version")? {
            let v: i64 = v.extract()?;
            if v != SPEC_VERSION {
                return Err(to_py_err(Error::invalid(
                    "version",
                    v,
                    &format!("{SPEC_VERSION} (a spec from another version of dip)"),
                )));
            }
        }
    }
    let t_end = get_f64(d, "t_end")?
        .ok_or_else(|| PyTypeError::new_err("missing batch argument 't_end'"))?;
    let dt =
        get_f64(d, "dt")?.ok_or_else(|| PyTypeError::new_err("missing batch argument 'dt'"))?;
    // x0 has no default: an explicit None is a value of the wrong shape (as numpy sees it,
    // a 0-d array), not a missing argument, so it gets the ShapeError naming x0.
    let x0 = d
        .get_item("x0")?
        .ok_or_else(|| PyTypeError::new_err("missing batch argument 'x0'"))?;

    let mut base = SimConfig::new(t_end, dt);
    // None: each run's model's own inputs, resolved where the run is checked.
    base.input = match get(d, "input")? {
        None => None,
        Some(v) => Some(input_kind(&v.extract::<String>()?)?),
    };
    base.angle_limit = get_f64(d, "angle_limit")?;
    if let Some(x) = get(d, "x_ref")? {
        base.x_ref = state(&x, "x_ref")?;
    }
    base.u_ref = get(d, "u_ref")?.map(|u| vec2(&u, "u_ref")).transpose()?;
    base.u_max = get(d, "u_max")?.map(|obj| input_limit(&obj)).transpose()?;
    base.pid = get(d, "pid")?.map(|p| pids_of(&p)).transpose()?;
    base.motors = get(d, "motors")?.map(|m| motors_of(&m)).transpose()?;
    base.i0 = get(d, "i0")?.map(|i| vec2(&i, "i0")).transpose()?;
    if let Some(c) = get(d, "controller")? {
        // A canonical spec writes x_ref (zero) whatever was given; the core refuses a
        // nonzero one beside a controller.
        let given = if derived_ok {
            &[][..]
        } else {
            &["K", "x_ref", "u_ref", "pid"][..]
        };
        for &name in given {
            if get(d, name)?.is_some() {
                return Err(to_py_err(Error::invalid(
                    name,
                    "given",
                    "None when controller is given (the controller holds its own)",
                )));
            }
        }
        base.controller = Some(law_of(&c, &mut Failures::default())?);
    }

    let rods: Vec<(&str, Option<Bound<'_, PyAny>>)> = ["m1", "m2", "l1", "l2"]
        .into_iter()
        .map(|k| get(d, k).map(|v| (k, v)))
        .collect::<PyResult<_>>()?;
    let model = get(d, "model")?;
    let links = if rods.iter().any(|(_, v)| v.is_some()) {
        if model.is_some() {
            return Err(to_py_err(Error::invalid(
                "model",
                "given",
                "None when m1, m2, l1 or l2 is given (those build uniform rods)",
            )));
        }
        let defaults = [0.5, 0.5, 1.0, 1.0];
        let mut s: Vec<Swept<f64>> = Vec::new();
        for ((name, v), default) in rods.into_iter().zip(defaults) {
            s.push(match v {
                Some(v) => swept_scalar(&v, name)?,
                None => Swept::scalar(name, default),
            });
        }
        let [m1, m2, l1, l2]: [Swept<f64>; 4] = s.try_into().expect("four");
        Links::UniformRods { m1, m2, l1, l2 }
    } else {
        match model {
            None => Links::Models(Swept::scalar(
                "model",
                Model::uniform_rods(0.5, 0.5, 1.0, 1.0).py()?,
            )),
            Some(m) => {
                let mut models = swept_models(&m)?;
                if let Some(a) = get(d, "actuated")? {
                    let codes = swept_scalar(&a, "actuated")?;
                    if codes.shape != models.shape {
                        return Err(to_py_err(Error::invalid(
                            "actuated",
                            shape_text(&codes.shape),
                            &format!("the shape of model, {}", shape_text(&models.shape)),
                        )));
                    }
                    for (m, &c) in models.values.iter_mut().zip(&codes.values) {
                        *m = m.with_actuation(actuation_of_code(c)?);
                    }
                }
                Links::Models(models)
            }
        }
    };

    let mut spec = BatchSpec::new(Model::paper(), State::zeros(), base);
    spec.links = links;
    spec.x0 = swept_map(&x0, "x0", &[4], State::from_column_slice)?;
    spec.k = get(d, "K")?
        .map(|k| swept_map(&k, "K", &[2, 4], Matrix2x4::from_row_slice))
        .transpose()?;
    if let Some(q) = get(d, "q")? {
        spec.q = swept_map(&q, "q", &[4], |v| [v[0], v[1], v[2], v[3]])?;
    }
    if let Some(r) = get(d, "r")? {
        spec.r = swept_map(&r, "r", &[2], |v| [v[0], v[1]])?;
    }
    spec.control_dt = get(d, "control_dt")?
        .map(|c| swept_scalar(&c, "control_dt"))
        .transpose()?;
    spec.n = get(d, "n")?.map(|g| swept_scalar(&g, "n")).transpose()?;
    spec.v_max = get(d, "v_max")?
        .map(|v| swept_scalar(&v, "v_max"))
        .transpose()?;
    if let Some(t) = get_f64(d, "settle_tol")? {
        spec.settle_tol = t;
    }
    if let Some(v) = get(d, "simd")? {
        let name: String = v.extract().map_err(|_| {
            to_py_err(Error::invalid(
                "simd",
                v.repr().map_or_else(|_| "?".to_owned(), |r| r.to_string()),
                "\"auto\", \"off\", \"sse2\", \"avx2\" or \"avx512\"",
            ))
        })?;
        spec.simd = Simd::parse(&name).map_err(to_py_err)?;
    }
    spec.log_every = match get(d, "log_every")? {
        None => None,
        Some(v) => match v.extract::<usize>() {
            Ok(n) if n >= 1 => Some(n),
            _ => {
                let shown = v.repr().map(|r| r.to_string())?;
                return Err(to_py_err(Error::invalid(
                    "log_every",
                    shown,
                    "an integer >= 1 (or None: no trajectories)",
                )));
            }
        },
    };
    Ok(spec)
}

/// A float array of batch shape `shape` with trailing `core` axes.
fn array_of<'py>(
    py: Python<'py>,
    shape: &[usize],
    core: &[usize],
    values: impl IntoIterator<Item = f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut full = shape.to_vec();
    full.extend_from_slice(core);
    let data: Vec<f64> = values.into_iter().collect();
    Ok(PyArray1::from_vec(py, data).reshape(full)?.into_any())
}

fn put_swept<'py, T>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    s: &Swept<T>,
    core: &[usize],
    flat: impl Fn(&T) -> Vec<f64>,
) -> PyResult<()> {
    let values = s.values.iter().flat_map(flat);
    d.set_item(s.name.as_str(), array_of(py, &s.shape, core, values)?)
}

/// The canonical spec dict: arrays and numbers only.
fn spec_dict<'py>(py: Python<'py>, batch: &Batch) -> PyResult<Bound<'py, PyDict>> {
    let spec = batch.spec();
    let base = &spec.base;
    let d = PyDict::new(py);
    d.set_item("version", SPEC_VERSION)?;
    d.set_item("shape", PyTuple::new(py, batch.shape())?)?;
    d.set_item("runs", batch.len())?;
    d.set_item("n_steps", batch.n_steps())?;
    d.set_item("samples", batch.samples())?;
    d.set_item("t_end", base.t_end)?;
    d.set_item("dt", base.dt)?;
    d.set_item("input", base.input.map(InputKind::name))?;
    d.set_item("angle_limit", base.angle_limit)?;
    d.set_item("x_ref", vec_to_py(py, base.x_ref.as_slice()))?;
    let opt2 = |v: Option<Vec2>| v.map(|v| vec_to_py(py, v.as_slice()));
    d.set_item("u_ref", opt2(base.u_ref))?;
    d.set_item("u_max", opt2(base.u_max))?;
    d.set_item("i0", opt2(base.i0))?;
    match &base.pid {
        None => d.set_item("pid", py.None())?,
        Some(p) => {
            let row = |p: &Pid| [p.kp, p.ki, p.kd, p.tf, p.out_max, p.tt.unwrap_or(f64::NAN)];
            let v = row(&p[0]).into_iter().chain(row(&p[1]));
            d.set_item("pid", array_of(py, &[2], &[6], v)?)?
        }
    }
    match &base.motors {
        None => d.set_item("motors", py.None())?,
        Some(m) => {
            let row = |m: &Motor| {
                let s = m.mounting.sign();
                [m.l, m.r, m.km, m.kb, m.j, m.b, m.n, m.v_max, s]
            };
            let v = row(&m[0]).into_iter().chain(row(&m[1]));
            d.set_item("motors", array_of(py, &[2], &[9], v)?)?
        }
    }
    match &spec.links {
        Links::Models(m) => {
            put_swept(py, &d, m, &[Model::PARAMS], |m| m.params().to_vec())?;
            // Only when some run needs it: the spec of a fully actuated batch is unchanged.
            if m.values.iter().any(|m| m.actuated() != Actuation::Both) {
                let codes = Swept {
                    name: "actuated".to_owned(),
                    shape: m.shape.clone(),
                    values: m
                        .values
                        .iter()
                        .map(|m| actuation_code(m.actuated()))
                        .collect(),
                };
                put_swept(py, &d, &codes, &[], |c| vec![*c])?;
            }
        }
        Links::UniformRods { m1, m2, l1, l2 } => {
            for s in [m1, m2, l1, l2] {
                put_swept(py, &d, s, &[], |v| vec![*v])?;
            }
        }
    }
    put_swept(py, &d, &spec.x0, &[4], |x| x.as_slice().to_vec())?;
    if let Some(k) = &spec.k {
        put_swept(py, &d, k, &[2, 4], |k| k.transpose().as_slice().to_vec())?;
    }
    put_swept(py, &d, &spec.q, &[4], |q| q.to_vec())?;
    put_swept(py, &d, &spec.r, &[2], |r| r.to_vec())?;
    for s in [&spec.control_dt, &spec.n, &spec.v_max]
        .into_iter()
        .flatten()
    {
        put_swept(py, &d, s, &[], |v| vec![*v])?;
    }
    d.set_item("settle_tol", spec.settle_tol)?;
    d.set_item("log_every", spec.log_every)?;
    d.set_item(
        "simd",
        match spec.simd {
            Simd::Auto => "auto",
            Simd::Off => "off",
            Simd::Isa(isa) => isa.name(),
        },
    )?;
    Ok(d)
}

/// The description of a batch as a plain, picklable dict (numpy arrays, numbers, strings),
/// checked: the arguments of ``dip.simulate_batch`` without its sweep controls (``model``,
/// ``x0``, ``t_end``, ``dt``, ``K``, ``control_dt``, ``u_max``, ``angle_limit``, ``x_ref``,
/// ``u_ref``, ``log_every``, ``input``, ``pid``, ``motors``, ``i0``, ``q``, ``r``, ``m1``,
/// ``m2``, ``l1``, ``l2``, ``n``, ``v_max``, ``settle_tol``, ``simd``), plus ``shape``
/// (the broadcast batch shape), ``runs``, ``n_steps`` and ``samples`` (the most a run
/// logs). Batch shapes that do not broadcast raise ShapeError naming both arguments.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn batch_spec<'py>(
    py: Python<'py>,
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let empty = PyDict::new(py);
    let d = kwargs.unwrap_or(&empty);
    let batch = Batch::new(parse_spec(d, false)?).py()?;
    let out = spec_dict(py, &batch)?;
    // The controller object itself (picklable as the dip objects are): the core's law
    // holds no Python.
    if let Some(c) = get(d, "controller")? {
        out.set_item("controller", c)?;
    }
    Ok(out)
}

fn run_error(py: Python<'_>, e: RunError) -> PyErr {
    let typed = to_py_err(e.error.clone());
    PyErr::from_type(typed.get_type(py), e.to_string())
}

/// Runs `range` on a worker thread while this one, GIL released, wakes every 20 ms to check
/// for signals. Returns the outcomes (None: not finished) and the signal's error, if any.
fn run_watched(
    py: Python<'_>,
    batch: &Batch,
    range: Range<usize>,
    threads: Option<usize>,
) -> PyResult<(Vec<Option<Outcome>>, Option<PyErr>)> {
    let stop = AtomicBool::new(false);
    let (r, interrupt) = watched(
        py,
        &stop,
        || batch.run_range(range, threads, &stop),
        || Ok(()),
    )?;
    match r {
        Ok(outcomes) => Ok((outcomes, interrupt)),
        Err(e) => Err(run_error(py, e)),
    }
}

/// Runs `work` on a worker thread while this one, GIL released, wakes every 20 ms to check
/// for signals and to call `tick` (a progress report). A signal, or an error from `tick`,
/// sets `stop` (which `work` must poll) and is returned beside `work`'s result once the work
/// has stopped; a panic in `work` is a `RuntimeError`.
pub(crate) fn watched<T: Send>(
    py: Python<'_>,
    stop: &AtomicBool,
    work: impl FnOnce() -> T + Send,
    mut tick: impl FnMut() -> PyResult<()>,
) -> PyResult<(T, Option<PyErr>)> {
    let mut interrupt: Option<PyErr> = None;
    let joined = std::thread::scope(|s| {
        let (tx, mut rx) = mpsc::channel::<()>();
        let worker = s.spawn(move || {
            let r = work();
            let _ = tx.send(());
            r
        });
        loop {
            let (back, got) = py.detach(move || {
                let got = rx.recv_timeout(SIGNAL_POLL);
                (rx, got)
            });
            rx = back;
            if !matches!(got, Err(mpsc::RecvTimeoutError::Timeout)) {
                break;
            }
            if interrupt.is_none() {
                if let Err(e) = py.check_signals().and_then(|()| tick()) {
                    stop.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
        }
        worker.join()
    });
    match joined {
        Ok(r) => Ok((r, interrupt)),
        Err(_) => Err(PyRuntimeError::new_err(
            "a sweep panicked: this is a bug in dip, please report it",
        )),
    }
}

/// An axis of a run's value in a result column.
#[derive(Clone, Copy)]
enum Axis {
    /// The logged samples (the batch's `samples`).
    Samples,
    /// A fixed length.
    Len(usize),
}

/// A result column's element type and the value of a run that did not finish.
#[derive(Clone, Copy)]
enum Fill {
    F64(f64),
    I8(i8),
    I64(i64),
    Bool(bool),
}

/// How one result column is laid out: Python allocates its result from this table
/// (`dip._core.RESULT_COLUMNS`) and [`columns`] fills it, so the two cannot disagree.
struct ColumnDecl {
    name: &'static str,
    axes: &'static [Axis],
    fill: Fill,
    /// Present only with `log_every`.
    logged: bool,
}

const fn col(name: &'static str, axes: &'static [Axis], fill: Fill, logged: bool) -> ColumnDecl {
    ColumnDecl {
        name,
        axes,
        fill,
        logged,
    }
}

use Axis::{Len, Samples};
const NAN: Fill = Fill::F64(f64::NAN);
/// Every column of a batch result, in order; runs not finished keep the fill (NaN, status
/// -1, done False, 0 samples). `done` comes last: a run counts only once its row is filled.
const COLUMNS: &[ColumnDecl] = &[
    col("x_final", &[Len(4)], NAN, false),
    col("status", &[], Fill::I8(-1), false),
    col("t_final", &[], NAN, false),
    col("settle_time", &[], NAN, false),
    col("peak_angle", &[Len(2)], NAN, false),
    col("peak_torque", &[Len(2)], NAN, false),
    col("peak_voltage", &[Len(2)], NAN, false),
    col("peak_current", &[Len(2)], NAN, false),
    col("cost", &[], NAN, false),
    col("K", &[Len(2), Len(4)], NAN, false),
    col("t", &[Samples], NAN, true),
    col("x", &[Samples, Len(4)], NAN, true),
    col("u", &[Samples, Len(2)], NAN, true),
    col("n_samples", &[], Fill::I64(0), true),
    col("done", &[], Fill::Bool(false), false),
];

/// `(name, trailing shape, dtype, fill, logged)` for Python; `None` in the shape stands for
/// the samples axis (the spec's `samples`).
fn column_entry<'py>(py: Python<'py>, c: &ColumnDecl) -> PyResult<Bound<'py, PyTuple>> {
    let axes: Vec<Option<usize>> = c
        .axes
        .iter()
        .map(|a| match a {
            Samples => None,
            Len(n) => Some(*n),
        })
        .collect();
    let (dtype, fill) = match c.fill {
        Fill::F64(v) => ("float64", v.into_pyobject(py)?.into_any()),
        Fill::I8(v) => ("int8", v.into_pyobject(py)?.into_any()),
        Fill::I64(v) => ("int64", v.into_pyobject(py)?.into_any()),
        Fill::Bool(v) => ("bool", v.into_pyobject(py)?.to_owned().into_any()),
    };
    (c.name, PyTuple::new(py, axes)?, dtype, fill, c.logged).into_pyobject(py)
}

/// The declaration of column `name` (one of [`COLUMNS`]).
fn decl(name: &str) -> &'static ColumnDecl {
    COLUMNS
        .iter()
        .find(|c| c.name == name)
        .expect("every column filled is declared in COLUMNS")
}

/// One output array: its declaration, the trailing axes of a run's value, and the values
/// of the chunk's runs.
pub(crate) enum Column {
    F64(&'static str, Vec<usize>, Vec<f64>),
    I8(&'static str, Vec<i8>),
    I64(&'static str, Vec<i64>),
    Bool(&'static str, Vec<bool>),
}

/// A column's values for `n` runs, filled with its 'not finished' value.
fn filled(name: &str, n: usize, samples: usize) -> Column {
    let c = decl(name);
    let core: Vec<usize> = c
        .axes
        .iter()
        .map(|a| match a {
            Samples => samples,
            Len(k) => *k,
        })
        .collect();
    let len = n * core.iter().product::<usize>();
    match c.fill {
        Fill::F64(v) => Column::F64(c.name, core, vec![v; len]),
        Fill::I8(v) => Column::I8(c.name, vec![v; len]),
        Fill::I64(v) => Column::I64(c.name, vec![v; len]),
        Fill::Bool(v) => Column::Bool(c.name, vec![v; len]),
    }
}

/// The columns of the chunk's runs, in [`COLUMNS`] order; runs not finished keep the fill.
/// Column by column, so that each name is matched once per chunk, not once per run.
fn columns(batch: &Batch, outcomes: &[Option<Outcome>]) -> PyResult<Vec<Column>> {
    let n = outcomes.len();
    let dt = batch.spec().base.dt;
    let s = batch.samples();
    let logging = batch.spec().log_every.is_some();
    let mut cols: Vec<Column> = COLUMNS
        .iter()
        .filter(|c| logging || !c.logged)
        .map(|c| filled(c.name, n, s))
        .collect();
    for col in cols.iter_mut() {
        match col {
            Column::F64(name, core, v) => {
                let w = core.iter().product::<usize>();
                let mut put = |f: &dyn Fn(&Outcome, &mut [f64])| per_run(v, w, outcomes, f);
                match *name {
                    "x_final" => put(&|o, row| row.copy_from_slice(o.x_final.as_slice())),
                    "t_final" => put(&|o, row| row[0] = o.steps as f64 * dt),
                    "settle_time" => put(&|o, row| row[0] = o.settle_time),
                    "cost" => put(&|o, row| row[0] = o.cost),
                    "peak_angle" => put(&|o, row| row.copy_from_slice(&o.peak_angle)),
                    "peak_torque" => put(&|o, row| row.copy_from_slice(&o.peak_torque)),
                    "peak_voltage" => put(&|o, row| row.copy_from_slice(&o.peak_voltage)),
                    "peak_current" => put(&|o, row| row.copy_from_slice(&o.peak_current)),
                    "K" => put(&|o, row| match &o.k {
                        Some(k) => row.copy_from_slice(k.transpose().as_slice()),
                        None => row.fill(f64::NAN),
                    }),
                    "t" => put(&|o, row| {
                        if let Some(l) = &o.log {
                            row[..l.t.len()].copy_from_slice(&l.t)
                        }
                    }),
                    "x" => put(&|o, row| {
                        if let Some(l) = &o.log {
                            row[..l.x.len()].copy_from_slice(&l.x)
                        }
                    }),
                    "u" => put(&|o, row| {
                        if let Some(l) = &o.log {
                            row[..l.u.len()].copy_from_slice(&l.u)
                        }
                    }),
                    other => return Err(unfilled_column(other)),
                }
            }
            Column::I8("status", v) => per_run(v, 1, outcomes, &|o, row| row[0] = o.status_code()),
            Column::I64("n_samples", v) => per_run(v, 1, outcomes, &|o, row| {
                row[0] = o.log.as_ref().map_or(0, |l| l.t.len() as i64)
            }),
            Column::Bool("done", v) => per_run(v, 1, outcomes, &|_, row| row[0] = true),
            Column::I8(name, _) | Column::I64(name, _) | Column::Bool(name, _) => {
                return Err(unfilled_column(name))
            }
        }
    }
    Ok(cols)
}

/// Writes each finished run's row (`w` values) of a column with `f`.
fn per_run<T>(v: &mut [T], w: usize, outcomes: &[Option<Outcome>], f: &dyn Fn(&Outcome, &mut [T])) {
    if w == 0 {
        return;
    }
    for (row, o) in v.chunks_mut(w).zip(outcomes) {
        if let Some(o) = o {
            f(o, row);
        }
    }
}

/// A column declared in [`COLUMNS`] that [`columns`] does not know how to fill.
fn unfilled_column(name: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "result column {name:?} is declared but never filled: this is a bug in dip, please \
         report it"
    ))
}

/// The caller's array for `key`: of element type `T`, C-contiguous, of shape `shape`, and
/// writable (borrowed for writing, so a read-only array or one that another key already
/// holds is refused here, before anything is written).
fn out_array<'py, T: Element>(
    out: &Bound<'py, PyDict>,
    key: &str,
    shape: &[usize],
) -> PyResult<PyReadwriteArray<'py, T, IxDyn>> {
    let dtype = std::any::type_name::<T>();
    let bad = |what: String| {
        to_py_err(Error::shape(
            &format!("out[{key:?}]"),
            format!(
                "a C-contiguous {dtype} array of shape {}",
                shape_text(shape)
            ),
            what,
        ))
    };
    let obj = out
        .get_item(key)?
        .ok_or_else(|| bad("nothing (missing key)".into()))?;
    let arr = obj
        .cast_into::<PyArrayDyn<T>>()
        .map_err(|_| bad("another type or dtype".into()))?;
    if arr.shape() != shape || !arr.is_c_contiguous() {
        return Err(bad(format!(
            "{}{}",
            shape_text(arr.shape()),
            if arr.is_c_contiguous() {
                ""
            } else {
                ", not C-contiguous"
            }
        )));
    }
    arr.try_readwrite().map_err(|e| {
        to_py_err(Error::invalid(
            &format!("out[{key:?}]"),
            format!("an array that cannot be written ({e})"),
            "a writable array that no other key of out shares",
        ))
    })
}

fn full_shape(n: usize, core: &[usize]) -> Vec<usize> {
    let mut s = vec![n];
    s.extend_from_slice(core);
    s
}

/// Writes the columns into `out` (every array borrowed first, written after: never
/// half-written) or into a new dict.
pub(crate) fn write_columns<'py>(
    py: Python<'py>,
    n: usize,
    cols: Vec<Column>,
    out: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let Some(out) = out else {
        let d = PyDict::new(py);
        for c in cols {
            match c {
                Column::F64(k, core, v) => {
                    d.set_item(k, PyArray1::from_vec(py, v).reshape(full_shape(n, &core))?)?
                }
                Column::I8(k, v) => d.set_item(k, PyArray1::from_vec(py, v))?,
                Column::I64(k, v) => d.set_item(k, PyArray1::from_vec(py, v))?,
                Column::Bool(k, v) => d.set_item(k, PyArray1::from_vec(py, v))?,
            }
        }
        return Ok(d);
    };
    enum Target<'py> {
        F64(PyReadwriteArray<'py, f64, IxDyn>, Vec<f64>),
        I8(PyReadwriteArray<'py, i8, IxDyn>, Vec<i8>),
        I64(PyReadwriteArray<'py, i64, IxDyn>, Vec<i64>),
        Bool(PyReadwriteArray<'py, bool, IxDyn>, Vec<bool>),
    }
    let targets = cols
        .into_iter()
        .map(|c| {
            Ok(match c {
                Column::F64(k, core, v) => {
                    Target::F64(out_array(out, k, &full_shape(n, &core))?, v)
                }
                Column::I8(k, v) => Target::I8(out_array(out, k, &[n])?, v),
                Column::I64(k, v) => Target::I64(out_array(out, k, &[n])?, v),
                Column::Bool(k, v) => Target::Bool(out_array(out, k, &[n])?, v),
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    for t in targets {
        // Borrowed as C-contiguous above: as_slice_mut cannot fail.
        match t {
            Target::F64(mut a, v) => a.as_slice_mut()?.copy_from_slice(&v),
            Target::I8(mut a, v) => a.as_slice_mut()?.copy_from_slice(&v),
            Target::I64(mut a, v) => a.as_slice_mut()?.copy_from_slice(&v),
            Target::Bool(mut a, v) => a.as_slice_mut()?.copy_from_slice(&v),
        }
    }
    Ok(out.clone())
}

/// Runs ``start..stop`` (flat, C order; default all) of ``spec`` with the GIL released on
/// ``threads`` threads (None: all cores) and returns per-run arrays of ``stop - start`` rows:
/// ``x_final``, ``status`` (int8), ``t_final``, ``settle_time``, ``peak_angle``,
/// ``peak_torque``, ``peak_voltage``, ``peak_current``, ``cost``, ``K``, ``done`` (bool) and,
/// with ``log_every``, ``t``, ``x``, ``u``, ``n_samples``. With ``out`` it writes into those
/// arrays in place. Ctrl-C stops the runs still going, writes the finished ones (``done``)
/// and raises KeyboardInterrupt. The engine of ``dip.simulate_batch``.
#[pyfunction]
#[pyo3(signature = (spec, start=0, stop=None, threads=None, out=None))]
fn run_batch<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyDict>,
    #[pyo3(from_py_with = arg_count::start)] start: usize,
    #[pyo3(from_py_with = arg_opt_count::stop)] stop: Option<usize>,
    #[pyo3(from_py_with = arg_opt_count::threads)] threads: Option<usize>,
    out: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let batch = Batch::new(parse_spec(spec, true)?).py()?;
    let stop = stop.unwrap_or(batch.len());
    if start > stop || stop > batch.len() {
        return Err(to_py_err(Error::invalid(
            "start, stop",
            format!("({start}, {stop})"),
            &format!("0 <= start <= stop <= {} (the number of runs)", batch.len()),
        )));
    }
    let (outcomes, interrupt) = run_watched(py, &batch, start..stop, threads)?;
    let cols = columns(&batch, &outcomes)?;
    let d = write_columns(py, stop - start, cols, out)?;
    match interrupt {
        Some(e) => Err(e),
        None => Ok(d),
    }
}

/// Actuations as numbers in a spec dict: 0 both, 1 shoulder, 2 elbow.
const ACTUATIONS: [Actuation; 3] = [Actuation::Both, Actuation::Shoulder, Actuation::Elbow];

fn actuation_code(a: Actuation) -> f64 {
    ACTUATIONS.iter().position(|&b| b == a).expect("listed") as f64
}

fn actuation_of_code(c: f64) -> PyResult<Actuation> {
    ACTUATIONS
        .iter()
        .enumerate()
        .find(|&(i, _)| i as f64 == c)
        .map(|(_, &a)| a)
        .ok_or_else(|| {
            to_py_err(Error::invalid(
                "actuated",
                c,
                "0 (both), 1 (shoulder) or 2 (elbow)",
            ))
        })
}
