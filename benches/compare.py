"""The dip closed loop side by side with the ways a user would otherwise write it.

Workload (issue 4, item 5): two uniform rods (m1 = m2 = 0.5 kg, l1 = l2 = 1 m, g = 9.81),
LQR with Q = diag(1, 0, 1, 0), R = I (K from ``dip.lqr`` on the upright linearization),
x0 = [0.1, 0, -0.1, 0], RK4 at dt = 1e-4 with the controller sampled every step and held
over it (zero-order hold), 1 s (10,000 steps); batches of 1,000 such runs whose initial
angles vary by up to +-5 %.

Implementations:
  dip.simulate            one run (log_every large: logging is not measured)
  dip.simulate, callable  the same run with ``controller=f``, a Python ``f(t, x) = -K x``
                          called at every step (its cost per call is printed)
  dip batch               dip.simulate_batch on all cores: vector lanes, and one run at a time;
                          and the lanes with a DC motor on each joint (maxon RE 25 + GP 32 A)
  NumPy step loop         plain Python, a numpy array per state, np.linalg.solve per stage
  NumPy batch             the same arithmetic vectorised over runs, arrays of shape (runs,)
  SciPy solve_ivp         RK45, rtol 1e-10, atol 1e-12, u = -K x inside the right-hand side
  python-control          input_output_response on a control.nlsys closed loop (RK45, same
                          tolerances)
  Numba loop / batch      @njit versions of the NumPy ones, if numba is importable

Every implementation's final state is checked: the fixed-step RK4 ones against dip to 1e-9
(the same discrete system), the adaptive ones to 1e-6 against an RK4 reference with the
feedback inside the right-hand side (the continuous-feedback system they integrate; the
zero-order hold of dip moves the final state by more than 1e-6). Times are the median of 5
rounds, in nanoseconds per plant step (per 1e-4 s simulated for the adaptive solvers, per
run-step for batches), and every ratio is to dip's single run.

Run: ``python benches/compare.py`` (about a minute; ``--quick`` for a smoke run).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import statistics
import time
from typing import Callable

import numpy as np

import dip

M1 = M2 = 0.5
L1 = L2 = 1.0
G = 9.81
DT = 1e-4
X0 = np.array([0.1, 0.0, -0.1, 0.0])
ROUNDS = 5

# Lumped coefficients of two uniform rods, as a user would derive them (the equations of
# motion in rust/model.rs's module documentation; the mass matrix in README.md, "The two
# models"): mass matrix [[P1, P3 c], [P3 c, P2]], gravity terms P4 sin a1, P5 sin a2.
I1, I2 = M1 * L1**2 / 12, M2 * L2**2 / 12
C1, C2 = L1 / 2, L2 / 2
P1 = I1 + M1 * C1**2 + M2 * L1**2
P2 = I2 + M2 * C2**2
P3 = M2 * L1 * C2
P4 = (M1 * C1 + M2 * L1) * G
P5 = M2 * C2 * G


def lqr_gain() -> np.ndarray:
    lin = dip.Model.uniform_rods(M1, M2, L1, L2, G).linearize()
    K, _, _ = dip.lqr(lin.A, lin.B, np.diag([1.0, 0.0, 1.0, 0.0]), np.eye(2))
    return np.ascontiguousarray(K)


def batch_x0(runs: int) -> np.ndarray:
    """Initial states of a batch: both angles scaled by 0.95 .. 1.05."""
    x0 = np.tile(X0, (runs, 1))
    x0[:, 0] *= np.linspace(0.95, 1.05, runs)
    x0[:, 2] *= np.linspace(1.05, 0.95, runs)
    return x0


def median_time(fn: Callable[[], object], rounds: int = ROUNDS, reps: int = 1) -> tuple:
    """(median seconds per call over `rounds` rounds of `reps` calls, last result)."""
    times = []
    out = None
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(reps):
            out = fn()
        times.append((time.perf_counter() - start) / reps)
    return statistics.median(times), out


# ---------------------------------------------------------------------------- dip


def dip_single(K: np.ndarray, t_end: float) -> np.ndarray:
    traj = dip.simulate(dip.Model.uniform_rods(), X0, t_end, DT, K=K, log_every=10**9)
    assert traj.status == "completed", traj.message
    return np.asarray(traj.x_final)


def dip_callable(K: np.ndarray, t_end: float) -> np.ndarray:
    """dip.simulate driven by a Python callable computing ``-K x`` in the core's order of
    operations: the same run as ``dip_single``, bit for bit, at one call per step."""
    k = K.tolist()

    def f(t: float, x: np.ndarray) -> list:
        e0, e1, e2, e3 = x.tolist()
        return [-(k[r][0] * e0 + k[r][1] * e1 + k[r][2] * e2 + k[r][3] * e3) for r in (0, 1)]

    traj = dip.simulate(dip.Model.uniform_rods(), X0, t_end, DT, controller=f, log_every=10**9)
    assert traj.status == "completed", traj.message
    return np.asarray(traj.x_final)


def dip_batch_fns(K: np.ndarray, x0s: np.ndarray, t_end: float) -> list[tuple[str, Callable]]:
    """dip.simulate_batch on all cores: lock-step vector lanes (the CPU's widest instruction
    set), and one run at a time (``simd="off"``)."""
    threads = os.cpu_count()
    fns = []
    for simd, label in [("auto", f"{dip.simd_isa()} lanes"), ("off", "one run at a time")]:

        def run(simd: str = simd) -> np.ndarray:
            res = dip.simulate_batch(None, x0s, t_end, DT, K=K, simd=simd, progress=False)
            return np.asarray(res.x_final)

        fns.append((f"dip.simulate_batch, {label} ({threads} threads)", run))
    return fns


def dip_motor_batch(K: np.ndarray, x0s: np.ndarray, t_end: float) -> np.ndarray:
    """The batch of :func:`dip_batch_fns` with a maxon RE 25 + GP 32 A on each joint (the
    torque becomes a voltage; two armature currents join the state): its own system, timed
    against the bare batch."""
    motor = dip.Motor.maxon_re25_gp32a()
    res = dip.simulate_batch(
        dip.Model.uniform_rods(), x0s, t_end, DT, K=K, motors=motor, progress=False
    )
    return np.asarray(res.x_final)


# ---------------------------------------------------------------------------- NumPy


def numpy_deriv(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """x' for one state, the way one writes it with numpy: mass matrix, solve."""
    a1, w1, a2, w2 = x
    s, c = np.sin(a1 - a2), np.cos(a1 - a2)
    M = np.array([[P1, P3 * c], [P3 * c, P2]])
    rhs = np.array(
        [
            -P3 * s * w2**2 + P4 * np.sin(a1) + u[0],
            P3 * s * w1**2 + P5 * np.sin(a2) + u[1],
        ]
    )
    acc = np.linalg.solve(M, rhs)
    return np.array([w1, acc[0], w2, acc[1]])


