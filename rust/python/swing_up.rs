//! `dip.swing_up` and `dip.SwingUp`.

use super::convert::*;
use super::model::PyModel;

use crate::basin::swing_up_design;
use crate::swing_up::{Gains, Options, SwingLaw, SwingUpDesign};
use nalgebra::DMatrix;
use numpy::PyArray2;
use pyo3::prelude::*;

/// A swing-up controller from hanging to upright (``swing_up``): energy shaping with
/// partial feedback linearization while swinging, an LQR catch once ``x' S x < rho`` (angles
/// wrapped to the nearest upright), left only above ``hysteresis * rho``. Joint torques;
/// the passive joint's is exactly 0, each driven one clamped at ``u_max``. A ``controller``
/// for ``simulate`` and ``simulate_batch`` (alone: not added to other controllers).
#[pyclass(name = "SwingUp", module = "dip", frozen)]
pub struct PySwingUp {
    pub(crate) design: SwingUpDesign,
}

#[pymethods]
impl PySwingUp {
    /// The law the model's actuation takes.
    #[getter]
    fn law(&self) -> &'static str {
        self.design.law.name()
    }

    /// Torque limit of each driven joint, N m.
    #[getter]
    fn u_max(&self) -> f64 {
        self.design.u_max
    }

    /// The catch's entry level of ``x' S x``.
    #[getter]
    fn rho(&self) -> f64 {
        self.design.rho
    }

    /// The catch is left above ``hysteresis * rho``.
    #[getter]
    fn hysteresis(&self) -> f64 {
        self.design.hysteresis
    }

    /// ``[("kp", .), ("kd", .), ("ke", .), ("kick", .), ("kick_energy", .)]``.
    #[getter]
    fn gains(&self) -> Vec<(&'static str, f64)> {
        let g = self.design.gains;
        vec![
            ("kp", g.kp),
            ("kd", g.kd),
            ("ke", g.ke),
            ("kick", g.kick),
            ("kick_energy", g.kick_energy),
        ]
    }

    /// The catch's gain on joint torques, shape (2, 4), the passive joint's row zero.
    #[getter]
    #[allow(non_snake_case)]
    fn K<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let k = &self.design.k;
        mat_to_py(py, &DMatrix::from_fn(2, 4, |r, c| k[r][c]))
    }

    /// The catch's cost-to-go matrix, shape (4, 4).
    #[getter]
    #[allow(non_snake_case)]
    fn S<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.design.s;
        mat_to_py(py, &DMatrix::from_fn(4, 4, |r, c| s[r][c]))
    }

    /// ``x' S x`` at ``x``, angles wrapped to the nearest upright.
    fn cost_to_go(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        Ok(self.design.cost_to_go(&state(x, "x")?))
    }

    fn __repr__(&self) -> String {
        format!(
            "SwingUp(law={:?}, u_max={}, rho={}, hysteresis={})",
            self.design.law.name(),
            self.design.u_max,
            self.design.rho,
            self.design.hysteresis
        )
    }
}

/// The swing-up of ``model`` under the torque limit ``u_max`` (N m, each driven joint).
///
/// The law follows ``model.actuated``: ``"elbow"`` (acrobot) Spong's collocated
/// linearization ``q2'' = -kp (q2 - kick) - kd q2'`` plus the pumping torque
/// ``ke u_max E_n q2'`` (``E_n``: the energy still missing over hanging's; ``kick`` rad of
/// elbow set point while within ``kick_energy`` of hanging, since hanging at rest is an
/// equilibrium); ``"shoulder"`` (pendubot) Fantoni-Lozano-Spong's energy law
/// ``t1 = -(kd a1' + a0_1 + kp a1) / (-ke E_n / p1 + p2 / det M)``; ``"both"`` computed
/// torque with the elbow held straight (``kp``, ``kd``) and Astrom-Furuta pumping
/// ``a1'' = ke E_n sgn(a1')``.
///
/// Parameters
/// ----------
/// model : Model
///     The plant, as ``simulate`` runs it (its friction and rotors included).
/// u_max : float
///     Torque limit of each driven joint, N m (> 0).
/// kp, kd, ke, kick, kick_energy : float, optional
///     The swinging law's gains (units in the Rust docs, ``dip::swing_up``); defaults per law,
///     tested on DFKI's v1 acrobot and pendubot, Drake's acrobot, uniform rods and the
///     human arm.
/// q, r : (4,), (2,), optional
///     The catch's LQR weights on ``[a1, a1', a2, a2']`` and the joint torques (default
///     ``[10, 1, 10, 1]``, ``[1, 1]``).
/// rho : float, optional
///     The catch's entry level; default: the largest level whose ``samples`` sampled states
///     the saturated LQR brings back within 5 s, raised when the swing from hanging at rest
///     does not catch with it within 10 s to the middle of the levels at which it does
///     (the sampled states lie in every direction, the swing comes in along one path;
///     ``dip::basin``).
/// hysteresis : float
///     Exit level over entry level (>= 1).
#[pyfunction(name = "swing_up")]
#[pyo3(signature = (model, u_max, *, kp=None, kd=None, ke=None, kick=None, kick_energy=None,
                    q=None, r=None, rho=None, samples=32, hysteresis=2.0))]
#[allow(clippy::too_many_arguments)]
fn py_swing_up(
    py: Python<'_>,
    model: &PyModel,
    #[pyo3(from_py_with = arg_f64::u_max)] u_max: f64,
    #[pyo3(from_py_with = arg_opt_f64::kp)] kp: Option<f64>,
    #[pyo3(from_py_with = arg_opt_f64::kd)] kd: Option<f64>,
    #[pyo3(from_py_with = arg_opt_f64::ke)] ke: Option<f64>,
    #[pyo3(from_py_with = arg_opt_f64::kick)] kick: Option<f64>,
    #[pyo3(from_py_with = arg_opt_f64::kick_energy)] kick_energy: Option<f64>,
    q: Option<&Bound<'_, PyAny>>,
    r: Option<&Bound<'_, PyAny>>,
    #[pyo3(from_py_with = arg_opt_f64::rho)] rho: Option<f64>,
    #[pyo3(from_py_with = arg_count::samples)] samples: usize,
    #[pyo3(from_py_with = arg_f64::hysteresis)] hysteresis: f64,
) -> PyResult<PySwingUp> {
    let m = model.inner;
    let mut options = Options {
        rho,
        samples,
        hysteresis,
        ..Options::default()
    };
    if let Some(q) = q {
        options.q = vector::<4>(q, "q")?;
    }
    if let Some(r) = r {
        options.r = vector::<2>(r, "r")?;
    }
    let d = Gains::default_for(SwingLaw::of(m.actuated()));
    options.gains = Some(Gains {
        kp: kp.unwrap_or(d.kp),
        kd: kd.unwrap_or(d.kd),
        ke: ke.unwrap_or(d.ke),
        kick: kick.unwrap_or(d.kick),
        kick_energy: kick_energy.unwrap_or(d.kick_energy),
    });
    let design = py.detach(|| swing_up_design(&m, u_max, &options)).py()?;
    Ok(PySwingUp { design })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySwingUp>()?;
    m.add_function(wrap_pyfunction!(py_swing_up, m)?)?;
    Ok(())
}
