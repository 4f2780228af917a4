"""Linearization: physical uniform rods, agreement with python-control's numerical
linearization, analytic Jacobians vs central differences, input conventions, non-equilibria.
"""

import control
import numpy as np
import pytest
from conftest import assert_printed, assert_rel

import dip

# Physical joint torques [t1, t2] -> generalized [M1, M2] = T @ [t1, t2]  (M1 = t1 - t2).
T_JOINT = np.array([[1.0, -1.0], [0.0, 1.0]])

MODELS = {
    "uniform": dip.Model.uniform_rods(),
    "uniform+friction": dip.Model.uniform_rods(b1=0.3, b2=0.2),
    "paper": dip.Model.paper(),
    "paper+friction": dip.Model.paper().with_friction(0.1, 0.4),
    "links+friction": dip.Model.from_links(
        m1=1.2, l1=0.8, c1=0.3, I1=0.05, m2=0.7, l2=0.6, c2=0.25, I2=0.02, b1=0.05, b2=0.15
    ),
}
EQUILIBRIA = {"upright": [0.0, 0.0, 0.0, 0.0], "tilted": [0.3, 0.0, -0.2, 0.0]}
INPUTS = ["generalized", "joint"]


def _design_accel(model, x, u, input):
    """Accelerations straight from DESIGN.md's equations (independent of dip's code)."""
    p1, p2, p3, p4, p5 = model.coefficients
    b1, b2 = model.friction
    a1, w1, a2, w2 = x
    c, s = np.cos(a1 - a2), np.sin(a1 - a2)
    mass = np.array([[p1, p3 * c], [p3 * c, p2]])
    rhs = np.array([-p3 * s * w2**2 + p4 * np.sin(a1), p3 * s * w1**2 + p5 * np.sin(a2)])
    # Joint 1 friction on a1', joint 2 friction on the relative rate a2' - a1'.
    rhs += np.array([-b1 * w1 + b2 * (w2 - w1), -b2 * (w2 - w1)])
    rhs += T_JOINT @ u if input == "joint" else u
    return np.linalg.solve(mass, rhs)


def test_uniform_rods_known_discrepancy_poles():
    """The physical default (0.5 kg, 1 m uniform rods) has poles about +-7.189, +-2.680."""
    poles = dip.Model.uniform_rods().linearize().poles()
    np.testing.assert_array_equal(poles.imag, np.zeros(4))
    assert_printed(poles.real, [-7.189, -2.680, 2.680, 7.189], 3)


@pytest.mark.parametrize(
    "m1, m2, l1, l2, g",
    [(0.5, 0.5, 1.0, 1.0, 9.81), (1.3, 0.4, 0.7, 1.1, 9.81), (2, 3, 0.5, 0.25, 1.62)],
)
def test_uniform_rods_mass_matrix(m1, m2, l1, l2, g):
    """Uniform rods: M = [[(m1/3+m2) l1^2, m2 l1 l2/2], [., m2 l2^2/3]] (via p1..p3; p4, p5
    are the gravity terms), from_links with c = l/2, I = m l^2/12 agrees, and mass_matrix(x)
    is [[p1, p3 cos(a1-a2)], [., p2]]."""
    m = dip.Model.uniform_rods(m1=m1, m2=m2, l1=l1, l2=l2, g=g)
    expected = [
        (m1 / 3 + m2) * l1**2,
        m2 * l2**2 / 3,
        m2 * l1 * l2 / 2,
        (m1 / 2 + m2) * g * l1,
        m2 * g * l2 / 2,
    ]
    np.testing.assert_allclose(m.coefficients, expected, rtol=1e-14)
    links = dip.Model.from_links(
        m1=m1,
        l1=l1,
        c1=l1 / 2,
        I1=m1 * l1**2 / 12,
        m2=m2,
        l2=l2,
        c2=l2 / 2,
        I2=m2 * l2**2 / 12,
        g=g,
    )
    np.testing.assert_allclose(links.coefficients, expected, rtol=1e-14)
    x = np.array([0.7, 0.1, -0.4, 0.2])
    c = np.cos(1.1)
    p1, p2, p3 = expected[:3]
    np.testing.assert_allclose(
        m.mass_matrix(x), [[p1, p3 * c], [p3 * c, p2]], rtol=1e-14, atol=1e-15
    )


