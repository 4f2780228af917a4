"""Property-based hardening tests of the Python API (issue 5): arbitrary inputs, one contract.

Every main entry point is driven with generated inputs (1,000 each in the default run, the
README's test command; 10,000 in the full run, ``DIP_PROPS_EXAMPLES=10000``): floats including NaN,
+-inf, huge and tiny magnitudes, subnormals, negative values and zeros; arrays of the wrong
shape (0-d, 1-d of the wrong length, 2-d, 3-d), of the wrong dtype (strings, objects, complex,
bool, int, float32, big-endian) and every layout (lists, tuples, C and Fortran order, strided,
negative-stride, broadcast and read-only views); Python objects of the wrong type.

The only acceptable outcomes of a call:

* a result, finite where it should be: all arguments valid -> every number in the result is
  finite (a simulation may stop early with a status, but every logged state is finite, and a
  completed one has only finite samples);
* a ``dip.DipError`` (a ``ValueError``) whose message names the offending argument (or, for
  valid arguments the problem has no answer for, an error that names one of the call's
  arguments, or is one of the errors that explain themselves: ``MassMatrixError``,
  ``NotStabilizableError``, ``RiccatiError``, ``NotEquilibriumError``);
* for a *scalar* argument of the wrong Python type (a string, None, a list, a complex, an
  object, a 1-d array, a non-bool for a bool flag), a ``TypeError``, exactly as
  ``float(x)`` / ``math.sqrt(x)`` would: ordinary Python behaviour. An int too large for a
  float (``10**400``) is the right type with a value out of range: a ``DipError`` naming
  the argument, never the bare ``OverflowError`` of ``float(x)`` (issue 9). Array arguments
  go through ``numpy.asarray(..., dtype=float64)``, and there the API promises a
  ``DipError`` for anything numpy cannot turn into real numbers.

Never: ``pyo3_runtime.PanicException`` (a BaseException), any other exception type, a value
silently accepted where the API promises an error, a NaN or inf returned for valid input, a
segfault or a hang (a watchdog dumps the stacks and exits if one test runs for 10 minutes).

What counts as valid input is decided here, independently of the library: ``numpy.asarray``
with ``dtype=float64`` is the oracle for array arguments (a complex array, which numpy only
truncates with a ComplexWarning, counts as the wrong dtype), the documented ranges
(``_core.pyi``, DESIGN.md) for scalars.

Modes. By default every violation fails its test at once (hypothesis shrinks it and prints the
smallest input). With ``DIP_PROPS_COLLECT=1`` violations are recorded instead, every test runs
all of its examples, and the last test prints each kind of fault once with a failing input:
the survey mode, used to write the report. ``DIP_PROPS_EXAMPLES=N`` sets every budget (the main
entry points get N, the costly ones N / 5; default 1,000, the full run 10,000). The last test prints how many
inputs each entry point was given (visible without ``-s``).

Faults this file found are kept below as plain regression tests (``test_fault_*``) with their
minimal failing input; each says what happens, what should, and where the fault is.
"""

from __future__ import annotations

import collections
import faulthandler
import functools
import math
import operator
import os
import re
import reprlib
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import dip

# --------------------------------------------------------------------------------------------
# Budgets, modes, bookkeeping
# --------------------------------------------------------------------------------------------

# The default keeps the README's test command to a few minutes on two cores; the full run
# (10,000) is for changes to argument handling, before a release.
MAIN = int(os.environ.get("DIP_PROPS_EXAMPLES", "1000"))
COSTLY = max(1, MAIN // 5)
COLLECT = os.environ.get("DIP_PROPS_COLLECT") == "1"
_trace = os.environ.get("DIP_PROPS_TRACE")
#: the last call started, rewritten before each call: where a hang happened
TRACE = open(_trace, "w") if _trace else None  # noqa: SIM115 (open for the whole run)

COMMON = {
    "deadline": None,
    "database": None,
    # The same examples on every run: CI must not pass or fail by chance.
    "derandomize": True,
    "suppress_health_check": [
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.filter_too_much,
        HealthCheck.large_base_example,
    ],
}
MAIN_SETTINGS = settings(max_examples=MAIN, **COMMON)
COSTLY_SETTINGS = settings(max_examples=COSTLY, **COMMON)

#: inputs tried per entry point
COUNTS: collections.Counter = collections.Counter()
#: how each entry point answered: "ok", "refused" (DipError for valid input), "rejected"
#: (DipError for invalid input), "type" (TypeError for a wrong scalar type)
OUTCOMES: dict = collections.defaultdict(collections.Counter)
#: survey mode: (entry, fault kind) -> [count, first failing input, first message]
FAULTS: dict = {}
#: seconds spent per test, and inside the library per entry point
TIMES: dict = {}
CALL_TIME: collections.Counter = collections.Counter()
#: a call slower than this (every input here is tiny) counts as a near-hang
SLOW_CALL = 2.0

_short = reprlib.Repr()
_short.maxstring = 60
_short.maxother = 240
_short.maxlist = 6
_short.maxtuple = 6

SELF_EXPLAINING = (
    dip.MassMatrixError,
    dip.NotStabilizableError,
    dip.RiccatiError,
    dip.NotEquilibriumError,
)


@pytest.fixture(autouse=True)
def _watchdog(request):
    """A hang is a failure: dump every thread's stack and exit after 10 minutes in one test."""
    faulthandler.dump_traceback_later(600, exit=True)
    start = time.perf_counter()
    yield
    TIMES[request.node.name] = time.perf_counter() - start
    faulthandler.cancel_dump_traceback_later()


def mentions(msg: str, name: str) -> bool:
    """`name` appears in `msg` as a whole identifier (``x`` in ``x[2]``, not in ``x_eq``)."""
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", msg) is not None


class Case:
    """One call of one entry point: which arguments were given, which of them are invalid
    and why."""

    def __init__(self, entry: str):
        self.entry = entry
        self.given: dict = {}
        self.bad: set = set()  # invalid values: a DipError naming one of them is required
        self.wrong_type: set = set()  # scalar of the wrong Python type: TypeError is fine
        self.also: set = set()  # names an error may name instead (their check comes first)
        self.why: dict = {}  # name -> why it is invalid (groups the faults in the report)
        self.self_explaining_ok = False  # accept MassMatrixError etc. even for invalid input

    def add(self, name, value):
        self.given[name] = value
        return value

    def reject(self, name, why):
        self.bad.add(name)
        self.why.setdefault(name, why)

    def scalar(self, name, value, ok=lambda v: True):
        """A float argument: returns its value as pyo3 will see it (None: wrong type)."""
        self.given[name] = value
        r = as_real(value)
        if beyond_float(value):
            self.reject(name, "beyond the float range")
        elif r is None:
            self.wrong_type.add(name)
            self.why[name] = "wrong type"
        elif not ok(r):
            self.reject(name, "nan" if math.isnan(r) else "inf" if math.isinf(r) else "range")
        return r

    def array(self, name, value, shapes, ok=None, converted=False, a=None):
        """An array argument (numpy.asarray semantics): returns it as float64, or None.
        `converted=True` passes `as_float_array(value)` in `a` (computed once, reused)."""
        self.given[name] = value
        if not converted:
            a = as_float_array(value)
        if a is None:
            complex_ = isinstance(value, np.ndarray) and value.dtype.kind == "c"
            self.reject(name, "complex dtype" if complex_ else "not real numbers")
        elif a.shape not in shapes:
            self.reject(name, "shape")
        elif not np.isfinite(a).all() and (ok is None or not ok(a)):
            self.reject(name, "non-finite")
        elif ok is not None and not ok(a):
            self.reject(name, "range")
        else:
            return a
        return None

    def invalid(self):
        return self.bad | self.wrong_type

    def reasons(self):
        return ", ".join(f"{k}: {self.why.get(k, '?')}" for k in sorted(self.invalid()))

    def __repr__(self):
        args = ", ".join(f"{k}={_short.repr(v)}" for k, v in self.given.items())
        return f"{self.entry}({args})"


def fault(case: Case, kind: str, detail: str):
    """A broken contract: fail now, or (survey mode) count it under (entry, kind)."""
    if COLLECT:
        slot = FAULTS.setdefault((case.entry, kind), [0, repr(case), detail])
        slot[0] += 1
        return
    raise AssertionError(f"{kind}: {detail}\n  input: {case!r}")


def run(case: Case, fn, check=None):
    """Call `fn` and hold the outcome to the contract of the module docstring.

    `check(result)` returns None when the result is as it should be, else what is wrong
    (a short kind, then ": " and details). Returns the result, or None if the call raised.
    """
    COUNTS[case.entry] += 1
    if TRACE is not None:  # the last call started, for finding a hang
        TRACE.seek(0)
        TRACE.write(repr(case).ljust(2000))
        TRACE.flush()
    invalid = case.invalid()
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                result = fn()
            finally:
                elapsed = time.perf_counter() - start
                CALL_TIME[case.entry] += elapsed
                if elapsed > SLOW_CALL:  # these inputs are tiny: a slow call is a near-hang
                    fault(case, f"call took more than {SLOW_CALL:g} s", f"{elapsed:.1f} s")
    except dip.DipError as e:
        msg = str(e)
        if invalid:
            OUTCOMES[case.entry]["rejected"] += 1
            names = invalid | case.also
            explained = case.self_explaining_ok and isinstance(e, SELF_EXPLAINING)
            if not explained and not any(mentions(msg, n) for n in names):
                fault(
                    case,
                    f"error names none of the invalid arguments ({case.reasons()})",
                    f"{type(e).__name__}: {msg}",
                )
        else:
            OUTCOMES[case.entry]["refused"] += 1
            if not isinstance(e, SELF_EXPLAINING) and not any(mentions(msg, n) for n in case.given):
                fault(
                    case,
                    "error for valid arguments names none of them",
                    f"{type(e).__name__}: {msg}",
                )
        return None
    except TypeError as e:
        OUTCOMES[case.entry]["type"] += 1
        if not case.wrong_type:
            fault(case, f"{type(e).__name__} for arguments of the right type", str(e))
        return None
    except BaseException as e:  # PanicException is a BaseException
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise
        fault(case, f"raised {type(e).__module__}.{type(e).__name__}", str(e))
        return None
    if invalid:
        OUTCOMES[case.entry]["accepted-invalid"] += 1
        if COLLECT:  # one kind per argument and reason, not per combination
            for name in sorted(invalid):
                fault(case, f"accepted invalid {name} ({case.why.get(name)})", _short.repr(result))
        else:
            fault(case, f"accepted invalid input ({case.reasons()})", _short.repr(result))
        return result
    OUTCOMES[case.entry]["ok"] += 1
    if check is not None:
        problem = check(result)
        if problem:
            kind, _, detail = problem.partition(": ")
            fault(case, kind, detail)
    return result


# --------------------------------------------------------------------------------------------
# Oracles
# --------------------------------------------------------------------------------------------


def beyond_float(v) -> bool:
    """An integer no float holds (``10**400``): a value out of range, not a wrong type."""
    if isinstance(v, (bool, int, np.integer)):
        try:
            float(v)
        except OverflowError:
            return True
    return False


def as_real(v):
    """The float pyo3 extracts for an f64 argument, or None if it raises a TypeError or
    OverflowError (str, None, list, complex, object, a non-0-d array, an int beyond float)."""
    if isinstance(v, (bool, int, float, np.integer, np.floating)):
        try:
            return float(v)
        except OverflowError:
            return None
    if isinstance(v, np.ndarray) and v.ndim == 0 and v.dtype.kind in "biuf":
        return float(v)
    return None


def as_float_array(v):
    """numpy.asarray(v, dtype=float64), or None where the API promises an error: numpy
    cannot convert it, or it is complex (numpy only warns and drops the imaginary part)."""
    if isinstance(v, np.ndarray) and v.dtype.kind == "c":
        return None
    if isinstance(v, np.ndarray) and v.dtype == np.float64:
        return np.asarray(v)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError, OverflowError, Warning):
            return None


