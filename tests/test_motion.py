"""Moving objects (PAPER.md §4): trajectories, spins and the vertex worldlines of eq 12 and 13."""

import numpy as np
import pytest

from terrell.physics.lorentz import boost
from terrell.physics.motion import (
    AtRest,
    CallableObjectMotion,
    CircularOrbit,
    ConstantSpin,
    FixedOrientation,
    HyperbolicMotion,
    KeyframedObjectMotion,
    KeyframedSpin,
    ObjectMotion,
    Spin,
    UniformVelocity,
    gamma_of,
    matrix_to_quaternion,
    quaternion_to_matrix,
    rotation_matrix,
    vertex_positions,
    vertex_velocities,
)
from terrell.physics.worldlines import KeyframedMotion


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise")
    yield
    np.seterr(**old)


def _gauss_reference(fun, a, b, pieces=400, nodes=20):
    """A brute-force composite Gauss-Legendre integral, independent of the adaptive code."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    edges = np.linspace(a, b, pieces + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    pts = (mid[:, None] + half[:, None] * x).ravel()
    return float(np.sum(fun(pts).reshape(pieces, nodes) @ w * half))


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


CUBE = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])


# --------------------------------------------------------------------------------------------
# gamma
# --------------------------------------------------------------------------------------------


def test_gamma_of_matches_definition_and_is_stable_near_c():
    v = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.0, 0.48, 0.64]])
    np.testing.assert_allclose(gamma_of(v), [1.0, 1.25, 1.0 / 0.6], rtol=1e-15)
    eps = 1e-12
    g = gamma_of(np.array([1.0 - eps, 0.0, 0.0]))
    # (1 - b)(1 + b) = eps (2 - eps) is exact here, while 1 - b*b loses about 4 digits.
    assert g == pytest.approx(1.0 / np.sqrt(eps * (2.0 - eps)), rel=1e-4)
    assert gamma_of(np.zeros((2, 5, 3))).shape == (2, 5)
    with pytest.raises(ValueError):
        gamma_of(np.array([0.6, 0.8, 0.0]))


# --------------------------------------------------------------------------------------------
# Uniform motion
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99])
def test_uniform_proper_time_is_t_over_gamma(beta):
    m = UniformVelocity((1.0, 2.0, 3.0), (0.0, beta, 0.0))
    t = np.linspace(-10.0, 10.0, 11)
    np.testing.assert_allclose(m.proper_time(t), t * np.sqrt(1.0 - beta**2), rtol=1e-14)
    np.testing.assert_allclose(m.position(t)[:, 1], 2.0 + beta * t, rtol=1e-15)
    assert m.position(0.5).shape == (3,) and m.velocity(t).shape == (11, 3)
    assert np.all(m.acceleration(t) == 0.0)
    assert m.is_uniform and isinstance(m, ObjectMotion)


def test_at_rest():
    m = AtRest((1.0, 0.0, 0.0))
    t = np.array([-3.0, 0.0, 4.0])
    np.testing.assert_array_equal(m.proper_time(t), t)
    np.testing.assert_array_equal(m.position(t), np.tile([1.0, 0.0, 0.0], (3, 1)))
    assert m.is_uniform


def test_faster_than_light_rejected():
    with pytest.raises(ValueError):
        UniformVelocity((0, 0, 0), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError):
        CircularOrbit((0, 0, 0), 1.0, 1.0)


# --------------------------------------------------------------------------------------------
# Circular orbit
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("axis", [(0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (1, 2, -2)])
def test_orbit_speed_radius_sense_and_derivatives(axis):
    o = CircularOrbit((1.0, -2.0, 3.0), 5.0, 0.9, axis=axis, phase_deg=30.0)
    t = np.linspace(-20.0, 20.0, 101)
    g, v, a = o.position(t), o.velocity(t), o.acceleration(t)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 0.9, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(g - o.centre, axis=1), 5.0, rtol=1e-14)
    ax = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    # Counter-clockwise about the axis: (g - c) x v is along +axis with size r * speed.
    np.testing.assert_allclose(np.cross(g - o.centre, v) @ ax, 5.0 * 0.9, rtol=1e-13)
    np.testing.assert_allclose((g - o.centre) @ ax, 0.0, atol=1e-13)
    h = 1e-5
    np.testing.assert_allclose((o.position(t + h) - o.position(t - h)) / (2 * h), v, atol=1e-9)
    np.testing.assert_allclose((o.velocity(t + h) - o.velocity(t - h)) / (2 * h), a, atol=1e-9)
    np.testing.assert_allclose(o.proper_time(t), t * np.sqrt(1 - 0.81), rtol=1e-14)
    assert not o.is_uniform


def test_orbit_reference_direction():
    o = CircularOrbit((0.0, 0.0, 0.0), 2.0, 0.5)  # axis +y: e1 = +x, moving towards -z
    np.testing.assert_allclose(o.position(0.0), [2.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(o.velocity(0.0), [0.0, 0.0, -0.5], atol=1e-15)
    oz = CircularOrbit((0.0, 0.0, 0.0), 2.0, 0.5, axis=(0, 0, 1), phase_deg=90.0)
    np.testing.assert_allclose(oz.position(0.0), [0.0, 2.0, 0.0], atol=1e-15)
    ox = CircularOrbit((0.0, 0.0, 0.0), 2.0, 0.5, axis=(1, 0, 0))  # +y projected instead
    np.testing.assert_allclose(ox.position(0.0), [0.0, 2.0, 0.0], atol=1e-15)


# --------------------------------------------------------------------------------------------
# Hyperbolic motion
# --------------------------------------------------------------------------------------------


def _integrate_hyperbolic(x0, v0, a_rest, tau_end, steps=4000):
    """RK4 in proper time of dx/dτ = U, dU/dτ = (rest-frame acceleration boosted to the world).

    The proper acceleration (0, a_rest) in the instantaneous rest frame has world components
    L(−v)(0, a_rest), with L the boost of terrell.physics.lorentz.
    """

    def rhs(state):
        u4 = state[4:]
        v = u4[1:] / u4[0]
        acc4 = boost(np.concatenate([[0.0], a_rest]), -v)
        return np.concatenate([u4, acc4])

    g0 = 1.0 / np.sqrt(1.0 - v0 @ v0)
    state = np.concatenate([[0.0], x0, [g0], g0 * v0])
    h = tau_end / steps
    out = [state.copy()]
    for _ in range(steps):
        k1 = rhs(state)
        k2 = rhs(state + 0.5 * h * k1)
        k3 = rhs(state + 0.5 * h * k2)
        k4 = rhs(state + h * k3)
        state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(state.copy())
    taus = np.linspace(0.0, tau_end, steps + 1)
    return taus, np.array(out)


@pytest.mark.parametrize(
    "v0, acc",
    [
        ((0.0, 0.0, 0.0), (0.3, 0.0, 0.0)),
        ((0.0, 0.5, 0.0), (0.0, 0.8, 0.0)),
        ((-0.6, 0.0, 0.8 * 0.9), (0.2, 0.0, -0.24)),  # antiparallel: decelerates, turns back
    ],
)
def test_hyperbolic_closed_forms_against_integration(v0, acc):
    x0 = np.array([1.0, -2.0, 0.5])
    m = HyperbolicMotion(x0, v0, acc)
    taus, states = _integrate_hyperbolic(x0, np.asarray(v0, float), np.asarray(acc, float), 8.0)
    t = states[:, 0]
    np.testing.assert_allclose(m.position(t), states[:, 1:4], atol=1e-9)
    np.testing.assert_allclose(m.velocity(t), states[:, 5:] / states[:, 4:5], atol=1e-11)
    np.testing.assert_allclose(m.proper_time(t), taus, atol=1e-10)
    # Coordinate acceleration = derivative of the velocity; magnitude alpha / gamma^3.
    h = 1e-5
    dv = (m.velocity(t + h) - m.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(m.acceleration(t), dv, atol=1e-9)
    alpha = np.linalg.norm(acc)
    np.testing.assert_allclose(
        np.linalg.norm(m.acceleration(t), axis=1), alpha / gamma_of(m.velocity(t)) ** 3, rtol=1e-9
    )


def test_hyperbolic_small_acceleration_has_no_cancellation():
    v0 = (0.6, 0.0, 0.0)
    t = np.array([-5.0, 1e-3, 7.0])
    u = UniformVelocity((0.0, 0.0, 0.0), v0)
    for alpha in (1e-10, 0.0):
        m = HyperbolicMotion((0.0, 0.0, 0.0), v0, (alpha, 0.0, 0.0))
        # Differences from uniform motion are O(alpha t^2): ~1e-9 at most here.
        np.testing.assert_allclose(m.proper_time(t), u.proper_time(t), rtol=1e-9, atol=0)
        np.testing.assert_allclose(m.position(t), u.position(t), rtol=1e-9, atol=1e-300)


def test_hyperbolic_requires_parallel_velocity():
    with pytest.raises(ValueError, match="parallel"):
        HyperbolicMotion((0, 0, 0), (0.1, 0.1, 0.0), (1.0, 0.0, 0.0))
    HyperbolicMotion((0, 0, 0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))  # zero velocity is fine


# --------------------------------------------------------------------------------------------
# Keyframed and callable motion
# --------------------------------------------------------------------------------------------

KEY_T = [-2.0, 0.5, 1.5, 4.0]  # sampled from a 0.9c orbit, velocities reduced; peak 0.952c
KEY_P = [
    [2.976, -1.622, 0.487],
    [3.466, 0.429, -0.129],
    [3.201, 1.25, -0.375],
    [1.587, 2.678, -0.803],
]
KEY_V = [
    [0.508, 0.711, -0.213],
    [-0.128, 0.81, -0.243],
    [-0.352, 0.699, -0.21],
    [-0.713, 0.266, -0.08],
]


def test_keyframed_matches_keyframed_motion_vectorised():
    km = KeyframedMotion(KEY_T, KEY_P, KEY_V)
    m = KeyframedObjectMotion(KEY_T, KEY_P, KEY_V)
    t = np.concatenate([np.linspace(-4.0, 6.0, 157), KEY_T])
    np.testing.assert_allclose(m.position(t), [km.position(x) for x in t], atol=1e-14)
    np.testing.assert_allclose(m.velocity(t), [km.velocity(x) for x in t], atol=1e-14)
    inside = t[(t > -2.0) & (t < 4.0) & ~np.isin(t, KEY_T)]
    inside = inside[np.min(np.abs(inside[:, None] - np.array(KEY_T)), axis=1) > 1e-3]
    h = 1e-6
    dv = (m.velocity(inside + h) - m.velocity(inside - h)) / (2 * h)
    np.testing.assert_allclose(m.acceleration(inside), dv, atol=1e-7)
    assert np.all(m.acceleration(np.array([-3.0, 5.0])) == 0.0)


def test_keyframed_proper_time_accurate_to_1e9():
    m = KeyframedObjectMotion(KEY_T, KEY_P, KEY_V)
    assert m.proper_time(0.0) == 0.0

    def inv_gamma(x):
        return 1.0 / gamma_of(m.velocity(x))

    for t in (-3.0, -2.0, -0.7, 0.5, 1.0, 2.2, 4.0, 5.5):
        a, b = min(0.0, t), max(0.0, t)
        # Integrate each Hermite segment separately (the integrand has kinks at keyframes).
        edges = np.unique(np.clip(np.concatenate([[a, b], KEY_T]), a, b))
        ref = sum(
            _gauss_reference(inv_gamma, lo, hi)
            for lo, hi in zip(edges[:-1], edges[1:], strict=True)
        )
        ref = ref if t >= 0 else -ref
        assert m.proper_time(t) == pytest.approx(ref, abs=1e-9)


def test_keyframed_uniform_keys_give_t_over_gamma():
    v = np.array([0.3, 0.0, 0.9])
    t = np.array([-1.0, 2.0, 6.0])
    m = KeyframedObjectMotion(t, t[:, None] * v, np.tile(v, (3, 1)))
    q = np.linspace(-5.0, 10.0, 31)
    np.testing.assert_allclose(m.proper_time(q), q / gamma_of(v), atol=1e-13)


def test_callable_motion_derivatives_and_proper_time():
    A, w = 0.8, 0.7

    def f(t):
        return (A * np.sin(w * t), 0.2 * t, 1.0)

    m = CallableObjectMotion(f)
    t = np.linspace(-3.0, 5.0, 9)
    exact_v = np.stack([A * w * np.cos(w * t), np.full_like(t, 0.2), np.zeros_like(t)], axis=1)
    exact_a = np.stack([-A * w * w * np.sin(w * t), 0 * t, 0 * t], axis=1)
    np.testing.assert_allclose(m.velocity(t), exact_v, atol=1e-9)
    np.testing.assert_allclose(m.acceleration(t), exact_a, atol=1e-6)

    def inv_gamma(x):
        return np.sqrt(1.0 - (A * w * np.cos(w * x)) ** 2 - 0.04)

    tau = m.proper_time(t)
    ref = [np.sign(x) * _gauss_reference(inv_gamma, min(0.0, x), max(0.0, x)) for x in t]
    np.testing.assert_allclose(tau, ref, atol=1e-9)
    assert m.proper_time(2.0).shape == ()


# --------------------------------------------------------------------------------------------
# Spins and rotations
# --------------------------------------------------------------------------------------------


def test_quaternion_round_trip_all_branches():
    axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (-1, 2, 0.5)]
    angles = np.array([0.0, 0.3, 2.0, np.pi - 1e-9, np.pi, -2.5])
    for ax in axes:
        r = rotation_matrix(ax, angles)
        np.testing.assert_allclose(quaternion_to_matrix(matrix_to_quaternion(r)), r, atol=1e-14)
        np.testing.assert_allclose(
            r @ np.swapaxes(r, 1, 2), np.broadcast_to(np.eye(3), r.shape), atol=1e-15
        )


def test_constant_spin():
    s = ConstantSpin((0.0, 0.0, 2.0), 0.5)
    np.testing.assert_allclose(s.rotation(np.pi) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    tau = np.linspace(-4.0, 4.0, 9)
    h = 1e-6
    dr = (s.rotation(tau + h) - s.rotation(tau - h)) / (2 * h)
    for k in range(tau.size):
        np.testing.assert_allclose(
            dr[k] @ s.rotation(tau[k]).T, _skew(s.angular_velocity(tau)[k]), atol=1e-9
        )
    initial = rotation_matrix((1, 0, 0), 0.4)
    s2 = ConstantSpin((0, 1, 0), 2.0, initial)
    np.testing.assert_allclose(s2.rotation(0.0), initial, atol=1e-15)
    assert isinstance(s2, Spin) and not s2.is_fixed


def test_keyframed_spin_slerp_hold_and_angular_velocity():
    r0 = np.eye(3)
    r1 = rotation_matrix((0, 0, 1), 1.2)
    r2 = rotation_matrix((0, 0, 1), 1.2 + 1.5 * np.pi)  # short way: -0.5 pi from r1
    s = KeyframedSpin([0.0, 2.0, 3.0], np.stack([r0, r1, r2]))
    np.testing.assert_allclose(s.rotation(np.array([0.0, 2.0, 3.0])), [r0, r1, r2], atol=1e-14)
    np.testing.assert_allclose(s.rotation(1.0), rotation_matrix((0, 0, 1), 0.6), atol=1e-14)
    np.testing.assert_allclose(
        s.rotation(2.5), rotation_matrix((0, 0, 1), 1.2 - 0.25 * np.pi), atol=1e-14
    )
    np.testing.assert_allclose(s.rotation(-5.0), r0, atol=1e-15)
    np.testing.assert_allclose(s.rotation(9.0), r2, atol=1e-14)
    np.testing.assert_allclose(s.angular_velocity(1.0), [0.0, 0.0, 0.6], atol=1e-14)
    np.testing.assert_allclose(s.angular_velocity(2.5), [0.0, 0.0, -0.5 * np.pi], atol=1e-13)
    np.testing.assert_array_equal(s.angular_velocity(np.array([-1.0, 4.0])), np.zeros((2, 3)))


def test_rotation_checks():
    with pytest.raises(ValueError):
        FixedOrientation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError):
        FixedOrientation(2.0 * np.eye(3))


# --------------------------------------------------------------------------------------------
# Eq 12 and 13
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("beta", [0.5, 0.9, 0.99, 0.999999])
def test_eq12_rod_along_motion_has_length_over_gamma(beta):
    n = np.array([0.48, 0.0, 0.64]) / 0.8
    m = UniformVelocity((3.0, -1.0, 2.0), beta * n)
    L = 2.5
    rod = np.array([-0.5 * L * n, 0.5 * L * n])
    across = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])  # perpendicular: unchanged
    for t in (-7.0, 0.0, 3.3):
        ends = vertex_positions(rod, t, m, FixedOrientation())
        assert np.linalg.norm(ends[1] - ends[0]) == pytest.approx(
            L * np.sqrt(1 - beta**2), rel=1e-12
        )
        side = vertex_positions(across, t, m, FixedOrientation())
        assert np.linalg.norm(side[1] - side[0]) == pytest.approx(2.0, rel=1e-15)


@pytest.mark.parametrize("beta", [0.5, 0.99])
def test_eq12_worldline_is_at_rest_in_the_object_frame(beta):
    """Boosting the events (t, h(t) − p) into the object's frame gives back P at every time."""
    v = beta * np.array([0.0, 0.6, 0.8])
    m = UniformVelocity((1.0, 2.0, 3.0), v)
    for t in (-4.0, 0.0, 2.5):
        h = vertex_positions(CUBE, t, m, FixedOrientation())
        events = np.concatenate([np.full((8, 1), t), h - m.origin], axis=1)
        rest = boost(events, v)
        np.testing.assert_allclose(rest[:, 1:], CUBE, atol=1e-12)


