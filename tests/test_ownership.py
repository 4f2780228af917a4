"""One owner per rule: the Python package reads the core's tables instead of repeating them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dip
from dip import _core


def test_status_names_are_the_cores():
    assert dip.sweep.STATUS_NAMES == _core.STATUS_NAMES
    # A run that falls: its batch code, named through the table, is the single run's status.
    x0 = np.array([[0.0, 0.0, 0.0, 0.0], [1.4, 0.0, 0.0, 0.0]])
    res = dip.simulate_batch(
        None, x0, 2.0, 1e-3, K=np.zeros((2, 4)), angle_limit=1.5, progress=False
    )
    tr = dip.simulate(
        dip.Model.uniform_rods(), x0[1], 2.0, 1e-3, K=np.zeros((2, 4)), angle_limit=1.5
    )
    assert tr.status == "angle_limit"
    assert list(res.status_names()) == ["completed", tr.status]
    assert _core.STATUS_NAMES[res.status[1]] == tr.status


def test_result_columns_are_the_cores():
    declared = [c[0] for c in _core.RESULT_COLUMNS]
    fields = [f.name for f in dataclasses.fields(dip.SweepResult)]
    # Every column Rust declares is a field of the result, and the result has no other arrays.
    assert set(fields) - {"shape", "spec"} == set(declared)
    assert list(dip.sweep.COLUMNS) == declared


@pytest.mark.parametrize("log_every", [None, 3])
def test_python_allocates_exactly_what_rust_fills(log_every):
    spec = dip.batch_spec(model=None, x0=np.zeros((5, 4)), t_end=0.02, dt=1e-3, log_every=log_every)
    layout = dip.sweep._layout(spec)
    got = dip.run_batch(spec)
    assert list(layout) == list(got)
    for name, (shape, dtype, fill) in layout.items():
        assert got[name].shape == shape and got[name].dtype == dtype, name
        assert np.asarray(fill).dtype.kind == np.dtype(dtype).kind or np.isnan(fill), name
    res = dip.simulate_batch(
        None, np.zeros((5, 4)), 0.02, 1e-3, log_every=log_every, progress=False
    )
    assert (res.x is None) == (log_every is None)


def test_default_weights_are_the_cores():
    model = dip.Model.uniform_rods()
    lin = model.linearize()
    K = dip.lqr(lin.A, lin.B, np.diag(_core.DEFAULT_Q), np.diag(_core.DEFAULT_R))[0]
    res = dip.simulate_batch(None, np.zeros(4), 0.01, 1e-3, progress=False)
    np.testing.assert_allclose(res.K, K, rtol=1e-12, atol=1e-12)
    other = dip.simulate_batch(
        None, np.zeros(4), 0.01, 1e-3, q=[1.0, 1.0, 1.0, 1.0], progress=False
    )
    assert not np.allclose(other.K, K)


def test_i0_without_motors_is_refused_by_the_core_for_batches_too():
    for call in (
        lambda: dip.simulate(dip.Model.paper(), np.zeros(4), 0.01, 1e-3, i0=[0.0, 0.0]),
        lambda: dip.batch_spec(model=None, x0=np.zeros(4), t_end=0.01, dt=1e-3, i0=[0.1, 0]),
    ):
        with pytest.raises(dip.InvalidParameterError, match="invalid i0 = given"):
            call()
