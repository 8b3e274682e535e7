"""The flown camera: constant proper acceleration along the view, integrated exactly (c = 1).

The state of a camera in free flight is its event (world time t̂, position x), its 4-velocity
u = (cosh φ, sinh φ n̂) — rapidity φ >= 0 and unit direction n̂ in the world frame, so
v = tanh φ n̂ and γ = cosh φ — its attitude, and its proper time τ. The attitude is the
(3, 3) rotation ``axes`` whose columns are the camera's right, up and back directions in the
**camera frame** of terrell (the frame of the pure boost L(v) of the world frame, in which
:class:`~terrell.scene.model.Camera` gives ``forward`` and ``up``): forward = −back.

A step of proper time dτ with the engine giving a proper acceleration α along the view
(α < 0: against it) is hyperbolic motion in the camera's instantaneous rest frame: with
ψ = |α| dτ and m̂ the thrust direction (camera frame),

    Δ = (sinh ψ / |α|, (cosh ψ − 1)/|α| m̂)         (displacement, camera frame)
    U = (cosh ψ, sinh ψ m̂)                            (new 4-velocity, camera frame)

both carried into the world frame by L(−v). This is exact for any step size (the thrust
direction is held fixed in the occupant's frame during a step), so the camera's speed
approaches c as tanh of the accumulated rapidity and never reaches it. The new 4-velocity is
normalised by construction: the state keeps φ and n̂, not the components of u, so
1 − β² = 1/cosh² φ has no cancellation even at γ = 10⁴.

The occupant's frame is carried along like a gyroscope (Fermi–Walker transport): each step's
rest frame is the pure boost of the previous one. Two boosts in different directions compose
to a boost and a rotation (Thomas–Wigner), so thrust across the velocity turns the attitude,
as seen in terrell's camera frame, about n̂ × m̂ by the Wigner angle (for perpendicular boosts
cos ε = (cosh φ + cosh ψ)/(1 + cosh φ cosh ψ)).

Speeds are capped at rapidity ``max_rapidity`` (default
:data:`~terrell.tolerances.MAX_FLIGHT_RAPIDITY`): a step that would exceed it thrusts until the
cap is reached and coasts for the rest of the step (the engine cuts out).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..tolerances import MAX_FLIGHT_RAPIDITY, SPEED_EPS
from .motion import rotation_matrix
from .worldlines import as_vector3

__all__ = ["FlightState", "TangentMotion", "look_rotation"]

_RIGHT, _UP, _BACK = np.eye(3)


def _boost_to_world(
    cosh_phi: float, sinh_phi: float, n: np.ndarray, t: float, x: np.ndarray
) -> tuple[float, np.ndarray]:
    """L(−v) (t, x): camera-frame components of a 4-vector -> world components."""
    nx = float(n @ x)
    return (
        cosh_phi * t + sinh_phi * nx,
        x + ((cosh_phi - 1.0) * nx + sinh_phi * t) * n,
    )


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation about a × b taking unit ``a`` to unit ``b`` (a·b > −1)."""
    k = np.cross(a, b)
    c = float(a @ b)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + kx + (kx @ kx) / (1.0 + c)


