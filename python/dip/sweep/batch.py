"""The batch engine: :func:`simulate_batch` splits a batch into chunks and runs them here (on
the Rust thread pool) or on an executor (:func:`run_chunk` is the task it submits)."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, as_completed
from typing import Any

import numpy as np

from dip import _core
from dip._core import InvalidParameterError, Lqr, Model, Motor, Pid, Schedule, Sum, SwingUp
from dip.sweep.progress import Progress, _Reporter
from dip.sweep.result import SweepInterrupted, SweepResult, _allocate, _result, _store


def run_chunk(spec: dict, start: int, stop: int, threads: int | None = 1) -> dict:
    """Runs ``start..stop`` of ``spec`` here and returns its arrays: the task an executor runs.

    A plain module-level function of plain arguments, so any executor can pickle it.
    """
    return _core.run_batch(spec, start, stop, threads)


def _check_executor(executor: Any) -> None:
    """Refuses, naming it, an ``executor`` that cannot take tasks."""
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(
            "executor must be an object with a submit method (a "
            "concurrent.futures.Executor, or a Dask Client's get_executor()), not "
            f"{type(executor).__name__}"
        )


def _check_chunk_size(chunk_size: Any) -> None:
    """Refuses, naming it, a ``chunk_size`` that is not None or an integer >= 1."""
    if chunk_size is not None and not (
        isinstance(chunk_size, (int, np.integer)) and chunk_size >= 1
    ):
        raise InvalidParameterError(
            f"invalid chunk_size = {chunk_size!r}: expected an integer >= 1"
        )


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
        size = max(4 * n, math.ceil(1e7 * n / steps))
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
    _check_chunk_size(chunk_size)
    if chunk_size is None:
        chunk_size = _chunk_size(spec, threads, executor)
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

            def store(a: int, b: int, got: dict) -> None:
                _store(flat, a, b, got)

            _run_on(executor, run_chunk, spec, chunks, threads, store, reporter)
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
    task: Callable[[dict, int, int, int], dict],
    spec: dict,
    chunks: list[tuple[int, int]],
    threads: int | None,
    store: Callable[[int, int, dict], None],
    reporter: _Reporter,
) -> None:
    """Submits ``task(spec, a, b, threads)`` for every chunk ``(a, b)``, stores each result as
    it comes back; on any way out, keeps every chunk that finished and cancels the others."""
    task_threads = 1 if threads is None else threads
    futures = {executor.submit(task, spec, a, b, task_threads): (a, b) for a, b in chunks}
    stored = set()
    try:
        for f in as_completed(futures):
            a, b = futures[f]
            store(a, b, f.result())
            stored.add(f)
            if not reporter.update(b - a):
                break
    finally:
        for f, (a, b) in futures.items():
            if f in stored:
                continue
            if f.done() and not f.cancelled() and f.exception() is None:
                store(a, b, f.result())
            else:
                f.cancel()


def simulate_batch(
    model: Model | Sequence[Model] | np.ndarray | None,
    x0: Any,
    t_end: float,
    dt: float,
    *,
    K: Any = None,
    control_dt: Any = None,
    u_max: Any = None,
    angle_limit: float | None = None,
    x_ref: Any = None,
    u_ref: Any = None,
    log_every: int | None = None,
    input: str | None = None,
    pid: Pid | tuple[Pid, Pid] | None = None,
    motors: Motor | tuple[Motor, Motor] | None = None,
    i0: Any = None,
    q: Any = None,
    r: Any = None,
    m1: Any = None,
    m2: Any = None,
    l1: Any = None,
    l2: Any = None,
    n: Any = None,
    v_max: Any = None,
    settle_tol: float = 1e-3,
    simd: str = "auto",
    threads: int | None = None,
    chunk_size: int | None = None,
    progress: Progress = None,
    executor: Executor | None = None,
    controller: Lqr | Schedule | Sum | SwingUp | None = None,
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
        As in :func:`dip.simulate`, the same for every run (``input`` None: each run's model's
        own inputs).
    log_every : int, optional
        Keep trajectories decimated to every ``log_every`` plant steps (and each run's last
        sample); None keeps none (memory: a few numbers per run).
    q : array (..., 4), optional
        ``diag(Q)``: LQR design weights (when ``K`` is None) and the cost's; default (1, 0, 1, 0).
    r : array (..., 2), optional
        ``diag(R)``, as ``q``; default (1, 1).
    m1, m2, l1, l2 : array (...), optional
        Uniform-rod links per run (``model`` must then be None).
    n, v_max : array (...), optional
        Gear ratio and supply limit of both motors per run (need ``motors``), as the
        :class:`dip.Motor` fields of those names.
    settle_tol : float
        The settling threshold of ``settle_time``.
    simd : str
        How runs share vector lanes, in lock-step groups of eight (four with SSE2), one
        run per lane, with or without motors and PID; the results are the same bits
        either way. ``"auto"``: the widest instruction set of the CPU (:func:`dip.simd_isa`);
        ``"avx512"``, ``"avx2"`` or ``"sse2"`` to choose one (an error if the CPU lacks it);
        ``"off"``: one run at a time.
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
    controller : Lqr, Schedule, Sum or SwingUp, optional
        What drives every run, instead of ``K``, ``x_ref``, ``u_ref`` and ``pid`` (giving
        both is an error; ``q``, ``r`` then only weigh the cost). One object drives every run
        alike, in vector lanes too. A callable is refused: it runs one run at a time under
        the GIL and cannot travel to an executor; call :func:`dip.simulate` per run. Without
        an ``Lqr`` in it, the ``K`` column is NaN; a ``SwingUp``'s is its catch's gain.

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
        n=n,
        v_max=v_max,
        settle_tol=settle_tol,
        simd=simd,
        controller=controller,
    )
    return _run(spec, threads, chunk_size, progress, executor)
