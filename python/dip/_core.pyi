"""Type stubs for the Rust extension ``dip._core`` (re-exported by ``dip``).

State ``x = [a1, a1', a2, a2']`` (absolute angles from the upward vertical, rad, rad/s).
``input="generalized"``: ``u = [M1, M2]`` acts on ``a1``, ``a2`` (the paper's convention);
``input="joint"``: ``u = [t1, t2]`` physical joint torques, ``M1 = t1 - t2``, ``M2 = t2``.
``input=None`` (the default) is the model's own: generalized torques, or joint torques for an
underactuated model (``Model.with_actuation``), which refuses ``"generalized"`` wherever a
controller is designed or run.
Array arguments accept anything ``numpy.asarray(..., dtype=float64)`` accepts.

Each docstring here repeats, word for word, the Rust doc comment that is the compiled
object's ``__doc__`` (``tests/test_objects.py`` checks that they agree): edit both.
"""

from collections.abc import Sequence
from typing import Any, Callable, Literal, final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import Self, TypeAlias

__version__: str

Input: TypeAlias = Literal["generalized", "joint"]
Status: TypeAlias = Literal["completed", "non_finite", "angle_limit", "interrupted"]
F64: TypeAlias = NDArray[np.float64]
C128: TypeAlias = NDArray[np.complex128]

class DipError(ValueError):
    """Base of every error dip raises (a ValueError)."""

class InvalidParameterError(DipError):
    """An argument is outside its valid range or not finite (the message names it, its value
    and the valid range)."""

class ShapeError(DipError):
    """An array argument has the wrong shape (the message names it, the expected and the given
    shape)."""

class MassMatrixError(DipError):
    """The mass matrix is not (safely) positive definite for these parameters."""

class NotStabilizableError(DipError):
    """``(A, B)`` has an unstable mode that ``B`` cannot reach."""

class RiccatiError(DipError):
    """The Riccati equation has no accurate stabilizing solution (the residual is given)."""

class NotEquilibriumError(DipError):
    """The point given to ``linearize`` is not an equilibrium (the residual is given)."""

