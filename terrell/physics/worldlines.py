"""Worldlines of cameras and objects, and camera orientation, in the world frame (c = 1).

A worldline gives the spatial position ``f(t)`` and velocity ``df/dt`` at world time ``t``
(PAPER.md §3: the camera trajectory f(t)). Three kinds exist:

- :class:`UniformMotion` — ``f(t) = position + velocity * t``;
- :class:`KeyframedMotion` — piecewise cubic Hermite through keyframes, C1 continuous;
- :class:`CallableMotion` — any Python callable ``f(t)``.

An :class:`Orientation` gives the view direction F(t) and up vector U(t), both expressed in the
camera's own (comoving) frame.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from ..tolerances import MAX_SPEED_EXCLUSIVE

__all__ = [
    "Worldline",
    "UniformMotion",
    "KeyframedMotion",
    "CallableMotion",
    "Orientation",
    "KeyframedOrientation",
    "as_vector3",
]


def as_vector3(value: Sequence[float] | np.ndarray, what: str = "vector") -> np.ndarray:
    """Return ``value`` as a finite float64 array of shape (3,), or raise ValueError."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,):
        raise ValueError(f"{what} must have 3 components, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what} must be finite, got {arr.tolist()}")
    return arr


def _check_speed(velocity: np.ndarray, what: str) -> None:
    speed = float(np.linalg.norm(velocity))
    if not speed < MAX_SPEED_EXCLUSIVE:
        raise ValueError(f"{what}: speed |v| = {speed:.6g} must be < 1 (units of c)")


@runtime_checkable
class Worldline(Protocol):
    """A timelike trajectory: position and velocity (units of c) at world time ``t``."""

    def position(self, t: float) -> np.ndarray:
        """Position ``(3,) float`` at world time ``t``."""
        ...

    def velocity(self, t: float) -> np.ndarray:
        """Velocity ``(3,) float`` (units of c, |v| < 1) at world time ``t``."""
        ...


class UniformMotion:
    """Uniform motion ``x(t) = position + velocity * t``.

    Parameters
    ----------
    position : (3,) float
        Position at world time t = 0.
    velocity : (3,) float
        Constant velocity in units of c; |velocity| < 1.
    """

    def __init__(self, position: Sequence[float], velocity: Sequence[float] = (0.0, 0.0, 0.0)):
        self.origin = as_vector3(position, "position")
        self.constant_velocity = as_vector3(velocity, "velocity")
        _check_speed(self.constant_velocity, "velocity")

    def position(self, t: float) -> np.ndarray:
        """Position ``(3,) float`` at world time ``t``."""
        return self.origin + self.constant_velocity * float(t)

    def velocity(self, t: float) -> np.ndarray:
        """Velocity ``(3,) float`` (units of c, |v| < 1) at world time ``t``."""
        return self.constant_velocity.copy()

    def __repr__(self) -> str:
        p, v = self.origin.tolist(), self.constant_velocity.tolist()
        return f"UniformMotion(position={p}, velocity={v})"


