"""What a batch gives back: the per-run columns (laid out by the Rust core), the result classes,
and the exception that carries a partial result."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dip import _core
from dip._core import InvalidParameterError

#: ``status`` codes: index -> name; -1 is a run that did not run (``done`` False). The core
#: owns the table (``dip._core.STATUS_NAMES``).
STATUS_NAMES: tuple[str, ...] = tuple(_core.STATUS_NAMES)

#: Every column of a result: ``name -> (trailing shape, dtype, fill, logged)``, from the
#: core's declaration (``dip._core.RESULT_COLUMNS``, which ``run_batch`` fills); ``None`` in
#: a shape is the samples axis, and ``logged`` columns exist only with ``log_every``.
COLUMNS: dict[str, tuple[tuple[int | None, ...], np.dtype, Any, bool]] = {
    name: (tuple(shape), np.dtype(dtype), fill, logged)
    for name, shape, dtype, fill, logged in _core.RESULT_COLUMNS
}


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a sweep. ``result`` holds every run that finished (``result.done``)."""

    def __init__(self, result: Any, message: str | None = None):
        if message is None:
            done = getattr(result, "done", None)
            if done is not None:
                message = f"sweep interrupted: {int(np.sum(done))} of {np.size(done)} runs finished"
            else:
                message = "sweep interrupted"
        super().__init__(message)
        self.result = result

    def __reduce__(self):
        # BaseException pickles its args, (message,): rebuilt from those alone it would take
        # the message for the result.
        return (type(self), (self.result, str(self)), self.__dict__)


