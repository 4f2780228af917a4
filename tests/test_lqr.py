"""LQR, discrete LQR and zero-order-hold discretization against python-control, plus errors."""

import control
import numpy as np
import pytest
from conftest import assert_rel, assert_sorted_eigs, match_to

import dip

SIZES = [(n, m) for n in range(1, 9) for m in range(1, 4)]


def _random_problem(rng, n, m):
    """Random (A, B) (generically controllable), Q = G'G PSD (often singular), R PD."""
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(n, m))
    G = rng.normal(size=(rng.integers(1, n + 1), n))
    H = rng.normal(size=(m, m))
    return A, B, G.T @ G, H @ H.T + 0.1 * np.eye(m)


def _paper_system():
    lin = dip.Model.paper().linearize()
    return lin.A, lin.B, lin.C.T @ lin.C, np.eye(2)


@pytest.mark.parametrize("n, m", SIZES)
def test_lqr_random_vs_control(n, m):
    """K, S equal control.lqr; A - BK is stable; E = eig(A - BK), sorted; CARE holds."""
    A, B, Q, R = _random_problem(np.random.default_rng([1, n, m]), n, m)
    K, S, E = dip.lqr(A, B, Q, R)
    Kc, Sc, Ec = control.lqr(A, B, Q, R)
    assert K.shape == (m, n) and S.shape == (n, n) and E.shape == (n,)
    assert_rel(K, Kc, 1e-8, "lqr K random")
    assert_rel(S, Sc, 1e-8, "lqr S random")
    eig_cl = np.linalg.eigvals(A - B @ K)
    assert np.all(eig_cl.real < 0)
    assert_sorted_eigs(E)
    assert_rel(E, match_to(E, eig_cl), 1e-8, "lqr E vs eig(A-BK) random")
    assert_rel(E, match_to(E, Ec), 1e-8, "lqr E vs control random")
    residual = A.T @ S + S @ A - S @ B @ np.linalg.solve(R, B.T @ S) + Q
    assert np.max(np.abs(residual)) <= 1e-9 * max(1.0, np.max(np.abs(S)) * np.max(np.abs(A)))