def numpy_loop(K: np.ndarray, t_end: float) -> np.ndarray:
    x = X0.copy()
    for _ in range(round(t_end / DT)):
        u = -K @ x
        k1 = numpy_deriv(x, u)
        k2 = numpy_deriv(x + 0.5 * DT * k1, u)
        k3 = numpy_deriv(x + 0.5 * DT * k2, u)
        k4 = numpy_deriv(x + DT * k3, u)
        x = x + DT / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def vec_accel(a1, w1, a2, w2, u0, u1):
    """Accelerations for arrays of states (shape (runs,)), Cramer's rule on the 2x2."""
    s1, c1 = np.sin(a1), np.cos(a1)
    s2, c2 = np.sin(a2), np.cos(a2)
    s12 = s1 * c2 - c1 * s2
    c12 = c1 * c2 + s1 * s2
    r0 = -P3 * s12 * w2 * w2 + P4 * s1 + u0
    r1 = P3 * s12 * w1 * w1 + P5 * s2 + u1
    off = P3 * c12
    inv = 1.0 / (P1 * P2 - off * off)
    return (P2 * r0 - off * r1) * inv, (P1 * r1 - off * r0) * inv


def numpy_batch(K: np.ndarray, x0s: np.ndarray, t_end: float, zoh: bool = True) -> np.ndarray:
    """RK4 over a batch, vectorised over runs. `zoh=False` evaluates u = -K x at every stage
    (the continuous-feedback system that the adaptive solvers integrate)."""
    a1, w1, a2, w2 = (np.array(c) for c in x0s.T)
    h, h2 = DT, 0.5 * DT

    def control(a1, w1, a2, w2):
        return (
            -(K[0, 0] * a1 + K[0, 1] * w1 + K[0, 2] * a2 + K[0, 3] * w2),
            -(K[1, 0] * a1 + K[1, 1] * w1 + K[1, 2] * a2 + K[1, 3] * w2),
        )

    for _ in range(round(t_end / DT)):
        u0, u1 = control(a1, w1, a2, w2)
        e1, f1 = vec_accel(a1, w1, a2, w2, u0, u1)
        b1, bw1, b2, bw2 = a1 + h2 * w1, w1 + h2 * e1, a2 + h2 * w2, w2 + h2 * f1
        if not zoh:
            u0, u1 = control(b1, bw1, b2, bw2)
        e2, f2 = vec_accel(b1, bw1, b2, bw2, u0, u1)
        c1, cw1, c2, cw2 = a1 + h2 * bw1, w1 + h2 * e2, a2 + h2 * bw2, w2 + h2 * f2
        if not zoh:
            u0, u1 = control(c1, cw1, c2, cw2)
        e3, f3 = vec_accel(c1, cw1, c2, cw2, u0, u1)
        d1, dw1, d2, dw2 = a1 + h * cw1, w1 + h * e3, a2 + h * cw2, w2 + h * f3
        if not zoh:
            u0, u1 = control(d1, dw1, d2, dw2)
        e4, f4 = vec_accel(d1, dw1, d2, dw2, u0, u1)
        a1 = a1 + h / 6.0 * (w1 + 2.0 * bw1 + 2.0 * cw1 + dw1)
        w1 = w1 + h / 6.0 * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
        a2 = a2 + h / 6.0 * (w2 + 2.0 * bw2 + 2.0 * cw2 + dw2)
        w2 = w2 + h / 6.0 * (f1 + 2.0 * f2 + 2.0 * f3 + f4)
    return np.stack([a1, w1, a2, w2], axis=-1)