class KeyframedMotion:
    """C1 piecewise cubic Hermite motion through keyframes.

    Between keyframes the position is the cubic Hermite polynomial matching the positions and
    velocities at both ends, so position and velocity are continuous. Velocities not given are
    estimated by the finite-difference (Catmull–Rom style, non-uniform) rule; outside the
    keyframe range the motion continues uniformly with the end velocity.

    Parameters
    ----------
    times : (k,) float
        Strictly increasing keyframe times, k >= 2.
    positions : (k, 3) float
        Positions at the keyframe times.
    velocities : (k, 3) float, optional
        Velocities (units of c) at the keyframes.

    Raises
    ------
    ValueError
        If the times are not increasing, or the interpolated speed reaches 1 anywhere.
    """

    def __init__(
        self,
        times: Sequence[float],
        positions: Sequence[Sequence[float]],
        velocities: Sequence[Sequence[float]] | None = None,
    ):
        t = np.asarray(times, dtype=np.float64)
        p = np.asarray(positions, dtype=np.float64)
        if t.ndim != 1 or t.size < 2:
            raise ValueError("keyframes: at least 2 keyframes are needed")
        if p.shape != (t.size, 3):
            raise ValueError("keyframes: each keyframe needs a 3-component position")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(p))):
            raise ValueError("keyframes: times and positions must be finite")
        if np.any(np.diff(t) <= 0):
            raise ValueError("keyframes: times must be strictly increasing")
        if velocities is None:
            v = np.empty_like(p)
            with np.errstate(over="ignore", invalid="ignore"):  # inf: refused just below
                v[0] = (p[1] - p[0]) / (t[1] - t[0])
                v[-1] = (p[-1] - p[-2]) / (t[-1] - t[-2])
                if t.size > 2:
                    v[1:-1] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
        else:
            v = np.asarray(velocities, dtype=np.float64)
            if v.shape != p.shape or not np.all(np.isfinite(v)):
                raise ValueError("keyframes: each keyframe velocity needs 3 finite components")
        self.times, self.positions, self.velocities = t, p, v
        self._check_subluminal()

    def _check_subluminal(self) -> None:
        # The speed of a cubic segment is checked on a fine sampling of each segment.
        # A segment faster than light can overflow float64 on the way (a huge step in a short
        # time): its speed is then inf, and refused, without a numpy overflow warning.
        s = np.linspace(0.0, 1.0, 65)
        for i in range(self.times.size - 1):
            h = self.times[i + 1] - self.times[i]
            with np.errstate(over="ignore", invalid="ignore"):
                vel = self._segment_velocity(i, s, h)
                speed = np.linalg.norm(vel, axis=-1).max()
            if not speed < MAX_SPEED_EXCLUSIVE:
                raise ValueError(
                    f"keyframes: speed reaches {speed:.6g} between t = {self.times[i]:g} and "
                    f"t = {self.times[i + 1]:g}; it must stay < 1 (units of c)"
                )

    def _segment_velocity(self, i: int, s: np.ndarray, h: float) -> np.ndarray:
        p0, p1 = self.positions[i], self.positions[i + 1]
        m0, m1 = self.velocities[i] * h, self.velocities[i + 1] * h
        s = np.asarray(s)[..., None]
        d00 = 6 * s**2 - 6 * s
        d10 = 3 * s**2 - 4 * s + 1
        d01 = -6 * s**2 + 6 * s
        d11 = 3 * s**2 - 2 * s
        return (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / h

    def _locate(self, t: float) -> tuple[int, float, float]:
        i = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self.times.size - 2))
        h = self.times[i + 1] - self.times[i]
        return i, (t - self.times[i]) / h, h

    def position(self, t: float) -> np.ndarray:
        """Position ``(3,) float`` at world time ``t``."""
        t = float(t)
        if t <= self.times[0]:
            return self.positions[0] + self.velocities[0] * (t - self.times[0])
        if t >= self.times[-1]:
            return self.positions[-1] + self.velocities[-1] * (t - self.times[-1])
        i, s, h = self._locate(t)
        p0, p1 = self.positions[i], self.positions[i + 1]
        m0, m1 = self.velocities[i] * h, self.velocities[i + 1] * h
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        return h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1

    def velocity(self, t: float) -> np.ndarray:
        """Velocity ``(3,) float`` (units of c, |v| < 1) at world time ``t``."""
        t = float(t)
        if t <= self.times[0]:
            return self.velocities[0].copy()
        if t >= self.times[-1]:
            return self.velocities[-1].copy()
        i, s, h = self._locate(t)
        return self._segment_velocity(i, s, h)


class CallableMotion:
    """Motion given by a Python callable ``f(t) -> (3,)``.

    Parameters
    ----------
    f : callable
        World time -> position ``(3,)``.
    velocity : callable, optional
        World time -> velocity ``(3,)``; by default a central difference of ``f`` with step
        ``h`` (error O(h²) times the third derivative).
    h : float
        Step of the default central difference.
    """

    def __init__(
        self,
        f: Callable[[float], Sequence[float]],
        velocity: Callable[[float], Sequence[float]] | None = None,
        h: float = 1e-5,
    ):
        self._f = f
        self._df = velocity
        self._h = float(h)

    def position(self, t: float) -> np.ndarray:
        """Position ``(3,) float`` at world time ``t``."""
        return as_vector3(self._f(float(t)), "f(t)")

    def velocity(self, t: float) -> np.ndarray:
        """Velocity ``(3,) float`` (units of c, |v| < 1) at world time ``t``."""
        t = float(t)
        if self._df is not None:
            v = as_vector3(self._df(t), "df/dt(t)")
        else:
            v = (self.position(t + self._h) - self.position(t - self._h)) / (2 * self._h)
        _check_speed(v, f"velocity at t = {t:g}")
        return v