@final
class Model:
    """The double-pendulum model; holds no state. Build it with one of the static methods.

    Models are immutable values: equal when their coefficients, frictions, link lengths and
    label (the preset or constructor they came from) are; hashable; picklable."""

    @staticmethod
    def paper() -> Model:
        """The paper's preset (m = 0.5 kg, l = 1 m): reproduces its printed A, B, poles and K."""
    @staticmethod
    def dfki(design: str, model: str, *, simplify: bool = False) -> Model:
        """DFKI's identified parameter set ``design``/``model`` (``Model.dfki("C.1", "1.0")``; the
        13 sets of its ``data/system_identification/identified_parameters``, commit 1e8544e):
        links with inertias about the joint axes (a negative inertia about the centre of
        mass, as five sets have, is accepted through the lumped coefficients), rotor inertia
        ``Ir`` with gear ratio ``gr`` (elbow rotor mounted opposite), viscous ``b`` and Coulomb
        ``cf atan(100 w)`` friction. ``simplify=True``: the links alone, rotor inertia and
        both frictions zeroed, as every DFKI leaderboard simulates the robot (its
        ``sim_parameters.py``)."""
    @staticmethod
    def drake_acrobot() -> Model:
        """Drake's acrobot with its default (Spong's) parameters: m = 1, 1 kg, l = 1, 2 m,
        lc = 0.5, 1 m, Ic = 0.083, 0.33 kg m^2, b = 0.1, 0.1 N m s/rad, g = 9.81."""
    @staticmethod
    def gymnasium_acrobot() -> Model:
        """Gymnasium's Acrobot-v1: m = 1, 1 kg, l = 1, 1 m, centres of mass at 0.5 m, inertia
        1 kg m^2 about each, g = 9.8, no friction."""
    @staticmethod
    def human_arm(height: float, mass: float) -> Model:
        """A human arm (upper arm; forearm and hand) of a person of ``height`` (m) and body
        ``mass`` (kg), from Winter's anthropometric table (Biomechanics and Motor Control of
        Human Movement, 4th ed., Table 4.1 and Fig. 4.1): segment masses, lengths, centres of
        mass and radii of gyration as fractions of body mass and height. No friction."""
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
        cf1: float = 0.0,
        cf2: float = 0.0,
        cf_k: float = 100.0,
        inertia_about: Literal["com", "joint"] = "com",
    ) -> Model:
        """Two rigid links: mass (kg), length (m), centre of mass from the proximal joint (m),
        inertia (kg m^2) about the centre of mass (``inertia_about="com"``) or about the
        joint the link turns on (``"joint"``, as DFKI publishes it and Drake's plant sums it:
        ``I + m c^2``, accepted below ``m c^2`` while the mass matrix stays positive
        definite), gravity (m/s^2), joint viscous friction (N m s/rad; b2 acts on the
        relative rate a2' - a1') and Coulomb friction ``cf atan(cf_k w)`` (cf1, cf2 in N m,
        tending to (pi/2) cf; cf_k in s/rad, DFKI's 100)."""
    @staticmethod
    def from_coefficients(
        p1: float,
        p2: float,
        p3: float,
        p4: float,
        p5: float,
        b1: float = 0.0,
        b2: float = 0.0,
        *,
        p6: float = 0.0,
        cf1: float = 0.0,
        cf2: float = 0.0,
        cf_k: float = 100.0,
    ) -> Model:
        """From the lumped coefficients of DESIGN.md (mass matrix [[p1, p3 c + p6], [p3 c + p6,
        p2]]; ``p6`` the constant off-diagonal term of rotors, DFKI's ``-(gr^2 + gr) Ir``),
        viscous (b1, b2) and Coulomb friction (cf1, cf2, cf_k as in ``from_links``)."""
    def with_friction(self, b1: float, b2: float) -> Model:
        """A copy with other joint frictions ``b1``, ``b2`` (N m s/rad)."""
    def with_coulomb(self, cf1: float, cf2: float, cf_k: float = 100.0) -> Model:
        """A copy with other Coulomb frictions ``cf atan(cf_k w)`` on the joint rates: cf1, cf2
        (N m; the friction tends to (pi/2) cf), cf_k (s/rad, DFKI's 100). Linearized at rest,
        each joint's damping is ``b + cf cf_k``."""
    def with_motors(self, motors: Motor | tuple[Motor, Motor]) -> Model:
        """The links with the motors' rotor inertia and reflected friction ``B n^2`` folded in:
        the model to design a controller on for a motor loop. Rotor 1 turns at ``n1 a1'``;
        rotor 2 rides on link 1 and turns at ``a1' + n2 (a2' - a1')`` (the elbow motor's
        ``mounting="same"``) or ``a1' - n2 (a2' - a1')`` (``"opposite"``, DFKI's robots), so it
        adds to link 1's inertia and to the cross term, not only ``J n^2``: the fold of
        ``simulate(motors=)``'s plant. An underactuated model's passive joint has no motor:
        nothing is folded in there."""
    @property
    def coefficients(self) -> F64:
        """``[p1, p2, p3, p4, p5]``."""
    @property
    def friction(self) -> F64:
        """``[b1, b2]``."""
    @property
    def p6(self) -> float:
        """The constant off-diagonal mass term ``p6``, kg m^2 (rotors folded in; 0 for links)."""
    @property
    def coulomb(self) -> F64:
        """``[cf1, cf2]``, N m: the Coulomb friction coefficients."""
    @property
    def cf_k(self) -> float:
        """The sharpness of the smoothed Coulomb friction ``cf atan(cf_k w)``, s/rad."""
    @property
    def lengths(self) -> tuple[float, float] | None:
        """``(l1, l2)``, m, or None for a model from coefficients."""
    @property
    def actuated(self) -> Literal["both", "shoulder", "elbow"]:
        """Which joints have a motor: ``"both"``, ``"shoulder"`` (a pendubot) or ``"elbow"``
        (an acrobot)."""
    def with_actuation(self, actuated: Literal["both", "shoulder", "elbow"]) -> Model:
        """The same links driven at ``actuated``'s joints only: ``"both"``, ``"shoulder"``
        (a pendubot: the elbow is passive) or ``"elbow"`` (an acrobot: the shoulder is
        passive). An underactuated model's inputs are joint torques, one per driven joint
        (what ``input=None`` means for it): ``linearize`` gives ``B`` with one column,
        ``lqr`` a ``K`` of shape ``(1, 4)``, and ``simulate`` holds the passive joint's torque
        at exactly zero."""
    def accel(self, x: ArrayLike, u: ArrayLike | None = None, input: Input | None = None) -> F64:
        """Angular accelerations ``[a1'', a2'']``, shape (2,)."""
    def deriv(self, x: ArrayLike, u: ArrayLike | None = None, input: Input | None = None) -> F64:
        """State derivative ``x'``, shape (4,)."""
    def inverse_dynamics(self, x: ArrayLike, acc: ArrayLike, input: Input | None = None) -> F64:
        """The input that produces accelerations ``acc`` at state ``x``."""
    def gravity_input(self, x: ArrayLike, input: Input | None = None) -> F64:
        """The input that holds the pendulum at rest at the angles of ``x``."""
    def mass_matrix(self, x: ArrayLike) -> F64:
        """The mass matrix at the angles of ``x``, shape (2, 2)."""
    def energy(self, x: ArrayLike) -> float:
        """Kinetic + potential energy, J; potential zero with the centres of mass at pivot height."""
    def kinetic_energy(self, x: ArrayLike) -> float:
        """Kinetic energy of the links, J."""
    def friction_power(self, x: ArrayLike) -> float:
        """Power joint friction removes from the links, W (>= 0)."""
    def potential_energy(self, x: ArrayLike) -> float:
        """Potential energy, J; zero with the centres of mass at pivot height."""
    def jacobians(
        self, x: ArrayLike, u: ArrayLike | None = None, input: Input | None = None
    ) -> tuple[F64, F64]:
        """Analytic ``(df/dx (4, 4), df/du (4, 2))`` at any state and input."""
    def linearize(
        self,
        x_eq: ArrayLike | None = None,
        u_eq: ArrayLike | None = None,
        input: Input | None = None,
    ) -> LinearModel:
        """Exact linearization at an equilibrium (upright by default; ``u_eq=None`` takes the
        gravity-holding input). Outputs ``y = [a1, a2]``. Raises NotEquilibriumError."""

