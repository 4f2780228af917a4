"""Sweeps: thousands of nonlinear closed-loop runs from one call, on every core or a cluster.

:func:`simulate_batch` is :func:`dip.simulate` for many runs at once. Every argument that
can vary is a numpy array whose leading axes are a *batch shape*; the batch shapes of all
arguments broadcast against each other under numpy's rules (a mismatch raises
``dip.ShapeError`` naming the two arguments), and run ``i`` is the ``i``-th index of the
broadcast shape in C order. ``x0`` of shape ``(3, 1, 4)`` against ``m1`` of shape ``(4,)``
gives a ``(3, 4)`` batch of 12 runs, and every output has that shape in front::

    res = dip.simulate_batch(None, x0, 1.0, 1e-4, m1=[0.3, 0.5, 0.7, 0.9])
    res.x_final.shape, res.status.shape   # (3, 4, 4), (3, 4)

What can vary per run: the links (``model`` as an array of :class:`dip.Model`, or uniform rods
from ``m1, m2, l1, l2``), the initial state ``x0 (..., 4)``, the gain ``K (..., 2, 4)`` or
the LQR weights ``q (..., 4)``, ``r (..., 2)`` (the diagonals of ``Q`` and ``R``) from which
``K`` is designed per run, ``control_dt``, and with ``motors`` their ``gear`` ratio and supply
``v_max``. Without ``K``, each run's gain is ``dip.lqr(A, B, diag(q), diag(r))`` on
``model.linearize(x_ref, input=input)`` (``model.with_motors(motors)`` with motors); the
default weights are ``Q = diag(1, 0, 1, 0)``, ``R = I``.

Each run gives the same numbers, bit for bit, as ``dip.simulate`` with the same arguments,
whatever the number of threads or processes: each run is sequential, and the work is only
divided between runs. The summaries are accumulated in Rust while a run goes, over the
samples at every plant step (what ``simulate(..., log_every=1)`` would log); trajectories
are kept only when ``log_every`` is given. See :class:`SweepResult`.

Progress and Ctrl-C
-------------------
The runs go in chunks. After each chunk ``progress(done, total)`` is called (``progress=None``
shows a tqdm bar when tqdm is installed and stderr is a terminal; ``False`` shows nothing);
a callback that returns ``False`` stops the sweep, which then returns what finished
(``result.done`` is False for the rest). Ctrl-C (or a KeyboardInterrupt raised by the
callback) stops promptly, within tens of milliseconds, even inside a chunk, and raises
:class:`SweepInterrupted`, a ``KeyboardInterrupt`` whose ``.result`` holds every run that
finished. Any other exception escaping a sweep carries the partial result as
``exc.sweep_result``. Nothing that finished is lost.

Beyond one machine
------------------
``executor=`` takes any :class:`concurrent.futures.Executor`. The runs are split into chunks
(``chunk_size``), each chunk is submitted as ``dip.sweep.run_chunk(spec, start, stop,
threads)`` (``spec`` is a plain, picklable dict of numpy arrays from :func:`dip.batch_spec`),
and the returned arrays are put together into the same :class:`SweepResult` as a local run.
Each task uses one thread unless ``threads`` says otherwise. With Dask::

    from distributed import Client
    client = Client("tcp://scheduler-host:8786")   # a running scheduler (dask-scheduler,
                                                   # dask-jobqueue on SLURM/PBS, dask-kubernetes ...)
    res = dip.simulate_batch(..., executor=client.get_executor())

Every worker needs the same version of dip installed (``pip install .`` from this source tree
in the workers' environment: ``dip`` on PyPI is an unrelated project); the task sends only
the spec and a run range. Workers running the same dip version give a local run's numbers bit for bit (IEEE-754 arithmetic in a fixed order; if
their CPU or C library differ from yours, check a few runs one by one). A
``concurrent.futures.ProcessPoolExecutor`` works the same way on one machine (any start
method: the thread pools are rebuilt in a forked child).

Maps
----
:func:`region_of_attraction` runs a grid of initial angles ``(a1, a2)`` and says which starts
the controller (LQR, LQR + PID, or LQR through motors) recovers and how fast;
:func:`min_gear_ratio_map` and :func:`min_supply_map` find, per link mass, the smallest gear
ratio or supply voltage with which the motors hold the arm (a scan then bisection, all masses
in parallel). :func:`plot_region_of_attraction` and :func:`plot_holding_map` draw them
(matplotlib: ``pip install ".[plot]"`` from the source tree, or ``pip install matplotlib``);
``dip sweep roa|gear|supply`` writes both.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass
from typing import Any, Callable, Union

import numpy as np

from dip import _core
from dip._core import InvalidParameterError, Model, Motor, Pid
from dip.tuning import first_reachable_pid

__all__ = [
    "STATUS_NAMES",
    "HoldingMap",
    "RegionOfAttraction",
    "SweepInterrupted",
    "SweepResult",
    "min_gear_ratio_map",
    "min_supply_map",
    "plot_holding_map",
    "plot_region_of_attraction",
    "region_of_attraction",
    "run_chunk",
    "simulate_batch",
    "tuned_pid",
]

#: ``status`` codes: index -> name; -1 is a run that did not run (``done`` False). The core
#: owns the table (``dip._core.STATUS_NAMES``).
STATUS_NAMES: tuple[str, ...] = tuple(_core.STATUS_NAMES)

#: ``progress`` callbacks get ``(done, total)`` and may return False to stop.
Progress = Union[None, bool, Callable[[int, int], Any]]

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


def run_chunk(spec: dict, start: int, stop: int, threads: int | None = 1) -> dict:
    """Runs ``start..stop`` of ``spec`` here and returns its arrays: the task an executor runs.

    A plain module-level function of plain arguments, so any executor can pickle it.
    """
    return _core.run_batch(spec, start, stop, threads)


class _Reporter:
    """The progress callback and/or a tqdm bar."""

    def __init__(self, progress: Progress, total: int, desc: str = "dip sweep"):
        self.callback: Callable[[int, int], Any] | None = None
        self.bar = None
        self.done = 0
        self.total = total
        if progress is None or progress is True:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                if progress is True:
                    raise ImportError(
                        "progress=True needs tqdm: pip install tqdm "
                        '(or pip install ".[progress]" from the source tree)'
                    ) from None
                tqdm = None
            if tqdm is not None and (progress is True or _stderr_is_tty()):
                self.bar = tqdm(total=total, desc=desc, unit="run", file=sys.stderr)
        elif callable(progress):
            self.callback = progress
        elif progress is not False:
            raise TypeError(
                "progress must be None (a bar when possible), True, False or a callable "
                f"(done, total) -> bool | None, not {progress!r}"
            )

    def update(self, n: int) -> bool:
        """Counts ``n`` more runs done; False if the callback asked to stop."""
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        if self.callback is not None:
            return self.callback(self.done, self.total) is not False
        return True

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _stderr_is_tty() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


#: Memory a local chunk may hold in flight beyond its share of the result: the Rust runs' own
#: logs and the chunk's columns before they are copied into place.
_CHUNK_BYTES = 256 * 2**20
#: Runs per local chunk at most: each run in flight costs a few hundred bytes of summaries.
_CHUNK_RUNS = 65536


def _chunk_size(spec: dict, threads: int | None, executor: Executor | None) -> int:
    """Runs per chunk: about 0.3 s of work for the local pool (prompt progress and Ctrl-C),
    about 2 s per task for an executor (its overhead amortized), at least 16 tasks when
    there are enough runs; and never so many that a chunk's logs in flight pass
    ``_CHUNK_BYTES`` (or its runs ``_CHUNK_RUNS``), so that memory is bounded by the result."""
    runs, steps = spec["runs"], max(int(spec["n_steps"]), 1)
    if executor is None:
        n = threads or os.cpu_count() or 1
        size = max(4 * n, math.ceil(3e6 * n / steps))
        size = min(size, _CHUNK_RUNS)
    else:
        size = min(math.ceil(2e7 / steps), math.ceil(runs / 16))
    if spec["log_every"] is not None:
        # A run's log in Rust (t, x, u, torque: 9 values a sample) and in its chunk's columns
        # (t, x, u: 7) before it reaches the result.
        per_run = 16 * 8 * int(spec["samples"])
        size = min(size, _CHUNK_BYTES // per_run)
    return max(1, min(size, runs))


def _run(
    spec: dict,
    threads: int | None,
    chunk_size: int | None,
    progress: Progress,
    executor: Executor | None,
) -> SweepResult:
    runs = spec["runs"]
    flat = _allocate(spec)
    result = _result(spec, flat)
    if chunk_size is None:
        chunk_size = _chunk_size(spec, threads, executor)
    elif not (isinstance(chunk_size, (int, np.integer)) and chunk_size >= 1):
        raise InvalidParameterError(
            f"invalid chunk_size = {chunk_size!r}: expected an integer >= 1"
        )
    chunks = [(a, min(a + chunk_size, runs)) for a in range(0, runs, chunk_size)]
    reporter = _Reporter(progress, runs)
    try:
        if executor is None:
            for a, b in chunks:
                view = {k: v[a:b] for k, v in flat.items()}
                _core.run_batch(spec, a, b, threads, view)
                if not reporter.update(b - a):
                    break
        else:
            _run_on(executor, spec, chunks, threads, flat, reporter)
    except KeyboardInterrupt as e:
        raise SweepInterrupted(result) from e
    except Exception as e:
        try:
            e.sweep_result = result  # type: ignore[attr-defined]
        except AttributeError:
            pass
        raise
    finally:
        reporter.close()
    return result


def _run_on(
    executor: Executor,
    spec: dict,
    chunks: list[tuple[int, int]],
    threads: int | None,
    flat: dict[str, np.ndarray],
    reporter: _Reporter,
) -> None:
    """Submits every chunk, stores each as it comes back; on any way out, keeps every chunk
    that finished and cancels the others."""
    task_threads = 1 if threads is None else threads
    futures = {executor.submit(run_chunk, spec, a, b, task_threads): (a, b) for a, b in chunks}
    stored = set()
    try:
        for f in as_completed(futures):
            a, b = futures[f]
            _store(flat, a, b, f.result())
            stored.add(f)
            if not reporter.update(b - a):
                break
    finally:
        for f, (a, b) in futures.items():
            if f in stored:
                continue
            if f.done() and not f.cancelled() and f.exception() is None:
                _store(flat, a, b, f.result())
            else:
                f.cancel()


def simulate_batch(
    model: Model | Sequence[Model] | np.ndarray | None,
    x0: Any,
    t_end: float,
    dt: float,
    K: Any = None,
    control_dt: Any = None,
    u_max: Any = None,
    angle_limit: float | None = None,
    x_ref: Any = None,
    u_ref: Any = None,
    log_every: int | None = None,
    input: str = "generalized",
    pid: Pid | tuple[Pid, Pid] | None = None,
    motors: Motor | tuple[Motor, Motor] | None = None,
    i0: Any = None,
    *,
    q: Any = None,
    r: Any = None,
    m1: Any = None,
    m2: Any = None,
    l1: Any = None,
    l2: Any = None,
    gear: Any = None,
    v_max: Any = None,
    settle_tol: float = 1e-3,
    simd: str = "auto",
    threads: int | None = None,
    chunk_size: int | None = None,
    progress: Progress = None,
    executor: Executor | None = None,
) -> SweepResult:
    """Many closed-loop runs at once: :func:`dip.simulate` over arrays of arguments.

    Parameters
    ----------
    model : Model, array of Models, or None
        The links; an array (any shape) sweeps them. None: uniform rods, from ``m1, m2, l1,
        l2`` when given (defaults 0.5 kg, 0.5 kg, 1 m, 1 m), else ``Model.uniform_rods()``.
    x0 : array (..., 4)
        Initial states.
    t_end, dt : float
        As in :func:`dip.simulate`, the same for every run.
    K : array (..., 2, 4), optional
        Gains; None designs one per run by LQR with weights ``q``, ``r``.
    control_dt : float or array (...), optional
        Controller period per run (a multiple of ``dt``; None: every plant step).
    u_max, angle_limit, x_ref, u_ref, input, pid, motors, i0
        As in :func:`dip.simulate`, the same for every run.
    log_every : int, optional
        Keep trajectories decimated to every ``log_every`` plant steps (and each run's last
        sample); None keeps none (memory: a few numbers per run).
    q : array (..., 4), optional
        ``diag(Q)``: LQR design weights (when ``K`` is None) and the cost's; default (1, 0, 1, 0).
    r : array (..., 2), optional
        ``diag(R)``, as ``q``; default (1, 1).
    m1, m2, l1, l2 : array (...), optional
        Uniform-rod links per run (``model`` must then be None).
    gear, v_max : array (...), optional
        Gear ratio and supply limit of both motors per run (need ``motors``).
    settle_tol : float
        The settling threshold of ``settle_time``.
    simd : str
        How runs of bare links (with or without PID) share vector lanes, in lock-step
        groups of eight (four with SSE2), one run per lane; the results are the same bits
        either way. ``"auto"``: the widest instruction set of the CPU (:func:`dip.simd_isa`);
        ``"avx512"``, ``"avx2"`` or ``"sse2"`` to choose one (an error if the CPU lacks it);
        ``"off"``: one run at a time. Runs with motors always run one at a time.
    threads : int, optional
        Threads (None: all cores; with an executor, threads per task, default 1).
    chunk_size : int, optional
        Runs per chunk (between progress reports; per executor task). Default: about 0.3 s of
        work locally, about 2 s per executor task.
    progress : None, bool or callable
        None: a tqdm bar if tqdm is installed and stderr is a terminal; True: a tqdm bar;
        False: nothing; a callable ``progress(done, total)`` is called after each chunk and
        stops the sweep by returning False.
    executor : concurrent.futures.Executor, optional
        Where the chunks run (a process pool, ``distributed.Client.get_executor()``); None:
        here, on a Rust thread pool.

    Returns
    -------
    SweepResult

    Raises
    ------
    dip.ShapeError
        Batch shapes that do not broadcast (the message names the two arguments).
    SweepInterrupted
        On Ctrl-C; ``.result`` holds what finished.
    """
    _check_executor(executor)
    spec = _core.batch_spec(
        model=model,
        x0=x0,
        t_end=t_end,
        dt=dt,
        K=K,
        control_dt=control_dt,
        u_max=u_max,
        angle_limit=angle_limit,
        x_ref=x_ref,
        u_ref=u_ref,
        log_every=log_every,
        input=input,
        pid=pid,
        motors=motors,
        i0=i0,
        q=q,
        r=r,
        m1=m1,
        m2=m2,
        l1=l1,
        l2=l2,
        gear=gear,
        v_max=v_max,
        settle_tol=settle_tol,
        simd=simd,
    )
    return _run(spec, threads, chunk_size, progress, executor)


# ----------------------------------------------------------------------------- maps

_CONTROLLERS = ("lqr", "lqr+pid", "motors")


def tuned_pid(model: Model, K: Any = None, q: Any = None, r: Any = None) -> tuple[Pid, Pid]:
    """The PID pair of the paper's "LQR + PID" loop (Fig. 7): what :func:`dip.tune_pid` gives
    at the first reachable target of :data:`dip.tuning.PID_TARGETS` in front of the LQR gain
    ``K`` (default: designed with ``q``, ``r`` on ``model.linearize()``)."""
    if K is None:
        # The batch's own design, so that bad weights are named q and r as passed here.
        K = _core._design_lqr(model, q, r)
    pid, _target = first_reachable_pid(model.linearize(), _core._as_float_array(K, "K"))
    if pid is None:
        raise InvalidParameterError(
            "invalid pid = None: the PID tuner reaches none of its targets for this loop; "
            "pass pid= (a dip.Pid or a pair)"
        )
    return pid


@dataclass(eq=False, repr=False)
class RegionOfAttraction(_ValueEquality):
    """Which initial angles ``(a1[i], a2[j])`` (rates zero) a controller recovers.

    ``recovered[i, j]``: the run completed and settled (``settle_time`` finite);
    ``fell[i, j]``: it passed the angle limit (or diverged). ``result`` is the whole
    :class:`SweepResult` (batch shape ``(len(a1), len(a2))``); ``model`` the links swept.
    Equality and pickling as :class:`SweepResult`.
    """

    a1: np.ndarray
    a2: np.ndarray
    recovered: np.ndarray
    fell: np.ndarray
    settle_time: np.ndarray
    controller: str
    result: SweepResult
    model: Model | None = None

    @property
    def fraction_recovered(self) -> float:
        """The share of the grid's starts that the controller recovers."""
        return float(np.mean(self.recovered))

    def __repr__(self) -> str:
        return (
            f"RegionOfAttraction(controller={self.controller!r}, "
            f"grid={_grid(self.recovered.shape)}, a1={_span(self.a1)}, a2={_span(self.a2)}, "
            f"recovered={100 * self.fraction_recovered:.1f}%, "
            f"fell={100 * float(np.mean(self.fell)):.1f}%, "
            f"done={int(np.sum(self.result.done))}/{self.result.runs})"
        )


