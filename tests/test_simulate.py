"""dip.simulate: RK4 accuracy, closed-loop behaviour, zero-order hold, early stops,
saturation, logging and array layout, and GIL release.

Reference values are computed here (energy from dip's model, which test_physics checks
against an independent derivation; controller outputs recomputed from the logged states).
"""

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import dip

Q_OUT = np.diag([1.0, 0.0, 1.0, 0.0])  # C^T C with C = [[1,0,0,0],[0,0,1,0]]
R_IN = np.eye(2)


def lqr_gain(model, x_eq=None):
    lin = model.linearize() if x_eq is None else model.linearize(x_eq)
    K, _, _ = dip.lqr(lin.A, lin.B, Q_OUT, R_IN)
    return np.asarray(K)


def max_energy_drift(dt):
    m = dip.Model.uniform_rods(0.5, 0.5, 1.0, 1.0)
    x0 = np.array([0.5, 0.0, 0.0, 0.0])
    traj = dip.simulate(m, x0, t_end=10.0, dt=dt)
    assert traj.status == "completed"
    e0 = m.energy(x0)
    e = np.array([m.energy(x) for x in traj.x])
    return float(np.max(np.abs(e - e0) / abs(e0)))


def settle_time(traj, tol=1e-3):
    """The first logged time from which |x| < tol holds to the end, or None."""
    norm = np.linalg.norm(traj.x, axis=1)
    bad = np.nonzero(norm >= tol)[0]
    if bad.size == 0:
        return float(traj.t[0])
    if bad[-1] == len(norm) - 1:
        return None
    return float(traj.t[bad[-1] + 1])


def test_rk4_energy_drift_is_small_and_fourth_order():
    """Unforced, frictionless uniform rods from x0 = [0.5, 0, 0, 0]: over 10 s the largest
    relative energy drift at dt = 1e-3 is < 1e-7, and halving dt divides it by 10..20
    (fourth order: 16)."""
    d1 = max_energy_drift(1e-3)
    d2 = max_energy_drift(5e-4)
    ratio = d1 / d2
    print(f"\nenergy drift dt=1e-3: {d1:.3e}, dt=5e-4: {d2:.3e}, ratio {ratio:.2f}")
    assert d1 < 1e-7
    assert 10.0 < ratio < 20.0


MODELS = {"paper": dip.Model.paper, "uniform_rods": dip.Model.uniform_rods}


@pytest.mark.parametrize("control_dt", [None, 1e-3], ids=["every_step", "1kHz"])
@pytest.mark.parametrize("name", sorted(MODELS))
def test_lqr_closed_loop_settles(name, control_dt):
    """LQR (Q = C'C, R = I) from x0 = [0.1, 0, -0.1, 0] on the nonlinear plant at 10 kHz
    reaches |x| < 1e-3 by t = 5 s and stays there until t_end = 10 s, with the controller
    every plant step and at 1 kHz (zero-order hold)."""
    m = MODELS[name]()
    K = lqr_gain(m)
    traj = dip.simulate(m, [0.1, 0.0, -0.1, 0.0], t_end=10.0, dt=1e-4, K=K, control_dt=control_dt)
    assert traj.status == "completed"
    assert traj.t[-1] == pytest.approx(10.0, abs=1e-12)
    ts = settle_time(traj)
    print(f"\n{name} control_dt={control_dt}: settles (|x| < 1e-3 for good) at t = {ts}")
    assert ts is not None and ts <= 5.0, ts
    # It really moved: not trivially settled from the start.
    assert ts > 0.1