@pytest.mark.parametrize("beta", [0.0, 0.5, 0.9, 0.99])
def test_eq13_reduces_to_eq12_for_uniform_motion(beta):
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    p = np.array([0.0, 1.0, -5.0])
    m = UniformVelocity(p, beta * n)
    t = np.array([-3.0, -1.0, 0.0, 0.5, 1.0, 2.0, 4.0, 9.0])
    got = vertex_positions(CUBE, t, m, FixedOrientation())
    if beta == 0.0:
        np.testing.assert_array_equal(got, p + CUBE)  # no contraction term at all
        return
    g = 1.0 / np.sqrt(1.0 - beta**2)
    eq12 = beta * n * t[:, None] + p + CUBE + (1.0 / g - 1.0) * (CUBE @ n)[:, None] * n
    np.testing.assert_allclose(got, eq12, rtol=0, atol=1e-14)
    # one shared time broadcasts
    np.testing.assert_allclose(
        vertex_positions(CUBE, 2.0, m, FixedOrientation()),
        vertex_positions(CUBE, np.full(8, 2.0), m, FixedOrientation()),
        atol=0,
    )


def test_eq13_uses_rotation_at_proper_time():
    beta = 0.8
    m = UniformVelocity((0.0, 0.0, 0.0), (beta, 0.0, 0.0))
    s = ConstantSpin((0, 0, 1), 1.0)
    t = 5.0
    tau = t * np.sqrt(1 - beta**2)
    x = rotation_matrix((0, 0, 1), tau) @ np.array([1.0, 0.0, 0.0])
    want = m.position(t) + x + (np.sqrt(1 - beta**2) - 1.0) * x[0] * np.array([1.0, 0, 0])
    np.testing.assert_allclose(
        vertex_positions(np.array([[1.0, 0, 0]]), t, m, s)[0], want, atol=1e-14
    )


