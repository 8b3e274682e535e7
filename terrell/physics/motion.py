"""Moving objects (PAPER.md §4): origin trajectories g(t), spins R(τ) and vertex worldlines.

World frame, c = 1. An object's vertices rest at positions P around the object origin in the
object frame. The origin follows a trajectory g(t) (an :class:`ObjectMotion`) and the object
turns about its origin with a rotation R (a :class:`Spin`) that is a function of the object's
own **proper time** τ(t) = ∫₀ᵗ dt'/γ(t'). A vertex's world position at world time t is (eq 13)

    h(t) = g(t) + R P + (1/γ(t) − 1)(n(t)·R P) n(t),    R = R(τ(t)),  n = β/|β|,  β = dg/dt,

which for uniform motion without rotation is exactly eq 12 (Lorentz contraction of the
component along the motion by 1/γ). For accelerated or rotating objects eq 13 is the paper's
stated approximation: it contracts the instantaneous rest-frame shape and ignores the relativity
of simultaneity across the object. It is evaluated without a division by |β|, using

    (1/γ − 1)(n·x) n = −(β·x) β / (1 + 1/γ),

so β = 0 needs no special case.

Trajectories (all vectorised: ``t`` scalar gives ``(3,)``, ``t`` of shape ``(n,)`` gives
``(n, 3)``):

- :class:`AtRest`, :class:`UniformVelocity` — the uniform ones (``is_uniform`` is True);
- :class:`CircularOrbit` — constant speed on a circle;
- :class:`HyperbolicMotion` — uniform proper acceleration along a line, exact closed forms;
- :class:`KeyframedObjectMotion` — C1 cubic Hermite keyframes
  (:class:`~terrell.physics.worldlines.KeyframedMotion`), proper time by adaptive quadrature;
- :class:`CallableObjectMotion` — any Python callable, derivatives by central differences.

Spins: :class:`FixedOrientation`, :class:`ConstantSpin`, :class:`KeyframedSpin`. Quaternions are
unit ``(w, x, y, z)``, the convention of :mod:`terrell.physics.worldlines`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from ..tolerances import (
    HYPERBOLIC_PARALLEL_RTOL,
    MAX_SPEED_EXCLUSIVE,
    PROPER_TIME_QUADRATURE_TOL,
    ROTATION_MATRIX_ATOL,
)
from .worldlines import KeyframedMotion, as_vector3

__all__ = [
    "ObjectMotion",
    "AtRest",
    "UniformVelocity",
    "CircularOrbit",
    "HyperbolicMotion",
    "KeyframedObjectMotion",
    "CallableObjectMotion",
    "Spin",
    "FixedOrientation",
    "ConstantSpin",
    "KeyframedSpin",
    "gamma_of",
    "inverse_gamma_of",
    "inverse_gamma_at",
    "unit_vector",
    "contract",
    "uncontract",
    "vertex_positions",
    "vertex_velocities",
    "vertex_positions_from",
    "vertex_velocities_from",
    "max_vertex_speed",
    "spinning_vertex_speed",
    "spin_speed_drift_bound",
    "spin_speed_points",
    "rotation_matrix",
    "matrix_to_quaternion",
    "quaternion_to_matrix",
    "slerp",
    "nlerp",
]


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def _as_times(t: float | Sequence[float] | np.ndarray) -> tuple[np.ndarray, bool]:
    """Times as a finite ``(n,)`` float64 array, and whether the input was a scalar."""
    if type(t) is float and math.isfinite(t):  # the renderer's per-frame calls: no reductions
        return np.array([t]), True
    arr = np.asarray(t, dtype=np.float64)
    if arr.ndim > 1:
        raise ValueError(f"times must be a scalar or a 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("times must be finite")
    return np.atleast_1d(arr), arr.ndim == 0


def _shape_out(values: np.ndarray, scalar: bool) -> np.ndarray:
    return values[0] if scalar else values


def _speeds(velocity: np.ndarray) -> np.ndarray:
    v = np.asarray(velocity, dtype=np.float64)
    b = np.sqrt(np.einsum("...i,...i->...", v, v))
    if not np.all(b < MAX_SPEED_EXCLUSIVE):
        raise ValueError(f"speed |v| = {float(np.max(b)):.6g} must be < 1 (units of c)")
    return b


def inverse_gamma_of(velocity: np.ndarray) -> np.ndarray:
    """1/γ = √((1 − |v|)(1 + |v|)) of velocities ``(..., 3)``, shape ``(...)``.

    Raises
    ------
    ValueError
        If any |v| >= 1.
    """
    b = _speeds(velocity)
    return np.sqrt((1.0 - b) * (1.0 + b))


def inverse_gamma_at(motion: ObjectMotion, t: float | np.ndarray) -> np.ndarray:
    """1/γ of a motion at world times ``t``: ``motion.inverse_gamma(t)`` where the motion has
    that method, else :func:`inverse_gamma_of` its velocity.

    A motion whose speed approaches 1 (:class:`HyperbolicMotion`) gives 1/γ from its
    rapidity, exact where |v| itself rounds to 1 in float64.

    Raises
    ------
    ValueError
        If the velocity is used and some |v| >= 1.
    """
    own = getattr(motion, "inverse_gamma", None)
    if callable(own):
        return np.asarray(own(t), dtype=np.float64)
    return inverse_gamma_of(motion.velocity(t))


def gamma_of(velocity: np.ndarray) -> np.ndarray:
    """Lorentz factor γ of velocities ``(..., 3)`` (units of c), shape ``(...)``.

    Formed from (1 − |v|)(1 + |v|), which has no cancellation as |v| → 1.

    Raises
    ------
    ValueError
        If any |v| >= 1.
    """
    return 1.0 / inverse_gamma_of(velocity)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def contract(x: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Lorentz-contract offsets along the motion: x + (1/γ − 1)(n·x) n.

    Written as x − (β·x) β / (1 + 1/γ), exact for β = 0 and free of a division by |β|.

    Parameters
    ----------
    x : (..., 3) float
        Offsets from the object origin (already rotated, R P), world axes.
    velocity : (..., 3) float
        Origin velocity β, broadcastable against ``x``, |β| < 1.

    Returns
    -------
    (..., 3) float
        World-frame offsets at fixed world time.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(velocity, dtype=np.float64)
    k = 1.0 / (1.0 + inverse_gamma_of(v))
    return x - (_dot(v, x) * k)[..., None] * v


def uncontract(
    x: np.ndarray, velocity: np.ndarray, inverse_gamma: np.ndarray | float | None = None
) -> np.ndarray:
    """The inverse of :func:`contract`: x + (γ − 1)(n·x) n, world-frame offsets at fixed world
    time back to rest-frame ones (R P of eq 13).

    Written as x + (β·x) β γ² / (1 + γ), exact for β = 0.

    Parameters
    ----------
    x : (..., 3) float
        World-frame offsets from the object origin at one world time.
    velocity : (..., 3) float
        Origin velocity β, broadcastable against ``x``, |β| < 1.
    inverse_gamma : (...) float, optional
        1/γ where the motion gives it (:func:`inverse_gamma_at`: exact where |β| rounds to
        1); default: from ``velocity``.

    Returns
    -------
    (..., 3) float
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(velocity, dtype=np.float64)
    g = gamma_of(v) if inverse_gamma is None else 1.0 / np.asarray(inverse_gamma, np.float64)
    return x + (_dot(v, x) * g * g / (1.0 + g))[..., None] * v


