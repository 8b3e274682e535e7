"""The flown camera (terrell.physics.flight) against closed forms of relativistic motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terrell.physics.flight import FlightState, look_rotation
from terrell.physics.lorentz import boost_matrix
from terrell.physics.worldlines import UniformMotion
from terrell.tolerances import MAX_FLIGHT_RAPIDITY

MINKOWSKI = np.diag([1.0, -1.0, -1.0, -1.0])


def _at_rest(forward=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0)) -> FlightState:
    return FlightState.from_camera(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), forward, up)


def _fly(state: FlightState, steps, acceleration: float) -> FlightState:
    for dtau in steps:
        state = state.advanced(dtau, acceleration)
    return state


def test_hyperbolic_motion_from_rest_matches_closed_form():
    """t = sinh(ατ)/α, x = (cosh(ατ) − 1)/α along the view, whatever the step sizes."""
    alpha = 0.7
    rng = np.random.default_rng(1)
    steps = rng.uniform(0.001, 0.05, 200)
    state = _fly(_at_rest(), steps, alpha)
    tau = float(steps.sum())
    assert state.proper_time == pytest.approx(tau, rel=1e-14)
    assert state.time == pytest.approx(math.sinh(alpha * tau) / alpha, rel=1e-12)
    want_x = np.array([0.0, 0.0, -(math.cosh(alpha * tau) - 1.0) / alpha])
    np.testing.assert_allclose(state.position, want_x, rtol=1e-12, atol=1e-12)
    assert state.rapidity == pytest.approx(alpha * tau, rel=1e-12)
    np.testing.assert_allclose(state.velocity, [0.0, 0.0, -math.tanh(alpha * tau)], rtol=1e-12)
    np.testing.assert_allclose(state.axes, np.eye(3), atol=1e-12)  # collinear: no rotation


def test_hyperbolic_motion_from_speed_and_braking():
    """Starting at rapidity φ0 along the view: t = (sinh(φ0+ατ) − sinh φ0)/α, and thrust
    against the view lowers the rapidity linearly through zero into reverse."""
    phi0 = 1.5
    state = FlightState.from_camera(
        2.0, (1.0, 2.0, 3.0), (math.tanh(phi0), 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
    )
    alpha, tau = 0.4, 2.5
    ahead = _fly(state, [tau / 50] * 50, alpha)
    assert ahead.time - 2.0 == pytest.approx(
        (math.sinh(phi0 + alpha * tau) - math.sinh(phi0)) / alpha, rel=1e-12
    )
    assert ahead.position[0] - 1.0 == pytest.approx(
        (math.cosh(phi0 + alpha * tau) - math.cosh(phi0)) / alpha, rel=1e-12
    )
    braking = _fly(state, [0.1] * 50, -0.5)  # ψ = −2.5: through rest at τ = 3, reversed
    assert braking.rapidity == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(braking.direction, [-1.0, 0.0, 0.0], atol=1e-12)
    assert braking.time - 2.0 == pytest.approx(
        (math.sinh(phi0 - 2.5) - math.sinh(phi0)) / -0.5, rel=1e-12
    )


def test_a_minute_of_full_throttle_never_reaches_light_speed():
    """α = 50 c/s for 60 s of proper time (rapidity 3000 without a cap) at 30 steps a second:
    the speed stays below 1, the camera is a valid scene camera, the clocks stay finite."""
    state = _fly(_at_rest(), [1.0 / 30.0] * 1800, 50.0)
    assert state.rapidity == pytest.approx(MAX_FLIGHT_RAPIDITY, rel=1e-12)
    assert state.beta < 1.0
    assert float(np.linalg.norm(state.velocity)) < 1.0
    UniformMotion(state.position, state.velocity)  # refuses |v| >= 1
    assert math.isfinite(state.time) and math.isfinite(state.gamma)
    assert state.proper_time == pytest.approx(60.0, rel=1e-12)
    # after the cap the engine is cut out: coasting at the capped speed
    coasting = state.advanced(1.0, 50.0)
    assert coasting.time - state.time == pytest.approx(math.cosh(MAX_FLIGHT_RAPIDITY), rel=1e-12)


def test_each_step_is_a_boost_of_rapidity_alpha_dtau_in_any_direction():
    """The relative rapidity of successive 4-velocities, cosh ψ = u·u', is α dτ for thrust in
    any direction (the proper acceleration is α), and u·u = 1, at speeds up to γ ~ 10^3."""
    state = FlightState.from_camera(
        0.0, (0.0, 0.0, 0.0), (0.0, 0.0, -math.tanh(3.0)), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
    )
    alpha, dtau = 2.0, 0.02
    for i in range(300):
        state = state.turned(yaw=0.01, pitch=0.003 * math.sin(i))
        u = state.four_velocity
        nxt = state.advanced(dtau, alpha if i % 3 else -alpha)
        u2 = nxt.four_velocity
        assert u2 @ MINKOWSKI @ u2 == pytest.approx(1.0, abs=1e-12 * u2[0] ** 2)
        # cosh ψ from u·u' (cancels like γ², so compared as sinh²(ψ/2) = (u·u' − 1)/2)
        rel = u @ MINKOWSKI @ u2
        assert (rel - 1.0) / 2.0 == pytest.approx(
            math.sinh(alpha * dtau / 2) ** 2, rel=1e-6, abs=1e-12 * u[0] * u2[0]
        )
        state = nxt
    assert state.beta < 1.0


def _polar(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lorentz matrix m = L(−v) diag(1, R): the velocity v and the rotation R."""
    v = m[1:, 0] / m[0, 0]
    rot = boost_matrix(v) @ m
    return v, rot[1:, 1:]