@pytest.mark.parametrize(
    "motion, spin",
    [
        (CircularOrbit((0.0, 0.0, -10.0), 5.0, 0.9), ConstantSpin((0, 1, 0), 0.18 / 0.4359)),
        (
            HyperbolicMotion((0, 0, 0), (0.0, 0.0, -0.7), (0.0, 0.0, 0.4)),
            ConstantSpin((1, 1, 0), 1),
        ),
        (
            KeyframedObjectMotion(KEY_T, KEY_P, KEY_V),
            KeyframedSpin([-3.0, 4.0], np.stack([np.eye(3), rotation_matrix((0, 1, 1), 2.0)])),
        ),
        (UniformVelocity((0, 0, 0), (0.0, 0.0, 0.0)), FixedOrientation()),
    ],
)
def test_vertex_velocities_match_differences(motion, spin):
    P = 0.5 * CUBE
    # times away from keyframes (the keyframed acceleration jumps there)
    t = np.array([-1.3, -0.4, 0.2, 0.9, 1.2, 2.0, 2.7, 3.6])
    h = 1e-6
    fd = (vertex_positions(P, t + h, motion, spin) - vertex_positions(P, t - h, motion, spin)) / (
        2 * h
    )
    got = vertex_velocities(P, t, motion, spin)
    np.testing.assert_allclose(got, fd, atol=1e-8)
    # Below c for a sane object: size times proper acceleration and times spin rate << 1 (the
    # keyframes turn at a proper acceleration of order 10, so only a small object qualifies).
    small = vertex_velocities(0.1 * CUBE, t, motion, spin)
    assert np.all(np.linalg.norm(small, axis=1) < 1.0)