def _orthonormal_view(forward: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # scaled by the largest component first: any finite non-zero vector is a direction
    forward = forward / np.abs(forward).max() if np.any(forward) else forward
    up = up / np.abs(up).max() if np.any(up) else up
    nf = np.linalg.norm(forward)
    nu = np.linalg.norm(up)
    if nf == 0.0:
        raise ValueError("forward must not be the zero vector")
    if nu == 0.0:
        raise ValueError("up must not be the zero vector")
    f = forward / nf
    u = up / nu
    u = u - np.dot(u, f) * f
    nu2 = np.linalg.norm(u)
    if nu2 < 1e-9:
        raise ValueError("up must not be parallel to forward")
    return f, u / nu2


class Orientation:
    """Constant view direction F and up vector U in the camera's frame.

    Parameters
    ----------
    forward, up : (3,) float
        Non-zero, non-parallel vectors; ``up`` is orthogonalised against ``forward``.
    """

    def __init__(self, forward: Sequence[float], up: Sequence[float]):
        self._f, self._u = _orthonormal_view(as_vector3(forward, "forward"), as_vector3(up, "up"))

    def forward(self, t: float) -> np.ndarray:
        """Unit view direction ``(3,)`` at world time ``t``."""
        return self._f.copy()

    def up(self, t: float) -> np.ndarray:
        """Unit up vector ``(3,)``, orthogonal to forward, at world time ``t``."""
        return self._u.copy()


class KeyframedOrientation:
    """View direction and up vector interpolated between keyframes.

    Each keyframe's (forward, up) pair defines a rotation; rotations are interpolated by
    spherical linear interpolation of unit quaternions (constant angular speed per segment),
    held constant outside the keyframe range.
    """

    def __init__(
        self,
        times: Sequence[float],
        forwards: Sequence[Sequence[float]],
        ups: Sequence[Sequence[float]],
    ):
        t = np.asarray(times, dtype=np.float64)
        if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise ValueError("keyframes: times must be finite and strictly increasing")
        if len(forwards) != t.size or len(ups) != t.size:
            raise ValueError("keyframes: each keyframe needs forward and up")
        quats = []
        for f, u in zip(forwards, ups, strict=True):
            fw, uw = _orthonormal_view(as_vector3(f, "forward"), as_vector3(u, "up"))
            q = _matrix_to_quaternion(np.stack([np.cross(fw, uw), uw, -fw], axis=1))
            if quats and np.dot(quats[-1], q) < 0:
                q = -q
            quats.append(q)
        self.times = t
        self.quaternions = np.array(quats)

    def _basis(self, t: float) -> np.ndarray:
        t = float(t)
        if t <= self.times[0]:
            q = self.quaternions[0]
        elif t >= self.times[-1]:
            q = self.quaternions[-1]
        else:
            i = int(np.searchsorted(self.times, t, side="right") - 1)
            s = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
            q = _slerp(self.quaternions[i], self.quaternions[i + 1], s)
        return _quaternion_to_matrix(q)

    def forward(self, t: float) -> np.ndarray:
        """Unit view direction ``(3,)``, camera frame, at world time ``t``."""
        return -self._basis(t)[:, 2]

    def up(self, t: float) -> np.ndarray:
        """Unit up vector ``(3,)``, orthogonal to forward, at world time ``t``."""
        return self._basis(t)[:, 1]


def _slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    d = float(np.clip(np.dot(q0, q1), -1.0, 1.0))
    if d > 0.9995:
        q = q0 + s * (q1 - q0)
    else:
        th = np.arccos(d)
        q = (np.sin((1 - s) * th) * q0 + np.sin(s * th) * q1) / np.sin(th)
    return q / np.linalg.norm(q)


def _matrix_to_quaternion(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix ``(3, 3)``."""
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = np.empty(4)
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q = np.asarray(q, dtype=np.float64)
    return q / np.linalg.norm(q)


def _quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