@pytest.mark.parametrize("input", INPUTS)
@pytest.mark.parametrize("name", MODELS)
def test_accel_matches_design_equations(name, input):
    """m.accel and m.deriv at random states/inputs solve DESIGN.md's equations of motion."""
    model = MODELS[name]
    rng = np.random.default_rng(7)
    for _ in range(5):
        x = rng.uniform(-2.0, 2.0, 4)
        u = rng.uniform(-3.0, 3.0, 2)
        expected = _design_accel(model, x, u, input)
        np.testing.assert_allclose(model.accel(x, u, input=input), expected, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            model.deriv(x, u, input=input),
            [x[1], expected[0], x[3], expected[1]],
            rtol=1e-12,
            atol=1e-12,
        )


@pytest.mark.parametrize("input", INPUTS)
@pytest.mark.parametrize("eq", EQUILIBRIA)
@pytest.mark.parametrize("name", MODELS)
def test_linearize_matches_control_linearize(name, eq, input):
    """m.linearize equals control.linearize of an nlsys calling m.deriv, at the same point.

    control.linearize uses forward differences with eps = 1e-6: the error is about
    eps/2 * |f''| (truncation) + 2 * 2.2e-16 * |f| / eps (round-off). The second derivatives
    of f are of the size of the entries of A (sines of the angles times the same lumped
    coefficients, rate-squared terms vanish at rest), so the error is ~1e-6 * max|A|. The
    tolerance is 1e-5 relative to max|[A B]|: ten times that bound; measured ~1.5e-6.
    """
    model = MODELS[name]
    x_eq = np.array(EQUILIBRIA[eq])
    lin = model.linearize(x_eq, input=input)
    np.testing.assert_array_equal(lin.x_eq, x_eq)
    np.testing.assert_allclose(lin.u_eq, model.gravity_input(x_eq, input=input), rtol=1e-14)
    assert lin.input == input
    np.testing.assert_allclose(model.deriv(x_eq, lin.u_eq, input=input), 0, atol=1e-12)

    sys = control.nlsys(
        lambda t, x, u, params: model.deriv(x, u, input=input),
        lambda t, x, u, params: x[[0, 2]],
        states=4,
        inputs=2,
        outputs=2,
    )
    ref = control.linearize(sys, x_eq, lin.u_eq)
    assert_rel(
        np.hstack([lin.A, lin.B]),
        np.hstack([ref.A, ref.B]),
        1e-5,
        f"[A B] vs control.linearize ({eq})",
    )
    np.testing.assert_allclose(lin.C, ref.C, rtol=0, atol=1e-9)  # exact output map
    np.testing.assert_array_equal(lin.D, np.zeros((2, 2)))


@pytest.mark.parametrize("input", INPUTS)
@pytest.mark.parametrize("name", MODELS)
def test_jacobians_match_central_differences(name, input):
    """m.jacobians(x, u) at random non-equilibrium states equals central differences of deriv.

    Step h = 1e-5: truncation h^2/6 * |f'''| ~ 1e-10 * |f'''|, round-off ~ 2e-16 |f| / h
    ~ 2e-11 |f|; 1e-7 relative to the largest entry leaves a wide margin for |f'''| ~ 100.
    """
    model = MODELS[name]
    rng = np.random.default_rng(11)
    h = 1e-5
    for _ in range(5):
        x = rng.uniform(-2.0, 2.0, 4)
        u = rng.uniform(-3.0, 3.0, 2)
        A, B = model.jacobians(x, u, input=input)
        A_fd = np.column_stack(
            [
                (model.deriv(x + h * e, u, input=input) - model.deriv(x - h * e, u, input=input))
                / (2 * h)
                for e in np.eye(4)
            ]
        )
        B_fd = np.column_stack(
            [
                (model.deriv(x, u + h * e, input=input) - model.deriv(x, u - h * e, input=input))
                / (2 * h)
                for e in np.eye(2)
            ]
        )
        assert_rel(A, A_fd, 1e-7, "jacobians A vs central differences")
        assert_rel(B, B_fd, 1e-7, "jacobians B vs central differences")