def all_finite(*arrays) -> bool:
    return all(bool(np.isfinite(np.asarray(a)).all()) for a in arrays)


def finite_check(shape=None):
    def check(r):
        a = np.asarray(r)
        if shape is not None and a.shape != shape:
            return f"wrong result shape: {a.shape}, expected {shape}"
        if not np.isfinite(a).all():
            return f"non-finite result for valid input: {_short.repr(a.tolist())}"
        return None

    return check


def nonneg(v):
    return math.isfinite(v) and v >= 0


def positive(v):
    return math.isfinite(v) and v > 0


def finite(v):
    return math.isfinite(v)


# --------------------------------------------------------------------------------------------
# Strategies
#
# Hypothesis chooses the structure of every input (which arguments are given, their kind,
# shape, dtype, layout, container, how many values are corrupted and how); the numbers inside
# an array or a list of scalars come from a numpy generator seeded by one drawn integer. One
# hypothesis draw costs ~50-90 us here, so an example takes ~10 draws instead of ~50: that is
# what keeps even the full run (10,000 examples per entry point) inside a few minutes.
# --------------------------------------------------------------------------------------------

SPECIAL = np.array(
    [
        0.0,
        -0.0,
        np.nan,
        np.inf,
        -np.inf,
        1e308,
        -1e308,
        5e-324,
        -5e-324,
        2.2250738585072014e-308,
        1e-300,
        1e300,
        1e150,
        -1.0,
        1.0,
    ]
)

#: value ranges: (log-uniform?, low, high); log-uniform ranges give positive numbers
RANGES = {
    "sane": (False, -4.0, 4.0),
    "pos": (True, -3.0, 3.0),
    "motor": (True, -8.0, 3.0),
    "volt": (False, -20.0, 20.0),
    "deg": (False, -10.0, 100.0),
    "rate": (True, -1.0, 2.0),
}

#: fraction of the values replaced by specials (NaN, +-inf, huge, tiny, subnormal, zeros, -1)
#: or raw 64-bit patterns (any exponent): mostly none, so that valid calls are common
CORRUPTION = [0.0, 0.0, 0.0, 0.05, 0.2, 0.5, 1.0]
corruption = st.sampled_from(CORRUPTION)
seeds = st.integers(0, 2**32 - 1)
#: one draw that several choices are decoded from (see `Code`): an example costs ~10 draws
codes = st.integers(0, 2**63 - 1)


class Code:
    """Decodes successive small choices from one drawn integer; 0 decodes to the simplest
    choice everywhere (what hypothesis shrinks towards)."""

    def __init__(self, value: int):
        self.value = value

    def choice(self, n: int) -> int:
        self.value, r = divmod(self.value, n)
        return r

    def pick(self, values):
        return values[self.choice(len(values))]

    def seed(self) -> int:
        return self.value % 2**32


def numbers(seed: int, n: int, rng_name: str = "sane", p_bad: float = 0.0) -> np.ndarray:
    """`n` float64 values from `seed`: in the named range, a fraction `p_bad` corrupted."""
    rng = np.random.default_rng(seed)
    log, lo, hi = RANGES[rng_name]
    vals = 10.0 ** rng.uniform(lo, hi, n) if log else rng.uniform(lo, hi, n)
    if p_bad:
        pick = rng.random(n)
        special = SPECIAL[rng.integers(0, len(SPECIAL), n)]
        bits = rng.integers(-(2**63), 2**63 - 1, n, dtype=np.int64).view(np.float64)
        vals = np.where(pick < p_bad / 2, special, np.where(pick < p_bad, bits, vals))
    return vals


_OBJ = object()
#: scalars of the wrong Python type (TypeError), and ints beyond the float range (a DipError)
WRONG_SCALARS = [
    "a",
    "1.0",
    None,
    [1.0],
    (1.0,),
    1j,
    complex(1.0, 0.0),
    _OBJ,
    np.array([1.0, 2.0]),
    {},
    10**400,
    -(10**400),
]


def real_forms(x: float):
    """The same real number as other Python types pyo3 accepts for a float."""
    x = float(x)
    forms = [np.float64(x), np.array(x)]
    if math.isfinite(x) and abs(x) < 1e15 and x == int(x):
        forms += [int(x), np.int64(int(x))]
    if math.isfinite(x) and abs(x) < 3e38:
        forms.append(np.float32(x))
    if x in (0.0, 1.0):
        forms.append(bool(x))
    return forms


def scalar_forms(seed: int, vals, p_wrong: float):
    """Each value as a float (mostly), another real type, or (rate p_wrong) a wrong type."""
    rng = np.random.default_rng(seed ^ 0x5EED)
    out = []
    for v in vals:
        r = rng.random()
        if r < p_wrong:
            out.append(WRONG_SCALARS[rng.integers(len(WRONG_SCALARS))])
        elif r < p_wrong + 0.15:
            forms = real_forms(v)
            out.append(forms[rng.integers(len(forms))])
        else:
            out.append(float(v))
    return out


WRONG_RATE = [0.0, 0.0, 0.0, 0.05, 0.3]


@functools.cache
def scalar_list(n, rng_name="pos"):
    """`n` scalar arguments: values from a seed, some corrupted, some of another type."""

    def build(code):
        c = Code(code)
        p_bad, p_wrong = c.pick(CORRUPTION), c.pick(WRONG_RATE)
        seed = c.seed()
        return scalar_forms(seed, numbers(seed, n, rng_name, p_bad), p_wrong)

    return codes.map(build)


@functools.cache
def scalar_arg(rng_name="pos"):
    return scalar_list(1, rng_name).map(operator.itemgetter(0))


def pick(draw, values):
    """One of `values` (a list built at draw time: no strategy is built for it)."""
    return values[draw(st.integers(0, len(values) - 1))]


def pick_scalar(draw, values):
    """One of `values`, as a float, another real type, or sometimes a wrong type."""
    c = Code(draw(codes))
    v = c.pick(values)
    return scalar_forms(c.seed(), [v], c.pick(WRONG_RATE))[0]


@st.composite
def scalar_from(draw, values):
    return pick_scalar(draw, values)


def _layout(a: np.ndarray, k: int):
    """Layout number k of the same values: the containers and memory layouts to accept."""
    k %= 13
    if k == 1:
        return a.tolist()
    if k == 2:
        return np.asfortranarray(a)
    if k == 3 and a.ndim:
        return np.repeat(a, 2, axis=-1)[..., ::2]  # strided view
    if k == 4 and a.ndim:
        return np.flip(np.flip(a).copy())  # negative strides
    if k == 5:
        return a.astype(">f8")  # big-endian
    if k == 6:
        return a.astype(object)
    if k == 7:
        return tuple(a.tolist()) if a.ndim == 1 else tuple(tuple(r) for r in a.tolist())
    if k == 8:
        ro = a.copy()
        ro.flags.writeable = False
        return ro
    if k == 9 and a.size:
        return np.broadcast_to(a.reshape(-1)[:1], a.shape)  # zero strides
    if k == 10:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return a.astype(np.float32)  # may overflow to inf: the oracle sees that
    if k == 11:
        return a != 0  # bool
    if k == 12 and np.isfinite(a).all() and (np.abs(a) < 1e15).all():
        return a.astype(np.int64)
    return a