# ---------------------------------------------------------------------------- adaptive


def closed_loop_rhs(K: np.ndarray) -> Callable:
    def rhs(t, x):
        u = -K @ x
        a0, a1 = vec_accel(x[0], x[1], x[2], x[3], u[0], u[1])
        return np.array([x[1], a0, x[3], a1])

    return rhs


def scipy_ivp(K: np.ndarray, t_end: float) -> tuple[np.ndarray, int]:
    from scipy.integrate import solve_ivp

    sol = solve_ivp(closed_loop_rhs(K), (0.0, t_end), X0, method="RK45", rtol=1e-10, atol=1e-12)
    assert sol.success, sol.message
    return sol.y[:, -1], sol.t.size - 1


def python_control(K: np.ndarray, t_end: float) -> np.ndarray:
    import control as ct

    rhs = closed_loop_rhs(K)
    sys = ct.nlsys(
        lambda t, x, u, params: rhs(t, x), None, inputs=0, outputs=4, states=4, name="dip"
    )
    resp = ct.input_output_response(
        sys,
        np.array([0.0, t_end]),
        initial_state=X0,
        solve_ivp_method="RK45",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12},
    )
    return np.asarray(resp.states)[:, -1]


# ---------------------------------------------------------------------------- Numba


def numba_impls(K: np.ndarray) -> tuple[Callable, Callable] | None:
    try:
        import numba
    except ImportError:
        return None
    njit, prange = numba.njit, numba.prange
    p1, p2, p3, p4, p5 = P1, P2, P3, P4, P5

    @njit(inline="always")
    def accel(a1, w1, a2, w2, u0, u1):
        s1, c1 = np.sin(a1), np.cos(a1)
        s2, c2 = np.sin(a2), np.cos(a2)
        s12 = s1 * c2 - c1 * s2
        c12 = c1 * c2 + s1 * s2
        r0 = -p3 * s12 * w2 * w2 + p4 * s1 + u0
        r1 = p3 * s12 * w1 * w1 + p5 * s2 + u1
        off = p3 * c12
        inv = 1.0 / (p1 * p2 - off * off)
        return (p2 * r0 - off * r1) * inv, (p1 * r1 - off * r0) * inv

    @njit
    def run(K, x0, n, h):
        a1, w1, a2, w2 = x0[0], x0[1], x0[2], x0[3]
        h2 = 0.5 * h
        for _ in range(n):
            u0 = -(K[0, 0] * a1 + K[0, 1] * w1 + K[0, 2] * a2 + K[0, 3] * w2)
            u1 = -(K[1, 0] * a1 + K[1, 1] * w1 + K[1, 2] * a2 + K[1, 3] * w2)
            e1, f1 = accel(a1, w1, a2, w2, u0, u1)
            bw1, bw2 = w1 + h2 * e1, w2 + h2 * f1
            e2, f2 = accel(a1 + h2 * w1, bw1, a2 + h2 * w2, bw2, u0, u1)
            cw1, cw2 = w1 + h2 * e2, w2 + h2 * f2
            e3, f3 = accel(a1 + h2 * bw1, cw1, a2 + h2 * bw2, cw2, u0, u1)
            dw1, dw2 = w1 + h * e3, w2 + h * f3
            e4, f4 = accel(a1 + h * cw1, dw1, a2 + h * cw2, dw2, u0, u1)
            a1 = a1 + h / 6.0 * (w1 + 2.0 * bw1 + 2.0 * cw1 + dw1)
            w1 = w1 + h / 6.0 * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
            a2 = a2 + h / 6.0 * (w2 + 2.0 * bw2 + 2.0 * cw2 + dw2)
            w2 = w2 + h / 6.0 * (f1 + 2.0 * f2 + 2.0 * f3 + f4)
        return np.array([a1, w1, a2, w2])

    @njit(parallel=True)
    def batch(K, x0s, n, h):
        out = np.empty_like(x0s)
        for i in prange(x0s.shape[0]):
            out[i] = run(K, x0s[i], n, h)
        return out

    n = round(0.001 / DT)
    run(K, X0, n, DT)  # compile outside the timings
    batch(K, batch_x0(4), n, DT)
    return run, batch


