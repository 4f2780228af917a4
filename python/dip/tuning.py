"""PID targets for an LQR loop: the ``(crossover, phase margin)`` pairs that the LQR + PID
loops of this package (and the paper reproduction) hand to :func:`dip.tune_pid`, tried in
order until one is reachable."""

from __future__ import annotations

from typing import Any

from dip._core import InvalidParameterError, LinearModel, Motor, Pid, tune_pid

#: Targets handed to the PID tuner for both joints, crossover (rad/s) and phase margin
#: (deg), tried in this order: the first one the tuner accepts for a set-up is used (the
#: reachable margins depend on the plant; the tuner says why it refuses one).
PID_TARGETS: tuple[tuple[float, float], ...] = (
    (2.0, 60.0),
    (2.0, 70.0),
    (1.0, 75.0),
    (5.0, 75.0),
)


def first_reachable_pid(
    lin: LinearModel,
    K: Any,
    motors: Motor | tuple[Motor, Motor] | None = None,
    targets: Any = None,
) -> tuple[tuple[Pid, Pid] | None, tuple[float, float] | None]:
    """``(pid_pair, (wc, pm))``: the PID pair :func:`dip.tune_pid` gives for the LQR loop of
    ``lin`` under gain ``K`` (and ``motors``) at the first of ``targets`` (default
    :data:`PID_TARGETS`) it can meet, or ``(None, None)`` when it meets none."""
    for wc, pm in PID_TARGETS if targets is None else targets:
        try:
            return tune_pid(lin, K, wc, pm=pm, motors=motors), (wc, pm)
        except InvalidParameterError:
            # An unreachable target: the next one may be.
            continue
    return None, None