@functools.cache
def _wrong_shapes(shape):
    n = shape[-1] if shape else 1
    shapes = [(), (n + 1,), (max(n - 1, 0),), (1, n), (n, 1), (2, n), (1, 1, n), (0,)]
    if len(shape) == 2:
        shapes += [(shape[1], shape[0]), (shape[0] + 1, shape[1]), shape + (1,), (0, n)]
    return [s for s in shapes if s != shape]


@functools.cache
def _wrong_types(n):
    return [
        "abcd",
        ["a"] * n,
        np.array(["x"] * n),
        None,
        {},
        _OBJ,
        np.array([_OBJ] * n),
        np.zeros(n) + 1j,  # complex: numpy would only warn and drop the imaginary part
        [1j] * n,
        [[1.0, 2.0], [3.0]],  # ragged
        b"1234",
        [None] * n,  # numpy makes these NaN
    ]


@functools.cache
def array_arg(shape, rng_name="sane", p_bad=None):
    """An array argument: mostly well-shaped (valid or not, any layout), else a wrong shape
    or a wrong type."""

    def build(code):
        c = Code(code)
        kind = c.choice(10)
        if kind <= 6:
            layout, pb = c.choice(13), c.pick(CORRUPTION)
            pb = pb if p_bad is None else p_bad
            a = numbers(c.seed(), math.prod(shape), rng_name, pb).reshape(shape)
            return _layout(a, layout)
        if kind <= 8:
            s, layout = c.pick(_wrong_shapes(shape)), c.choice(3)
            return _layout(numbers(c.seed(), math.prod(s), rng_name).reshape(s), layout)
        return c.pick(_wrong_types(math.prod(shape) if shape else 1))

    return codes.map(build)


def optional(strategy, p_none=0.5):
    """None (omitted) with about the given probability, else the strategy."""
    k = round(p_none * 4)
    return st.one_of(*([st.none()] * k + [strategy] * (4 - k))) if 0 < k < 4 else strategy


def _safe(fn, fallback):
    try:
        return fn()
    except dip.DipError:
        return fallback


PAPER = dip.Model.paper()
RODS = dip.Model.uniform_rods()
MAXON = dip.Motor.maxon_re25_gp32a()
PAPER_MOTOR = dip.Motor.paper()
BASE_MODELS = [
    PAPER,
    RODS,
    dip.Model.uniform_rods(0.1, 2.0, 0.3, 1.5, b1=0.2, b2=0.1),
    dip.Model.from_coefficients(1e-6, 1e-6, 0.0, 1e-6, 1e-6),
    dip.Model.from_coefficients(1e6, 1e6, 9.99e5, 1e6, 1e6, 1e3, 1e3),
    RODS.with_motors(MAXON),
]


def motor_from(seed: int):
    """A valid motor with constants over many decades."""
    rng = np.random.default_rng(seed)
    e = lambda lo, hi: float(10.0 ** rng.uniform(lo, hi))
    return dip.Motor(
        L=e(-8, 0),
        R=e(-3, 3),
        km=e(-4, 1),
        kb=e(-4, 1),
        J=0.0 if rng.random() < 0.2 else e(-12, 25),
        B=0.0 if rng.random() < 0.2 else e(-12, 3),
        n=e(0, 4),
        v_max=e(-1, 3),
    )


def _motors_from(code):
    c = Code(code)
    kind, preset = c.choice(4), c.pick([MAXON, PAPER_MOTOR])
    seed = c.seed()
    if kind == 0:
        return preset
    if kind == 1:
        return motor_from(seed)
    if kind == 2:
        return (preset, motor_from(seed))
    return (motor_from(seed), motor_from(seed + 1))


def motors_valid():
    """A motor for both joints, or a pair: presets and random valid ones."""
    return codes.map(_motors_from)


def models():
    """A model the library accepted: presets, uniform rods and lumped coefficients over many
    decades, and links with motors folded in."""
    return codes.map(_model_from)


def _model_from(code):
    c = Code(code)
    kind, base = c.choice(4), c.pick(BASE_MODELS)
    if kind == 0:
        return base
    rng = np.random.default_rng(c.seed())
    e = lambda lo, hi: float(10.0 ** rng.uniform(lo, hi))
    if kind == 1:
        p1, p2, p4, p5 = (e(-12, 12) for _ in range(4))
        p3 = float(rng.uniform(-0.999, 0.999)) * math.sqrt(p1 * p2)
        b1, b2 = (float(rng.choice([0.0, 0.1, 1e6])) for _ in range(2))
        return _safe(lambda: dip.Model.from_coefficients(p1, p2, p3, p4, p5, b1, b2), PAPER)
    if kind == 2:
        m1, m2, l1, l2 = (e(-3, 3) for _ in range(4))
        return _safe(lambda: dip.Model.uniform_rods(m1, m2, l1, l2, b1=0.05, b2=0.05), RODS)
    base = BASE_MODELS[c.seed() % 3]
    motors = _motors_from(int(rng.integers(2**62)))
    return _safe(lambda: base.with_motors(motors), base)


INPUTS = ["generalized", "joint", "Joint", "", "torque", 3, None, b"joint"]
PIDS = [dip.Pid(2.0, 1.0, 0.5, 0.01), dip.Pid(10.0, out_max=1.0), dip.Pid(0.0)]
BAD_PAIRS = ["a", 3, (), (PIDS[0],), [MAXON, "x"], (MAXON, MAXON, MAXON), {}, None]
input_values = st.sampled_from(INPUTS[:2] * 3 + INPUTS)


def input_arg(case: Case, value):
    """The `input=` argument: a str (else TypeError), one of two names (else DipError)."""
    case.given["input"] = value
    if not isinstance(value, str):
        case.wrong_type.add("input")
        case.why["input"] = "wrong type"
    elif value not in ("generalized", "joint"):
        case.reject("input", "unknown name")


# --------------------------------------------------------------------------------------------
# Model construction
# --------------------------------------------------------------------------------------------

LINK_NAMES = ["m1", "l1", "c1", "I1", "m2", "l2", "c2", "I2", "g", "b1", "b2"]


def _coefficients_finite(m):
    if all_finite(m.coefficients, m.friction):
        return None
    return f"non-finite coefficients: {m.coefficients.tolist()} {m.friction.tolist()}"


pid_args = st.tuples(
    scalar_list(6),
    st.sampled_from([True, False, True, False, "yes", 1, None]),
    st.booleans(),
    st.integers(0, 63),
)


_PID_OK = ([2.0, 1.0, 0.1, 0.01, 5.0, 1.0], True, False, 63)
_PID_FAULT = ([1e300, 1e-300, 0.0, 0.0, math.inf, 1.0], False, False, 63)


@MAIN_SETTINGS
@given(vals=scalar_list(11), omit=st.integers(0, 3), pid=pid_args)
@example(vals=[0.5, 1e200, 0.5, 0.1, 0.5, 1.0, 0.5, 0.1, 9.81, 0.0, 0.0], omit=0, pid=_PID_OK)
@example(
    vals=[1e-300, 1.0, 0.5, 0.1, 1e-300, 1.0, 0.5, 0.1, 9.81, 0.0, 0.0], omit=0, pid=_PID_FAULT
)
def test_model_construction(vals, omit, pid):
    """Model.uniform_rods, Model.from_links, Model.from_coefficients, Model.with_friction
    (`omit` leaves the trailing defaulted arguments out), and dip.Pid (see `_pid_case`)."""
    _pid_case(*pid)
    # uniform_rods(m1, m2, l1, l2, g, b1, b2)
    names = ["m1", "m2", "l1", "l2", "g", "b1", "b2"]
    c = Case("Model.uniform_rods")
    kw = dict(zip(names[: 7 - omit], vals))
    for n, v in kw.items():
        c.scalar(n, v, nonneg)
    run(c, lambda: dip.Model.uniform_rods(**kw), _coefficients_finite)

    c = Case("Model.from_links")
    kw = dict(zip(LINK_NAMES[: 11 - omit], vals))  # g, b1, b2 have defaults
    for n, v in kw.items():
        c.scalar(n, v, nonneg)
    run(c, lambda: dip.Model.from_links(**kw), _coefficients_finite)

    c = Case("Model.from_coefficients")
    names = ["p1", "p2", "p3", "p4", "p5", "b1", "b2"]
    args = vals[: 7 - min(omit, 2)]
    for n, v in zip(names, args):
        c.scalar(n, v, finite if n == "p3" else nonneg)
    run(c, lambda: dip.Model.from_coefficients(*args), _coefficients_finite)

    c = Case("Model.with_friction")
    base = BASE_MODELS[omit % len(BASE_MODELS)]
    c.scalar("b1", vals[9], nonneg)
    c.scalar("b2", vals[10], nonneg)
    run(c, lambda: base.with_friction(vals[9], vals[10]), _coefficients_finite)


# --------------------------------------------------------------------------------------------
# Dynamics: accel, deriv, inverse_dynamics, energies, gravity_input, mass_matrix, jacobians
# --------------------------------------------------------------------------------------------


def _friction_power_check(r):
    problem = finite_check(())(r)
    return problem or (None if r >= 0 else f"negative friction power: {r}")


