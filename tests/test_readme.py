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
