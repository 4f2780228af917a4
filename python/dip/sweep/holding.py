"""Motor sizing over link masses: the smallest gear ratio or supply that holds the arm, for
every mass at once (a scan, then bisection, each step one batch)."""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np

from dip import _core
from dip._core import InvalidParameterError, Motor
from dip.sweep import batch
from dip.sweep.batch import _check_executor
from dip.sweep.progress import Progress, _Reporter
from dip.sweep.result import SweepInterrupted, _grid, _span, _ValueEquality


@dataclass(eq=False, repr=False)
class HoldingMap(_ValueEquality):
    """The smallest gear ratio (``vary="gear"``) or supply voltage (``vary="v_max"``) with
    which two motors hold the arm, per link masses ``(m1, m2)``.

    ``value`` is NaN where nothing in ``[lo, hi]`` holds. Bracketing the answer: ``upper``
    holds, ``lower`` (when finite) does not; ``value = upper``. ``done`` says which entries are
    final (all, unless the sweep was interrupted). Equality and pickling as
    :class:`SweepResult`.
    """

    vary: str
    m1: np.ndarray
    m2: np.ndarray
    value: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    done: np.ndarray
    l1: float
    l2: float
    motor: Motor

    def __repr__(self) -> str:
        found = int(np.sum(np.isfinite(self.value)))
        return (
            f"HoldingMap(vary={self.vary!r}, masses={_grid(np.shape(self.value))}, "
            f"m1={_span(self.m1)}, m2={_span(self.m2)}, value={_span(self.value)}, "
            f"found={found}/{np.size(self.value)}, done={int(np.sum(self.done))}/"
            f"{np.size(self.done)}, l1={self.l1!r}, l2={self.l2!r})"
        )


# feasibility::min_gear_ratio's geometric scan: GRID + 1 points from lo to hi.
_GRID = 24


def _min_holding(
    vary: str,
    m1: Any,
    m2: Any,
    l1: float,
    l2: float,
    motor: Motor | None,
    lo: float,
    hi: float,
    tol: float,
    x0: Any,
    t_end: float,
    dt: float,
    control_dt: float,
    q: Any,
    r: Any,
    settle_tol: float,
    angle_limit: float,
    threads: int | None,
    chunk_size: int | None,
    progress: Progress,
    executor: Executor | None,
) -> HoldingMap:
    _check_executor(executor)
    motor = Motor.maxon_re25_gp32a() if motor is None else motor
    lo_name, hi_name = ("n_lo", "n_hi") if vary == "gear" else ("v_lo", "v_hi")
    lo, hi = _core._as_real(lo, lo_name), _core._as_real(hi, hi_name)
    tol = _core._as_real(tol, "tol")
    if not (np.isfinite(lo) and lo > 0):
        raise InvalidParameterError(f"invalid {lo_name} = {lo}: expected a finite number > 0")
    if not (np.isfinite(hi) and hi > lo):
        raise InvalidParameterError(
            f"invalid {hi_name} = {hi}: expected a finite number > {lo_name} = {lo}"
        )
    # feasibility::check_search_tol's rule (this search moves into Rust with issue 10).
    eps = float(np.finfo(float).eps)
    if not (np.isfinite(tol) and tol >= eps):
        raise InvalidParameterError(
            f"invalid tol = {tol}: expected a finite relative tolerance >= {eps:e} "
            "(the spacing of floats)"
        )
    m1 = _core._as_float_array(m1, "m1")
    m2 = m1 if m2 is None else _core._as_float_array(m2, "m2")
    try:
        m1, m2 = np.broadcast_arrays(m1, m2)
    except ValueError:
        raise _core.ShapeError(
            f"m1 and m2 have shapes {m1.shape} and {m2.shape}: expected shapes that broadcast"
        ) from None
    shape = m1.shape
    f1, f2 = m1.ravel(), m2.ravel()
    n = f1.size
    x0 = np.array([0.1, 0.0, 0.0, 0.0]) if x0 is None else _core._as_float_array(x0, "x0")
    grid = lo * (hi / lo) ** (np.arange(_GRID + 1) / _GRID)
    upper = np.full(n, np.nan)
    lower = np.full(n, np.nan)
    done = np.zeros(n, dtype=bool)
    bisect_steps = max(1, math.ceil(math.log2(math.log(hi / lo) / _GRID / math.log1p(tol)) + 1))
    reporter = _Reporter(progress, _GRID + 1 + bisect_steps, desc=f"dip min {vary}")

    def holds(idx: np.ndarray, values: np.ndarray) -> np.ndarray:
        res = batch.simulate_batch(
            None,
            x0,
            t_end,
            dt,
            control_dt=control_dt,
            angle_limit=angle_limit,
            input="joint",
            motors=motor,
            q=q,
            r=r,
            m1=f1[idx],
            m2=f2[idx],
            l1=l1,
            l2=l2,
            settle_tol=settle_tol,
            threads=threads,
            chunk_size=chunk_size,
            progress=False,
            executor=executor,
            **{vary: values},
        )
        return (res.status == 0) & (np.linalg.norm(res.x_final, axis=-1) < settle_tol)

    def partial() -> HoldingMap:
        return HoldingMap(
            vary,
            m1,
            m2,
            upper.reshape(shape).copy(),
            lower.reshape(shape).copy(),
            upper.reshape(shape).copy(),
            done.reshape(shape).copy(),
            l1,
            l2,
            motor,
        )

    try:
        active = np.arange(n)  # masses for which no scanned value has held yet
        for i, g in enumerate(grid):
            if active.size == 0:
                break
            held = holds(active, np.full(active.size, g))
            hit = active[held]
            upper[hit] = g
            if i > 0:
                lower[hit] = grid[i - 1]
            else:
                done[hit] = True  # lo itself holds
            active = active[~held]
            if not reporter.update(1):
                return partial()
        done[active] = True  # nothing in the range holds: NaN
        while True:
            bracketed = np.isfinite(lower) & ~done
            done[bracketed & ~(upper / lower - 1 > tol)] = True
            open_ = np.nonzero(np.isfinite(lower) & ~done)[0]
            if open_.size == 0:
                break
            mid = np.sqrt(lower[open_] * upper[open_])
            # Adjacent floats: nothing lies between the bounds.
            stuck = (mid <= lower[open_]) | (mid >= upper[open_])
            done[open_[stuck]] = True
            open_, mid = open_[~stuck], mid[~stuck]
            if open_.size == 0:
                break
            held = holds(open_, mid)
            upper[open_[held]] = mid[held]
            lower[open_[~held]] = mid[~held]
            if not reporter.update(1):
                return partial()
    except SweepInterrupted as e:
        raise SweepInterrupted(partial()) from e
    finally:
        reporter.close()
    return partial()