@MAIN_SETTINGS
@given(
    model=models(),
    x=array_arg((4,)),
    u=optional(array_arg((2,))),
    acc=array_arg((2,)),
    inp=input_values,
    motors=st.one_of(motors_valid(), motors_valid(), st.sampled_from(BAD_PAIRS)),
    angles=scalar_list(2, "sane"),
)
@example(
    model=PAPER,
    x=[math.nan, 0, 0, 0],
    u=None,
    acc=[0, 0],
    inp="joint",
    motors=MAXON,
    angles=[0.1, 0.2],
)
@example(
    model=PAPER,
    x=[0.1, 1e200, 0, 0],
    u=None,
    acc=[0, 0],
    inp="joint",
    motors=MAXON,
    angles=[0.1, 0.2],
)
@example(
    model=PAPER,
    x=np.zeros(4) + 1j,
    u=None,
    acc=[0, 0],
    inp="joint",
    motors=MAXON,
    angles=[0.1, 0.2],
)
def test_dynamics(model, x, u, acc, inp, motors, angles):
    """Model.accel / deriv / inverse_dynamics / energy (+ kinetic, potential, friction power)
    / gravity_input / mass_matrix / jacobians at arbitrary states and inputs, and
    dip.torque_budget (see `_torque_budget_case`) of the same model."""
    _torque_budget_case(model, motors, angles)
    ukw = {} if u is None else {"u": u}
    xa, ua, acca = as_float_array(x), as_float_array(u), as_float_array(acc)
    for entry, fn, shape in (
        ("Model.accel", model.accel, (2,)),
        ("Model.deriv", model.deriv, (4,)),
    ):
        c = Case(entry)
        c.add("model", model)
        c.array("x", x, {(4,)}, converted=True, a=xa)
        if u is not None:
            c.array("u", u, {(2,)}, converted=True, a=ua)
        input_arg(c, inp)
        run(c, lambda fn=fn: fn(x, input=inp, **ukw), finite_check(shape))

    c = Case("Model.inverse_dynamics")
    c.add("model", model)
    c.array("x", x, {(4,)}, converted=True, a=xa)
    c.array("acc", acc, {(2,)}, converted=True, a=acca)
    input_arg(c, inp)
    run(c, lambda: model.inverse_dynamics(x, acc, input=inp), finite_check((2,)))

    for name in ("energy", "kinetic_energy", "potential_energy", "friction_power"):
        c = Case(f"Model.{name}")
        c.add("model", model)
        c.array("x", x, {(4,)}, converted=True, a=xa)
        fn = getattr(model, name)
        check = finite_check(())
        if name == "friction_power":
            check = _friction_power_check
        run(c, lambda fn=fn: fn(x), check)

    c = Case("Model.gravity_input")
    c.add("model", model)
    c.array("x", x, {(4,)}, converted=True, a=xa)
    input_arg(c, inp)
    run(c, lambda: model.gravity_input(x, input=inp), finite_check((2,)))

    c = Case("Model.mass_matrix")
    c.add("model", model)
    c.array("x", x, {(4,)}, converted=True, a=xa)
    run(c, lambda: model.mass_matrix(x), finite_check((2, 2)))

    c = Case("Model.jacobians")
    c.add("model", model)
    c.array("x", x, {(4,)}, converted=True, a=xa)
    if u is not None:
        c.array("u", u, {(2,)}, converted=True, a=ua)
    input_arg(c, inp)
    run(
        c,
        lambda: model.jacobians(x, input=inp, **ukw),
        lambda r: None if all_finite(*r) else "non-finite result for valid input: Jacobians",
    )


# --------------------------------------------------------------------------------------------
# Linearization
# --------------------------------------------------------------------------------------------


@st.composite
def equilibria(draw):
    """A state at rest, [a1, 0, a2, 0], with arbitrary angles."""
    c = Code(draw(codes))
    as_list, p_bad = c.choice(2), c.pick(CORRUPTION)
    a1, a2 = numbers(c.seed(), 2, "sane", p_bad)
    return [a1, 0.0, a2, 0.0] if as_list else np.array([a1, 0.0, a2, 0.0])