def _angles(a: Any, name: str) -> np.ndarray:
    """A 1-D array of finite initial angles, every failure named ``name`` (``a1[3]``), not
    ``x0``, which they become."""
    a = _core._as_float_array(a, name)
    if a.ndim != 1:
        raise _core.ShapeError(f"{name} has shape {a.shape}: expected a 1-D array of angles")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        i = int(bad[0])
        raise InvalidParameterError(f"invalid {name}[{i}] = {a[i]}: expected a finite angle, rad")
    return a


def _check_executor(executor: Any) -> None:
    """Refuses, naming it, an ``executor`` that cannot take tasks."""
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(
            "executor must be an object with a submit method (a "
            "concurrent.futures.Executor, or a Dask Client's get_executor()), not "
            f"{type(executor).__name__}"
        )


def region_of_attraction(
    model: Model | None = None,
    a1: Any = None,
    a2: Any = None,
    *,
    controller: str = "lqr",
    K: Any = None,
    q: Any = None,
    r: Any = None,
    pid: Pid | tuple[Pid, Pid] | None = None,
    motors: Motor | tuple[Motor, Motor] | None = None,
    t_end: float = 10.0,
    dt: float | None = None,
    control_dt: float | None = None,
    u_max: Any = None,
    angle_limit: float = np.pi / 2,
    settle_tol: float = 1e-2,
    threads: int | None = None,
    chunk_size: int | None = None,
    progress: Progress = None,
    executor: Executor | None = None,
) -> RegionOfAttraction:
    """The region of attraction over a grid of initial angles: which starts the loop recovers
    (settles within ``settle_tol`` by ``t_end``), and how fast.

    Parameters
    ----------
    model : Model, optional
        Default ``Model.uniform_rods()``.
    a1, a2 : 1-D arrays, optional
        Initial angles, rad (rates zero); default 41 points in [-1.5, 1.5].
    controller : "lqr", "lqr+pid" or "motors"
        LQR on the links (weights ``q``, ``r``, or the gain ``K``); the same plus a PID per
        joint (``pid``, default :func:`tuned_pid`); or LQR designed with the motors folded
        in, through the motors (``motors``, default the maxon RE 25 + GP 32 A; joint torques;
        ``pid`` optional).
    K, q, r
        The gain, or the LQR weights (diagonals of Q and R, default (1, 0, 1, 0) and (1, 1)).
    pid : Pid or (Pid, Pid), optional
        With "lqr+pid", default :func:`tuned_pid` (the paper's Fig. 7 loop).
    t_end : float
        Run length, s (default 10 s, the paper's Fig. 7 window).
    dt, control_dt : float, optional
        Plant step and controller period; default 1e-3 s and every step, or with motors
        1e-4 s and 1e-3 s.
    u_max : float or (2,), optional
        Torque limit (none by default).
    angle_limit : float
        A run whose angle passes this has fallen, rad (default pi/2: below horizontal).
    settle_tol : float
        Recovered means ``|x - x_ref| < settle_tol`` from some time on, to ``t_end``.
    threads, chunk_size, progress, executor
        As in :func:`simulate_batch`.
    """
    if controller not in _CONTROLLERS:
        raise InvalidParameterError(
            f"invalid controller = {controller!r}: expected one of {', '.join(_CONTROLLERS)}"
        )
    if controller == "lqr" and pid is not None:
        raise InvalidParameterError(
            'invalid pid = given: expected None with controller="lqr" (use "lqr+pid")'
        )
    if controller != "motors" and motors is not None:
        raise InvalidParameterError(
            'invalid motors = given: expected None unless controller="motors"'
        )
    _check_executor(executor)
    model = Model.uniform_rods() if model is None else model
    a1 = np.linspace(-1.5, 1.5, 41) if a1 is None else _angles(a1, "a1")
    a2 = np.linspace(-1.5, 1.5, 41) if a2 is None else _angles(a2, "a2")
    x0 = np.zeros((a1.size, a2.size, 4))
    x0[..., 0] = a1[:, None]
    x0[..., 2] = a2[None, :]
    input = "generalized"
    if controller == "motors":
        motors = Motor.maxon_re25_gp32a() if motors is None else motors
        input = "joint"
        dt = 1e-4 if dt is None else dt
        control_dt = 1e-3 if control_dt is None else control_dt
    if controller == "lqr+pid" and pid is None:
        pid = tuned_pid(model, K, q, r)
    dt = 1e-3 if dt is None else dt

    def region(res: SweepResult) -> RegionOfAttraction:
        return RegionOfAttraction(
            a1=a1,
            a2=a2,
            recovered=res.done & (res.status == 0) & np.isfinite(res.settle_time),
            fell=res.done & ((res.status == 1) | (res.status == 2)),
            settle_time=res.settle_time,
            controller=controller,
            result=res,
            model=model,
        )

    try:
        res = simulate_batch(
            model,
            x0,
            t_end,
            dt,
            K=K,
            control_dt=control_dt,
            u_max=u_max,
            angle_limit=angle_limit,
            input=input,
            pid=pid,
            motors=motors,
            q=q,
            r=r,
            settle_tol=settle_tol,
            threads=threads,
            chunk_size=chunk_size,
            progress=progress,
            executor=executor,
        )
    except SweepInterrupted as e:
        # Re-raised with the map of what finished, so callers (the CLI) find the same type
        # in ``.result`` as a completed call returns.
        raise SweepInterrupted(region(e.result), str(e)) from e
    return region(res)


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
        res = simulate_batch(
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


# ----------------------------------------------------------------------------- plots

#: How to get matplotlib, for the messages of everything that draws. ``dip`` on PyPI is an
#: unrelated project, so the extra is named by the source tree, never as ``dip[plot]``.
PLOT_HINT = 'pip install ".[plot]" from the dip source tree, or pip install matplotlib'


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(f"plotting needs matplotlib: {PLOT_HINT}") from None
    return plt


def _cell_edges(centers: np.ndarray) -> np.ndarray:
    """Cell boundaries around grid points: midpoints between neighbours, half a spacing
    beyond the ends (what ``pcolormesh(shading="nearest")`` draws), so the colour cells and
    the hatching share one set of edges."""
    c = np.asarray(centers, dtype=float)
    if c.size == 1:
        half = 0.5 if c[0] == 0 else 0.5 * abs(c[0])
        return np.array([c[0] - half, c[0] + half])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate(([c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]))


def _model_label(model: Model | None) -> str:
    if model is None:
        return "model not recorded"
    # The repr leads with the constructor ("Model.paper", "Model.uniform_rods(m1=...)"),
    # then the lumped coefficients, which say little in a title.
    return repr(model).split(" [", 1)[0]


def _limit_label(u_max: Any) -> str:
    if u_max is None:
        return "none"
    u = np.atleast_1d(np.asarray(u_max, dtype=float))
    if np.all(np.isinf(u)):
        return "none"
    if np.all(u == u[0]):
        return f"{u[0]:g} N m"
    return "[" + ", ".join(f"{v:g}" for v in u) + "] N m"


def plot_region_of_attraction(roa: RegionOfAttraction, ax=None):
    """Heat map of the settle time over the initial angles; starts not recovered in grey,
    starts that fell hatched (one hatched rectangle per run of fallen cells, on the cell
    edges), runs not done (an interrupted sweep) white. The title names the model, the
    controller, the torque limit and the run length. Returns the matplotlib Axes."""
    from matplotlib.patches import Rectangle

    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 5.6), layout="constrained")
    x_edges, y_edges = _cell_edges(roa.a2), _cell_edges(roa.a1)
    done = np.asarray(roa.result.done)
    ax.set_facecolor("0.8")
    data = np.ma.masked_where(~roa.recovered, roa.settle_time)
    mesh = ax.pcolormesh(x_edges, y_edges, data, shading="flat", cmap="viridis")
    if not done.all():
        from matplotlib.colors import ListedColormap

        not_run = np.ma.masked_where(done, np.ones(done.shape))
        ax.pcolormesh(x_edges, y_edges, not_run, shading="flat", cmap=ListedColormap(["white"]))
    # Row by row, each run of consecutive fallen cells becomes one rectangle on the cell
    # edges (contour hatching interpolates between cell centres and misses the cells).
    fell = np.asarray(roa.fell, dtype=bool)
    for i in range(fell.shape[0]):
        row = np.concatenate(([False], fell[i], [False]))
        starts = np.nonzero(row[1:] & ~row[:-1])[0]
        stops = np.nonzero(~row[1:] & row[:-1])[0]
        for j0, j1 in zip(starts, stops):
            ax.add_patch(
                Rectangle(
                    (x_edges[j0], y_edges[i]),
                    x_edges[j1] - x_edges[j0],
                    y_edges[i + 1] - y_edges[i],
                    fill=False,
                    hatch="xx",
                    edgecolor="0.25",
                    linewidth=0.0,
                )
            )
    ax.set_xlim(x_edges[0], x_edges[-1])
    ax.set_ylim(y_edges[0], y_edges[-1])
    ax.figure.colorbar(mesh, ax=ax, label="settle time, s")
    ax.set_xlabel("a2(0), rad")
    ax.set_ylabel("a1(0), rad")
    spec = roa.result.spec
    runs = f"{int(done.sum())} of {done.size} runs" if not done.all() else f"{done.size} runs"
    # of the runs done: an interrupted map's unrun cells are no verdict
    share = np.sum(roa.recovered) / max(int(done.sum()), 1)
    ax.set_title(
        f"region of attraction: {_model_label(roa.model)}, {roa.controller}\n"
        f"u_max {_limit_label(spec.get('u_max'))}, t_end {spec['t_end']:g} s, {runs}: "
        f"{100 * share:.0f}% recovered\n"
        "(grey: not recovered; hatched: fell" + ("; white: not run)" if not done.all() else ")"),
        fontsize=9,
    )
    return ax


