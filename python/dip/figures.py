"""PNG figures of the paper's Figs. 6-8 (needs matplotlib: ``pip install ".[plot]"`` from
the source tree, or ``pip install matplotlib``)."""

from __future__ import annotations

import io

from dip.experiments import Series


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


def _angles(ax, s: Series, style: str = "-") -> None:
    ax.plot(s.t, s.a1, style, label=f"a1, {s.label}")
    ax.plot(s.t, s.a2, style, label=f"a2, {s.label}")


def fig6(runs: dict[str, tuple[Series, Series]]) -> bytes:
    """Open loop under M1 = M2 = 1 N m: linear (log scale, as in the paper) and nonlinear."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(runs), figsize=(11, 7), squeeze=False)
    for col, (name, (linear, nonlinear)) in enumerate(runs.items()):
        ax = axes[0][col]
        ax.semilogy(linear.t, abs(linear.a1), label="|a1|")
        ax.semilogy(linear.t, abs(linear.a2), label="|a2|")
        ax.set_title(f"{name}: linear model")
        ax.set_ylabel("angle, rad")
        ax.legend()
        ax = axes[1][col]
        _angles(ax, nonlinear)
        ax.set_title(f"{name}: nonlinear model (falls and tumbles)")
        ax.set_xlabel("t, s")
        ax.set_ylabel("angle, rad")
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 6: open loop, step inputs M1 = M2 = 1 N m")
    fig.tight_layout()
    return _png(fig)


def fig7(runs: dict[str, Series]) -> bytes:
    """LQR + PID on the nonlinear model."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(11, 4), squeeze=False)
    for col, (name, s) in enumerate(runs.items()):
        ax = axes[0][col]
        _angles(ax, s)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_title(name)
        ax.set_xlabel("t, s")
        ax.set_ylabel("angle, rad")
        ax.legend()
    fig.suptitle("Fig. 7: LQR + PID, nonlinear model, from a1 = 0.1, a2 = -0.1 rad")
    fig.tight_layout()
    return _png(fig)


def fig8(runs: dict[str, list[Series]]) -> bytes:
    """LQR + PID through DC motors on 6 V: angles and voltages."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(runs), figsize=(11, 7), squeeze=False, sharex=True)
    for col, (name, series) in enumerate(runs.items()):
        ax, axv = axes[0][col], axes[1][col]
        for s, style in zip(series, ["-", "--"]):
            _angles(ax, s, style)
            if s.voltage is not None:
                axv.plot(s.t, s.voltage[:, 0], style, label=f"V1, {s.label}")
                axv.plot(s.t, s.voltage[:, 1], style, label=f"V2, {s.label}")
        ax.set_title(name)
        ax.set_ylabel("angle, rad")
        ax.set_ylim(-1.0, 1.0)
        ax.legend(fontsize=7)
        axv.set_xlabel("t, s")
        axv.set_ylabel("voltage, V")
        axv.legend(fontsize=7)
    fig.suptitle("Fig. 8: LQR + PID with DC motors in the loop (6 V supply)")
    fig.tight_layout()
    return _png(fig)