@MAIN_SETTINGS
@given(
    model=models(),
    x_eq=st.one_of(st.none(), equilibria(), equilibria(), array_arg((4,))),
    u_eq=st.one_of(st.none(), st.none(), st.just("gravity"), array_arg((2,))),
    inp=input_values,
)
def test_linearize(model, x_eq, u_eq, inp):
    """Model.linearize at random points: a finite LinearModel, or NotEquilibriumError, or a
    DipError naming x_eq / u_eq / input."""
    c = Case("Model.linearize")
    c.add("model", model)
    kwargs = {}
    if x_eq is not None:
        c.array("x_eq", x_eq, {(4,)})
        kwargs["x_eq"] = x_eq
    if isinstance(u_eq, str):  # the exact gravity-holding input at x_eq: an equilibrium
        xs = as_float_array(x_eq) if x_eq is not None else np.zeros(4)
        u_eq = None
        if xs is not None and xs.shape == (4,) and inp in ("generalized", "joint"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                u_eq = _safe(lambda: model.gravity_input(xs, input=inp), None)
    if u_eq is not None:
        c.array("u_eq", u_eq, {(2,)})
        kwargs["u_eq"] = u_eq
    input_arg(c, inp)

    def check(lin):
        if not all_finite(lin.A, lin.B, lin.C, lin.D):
            return "non-finite result for valid input: A, B, C or D"
        try:
            poles = lin.poles()
        except dip.DipError as e:
            return f"poles() of the returned LinearModel fails: {e}"
        if not all_finite(poles):
            return "non-finite result for valid input: poles"
        return None

    run(c, lambda: model.linearize(input=inp, **kwargs), check)


# --------------------------------------------------------------------------------------------
# LQR, discrete LQR, zero-order hold
# --------------------------------------------------------------------------------------------


@st.composite
def lqr_problem(draw):
    """(A, B, Q, R): half well-posed (Q = L L', R = M M' + d I, random A and B, any scale),
    half arbitrary (each argument well-shaped or not, finite or not, any type)."""
    c = Code(draw(codes))
    n, m, posed = c.choice(4) + 1, c.choice(3) + 1, c.choice(2)
    if posed:
        scale, d = c.pick([1.0, 1.0, 1.0, 1e-6, 1e6, 1e150]), c.pick([0.0, 1e-12, 1e-3, 1.0])
        k = c.choice(13)
        rng = np.random.default_rng(c.seed())
        a = rng.uniform(-4, 4, (n, n)) * scale
        b = rng.uniform(-4, 4, (n, m))
        lq = rng.uniform(-4, 4, (n, int(rng.integers(1, n + 1))))
        lr = rng.uniform(-4, 4, (m, m))
        q, r = lq @ lq.T, lr @ lr.T + d * np.eye(m)
        return tuple(_layout(x, k) for x in (a, b, q, r))
    return (
        draw(array_arg((n, n))),
        draw(array_arg((n, m))),
        draw(array_arg((n, n))),
        draw(array_arg((m, m))),
    )


def _lqr_case(entry, A, B, Q, R):
    """Classify (A, B, Q, R) by shape and finiteness; symmetry and definiteness are left to
    the library (a DipError for well-shaped finite input is accepted if it explains itself or
    names an argument)."""
    c = Case(entry)
    arrays = {}
    for k, v in zip("ABQR", (A, B, Q, R)):
        c.add(k, v)
        arrays[k] = as_float_array(v)
    a = arrays["A"]
    if a is None or a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        c.reject("A", "shape" if a is not None else "not real numbers")
        c.also |= {"B", "Q", "R"}  # nothing else can be judged without n
        return c, None
    n = a.shape[0]
    b = arrays["B"]
    m = None
    if b is None or b.ndim != 2 or b.shape[0] != n or b.shape[1] == 0:
        c.reject("B", "shape" if b is not None else "not real numbers")
        c.also.add("R")
    else:
        m = b.shape[1]
    for k, shape in (("Q", (n, n)), ("R", (m, m) if m else None)):
        v = arrays[k]
        if v is None or v.ndim != 2 or (shape is not None and v.shape != shape):
            c.reject(k, "shape" if v is not None else "not real numbers")
    for k in "ABQR":
        v = arrays[k]
        if v is not None and v.size and not np.isfinite(v).all():
            c.reject(k, "non-finite")
    return c, (None if c.bad else arrays)


def _lqr_check(arrays, discrete):
    a, b, q = (arrays[k] for k in "ABQ")
    n, m = b.shape

    def check(res):
        K, S, E = res
        if K.shape != (m, n) or S.shape != (n, n) or E.shape != (n,):
            return f"wrong result shape: K {K.shape}, S {S.shape}, E {E.shape}"
        if not all_finite(K, S, E):
            return "non-finite result for valid input: K, S or E"
        with np.errstate(all="ignore"):
            ev = np.linalg.eigvals(a - b @ K)
            scale = 1.0 + np.abs(a).max() + np.abs(b @ K).max()
            if discrete:
                if np.abs(ev).max() >= 1.0 + 1e-9:
                    return f"returned gain does not stabilize: |eig(A - BK)| = {np.abs(ev).max()}"
                terms = [a.T @ S @ a, S, a.T @ S @ b @ K, q]
                ric = terms[0] - terms[1] - terms[2] + terms[3]
            else:
                if ev.real.max() >= 1e-9 * scale:
                    return f"returned gain does not stabilize: max Re eig(A - BK) = {ev.real.max()}"
                terms = [a.T @ S, S @ a, S @ b @ K, q]
                ric = terms[0] + terms[1] - terms[2] + terms[3]
            den = sum(np.abs(t).max() for t in terms)
            rel = np.abs(ric).max() / den if den > 0 else 0.0
        if not rel <= 1e-6:
            return f"Riccati residual of the returned S too large: {rel:.2e}"
        return None

    return check


@MAIN_SETTINGS
@given(prob=lqr_problem())
@example(prob=([[1e300]], [[1.0]], [[1.0]], [[1.0]]))
def test_lqr_dlqr(prob):
    """dip.lqr and dip.dlqr on random small problems (each problem goes to both): a
    stabilizing gain whose S solves the CARE / DARE, or a DipError."""
    c, arrays = _lqr_case("dip.lqr", *prob)
    run(c, lambda: dip.lqr(*prob), _lqr_check(arrays, False) if arrays else None)
    c, arrays = _lqr_case("dip.dlqr", *prob)
    run(c, lambda: dip.dlqr(*prob), _lqr_check(arrays, True) if arrays else None)


@MAIN_SETTINGS
@given(
    n=st.integers(1, 4),
    m=st.integers(1, 3),
    data=st.data(),
    dt=st.one_of(scalar_arg("rate"), scalar_arg("pos"), scalar_from(list(SPECIAL))),
)
def test_c2d(n, m, data, dt):
    """dip.c2d: finite (Ad, Bd) of the right shapes, or a DipError naming A, B or dt."""
    A = data.draw(array_arg((n, n)))
    B = data.draw(array_arg((n, m)))
    c = Case("dip.c2d")
    a = c.array("A", A, {(n, n)})
    rows = a.shape[0] if a is not None else n
    c.array("B", B, {(rows, k) for k in range(1, 8)})  # any number of inputs >= 1
    c.scalar("dt", dt, positive)
    if a is None:
        c.also.add("B")
    b = as_float_array(B)

    def check(res):
        Ad, Bd = res
        if Ad.shape != (n, n) or Bd.shape != b.shape:
            return f"wrong result shape: {Ad.shape}, {Bd.shape}"
        return None if all_finite(Ad, Bd) else "non-finite result for valid input: Ad or Bd"

    run(c, lambda: dip.c2d(A, B, dt), check)


# --------------------------------------------------------------------------------------------
# Simulation
# --------------------------------------------------------------------------------------------

LOG_EVERY = [1, 2, 3, 7, 30, np.int64(3), True, 2**62]
LOG_EVERY_BAD = [0, -1, 2.0, "a", 2**70, -(2**70), np.float64(2.0), [1]]
SIM_OPTIONAL = ["K", "control_dt", "u_max", "angle_limit", "x_ref", "u_ref", "log_every",
                "input", "pid", "motors", "i0"]  # fmt: skip


DT_BAD = [*SPECIAL.tolist(), -1e-3, 1e-3]
K_ARG = st.one_of(array_arg((2, 4), p_bad=0.0), array_arg((2, 4)))
U_MAX_ARG = st.one_of(scalar_arg("pos"), array_arg((2,), "pos"))
K_CLEAN = codes.map(lambda v: _layout(numbers(v, 8, "sane").reshape(2, 4) * 10, v % 13))
U_MAX_CLEAN = codes.map(lambda v: float(10.0 ** np.random.default_rng(v).uniform(-2, 2)))
ANGLE_CLEAN = codes.map(lambda v: float(np.random.default_rng(v).uniform(0.01, 3.0)))


@st.composite
def sim_inputs(draw):
    """All arguments of one short dip.simulate call (t_end <= ~0.01 s, <= 60 steps): half
    of the calls with every argument valid (so that runs happen), half with anything."""
    c = Code(draw(codes))  # the structure: which options, which modes
    clean = c.choice(2) == 0
    has = {name for name in SIM_OPTIONAL if c.choice(2)}
    if c.choice(4):  # mostly few options: the common calls
        has -= {"x_ref", "u_ref", "i0", "motors"} if c.choice(2) else {"pid", "motors"}
    if clean and "motors" not in has:
        has.discard("i0")
    if clean or c.choice(10) <= 6:
        dt = 10.0 ** -float(np.random.default_rng(c.choice(2**20)).uniform(3.0, 6.0))
    else:
        dt = pick_scalar(draw, DT_BAD)
    r = as_real(dt)
    good_dt = r is not None and positive(r) and r >= 1e-7
    if good_dt and (clean or c.choice(10) <= 7):
        t_end = c.choice(min(60, int(0.01 / r)) + 1) * r
    else:
        bad = [-1e-3, math.nan, math.inf, 1e300, 0.0] + ([1.5 * r, 0.3 * r, -r] if good_dt else [])
        t_end = pick_scalar(draw, bad)
    kw = {}
    if "K" in has:
        kw["K"] = draw(K_CLEAN if clean else K_ARG)
    if "control_dt" in has and good_dt:
        if clean or c.choice(2):
            kw["control_dt"] = (c.choice(5) + 1) * r
        else:
            kw["control_dt"] = pick_scalar(draw, [0.0, -r, 1.5 * r, 0.5 * r, math.nan, math.inf])
    if "u_max" in has:
        kw["u_max"] = draw(U_MAX_CLEAN if clean else U_MAX_ARG)
    if "angle_limit" in has:
        kw["angle_limit"] = draw(ANGLE_CLEAN if clean else scalar_arg("pos"))
    if "x_ref" in has:
        kw["x_ref"] = draw(array_arg((4,), p_bad=0.0) if clean else array_arg((4,)))
    if "u_ref" in has:
        kw["u_ref"] = draw(array_arg((2,), p_bad=0.0) if clean else array_arg((2,)))
    if "log_every" in has:
        kw["log_every"] = c.pick(LOG_EVERY if clean or c.choice(2) else LOG_EVERY_BAD)
    if "input" in has:
        kw["input"] = c.pick(INPUTS[:2] if clean else INPUTS[:2] * 3 + INPUTS)
    if "pid" in has:
        valid = [*PIDS, *((p, q) for p in PIDS for q in PIDS)]
        kw["pid"] = c.pick(valid if clean else valid + BAD_PAIRS)
    if "motors" in has:
        kw["motors"] = _motors_from(c.value) if clean or c.choice(3) else c.pick(BAD_PAIRS)
    if "i0" in has:
        kw["i0"] = draw(array_arg((2,), p_bad=0.0) if clean else array_arg((2,)))
    return dt, t_end, kw


def _pair_ok(v, cls):
    if isinstance(v, cls):
        return True
    return isinstance(v, (tuple, list)) and len(v) == 2 and all(isinstance(p, cls) for p in v)


def _log_every_ok(v):
    return isinstance(v, (int, np.integer)) and 1 <= v < 2**64


def _sim_case(entry, model, x0, x0_shapes, dt, t_end, kw):
    """Classify the arguments of one dip.simulate (or simulate_batch) call."""
    c = Case(entry)
    c.add("model", model)
    c.also.add("dt")  # the largest stable RK4 step of the plant is not known here
    c.array("x0", x0, x0_shapes)
    r_dt = c.scalar("dt", dt, positive)
    r_t = c.scalar("t_end", t_end, nonneg)
    dt_ok = r_dt is not None and positive(r_dt)
    if not dt_ok:
        c.also |= {"t_end", "control_dt"}
    elif r_t is not None and nonneg(r_t):
        k = r_t / r_dt
        if not k <= 1e6 or abs(k - round(k)) > 1e-6 * max(1.0, k):
            c.reject("t_end", "not a multiple of dt")
    for name in [k for k, v in kw.items() if v is None and k != "input"]:
        c.add(name, None)  # None is the default of every optional argument but input
    given = {k for k, v in kw.items() if v is not None or k == "input"}
    if "K" in given:
        c.array("K", kw["K"], {(2, 4)})
    if "control_dt" in given:
        r = c.scalar("control_dt", kw["control_dt"], positive)
        if r is not None and positive(r) and dt_ok:
            j = r / r_dt
            if not j <= 1e9 or abs(j - round(j)) > 1e-6 * max(1.0, j) or round(j) < 1:
                c.reject("control_dt", "not a multiple of dt")
    if "u_max" in given:
        c.array(
            "u_max", kw["u_max"], {(), (2,)}, lambda a: not np.isnan(a).any() and (a >= 0).all()
        )
    if "angle_limit" in given:
        c.scalar("angle_limit", kw["angle_limit"], positive)
    for name, shape in (("x_ref", (4,)), ("u_ref", (2,))):
        if name in given:
            c.array(name, kw[name], {shape})
    if "log_every" in given:
        c.add("log_every", kw["log_every"])
        if not _log_every_ok(kw["log_every"]):
            c.reject("log_every", "not an int >= 1")
    if "input" in given:
        input_arg(c, kw["input"])
    if "pid" in given:
        c.add("pid", kw["pid"])
        if not _pair_ok(kw["pid"], dip.Pid):
            c.reject("pid", "not a Pid or pair")
    motors = kw.get("motors")
    if "motors" in given:
        c.add("motors", motors)
        if motors is not None and not _pair_ok(motors, dip.Motor):
            c.reject("motors", "not a Motor or pair")
    if "i0" in given:
        c.array("i0", kw["i0"], {(2,)})
        if motors is None:
            c.reject("i0", "given without motors")
    if c.bad & {"motors", "i0"}:
        c.also |= {"motors", "i0"}
    steps = round(r_t / r_dt) if not c.invalid() else None
    return c, steps


@MAIN_SETTINGS
@given(model=models(), x0=array_arg((4,), p_bad=0.0), inputs=sim_inputs())
@example(model=PAPER, x0=[0.1, 0.0, 0.0, 0.0], inputs=(1e-3, 1e-2, {"K": np.full((2, 4), 1e300)}))
def test_simulate(model, x0, inputs):
    """dip.simulate, short runs with random gains, limits, periods, logging, PIDs, motors."""
    dt, t_end, kw = inputs
    c, steps = _sim_case("dip.simulate", model, x0, {(4,)}, dt, t_end, kw)

    def check(tr):
        t, x, u, torque = tr.t, tr.x, tr.u, tr.torque
        n = len(t)
        if tr.status not in ("completed", "non_finite", "angle_limit"):
            return f"unexpected status: {tr.status!r}"
        if n < 1 or x.shape != (n, 4) or u.shape != (n, 2) or torque.shape != (n, 2):
            return f"wrong result shape: t {t.shape}, x {x.shape}, u {u.shape}"
        if not all_finite(t, x, tr.x_final):
            return f"non-finite logged state: status {tr.status}"
        if np.any(np.diff(t) <= 0):
            return "sample times not increasing: "
        if tr.status == "completed":
            if not all_finite(u, torque):
                return "completed run logged a non-finite input or torque: "
            if tr.steps != steps:
                return f"wrong number of steps: {tr.steps}, expected {steps}"
            if tr.current is not None and not all_finite(tr.current, tr.voltage):
                return "completed run logged a non-finite current or voltage: "
        return None

    run(c, lambda: dip.simulate(model, x0, t_end, dt, **kw), check)


@COSTLY_SETTINGS
@given(
    model=models(), x0=st.one_of(array_arg((4,), p_bad=0.0), array_arg((3, 4))), inputs=sim_inputs()
)
def test_simulate_batch(model, x0, inputs):
    """dip.simulate_batch (the sweep), the same arguments as test_simulate, x0 one state or a
    batch of three; one thread, no progress bar."""
    dt, t_end, kw = inputs
    shapes = {(4,), (0, 4), (1, 4), (2, 4), (3, 4), (4, 4), (1, 1, 4), (3, 1, 4)}  # (..., 4)
    c, _ = _sim_case("dip.simulate_batch", model, x0, shapes, dt, t_end, kw)
    c.self_explaining_ok = True  # runs are designed (LQR) before every argument is checked

    def check(res):
        status = np.asarray(res.status)
        if not np.isin(status, (0, 1, 2)).all() or not np.asarray(res.done).all():
            return f"runs not done or unknown status: {status}"
        if not all_finite(res.x_final, res.t_final):
            return "non-finite x_final or t_final for valid input: "
        if res.x is not None and not all_finite(res.t[..., :1], res.x[..., :1, :]):
            return "non-finite first logged sample: "
        return None

    run(
        c,
        lambda: dip.simulate_batch(model, x0, t_end, dt, threads=1, progress=False, **kw),
        check,
    )


# --------------------------------------------------------------------------------------------
# Actuators: Motor, Motor.step_response, Pid, torque_budget
# --------------------------------------------------------------------------------------------

MOTOR_NAMES = ["L", "R", "km", "kb", "J", "B", "n", "v_max"]
MOTOR_POSITIVE = {"L", "R", "km", "n", "v_max"}


@st.composite
def step_args(draw):
    """(voltage, k, dt, locked): a short Motor.step_response of k steps, or bad arguments."""
    voltage = draw(scalar_arg("volt"))
    c = Code(draw(codes))
    k, locked = c.choice(401), c.pick([False, True, False, True, "yes", 1, None])
    if c.choice(5):
        dt = 10.0 ** -float(np.random.default_rng(c.seed()).uniform(3.0, 8.0))
    else:
        dt = pick_scalar(draw, [0.0, -1e-4, math.nan, math.inf, 1e-300, 5e-324])
    return voltage, k, dt, locked


@MAIN_SETTINGS
@given(vals=scalar_list(8, "motor"), omit=st.integers(0, 2), step=step_args())
def test_motor(vals, omit, step):
    """dip.Motor(...) with arbitrary constants; with_gear / with_supply; and a short
    Motor.step_response of each motor built (of the maxon preset otherwise)."""
    c = Case("dip.Motor")
    kw = dict(zip(MOTOR_NAMES[: 8 - omit], vals))  # n and v_max have defaults
    for name, v in kw.items():
        c.scalar(name, v, positive if name in MOTOR_POSITIVE else nonneg)

    def check(mo):
        num, den = mo.speed_tf()
        derived = [mo.stall_torque(), mo.electrical_time_constant(), *num, *den]
        if not all_finite(derived):
            return f"non-finite derived quantity (stall_torque, L/R, speed_tf): {derived}"
        vt = mo.voltage_for(1.0, 1.0)
        if not all_finite(vt):
            return f"non-finite voltage_for(1, 1): {vt}"
        return None

    motor = run(c, lambda: dip.Motor(**kw), check)

    m = motor if motor is not None else MAXON
    c = Case("Motor.with_gear")
    c.scalar("n", vals[6], positive)
    run(c, lambda: m.with_gear(vals[6]))
    c = Case("Motor.with_supply")
    c.scalar("v_max", vals[7], positive)
    run(c, lambda: m.with_supply(vals[7]))

    voltage, k, dt, locked = step
    r = as_real(dt)
    t_end = k * r if r is not None and positive(r) else 0.01
    c = Case("Motor.step_response")
    c.add("motor", m)
    c.scalar("voltage", voltage, finite)
    c.scalar("t_end", t_end, nonneg)
    c.scalar("dt", dt, positive)
    c.add("locked", locked)
    if not isinstance(locked, bool):
        c.wrong_type.add("locked")
        c.why["locked"] = "wrong type"
    if "dt" in c.bad:
        c.also.add("t_end")

    def check_step(res):
        t, i, w = res
        if not (t.shape == i.shape == w.shape) or len(t) != k + 1:
            return f"wrong number of samples: {len(t)}, expected {k + 1}"
        return None if all_finite(t, i, w) else "non-finite result for valid input: step response"

    run(c, lambda: m.step_response(voltage, t_end, dt, locked), check_step)


PID_NAMES = ["kp", "ki", "kd", "tf", "out_max", "anti_windup", "tt"]


def _pid_case(vals, anti_windup, has_tt, mask):
    """dip.Pid(...) with arbitrary gains, limits and tracking times; `mask` says which of the
    defaulted arguments are given (driven by test_model_construction)."""
    c = Case("dip.Pid")
    kw = {"kp": vals[0]}
    for i, name in enumerate(PID_NAMES[1:5], start=1):
        if mask >> i & 1:
            kw[name] = vals[i]
    if mask & 1:
        kw["anti_windup"] = anti_windup
    if has_tt:
        kw["tt"] = vals[5]
    for name, v in kw.items():
        if name in ("kp", "ki", "kd", "tf"):
            c.scalar(name, v, nonneg)
        elif name == "out_max":
            c.scalar(name, v, lambda x: not math.isnan(x) and x > 0)
        elif name == "anti_windup":
            c.add(name, v)
            if not isinstance(v, bool):
                c.wrong_type.add(name)
                c.why[name] = "wrong type"
        elif name == "tt" and v is not None:
            c.scalar(name, v, positive)

    aw = kw.get("anti_windup", True)
    if kw.get("tt") is not None and aw is False:
        c.reject("tt", "given with anti_windup off")
    kp_r, ki_r = as_real(kw["kp"]), as_real(kw.get("ki", 0.0))
    if aw is True and kw.get("tt") is None and kp_r == 0.0 and ki_r is not None and ki_r > 0:
        c.reject("tt", "needed: pure integral loop")
    c.also.add("tt")  # the derived sqrt(Ti Td) is checked as tt, after the gains or before

    def check(p):
        gains = [p.kp, p.ki, p.kd, p.tf]
        if not all_finite(gains) or math.isnan(p.out_max):
            return f"non-finite gains: {gains}, out_max {p.out_max}"
        if p.tt is not None and not positive(p.tt):
            return f"invalid tt: {p.tt}"
        return None

    run(c, lambda: dip.Pid(**kw), check)


def _torque_budget_case(model, motors, angles):
    """dip.torque_budget: finite, non-negative (needed, available), or a DipError (driven by
    test_dynamics)."""
    a1, a2 = angles
    c = Case("dip.torque_budget")
    c.add("model", model)
    c.add("motors", motors)
    if not _pair_ok(motors, dip.Motor):
        c.reject("motors", "not a Motor or pair")
    r1 = c.scalar("a1", a1, finite)
    r2 = c.scalar("a2", a2, finite)
    if r1 is not None and r2 is not None and not (finite(r1) and finite(r2)):
        c.also |= {"a1", "a2"}

    def check(res):
        need, avail = res
        if not all_finite(need, avail):
            return f"non-finite result for valid input: {need}, {avail}"
        if (need < 0).any() or (avail <= 0).any():
            return f"negative budget: {need}, {avail}"
        return None

    run(c, lambda: dip.torque_budget(model, motors, a1, a2), check)


# --------------------------------------------------------------------------------------------
# Costlier entry points (skipped where the installed dip does not have them yet)
# --------------------------------------------------------------------------------------------

_LIN = PAPER.linearize()
_K = dip.lqr(_LIN.A, _LIN.B, np.diag([1.0, 0, 1, 0]), np.eye(2))[0]
_LIN_M = RODS.with_motors(MAXON).linearize(input="joint")
_K_M = dip.lqr(_LIN_M.A, _LIN_M.B, np.diag([1.0, 0, 1, 0]), np.eye(2))[0]


@COSTLY_SETTINGS
@given(
    which=st.booleans(),
    K=optional(array_arg((2, 4)), 0.7),
    wc=st.one_of(scalar_arg("rate"), array_arg((2,), "rate")),
    pm=optional(st.one_of(scalar_arg("deg"), array_arg((2,), "deg"))),
    alpha=optional(scalar_arg("pos")),
    n_filter=optional(scalar_arg("pos")),
)
def test_tune_pid(which, K, wc, pm, alpha, n_filter):
    """dip.tune_pid: two PIDs with finite gains, or a DipError (unreachable targets included)."""
    lin, k0 = (_LIN, _K) if which else (_LIN_M, _K_M)
    kw = {} if which else {"motors": MAXON}
    c = Case("dip.tune_pid")
    c.also |= {"K", "alpha", "n_filter"}  # "K stabilizes", "alpha n_filter^2 > 1": not judged here
    K = k0 if K is None else K
    c.array("K", K, {(2, 4)})
    c.array("wc", wc, {(), (2,)}, lambda a: bool(np.isfinite(a).all() and (a > 0).all()))
    if pm is not None:
        kw["pm"] = pm
        c.array("pm", pm, {(), (2,)}, lambda a: bool(((a > 0) & (a < 90)).all()))
    for name, v in (("alpha", alpha), ("n_filter", n_filter)):
        if v is not None:
            kw[name] = v
            c.scalar(name, v, positive)
    if c.bad & {"alpha", "n_filter"}:
        c.also |= {"alpha", "n_filter"}

    def check(pids):
        gains = [g for p in pids for g in (p.kp, p.ki, p.kd, p.tf)]
        return None if all_finite(gains) else f"non-finite PID gains: {gains}"

    run(c, lambda: dip.tune_pid(lin, K, wc, **kw), check)


# --------------------------------------------------------------------------------------------
# Regression tests: one per fault found (minimal failing input); the lead fixes the code
# --------------------------------------------------------------------------------------------


def _joint2_heavy_motors():
    """No rotor inertia at joint 1, J n^2 = 1e20 kg m^2 at joint 2."""
    light = dip.Motor(L=1.0, R=1.0, km=1.0, kb=0.0, J=0.0, B=0.0)
    heavy = dip.Motor(L=1.0, R=1.0, km=1.0, kb=0.0, J=1e20, B=0.0)
    return light, heavy


def test_fault_with_motors_singular_mass_matrix_panics():
    """Model.with_motors folds a huge reflected inertia into the mass matrix without checking
    it: `M = [[p1 + J n^2, p3 c - J n^2], [., p2 + J n^2]]` rounds to a singular matrix, so
    `jacobians` / `linearize` panic (rust/linearize.rs:28 `.expect("the mass matrix is
    positive definite by construction")`) and `accel` returns inf. with_motors
    (rust/model.rs, `Model::with_motors`) should re-check the mass matrix as
    `from_coefficients` does and raise MassMatrixError (or InvalidParameterError naming
    motors)."""
    model = dip.Model.uniform_rods()
    try:
        folded = model.with_motors(_joint2_heavy_motors())
    except dip.DipError:
        return  # the fix: rejected up front
    for call in (
        lambda: folded.jacobians([0.1, 0.0, 0.0, 0.0]),
        lambda: folded.linearize(),
    ):
        try:
            call()
        except dip.DipError:
            pass
    assert all_finite(folded.accel([0.1, 0.0, 0.0, 0.0]))


def test_fault_accel_accepts_non_finite_state():
    """Model.accel (and deriv, inverse_dynamics, energy, gravity_input, mass_matrix,
    jacobians) returns NaN for x = [nan, 0, 0, 0] instead of raising InvalidParameterError
    naming x (rust/python/model.rs: `state(x, "x")` is never checked with `check_finite`)."""
    with pytest.raises(dip.InvalidParameterError, match=r"\bx\b"):
        PAPER.accel([math.nan, 0.0, 0.0, 0.0])
    with pytest.raises(dip.InvalidParameterError, match=r"\bu\b"):
        PAPER.accel([0.0, 0.0, 0.0, 0.0], [math.inf, 0.0])


def test_fault_accel_overflows_silently():
    """A finite state with a huge rate: `p3 s a2'^2` overflows and accel returns
    [-inf, inf]: should raise a DipError naming x (or return finite values)
    (rust/model.rs, `accel_with`)."""
    try:
        r = PAPER.accel([0.1, 1e200, 0.0, 0.0])
    except dip.DipError as e:
        assert mentions(str(e), "x"), str(e)
        return
    assert all_finite(r), r


def test_fault_complex_array_silently_truncated():
    """A complex array is accepted with its imaginary part dropped (numpy only emits a
    ComplexWarning): rust/python/convert.rs `float_array` should refuse complex dtypes with
    InvalidParameterError naming the argument, as it does for a list of Python complexes."""
    with pytest.raises(dip.InvalidParameterError, match=r"\bx\b"):
        PAPER.accel(np.array([0.1 + 5j, 0.0, 0.0, 0.0]))


def test_fault_uniform_rods_error_names_derived_parameter():
    """Model.uniform_rods(l1=1e200) fails with "invalid I1 = inf", an argument that
    uniform_rods does not have: the derived inertia m l^2/12 overflowed. The message should
    name l1 (or m1). rust/model.rs `LinkParams::uniform_rods` + `validate`."""
    with pytest.raises(dip.DipError) as info:
        dip.Model.uniform_rods(l1=1e200)
    msg = str(info.value)
    assert mentions(msg, "l1") or mentions(msg, "m1"), msg


def test_fault_pid_error_names_tt_not_given():
    """dip.Pid(1e308, 0.0764, 0.0053) fails with "invalid tt = inf": tt was not given, the
    default tracking time sqrt(Ti Td) = sqrt(kd / ki) * ... overflowed (rust/pid.rs
    `Pid::new` computes it from kp / ki and validates it as tt). It should build the PID
    with a finite default, or name kp/ki/kd. (The anti_windup=False variant of this fault,
    Pid(1e300, 1e-300, anti_windup=False), was fixed while this file was written.)"""
    for args, kwargs in (((1e308, 0.07636347, 0.0053355917598801985), {}),
                         ((1e300, 1e-300), {"anti_windup": False})):  # fmt: skip
        try:
            pid = dip.Pid(*args, **kwargs)
        except dip.DipError as e:
            msg = str(e)
            assert any(mentions(msg, n) for n in ("kp", "ki", "kd")), msg
            continue
        assert pid.tt is None or positive(pid.tt), pid.tt


def test_fault_c2d_hangs_on_huge_a_dt():
    """dip.c2d([[1e40]], [[0.0]], 1.0) never returns (and holds the GIL: Ctrl-C cannot stop
    it). rust/discretize.rs:50 calls nalgebra's `exp` on `[[A dt, B dt], [0, 0]]`, whose
    norm estimates overflow to inf, so its scaling exponent `s` becomes `inf as u64` and it
    squares the matrix u64::MAX times (nalgebra 0.34 src/linalg/exp.rs, `exp`: `l2 as u64`,
    then `for _ in 0..s`). c2d_zoh should reject a huge `|A dt|` (InvalidParameterError naming
    dt) before calling `exp`. Run in a subprocess with a timeout so that the hang fails the
    test instead of stopping the suite."""
    code = "import dip; dip.c2d([[1e40]], [[0.0]], 1.0)"
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, timeout=20, check=False
        )
    except subprocess.TimeoutExpired:
        pytest.fail("dip.c2d([[1e40]], [[0.0]], 1.0) did not return within 20 s")
    err = proc.stderr.decode()
    assert proc.returncode == 0 or "DipError" in err or "InvalidParameterError" in err, err