@final
class LinearModel:
    """``x' = A x + B u``, ``y = C x + D u`` (C defaults to I, D to 0).

    Immutable values: equal when the matrices, the equilibrium, the input kind and the driven
    joints are; hashable; picklable."""

    def __new__(
        cls, A: ArrayLike, B: ArrayLike, C: ArrayLike | None = None, D: ArrayLike | None = None
    ) -> Self: ...
    @property
    def A(self) -> F64:
        """The state matrix, shape (n, n)."""
    @property
    def B(self) -> F64:
        """The input matrix, shape (n, m)."""
    @property
    def C(self) -> F64:
        """The output matrix, shape (p, n)."""
    @property
    def D(self) -> F64:
        """The feedthrough matrix, shape (p, m)."""
    @property
    def x_eq(self) -> F64 | None:
        """The equilibrium state this model was linearized at (None if built from matrices)."""
    @property
    def u_eq(self) -> F64 | None:
        """The equilibrium input, shape (2,) in the convention of ``input`` (for an
        underactuated model both joint torques, the passive one 0); None if built from
        matrices."""
    @property
    def input(self) -> Input | None:
        """Which input convention B refers to ("generalized" or "joint"), None if built from
        matrices."""
    @property
    def actuated(self) -> Literal["both", "shoulder", "elbow"] | None:
        """Which joints the inputs drive (``"both"``, ``"shoulder"`` or ``"elbow"``: one column
        of ``B`` per driven joint), None if built from matrices."""
    @property
    def nstates(self) -> int:
        """n, the number of states."""
    @property
    def ninputs(self) -> int:
        """m, the number of inputs."""
    @property
    def noutputs(self) -> int:
        """p, the number of outputs."""
    def poles(self) -> C128:
        """Eigenvalues of A, sorted by real part then imaginary part."""
    def ctrb(self) -> F64:
        """The controllability matrix ``[B, A B, ..., A^(n-1) B]``, shape (n, n m)."""
    def ctrb_rank(self) -> int:
        """The numerical rank of ``ctrb()`` (n: controllable)."""
    def obsv(self) -> F64:
        """The observability matrix ``[C; C A; ...; C A^(n-1)]``, shape (n p, n)."""
    def obsv_rank(self) -> int:
        """The numerical rank of ``obsv()`` (n: observable)."""
    def tf(self) -> tuple[F64, F64]:
        """``(num (noutputs, ninputs, n+1), den (n+1,))``, highest power first, over the
        characteristic polynomial of A."""
    def closed_loop(self, K: ArrayLike) -> LinearModel:
        """``(A - B K, B, C - D K, D)``: the loop ``u = r - K x`` with new input r."""

@final
class Motor:
    """A DC motor with gearbox and supply limit, one per joint (motor 2 between the links).

    ``L di/dt = V - R i - kb n w``, ``|V| <= v_max``; joint torque ``n km i`` minus the
    reflected rotor inertia and friction ``J n^2 w'``, ``B n^2 w`` (``w``: the joint's rate).
    ``L, R, km, n, v_max > 0`` and ``kb, J, B >= 0``, finite.

    ``mounting``: which way the rotor turns against its joint, ``"same"`` (default) or
    ``"opposite"`` (DFKI's robots); it matters for the elbow motor, whose rotor rides on link 1
    (see ``Model.with_motors``).

    Immutable values: equal when all eight numbers and the mounting are; hashable; picklable;
    ``eval(repr(motor)) == motor``."""

    def __new__(
        cls,
        *,
        L: float,
        R: float,
        km: float,
        kb: float,
        J: float,
        B: float,
        n: float = 1.0,
        v_max: float = 6.0,
        mounting: Literal["same", "opposite"] = "same",
    ) -> Self: ...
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
    def with_gear(self, n: float) -> Motor:
        """A copy with gear ratio ``n`` (motor turns per joint turn)."""
    def with_mounting(self, mounting: Literal["same", "opposite"]) -> Motor:
        """A copy mounted the ``mounting`` way: ``"same"`` or ``"opposite"``."""
    @property
    def mounting(self) -> Literal["same", "opposite"]:
        """Which way the rotor turns against its joint: ``"same"`` or ``"opposite"``."""
    def with_supply(self, v_max: float) -> Motor:
        """A copy with supply limit ``v_max``, V."""
    @property
    def L(self) -> float:
        """Armature inductance, H."""
    @property
    def R(self) -> float:
        """Armature resistance, Ohm."""
    @property
    def km(self) -> float:
        """Torque constant, N m/A."""
    @property
    def kb(self) -> float:
        """Back-EMF constant, V s/rad."""
    @property
    def J(self) -> float:
        """Rotor inertia, kg m^2."""
    @property
    def B(self) -> float:
        """Rotor viscous friction, N m s/rad."""
    @property
    def n(self) -> float:
        """Gear ratio (motor turns per joint turn)."""
    @property
    def v_max(self) -> float:
        """Supply limit, V: the voltage saturates at +-v_max."""
    def speed_tf(self) -> tuple[list[float], list[float]]:
        """``km / (J L s^2 + (J R + B L) s + (B R + km kb))`` as ``(num, den)``."""
    def stall_torque(self) -> float:
        """``n km v_max / R``: the joint torque at rest with the full supply, N m."""
    def electrical_time_constant(self) -> float:
        """``L / R``, s."""
    def step_response(
        self, voltage: float, t_end: float, dt: float, locked: bool = False
    ) -> tuple[F64, F64, F64]:
        """``(t, current, rotor speed)`` of the motor alone from rest under a constant voltage
        (limited to the supply); ``locked=True`` holds the rotor still."""
    def voltage_for(self, torque: float, w: float) -> tuple[float, float]:
        """``(V, delivered torque)`` of the static inverse model, V limited to the supply.
        InvalidParameterError naming ``torque`` or ``w`` if one is not finite, or ``w`` if
        the back-EMF ``kb n w`` overflows."""