def test_thrust_across_the_velocity_composes_boosts_with_the_wigner_rotation():
    """Moving at rapidity φ along +x, a step of thrust along +y (camera frame): the new
    4-velocity and attitude equal the product of the two boost matrices, γ' = cosh φ cosh ψ,
    and the attitude turns about z by the Wigner angle
    cos ε = (cosh φ + cosh ψ)/(1 + cosh φ cosh ψ)."""
    phi, psi, alpha = 2.0, 1.2, 0.6
    state = FlightState.from_camera(
        0.0, (0.0, 0.0, 0.0), (math.tanh(phi), 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    )
    nxt = state.advanced(psi / alpha, alpha)
    assert nxt.gamma == pytest.approx(math.cosh(phi) * math.cosh(psi), rel=1e-12)
    # independent: the world <- new-rest-frame matrix as a product of 4x4 boosts
    rot4 = np.eye(4)
    rot4[1:, 1:] = state.axes
    w = math.tanh(psi) * state.forward  # camera-frame velocity of the thrust's boost
    m = boost_matrix(-state.velocity) @ boost_matrix(-w) @ rot4
    v_want, axes_want = _polar(m)
    np.testing.assert_allclose(nxt.velocity, v_want, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(nxt.axes, axes_want, atol=1e-12)
    turn = axes_want @ state.axes.T  # the Wigner rotation alone
    cos_eps = (math.cosh(phi) + math.cosh(psi)) / (1.0 + math.cosh(phi) * math.cosh(psi))
    assert (np.trace(turn) - 1.0) / 2.0 == pytest.approx(cos_eps, rel=1e-12)
    axis = np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]])
    np.testing.assert_allclose(np.abs(axis / np.linalg.norm(axis)), [0.0, 0.0, 1.0], atol=1e-12)
    # the position: the hyperbolic displacement carried into the world
    local = np.array([math.sinh(psi) / alpha, 0.0, 0.0, 0.0])
    local[1:] = (math.cosh(psi) - 1.0) / alpha * state.forward
    want = boost_matrix(-state.velocity) @ local
    assert nxt.time == pytest.approx(want[0], rel=1e-12)
    np.testing.assert_allclose(nxt.position, want[1:], rtol=1e-12, atol=1e-12)


def test_turning_is_about_the_cameras_own_axes():
    state = _at_rest()
    right = state.turned(yaw=0.3)
    np.testing.assert_allclose(right.forward, [math.sin(0.3), 0.0, -math.cos(0.3)], atol=1e-15)
    up = state.turned(pitch=0.2)
    np.testing.assert_allclose(up.forward, [0.0, math.sin(0.2), -math.cos(0.2)], atol=1e-15)
    rolled = state.turned(roll=0.1)
    np.testing.assert_allclose(rolled.up, [math.sin(0.1), math.cos(0.1), 0.0], atol=1e-15)
    np.testing.assert_allclose(rolled.forward, state.forward, atol=1e-15)
    r = look_rotation(0.4, -0.7, 1.1)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_from_camera_round_trips_and_stop_keeps_the_view():
    v = np.array([0.3, -0.5, 0.6])
    state = FlightState.from_camera(4.0, (1.0, 2.0, 3.0), v, (0.0, 1.0, 1.0), (0.0, 0.0, 1.0))
    np.testing.assert_allclose(state.velocity, v, rtol=1e-14)
    np.testing.assert_allclose(state.forward, np.array([0.0, 1.0, 1.0]) / math.sqrt(2), atol=1e-15)
    np.testing.assert_allclose(state.up, np.array([0.0, -1.0, 1.0]) / math.sqrt(2), atol=1e-15)
    stopped = state.stopped()
    assert stopped.beta == 0.0 and stopped.time == state.time
    np.testing.assert_allclose(stopped.axes, state.axes)
    line = state.worldline()
    np.testing.assert_array_equal(line.position(4.0), state.position)
    np.testing.assert_allclose(line.position(5.0), state.position + v, rtol=1e-14)
    with pytest.raises(ValueError, match="must be < 1"):
        FlightState.from_camera(0.0, (0, 0, 0), (1.0, 0.0, 0.0), (0, 0, -1), (0, 1, 0))
    with pytest.raises(ValueError, match="dtau"):
        state.advanced(-1.0)