def test_controller_is_held_between_control_instants():
    """With control_dt = 10 dt the logged u is constant over each control period, equals
    u_ref - K (x - x_ref) of the state at the control instant, and changes at the instants."""
    m = dip.Model.paper()
    K = lqr_gain(m)
    dt, every = 1e-3, 10
    traj = dip.simulate(m, [0.1, 0.0, -0.1, 0.0], t_end=0.5, dt=dt, K=K, control_dt=every * dt)
    n = len(traj.t)
    assert n == 501
    u, x = traj.u, traj.x
    for k in range(n):
        j = (k // every) * every  # the control instant that set the input at step k
        want = -K @ x[j]  # u_ref = 0 at upright
        np.testing.assert_allclose(u[k], want, rtol=1e-14, atol=1e-14)
    changes = np.nonzero(np.any(np.diff(u, axis=0) != 0, axis=1))[0] + 1
    np.testing.assert_array_equal(changes, np.arange(every, n, every))
    # And with the controller every step, the input follows the state every step.
    traj1 = dip.simulate(m, [0.1, 0.0, -0.1, 0.0], t_end=0.5, dt=dt, K=K)
    assert np.all(np.any(np.diff(traj1.u, axis=0) != 0, axis=1))


def test_open_loop_fall_stops_at_angle_limit():
    """Open loop from a small tilt the pendulum falls: the run stops early with status
    "angle_limit", keeps its samples (all finite), and the last one is past the limit."""
    m = dip.Model.uniform_rods()
    limit = 1.0
    traj = dip.simulate(m, [0.05, 0.0, 0.0, 0.0], t_end=20.0, dt=1e-3, angle_limit=limit)
    assert traj.status == "angle_limit"
    assert "angle_limit" in traj.message
    assert traj.steps < 20_000
    assert traj.t_final == pytest.approx(traj.steps * 1e-3, abs=1e-12)
    assert traj.t[-1] == pytest.approx(traj.t_final, abs=1e-12)
    assert len(traj.t) == traj.steps + 1  # every step up to the stop is kept
    assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.u))
    last = traj.x[-1]
    assert max(abs(last[0]), abs(last[2])) > limit
    assert np.all(np.maximum(np.abs(traj.x[:-1, 0]), np.abs(traj.x[:-1, 2])) <= limit)
    np.testing.assert_array_equal(traj.x_final, last)
    # Without the limit the same run goes on to the end.
    full = dip.simulate(m, [0.05, 0.0, 0.0, 0.0], t_end=5.0, dt=1e-3)
    assert full.status == "completed"
    assert np.max(np.abs(full.x[:, [0, 2]])) > limit


def test_blow_up_reports_non_finite_and_keeps_only_finite_samples():
    """A huge dt on a stiff feedback makes RK4 diverge: status "non_finite", every kept
    sample finite, the run stops before t_end, and no NaN is ever returned."""
    m = dip.Model.paper()
    K = 1e4 * np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
    traj = dip.simulate(m, [0.1, 0.0, -0.1, 0.0], t_end=100.0, dt=0.1, K=K)
    assert traj.status == "non_finite", (traj.status, traj.x[-3:])
    assert "non_finite" in traj.message
    assert traj.steps < 1000
    assert len(traj.t) >= 1
    for arr in (traj.t, traj.x, traj.u, traj.x_final):
        assert np.all(np.isfinite(arr))
    np.testing.assert_array_equal(traj.x_final, traj.x[-1])
    assert traj.t[-1] == pytest.approx(traj.t_final, abs=1e-12)
    # It did blow up (not a spurious stop on a tame state).
    assert np.max(np.abs(traj.x)) > 1e3