def test_fault_linearize_accepts_non_equilibrium_when_the_tolerance_overflows():
    """Model.linearize(x_eq=[0.001, 0, 0.5, 0], u_eq=[1e308, 0]) is no equilibrium (the
    accelerations are ~1e308), but the tolerance `EQUILIBRIUM_TOL * scale` overflows to inf
    (rust/linearize.rs:94, `scale = minv_norm * (p4 + p5 + |u|)`), the check passes, and the
    Jacobians' inf surfaces as "invalid A[1, 0] = inf", a matrix the caller never passed.
    Should raise NotEquilibriumError (or InvalidParameterError naming u_eq)."""
    with pytest.raises(dip.DipError) as info:
        RODS.linearize([0.001, 0.0, 0.5, 0.0], [1e308, 0.0])
    e = info.value
    assert isinstance(e, dip.NotEquilibriumError) or mentions(str(e), "u_eq"), str(e)


def test_fault_step_response_returns_nan_for_a_tiny_rotor_inertia():
    """Motor(J=2.2e-308, ...).step_response(...) returns -inf and NaN speeds: km/J overflows,
    the eigenvalues of the motor matrix cannot be computed, and rust/motor.rs
    `step_response` turns that failure into "no step limit" (`.unwrap_or_default()` on
    `eigenvalues`, then `rk4_step_limit(&[]) = inf`). It should refuse (InvalidParameterError
    naming J or dt) or return finite samples."""
    mo = dip.Motor(L=3.0, R=0.56, km=45.3, kb=410.0, J=2.2250738585072014e-308, B=0.0, n=4.69)
    try:
        t, i, w = mo.step_response(6.0, 17 * 2.727e-5, 2.727e-5)
    except dip.DipError as e:
        assert mentions(str(e), "J") or mentions(str(e), "dt"), str(e)
        return
    assert all_finite(t, i, w), w[:4]


