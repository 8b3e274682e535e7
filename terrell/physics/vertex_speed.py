"""How fast eq 13 moves the vertices of an object on a circular orbit, in closed form.

Eq 13 places a vertex at h(t) = g(t) + x − k (β·x) β, x = R P, k = 1/(1 + 1/γ) = γ/(γ + 1):
the object's rest-frame shape contracted along its velocity β. On a circular orbit the
velocity turns, and the contraction turns with it, so a vertex moves relative to the origin
even when the object does not spin. Its velocity, for a fixed orientation (x constant) and
constant speed v (k constant), with the orbit's unit vectors e_r (outwards from the centre) and
e_t (along the motion), β = v e_t and dβ/dt = a = −v ω e_r, ω = v / r_orbit::

    dh/dt = β − k [(a·x) β + (β·x) a]
          = v (1 + k v ω x_r) e_t + k v² ω x_t e_r,          x_r = x·e_r,  x_t = x·e_t,

    |dh/dt|² = v² [(1 + c x_r)² + c² x_t²] = v² (1 + 2 c x_r + c² ρ²),   c = k v² / r_orbit,

with ρ² = x_r² + x_t², the vertex's squared distance from the origin within the orbit plane
(constant: e_r and e_t turn, x does not). Over one turn x_r runs through [−ρ, ρ], so the vertex
is fastest on the side away from the centre (x_r = ρ)::

    max |dh/dt| = v (1 + k v² ρ / r_orbit),

which is below 1 exactly when r_orbit > k v³ ρ / (1 − v). A smaller orbit gives the vertices a
spacelike worldline: the map d ↦ ``|h(t̂ − d) − f|`` of the retarded-time equation is no
longer a contraction (the fixed-point iteration fails) and can cross the diagonal several
times (the vertex on the camera's past light cone more than once). A unit cube (ρ = √2/2) at
v = 0.9 about the y axis needs r_orbit > 3.59; at radius 0.2 (2.7c) half its vertices have
three retarded times, and below 0.1 the GPU's Newton iteration converged for none of them.

A spinning object adds ẋ = (ω × x)/γ and the contraction of ẋ along β; spinning at γ v / r_orbit
about the orbit axis (turning once per orbit, always facing along the track) the two turning
terms cancel, (a·x) + (β·ẋ) = 0, and dh/dt = (v + ω x_r) e_t − (ω x_t / γ) e_r: the rim of a
rigid turntable. Spins in general have no closed form over time;
:func:`spinning_orbit_vertex_speed` samples one turn of the orbit.
"""

from __future__ import annotations

import numpy as np

from .motion import CircularOrbit, Spin, vertex_velocities_from

__all__ = [
    "orbit_plane_extent",
    "orbiting_vertex_speed",
    "smallest_orbit_radius",
    "spinning_orbit_vertex_speed",
    "extreme_vertices",
]


def orbit_plane_extent(positions: np.ndarray, orbit: CircularOrbit, rotation: np.ndarray) -> float:
    """ρ: the largest distance of the rotated vertices x = R P from the origin within the orbit
    plane (perpendicular to the orbit's axis).

    Parameters
    ----------
    positions : (n, 3) float
        Vertex positions P in the object frame.
    orbit : CircularOrbit
    rotation : (3, 3) float
        The object's fixed orientation R.

    Returns
    -------
    float
        ρ, in the units of ``positions``.
    """
    x = np.asarray(positions, dtype=np.float64) @ np.asarray(rotation, dtype=np.float64).T
    if x.size == 0:
        return 0.0
    in_plane = x - np.outer(x @ orbit.axis, orbit.axis)
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", in_plane, in_plane))))


def _k(orbit: CircularOrbit) -> float:
    return 1.0 / (1.0 + float(orbit.inverse_gamma(0.0)))  # γ / (γ + 1), stable as v → 1