def test_corotating_cube_on_fast_orbit_turns_rigidly_below_c():
    # A cube turning once per orbit (spin rate omega * gamma per proper time) is a rigid body
    # rotating at omega about the orbit axis: each vertex moves at omega times its distance from
    # the axis. The orbit must be wide enough: at radius 5 the outer corners would need 1.08c.
    speed, radius = 0.9, 20.0
    o = CircularOrbit((0.0, 0.0, 0.0), radius, speed)
    gamma = 1.0 / np.sqrt(1 - speed**2)
    spin = ConstantSpin((0, 1, 0), speed / radius * gamma)
    t = np.linspace(0.0, 2 * np.pi * radius / speed, 50)
    P = np.repeat(CUBE, 50, axis=0)
    tt = np.tile(t, 8)
    speeds = np.linalg.norm(vertex_velocities(P, tt, o, spin), axis=1)
    r_axis = np.linalg.norm(vertex_positions(P, tt, o, spin)[:, [0, 2]], axis=1)
    np.testing.assert_allclose(speeds, r_axis * speed / radius, rtol=1e-13)
    assert 0.85 < speeds.min() and speeds.max() < 0.95


def test_max_vertex_speed_flags_eq13_beyond_validity():
    from terrell.physics.motion import max_vertex_speed

    gamma = 1.0 / np.sqrt(1 - 0.81)
    for radius, expect in ((20.0, 0.9452), (5.0, 1.0828)):  # rim speed omega * r_axis
        o = CircularOrbit((0.0, 0.0, 0.0), radius, 0.9)
        spin = ConstantSpin((0, 1, 0), 0.9 / radius * gamma)
        v = max_vertex_speed(CUBE, o, spin, 0.0, 2 * np.pi * radius / 0.9, 33)
        assert v == pytest.approx(expect, abs=1e-4)