def min_gear_ratio_map(
    m1: Any,
    m2: Any = None,
    *,
    l1: float = 1.0,
    l2: float = 1.0,
    motor: Motor | None = None,
    n_lo: float = 1.0,
    n_hi: float = 1000.0,
    tol: float = 0.01,
    x0: Any = None,
    t_end: float = 10.0,
    dt: float = 1e-5,
    control_dt: float = 1e-3,
    q: Any = None,
    r: Any = None,
    settle_tol: float = 1e-3,
    angle_limit: float = 1.5,
    threads: int | None = None,
    chunk_size: int | None = None,
    progress: Progress = None,
    executor: Executor | None = None,
) -> HoldingMap:
    """The smallest gear ratio (both joints) with which two copies of ``motor`` hold uniform
    rods of masses ``m1``, ``m2`` (broadcast; ``m2`` defaults to ``m1``) and lengths ``l1``,
    ``l2``: :func:`dip.min_gear_ratio` for every mass at once, in parallel.

    The test is :func:`dip.holds`' (LQR designed with the motors folded in, weights ``q``,
    ``r``; from ``x0``, default ``a1 = 0.1``; held: completed with ``|x_final| <
    settle_tol``), the search its: a geometric scan of 25 ratios in ``[n_lo, n_hi]``, then
    bisection (geometric midpoints) to a relative ``tol`` below the first that holds, each
    step one batch over all masses still open. ``motor`` defaults to the maxon RE 25 + GP 32 A.
    """
    return _min_holding(
        "gear",
        m1,
        m2,
        l1,
        l2,
        motor,
        n_lo,
        n_hi,
        tol,
        x0,
        t_end,
        dt,
        control_dt,
        q,
        r,
        settle_tol,
        angle_limit,
        threads,
        chunk_size,
        progress,
        executor,
    )


def min_supply_map(
    m1: Any,
    m2: Any = None,
    *,
    l1: float = 1.0,
    l2: float = 1.0,
    motor: Motor | None = None,
    v_lo: float = 0.1,
    v_hi: float = 100.0,
    tol: float = 0.01,
    x0: Any = None,
    t_end: float = 10.0,
    dt: float = 1e-5,
    control_dt: float = 1e-3,
    q: Any = None,
    r: Any = None,
    settle_tol: float = 1e-3,
    angle_limit: float = 1.5,
    threads: int | None = None,
    chunk_size: int | None = None,
    progress: Progress = None,
    executor: Executor | None = None,
) -> HoldingMap:
    """The smallest supply voltage ``v_max`` in ``[v_lo, v_hi]`` with which two copies of
    ``motor`` (at its own gear ratio) hold the arm, per link masses: as
    :func:`min_gear_ratio_map` with the supply in place of the gear ratio."""
    return _min_holding(
        "v_max",
        m1,
        m2,
        l1,
        l2,
        motor,
        v_lo,
        v_hi,
        tol,
        x0,
        t_end,
        dt,
        control_dt,
        q,
        r,
        settle_tol,
        angle_limit,
        threads,
        chunk_size,
        progress,
        executor,
    )