@final
class Pid:
    """A sampled PID on one joint angle: derivative on the measurement through the filter
    ``kd s / (tf s + 1)``, back-calculation anti-windup (tracking time ``tt``, default
    ``sqrt(Ti Td)``; a ``tt`` below the controller period acts as the period, which bleeds
    the excess in one sample), output limit ``out_max``. ``anti_windup=False`` turns the
    anti-windup off (then ``tt`` must be None).

    Immutable values: equal when the gains, limit and tracking time are; hashable;
    picklable; ``eval(repr(pid)) == pid`` (with ``inf`` defined)."""

    def __new__(
        cls,
        kp: float,
        ki: float = 0.0,
        kd: float = 0.0,
        tf: float = 0.0,
        out_max: float = ...,
        anti_windup: bool = True,
        tt: float | None = None,
    ) -> Self: ...
    @property
    def kp(self) -> float:
        """Proportional gain."""
    @property
    def ki(self) -> float:
        """Integral gain."""
    @property
    def kd(self) -> float:
        """Derivative gain."""
    @property
    def tf(self) -> float:
        """Derivative filter time constant, s (0: unfiltered)."""
    @property
    def out_max(self) -> float:
        """Output limit: ``|u| <= out_max`` (inf: none)."""
    @property
    def tt(self) -> float | None:
        """Anti-windup tracking time constant, s (None: anti-windup off)."""
    def frequency_response(self, w: float) -> complex:
        """``C(j w)`` of ``kp + ki/s + kd s/(tf s + 1)``, as a complex number (finite).
        InvalidParameterError naming ``w`` if it is not finite, or 0 with an integral term
        (its pole)."""

@final
class Trajectory:
    """A logged run of ``simulate``; time along axis 0.

    Equal when every field is (arrays element by element, NaN equal to NaN); picklable;
    not hashable (its arrays can be changed in place)."""

    t: F64
    """Sample times, s, shape (n,)."""
    x: F64
    """States, shape (n, 4)."""
    u: F64
    """Applied inputs, shape (n, 2), in the convention given by ``input``."""
    status: Status
    """"completed", "non_finite", "angle_limit" or "interrupted"."""
    message: str
    """A sentence on how the run ended."""
    steps: int
    """Plant steps taken."""
    t_final: float
    """Time at which the run ended, s."""
    x_final: F64
    """State at which the run ended (the last finite one), shape (4,)."""
    input: Input
    """"generalized" or "joint"."""
    torque: F64
    """Physical joint torques [t1, t2] acting on the links, shape (n, 2); with motors
    ``n km i``."""
    current: F64 | None
    """Armature currents, A, shape (n, 2); None without motors."""
    voltage: F64 | None
    """Armature voltages, V, shape (n, 2); None without motors."""
    def __len__(self) -> int: ...

class ControllerError(DipError):
    """A callable controller failed during a run (raised, or returned something other than
    two finite numbers). Raised from that error (its ``__cause__``, with the traceback);
    ``.trajectory`` holds the run up to the sample where it failed."""

@final
class Lqr:
    """LQR state feedback ``u = u_ref - K (x - x_ref)``, with optional PID on the angles.

    Holds a design, never a run's state: one object can drive any number of runs. Add a
    ``Schedule`` or a callable to it (``+``) for a feed-forward input.

    Parameters
    ----------
    K : (2, 4) or (1, 4)
        The gain, in the run's input kind; ``(1, 4)`` is the driven joint's row of an
        underactuated model (``Model.with_actuation``).
    x_ref : (4,), optional
        Set point (default upright at rest).
    u_ref : (2,), optional
        Feed-forward input at the set point (default: the input holding ``x_ref``).
    pid : Pid or (Pid, Pid), optional
        A PID per joint on the angle error ``x_ref - a``, added to the state feedback."""

    def __new__(
        cls,
        K: ArrayLike,
        *,
        x_ref: ArrayLike | None = None,
        u_ref: ArrayLike | None = None,
        pid: Pid | tuple[Pid, Pid] | None = None,
    ) -> Self: ...
    @property
    def K(self) -> F64:
        """The gain, shape (2, 4) or (1, 4)."""
    @property
    def x_ref(self) -> F64:
        """The set point, shape (4,)."""
    @property
    def u_ref(self) -> F64 | None:
        """The feed-forward input at the set point, shape (2,); None: the input holding x_ref."""
    @property
    def pid(self) -> tuple[Pid, Pid] | None:
        """The PID per joint, or None."""
    def __add__(self, other: _Controller, /) -> Sum: ...
    def __radd__(self, other: _Controller, /) -> Sum: ...