def orbiting_vertex_speed(rho: float, orbit: CircularOrbit) -> float:
    """The largest speed of eq 13's vertices over a whole turn of ``orbit``, without spin:
    v (1 + k v² ρ / r_orbit) (module docstring), units of c.

    Parameters
    ----------
    rho : float
        ρ, the object's extent in the orbit plane (:func:`orbit_plane_extent`).
    orbit : CircularOrbit

    Returns
    -------
    float
    """
    v = orbit.speed
    return v * (1.0 + _k(orbit) * v * v * rho / orbit.radius)


def smallest_orbit_radius(rho: float, orbit: CircularOrbit) -> float:
    """The orbit radius at which eq 13's fastest vertex reaches c, k v³ ρ / (1 − v), for the
    speed and axis of ``orbit`` (not its radius); the vertices of an object that does not spin
    stay slower than light on orbits of larger radius (module docstring).

    Parameters
    ----------
    rho : float
        ρ, the object's extent in the orbit plane (:func:`orbit_plane_extent`).
    orbit : CircularOrbit

    Returns
    -------
    float
        In the units of ``rho``.
    """
    v = orbit.speed
    return _k(orbit) * v**3 * rho / (1.0 - v)


#: Directions (up to sign) along which :func:`extreme_vertices` takes the outermost vertices:
#: the axes, the face diagonals and the space diagonals of a cube.
_DIRECTIONS = np.array(
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1]]
    + [[0, 1, -1], [1, 1, 1], [1, 1, -1], [1, -1, 1], [-1, 1, 1]],
    dtype=np.float64,
)


def extreme_vertices(positions: np.ndarray, most: int = 256) -> np.ndarray:
    """The vertices outermost along ±:data:`_DIRECTIONS` and every k-th of the others: the
    points :func:`spinning_orbit_vertex_speed` evaluates.

    Parameters
    ----------
    positions : (n, 3) float
    most : int

    Returns
    -------
    (m, 3) float64
        m <= 26 + 2 ``most``.
    """
    p = np.asarray(positions)
    along = p @ _DIRECTIONS.T.astype(p.dtype)
    extremes = np.concatenate([along.argmax(axis=0), along.argmin(axis=0)])
    step = max(1, len(p) // most)
    return np.asarray(np.vstack([p[extremes], p[::step]]), dtype=np.float64)


def spinning_orbit_vertex_speed(
    points: np.ndarray, orbit: CircularOrbit, spin: Spin, t_start: float, samples: int = 32
) -> float:
    """The largest speed of eq 13's vertices of a spinning object at ``samples`` times of one
    turn of ``orbit`` from ``t_start``, units of c: dh/dt of eq 13
    (:func:`~terrell.physics.motion.vertex_velocities_from`) at ``points``. At one time dh/dt
    is an affine function of x, so its largest norm over the object is at a vertex of its
    convex hull, which :func:`extreme_vertices` (the vertices outermost along 13 axes)
    approximates from inside.

    Parameters
    ----------
    points : (n, 3) float
        Vertex positions P in the object frame (e.g. :func:`extreme_vertices`).
    orbit : CircularOrbit
    spin : Spin
    t_start : float
        World time.
    samples : int

    Returns
    -------
    float
        Not finite for a spin too fast for float64.
    """
    period = 2.0 * np.pi / orbit.angular_speed
    t = t_start + period * np.arange(samples) / samples
    tau = orbit.proper_time(t)
    pts = np.asarray(points, dtype=np.float64)
    at = np.tile(np.arange(samples), len(pts))  # the motion once per time, not per vertex
    with np.errstate(over="ignore", invalid="ignore"):
        v = vertex_velocities_from(
            np.repeat(pts, samples, axis=0),
            orbit.velocity(t)[at],
            orbit.acceleration(t)[at],
            np.asarray(spin.rotation(tau))[at],
            np.asarray(spin.angular_velocity(tau))[at],
            orbit.inverse_gamma(t)[at],
        )
        return float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v))))