@pytest.mark.parametrize("u_max", [0.5, [0.5, 0.25]])
def test_saturation_bounds_and_reaches_the_limit(u_max):
    """|u_i| <= u_max_i at every sample, and the limit is actually reached (the command is
    clipped, not rescaled), for a scalar and a per-input u_max."""
    m = dip.Model.paper()
    K = lqr_gain(m)
    traj = dip.simulate(
        m, [0.3, 0.0, -0.2, 0.0], t_end=1.0, dt=1e-3, K=K, u_max=u_max, angle_limit=3.0
    )
    lim = np.broadcast_to(np.asarray(u_max, dtype=float), (2,))
    assert np.all(np.abs(traj.u) <= lim)
    for i in range(2):
        assert np.any(np.abs(traj.u[:, i]) == lim[i]), i
    # Where not saturated, the input is the unsaturated law.
    raw = -traj.x @ K.T
    free = np.abs(raw) < lim
    np.testing.assert_allclose(traj.u[free], raw[free], rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(
        traj.u[~free], np.sign(raw[~free]) * np.broadcast_to(lim, raw.shape)[~free]
    )


@pytest.mark.parametrize("log_every", [1, 7, 10, 30, 1000, 5000])
def test_log_every_decimation(log_every):
    """Samples are at steps 0, L, 2L, ... plus the final step: count floor(n/L) + 1 (+1 if L
    does not divide n), times exactly k dt on the plant grid, and the decimated log equals
    the full log at those steps."""
    m = dip.Model.paper()
    dt, n = 1e-3, 2000
    full = dip.simulate(m, [0.02, 0.0, 0.0, 0.0], t_end=n * dt, dt=dt, K=lqr_gain(m))
    traj = dip.simulate(
        m, [0.02, 0.0, 0.0, 0.0], t_end=n * dt, dt=dt, K=lqr_gain(m), log_every=log_every
    )
    steps = list(range(0, n + 1, log_every))
    if steps[-1] != n:
        steps.append(n)
    steps = np.array(steps)
    assert traj.steps == n
    assert len(traj.t) == len(steps) == n // log_every + 1 + (n % log_every != 0)
    np.testing.assert_allclose(traj.t, steps * dt, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(traj.x, full.x[steps])
    np.testing.assert_array_equal(traj.u, full.u[steps])
    assert traj.t_final == pytest.approx(n * dt, abs=1e-12)
    np.testing.assert_array_equal(traj.x_final, traj.x[-1])


def test_time_is_uniform_on_the_grid():
    """t is 0, dt, 2 dt, ... exactly on the grid (no accumulated rounding), of length n+1."""
    m = dip.Model.paper()
    dt = 1e-4
    traj = dip.simulate(m, [0.01, 0.0, 0.0, 0.0], t_end=1.0, dt=dt)
    assert len(traj.t) == 10_001
    np.testing.assert_allclose(traj.t, np.arange(10_001) * dt, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.diff(traj.t), dt, rtol=1e-9)


def test_zero_length_run():
    """t_end = 0 logs the initial sample only and completes."""
    traj = dip.simulate(dip.Model.paper(), [0.1, 0.0, 0.0, 0.0], t_end=0.0, dt=1e-3)
    assert traj.status == "completed"
    assert traj.steps == 0
    np.testing.assert_array_equal(traj.t, [0.0])
    np.testing.assert_array_equal(traj.x, [[0.1, 0.0, 0.0, 0.0]])


def test_input_shapes_and_output_layout():
    """x0 as a list, an int array or a strided view gives the same run; t, x, u are float64,
    C-contiguous, time along axis 0, shapes (n,), (n, 4), (n, 2)."""
    m = dip.Model.paper()
    K = lqr_gain(m)
    ref = dip.simulate(m, np.array([1.0, 0.0, 0.0, 0.0]), t_end=0.05, dt=1e-3, K=K)
    big = np.zeros((4, 3))
    big[:, 1] = [1.0, 0.0, 0.0, 0.0]
    view = big[:, 1]
    assert not view.flags["C_CONTIGUOUS"]
    reversed_view = np.array([0.0, 0.0, 0.0, 1.0])[::-1]
    x0s = [
        [1, 0, 0, 0],
        [1.0, 0.0, 0.0, 0.0],
        np.array([1, 0, 0, 0], dtype=np.int64),
        np.array([1, 0, 0, 0], dtype=np.int32),
        view,
        reversed_view,
        (1, 0, 0, 0),
        np.array([1.0, 0, 0, 0], dtype=np.float32),
        np.array([1.0, 0, 0, 0], dtype=">f8"),
    ]
    for x0 in x0s:
        traj = dip.simulate(m, x0, t_end=0.05, dt=1e-3, K=K.T.copy().T)  # K as F-order too
        np.testing.assert_array_equal(traj.x, ref.x)
        np.testing.assert_array_equal(traj.u, ref.u)
    n = 51
    for arr, shape in [(ref.t, (n,)), (ref.x, (n, 4)), (ref.u, (n, 2)), (ref.x_final, (4,))]:
        assert isinstance(arr, np.ndarray)
        assert arr.dtype == np.float64
        assert arr.flags["C_CONTIGUOUS"]
        assert arr.shape == shape
    np.testing.assert_array_equal(ref.x[0], [1.0, 0.0, 0.0, 0.0])
    assert ref.input == "generalized"
    assert len(ref) == n
    # K given as a list of lists and as a strided view of a bigger array.
    kbig = np.zeros((2, 8))
    kbig[:, ::2] = K
    for k in (K.tolist(), kbig[:, ::2]):
        traj = dip.simulate(m, [1.0, 0.0, 0.0, 0.0], t_end=0.05, dt=1e-3, K=k)
        np.testing.assert_array_equal(traj.u, ref.u)


def test_joint_input_convention_in_the_loop():
    """With input="joint" the gain acts in joint torques: the same law expressed in joint
    torques (K_joint = T^-1 K, u_joint = T^-1 u) gives the same trajectory, and the log says
    "joint"."""
    m = dip.Model.uniform_rods()
    K = lqr_gain(m)
    tinv = np.array([[1.0, 1.0], [0.0, 1.0]])  # generalized -> joint: t1 = M1 + M2, t2 = M2
    gen = dip.simulate(m, [0.1, 0.0, -0.1, 0.0], t_end=2.0, dt=1e-3, K=K)
    joint = dip.simulate(m, [0.1, 0.0, -0.1, 0.0], t_end=2.0, dt=1e-3, K=tinv @ K, input="joint")
    assert joint.input == "joint"
    np.testing.assert_allclose(joint.x, gen.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(joint.u, gen.u @ tinv.T, rtol=0, atol=1e-12)


def test_settles_at_a_non_upright_set_point():
    """From near x_ref = [0.3, 0, -0.2, 0], with K from m.linearize(x_ref) and the default
    u_ref (gravity-holding input at x_ref), the nonlinear loop settles at x_ref and the input
    converges to the gravity-holding input."""
    m = dip.Model.uniform_rods()
    x_ref = np.array([0.3, 0.0, -0.2, 0.0])
    K = lqr_gain(m, x_ref)
    traj = dip.simulate(
        m, [0.35, 0.0, -0.3, 0.0], t_end=10.0, dt=1e-3, K=K, x_ref=x_ref, control_dt=1e-3
    )
    assert traj.status == "completed"
    err = np.linalg.norm(traj.x - x_ref, axis=1)
    bad = np.nonzero(err >= 1e-3)[0]
    ts = traj.t[bad[-1] + 1]
    print(f"\nnon-upright set point: settles at t = {ts:.3f}, final error {err[-1]:.2e}")
    assert bad[-1] < len(err) - 1 and ts <= 5.0
    assert err[-1] < 1e-6
    np.testing.assert_allclose(traj.u[-1], m.gravity_input(x_ref), rtol=1e-5)
    # The same run with u_ref given explicitly is identical; a wrong u_ref leaves an offset.
    same = dip.simulate(
        m,
        [0.35, 0.0, -0.3, 0.0],
        t_end=10.0,
        dt=1e-3,
        K=K,
        x_ref=x_ref,
        u_ref=m.gravity_input(x_ref),
    )
    np.testing.assert_array_equal(same.x, traj.x)
    off = dip.simulate(
        m, [0.35, 0.0, -0.3, 0.0], t_end=10.0, dt=1e-3, K=K, x_ref=x_ref, u_ref=[0.0, 0.0]
    )
    assert np.linalg.norm(off.x[-1] - x_ref) > 1e-2


def test_gil_is_released_and_threads_agree_with_serial_runs():
    """Two simulations run concurrently in two Python threads both complete and give exactly
    the serial results (the Rust loop runs without the GIL and shares no state)."""
    runs = [
        (dip.Model.paper(), [0.1, 0.0, -0.1, 0.0]),
        (dip.Model.uniform_rods(), [-0.05, 0.2, 0.08, 0.0]),
    ]
    kwargs = [{"t_end": 20.0, "dt": 1e-5, "K": lqr_gain(m), "log_every": 1000} for m, _ in runs]
    serial = [dip.simulate(m, x0, **kw) for (m, x0), kw in zip(runs, kwargs)]
    barrier = threading.Barrier(2)

    def work(i):
        barrier.wait()  # both threads start their run together
        m, x0 = runs[i]
        return dip.simulate(m, x0, **kwargs[i])

    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = [pool.submit(work, i) for i in range(2)]
        results = [f.result(timeout=120) for f in futures]
    for got, want in zip(results, serial):
        assert got.status == want.status == "completed"
        np.testing.assert_array_equal(got.t, want.t)
        np.testing.assert_array_equal(got.x, want.x)
        np.testing.assert_array_equal(got.u, want.u)


def test_the_step_guard_never_refuses_a_step_it_could_not_evaluate():
    # An undamped Jacobian (eigenvalues +-3.04, +-4.05j) on which the eigenvalue iteration
    # used to give up: every dt was then refused as "<= 0 s".
    m = dip.Model.uniform_rods(1.0, 0.5, 1.0, 0.7)
    traj = dip.simulate(m, [-0.6, 0.0, -1.6, 0.0], 0.01, 1e-3)
    assert traj.status == "completed"
    assert np.all(np.isfinite(traj.x))