# ---------------------------------------------------------------------------- main


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def version(pkg: str) -> str:
    try:
        return importlib.metadata.version(pkg)
    except importlib.metadata.PackageNotFoundError:
        return "-"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short spans, for a smoke run")
    ap.add_argument("--runs", type=int, default=1000, help="runs per batch (default 1000)")
    args = ap.parse_args()
    q = 0.1 if args.quick else 1.0
    t_end = 1.0 * q  # single runs
    t_loop = 1.0 * q  # the NumPy step loop
    t_adaptive = 1.0 * q  # solve_ivp and python-control
    runs = max(8, int(args.runs * q))
    x0s = batch_x0(runs)

    K = lqr_gain()
    print(
        f"machine: {cpu_model()}, {os.cpu_count()} logical CPUs; "
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {version('scipy')}, "
        f"control {version('control')}, numba {version('numba')}, dip {dip.__version__}"
    )
    print(f"workload: uniform rods, LQR Q=diag(1,0,1,0) R=I, x0={X0.tolist()}, dt={DT:g}; K =")
    print(np.array2string(K, precision=4, suppress_small=True))

    rows: list[tuple[str, float, str, str]] = []  # name, ns per step, what, check

    def add(name: str, seconds: float, steps: float, what: str, check: str) -> float:
        ns = seconds / steps * 1e9
        rows.append((name, ns, what, check))
        print(f"  {name}: {ns:,.1f} ns", flush=True)
        return ns

    def agree(x, ref, tol) -> str:
        err = float(np.max(np.abs(np.asarray(x) - np.asarray(ref))))
        return f"{'ok' if err <= tol else 'FAIL'} {err:.1e} (tol {tol:g})"

    n1 = round(t_end / DT)
    print("timing (median of 5 rounds):")
    t, ref = median_time(lambda: dip_single(K, t_end), reps=10)
    dip_ns = add("dip.simulate", t, n1, f"1 run x {n1} steps", "reference")
    t, x = median_time(lambda: dip_callable(K, t_end))
    same = "bit for bit" if np.array_equal(x, ref) else "DIFFERENT BITS"
    ns = add("dip.simulate, controller=callable", t, n1, f"1 run x {n1} calls", same)
    print(f"  a Python callable costs {ns - dip_ns:.0f} ns per call (GIL, state array, checks)")

    (name, fn), (name_off, fn_off) = dip_batch_fns(K, x0s, t_end)
    t, ref_batch = median_time(fn)
    bare_ns = add(name, t, runs * n1, f"{runs} runs x {n1} steps", "reference")
    t, x = median_time(fn_off)
    same = "bit for bit" if np.array_equal(x, ref_batch) else "DIFFERENT BITS"
    add(name_off, t, runs * n1, f"{runs} runs x {n1} steps", same)
    t, x = median_time(lambda: dip_motor_batch(K, x0s, t_end))
    upright = float(np.max(np.abs(x[:, :4])))
    ns = add(
        name.replace("simulate_batch", "simulate_batch with DC motors"),
        t,
        runs * n1,
        f"{runs} runs x {n1} steps",
        f"own system; max |x| at the end {upright:.1e}",
    )
    print(f"  the DC motors cost {ns / bare_ns:.2f}x the bare links per run-step")

    nl = round(t_loop / DT)
    ref_loop = dip_single(K, t_loop)
    t, x = median_time(lambda: numpy_loop(K, t_loop))
    add("NumPy step loop", t, nl, f"1 run x {nl} steps", agree(x, ref_loop, 1e-9))

    t, x = median_time(lambda: numpy_batch(K, x0s, t_end))
    add("NumPy batch", t, runs * n1, f"{runs} runs x {n1} steps", agree(x, ref_batch, 1e-9))

    # The adaptive solvers integrate u = -K x(t), not the held input: their reference is RK4
    # with the feedback evaluated at every stage (dt = 1e-4: RK4 error ~1e-14 here).
    ref_cont = numpy_batch(K, X0[None, :], t_adaptive, zoh=False)[0]
    ref_zoh = dip_single(K, t_adaptive)
    na = t_adaptive / DT
    t, (x, steps) = median_time(lambda: scipy_ivp(K, t_adaptive))
    add(
        "SciPy solve_ivp RK45",
        t,
        na,
        f"{t_adaptive:g} s, {steps} adaptive steps",
        agree(x, ref_cont, 1e-6) + f"; vs dip's ZOH {np.max(np.abs(x - ref_zoh)):.1e}",
    )

    t, x = median_time(lambda: python_control(K, t_adaptive))
    add(
        "python-control input_output_response",
        t,
        na,
        f"{t_adaptive:g} s, RK45",
        agree(x, ref_cont, 1e-6),
    )

    impls = numba_impls(K)
    if impls is None:
        print("  Numba: not installed, skipped (pip install numba to include it)")
    else:
        run, batch = impls
        t, x = median_time(lambda: run(K, X0, n1, DT), reps=10)
        add("Numba @njit loop", t, n1, f"1 run x {n1} steps", agree(x, ref, 1e-9))
        t, x = median_time(lambda: batch(K, x0s, n1, DT))
        threads = __import__("numba").get_num_threads()
        add(
            f"Numba @njit(parallel) batch ({threads} threads)",
            t,
            runs * n1,
            f"{runs} runs x {n1} steps",
            agree(x, ref_batch, 1e-9),
        )

    w = max(len(r[0]) for r in rows)
    print()
    print(f"{'implementation':<{w}}  {'ns/step':>10}  {'x dip':>8}  {'workload':<26}  final state")
    print("-" * (w + 80))
    for name, ns, what, check in rows:
        print(f"{name:<{w}}  {ns:>10,.1f}  {ns / dip_ns:>8.2f}  {what:<26}  {check}")
    print(
        "ns/step: per plant step of 1e-4 s (per run-step for batches, per 1e-4 s simulated for "
        "the adaptive solvers); x dip: ratio to dip.simulate's ns/step."
    )
    failed = [r[0] for r in rows if r[3].startswith(("FAIL", "DIFFERENT"))]
    if failed:
        print("DISAGREE:", ", ".join(failed))
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