def _same(a: Any, b: Any) -> bool:
    """Value equality for the result classes: arrays of the same shape and dtype with equal
    elements (NaN, which marks a run that did not run or settle, equals NaN), dicts and
    sequences item by item, anything else by ``==``."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        nan_ok = a.dtype.kind in "fc"
        return bool(np.array_equal(a, b, equal_nan=nan_ok))
    if isinstance(a, dict) or isinstance(b, dict):
        return (
            isinstance(a, dict)
            and isinstance(b, dict)
            and a.keys() == b.keys()
            and all(_same(a[k], b[k]) for k in a)
        )
    if isinstance(a, (tuple, list)) or isinstance(b, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


class _ValueEquality:
    """``==`` field by field with :func:`_same`. The arrays can be changed in place, so the
    classes are not hashable (``__hash__`` is None)."""

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f), getattr(other, f)) for f in self.__dataclass_fields__)

    __hash__ = None  # type: ignore[assignment]


def _span(a: Any) -> str:
    """``[min, max]`` of an array, briefly (``[]`` when it is empty or all NaN)."""
    a = np.asarray(a, dtype=float)
    finite = a[np.isfinite(a)]
    if finite.size == 0:
        return "[]"
    return f"[{finite.min():.4g}, {finite.max():.4g}]"


def _grid(shape: tuple) -> str:
    return "x".join(str(n) for n in shape) or "1"


@dataclass(eq=False, repr=False)
class SweepResult(_ValueEquality):
    """Per-run summaries of a batch; every array has the batch ``shape`` in front.

    Attributes
    ----------
    shape : tuple
        The broadcast batch shape (``(runs,)`` for one swept axis).
    x_final : (..., 4)
        The state where each run ended (the last finite one).
    status : (...) int8
        Index into :data:`STATUS_NAMES` (0 completed, 1 non_finite, 2 angle_limit); -1 for a
        run that did not run. :meth:`status_names` gives the names.
    t_final : (...)
        Time at which each run ended, s.
    settle_time : (...)
        The first time after which every sample has ``|x - x_ref| < settle_tol`` (Euclidean
        norm of the four states); NaN if the run did not complete or did not settle.
    peak_angle, peak_torque : (..., 2)
        ``max |a1|, max |a2|`` and ``max |t1|, max |t2|`` (physical joint torques) over the run.
    peak_voltage, peak_current : (..., 2)
        With motors, ``max |V|`` and ``max |i|`` per motor; NaN without.
    cost : (...)
        ``∫ (e'Qe + v'Rv) dt`` with ``e = x - x_ref``, ``v = u - u_ref``, ``Q = diag(q)``,
        ``R = diag(r)``: ``dt`` times the sum over the steps of the terms at each step's start.
    K : (..., 2, 4)
        The gain each run used (given, or designed by LQR).
    done : (...) bool
        Whether each run finished and its entries are filled in (all True unless the sweep
        was stopped).
    t, x, u : (..., n) / (..., n, 4) / (..., n, 2) or None
        Decimated trajectories, only with ``log_every``; NaN after each run's last sample.
    n_samples : (...) or None
        Samples each run logged (only with ``log_every``).
    spec : dict
        The batch's description (:func:`dip.batch_spec`).

    Results pickle and copy; two compare equal when every field does (arrays element by
    element, NaN equal to NaN); they are not hashable.
    """

    shape: tuple
    x_final: np.ndarray
    status: np.ndarray
    t_final: np.ndarray
    settle_time: np.ndarray
    peak_angle: np.ndarray
    peak_torque: np.ndarray
    peak_voltage: np.ndarray
    peak_current: np.ndarray
    cost: np.ndarray
    K: np.ndarray
    done: np.ndarray
    t: np.ndarray | None
    x: np.ndarray | None
    u: np.ndarray | None
    n_samples: np.ndarray | None
    spec: dict

    @property
    def runs(self) -> int:
        """Number of runs."""
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def complete(self) -> bool:
        """Whether every run finished."""
        return bool(np.all(self.done))

    def status_names(self) -> np.ndarray:
        """``status`` as names (``"not_run"`` where ``done`` is False)."""
        names = np.array((*STATUS_NAMES, "not_run"), dtype=object)
        return names[np.where(self.status < 0, len(STATUS_NAMES), self.status)]

    def __repr__(self) -> str:
        counts = {
            name: int(np.sum(self.status == i))
            for i, name in enumerate(STATUS_NAMES)
            if np.any(self.status == i)
        }
        return (
            f"SweepResult(shape={self.shape}, done={int(np.sum(self.done))}/{self.runs}, "
            f"status={counts}, trajectories={self.x is not None})"
        )


def _layout(spec: dict) -> dict[str, tuple[tuple[int, ...], Any, Any]]:
    """Every output array of a batch: its shape, dtype and 'not run' fill value."""
    runs, samples = spec["runs"], spec["samples"]
    logging = spec["log_every"] is not None
    return {
        name: ((runs, *(samples if n is None else n for n in shape)), dtype, fill)
        for name, (shape, dtype, fill, logged) in COLUMNS.items()
        if logging or not logged
    }


def _nbytes(shape: tuple[int, ...], dtype: Any) -> int:
    return math.prod(shape) * np.dtype(dtype).itemsize


def _allocate(spec: dict) -> dict[str, np.ndarray]:
    """Flat ``(runs, ...)`` output arrays, filled with 'not run' values.

    Every array is reserved before any is filled, so a result that does not fit in memory is
    refused at once, with its size, instead of after gigabytes were written.
    """
    layout = _layout(spec)
    try:
        out = {k: np.empty(shape, dtype=dtype) for k, (shape, dtype, _) in layout.items()}
    except MemoryError:
        total = sum(_nbytes(shape, dtype) for shape, dtype, _ in layout.values())
        logs = sum(_nbytes(*layout[k][:2]) for k, c in COLUMNS.items() if c[3] and k in layout)
        raise InvalidParameterError(
            f"invalid log_every = {spec['log_every']}: the batch's result needs "
            f"{total / 2**30:.2f} GiB ({logs / 2**30:.2f} GiB of it logs) and that much memory "
            "could not be had; raise log_every, log fewer runs, or shorten t_end"
        ) from None
    for k, (_, _, fill) in layout.items():
        out[k].fill(fill)
    return out


def _result(spec: dict, flat: dict[str, np.ndarray]) -> SweepResult:
    shape = tuple(spec["shape"])

    def view(name):
        a = flat.get(name)
        return None if a is None else a.reshape(shape + a.shape[1:])

    return SweepResult(
        shape=shape,
        **{k: view(k) for k in COLUMNS},
        spec=spec,
    )


def _store(flat: dict[str, np.ndarray], start: int, stop: int, chunk: dict) -> None:
    """Copies a chunk's arrays into place; ``done`` last, so a run counts only when filled."""
    for k, v in chunk.items():
        if k != "done":
            flat[k][start:stop] = v
    flat["done"][start:stop] = chunk["done"]
