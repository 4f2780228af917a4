"""Type stubs for the Rust extension ``dip._core`` (re-exported by ``dip``).

State ``x = [a1, a1', a2, a2']`` (absolute angles from the upward vertical, rad, rad/s).
``input="generalized"``: ``u = [M1, M2]`` acts on ``a1``, ``a2`` (the paper's convention);
``input="joint"``: ``u = [t1, t2]`` physical joint torques, ``M1 = t1 - t2``, ``M2 = t2``.
Array arguments accept anything ``numpy.asarray(..., dtype=float64)`` accepts.
"""

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import TypeAlias

__version__: str

Input: TypeAlias = Literal["generalized", "joint"]
Status: TypeAlias = Literal["completed", "non_finite", "angle_limit", "interrupted"]
F64: TypeAlias = NDArray[np.float64]
C128: TypeAlias = NDArray[np.complex128]

class DipError(ValueError):
    """Base of every error dip raises."""

class InvalidParameterError(DipError):
    """An argument is outside its valid range or not finite (the message names it)."""

class ShapeError(DipError):
    """An array argument has the wrong shape (the message names it)."""

class MassMatrixError(DipError):
    """The mass matrix is not (safely) positive definite for these parameters."""

class NotStabilizableError(DipError):
    """``(A, B)`` has an unstable mode that ``B`` cannot reach."""

class RiccatiError(DipError):
    """The Riccati equation has no accurate stabilizing solution (the residual is given)."""

class NotEquilibriumError(DipError):
    """The point given to ``linearize`` is not an equilibrium."""

class Model:
    """The double-pendulum model; holds no state. Build it with one of the static methods."""

    @staticmethod
    def paper() -> Model:
        """The paper's preset (m = 0.5 kg, l = 1 m): reproduces its printed A, B, poles and K."""
    @staticmethod
    def uniform_rods(
        m1: float = 0.5,
        m2: float = 0.5,
        l1: float = 1.0,
        l2: float = 1.0,
        g: float = 9.81,
        b1: float = 0.0,
        b2: float = 0.0,
    ) -> Model:
        """Two uniform rods (c = l/2, I = m l^2/12), physically derived: the default model."""
    @staticmethod
    def from_links(
        *,
        m1: float,
        l1: float,
        c1: float,
        I1: float,
        m2: float,
        l2: float,
        c2: float,
        I2: float,
        g: float = 9.81,
        b1: float = 0.0,
        b2: float = 0.0,
    ) -> Model:
        """Two rigid links: mass (kg), length (m), centre of mass from the proximal joint (m),
        inertia about the centre of mass (kg m^2), gravity (m/s^2), joint viscous friction
        (N m s/rad; b2 acts on the relative rate a2' - a1')."""
    @staticmethod
    def from_coefficients(
        p1: float, p2: float, p3: float, p4: float, p5: float, b1: float = 0.0, b2: float = 0.0
    ) -> Model:
        """From the lumped coefficients of DESIGN.md (mass matrix [[p1, p3 c], [p3 c, p2]])."""
    def with_friction(self, b1: float, b2: float) -> Model: ...
    def with_motors(self, motors: Motor | tuple[Motor, Motor]) -> Model:
        """The links with the motors' reflected rotor inertia ``J n^2`` and friction ``B n^2``
        folded in (on the joint rates): the model to design a controller on for a motor loop."""
    @property
    def coefficients(self) -> F64:
        """``[p1, p2, p3, p4, p5]``."""
    @property
    def friction(self) -> F64:
        """``[b1, b2]``."""
    @property
    def lengths(self) -> tuple[float, float] | None: ...
    def accel(self, x: ArrayLike, u: ArrayLike | None = None, input: Input = "generalized") -> F64:
        """Angular accelerations ``[a1'', a2'']``, shape (2,)."""
    def deriv(self, x: ArrayLike, u: ArrayLike | None = None, input: Input = "generalized") -> F64:
        """State derivative ``x'``, shape (4,)."""
    def inverse_dynamics(self, x: ArrayLike, acc: ArrayLike, input: Input = "generalized") -> F64:
        """The input that produces accelerations ``acc`` at state ``x``."""
    def gravity_input(self, x: ArrayLike, input: Input = "generalized") -> F64:
        """The input that holds the pendulum at rest at the angles of ``x``."""
    def mass_matrix(self, x: ArrayLike) -> F64: ...
    def energy(self, x: ArrayLike) -> float:
        """Kinetic + potential energy, J; potential zero with the centres of mass at pivot height."""
    def kinetic_energy(self, x: ArrayLike) -> float: ...
    def friction_power(self, x: ArrayLike) -> float:
        """Power joint friction removes from the links, W (>= 0)."""
    def potential_energy(self, x: ArrayLike) -> float: ...
    def jacobians(
        self, x: ArrayLike, u: ArrayLike | None = None, input: Input = "generalized"
    ) -> tuple[F64, F64]:
        """Analytic ``(df/dx (4, 4), df/du (4, 2))`` at any state and input."""
    def linearize(
        self,
        x_eq: ArrayLike | None = None,
        u_eq: ArrayLike | None = None,
        input: Input = "generalized",
    ) -> LinearModel:
        """Exact linearization at an equilibrium (upright by default; ``u_eq=None`` takes the
        gravity-holding input). Outputs ``y = [a1, a2]``. Raises NotEquilibriumError."""