@final
class Schedule:
    """An open-loop input: ``u[i]`` from time ``t[i]`` on (``hold="zoh"``), or linear between
    the times (``hold="linear"``); before the first time and after the last, the end input.

    Times are seconds from the run's start, the inputs in the run's input kind (joint
    torques for an underactuated model, the passive column zero). A schedule whose times are
    a run's control instants and whose inputs are its ``Trajectory.u`` replays it exactly.

    Parameters
    ----------
    t : (n,)
        Times, s, finite and strictly increasing (n >= 1).
    u : (n, 2)
        Inputs, finite.
    hold : "zoh" or "linear"
        Zero-order hold (the default) or linear interpolation."""

    def __new__(
        cls, t: ArrayLike, u: ArrayLike, *, hold: Literal["zoh", "linear"] = "zoh"
    ) -> Self: ...
    @property
    def t(self) -> F64:
        """The times, s, shape (n,)."""
    @property
    def u(self) -> F64:
        """The inputs, shape (n, 2)."""
    @property
    def hold(self) -> Literal["zoh", "linear"]:
        """How the input holds between the times: "zoh" or "linear"."""
    def at(self, t: float) -> F64:
        """The input at time ``t`` (what a run samples at ``t``), shape (2,)."""
    def __len__(self) -> int: ...
    def __add__(self, other: _Controller, /) -> Sum: ...
    def __radd__(self, other: _Controller, /) -> Sum: ...

@final
class Sum:
    """The sum of controllers (``a + b``): at most one ``Lqr`` (the feedback) plus any
    ``Schedule`` or callable (feed-forward inputs added to its ``u_ref`` at each sample):
    ``u = u_ref + f1(t) + ... - K (x - x_ref) + PID``, then the run's ``u_max``. Without an
    ``Lqr``, the sum of the feed-forward inputs alone.

    Parameters
    ----------
    parts : sequence of Lqr, Schedule, Sum or callable
        Nested sums are flattened."""

    def __new__(cls, parts: Sequence[_Controller]) -> Self: ...
    @property
    def parts(self) -> tuple[_Controller, ...]:
        """The summed controllers, in order."""
    def __add__(self, other: _Controller, /) -> Sum: ...
    def __radd__(self, other: _Controller, /) -> Sum: ...

_Controller: TypeAlias = Lqr | Schedule | Sum | Callable[[float, F64], ArrayLike]

def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> tuple[F64, F64, C128]:
    """Continuous LQR ``(K, S, E)`` as python-control's ``lqr``: ``u = -K x``."""

def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> tuple[F64, F64, C128]:
    """Discrete LQR ``(K, S, E)`` as python-control's ``dlqr``."""

def c2d(A: ArrayLike, B: ArrayLike, dt: float) -> tuple[F64, F64]:
    """Zero-order-hold discretization ``(Ad, Bd)``."""

@final
class SwingUp:
    """A swing-up controller from hanging to upright (``swing_up``): energy shaping with
    partial feedback linearization while swinging, an LQR catch once ``x' S x < rho`` (angles
    wrapped to the nearest upright), left only above ``hysteresis * rho``. Joint torques;
    the passive joint's is exactly 0, each driven one clamped at ``u_max``. A ``controller``
    for ``simulate`` and ``simulate_batch`` (alone: not added to other controllers)."""

    @property
    def law(self) -> Literal["acrobot", "pendubot", "fully_actuated"]:
        """The law the model's actuation takes."""
    @property
    def u_max(self) -> float:
        """Torque limit of each driven joint, N m."""
    @property
    def rho(self) -> float:
        """The catch's entry level of ``x' S x``."""
    @property
    def hysteresis(self) -> float:
        """The catch is left above ``hysteresis * rho``."""
    @property
    def gains(self) -> list[tuple[str, float]]:
        """``[("kp", .), ("kd", .), ("ke", .), ("kick", .), ("kick_energy", .)]``."""
    @property
    def K(self) -> F64:
        """The catch's gain on joint torques, shape (2, 4), the passive joint's row zero."""
    @property
    def S(self) -> F64:
        """The catch's cost-to-go matrix, shape (4, 4)."""
    def cost_to_go(self, x: ArrayLike) -> float:
        """``x' S x`` at ``x``, angles wrapped to the nearest upright."""

