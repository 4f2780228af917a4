"""The README's Python examples run as written (in order, in one namespace)."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)
    assert len(blocks) >= 2
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)  # noqa: S102
    # The Sweeps example shows settle times: each run that completed has settled by t_end.
    res = namespace["res"]
    completed = res.status == 0
    assert completed.sum() >= 10 and np.all(np.isfinite(res.settle_time[completed]))
    traj = namespace["traj"]
    assert traj.status == "completed"
    assert abs(traj.voltage).max() <= namespace["mot"].v_max


def test_ci_runs_the_readmes_test_command_with_its_pins():
    """`.ci/run` runs the README's test command word for word, and that command installs the
    pinned test dependencies (so CI and a contributor test the same versions)."""
    lines = README.read_text().splitlines()
    command = next(ln for ln in lines if ln.startswith('python3 -m pip install ".[test]"'))
    assert "-c tests/constraints.txt" in command
    ci = (README.parent / ".ci" / "run").read_text().splitlines()
    assert command in ci
    pins = (README.parent / "tests" / "constraints.txt").read_text().splitlines()
    pinned = {ln.split("==")[0].lower() for ln in pins if "==" in ln}
    for extra in (
        "pytest",
        "control",
        "scipy",
        "sympy",
        "matplotlib",
        "hypothesis",
        "numpy",
        "mypy",
    ):
        assert extra in pinned, extra