class LinearModel:
    """``x' = A x + B u``, ``y = C x + D u`` (C defaults to I, D to 0)."""

    def __init__(
        self, A: ArrayLike, B: ArrayLike, C: ArrayLike | None = None, D: ArrayLike | None = None
    ) -> None: ...
    @property
    def A(self) -> F64: ...
    @property
    def B(self) -> F64: ...
    @property
    def C(self) -> F64: ...
    @property
    def D(self) -> F64: ...
    @property
    def x_eq(self) -> F64 | None: ...
    @property
    def u_eq(self) -> F64 | None: ...
    @property
    def input(self) -> Input | None: ...
    @property
    def nstates(self) -> int: ...
    @property
    def ninputs(self) -> int: ...
    @property
    def noutputs(self) -> int: ...
    def poles(self) -> C128:
        """Eigenvalues of A, sorted by real part then imaginary part."""
    def ctrb(self) -> F64: ...
    def ctrb_rank(self) -> int: ...
    def obsv(self) -> F64: ...
    def obsv_rank(self) -> int: ...
    def tf(self) -> tuple[F64, F64]:
        """``(num (noutputs, ninputs, n+1), den (n+1,))``, highest power first, over the
        characteristic polynomial of A."""
    def closed_loop(self, K: ArrayLike) -> LinearModel:
        """``(A - B K, B, C - D K, D)``: the loop ``u = r - K x`` with new input r."""

class Motor:
    """A DC motor with gearbox and supply limit, one per joint (motor 2 between the links).

    ``L di/dt = V - R i - kb n w``, ``|V| <= v_max``; joint torque ``n km i`` minus the
    reflected rotor inertia and friction ``J n^2 w'``, ``B n^2 w`` (``w``: the joint's rate)."""

    def __init__(
        self,
        *,
        L: float,
        R: float,
        km: float,
        kb: float,
        J: float,
        B: float,
        n: float = 1.0,
        v_max: float = 6.0,
    ) -> None: ...
    @staticmethod
    def paper() -> Motor:
        """The paper's motor: J, R, B solved from its printed transfer function, n = 1, 6 V."""
    @staticmethod
    def maxon_re25_gp32a() -> Motor:
        """maxon RE 25 (118743) with GP 32 A 86:1 gearhead on 6 V: holds the uniform-rod arm."""
    @staticmethod
    def from_speed_tf(
        *, L: float, km: float, kb: float, den: ArrayLike, n: float = 1.0, v_max: float = 6.0
    ) -> Motor:
        """The motor whose free-shaft speed/voltage transfer function has denominator ``den``."""
    def with_gear(self, n: float) -> Motor: ...
    def with_supply(self, v_max: float) -> Motor: ...
    @property
    def L(self) -> float: ...
    @property
    def R(self) -> float: ...
    @property
    def km(self) -> float: ...
    @property
    def kb(self) -> float: ...
    @property
    def J(self) -> float: ...
    @property
    def B(self) -> float: ...
    @property
    def n(self) -> float: ...
    @property
    def v_max(self) -> float: ...
    def speed_tf(self) -> tuple[list[float], list[float]]:
        """``km / (J L s^2 + (J R + B L) s + (B R + km kb))`` as ``(num, den)``."""
    def stall_torque(self) -> float:
        """``n km v_max / R``: the joint torque at rest with the full supply, N m."""
    def electrical_time_constant(self) -> float: ...
    def step_response(
        self, voltage: float, t_end: float, dt: float, locked: bool = False
    ) -> tuple[F64, F64, F64]:
        """``(t, current, rotor speed)`` of the motor alone from rest under a constant voltage
        (limited to the supply); ``locked=True`` holds the rotor still."""
    def voltage_for(self, torque: float, w: float) -> tuple[float, float]:
        """``(V, delivered torque)`` of the static inverse model, V limited to the supply."""

