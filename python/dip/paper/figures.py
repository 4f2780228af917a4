"""PNG figures of the paper's Figs. 6-8 (needs matplotlib: ``pip install ".[plot]"`` from
the source tree, or ``pip install matplotlib``).

Each ``figN_axes`` draws the figure and returns the matplotlib Figure (what the tests
inspect); ``figN`` returns it as PNG bytes. Colours are the joint (C0: a1 / joint 1,
C1: a2 / joint 2) in every panel, so one legend per figure serves them all and no legend
sits on a trace.
"""

from __future__ import annotations

import io

import numpy as np

from dip.paper.experiments import Series

#: Fig. 6: the linear model counts as off once its angles differ from the nonlinear ones by
#: more than this fraction of them (``_FLOOR`` rad: below it both are ~0).
DIVERGENCE = 0.1
_FLOOR = 1e-2
JOINT_COLORS = ("C0", "C1")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    _pyplot().close(fig)
    return buf.getvalue()


def _joint_legend(fig, extra=()) -> None:
    """One legend for the figure, below the panels: the colours and ``extra`` handles."""
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=JOINT_COLORS[0], label="a1 / joint 1"),
        Line2D([], [], color=JOINT_COLORS[1], label="a2 / joint 2"),
        *extra,
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=9)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi), NaN where a wrap jumps, so a line is not drawn across."""
    w = (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi
    jump = np.abs(np.diff(w)) > np.pi
    out = w.copy()
    out[1:][jump] = np.nan
    return out


def divergence_time(linear: Series, nonlinear: Series) -> float | None:
    """First time the linear model's angles differ from the nonlinear ones by more than
    ``DIVERGENCE`` of the nonlinear angles (Euclidean norm of ``(a1, a2)``, both on the same
    time grid), or None."""
    n = min(linear.t.size, nonlinear.t.size)
    # On the angle vector (a1, a2): an angle that crosses zero would make its own relative
    # error spike where the two curves still lie on each other.
    diff = np.hypot(linear.a1[:n] - nonlinear.a1[:n], linear.a2[:n] - nonlinear.a2[:n])
    err = diff / np.maximum(np.hypot(nonlinear.a1[:n], nonlinear.a2[:n]), _FLOOR)
    off = np.nonzero(err > DIVERGENCE)[0]
    return float(linear.t[off[0]]) if off.size else None


def fig6_axes(runs: dict[str, tuple[Series, Series]]):
    """Open loop under M1 = M2 = 1 N m. Top: linear and nonlinear on the same axes while the
    angles are within +-pi/2 (the nonlinear model's first fall), the time where the linear
    model stops holding marked. Bottom: the nonlinear model over the whole run, angles
    wrapped to [-pi, pi); the linear angles there pass 1e30 rad, which the top panel says."""
    from matplotlib.lines import Line2D

    plt = _pyplot()
    fig, axes = plt.subplots(2, len(runs), figsize=(11, 8), squeeze=False, layout="constrained")
    lim = np.pi / 2
    for col, (name, (linear, nonlinear)) in enumerate(runs.items()):
        ax = axes[0][col]
        big = np.nonzero(
            (np.abs(linear.a1) > lim)
            | (np.abs(linear.a2) > lim)
            | (np.abs(nonlinear.a1) > lim)
            | (np.abs(nonlinear.a2) > lim)
        )[0]
        stop = big[0] + 1 if big.size else linear.t.size
        t_win = float(linear.t[stop - 1])
        for a_lin, a_nl, c in zip(
            (linear.a1, linear.a2), (nonlinear.a1, nonlinear.a2), JOINT_COLORS
        ):
            ax.plot(linear.t[:stop], a_lin[:stop], "--", color=c)
            ax.plot(nonlinear.t[:stop], a_nl[:stop], "-", color=c)
        t_off = divergence_time(linear, nonlinear)
        if t_off is not None and t_off <= t_win:
            ax.axvline(t_off, color="k", lw=0.8, ls=":")
            ax.annotate(
                f"linear off by > {DIVERGENCE:.0%}\nfrom t = {t_off:.2f} s",
                (t_off, -0.9 * lim),
                xytext=(4, 0),
                textcoords="offset points",
                fontsize=8,
            )
        ax.set_xlim(0.0, t_win)
        ax.set_ylim(-1.05 * lim, 1.05 * lim)
        ax.axhline(0.0, color="k", lw=0.4)
        end = max(abs(linear.a1[-1]), abs(linear.a2[-1]))
        ax.set_title(
            f"{name}: linear vs nonlinear while |a| < pi/2\n"
            f"(linear model at t = {linear.t[-1]:g} s: |a| = {end:.1e} rad)",
            fontsize=10,
        )
        ax.set_xlabel("t, s")
        ax.set_ylabel("angle, rad")
        ax = axes[1][col]
        ax.plot(nonlinear.t, wrap_angle(nonlinear.a1), color=JOINT_COLORS[0], lw=0.9)
        ax.plot(nonlinear.t, wrap_angle(nonlinear.a2), color=JOINT_COLORS[1], lw=0.9)
        ax.axvspan(0.0, t_win, color="0.9", zorder=0)
        ax.set_ylim(-np.pi, np.pi)
        ax.set_yticks(
            [-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi], ["-pi", "-pi/2", "0", "pi/2", "pi"]
        )
        ax.set_xlim(0.0, nonlinear.t[-1])
        ax.set_title(
            f"{name}: the nonlinear model falls and tumbles\n"
            "(angles wrapped; shaded: the window above)",
            fontsize=10,
        )
        ax.set_xlabel("t, s")
        ax.set_ylabel("angle (wrapped), rad")
    _joint_legend(
        fig,
        [
            Line2D([], [], color="k", ls="-", label="nonlinear model"),
            Line2D([], [], color="k", ls="--", label="linear model"),
        ],
    )
    fig.suptitle("Fig. 6: open loop from rest upright, step inputs M1 = M2 = 1 N m")
    return fig


def fig6(runs: dict[str, tuple[Series, Series]]) -> bytes:
    return _png(fig6_axes(runs))


def _target_text(s: Series) -> str:
    t = s.pid_target
    return (
        "LQR only (no PID target reachable)"
        if t is None
        else (f"LQR + PID (wc {t[0]:g} rad/s, pm {t[1]:g} deg)")
    )


def fig7_axes(runs: dict[str, Series]):
    """LQR + PID on the nonlinear model: angles, and the generalized torques applied."""
    plt = _pyplot()
    fig, axes = plt.subplots(
        2, len(runs), figsize=(11, 6.5), squeeze=False, sharex=True, layout="constrained"
    )
    for col, (name, s) in enumerate(runs.items()):
        ax, axu = axes[0][col], axes[1][col]
        ax.plot(s.t, s.a1, color=JOINT_COLORS[0])
        ax.plot(s.t, s.a2, color=JOINT_COLORS[1])
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_title(f"{name}\n{_target_text(s)}", fontsize=10)
        ax.set_ylabel("angle, rad")
        axu.plot(s.t, s.u[:, 0], color=JOINT_COLORS[0])
        axu.plot(s.t, s.u[:, 1], color=JOINT_COLORS[1])
        axu.axhline(0.0, color="k", lw=0.5)
        axu.set_ylabel("torque M1, M2 (generalized), N m")
        axu.set_xlabel("t, s")
        ax.tick_params(labelbottom=True)
        ax.set_xlabel("t, s")
    _joint_legend(fig)
    fig.suptitle("Fig. 7: LQR + PID, nonlinear model, from a1 = 0.1, a2 = -0.1 rad")
    return fig


def fig7(runs: dict[str, Series]) -> bytes:
    return _png(fig7_axes(runs))


def fell_text(s: Series) -> str | None:
    """ "fell: |a2| > 3.14 rad at t = 5.54 s" for a run stopped by its angle limit."""
    if s.status != "angle_limit":
        return None
    j = int(np.argmax([abs(s.a1[-1]), abs(s.a2[-1])]))
    return f"fell: |a{j + 1}| > {s.angle_limit:.3g} rad\nat t = {s.t[-1]:.2f} s (run stopped)"


def fig8_axes(runs: dict[str, list[Series]], v_max: float = 6.0):
    """LQR + PID through DC motors on a ``v_max`` supply: one column per model and motor,
    rows angles, joint torques, currents, voltages, each on its own scale; a run that fell
    is marked where it stopped."""
    from matplotlib.lines import Line2D

    plt = _pyplot()
    columns = [(name, s) for name, series in runs.items() for s in series]
    fig, axes = plt.subplots(
        4, len(columns), figsize=(4.0 * len(columns), 11), squeeze=False, sharex=True,
        layout="constrained",
    )  # fmt: skip
    rows = (
        ("angle, rad", lambda s: (s.a1, s.a2)),
        ("joint torque, N m", lambda s: (s.torque[:, 0], s.torque[:, 1])),
        ("current, A", lambda s: (s.current[:, 0], s.current[:, 1])),
        ("voltage, V", lambda s: (s.voltage[:, 0], s.voltage[:, 1])),
    )
    for col, (name, s) in enumerate(columns):
        for row, (ylabel, values) in enumerate(rows):
            ax = axes[row][col]
            for y, c in zip(values(s), JOINT_COLORS):
                ax.plot(s.t, y, color=c)
            ax.axhline(0.0, color="k", lw=0.4)
            ax.set_ylabel(ylabel)
            ax.set_xlabel("t, s")
            ax.tick_params(labelbottom=True)
            ax.set_xlim(0.0, 10.0)
        axv = axes[3][col]
        for v in (-v_max, v_max):
            axv.axhline(v, color="0.4", ls=":", lw=1.0)
        axv.set_ylim(-1.2 * v_max, 1.2 * v_max)
        ax = axes[0][col]
        fell = fell_text(s)
        if fell is not None:
            for v in (-s.angle_limit, s.angle_limit):
                ax.axhline(v, color="C3", ls=":", lw=1.0)
            ax.set_ylim(-1.1 * s.angle_limit, 1.1 * s.angle_limit)
            for a in axes[:, col]:
                a.axvline(s.t[-1], color="C3", lw=0.8)
            ax.annotate(fell, (s.t[-1], 0.0), xytext=(-6, -30), textcoords="offset points",
                        ha="right", fontsize=8, color="C3",
                        bbox={"fc": "white", "ec": "C3", "lw": 0.5})  # fmt: skip
        ax.set_title(f"{name}\n{s.label}\n{_target_text(s)}", fontsize=9)
    _joint_legend(
        fig,
        [
            Line2D([], [], color="0.4", ls=":", label=f"supply +-{v_max:g} V"),
            Line2D([], [], color="C3", ls=":", label="angle limit"),
            Line2D([], [], color="C3", lw=0.8, label="run stopped (fell)"),
        ],
    )
    fig.suptitle(f"Fig. 8: LQR + PID with DC motors in the loop ({v_max:g} V supply)")
    return fig


def fig8(runs: dict[str, list[Series]]) -> bytes:
    return _png(fig8_axes(runs))
