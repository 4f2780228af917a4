"""dip.swing_up: from hanging at rest to upright under a torque limit, scored as DFKI scores
it; the controller object's surface and errors. (The laws, the catch and lock-step lanes are
tested in Rust, rust/swing_up.rs.)"""

import re

import numpy as np
import pytest

import dip
from dip.benchmark import performance

HANGING = [np.pi, 0.0, np.pi, 0.0]


def dfki_v1(design, model, actuated):
    """DFKI's v1 simulation robot: rotor inertia and friction zeroed, as the leaderboard does."""
    return dip.Model.dfki(design, model, simplify=True).with_actuation(actuated)


def wrapped(x):
    return np.array(
        [
            x[0] - 2 * np.pi * np.round(x[0] / (2 * np.pi)),
            x[1],
            x[2] - 2 * np.pi * np.round(x[2] / (2 * np.pi)),
            x[3],
        ]
    )


@pytest.mark.parametrize(
    ("design", "model", "actuated", "dfki_score"),
    [("C.0", "3.0", "elbow", 0.728), ("A.0", "2.0", "shoulder", 0.594)],
)
def test_dfki_v1_scenario_beats_dfkis_energy_shaping_entry(design, model, actuated, dfki_score):
    m = dfki_v1(design, model, actuated)
    su = dip.swing_up(m, 6.0)
    tr = dip.simulate(m, HANGING, 10.0, 2e-3, controller=su)
    assert tr.status == "completed" and tr.input == "joint"
    passive = 0 if actuated == "elbow" else 1
    assert np.all(tr.u[:, passive] == 0.0)
    assert np.all(np.abs(tr.u) <= 6.0)
    assert np.all(np.abs(wrapped(tr.x_final)) < [1e-2, 0.1, 1e-2, 0.1])
    p = performance(tr, m)
    assert p.success and p.score_v1 > dfki_score, p.as_dict()


def test_the_controller_reports_its_design():
    m = dfki_v1("C.0", "3.0", "elbow")
    su = dip.swing_up(m, 6.0, rho=2.5, hysteresis=3.0, kp=30.0)
    assert su.law == "acrobot" and su.u_max == 6.0 and su.rho == 2.5 and su.hysteresis == 3.0
    assert dict(su.gains)["kp"] == 30.0
    assert su.K.shape == (2, 4) and np.all(su.K[0] == 0.0) and np.any(su.K[1] != 0.0)
    assert np.allclose(su.S, su.S.T) and np.all(np.linalg.eigvalsh(su.S) > 0)
    x = np.array([0.1, 0.0, -0.1, 0.2])
    assert su.cost_to_go(x) == pytest.approx(x @ su.S @ x, rel=1e-12)
    # Angles a whole turn away are the same upright.
    assert su.cost_to_go(x + [2 * np.pi, 0, -4 * np.pi, 0]) == pytest.approx(su.cost_to_go(x))
    assert "acrobot" in repr(su)
    with pytest.raises(dip.InvalidParameterError, match="swing-up alone"):
        dip.simulate(m, HANGING, 0.1, 2e-3, controller=su + dip.Schedule([0.0], [[0.0, 0.0]]))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"u_max": 0.0}, "u_max"),
        ({"u_max": 6.0, "kd": -1.0}, "kd"),
        ({"u_max": 6.0, "hysteresis": 0.5}, "hysteresis"),
        ({"u_max": 6.0, "rho": -1.0}, "rho"),
        ({"u_max": 6.0, "q": [1.0, 0.0, 1.0, 1.0]}, "q[1]"),
    ],
)
def test_bad_arguments_are_named(kwargs, name):
    m = dfki_v1("C.0", "3.0", "elbow")
    with pytest.raises(dip.InvalidParameterError, match=re.escape(name)):
        dip.swing_up(m, **kwargs)


@pytest.mark.parametrize(
    ("model", "u_max"),
    [(dfki_v1("C.0", "3.0", "elbow"), 6.0), (dip.Model.uniform_rods(1, 1, 1, 1), 15.0)],
)
def test_a_batch_of_swing_ups_equals_the_runs_one_by_one_bit_for_bit(model, u_max):
    su = dip.swing_up(model, u_max)
    x0 = np.array(
        [
            HANGING,
            [-np.pi, 0.0, -np.pi, 0.0],
            [np.pi - 0.3, 0.5, np.pi + 0.2, -1.0],
            [0.05, 0.0, -0.05, 0.1],  # in the catch from the start
            [1.0, 2.0, -2.0, 0.0],
        ]
    )
    res = dip.simulate_batch(model, x0, 5.0, 2e-3, controller=su, log_every=1, input="joint")
    for i, x in enumerate(x0):
        one = dip.simulate(model, x, 5.0, 2e-3, controller=su, input="joint")
        n = int(res.n_samples[i])
        assert n == len(one)
        assert np.array_equal(res.x[i, :n], one.x), i
        assert np.array_equal(res.u[i, :n], one.u), i
        assert np.array_equal(res.x_final[i], one.x_final), i