def swing_up(
    model: Model,
    u_max: float,
    *,
    kp: float | None = None,
    kd: float | None = None,
    ke: float | None = None,
    kick: float | None = None,
    kick_energy: float | None = None,
    q: ArrayLike | None = None,
    r: ArrayLike | None = None,
    rho: float | None = None,
    samples: int = 32,
    hysteresis: float = 2.0,
) -> SwingUp:
    """The swing-up of ``model`` under the torque limit ``u_max`` (N m, each driven joint).

    The law follows ``model.actuated``: ``"elbow"`` (acrobot) Spong's collocated
    linearization ``q2'' = -kp (q2 - kick) - kd q2'`` plus the pumping torque
    ``ke u_max E_n q2'`` (``E_n``: the energy still missing over hanging's; ``kick`` rad of
    elbow set point while within ``kick_energy`` of hanging, since hanging at rest is an
    equilibrium); ``"shoulder"`` (pendubot) Fantoni-Lozano-Spong's energy law
    ``t1 = -(kd a1' + a0_1 + kp a1) / (-ke E_n / p1 + p2 / det M)``; ``"both"`` computed
    torque with the elbow held straight (``kp``, ``kd``) and Astrom-Furuta pumping
    ``a1'' = ke E_n sgn(a1')``.

    Parameters
    ----------
    model : Model
        The plant, as ``simulate`` runs it (its friction and rotors included).
    u_max : float
        Torque limit of each driven joint, N m (> 0).
    kp, kd, ke, kick, kick_energy : float, optional
        The swinging law's gains (units in the Rust docs, ``dip::swing_up``); defaults per law,
        tested on DFKI's v1 acrobot and pendubot, Drake's acrobot, uniform rods and the
        human arm.
    q, r : (4,), (2,), optional
        The catch's LQR weights on ``[a1, a1', a2, a2']`` and the joint torques (default
        ``[10, 1, 10, 1]``, ``[1, 1]``).
    rho : float, optional
        The catch's entry level; default: the largest level whose ``samples`` sampled states
        the saturated LQR brings back within 5 s, raised when the swing from hanging at rest
        does not catch with it within 10 s to the middle of the levels at which it does
        (the sampled states lie in every direction, the swing comes in along one path;
        ``dip::basin``).
    hysteresis : float
        Exit level over entry level (>= 1).
    """

def simulate(
    model: Model,
    x0: ArrayLike,
    t_end: float,
    dt: float,
    *,
    K: ArrayLike | None = None,
    control_dt: float | None = None,
    u_max: ArrayLike | None = None,
    angle_limit: float | None = None,
    x_ref: ArrayLike | None = None,
    u_ref: ArrayLike | None = None,
    log_every: int | None = None,
    input: Input | None = None,
    pid: Pid | tuple[Pid, Pid] | None = None,
    motors: Motor | tuple[Motor, Motor] | None = None,
    i0: ArrayLike | None = None,
    controller: _Controller | SwingUp | None = None,
) -> Trajectory:
    """Nonlinear closed loop: RK4 at ``dt``, ``u = u_ref - K (x - x_ref)`` sampled every
    ``control_dt`` and held, saturated at ``u_max``; stops on a non-finite state or
    ``|a_i| > angle_limit``. Releases the GIL; Ctrl-C raises KeyboardInterrupt.

    Parameters
    ----------
    model : Model
        The plant (the links; with ``motors``, the motors are added as states).
    x0 : (4,)
        Initial state ``[a1, a1', a2, a2']``.
    t_end, dt : float
        Run length (a multiple of ``dt``) and RK4 step, s. With ``motors`` a ``dt`` above
        the largest stable RK4 step of the plant is refused (the error names the limit).
    K : (2, 4), optional
        State-feedback gain (none: open loop, ``u = u_ref``); ``(1, 4)`` for an underactuated
        model (``Model.with_actuation``), whose driven joint it feeds: the passive joint's
        torque is exactly zero, whatever ``u_max`` says.
    control_dt : float, optional
        Controller period, a multiple of ``dt`` (default ``dt``).
    u_max : float or (2,), optional
        Input limit per channel (none by default).
    angle_limit : float, optional
        Stop when ``|a1|`` or ``|a2|`` exceeds it, rad.
    x_ref, u_ref : (4,), (2,), optional
        Set point and feed-forward input (default zero, and the input holding ``x_ref``).
    log_every : int, optional
        Log every that many plant steps (default 1).
    input : "generalized" or "joint", optional
        The convention of ``u``, ``K``, ``u_ref`` and ``u_max``; default the model's own:
        generalized torques, or joint torques for an underactuated model (which refuses
        ``"generalized"``).
    pid : Pid or (Pid, Pid), optional
        A PID per joint on the angle error ``x_ref - a``, added to the state feedback; all
        gains zero at an underactuated model's passive joint (as ``tune_pid`` gives).
    motors : Motor or (Motor, Motor), optional
        The armature currents become states; the controller's torque becomes a voltage
        through the motors' static inverse model, saturated at ``v_max``. An underactuated
        model's passive joint has none (whatever the pair says there): no rotor, current,
        voltage or torque.
    i0 : (2,), optional
        Initial armature currents, A (only with ``motors``; default zero).
    controller : Lqr, Schedule, Sum, SwingUp or callable, optional
        What drives the run, instead of ``K``, ``x_ref``, ``u_ref`` and ``pid`` (giving both
        is an error). A callable ``f(t, x) -> u`` gets the sample time and the mechanical
        state ``(4,)`` and returns the input ``(2,)``, under the GIL at every sample (slow).
        ``u_max``, ``input`` and the motors apply to every controller.

    Returns
    -------
    Trajectory
        The logged run; ``status`` and ``message`` say how it ended.

    Raises
    ------
    ControllerError
        A callable controller raised or returned something other than two finite numbers;
        raised from that error, with ``.trajectory`` the run up to that sample (its last
        sample is the state the callable got, its input NaN)."""