@pytest.mark.parametrize("n", [24, 60, 100])
def test_lqr_and_dlqr_of_large_systems_vs_scipy(n):
    """Issue 9: the Newton steps solved their Lyapunov/Stein equations as n^2 x n^2 systems
    (0.8 s at n = 32, out of memory at n = 100). Bartels-Stewart is O(n^3)."""
    import scipy.linalg

    rng = np.random.default_rng([9, n])
    m = max(2, n // 10)
    A = rng.normal(size=(n, n)) / np.sqrt(n)  # spectral radius ~1: some modes unstable
    B = rng.normal(size=(n, m))
    Q, R = np.eye(n), np.eye(m)
    K, S, E = dip.lqr(A, B, Q, R)
    assert_rel(S, scipy.linalg.solve_continuous_are(A, B, Q, R), 1e-8, "lqr S large")
    residual = A.T @ S + S @ A - S @ B @ np.linalg.solve(R, B.T @ S) + Q
    assert np.linalg.norm(residual) <= 1e-10 * np.linalg.norm(A.T @ S)
    eig_cl = np.linalg.eigvals(A - B @ K)
    assert np.all(eig_cl.real < 0)
    assert_rel(E, match_to(E, eig_cl), 1e-8, "lqr E large")
    Ad = 0.9 * A
    K, S, E = dip.dlqr(Ad, B, Q, R)
    assert_rel(S, scipy.linalg.solve_discrete_are(Ad, B, Q, R), 1e-8, "dlqr S large")
    eig_cl = np.linalg.eigvals(Ad - B @ K)
    assert np.all(np.abs(eig_cl) < 1)
    assert_rel(E, match_to(E, eig_cl), 1e-8, "dlqr E large")


@pytest.mark.parametrize("solver", [dip.lqr, dip.dlqr])
def test_lqr_releases_the_gil(solver):
    """The main thread runs while a worker thread is inside a large design. With a switch
    interval of minutes, a thread holding the GIL keeps it until it blocks or releases it,
    so the main thread can take a time stamp in the middle of the call only if the call
    released the GIL (the argument conversion may release it briefly at the start)."""
    import sys
    import threading
    import time

    rng = np.random.default_rng(3)
    n = 100
    A = 0.9 * rng.normal(size=(n, n)) / np.sqrt(n)
    B = rng.normal(size=(n, 10))
    done = threading.Event()
    call, stamps = [], []

    def work():
        call.append(time.perf_counter())
        solver(A, B, np.eye(n), np.eye(10))
        call.append(time.perf_counter())
        done.set()

    interval = sys.getswitchinterval()
    sys.setswitchinterval(300.0)
    try:
        worker = threading.Thread(target=work)
        worker.start()
        while not done.wait(0.001):
            stamps.append(time.perf_counter())
        worker.join()
    finally:
        sys.setswitchinterval(interval)
    start, end = call
    middle = (start + 0.25 * (end - start), end - 0.25 * (end - start))
    assert any(middle[0] < t < middle[1] for t in stamps), (call, stamps)


def test_lqr_stabilizable_but_not_controllable():
    """An unreachable but stable mode is fine: no error, and the answer is control's."""
    A = np.diag([-1.0, 2.0])
    B = np.array([[0.0], [1.0]])
    K, S, E = dip.lqr(A, B, np.eye(2), np.eye(1))
    Kc, Sc, _ = control.lqr(A, B, np.eye(2), np.eye(1))
    assert_rel(K, Kc, 1e-8, "lqr K stabilizable-only")
    assert_rel(S, Sc, 1e-8, "lqr S stabilizable-only")
    np.testing.assert_allclose(E, [-np.sqrt(5.0), -1.0], rtol=1e-12)


@pytest.mark.parametrize("q, r", [(1.0, 1.0), (4.0, 0.25), (1e-3, 7.0), (30.0, 2.0)])
def test_lqr_scalar_closed_form(q, r):
    """A = 0, B = 1: 0 = Q - S^2/R, so S = sqrt(QR), K = sqrt(Q/R), E = -sqrt(Q/R)."""
    K, S, E = dip.lqr([[0.0]], [[1.0]], [[q]], [[r]])
    np.testing.assert_allclose(S, [[np.sqrt(q * r)]], rtol=1e-12)
    np.testing.assert_allclose(K, [[np.sqrt(q / r)]], rtol=1e-12)
    np.testing.assert_allclose(E, [-np.sqrt(q / r)], rtol=1e-12)


@pytest.mark.parametrize("rho", [0.5, 1.2])
@pytest.mark.parametrize("n, m", SIZES)
def test_dlqr_random_vs_control(n, m, rho):
    """dlqr equals control.dlqr for stable (rho = 0.5) and unstable (1.2) random A.

    A is rescaled to spectral radius rho: unscaled random A have |eig| up to ~3 and give
    Riccati solutions of 1e10 where the two solvers legitimately differ in late digits.
    """
    A, B, Q, R = _random_problem(np.random.default_rng([2, n, m]), n, m)
    A *= rho / np.max(np.abs(np.linalg.eigvals(A)))
    K, S, E = dip.dlqr(A, B, Q, R)
    Kc, Sc, Ec = control.dlqr(A, B, Q, R)
    assert_rel(K, Kc, 1e-8, "dlqr K random")
    assert_rel(S, Sc, 1e-8, "dlqr S random")
    eig_cl = np.linalg.eigvals(A - B @ K)
    assert np.all(np.abs(eig_cl) < 1)
    assert_sorted_eigs(E)
    assert_rel(E, match_to(E, eig_cl), 1e-8, "dlqr E vs eig(A-BK) random")
    assert_rel(E, match_to(E, Ec), 1e-8, "dlqr E vs control random")


@pytest.mark.parametrize("dt", [1e-3, 0.01, 0.05])
def test_c2d_and_dlqr_of_paper_system(dt):
    """c2d of the paper system equals control.c2d(zoh) to 1e-10; dlqr of it equals control."""
    A, B, Q, R = _paper_system()
    Ad, Bd = dip.c2d(A, B, dt)
    ref = control.c2d(control.ss(A, B, np.eye(4), np.zeros((4, 2))), dt, "zoh")
    assert_rel(Ad, ref.A, 1e-10, "c2d Ad paper")
    assert_rel(Bd, ref.B, 1e-10, "c2d Bd paper")
    K, S, E = dip.dlqr(Ad, Bd, Q, R)
    Kc, Sc, Ec = control.dlqr(ref.A, ref.B, Q, R)
    assert_rel(K, Kc, 1e-8, "dlqr K paper")
    assert_rel(S, Sc, 1e-8, "dlqr S paper")
    assert_rel(E, match_to(E, Ec), 1e-8, "dlqr E paper")
    assert np.all(np.abs(E) < 1)


@pytest.mark.parametrize("dt", [1e-4, 0.1, 1.0])
@pytest.mark.parametrize("n, m", [(1, 1), (3, 2), (6, 3), (8, 1)])
def test_c2d_random_vs_control(n, m, dt):
    """Zero-order hold of random systems equals control.c2d(sys, dt, 'zoh') to 1e-10."""
    A, B, _, _ = _random_problem(np.random.default_rng([3, n, m]), n, m)
    Ad, Bd = dip.c2d(A, B, dt)
    ref = control.c2d(control.ss(A, B, np.eye(n), np.zeros((n, m))), dt, "zoh")
    assert_rel(Ad, ref.A, 1e-10, "c2d Ad random")
    assert_rel(Bd, ref.B, 1e-10, "c2d Bd random")


def test_closed_loop_matrices():
    """LinearModel.closed_loop(K) is (A - BK, B, C - DK, D), also with a nonzero D."""
    rng = np.random.default_rng(4)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    C, D = rng.normal(size=(2, 3)), rng.normal(size=(2, 2))
    K = rng.normal(size=(2, 3))
    cl = dip.LinearModel(A, B, C, D).closed_loop(K)
    np.testing.assert_allclose(cl.A, A - B @ K, rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(cl.B, B)
    np.testing.assert_allclose(cl.C, C - D @ K, rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(cl.D, D)


# --- errors ---------------------------------------------------------------------------

OK2 = {"A": np.zeros((2, 2)), "B": np.array([[1.0], [1.0]]), "Q": np.eye(2), "R": np.eye(1)}
SOLVERS = [dip.lqr, dip.dlqr]


def _call(solver, **changes):
    args = {**OK2, **changes}
    return solver(args["A"], args["B"], args["Q"], args["R"])


def test_error_classes_are_value_errors():
    """Every dip error is a DipError and a ValueError."""
    for name in [
        "InvalidParameterError",
        "ShapeError",
        "MassMatrixError",
        "NotStabilizableError",
        "RiccatiError",
        "NotEquilibriumError",
    ]:
        cls = getattr(dip, name)
        assert issubclass(cls, dip.DipError) and issubclass(cls, ValueError), name
    assert issubclass(dip.DipError, ValueError)


@pytest.mark.parametrize("solver", SOLVERS)
def test_not_stabilizable(solver):
    """An unstable mode that B cannot reach raises NotStabilizableError (a ValueError)."""
    A = np.diag([-0.5, 0.3]) if solver is dip.lqr else np.diag([0.5, 1.5])
    with pytest.raises(dip.NotStabilizableError):
        _call(solver, A=A, B=np.array([[1.0], [0.0]]))
    # A mode on the stability boundary (eigenvalue 0, resp. 1) is not stable either.
    A = np.diag([-0.5, 0.0]) if solver is dip.lqr else np.diag([0.5, 1.0])
    with pytest.raises(ValueError):
        _call(solver, A=A, B=np.array([[1.0], [0.0]]))


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(
    "name, value",
    [
        ("R", -np.eye(1)),
        ("R", np.zeros((1, 1))),
        ("Q", -np.eye(2)),
        ("Q", np.array([[1.0, 2.0], [2.0, 1.0]])),  # symmetric, indefinite
        ("Q", np.array([[1.0, 0.5], [0.0, 1.0]])),  # not symmetric
    ],
)
def test_invalid_weights(solver, name, value):
    """R not PD, Q not PSD or not symmetric: InvalidParameterError naming Q or R."""
    with pytest.raises(dip.InvalidParameterError, match=rf"\b{name}\b"):
        _call(solver, **{name: value})


@pytest.mark.parametrize("solver", SOLVERS)
def test_R_not_symmetric(solver):
    """A non-symmetric R (with a PD symmetric part) is rejected, naming R."""
    with pytest.raises(dip.InvalidParameterError, match=r"\bR\b"):
        _call(solver, B=np.eye(2), R=np.array([[1.0, 0.5], [0.0, 1.0]]))


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(
    "name, value",
    [
        ("A", np.zeros((2, 3))),
        ("A", np.zeros(2)),
        ("B", np.zeros((3, 1))),
        ("B", np.ones(2)),
        ("Q", np.eye(3)),
        ("Q", np.ones((2, 1))),
        ("R", np.eye(2)),
    ],
)
def test_wrong_shapes(solver, name, value):
    """Inconsistent shapes raise ShapeError whose message names the argument."""
    with pytest.raises(dip.ShapeError, match=rf"\b{name}\b"):
        _call(solver, **{name: value})


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("name", ["A", "B", "Q", "R"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite(solver, name, bad):
    """A NaN or inf anywhere raises InvalidParameterError naming the argument."""
    value = np.array(OK2[name], dtype=float)
    value[0, 0] = bad
    with pytest.raises(dip.InvalidParameterError, match=rf"\b{name}\b"):
        _call(solver, **{name: value})


def test_c2d_errors():
    """c2d: shapes (ShapeError naming A or B), non-finite entries and dt <= 0 (invalid)."""
    A, B = OK2["A"], OK2["B"]
    with pytest.raises(dip.ShapeError, match=r"\bA\b"):
        dip.c2d(np.zeros((2, 3)), B, 0.1)
    with pytest.raises(dip.ShapeError, match=r"\bB\b"):
        dip.c2d(A, np.zeros((3, 1)), 0.1)
    with pytest.raises(dip.InvalidParameterError, match=r"\bA\b"):
        dip.c2d(np.array([[np.nan, 0.0], [0.0, 0.0]]), B, 0.1)
    for dt in [0.0, -0.1, np.nan, np.inf]:
        with pytest.raises(dip.InvalidParameterError, match=r"\bdt\b"):
            dip.c2d(A, B, dt)