def test_fault_poles_fail_on_a_badly_scaled_linearization():
    """A valid model with lumped coefficients 18 decades apart, linearized at [0, 0, 1, 0]:
    `LinearModel.poles()` raises "invalid A = a matrix whose QR iteration did not converge"
    (rust/state_space.rs `eigenvalues`, no balancing before nalgebra's Schur iteration), where
    numpy.linalg.eigvals gives [-3.0e8, 9.9e7, -5.6e-10, 1.4e-11]. Balancing (or a larger
    iteration budget) should make poles() return; the message names `A`, which the caller of
    linearize never passed."""
    model = dip.Model.from_coefficients(
        6.23758263522008e-10, 181838462.92639312, -0.2846699230143322, 14728624.28406943,
        2.61528345972629e-12, 0.0, 0.1,
    )  # fmt: skip
    poles = model.linearize([0.0, 0.0, 1.0, 0.0]).poles()
    assert all_finite(poles)


def test_fault_lqr_panics_on_huge_entries():
    """dip.lqr([[0, 1e300], [0, 0]], [[0], [1]], I, [[1]]) raises
    pyo3_runtime.PanicException("Singular value was NaN"): the PBH test of rust/lqr.rs
    `check_stabilizable` builds `[A - lambda I, B]` whose SVD overflows, and nalgebra's SVD
    panics on a NaN singular value. Should be a DipError (RiccatiError, or
    InvalidParameterError naming A) before the SVD."""
    try:
        dip.lqr([[0.0, 1e300], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1.0]])
    except dip.DipError:
        pass