def _orthonormalise(m: np.ndarray) -> np.ndarray:
    """The rotation nearest to ``m`` (removes rounding drift; polar factor by SVD)."""
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def look_rotation(yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """The (3, 3) rotation of the camera's own axes for a turn (radians).

    ``yaw`` > 0 turns the view to the right (forward gains a component along right),
    ``pitch`` > 0 up, ``roll`` > 0 clockwise as the occupant sees it (up tilts to the right).
    Applied in that order, each about the camera's current axes; columns are the new right,
    up and back in the old camera axes.
    """
    return (
        rotation_matrix(_UP, -float(yaw))
        @ rotation_matrix(_RIGHT, float(pitch))
        @ rotation_matrix(_BACK, -float(roll))
    )


@dataclass(frozen=True)
class FlightState:
    """The flown camera at one event (see the module docstring for the model).

    Attributes
    ----------
    time : float
        World time t̂.
    position : (3,) float
        World-frame position at t̂.
    rapidity : float
        φ >= 0; speed β = tanh φ, γ = cosh φ.
    direction : (3,) float
        Unit direction of motion n̂ (world frame; +x when at rest).
    axes : (3, 3) float
        Columns right, up, back of the camera in its camera frame (a proper rotation).
    proper_time : float
        τ, the camera's proper time since the flight began.
    max_rapidity : float
        The speed cap, rapidity.
    """

    time: float
    position: np.ndarray
    rapidity: float
    direction: np.ndarray
    axes: np.ndarray
    proper_time: float = 0.0
    max_rapidity: float = MAX_FLIGHT_RAPIDITY

    @classmethod
    def from_camera(
        cls,
        time: float,
        position: Sequence[float],
        velocity: Sequence[float],
        forward: Sequence[float],
        up: Sequence[float],
        max_rapidity: float = MAX_FLIGHT_RAPIDITY,
    ) -> FlightState:
        """The state of a camera with this event, velocity (|v| < 1) and view (camera frame).

        The speed is clamped to ``max_rapidity``; ``up`` is made orthogonal to ``forward``.
        """
        v = as_vector3(velocity, "velocity")
        b = float(np.linalg.norm(v))
        if not b < 1.0:
            raise ValueError(f"speed |v| = {b:.6g} must be < 1 (units of c)")
        phi = min(float(np.arctanh(b)), float(max_rapidity)) if b > SPEED_EPS else 0.0
        n = v / b if b > SPEED_EPS else _RIGHT.copy()
        f = as_vector3(forward, "forward")
        f = f / np.linalg.norm(f)
        u = as_vector3(up, "up")
        u = u - (u @ f) * f
        if not np.linalg.norm(u) > 1e-9:
            raise ValueError("up must not be parallel to forward")
        u = u / np.linalg.norm(u)
        axes = np.stack([np.cross(f, u), u, -f], axis=1)
        return cls(
            float(time), as_vector3(position, "position"), phi, n, axes, 0.0, float(max_rapidity)
        )

    # -- derived quantities ----------------------------------------------------------------

    @property
    def beta(self) -> float:
        """Speed |v| = tanh φ, units of c (< 1)."""
        return math.tanh(self.rapidity)

    @property
    def gamma(self) -> float:
        """Lorentz factor γ = cosh φ = dt̂/dτ."""
        return math.cosh(self.rapidity)

    @property
    def velocity(self) -> np.ndarray:
        """Velocity ``(3,)`` in units of c, world frame."""
        return math.tanh(self.rapidity) * self.direction

    @property
    def four_velocity(self) -> np.ndarray:
        """u = (cosh φ, sinh φ n̂), ``(4,)``, world frame."""
        return np.concatenate(
            [[math.cosh(self.rapidity)], math.sinh(self.rapidity) * self.direction]
        )

    @property
    def forward(self) -> np.ndarray:
        """Unit view direction ``(3,)``, camera frame."""
        return -self.axes[:, 2]

    @property
    def up(self) -> np.ndarray:
        """Unit up vector ``(3,)``, camera frame."""
        return self.axes[:, 1].copy()

    def worldline(self) -> TangentMotion:
        """The straight worldline tangent to the flight at this event (a camera worldline)."""
        return TangentMotion(self.time, self.position, self.velocity)

    # -- changes ---------------------------------------------------------------------------

    def turned(self, yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0) -> FlightState:
        """The camera turned about its own axes (:func:`look_rotation`; radians)."""
        axes = _orthonormalise(self.axes @ look_rotation(yaw, pitch, roll))
        return dataclasses.replace(self, axes=axes)

    def stopped(self) -> FlightState:
        """At rest at the same event, looking where it looked (same camera-frame view)."""
        return dataclasses.replace(self, rapidity=0.0, direction=_RIGHT.copy())

    def advanced(self, dtau: float, acceleration: float = 0.0) -> FlightState:
        """The state after proper time ``dtau`` >= 0 under proper acceleration
        ``acceleration`` (units of c per unit time) along the view (< 0: against it).

        Exact hyperbolic motion for the step (module docstring); past the speed cap the
        engine cuts out and the camera coasts for the rest of the step.
        """
        dtau = float(dtau)
        if not dtau >= 0.0:
            raise ValueError(f"dtau must be >= 0, got {dtau}")
        alpha = abs(float(acceleration))
        state = self
        if alpha > 0.0 and dtau > 0.0:
            m = self.forward if acceleration > 0 else -self.forward
            psi = self._capped_rapidity(alpha * dtau, m)
            if psi > 0.0:
                state = self._thrust(psi, alpha, m)
                dtau -= psi / alpha
        return state._coast(max(dtau, 0.0))

    def _capped_rapidity(self, psi: float, m: np.ndarray) -> float:
        """The rapidity ψ' <= ψ of thrust along ``m`` that keeps φ within the cap."""
        ch, sh = math.cosh(self.rapidity), math.sinh(self.rapidity)
        along = float(self.direction @ m)

        def gamma_after(p: float) -> float:  # cosh φ' (rapidity composition)
            return ch * math.cosh(p) + sh * math.sinh(p) * along

        limit = math.cosh(self.max_rapidity)
        if gamma_after(psi) <= limit:
            return psi
        if along >= 0.0 and ch >= limit:
            return 0.0  # at the cap and thrust would only add speed
        # cosh φ'(p) is convex in p, <= limit at 0 (or falls first), > limit at ψ: bisect.
        lo, hi = 0.0, psi
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if gamma_after(mid) <= limit:
                lo = mid
            else:
                hi = mid
        return lo

    def _thrust(self, psi: float, alpha: float, m: np.ndarray) -> FlightState:
        ch, sh = math.cosh(self.rapidity), math.sinh(self.rapidity)
        n = self.direction
        # displacement and new 4-velocity in the camera frame, then into the world (L(−v))
        half = math.sinh(0.5 * psi)
        dt, dx = _boost_to_world(ch, sh, n, math.sinh(psi) / alpha, (2.0 * half * half / alpha) * m)
        _, us = _boost_to_world(ch, sh, n, math.cosh(psi), math.sinh(psi) * m)
        sinh_new = float(np.linalg.norm(us))
        phi = math.asinh(sinh_new)
        n_new = us / sinh_new if sinh_new > 0.0 else _RIGHT.copy()
        # Thomas–Wigner rotation W (new camera frame <- boosted old camera frame): it takes
        # the world's velocity seen after the two boosts to the world's velocity seen in the
        # new camera frame, −n̂'.
        ch_psi, sh_psi = math.cosh(psi), math.sinh(psi)
        mn = float(m @ n)
        seen = sh * n + (ch_psi - 1.0) * sh * mn * m + sh_psi * ch * m
        norm = float(np.linalg.norm(seen))
        axes = self.axes
        if norm > 0.0 and sinh_new > 0.0:
            w = _rotation_between(-seen / norm, -n_new)
            axes = _orthonormalise(w @ self.axes)
        return FlightState(
            self.time + dt,
            self.position + dx,
            phi if sinh_new > 0.0 else 0.0,
            n_new,
            axes,
            self.proper_time + psi / alpha,
            self.max_rapidity,
        )

    def _coast(self, dtau: float) -> FlightState:
        if dtau == 0.0:
            return self
        return dataclasses.replace(
            self,
            time=self.time + math.cosh(self.rapidity) * dtau,
            position=self.position + math.sinh(self.rapidity) * dtau * self.direction,
            proper_time=self.proper_time + dtau,
        )


class TangentMotion:
    """The uniform worldline through ``position`` at world time ``time`` with ``velocity``:
    f(t) = position + velocity (t − time), exact at ``time`` (a camera worldline)."""

    def __init__(self, time: float, position: Sequence[float], velocity: Sequence[float]):
        self.time = float(time)
        self.at = as_vector3(position, "position")
        self.constant_velocity = as_vector3(velocity, "velocity")

    def position(self, t: float) -> np.ndarray:
        return self.at + self.constant_velocity * (float(t) - self.time)

    def velocity(self, t: float) -> np.ndarray:
        return self.constant_velocity.copy()

    def __repr__(self) -> str:
        return (
            f"TangentMotion(time={self.time!r}, position={self.at.tolist()}, "
            f"velocity={self.constant_velocity.tolist()})"
        )