@pytest.mark.parametrize("name", MODELS)
def test_joint_vs_generalized_inputs(name):
    """B_joint = B_generalized @ [[1, -1], [0, 1]], A is the same; gravity inputs map by T."""
    model = MODELS[name]
    rng = np.random.default_rng(3)
    for x_eq in EQUILIBRIA.values():
        gen = model.linearize(x_eq, input="generalized")
        joint = model.linearize(x_eq, input="joint")
        np.testing.assert_allclose(joint.B, gen.B @ T_JOINT, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(joint.A, gen.A, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(T_JOINT @ joint.u_eq, gen.u_eq, rtol=1e-12, atol=1e-14)
    x = rng.uniform(-2.0, 2.0, 4)
    t = rng.uniform(-3.0, 3.0, 2)
    A_j, B_j = model.jacobians(x, t, input="joint")
    A_g, B_g = model.jacobians(x, T_JOINT @ t, input="generalized")
    np.testing.assert_allclose(B_j, B_g @ T_JOINT, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(A_j, A_g, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("input", INPUTS)
def test_non_equilibria_raise(input):
    """Nonzero rates, or a u_eq that does not hold the pendulum, raise NotEquilibriumError."""
    model = dip.Model.uniform_rods(b1=0.1, b2=0.1)
    tilted = np.array(EQUILIBRIA["tilted"])
    for rates in ([0.1, 0.0], [0.0, -0.1]):
        x = tilted.copy()
        x[[1, 3]] = rates
        with pytest.raises(dip.NotEquilibriumError):
            model.linearize(x, input=input)
    u_hold = model.gravity_input(tilted, input=input)
    model.linearize(tilted, u_hold, input=input)  # the right input is accepted
    with pytest.raises(dip.NotEquilibriumError):
        model.linearize(tilted, u_hold + np.array([0.05, 0.0]), input=input)
    with pytest.raises(dip.NotEquilibriumError):
        model.linearize(np.zeros(4), [0.0, 0.5], input=input)
    # The other convention's holding torque is wrong here (they differ when tilted).
    other = model.gravity_input(tilted, input="joint" if input == "generalized" else "generalized")
    with pytest.raises(dip.NotEquilibriumError):
        model.linearize(tilted, other, input=input)
    assert issubclass(dip.NotEquilibriumError, dip.DipError)
    assert issubclass(dip.NotEquilibriumError, ValueError)


def _poles(a):
    return dip.LinearModel(a, np.zeros((a.shape[0], 1))).poles()


def _assert_same_spectrum(got, want, tol):
    """Each of numpy's eigenvalues has its own match in ours (an optimal pairing)."""
    from scipy.optimize import linear_sum_assignment

    cost = np.abs(got[:, None] - want[None, :])
    rows, cols = linear_sum_assignment(cost)
    worst = cost[rows, cols].max()
    assert worst <= tol, f"{got} vs numpy {want}: {worst:.3e} > {tol:.3e}"


def _zero_torque_jacobian(model, x):
    """Central differences of the state derivative, as the simulator's step guard takes them."""

    def deriv(y):
        acc = model.accel(y, [0.0, 0.0])
        return np.array([y[1], acc[0], y[3], acc[1]])

    jac = np.zeros((4, 4))
    for j in range(4):
        h = 1e-6 * max(abs(x[j]), 1e-3)
        e = np.zeros(4)
        e[j] = h
        jac[:, j] = (deriv(x + e) - deriv(x - e)) / (2 * h)
    return jac


def test_poles_match_numpy_on_pendulum_jacobians():
    """Issue 9: nalgebra's Schur gave up on the Jacobians of undamped arms off upright
    (one real and one imaginary pair, or four +-re +-im), and simulate refused every dt."""
    rng = np.random.default_rng(9)
    for _ in range(300):
        m1, m2 = rng.uniform(0.05, 5.0, 2)
        l1, l2 = rng.uniform(0.1, 2.0, 2)
        friction = rng.uniform(0.0, 0.5, 2) if rng.random() < 0.3 else (0.0, 0.0)
        model = dip.Model.uniform_rods(m1, m2, l1, l2, b1=friction[0], b2=friction[1])
        a1, a2 = rng.uniform(-np.pi, np.pi, 2)
        w1, w2 = rng.normal(size=2) if rng.random() < 0.5 else (0.0, 0.0)
        x = np.array([a1, w1, a2, w2])
        a = _zero_torque_jacobian(model, x)
        _assert_same_spectrum(_poles(a), np.linalg.eigvals(a), 1e-9 * np.abs(a).sum())
        static = np.array([x[0], 0.0, x[2], 0.0])
        a = model.linearize(static).A
        _assert_same_spectrum(_poles(a), np.linalg.eigvals(a), 1e-9 * np.abs(a).sum())
    traj = dip.simulate(dip.Model.uniform_rods(1.0, 0.5, 1.0, 0.7), [-0.6, 0, -1.6, 0], 0.01, 1e-3)
    assert traj.status == "completed"


def _rotation(rng, n):
    return np.linalg.qr(rng.normal(size=(n, n)))[0]


def test_poles_match_numpy_on_random_and_structured_matrices():
    rng = np.random.default_rng(99)
    cases = []
    for n in range(1, 13):
        cases += [rng.normal(size=(n, n)) for _ in range(20)]
        cases += [rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-200, 200) for _ in range(5)]
    for n in (4, 6):
        for _ in range(30):
            # +- pairs: [[0, I], [K, 0]] has eigenvalues +-sqrt(eig K), real or imaginary.
            k = rng.normal(size=(n // 2, n // 2)) * 30.0
            z = np.zeros((n // 2, n // 2))
            a = np.block([[z, np.eye(n // 2)], [k, z]])
            cases.append(a)
            q = _rotation(rng, n)
            cases.append(q @ a @ q.T)
            # Badly scaled: D^-1 A D with D over twenty decades.
            d = 10.0 ** rng.uniform(-10, 10, n)
            cases.append(a * d[None, :] / d[:, None])
    # Repeated and defective eigenvalues, circulants (all eigenvalues of one modulus), zero.
    for n in (3, 4, 6):
        cases.append(np.roll(np.eye(n), 1, axis=1))
        cases.append(np.diag(np.full(n, 2.0)) + np.diag(np.ones(n - 1), 1))
        q = _rotation(rng, n)
        cases.append(q @ np.diag([1.5] * (n // 2) + [-1.5] * (n - n // 2)) @ q.T)
        cases.append(np.zeros((n, n)))
    for a in cases:
        want = np.linalg.eigvals(a)
        got = _poles(a)
        size = np.abs(a).sum()
        # Defective eigenvalues are determined only to eps^(1/k) of the matrix's size.
        defective = np.allclose(a, np.triu(a)) and np.any(np.diag(a, 1) != 0)
        tol = (1e-4 if defective else 1e-9) * size
        _assert_same_spectrum(got, want, tol)
        assert np.all(np.diff(got.real) >= 0)


def test_ranks_are_bounded_and_scale_free():
    """Issue 9: A * 1e110 made ctrb_rank hang (inf in A^3 B), a C of 1e308 entries made
    obsv_rank hang, a full 1e200 A panicked; ctrb() returned inf silently."""
    lin = dip.Model.paper().linearize()
    for scale in (1e-300, 1e-110, 1.0, 1e110, 1e300):
        big = dip.LinearModel(lin.A * scale, lin.B)
        assert big.ctrb_rank() == 4
        assert big.obsv_rank() == 4
    huge_c = dip.LinearModel(lin.A, lin.B, np.full((2, 4), 1e308))
    ones_c = dip.LinearModel(lin.A, lin.B, np.ones((1, 4)))
    assert huge_c.obsv_rank() == ones_c.obsv_rank() == np.linalg.matrix_rank(ones_c.obsv())
    assert dip.LinearModel(np.full((3, 3), 1e200), np.ones((3, 1))).ctrb_rank() == 1
    # Where the matrices are representable, the ranks are numpy's on python-control's.
    rng = np.random.default_rng(5)
    for _ in range(200):
        n, m = rng.integers(1, 7), rng.integers(1, 3)
        a = rng.normal(size=(n, n))
        b = rng.normal(size=(n, m)) @ np.diag(rng.random(m) < 0.7)  # sometimes a zero column
        if rng.random() < 0.5:  # block-diagonal A, B reaching one block only
            k = rng.integers(0, n)
            a[:k, k:] = a[k:, :k] = 0.0
            b[k:] = 0.0
        lm = dip.LinearModel(a, b, b.T)
        assert lm.ctrb_rank() == np.linalg.matrix_rank(control.ctrb(a, b))
        assert lm.obsv_rank() == np.linalg.matrix_rank(control.obsv(a, b.T))


def test_overflowing_ctrb_obsv_and_tf_raise_naming_the_argument():
    lin = dip.Model.paper().linearize()
    big = dip.LinearModel(lin.A * 1e110, lin.B)
    for method in (big.ctrb, big.obsv):
        with pytest.raises(dip.InvalidParameterError, match=r"invalid A = .*powers? of A"):
            method()
    # tf() returned a NaN denominator and inf numerators here.
    with pytest.raises(dip.InvalidParameterError, match=r"invalid A = .*characteristic"):
        big.tf()
    with pytest.raises(dip.InvalidParameterError, match=r"invalid C = .*numerator"):
        dip.LinearModel(lin.A, lin.B, np.full((2, 4), 1e308)).tf()