def test_fault_riccati_loses_accuracy_with_tiny_weights():
    """Scaling Q and R together by c scales S by c and leaves K unchanged. With tiny weights
    the solvers lose that: dip.dlqr([[3.914]], [[3.914]], [[3.06e-304]], [[3.06e-304]]) returns
    S = 5.93e-304 where the exact scalar DARE gives 6.02e-304 (1.5 % off, K 0.967), and
    dip.lqr([[-2.705]], [[1.0957]], [[1.26e-188]], [[1.0957]]) returns S = 2.24e-189 against
    2.33e-189 (scipy's too; 4 % off). Products of the weights underflow, and the residual
    check (rust/lqr.rs `dare_residual` / `care_residual`, limit 1e-8) does not see it: a
    wrong gain is returned without an error. Scale Q, R (and S) to unit size inside the
    solvers, or report RiccatiError with the residual."""
    a = b = 3.91415437
    q = r = 3.05997111e-304
    _, S_tiny, _ = dip.dlqr([[a]], [[b]], [[q]], [[r]])
    _, S_unit, _ = dip.dlqr([[a]], [[b]], [[q * 1e300]], [[r * 1e300]])
    assert abs(S_tiny[0, 0] * 1e300 - S_unit[0, 0]) <= 1e-9 * S_unit[0, 0], (S_tiny, S_unit)
    _, S_tiny, _ = dip.lqr([[-2.7050371]], [[1.0956935]], [[1.26122271e-188]], [[1.0956935]])
    S_ref = 1.26122271e-188 / (2.7050371 + math.hypot(2.7050371, 1.0956935 * 1.07e-94))
    assert abs(S_tiny[0, 0] - S_ref) <= 1e-9 * S_ref, (S_tiny, S_ref)


def test_fault_simulate_batch_x0_none_is_a_type_error():
    """dip.simulate_batch(model, x0=None, ...) raised TypeError("missing batch argument 'x0'"):
    rust/python/sweep.rs `parse_spec` read an explicit None as a missing key. x0 has no
    default, and None is an array argument of the wrong shape (numpy: 0-d), so the answer is
    the ShapeError naming x0 that any other 0-d x0 gets."""
    with pytest.raises(dip.ShapeError) as info:
        dip.simulate_batch(PAPER, None, 0.01, 1e-3, progress=False)
    assert mentions(str(info.value), "x0"), str(info.value)


def test_fault_first_named_argument_is_one_that_is_wrong():
    """With a finite A whose norm overflows (only this library's limit) and a NaN or inf in
    a later argument (wrong by any standard), dip.lqr / dlqr / c2d named A: rust/lqr.rs
    checked each argument's entries and size together, one argument after the other. Now
    every argument's finiteness comes first, in signature order, then the sizes."""
    a, b, q = [[1.21861855]], [[1.21861855, 1e308, -3.78153699]], [[1.21861855]]
    r = np.eye(3)
    r[1, 1] = np.nan
    for fn in (dip.lqr, dip.dlqr):
        with pytest.raises(dip.InvalidParameterError) as info:
            fn(a, b, q, r)
        assert mentions(str(info.value), "R"), str(info.value)
    with pytest.raises(dip.InvalidParameterError) as info:
        dip.c2d([[-1e308, 1.0], [0.0, 1.0]], [[1.0], [-np.inf]], 1.0)
    assert mentions(str(info.value), "B"), str(info.value)


def test_fault_tune_pid_overflowing_closed_loop_names_K():
    """dip.tune_pid with a finite K whose B K overflows failed with "invalid A[1, 0] = inf"
    (LinearModel.closed_loop passed A - B K to LinearModel.new, which names its own A). The
    caller passed K: rust/state_space.rs `closed_loop` now names it."""
    K = np.array([[-1e308, 1.42e139, -1.1e200, -1e308], [1e300, 1e300, 9.3e28, 0.0]])
    with pytest.raises(dip.InvalidParameterError) as info:
        dip.tune_pid(_LIN, K, 9.235)
    msg = str(info.value)
    assert mentions(msg, "K") and "A[" not in msg, msg


def test_fault_linearize_overflow_names_u_eq_not_an_inner_matrix():
    """Model.linearize(x_eq=[-0.754, 0, -2.787, 0], u_eq=[-1e308, -0.53], input="joint") on
    short rods failed with "invalid A[1, 0] = -inf": the Jacobians overflowed and
    LinearModel.new named the matrix it was given, which the caller never passed. The point
    is too extreme to judge; the error now names u_eq (rust/linearize.rs)."""
    model = dip.Model.uniform_rods(
        m1=0.9205843860149922, m2=0.2554791369716047, l1=0.01331742916158958,
        l2=1.7631062912049793, b1=0.05, b2=0.05,
    )  # fmt: skip
    with pytest.raises(dip.DipError) as info:
        model.linearize([-0.7539660061502245, 0.0, -2.786639597614374, 0.0],
                        [-1e308, -0.532039199], input="joint")  # fmt: skip
    e = info.value
    assert isinstance(e, dip.NotEquilibriumError) or mentions(str(e), "u_eq"), str(e)
    assert "A[" not in str(e), str(e)


def test_fault_motor_derived_quantities_overflow():
    """dip.Motor accepted constants whose L / R (the electrical time constant) or
    n km (kb n) / R (the back-EMF torque of voltage_for) overflows, and returned inf from
    electrical_time_constant() and voltage_for(1, 1). rust/motor.rs `Motor::new` now checks
    them and names the most extreme constant of the product (it named n for all of them)."""
    cases = [
        ({"L": 1.2325626577308534e291, "R": 2.2250738585072014e-308,
          "km": 2.0333478658475546e-08, "kb": 2.2250738585072014e-308,
          "J": 0.003990060439239239, "B": 0.4575461256430162, "n": 0.0006798825339896616},
         {"L", "R"}),
        ({"L": 2.824519215274178e-07, "R": 4.385211693529474e-06, "km": 487.0465609835901,
          "kb": 1.509065686121733e40, "J": 668.085760823092, "B": 0.0002553066709184254,
          "n": 1e150, "v_max": 1.874102186964772},
         {"n", "kb"}),
    ]  # fmt: skip
    for kw, names in cases:
        try:
            mo = dip.Motor(**kw)
        except dip.InvalidParameterError as e:
            assert any(mentions(str(e), n) for n in names), str(e)
            continue
        assert all_finite(mo.electrical_time_constant(), mo.voltage_for(1.0, 1.0)), kw


def test_fault_dlqr_weights_at_the_underflow_threshold():
    """dip.dlqr([[1.0957]], [[1.0957]], [[2.2e-308]], [[2.2e-308]]) (weights at the smallest
    normal float) returned an S whose relative DARE residual is 1.9e-2. Q and R are scaled
    to unit size inside the solver now; S must satisfy S = Q R-scaled closed form."""
    a = b = 1.0956935
    w = 2.2250738585072014e-308
    _, S, _ = dip.dlqr([[a]], [[b]], [[w]], [[w]])
    # With Q = R = w: b^2 s^2 + (1 - a^2 - b^2) s - 1 = 0 for s = S / w.
    p = 1.0 - a * a - b * b
    s = (-p + math.sqrt(p * p + 4.0 * b * b)) / (2.0 * b * b)
    assert abs(S[0, 0] / w - s) <= 1e-9 * s, (S, s * w)


# --------------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------------


def report_lines() -> list[str]:
    """Inputs tried per entry point, outcomes, time per test and (survey mode) faults: printed
    in the terminal summary by conftest.py (a report, not a test), and written to
    ``$DIP_PROPS_REPORT`` when that is set."""
    lines = ["", "inputs tried per entry point and how the API answered:"]
    for entry in sorted(COUNTS):
        o = OUTCOMES[entry]
        lines.append(
            f"  {entry:<28s} {COUNTS[entry]:>7d}   ok {o['ok']:>6d}  refused {o['refused']:>6d}"
            f"  rejected {o['rejected']:>6d}  type {o['type']:>5d}"
            f"  accepted-invalid {o['accepted-invalid']:>5d}"
            f"  in-library {CALL_TIME[entry]:6.2f} s"
        )
    lines.append("seconds per test: " + ", ".join(f"{k} {v:.1f}" for k, v in TIMES.items()))
    if COLLECT:
        lines.append(f"faults ({len(FAULTS)} kinds):")
        for (entry, kind), (count, case, what) in sorted(FAULTS.items()):
            lines.append(
                f"  [{entry}] x{count}: {kind}\n      -> {what[:300]}\n      e.g. {case[:700]}"
            )
    report = os.environ.get("DIP_PROPS_REPORT")
    if report:
        with open(report, "w") as fh:
            fh.write("\n".join(lines) + "\n")
    return lines


# Faults these tests found that are not fixed yet (issue 5 is still open). Each test stays
# here and must keep failing until its fault is fixed: strict, so that a fix that makes it
# pass also removes it from this list.
OPEN_FAULTS: dict = {}
for _name, _why in OPEN_FAULTS.items():
    globals()[_name] = pytest.mark.xfail(strict=True, reason=f"open fault: {_why}")(
        globals()[_name]
    )