# ---------------------------------------------------------------------------------------------
# Rotations and quaternions (w, x, y, z), vectorised
# ---------------------------------------------------------------------------------------------


def unit_vector(v: Sequence[float] | np.ndarray) -> np.ndarray | None:
    """``v / |v|`` for any finite non-zero vector ``(3,)``, None for the zero vector.

    Scaled by its largest component first, so that |v| neither overflows (components near
    1e308) nor underflows (components near 1e-320).
    """
    a = np.asarray(v, dtype=np.float64)
    scale = float(np.abs(a).max())
    if scale == 0.0 or not np.isfinite(scale):
        return None
    a = a / scale
    return a / float(np.linalg.norm(a))


def _unit_axis(axis: Sequence[float] | np.ndarray, what: str = "axis") -> np.ndarray:
    a = unit_vector(as_vector3(axis, what))
    if a is None:
        raise ValueError(f"{what} must not be the zero vector")
    return a


def rotation_matrix(axis: Sequence[float] | np.ndarray, angle: float | np.ndarray) -> np.ndarray:
    """Right-handed rotation about a fixed axis (Rodrigues' formula).

    Parameters
    ----------
    axis : (3,) float
        Rotation axis (normalised here; must be non-zero).
    angle : float or (n,) float
        Angles in radians, counter-clockwise seen from the tip of ``axis``.

    Returns
    -------
    (3, 3) or (n, 3, 3) float
    """
    a = _unit_axis(axis)
    ang, scalar = _as_times(angle)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    s = np.sin(ang)[:, None, None]
    # I + sin θ K + (1 − cos θ) K², with 1 − cos θ = 2 sin²(θ/2) (no cancellation).
    one_minus_c = 2.0 * np.sin(0.5 * ang)[:, None, None] ** 2
    r = np.eye(3) + s * k + one_minus_c * (k @ k)
    return _shape_out(r, scalar)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of unit quaternions ``(..., 4)`` (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    m = np.empty(q.shape[:-1] + (3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - w * z)
    m[..., 0, 2] = 2 * (x * z + w * y)
    m[..., 1, 0] = 2 * (x * y + w * z)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - w * x)
    m[..., 2, 0] = 2 * (x * z - w * y)
    m[..., 2, 1] = 2 * (y * z + w * x)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrix_to_quaternion(m: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` (w, x, y, z) with w >= 0 of rotations ``(..., 3, 3)``.

    Each is computed from the largest of 1 + tr, 1 + 2 m_ii − tr (Shepperd's rule), which keeps
    it accurate for every rotation.
    """
    m = np.asarray(m, dtype=np.float64)
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    cand = np.stack(
        [
            1.0 + tr,
            1.0 + 2 * m[..., 0, 0] - tr,
            1.0 + 2 * m[..., 1, 1] - tr,
            1.0 + 2 * m[..., 2, 2] - tr,
        ],
        axis=-1,
    )
    best = np.argmax(cand, axis=-1)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(cand, best[..., None], -1)[..., 0], 0.0))
    # The four classic branches; 4 q_best² = cand_best, the others from off-diagonal sums.
    d21, d02, d10 = (
        m[..., 2, 1] - m[..., 1, 2],
        m[..., 0, 2] - m[..., 2, 0],
        m[..., 1, 0] - m[..., 0, 1],
    )
    s01, s02, s12 = (
        m[..., 0, 1] + m[..., 1, 0],
        m[..., 0, 2] + m[..., 2, 0],
        m[..., 1, 2] + m[..., 2, 1],
    )
    branches = np.stack(
        [
            np.stack([0.25 * s, d21 / s, d02 / s, d10 / s], axis=-1),
            np.stack([d21 / s, 0.25 * s, s01 / s, s02 / s], axis=-1),
            np.stack([d02 / s, s01 / s, 0.25 * s, s12 / s], axis=-1),
            np.stack([d10 / s, s02 / s, s12 / s, 0.25 * s], axis=-1),
        ],
        axis=-2,
    )
    q = np.take_along_axis(branches, best[..., None, None], -2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where((q[..., :1] < 0.0), -q, q)


def _align_signs(q: np.ndarray) -> np.ndarray:
    """Flip quaternions ``(k, 4)`` so that consecutive ones have a non-negative dot product."""
    if q.shape[0] < 2:
        return q.copy()
    signs = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0, -1.0, 1.0)
    flips = np.concatenate([[1.0], np.cumprod(signs)])
    return q * flips[:, None]


def nlerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Normalised linear interpolation of unit quaternions ``(..., 4)`` at fractions ``s (...)``.

    The caller aligns signs (q0·q1 >= 0) for the short path; this is what a GPU does cheaply.
    """
    s = np.asarray(s, dtype=np.float64)[..., None]
    q = (1.0 - s) * q0 + s * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def slerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions ``(..., 4)`` at fractions ``s (...)``.

    Constant angular speed; the short path is taken (q1 is negated where q0·q1 < 0). Nearly
    equal quaternions (angle below ~1e-4 rad) fall back to :func:`nlerp`, which agrees there
    to rounding.
    """
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    s = np.asarray(s, dtype=np.float64)
    q1 = np.where((_dot(q0, q1) < 0.0)[..., None], -q1, q1)
    # Angle between them on the unit 3-sphere (half the rotation angle), from the chord:
    # accurate for small angles, unlike arccos of the dot product.
    angle = 2.0 * np.arcsin(np.clip(0.5 * np.linalg.norm(q1 - q0, axis=-1), 0.0, 1.0))
    small = angle < 1e-4
    th = np.where(small, 1.0, angle)
    w0 = np.where(small, 1.0 - s, np.sin((1.0 - s) * th) / np.sin(th))
    w1 = np.where(small, s, np.sin(s * th) / np.sin(th))
    q = w0[..., None] * q0 + w1[..., None] * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _rotation_vector_between(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Rotation vector θ a ``(..., 3)`` of q1 q0⁻¹ (world-frame axis a, short path, θ <= π)."""
    w0, v0 = q0[..., 0], q0[..., 1:]
    w1, v1 = q1[..., 0], q1[..., 1:]
    w = w1 * w0 + _dot(v1, v0)
    v = w0[..., None] * v1 - w1[..., None] * v0 - np.cross(v1, v0)
    flip = np.where(w < 0.0, -1.0, 1.0)
    w, v = w * flip, v * flip[..., None]
    sn = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(sn, w)
    scale = np.where(sn > 0.0, angle / np.where(sn > 0.0, sn, 1.0), 2.0)
    return v * scale[..., None]


# ---------------------------------------------------------------------------------------------
# Quadrature of the proper time
# ---------------------------------------------------------------------------------------------

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(8)


def _gauss(fun: Callable[[np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """8-point Gauss–Legendre integrals of ``fun`` over intervals ``[a, b]`` ``(m,)``."""
    half = 0.5 * (b - a)
    mid = 0.5 * (b + a)
    x = mid[:, None] + half[:, None] * _GL_NODES[None, :]
    vals = fun(x.ravel()).reshape(x.shape)
    return half * (vals @ _GL_WEIGHTS)


def _adaptive_pieces(
    fun: Callable[[np.ndarray], np.ndarray],
    a: np.ndarray,
    b: np.ndarray,
    tol: float = PROPER_TIME_QUADRATURE_TOL,
    max_levels: int = 16,
    max_pending: int = 65536,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split intervals ``[a, b]`` ``(m,)`` adaptively until 8-point Gauss is accurate.

    An interval is accepted when its Gauss integral and the sum over its two halves agree to
    ``tol`` times its length; the (more accurate) halves are kept. All pending intervals are
    processed together, one level at a time. The work is bounded: after ``max_levels``
    halvings, or when more than ``max_pending`` intervals wait, everything pending is accepted
    (this only happens with a noisy integrand, e.g. a differenced velocity).

    Returns
    -------
    owner : (p,) int
        Index of the original interval each accepted piece belongs to.
    lo, hi : (p,) float
        The accepted pieces.
    integral : (p,) float
        Their integrals.
    """
    owner = np.arange(a.size)
    lo, hi = np.asarray(a, dtype=np.float64).copy(), np.asarray(b, dtype=np.float64).copy()
    whole = _gauss(fun, lo, hi)
    out_owner, out_lo, out_hi, out_val = [], [], [], []
    for level in range(max_levels):
        mid = 0.5 * (lo + hi)
        left = _gauss(fun, lo, mid)
        right = _gauss(fun, mid, hi)
        ok = np.abs(left + right - whole) <= tol * np.abs(hi - lo)
        if level == max_levels - 1 or 2 * np.count_nonzero(~ok) > max_pending:
            ok[:] = True
        for arr, new in (
            (out_owner, np.concatenate([owner[ok], owner[ok]])),
            (out_lo, np.concatenate([lo[ok], mid[ok]])),
            (out_hi, np.concatenate([mid[ok], hi[ok]])),
            (out_val, np.concatenate([left[ok], right[ok]])),
        ):
            arr.append(new)
        keep = ~ok
        if not keep.any():
            break
        owner = np.concatenate([owner[keep], owner[keep]])
        lo, hi = np.concatenate([lo[keep], mid[keep]]), np.concatenate([mid[keep], hi[keep]])
        whole = np.concatenate([left[keep], right[keep]])
    o, lo, hi, val = (np.concatenate(x) for x in (out_owner, out_lo, out_hi, out_val))
    order = np.lexsort((lo, o))
    return o[order], lo[order], hi[order], val[order]


# ---------------------------------------------------------------------------------------------
# Origin trajectories
# ---------------------------------------------------------------------------------------------


@runtime_checkable
class ObjectMotion(Protocol):
    """The world-frame trajectory g(t) of an object's origin (c = 1).

    Every method takes ``t`` as a scalar (result ``(3,)`` or a scalar array) or ``(n,)``
    (result ``(n, 3)`` or ``(n,)``).
    """

    #: True only for :class:`~terrell.physics.motion.AtRest` and
    #: :class:`~terrell.physics.motion.UniformVelocity` (g linear in t).
    is_uniform: bool

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """g(t): ``(3,)`` or ``(n, 3)``."""
        ...

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """dg/dt (units of c, |v| < 1): ``(3,)`` or ``(n, 3)``."""
        ...

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt²: ``(3,)`` or ``(n, 3)``."""
        ...

    def proper_time(self, t: float | np.ndarray) -> np.ndarray:
        """τ(t) = ∫₀ᵗ dt'/γ(t'), τ(0) = 0: ``()`` or ``(n,)``."""
        ...


class UniformVelocity:
    """Uniform motion g(t) = position + velocity·t.

    Parameters
    ----------
    position : (3,) float
        Origin position at world time t = 0.
    velocity : (3,) float
        Constant velocity, units of c, |velocity| < 1.
    """

    is_uniform = True

    def __init__(self, position: Sequence[float], velocity: Sequence[float] = (0.0, 0.0, 0.0)):
        self.origin = as_vector3(position, "position")
        self.constant_velocity = as_vector3(velocity, "velocity")
        self._inv_gamma = float(inverse_gamma_of(self.constant_velocity))

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """g(t), world frame: ``(3,)`` for a scalar ``t``, ``(n, 3)`` for ``(n,)``."""
        tt, scalar = _as_times(t)
        return _shape_out(self.origin + tt[:, None] * self.constant_velocity, scalar)

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """dg/dt (units of c, |v| < 1): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        return _shape_out(np.broadcast_to(self.constant_velocity, (tt.size, 3)).copy(), scalar)

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt² (units of c per unit time): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        return _shape_out(np.zeros((tt.size, 3)), scalar)

    def proper_time(self, t: float | np.ndarray) -> np.ndarray:
        """τ = t/γ."""
        tt, scalar = _as_times(t)
        return _shape_out(tt * self._inv_gamma, scalar)

    def __repr__(self) -> str:
        p, v = self.origin.tolist(), self.constant_velocity.tolist()
        return f"UniformVelocity(position={p}, velocity={v})"


class AtRest(UniformVelocity):
    """An origin at rest at ``position`` (τ = t).

    Parameters
    ----------
    position : (3,) float
    """

    def __init__(self, position: Sequence[float] = (0.0, 0.0, 0.0)):
        super().__init__(position, (0.0, 0.0, 0.0))

    def __repr__(self) -> str:
        return f"AtRest(position={self.origin.tolist()})"


class CircularOrbit:
    """Constant-speed circular motion, counter-clockwise about ``axis`` (right-handed).

    g(t) = centre + radius (cos θ e₁ + sin θ e₂),  θ = phase + ω t,  ω = speed / radius,
    e₂ = â × e₁. The **reference direction** e₁ is world +x projected onto the orbit plane
    (perpendicular to â) and normalised; when the axis is within about 1e-6 rad of ±x it is
    world +y projected instead. For the default axis +y: e₁ = +x, e₂ = −z, so at phase 0 the
    object is at centre + radius·x̂ and moves towards −z.

    Parameters
    ----------
    centre : (3,) float
    radius : float
        > 0.
    speed : float
        Orbital speed in units of c, 0 <= speed < 1 (constant, so τ = t/γ).
    axis : (3,) float
        Orbit axis (normalised here).
    phase_deg : float
        Angle θ at t = 0 from e₁, degrees, counter-clockwise about the axis.
    """

    is_uniform = False

    def __init__(
        self,
        centre: Sequence[float],
        radius: float,
        speed: float,
        axis: Sequence[float] = (0.0, 1.0, 0.0),
        phase_deg: float = 0.0,
    ):
        self.centre = as_vector3(centre, "centre")
        self.radius = float(radius)
        self.speed = float(speed)
        if not (np.isfinite(self.radius) and self.radius > 0.0):
            raise ValueError(f"orbit radius must be > 0, got {radius!r}")
        if not (0.0 <= self.speed < MAX_SPEED_EXCLUSIVE):
            raise ValueError(f"orbit speed must be in [0, 1) (units of c), got {speed!r}")
        self.axis = _unit_axis(axis, "orbit axis")
        ref = np.array([1.0, 0.0, 0.0])
        e1 = ref - (ref @ self.axis) * self.axis
        if np.linalg.norm(e1) < 1e-6:
            ref = np.array([0.0, 1.0, 0.0])
            e1 = ref - (ref @ self.axis) * self.axis
        self.e1 = e1 / np.linalg.norm(e1)
        self.e2 = np.cross(self.axis, self.e1)
        self.phase = np.radians(float(phase_deg))
        self.angular_speed = self.speed / self.radius
        self._inv_gamma = float(np.sqrt((1.0 - self.speed) * (1.0 + self.speed)))

    def _angle(self, t: np.ndarray) -> np.ndarray:
        return self.phase + self.angular_speed * t

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """g(t), world frame: ``(3,)`` for a scalar ``t``, ``(n, 3)`` for ``(n,)``."""
        tt, scalar = _as_times(t)
        th = self._angle(tt)[:, None]
        g = self.centre + self.radius * (np.cos(th) * self.e1 + np.sin(th) * self.e2)
        return _shape_out(g, scalar)

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """dg/dt (units of c, |v| < 1): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        th = self._angle(tt)[:, None]
        return _shape_out(self.speed * (-np.sin(th) * self.e1 + np.cos(th) * self.e2), scalar)

    def inverse_gamma(self, t: float | np.ndarray) -> np.ndarray:
        """1/γ from the orbital speed (constant): exact where the velocity's norm, formed
        from its rounded components, reaches 1 in float64 (speed 1 - 1e-16)."""
        return np.full(np.shape(t), self._inv_gamma, dtype=np.float64)

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt² (units of c per unit time): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        th = self._angle(tt)[:, None]
        a = -self.speed * self.angular_speed * (np.cos(th) * self.e1 + np.sin(th) * self.e2)
        return _shape_out(a, scalar)

    def proper_time(self, t: float | np.ndarray) -> np.ndarray:
        """τ = t/γ (constant speed)."""
        tt, scalar = _as_times(t)
        return _shape_out(tt * self._inv_gamma, scalar)

    def __repr__(self) -> str:
        return (
            f"CircularOrbit(centre={self.centre.tolist()}, radius={self.radius}, "
            f"speed={self.speed}, axis={self.axis.tolist()}, "
            f"phase_deg={float(np.degrees(self.phase))})"
        )


class HyperbolicMotion:
    """Uniform proper acceleration along a straight line (hyperbolic motion), exact.

    The proper acceleration ``acceleration`` = α â is constant in the instantaneous rest frame.
    With u = γ v·â (the spatial 4-velocity component, u₀ at t = 0) the equation of motion is
    du/dt = α, so u = u₀ + α t and, exactly,

        v = u / √(1 + u²) â,      d²g/dt² = α / (1 + u²)^{3/2} â = α/γ³ â,
        g = position + t (u + u₀) / (√(1 + u²) + √(1 + u₀²)) â,
        τ = (asinh u − asinh u₀) / α,

    each written without cancellation (τ through asinh(u√(1+u₀²) − u₀√(1+u²)) when u and u₀
    have the same sign); α = 0 is uniform motion. Note that ``acceleration(t)`` is the
    coordinate acceleration, α/γ³ â, not the proper acceleration.

    Parameters
    ----------
    position : (3,) float
        Origin position at t = 0.
    velocity : (3,) float
        Velocity at t = 0, |v| < 1, parallel or antiparallel to ``acceleration`` (or zero).
    acceleration : (3,) float
        Proper acceleration vector α â (rest-frame), units of c per unit time.

    Raises
    ------
    ValueError
        If the velocity is neither zero nor parallel to the acceleration.
    """

    is_uniform = False

    def __init__(
        self,
        position: Sequence[float],
        velocity: Sequence[float],
        acceleration: Sequence[float],
    ):
        self.origin = as_vector3(position, "position")
        v0 = as_vector3(velocity, "velocity")
        acc = as_vector3(acceleration, "acceleration")
        inv_g0 = float(inverse_gamma_of(v0))
        acc_dir, v_dir = unit_vector(acc), unit_vector(v0)
        self.alpha = 0.0 if acc_dir is None else float(acc @ acc_dir)  # |α| without underflow
        b0 = 0.0 if v_dir is None else float(v0 @ v_dir)
        if self.alpha > 0.0:
            self.direction = acc_dir
            if v_dir is not None and (
                np.linalg.norm(np.cross(v_dir, self.direction)) > HYPERBOLIC_PARALLEL_RTOL
            ):
                raise ValueError(
                    "hyperbolic motion: the velocity must be zero or parallel to the acceleration"
                )
        elif b0 > 0.0:
            self.direction = v_dir
        else:
            self.direction = np.array([1.0, 0.0, 0.0])
        self.initial_velocity = v0
        self.proper_acceleration = acc
        self.u0 = float(v0 @ self.direction) / inv_g0
        self._g0 = float(np.sqrt(1.0 + self.u0 * self.u0))

    def _u(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = self.u0 + self.alpha * t
        return u, np.hypot(1.0, u)  # γ = √(1 + u²), without overflow for any finite u

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """g(t), world frame: ``(3,)`` for a scalar ``t``, ``(n, 3)`` for ``(n,)``."""
        tt, scalar = _as_times(t)
        u, g = self._u(tt)
        x = tt * (u + self.u0) / (g + self._g0)
        return _shape_out(self.origin + x[:, None] * self.direction, scalar)

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """dg/dt (units of c, |v| < 1): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        u, g = self._u(tt)
        return _shape_out((u / g)[:, None] * self.direction, scalar)

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt² (units of c per unit time): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        _, g = self._u(tt)
        with np.errstate(over="ignore"):  # α/γ³ is 0 where γ³ overflows
            return _shape_out((self.alpha / g**3)[:, None] * self.direction, scalar)

    def inverse_gamma(self, t: float | np.ndarray) -> np.ndarray:
        """1/γ = 1/√(1 + u²) at world times ``t``: exact where |v| = u/√(1 + u²) rounds to
        1 (|u| > 1e8), shape ``()`` or ``(n,)``."""
        tt, scalar = _as_times(t)
        _, g = self._u(tt)
        inv = 1.0 / g
        return inv[0] if scalar else inv

    def proper_time(self, t: float | np.ndarray) -> np.ndarray:
        """τ(t) = ∫₀ᵗ dt'/γ(t'), τ(0) = 0: ``()`` or ``(n,)``."""
        tt, scalar = _as_times(t)
        if self.alpha == 0.0:
            return _shape_out(tt / self._g0, scalar)
        u, g = self._u(tt)
        same = u * self.u0 > 0.0
        den = np.where(same, u * self._g0 + self.u0 * g, 1.0)
        tau_same = np.arcsinh(np.where(same, self.alpha * tt * (u + self.u0) / den, 0.0))
        tau_diff = np.arcsinh(u) - np.arcsinh(self.u0)
        return _shape_out(np.where(same, tau_same, tau_diff) / self.alpha, scalar)

    def __repr__(self) -> str:
        return (
            f"HyperbolicMotion(position={self.origin.tolist()}, "
            f"velocity={self.initial_velocity.tolist()}, "
            f"acceleration={self.proper_acceleration.tolist()})"
        )


class KeyframedObjectMotion:
    """Keyframed trajectory: C1 cubic Hermite between keyframes, uniform outside.

    The keyframes are validated (and missing velocities estimated) by
    :class:`~terrell.physics.worldlines.KeyframedMotion`, kept as ``keyframes``; this class
    evaluates the same Hermite polynomials vectorised. The acceleration is the second derivative
    of the cubic (piecewise linear in t, discontinuous at keyframes; zero outside). The proper
    time is integrated once at construction by adaptive 8-point Gauss–Legendre quadrature of
    √(1 − |v|²) on every segment (error below ``PROPER_TIME_QUADRATURE_TOL`` per unit time, far
    inside 1e-9 for any sane duration); a query adds a Gauss integral over part of one accepted
    piece.

    Parameters
    ----------
    times : (k,) float
        Strictly increasing keyframe times, k >= 2.
    positions : (k, 3) float
    velocities : (k, 3) float, optional
        Units of c; estimated from the positions when omitted.
    """

    is_uniform = False

    def __init__(
        self,
        times: Sequence[float],
        positions: Sequence[Sequence[float]],
        velocities: Sequence[Sequence[float]] | None = None,
    ):
        self.keyframes = KeyframedMotion(times, positions, velocities)
        self.times = self.keyframes.times
        self.positions = self.keyframes.positions
        self.velocities = self.keyframes.velocities
        _, lo, _, val = _adaptive_pieces(self._inv_gamma_inside, self.times[:-1], self.times[1:])
        self._piece_lo = lo
        self._piece_cum = np.concatenate([[0.0], np.cumsum(val)])  # T at each piece start
        self._inv_g_first = float(inverse_gamma_of(self.velocities[0]))
        self._inv_g_last = float(inverse_gamma_of(self.velocities[-1]))
        self._tau_zero = 0.0
        self._tau_zero = float(self._cumulative(np.zeros(1))[0])

    def _segments(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self.times.size - 2)
        h = self.times[i + 1] - self.times[i]
        s = np.clip((t - self.times[i]) / h, 0.0, 1.0)
        return i, s, h

    def _hermite(self, t: np.ndarray, order: int) -> np.ndarray:
        i, s, h = self._segments(t)
        p0, p1 = self.positions[i], self.positions[i + 1]
        m0, m1 = self.velocities[i] * h[:, None], self.velocities[i + 1] * h[:, None]
        s = s[:, None]
        if order == 0:
            c = (2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2)
            scale = 1.0
        elif order == 1:
            c = (6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s)
            scale = 1.0 / h[:, None]
        else:
            c = (12 * s - 6, 6 * s - 4, 6 - 12 * s, 6 * s - 2)
            scale = 1.0 / h[:, None] ** 2
        return (c[0] * p0 + c[1] * m0 + c[2] * p1 + c[3] * m1) * scale

    def _inv_gamma_inside(self, t: np.ndarray) -> np.ndarray:
        return inverse_gamma_of(self._hermite(t, 1))

    def _cumulative(self, t: np.ndarray) -> np.ndarray:
        """∫ from the first keyframe to t of dt'/γ, ``(n,)``."""
        t0, t1 = self.times[0], self.times[-1]
        inside = np.clip(t, t0, t1)
        j = np.clip(np.searchsorted(self._piece_lo, inside, side="right") - 1, 0, None)
        part = _gauss(self._inv_gamma_inside, self._piece_lo[j], inside)
        total = self._piece_cum[j] + part
        total = total + np.minimum(t - t0, 0.0) * self._inv_g_first
        total = total + np.maximum(t - t1, 0.0) * self._inv_g_last
        return total

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """g(t), world frame: ``(3,)`` for a scalar ``t``, ``(n, 3)`` for ``(n,)``."""
        tt, scalar = _as_times(t)
        g = self._hermite(tt, 0)
        before, after = tt < self.times[0], tt > self.times[-1]
        g[before] = self.positions[0] + np.outer(tt[before] - self.times[0], self.velocities[0])
        g[after] = self.positions[-1] + np.outer(tt[after] - self.times[-1], self.velocities[-1])
        return _shape_out(g, scalar)

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """dg/dt (units of c, |v| < 1): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        v = self._hermite(tt, 1)
        v[tt < self.times[0]] = self.velocities[0]
        v[tt > self.times[-1]] = self.velocities[-1]
        return _shape_out(v, scalar)

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt² (units of c per unit time): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        a = self._hermite(tt, 2)
        a[(tt < self.times[0]) | (tt > self.times[-1])] = 0.0
        return _shape_out(a, scalar)

    def proper_time(self, t: float | np.ndarray) -> np.ndarray:
        """τ(t) = ∫₀ᵗ dt'/γ(t'), τ(0) = 0: ``()`` or ``(n,)``."""
        tt, scalar = _as_times(t)
        return _shape_out(self._cumulative(tt) - self._tau_zero, scalar)

    def __repr__(self) -> str:
        return f"KeyframedObjectMotion({self.times.size} keyframes)"


class CallableObjectMotion:
    """A trajectory given by a Python callable ``f(t) -> (3,)`` (called once per time).

    Derivatives by central differences unless given: velocity (f(t+h) − f(t−h))/(2h), error
    ~h²|g'''|/6 + ε|g|/h (about 1e-10 for h = 1e-5); acceleration the central difference of the
    velocity callable with step ``h``, or without one the second difference
    (f(t+H) − 2f(t) + f(t−H))/H² with H = 100 h, error ~H²|g''''|/12 + 4ε|g|/H² (~1e-7). The
    proper time is integrated by adaptive Gauss–Legendre quadrature between the sorted query
    times (and 0), to 1e-11 per unit time (a differenced velocity is not smoother than that)
    plus the error of the velocity. Every evaluation calls ``f`` once per time, so this class
    is slow; prefer a closed form or keyframes for rendering.

    Parameters
    ----------
    f : callable
        World time (float) -> origin position ``(3,)``.
    velocity : callable, optional
        World time (float) -> velocity ``(3,)``, |v| < 1.
    h : float
        Central-difference step.
    """

    is_uniform = False

    def __init__(
        self,
        f: Callable[[float], Sequence[float]],
        velocity: Callable[[float], Sequence[float]] | None = None,
        h: float = 1e-5,
    ):
        self._f = f
        self._df = velocity
        self._h = float(h)
        if not (np.isfinite(self._h) and self._h > 0.0):
            raise ValueError(f"difference step h must be > 0, got {h!r}")

    def _eval(self, fun: Callable[[float], Sequence[float]], t: np.ndarray, what: str):
        return np.array([as_vector3(fun(float(x)), what) for x in t]).reshape(t.size, 3)

    def position(self, t: float | np.ndarray) -> np.ndarray:
        """g(t), world frame: ``(3,)`` for a scalar ``t``, ``(n, 3)`` for ``(n,)``."""
        tt, scalar = _as_times(t)
        return _shape_out(self._eval(self._f, tt, "f(t)"), scalar)

    def _velocity(self, tt: np.ndarray) -> np.ndarray:
        if self._df is not None:
            v = self._eval(self._df, tt, "velocity(t)")
        else:
            h = self._h
            v = (self._eval(self._f, tt + h, "f(t)") - self._eval(self._f, tt - h, "f(t)")) / (
                2.0 * h
            )
        _speeds(v)
        return v

    def velocity(self, t: float | np.ndarray) -> np.ndarray:
        """dg/dt (units of c, |v| < 1): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        return _shape_out(self._velocity(tt), scalar)

    def acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt² (units of c per unit time): ``(3,)`` or ``(n, 3)``."""
        tt, scalar = _as_times(t)
        if self._df is not None:
            h = self._h
            a = (
                self._eval(self._df, tt + h, "velocity(t)") - self._eval(self._df, tt - h, "v")
            ) / (2.0 * h)
        else:
            big = 100.0 * self._h
            a = (
                self._eval(self._f, tt + big, "f(t)")
                - 2.0 * self._eval(self._f, tt, "f(t)")
                + self._eval(self._f, tt - big, "f(t)")
            ) / (big * big)
        return _shape_out(a, scalar)

    def proper_time(self, t: float | np.ndarray) -> np.ndarray:
        """τ(t) = ∫₀ᵗ dt'/γ(t'), τ(0) = 0: ``()`` or ``(n,)``."""
        tt, scalar = _as_times(t)
        knots = np.unique(np.concatenate([tt, [0.0]]))
        tau = np.zeros(knots.size)
        if knots.size > 1:
            owner, _, _, val = _adaptive_pieces(
                lambda x: inverse_gamma_of(self._velocity(x)),
                knots[:-1],
                knots[1:],
                tol=max(PROPER_TIME_QUADRATURE_TOL, 1e-11),
                max_levels=10,
                max_pending=4096,
            )
            per = np.bincount(owner, weights=val, minlength=knots.size - 1)
            tau[1:] = np.cumsum(per)
        tau -= tau[np.searchsorted(knots, 0.0)]
        return _shape_out(tau[np.searchsorted(knots, tt)], scalar)


# ---------------------------------------------------------------------------------------------
# Spins: rotations as functions of proper time
# ---------------------------------------------------------------------------------------------


@runtime_checkable
class Spin(Protocol):
    """The object's rotation about its origin as a function of its proper time τ."""

    def rotation(self, tau: float | np.ndarray) -> np.ndarray:
        """R(τ): ``(3, 3)`` or ``(n, 3, 3)``, object axes -> world axes."""
        ...

    def angular_velocity(self, tau: float | np.ndarray) -> np.ndarray:
        """ω with dR/dτ = [ω]× R: ``(3,)`` or ``(n, 3)``, rad per unit proper time, world axes."""
        ...


def _check_rotation(m: np.ndarray, what: str) -> np.ndarray:
    m = np.asarray(m, dtype=np.float64)
    if m.shape[-2:] != (3, 3) or not np.all(np.isfinite(m)):
        raise ValueError(f"{what} must be finite 3x3 rotation matrices")
    err = np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max()
    if err > ROTATION_MATRIX_ATOL or np.any(np.linalg.det(m) < 0.0):
        raise ValueError(f"{what} must be rotations (orthonormal, determinant +1)")
    return m


class FixedOrientation:
    """A constant rotation R (no spin).

    Parameters
    ----------
    rotation : (3, 3) float, optional
        Orthonormal with determinant +1; object axes -> world axes. Default: identity.
    """

    is_fixed = True

    def __init__(self, rotation: np.ndarray | Sequence[Sequence[float]] | None = None):
        rotation = np.eye(3) if rotation is None else rotation
        self.matrix = _check_rotation(rotation, "rotation").copy()

    def rotation(self, tau: float | np.ndarray) -> np.ndarray:
        """R(τ): ``(3, 3)`` or ``(n, 3, 3)``, object axes -> world axes."""
        tt, scalar = _as_times(tau)
        return _shape_out(np.broadcast_to(self.matrix, (tt.size, 3, 3)).copy(), scalar)

    def angular_velocity(self, tau: float | np.ndarray) -> np.ndarray:
        """ω with dR/dτ = [ω]× R: ``(3,)`` or ``(n, 3)``, rad per unit proper time."""
        tt, scalar = _as_times(tau)
        return _shape_out(np.zeros((tt.size, 3)), scalar)


class ConstantSpin:
    """Rotation at a constant rate about a fixed world axis: R(τ) = Rot(axis, rate·τ) · initial.

    Parameters
    ----------
    axis : (3,) float
        World-frame axis (normalised here), right-handed.
    rate : float
        Radians per unit proper time.
    initial : (3, 3) float, optional
        R(0); default identity.
    """

    def __init__(
        self,
        axis: Sequence[float],
        rate: float,
        initial: np.ndarray | Sequence[Sequence[float]] | None = None,
    ):
        initial = np.eye(3) if initial is None else initial
        self.axis = _unit_axis(axis, "spin axis")
        self.rate = float(rate)
        if not np.isfinite(self.rate):
            raise ValueError(f"spin rate must be finite, got {rate!r}")
        self.initial = _check_rotation(initial, "initial rotation").copy()
        self.is_fixed = self.rate == 0.0

    def rotation(self, tau: float | np.ndarray) -> np.ndarray:
        """R(τ): ``(3, 3)`` or ``(n, 3, 3)``, object axes -> world axes."""
        tt, scalar = _as_times(tau)
        return _shape_out(rotation_matrix(self.axis, self.rate * tt) @ self.initial, scalar)

    def angular_velocity(self, tau: float | np.ndarray) -> np.ndarray:
        """ω with dR/dτ = [ω]× R: ``(3,)`` or ``(n, 3)``, rad per unit proper time."""
        tt, scalar = _as_times(tau)
        return _shape_out(np.broadcast_to(self.rate * self.axis, (tt.size, 3)).copy(), scalar)


class KeyframedSpin:
    """Rotations keyed at proper times, slerped between keyframes and held outside.

    Between keyframes i and i+1 the rotation turns at constant angular velocity (the short
    way) about the world axis of R_{i+1} R_iᵀ; the angular velocity is that rotation vector
    divided by the keyframe interval (zero outside the keyframes, and at a keyframe it is the
    following segment's).

    Parameters
    ----------
    times : (k,) float
        Strictly increasing proper times τ of the keyframes, k >= 1.
    rotations : (k, 3, 3) float
    """

    def __init__(self, times: Sequence[float], rotations: np.ndarray | Sequence):
        t = np.asarray(times, dtype=np.float64)
        r = _check_rotation(rotations, "keyframe rotations")
        if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError("spin keyframes: times must be finite and strictly increasing")
        if r.shape != (t.size, 3, 3):
            raise ValueError("spin keyframes: one 3x3 rotation per keyframe time is needed")
        self.times = t
        self.quaternions = _align_signs(matrix_to_quaternion(r))
        if t.size > 1:
            rv = _rotation_vector_between(self.quaternions[:-1], self.quaternions[1:])
            self._omega = rv / np.diff(t)[:, None]
        else:
            self._omega = np.zeros((0, 3))
        self.is_fixed = bool(np.all(self._omega == 0.0))

    def _locate(self, tt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        i = np.clip(
            np.searchsorted(self.times, tt, side="right") - 1, 0, max(self.times.size - 2, 0)
        )
        inside = (tt >= self.times[0]) & (tt < self.times[-1])
        return i, inside, tt

    def rotation(self, tau: float | np.ndarray) -> np.ndarray:
        """R(τ): ``(3, 3)`` or ``(n, 3, 3)``, object axes -> world axes."""
        tt, scalar = _as_times(tau)
        if self.times.size == 1:
            q = np.broadcast_to(self.quaternions[0], (tt.size, 4))
        else:
            i = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, self.times.size - 2)
            s = np.clip((tt - self.times[i]) / (self.times[i + 1] - self.times[i]), 0.0, 1.0)
            q = slerp(self.quaternions[i], self.quaternions[i + 1], s)
        return _shape_out(quaternion_to_matrix(q), scalar)

    def angular_velocity(self, tau: float | np.ndarray) -> np.ndarray:
        """ω with dR/dτ = [ω]× R: ``(3,)`` or ``(n, 3)``, rad per unit proper time."""
        tt, scalar = _as_times(tau)
        w = np.zeros((tt.size, 3))
        if self.times.size > 1:
            i = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, self.times.size - 2)
            inside = (tt >= self.times[0]) & (tt < self.times[-1])
            w[inside] = self._omega[i[inside]]
        return _shape_out(w, scalar)


# ---------------------------------------------------------------------------------------------
# Vertex worldlines (eq 12, 13)
# ---------------------------------------------------------------------------------------------


def _vertex_inputs(P: np.ndarray, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"vertex positions P must have shape (n, 3), got {P.shape}")
    tt, scalar = _as_times(t)
    if not scalar and tt.size != P.shape[0]:
        raise ValueError(f"t must be a scalar or have one time per vertex ({P.shape[0]})")
    return P, tt  # (1,) for one shared time (evaluated once, broadcast), else (n,)


def _rotate(rot: np.ndarray, P: np.ndarray) -> np.ndarray:
    """R P for rotations ``(1 or n, 3, 3)`` and points ``(n, 3)``."""
    return (rot @ P[:, :, None])[:, :, 0]


def vertex_positions(
    P: np.ndarray, t: float | np.ndarray, motion: ObjectMotion, spin: Spin
) -> np.ndarray:
    """World positions of object vertices at world times t (eq 13; eq 12 for uniform motion).

    h(t) = g(t) + R P + (1/γ − 1)(n·R P) n with R = spin.rotation(motion.proper_time(t)),
    evaluated as g + x − (β·x) β/(1 + 1/γ), x = R P (no division by |β|).

    Parameters
    ----------
    P : (n, 3) float
        Vertex positions in the object frame (relative to the object origin).
    t : float or (n,) float
        One world time for all vertices, or one per vertex (e.g. retarded times).
    motion : ObjectMotion
    spin : Spin

    Returns
    -------
    (n, 3) float
    """
    P, tt = _vertex_inputs(P, t)
    rot = spin.rotation(motion.proper_time(tt))
    return vertex_positions_from(P, motion.position(tt), motion.velocity(tt), rot)


def vertex_velocities(
    P: np.ndarray, t: float | np.ndarray, motion: ObjectMotion, spin: Spin
) -> np.ndarray:
    """dh/dt of :func:`vertex_positions`, analytic.

    With x = R P, ẋ = (ω × x)/γ (ω from ``spin.angular_velocity`` per unit proper time, dτ/dt
    = 1/γ), a = d²g/dt², s = 1/γ, k = 1/(1 + s) and dk/dt = γ (β·a) k²:

        ḣ = β + ẋ − [(a·x + β·ẋ) k β + (β·x) k a + (β·x) γ (β·a) k² β].

    Exact given exact ``motion.acceleration`` (central differences for
    :class:`CallableObjectMotion`; piecewise for keyframes). Eq 13 is an approximation for slow
    acceleration and rotation, and its vertices can exceed c when these are not slow: keep
    r·|a|γ³ (size times proper acceleration, c = 1) and r·|ω| well below 1 − |β|, r = |P|.

    Parameters
    ----------
    P : (n, 3) float
    t : float or (n,) float
    motion : ObjectMotion
    spin : Spin

    Returns
    -------
    (n, 3) float
    """
    P, tt = _vertex_inputs(P, t)
    tau = motion.proper_time(tt)
    return vertex_velocities_from(
        P,
        motion.velocity(tt),
        motion.acceleration(tt),
        spin.rotation(tau),
        spin.angular_velocity(tau),
        inverse_gamma_at(motion, tt),
    )


def vertex_positions_from(
    P: np.ndarray, position: np.ndarray, velocity: np.ndarray, rotation: np.ndarray
) -> np.ndarray:
    """Eq 13 from already evaluated g, β and R (used by :func:`vertex_positions` and tables).

    Parameters
    ----------
    P : (n, 3) float
        Object-frame vertex positions.
    position, velocity : (1, 3) or (n, 3) float
        g and β = dg/dt at each vertex's time.
    rotation : (1, 3, 3) or (n, 3, 3) float
        R at each vertex's time.

    Returns
    -------
    (n, 3) float
    """
    P = np.asarray(P, dtype=np.float64)
    return position + contract(_rotate(np.asarray(rotation, dtype=np.float64), P), velocity)


def vertex_velocities_from(
    P: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    rotation: np.ndarray,
    angular_velocity: np.ndarray,
    inverse_gamma: np.ndarray | None = None,
) -> np.ndarray:
    """dh/dt of eq 13 from evaluated β, d²g/dt², R and ω (see :func:`vertex_velocities`).

    Parameters
    ----------
    P : (n, 3) float
    velocity, acceleration : (1, 3) or (n, 3) float
    rotation : (1, 3, 3) or (n, 3, 3) float
    angular_velocity : (1, 3) or (n, 3) float
        Per unit proper time, world axes.
    inverse_gamma : (1,) or (n,) float, optional
        1/γ where the motion knows it better than the rounded norm of ``velocity``
        (:func:`inverse_gamma_at`; speeds whose norm rounds to 1); default
        :func:`inverse_gamma_of` the velocity.

    Returns
    -------
    (n, 3) float
    """
    P = np.asarray(P, dtype=np.float64)
    n = P.shape[0]
    v = np.broadcast_to(np.asarray(velocity, dtype=np.float64), (n, 3))
    a = np.broadcast_to(np.asarray(acceleration, dtype=np.float64), (n, 3))
    omega = np.broadcast_to(np.asarray(angular_velocity, dtype=np.float64), (n, 3))
    x = _rotate(np.asarray(rotation, dtype=np.float64), P)
    s = inverse_gamma_of(v) if inverse_gamma is None else np.broadcast_to(inverse_gamma, (n,))
    k = 1.0 / (1.0 + s)
    xdot = np.cross(omega, x) * s[:, None]
    vx = _dot(v, x)
    va = _dot(v, a)
    corr = ((_dot(a, x) + _dot(v, xdot)) * k + vx * va * k * k / s)[:, None] * v
    corr = corr + (vx * k)[:, None] * a
    return v + xdot - corr


def max_vertex_speed(
    P: np.ndarray,
    motion: ObjectMotion,
    spin: Spin,
    t_start: float,
    t_end: float,
    samples: int = 257,
) -> float:
    """The largest vertex speed |dh/dt| of eq 13 at ``samples`` times in [t_start, t_end].

    A value >= 1 means that eq 13 is used beyond its validity (acceleration or rotation too
    fast for the object's size, or a rigid rotation whose rim would outrun light): the
    fixed-point iteration may then fail and the retarded time need not be unique. A scene
    loader can call this to warn.

    Parameters
    ----------
    P : (n, 3) float
    motion : ObjectMotion
    spin : Spin
    t_start, t_end : float
    samples : int

    Returns
    -------
    float
    """
    P = np.asarray(P, dtype=np.float64)
    t = np.linspace(float(t_start), float(t_end), int(samples))
    v = vertex_velocities(np.repeat(P, t.size, axis=0), np.tile(t, P.shape[0]), motion, spin)
    return float(np.sqrt(np.max(_dot(v, v))))


def spin_speed_points(positions: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The vertices at which a spinning object's vertex speed can be largest.

    For a spin about the world axis â with the object-frame axis a = R₀ᵀ â (a turn about â
    keeps it), |β + (ω/γ) × R P| depends on P only through its projection onto the plane
    perpendicular to a, and is convex in it: its largest value over the vertices is at a
    vertex of the convex hull of those projections (Andrew's monotone chain; once per mesh
    and axis).

    Parameters
    ----------
    positions : (n, 3) float
        Object-frame vertices.
    axis : (3,) float
        The spin axis in the object frame (unit).

    Returns
    -------
    (k, 3) float64
        The vertices on the hull, k <= n.
    """
    p = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    a = np.asarray(axis, dtype=np.float64)
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    xy = np.stack([p @ e1, p @ e2], axis=1)
    order = np.lexsort((xy[:, 1], xy[:, 0]))
    if len(order) <= 2:
        return p[order]

    def chain(indices) -> list[int]:
        hull: list[int] = []
        for i in indices:
            while len(hull) >= 2:
                o, q = xy[hull[-2]], xy[hull[-1]]
                if (q[0] - o[0]) * (xy[i, 1] - o[1]) - (q[1] - o[1]) * (xy[i, 0] - o[0]) > 0.0:
                    break
                hull.pop()
            hull.append(int(i))
        return hull

    lower, upper = chain(order), chain(order[::-1])
    return p[np.unique(np.array(lower[:-1] + upper[:-1], dtype=np.int64))]


def spinning_vertex_speed(
    points: np.ndarray, motion: ObjectMotion, spin: ConstantSpin, t: float
) -> float:
    """The largest speed |β + (ω/γ) × R P| of a constantly spinning object's vertices at t.

    The spin turns at ``spin.rate`` per unit proper time, so at ``spin.rate``/γ per unit world
    time; a value >= 1 means that the rim would outrun light (eq 13 is meaningless there).
    Exact over ``points``: :func:`spin_speed_points` of a mesh stand for all its vertices.

    Parameters
    ----------
    points : (n, 3) float
        Vertex positions P in the object frame.
    motion : ObjectMotion
    spin : ConstantSpin
    t : float
        World time.

    Returns
    -------
    float
    """
    beta = np.asarray(motion.velocity(t), dtype=np.float64)
    tau = float(motion.proper_time(t))
    omega = spin.rate * float(inverse_gamma_at(motion, t)) * np.asarray(spin.axis)
    rp = np.asarray(points, dtype=np.float64).reshape(-1, 3) @ np.asarray(spin.rotation(tau)).T
    with np.errstate(over="ignore", invalid="ignore"):  # a huge rate: inf, refused by callers
        return float(np.linalg.norm(beta + np.cross(omega, rp), axis=1).max())


def spin_speed_drift_bound(motion: ObjectMotion, spin: ConstantSpin, reach: float) -> float | None:
    """How fast the largest vertex speed of :func:`spinning_vertex_speed` can change, per unit
    world time, for a constant spin on a motion of constant speed (uniform, circular); None for
    other motions.

    A vertex moves at u = β + Ω × R P, Ω = (rate/γ) â; at constant speed γ is constant, so
    du/dt = dβ/dt + Ω × (Ω × R P), whose length is at most |dβ/dt| + |Ω|² ρ, ρ the vertex's
    distance from the spin axis. |dβ/dt| is 0 for uniform motion and v²/r on a circular orbit.
    The largest of the speeds |u| then changes at most that fast: a speed s₀ < 1 found at t₀
    stays below 1 while |t − t₀| < (1 − s₀) / bound.

    Parameters
    ----------
    motion : ObjectMotion
    spin : ConstantSpin
    reach : float
        ρ, the vertices' largest distance from the spin axis (object frame).
    """
    if getattr(motion, "is_uniform", False):
        speed, acceleration = float(np.linalg.norm(motion.velocity(0.0))), 0.0
    elif isinstance(motion, CircularOrbit):
        speed = motion.speed
        acceleration = speed * speed / motion.radius
    else:
        return None
    omega = abs(float(spin.rate)) * float(inverse_gamma_of(np.array([speed, 0.0, 0.0])))
    return acceleration + omega * omega * float(reach)
