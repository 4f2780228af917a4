"""Long runs: memory with logging off does not grow with the run's length."""

import subprocess
import sys

PROBE = """
import resource, numpy as np, dip
m = dip.Model.uniform_rods()
lin = m.linearize()
K = dip.lqr(lin.A, lin.B, np.diag([1.0, 0, 1, 0]), np.eye(2))[0]
def peak_kib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
dip.simulate(m, [0.1, 0, -0.1, 0], 1.0, 1e-4, K=K, log_every=10**9)
before = peak_kib()
traj = dip.simulate(m, [0.1, 0, -0.1, 0], {t_end}, 1e-4, K=K, log_every=10**9)
assert traj.status == "completed" and len(traj.t) == 2, (traj.status, len(traj.t))
print(peak_kib() - before)
"""


def _growth_kib(t_end: float) -> int:
    out = subprocess.run(
        [sys.executable, "-c", PROBE.format(t_end=t_end)],
        check=True,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return int(out.stdout.strip())


def test_memory_of_an_unlogged_run_is_constant_in_its_length():
    """10 s and 200 s (2e6 steps) of LQR loop with logging off: the peak resident memory
    grows by less than 1 MiB over a 1 s warm-up run, for either length (a per-step log of
    2e6 samples would need 112 MB)."""
    short, long = _growth_kib(10.0), _growth_kib(200.0)
    assert short < 1024, short
    assert long < 1024, long


LIMITED = """
import resource, sys, numpy as np, dip
resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))
m = dip.Model.paper()
try:
    {call}
except dip.DipError as e:
    print("refused:", e)
    sys.exit(0)
print("ran")
"""


def _under_3_gib(call: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", LIMITED.format(call=call)],
        check=False,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_a_log_that_does_not_fit_is_refused_with_its_size_not_an_abort():
    # 6e7 samples are inside the log cap (2**26) but need 4.0 GiB (9 values a sample): the
    # allocation used to abort the interpreter under a 3 GiB address-space limit.
    res = _under_3_gib("dip.simulate(m, np.zeros(4), 6e4, 1e-3)")
    assert res.returncode == 0, res.stderr[-2000:]
    assert "refused: invalid log_every = 1" in res.stdout, res.stdout
    assert "4.02 GiB could not be allocated" in res.stdout, res.stdout


def test_a_batch_result_that_does_not_fit_is_refused_before_it_is_filled():
    # Two runs logging 6e7 samples each: 6.3 GiB of result; refused before any is written.
    call = "dip.simulate_batch(m, np.zeros((2, 4)), 6e4, 1e-3, log_every=1)"
    res = _under_3_gib(call)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "refused: invalid log_every = 1: the batch's result needs" in res.stdout, res.stdout


def test_a_batch_of_many_short_runs_takes_memory_in_proportion_to_its_result():
    # 2e6 one-step runs: the result is ~420 MB; set-up used to hold ~3.5 kB a run at once
    # (7 GB here), which aborted under the limit.
    call = (
        "r = dip.simulate_batch(m, np.zeros((2_000_000, 4)), 1e-3, 1e-3, progress=False); "
        "assert r.done.all()"
    )
    res = _under_3_gib(call)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "ran" in res.stdout, res.stdout