def joint_to_generalized(u: ArrayLike) -> F64:
    """Generalized torques ``[M1, M2] = [t1 - t2, t2]`` from joint torques ``u = [t1, t2]``."""

def generalized_to_joint(m: ArrayLike) -> F64:
    """Joint torques ``[t1, t2] = [M1 + M2, M2]`` from generalized torques ``m = [M1, M2]``."""

def torque_budget(
    model: Model, motors: Motor | tuple[Motor, Motor], a1: float, a2: float
) -> tuple[F64, F64]:
    """``(needed, available)``: joint torques ``|t1|, |t2|`` holding the links at rest at
    ``(a1, a2)``, and the stall torques ``n km v_max / R``, N m (0 at an underactuated
    model's passive joint, which has no motor)."""

def holds(
    model: Model,
    motors: Motor | tuple[Motor, Motor],
    n: float,
    *,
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
    ``r``; default diag(1, 0, 1, 0) and I) through ``motors`` (one for both joints, or a pair)
    at gear ratio ``n`` brings the arm from ``x0`` (default a1 = 0.1) to ``|x| < settle_tol``:
    ``(held, x_final, status)``. An underactuated model's passive joint has no motor: the
    LQR drives the other, ``r`` of the passive joint is not read."""

def min_gear_ratio(
    model: Model,
    motors: Motor | tuple[Motor, Motor],
    *,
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
    """The smallest gear ratio ``n`` in ``[n_lo, n_hi]`` with which ``holds`` is true, to a relative
    ``tol`` (a geometric scan, then bisection); None if none holds."""

def _min_holding_map(
    quantity: str,
    m1: ArrayLike,
    m2: ArrayLike | None,
    *,
    l1: float,
    l2: float,
    motors: Motor | tuple[Motor, Motor],
    lo: float,
    hi: float,
    tol: float,
    test: dict[str, Any],
    start: int = 0,
    stop: int | None = None,
    threads: int | None = None,
    progress: Callable[[int], object] | None = None,
    out: dict[str, np.ndarray] | None = None,
) -> dict[str, Any]:
    """The sizing search of ``quantity`` (``"n"``: the gear ratio, ``"v_max"``: the supply
    limit) over ``[lo, hi]`` for points ``start..stop`` (flat, C order) of the uniform rods of
    masses ``m1``, ``m2`` (broadcast; ``m2`` None: ``m1``) and lengths ``l1``, ``l2``, through
    ``motors``, with the hold test ``test`` (a dict of the keyword arguments of ``holds``), the
    points in parallel on ``threads`` threads with the GIL released. Returns
    ``{"shape", "lower", "upper", "done"}`` (the broadcast shape of the masses, then
    ``stop - start`` entries each; NaN for None; no ``shape`` with ``out``).
    ``progress(points_done)`` is called as points finish (returning False stops); with
    ``out`` it writes ``lower``, ``upper`` and ``done`` into those arrays in place. Ctrl-C
    stops the searches still going, writes the finished ones and raises KeyboardInterrupt."""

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
    loops, or a pair), on the plant of ``loop_response``. For an underactuated ``lin``
    (``lin.actuated``), one loop: the one input to the driven joint's angle, ``wc`` and ``pm``
    scalars, and the passive joint's PID all zeros. ``C(s) = kp (1 + 1/(Ti s) +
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
    the PID of that joint is tuned on. For an underactuated ``lin``, ``joint`` is the driven
    joint and the channel runs from the one input to its angle. A complex for a scalar ``w``,
    else an array of its shape."""

# The core's tables, which the Python package reads rather than repeats.
#: Status names indexed by the int8 ``status`` code of a batch result.
STATUS_NAMES: tuple[str, ...]
#: ``diag(Q)`` and ``diag(R)`` of the batch's LQR design and cost when ``q``/``r`` are None.
DEFAULT_Q: tuple[float, float, float, float]
DEFAULT_R: tuple[float, float]
#: Every column of a batch result, in order: ``(name, trailing shape, dtype, fill, logged)``;
#: ``None`` in the shape is the samples axis; ``logged`` columns come only with ``log_every``.
RESULT_COLUMNS: tuple[tuple[str, tuple[int | None, ...], str, float | int | bool, bool], ...]

def batch_spec(**kwargs: object) -> dict[str, object]:
    """The description of a batch as a plain, picklable dict (numpy arrays, numbers, strings),
    checked: the arguments of ``dip.simulate_batch`` without its sweep controls (``model``,
    ``x0``, ``t_end``, ``dt``, ``K``, ``control_dt``, ``u_max``, ``angle_limit``, ``x_ref``,
    ``u_ref``, ``log_every``, ``input``, ``pid``, ``motors``, ``i0``, ``q``, ``r``, ``m1``,
    ``m2``, ``l1``, ``l2``, ``n``, ``v_max``, ``settle_tol``, ``simd``), plus ``shape``
    (the broadcast batch shape), ``runs``, ``n_steps`` and ``samples`` (the most a run
    logs). Batch shapes that do not broadcast raise ShapeError naming both arguments."""

