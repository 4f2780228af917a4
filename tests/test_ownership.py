"""One owner per rule: the Python package reads the core's tables instead of repeating them,
and the library never depends on the paper reproduction."""

from __future__ import annotations

import ast
import dataclasses
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dip
from dip import _core
from dip.sweep import result as sweep_result

PACKAGE = Path(dip.__file__).parent
#: The paper reproduction, and the command line that runs it: what the library must not use.
REPRODUCTION = {"dip.paper"}
APPLICATION = {"dip.cli", "dip.__main__"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every module a file imports, anywhere in it (function-level imports too), with
    ``from dip import x`` counted as ``dip.x``."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
    return out


def _in(name: str, modules: set[str]) -> bool:
    return any(name == m or name.startswith(m + ".") for m in modules)


def _library_files():
    return [
        p
        for p in sorted(PACKAGE.rglob("*.py"))
        if not _in(_module_name(p), REPRODUCTION | APPLICATION)
    ]


def test_the_scan_sees_the_library_and_its_imports():
    names = {_module_name(p) for p in _library_files()}
    assert {"dip", "dip.sweep", "dip.sweep.region", "dip.tuning"} <= names, names
    assert not any(_in(n, REPRODUCTION) for n in names), names
    assert "dip.paper.experiments" in _imports(PACKAGE / "paper" / "figures.py")
    assert "dip.paper.reproduce" in _imports(PACKAGE / "cli.py")


@pytest.mark.parametrize("path", _library_files(), ids=_module_name)
def test_library_modules_never_import_the_reproduction(path):
    bad = sorted(m for m in _imports(path) if _in(m, REPRODUCTION))
    assert not bad, f"{_module_name(path)} imports {bad}"


def test_tuned_pid_needs_no_reproduction_module():
    code = (
        "import sys, dip\n"
        "pid = dip.sweep.tuned_pid(dip.Model.uniform_rods())\n"
        "assert len(pid) == 2, pid\n"
        "loaded = sorted(m for m in sys.modules if m.split('.')[:2] == ['dip', 'paper'])\n"
        "assert not loaded, loaded\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr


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
    assert list(sweep_result.COLUMNS) == declared


@pytest.mark.parametrize("log_every", [None, 3])
def test_python_allocates_exactly_what_rust_fills(log_every):
    spec = dip.batch_spec(model=None, x0=np.zeros((5, 4)), t_end=0.02, dt=1e-3, log_every=log_every)
    layout = sweep_result._layout(spec)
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


def test_run_chunk_pickles_by_reference():
    assert pickle.loads(pickle.dumps(dip.sweep.run_chunk)) is dip.sweep.run_chunk