class Pid:
    """A sampled PID on one joint angle: derivative on the measurement through the filter
    ``kd s / (tf s + 1)``, back-calculation anti-windup (tracking time ``tt``, default
    ``sqrt(Ti Td)``; a ``tt`` below the controller period acts as the period, which bleeds
    the excess in one sample), output limit ``out_max``."""

    def __init__(
        self,
        kp: float,
        ki: float = 0.0,
        kd: float = 0.0,
        tf: float = 0.0,
        out_max: float = ...,
        anti_windup: bool = True,
        tt: float | None = None,
    ) -> None: ...
    @property
    def kp(self) -> float: ...
    @property
    def ki(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def tf(self) -> float: ...
    @property
    def out_max(self) -> float: ...
    @property
    def tt(self) -> float | None: ...
    def frequency_response(self, w: float) -> complex:
        """``C(j w)``."""

class Trajectory:
    """A logged run; time along axis 0."""

    t: F64
    x: F64
    u: F64
    status: Status
    message: str
    steps: int
    t_final: float
    x_final: F64
    input: Input
    torque: F64
    """Physical joint torques [t1, t2] acting on the links (with motors: ``n km i``)."""
    current: F64 | None
    """Armature currents, A (None without motors)."""
    voltage: F64 | None
    """Armature voltages, V (None without motors)."""
    def __len__(self) -> int: ...

def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> tuple[F64, F64, C128]:
    """Continuous LQR ``(K, S, E)`` as python-control's ``lqr``: ``u = -K x``."""

def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> tuple[F64, F64, C128]:
    """Discrete LQR ``(K, S, E)`` as python-control's ``dlqr``."""

def c2d(A: ArrayLike, B: ArrayLike, dt: float) -> tuple[F64, F64]:
    """Zero-order-hold discretization ``(Ad, Bd)``."""

def simulate(
    model: Model,
    x0: ArrayLike,
    t_end: float,
    dt: float,
    K: ArrayLike | None = None,
    control_dt: float | None = None,
    u_max: ArrayLike | None = None,
    angle_limit: float | None = None,
    x_ref: ArrayLike | None = None,
    u_ref: ArrayLike | None = None,
    log_every: int | None = None,
    input: Input = "generalized",
    pid: Pid | tuple[Pid, Pid] | None = None,
    motors: Motor | tuple[Motor, Motor] | None = None,
    i0: ArrayLike | None = None,
) -> Trajectory:
    """Nonlinear closed loop: RK4 at ``dt``, ``u = u_ref - K (x - x_ref)`` sampled every
    ``control_dt`` and held, saturated at ``u_max``; stops on a non-finite state or
    ``|a_i| > angle_limit``. ``log_every`` (default 1) logs every that many plant steps.
    ``pid`` adds a PID per joint on the angle error ``x_ref - a``. With ``motors`` the plant
    has the armature currents as states, the controller's torque becomes a voltage through
    the motors' static inverse model, saturated at ``v_max``; a ``dt`` above the largest
    stable RK4 step of the plant is refused.
    Releases the GIL; Ctrl-C raises KeyboardInterrupt."""

def joint_to_generalized(u: ArrayLike) -> F64: ...
def generalized_to_joint(m: ArrayLike) -> F64: ...
def torque_budget(
    model: Model, motors: Motor | tuple[Motor, Motor], a1: float, a2: float
) -> tuple[F64, F64]:
    """``(needed, available)``: joint torques ``|t1|, |t2|`` holding the links at rest at
    ``(a1, a2)``, and the stall torques ``n km v_max / R``, N m."""

def holds(
    model: Model,
    motor: Motor,
    n: float,
    x0: ArrayLike | None = None,
    t_end: float = 10.0,
    dt: float = 1e-5,
    control_dt: float = 1e-3,
    q: ArrayLike | None = None,
    r: ArrayLike | None = None,
    settle_tol: float = 1e-3,
    angle_limit: float = 1.5,
) -> tuple[bool, F64, Status]:
    """Whether an LQR loop (designed on the links with the motors folded in, weights ``q``,
    ``r``; default diag(1, 0, 1, 0) and I) through two copies of ``motor`` at gear ratio ``n``
    brings the arm from ``x0`` (default a1 = 0.1) to ``|x| < settle_tol``:
    ``(held, x_final, status)``."""

def min_gear_ratio(
    model: Model,
    motor: Motor,
    n_lo: float = 1.0,
    n_hi: float = 1000.0,
    tol: float = 0.01,
    x0: ArrayLike | None = None,
    t_end: float = 10.0,
    dt: float = 1e-5,
    control_dt: float = 1e-3,
    q: ArrayLike | None = None,
    r: ArrayLike | None = None,
    settle_tol: float = 1e-3,
    angle_limit: float = 1.5,
) -> float | None:
    """The smallest gear ratio in ``[n_lo, n_hi]`` with which ``holds`` is true, to a relative
    ``tol`` (a geometric scan, then bisection); None if none holds."""

def tune_pid(
    lin: LinearModel,
    K: ArrayLike,
    wc: float | ArrayLike,
    pm: float | ArrayLike = 60.0,
    motors: Motor | tuple[Motor, Motor] | None = None,
    alpha: float = 4.0,
    n_filter: float = 10.0,
) -> tuple[Pid, Pid]:
    """A PID per joint in front of the LQR loop ``u = -K x``: loop j (input j, output j)
    crosses over at ``wc[j]`` rad/s with phase margin ``pm[j]`` degrees (a scalar for both
    loops, or a pair), on the plant of ``loop_response``. ``C(s) = kp (1 + 1/(Ti s) +
    Td s/(Td/N s + 1))`` with ``Ti = alpha Td``, ``N = n_filter``; a PI when the loop needs
    phase lag. The reachable controller phase is (-90, +55.67] deg for the defaults; targets
    outside it, or whose tuned loop would be unstable, raise InvalidParameterError naming
    ``wc``/``pm`` (with the reachable range). Gains in the units of ``lin``'s inputs."""

def loop_response(
    lin: LinearModel,
    K: ArrayLike,
    w: float | ArrayLike,
    joint: int,
    motors: Motor | tuple[Motor, Motor] | None = None,
) -> complex | C128:
    """``G_j(j w) = [C (j w I - (A - B K))^-1 B]_jj`` for ``j = joint`` (0 or 1), times the
    motor's current lag ``1 / (tau_e j w + 1)`` (``tau_e = L/R``) with ``motors``: the plant
    the PID of that joint is tuned on. A complex for a scalar ``w``, else an array of its
    shape."""

def batch_spec(**kwargs: object) -> dict[str, object]:
    """The description of a batch as a plain, picklable dict (numpy arrays, numbers, strings),
    checked: the arguments of ``dip.simulate_batch`` without its sweep controls (``model``,
    ``x0``, ``t_end``, ``dt``, ``K``, ``control_dt``, ``u_max``, ``angle_limit``, ``x_ref``,
    ``u_ref``, ``log_every``, ``input``, ``pid``, ``motors``, ``i0``, ``q``, ``r``, ``m1``,
    ``m2``, ``l1``, ``l2``, ``gear``, ``v_max``, ``settle_tol``, ``simd``), plus ``shape`` (the broadcast
    batch shape), ``runs``, ``n_steps`` and ``samples`` (the most a run logs). Batch shapes
    that do not broadcast raise ShapeError naming both arguments."""

def simd_isa() -> str:
    """The widest vector instruction set of this CPU, which ``simulate_batch(simd="auto")``
    uses: ``"avx512"``, ``"avx2"`` or ``"sse2"``."""

def run_batch(
    spec: dict[str, object],
    start: int = 0,
    stop: int | None = None,
    threads: int | None = None,
    out: dict[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Runs ``start..stop`` (flat, C order; default all) of ``spec`` with the GIL released on
    ``threads`` threads (None: all cores) and returns per-run arrays of ``stop - start`` rows:
    ``x_final``, ``status`` (int8), ``t_final``, ``settle_time``, ``peak_angle``,
    ``peak_torque``, ``peak_voltage``, ``peak_current``, ``cost``, ``K``, ``done`` (bool) and,
    with ``log_every``, ``t``, ``x``, ``u``, ``n_samples``. With ``out`` it writes into those
    arrays in place. Ctrl-C stops the runs still going, writes the finished ones (``done``)
    and raises KeyboardInterrupt. The engine of ``dip.simulate_batch``."""
