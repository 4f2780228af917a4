"""The numbers the source paper prints, and the same numbers computed by dip.

The printed values are kept as strings so that their number of digits is known: a computed
value *matches* when it rounds to the printed one at the printed number of decimals.
Sections 2 and 3 of the paper (linear model, poles, controllability, transfer functions,
LQR gain, closed loop). The paper's Q = C^T C and R = I.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dip._core import Model, Motor, lqr

#: Why the printed closed-loop characteristic polynomial is flagged (shared/PAPER.md, 3).
CLOSED_LOOP_NOTE = (
    "print is off: recomputed from the printed A, B it is 22.536, 180.36, 598.66, 707.97; "
    "the print agrees to ~4 significant digits (relative error <= 5e-4), rounding K does not "
    "explain it"
)


@dataclass(frozen=True)
class Printed:
    """One printed number: a key into :func:`linear_analysis`, a label, the printed text."""

    key: str
    label: str
    text: str
    note: str | None = None
    #: For a number the paper is known to print inexactly: the relative error allowed.
    rel_tol: float | None = None
    #: False for a printed value the reproduction cannot keep (the note says why).
    expected: bool = True

    @property
    def value(self) -> float:
        return float(self.text)

    @property
    def half_unit(self) -> float:
        """Half a unit in the last printed digit (``2.18e-5``: 0.005e-5)."""
        mantissa, _, exponent = self.text.lower().partition("e")
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        return 0.5 * 10.0 ** (int(exponent or 0) - decimals)

    def matches(self, computed: float) -> bool:
        """True when ``computed`` rounds to the printed value at the printed digits, or for
        a flagged number, when it is within ``rel_tol`` of the print."""
        if self.rel_tol is not None:
            return abs(computed - self.value) <= self.rel_tol * abs(self.value)
        half_unit = self.half_unit
        # 1e-9 of slack for binary rounding of values that sit exactly on a half unit.
        return abs(computed - self.value) <= half_unit * (1 + 1e-9)


def _entries() -> list[Printed]:
    rows = [
        Printed("A[1,0]", "A[1,0]", "44.145"),
        Printed("A[1,2]", "A[1,2]", "-14.715"),
        Printed("A[3,0]", "A[3,0]", "-44.145"),
        Printed("A[3,2]", "A[3,2]", "29.43"),
        Printed("B[1,0]", "B[1,0]", "6"),
        Printed("B[1,1]", "B[1,1]", "-6"),
        Printed("B[3,0]", "B[3,0]", "-6"),
        Printed("B[3,1]", "B[3,1]", "12"),
    ]
    for i, p in enumerate(["-7.9571", "-3.2031", "3.2031", "7.9571"]):
        rows.append(Printed(f"pole[{i}]", f"open-loop pole {i + 1}", p))
    rows.append(Printed("ctrb_rank", "controllability rank", "4"))
    rows += [
        Printed("den[2]", "open-loop den, s^2", "-73.575"),
        Printed("den[4]", "open-loop den, s^0", "649.6"),
        Printed("num[0,0][2]", "a1/M1 num, s^2", "6"),
        Printed("num[0,0][4]", "a1/M1 num, s^0", "-88.29"),
        Printed("num[1,0][2]", "a2/M1 num, s^2", "-6"),
        Printed("num[0,1][2]", "a1/M2 num, s^2", "-6"),
        Printed("num[1,1][2]", "a2/M2 num, s^2", "12"),
        Printed("num[1,1][4]", "a2/M2 num, s^0", "-264.87"),
    ]
    k = [["14.0666", "2.8816", "1.1348", "1.0010"], ["-3.1814", "0.1161", "4.8456", "0.9957"]]
    for i in range(2):
        for j in range(4):
            rows.append(Printed(f"K[{i},{j}]", f"LQR K[{i},{j}]", k[i][j]))
    for power, text in zip([3, 2, 1, 0], ["22.545", "180.45", "598.75", "708"]):
        rows.append(
            Printed(
                f"cl_den[{4 - power}]",
                f"closed-loop den, s^{power}",
                text,
                CLOSED_LOOP_NOTE,
                rel_tol=5e-4,
            )
        )
    cl_num = {
        (0, 0, "a1/M1"): ["6", "35.85", "86.15"],
        (1, 0, "a2/M1"): ["-6", "-4.179", "114.5"],
        (0, 1, "a1/M2"): ["-6", "-36.04", "-40.85"],
        (1, 1, "a2/M2"): ["12", "103.7", "241.5"],
    }
    for (i, j, name), texts in cl_num.items():
        for power, text in zip([2, 1, 0], texts):
            rows.append(
                Printed(f"cl_num[{i},{j}][{4 - power}]", f"closed-loop {name} num, s^{power}", text)
            )
    return rows


MOTOR_NOTE = (
    "no resistance fits both the printed B and the printed L: the preset keeps L, km, kb, "
    "takes J = a2/L and solves R and B from the printed transfer function, whose three "
    "coefficients then round to the print (Motor.paper docs; the print points to R = 2.22 "
    "with a typo 27 for 20 in a0)"
)


def _motor_entries() -> list[Printed]:
    return [
        Printed("motor.L", "motor L, H", "0.000121"),
        Printed("motor.km", "motor km, N m/A", "0.00449"),
        Printed("motor.kb", "motor kb, V s/rad", "0.00448"),
        Printed("motor.J", "motor J, kg m^2", "2.18e-5"),
        Printed("motor.B", "motor B, N m s/rad", "9.0946", MOTOR_NOTE, expected=False),
        Printed("motor.R", "motor R, Ohm (about)", "2.99", MOTOR_NOTE, expected=False),
        Printed("motor.v_max", "supply, V", "6"),
        Printed("motor_tf.num", "motor speed/voltage TF num", "0.00449"),
        Printed("motor_tf.den[0]", "motor TF den, s^2", "2.637852e-9"),
        Printed("motor_tf.den[1]", "motor TF den, s^1", "0.0011488426"),
        Printed("motor_tf.den[2]", "motor TF den, s^0", "27.190012"),
    ]


#: Every number the paper prints (sections 2-4), in the paper's order.
PRINTED: list[Printed] = _entries() + _motor_entries()


def motor_analysis(motor: Motor) -> dict[str, float]:
    """The printed motor numbers, computed for ``motor``."""
    num, den = motor.speed_tf()
    out = {
        "motor.L": motor.L,
        "motor.km": motor.km,
        "motor.kb": motor.kb,
        "motor.J": motor.J,
        "motor.B": motor.B,
        "motor.R": motor.R,
        "motor.v_max": motor.v_max,
        "motor_tf.num": num[0],
    }
    for k, c in enumerate(den):
        out[f"motor_tf.den[{k}]"] = c
    return out


def linear_analysis(model: Model) -> dict[str, float]:
    """Everything the paper prints in sections 2-3, computed for ``model`` (upright, Q=C'C, R=I)."""
    lin = model.linearize()
    out: dict[str, float] = {}
    for i, j in [(1, 0), (1, 2), (3, 0), (3, 2)]:
        out[f"A[{i},{j}]"] = float(lin.A[i, j])
    for i, j in [(1, 0), (1, 1), (3, 0), (3, 1)]:
        out[f"B[{i},{j}]"] = float(lin.B[i, j])
    for i, p in enumerate(lin.poles()):
        out[f"pole[{i}]"] = float(p.real)
    out["ctrb_rank"] = float(lin.ctrb_rank())
    num, den = lin.tf()
    for k, c in enumerate(den):
        out[f"den[{k}]"] = float(c)
    for i in range(2):
        for j in range(2):
            for k, c in enumerate(num[i, j]):
                out[f"num[{i},{j}][{k}]"] = float(c)
    K, _, _ = lqr(lin.A, lin.B, lin.C.T @ lin.C, np.eye(2))
    for i in range(2):
        for j in range(4):
            out[f"K[{i},{j}]"] = float(K[i, j])
    cl_num, cl_den = lin.closed_loop(K).tf()
    for k, c in enumerate(cl_den):
        out[f"cl_den[{k}]"] = float(c)
    for i in range(2):
        for j in range(2):
            for k, c in enumerate(cl_num[i, j]):
                out[f"cl_num[{i},{j}][{k}]"] = float(c)
    return out