def _design_lqr(model: Model, q: ArrayLike | None = None, r: ArrayLike | None = None) -> F64:
    """The batch's LQR gain ``lqr(A, B, diag(q), diag(r))`` of ``model.linearize()``, errors
    naming ``q`` and ``r``."""

def _as_float_array(obj: object, name: str) -> F64:
    """``numpy.asarray(obj, dtype=float64)``, every failure an error naming ``name``."""

def _as_real(obj: object, name: str) -> float:
    """A real number as a float, every failure an error naming ``name``."""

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

def state_to_dfki(x: ArrayLike) -> F64:
    """dip's state ``[a1, a1', a2, a2']`` (``(4,)`` or ``(n, 4)``) as DFKI's ``[q1, q2, q1', q2']``:
    ``q1 = a1 + pi``, ``q2 = a2 - a1``, ``q1' = a1'``, ``q2' = a2' - a1'``. See ``dip.conventions``."""

def state_from_dfki(q: ArrayLike) -> F64:
    """DFKI's state ``[q1, q2, q1', q2']`` (``(4,)`` or ``(n, 4)``) as dip's ``[a1, a1', a2, a2']``."""

def rates_to_dfki(v: ArrayLike) -> F64:
    """dip's rates or accelerations ``[a1', a2']`` (``(2,)`` or ``(n, 2)``) as DFKI's ``[q1', q2']``."""

def rates_from_dfki(w: ArrayLike) -> F64:
    """DFKI's rates or accelerations ``[q1', q2']`` (``(2,)`` or ``(n, 2)``) as dip's ``[a1', a2']``."""

def torques_to_dfki(u: ArrayLike, *, input: Input) -> F64:
    """dip's input ``u`` of kind ``input`` (``(2,)`` or ``(n, 2)``) as DFKI's joint torques ``[u1, u2]``."""

def torques_from_dfki(u: ArrayLike, *, input: Input) -> F64:
    """DFKI's joint torques ``[u1, u2]`` (``(2,)`` or ``(n, 2)``) as dip's input of kind ``input``."""

@final
class Performance:
    """DFKI's performance-leaderboard figures of one run and its scores (``dip.benchmark``)."""

    @property
    def swingup_time(self) -> float:
        """Swing-up time, s: the time from which the tip stays above 90 % of ``l1 + l2`` to
        the end (inf if the run ends before ``0.99 t_final``)."""
    @property
    def success(self) -> bool:
        """Whether the tip stayed up to the end: ``swingup_time`` is before the last row."""
    @property
    def energy(self) -> float:
        """Mechanical energy spent, ``sum |dq u|`` over both joints, J."""
    @property
    def max_torque(self) -> float:
        """Largest ``|torque|``, N m."""
    @property
    def integrated_torque(self) -> float:
        """``sum |u| dt`` over both joints, N m s."""
    @property
    def torque_cost(self) -> float:
        """``sum u.u dt``, N^2 m^2 s."""
    @property
    def smoothness(self) -> float:
        """Standard deviation of the torque's changes from row to row, summed over the joints, N m."""
    @property
    def velocity_cost(self) -> float:
        """``sum (q1'^2 + q2'^2) dt`` in DFKI's (relative) rates, rad^2/s."""
    @property
    def swingups(self) -> int:
        """Number of swing-ups (rises above the height, more than 1 s apart)."""
    @property
    def uptime(self) -> float:
        """Time spent above the height, s."""
    @property
    def score_v1(self) -> float:
        """The v1 score, ``1 - sum w c / n`` (0 without success)."""
    @property
    def score_v2(self) -> float:
        """The v2 score, ``1 - (1/5) sum tanh(pi c / n)`` (0 without success)."""
    @property
    def score_v3(self) -> float:
        """The v3 score, ``uptime / 60 s``."""
    def as_dict(self) -> dict[str, float | bool | int]:
        """The fields by name, in order (``success`` a bool, ``swingups`` an int)."""

def performance(
    traj: Trajectory,
    model: Model | None = None,
    *,
    l1: float | None = None,
    l2: float | None = None,
    t_final: float = 10.0,
) -> Performance:
    """DFKI's performance figures of a ``simulate`` run ``traj`` (logged at every step): its
    rows but the final state (which DFKI does not save), its joint torques ``traj.torque``.
    The tip height needs ``l1``, ``l2`` (m): given, or the ``model``'s. See ``dip.benchmark``."""

def performance_of_rows(
    t: ArrayLike,
    x: ArrayLike,
    torque: ArrayLike,
    *,
    l1: float,
    l2: float,
    t_final: float = 10.0,
) -> Performance:
    """DFKI's performance figures of rows as DFKI scores them, every row: times ``t`` (N,), dip
    states ``x`` (N, 4) and joint torques ``torque`` (N, 2), the torque of a row held until the
    next (DFKI's files: ``dip.conventions.state_from_dfki`` of their states)."""