def plot_holding_map(hm: HoldingMap, ax=None):
    """The smallest gear ratio or supply over the masses: a line for one axis of masses, a
    heat map over ``(m2, m1)`` for a grid. Returns the matplotlib Axes."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8), layout="constrained")
    label = "smallest gear ratio" if hm.vary == "gear" else "smallest supply voltage, V"
    if hm.value.ndim <= 1:
        mass = np.atleast_1d(hm.m1)
        same = np.array_equal(hm.m1, hm.m2)
        ax.plot(mass, np.atleast_1d(hm.value), "o-")
        ax.set_xlabel("m1 = m2, kg" if same else "m1, kg")
        ax.set_ylabel(label)
        if np.any(np.isfinite(hm.value)):
            from matplotlib.ticker import FormatStrFormatter

            ax.set_yscale("log")
            # plain numbers (20, not 2 x 10^1) on a scale that spans a decade or two
            ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
            ax.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
        ax.grid(True, which="both", alpha=0.3)
    elif hm.value.ndim == 2:
        mesh = ax.pcolormesh(hm.m2[0, :], hm.m1[:, 0], hm.value, shading="nearest")
        ax.figure.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel("m2, kg")
        ax.set_ylabel("m1, kg")
    else:
        raise _core.ShapeError(f"plot_holding_map draws 1-D or 2-D maps, not {hm.value.shape}")
    missing = "gaps: nothing in the range holds" + (
        "; some masses not done (interrupted)" if not np.all(hm.done) else ""
    )
    ax.set_title(
        f"{label}\nuniform rods l1 = {hm.l1:g} m, l2 = {hm.l2:g} m ({missing})", fontsize=10
    )
    return ax
