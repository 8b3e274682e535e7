"""A tiny independent reference for tests: analytic ray casting of static boxes and spheres.

For each pixel the camera-frame ray direction is mapped back to the world frame with the
inverse boost L(−β) of the null vector (−1, d') and intersected analytically. It shares only
the Lorentz boost with the renderer (no projection code, no shaders).
"""

from __future__ import annotations

import numpy as np

from terrell.physics.lorentz import boost


def world_ray_directions(cam) -> np.ndarray:
    """(h, w, 3) unit world-frame directions towards the sources seen at each pixel centre."""
    h, w = cam.height, cam.width
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    t = np.tan(np.radians(cam.fov_y) / 2.0)
    vx = (xs / w * 2.0 - 1.0) * t * (w / h)
    vy = (1.0 - ys / h * 2.0) * t
    f = np.asarray(cam.forward, dtype=np.float64)
    u = np.asarray(cam.up, dtype=np.float64)
    r = np.cross(f, u)
    d = vx[..., None] * r + vy[..., None] * u + f
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    null = np.concatenate([-np.ones(d.shape[:-1] + (1,)), d], axis=-1).reshape(-1, 4)
    q = boost(null, -np.asarray(cam.velocity, dtype=np.float64))[:, 1:]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q.reshape(h, w, 3)


def hit_distance_box(origin, dirs, centre, rotation, half) -> np.ndarray:
    """Distance along ``dirs`` (h, w, 3) to an oriented box, inf where missed."""
    o = (np.asarray(origin) - centre) @ rotation
    d = dirs @ rotation
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    tmin = np.nanmax(np.minimum(t1, t2), axis=-1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=-1)
    near = np.where(tmin > 0, tmin, tmax)
    return np.where((tmax >= np.maximum(tmin, 0.0)) & (tmax > 0), near, np.inf)


def hit_distance_sphere(origin, dirs, centre, radius) -> np.ndarray:
    """Distance along ``dirs`` (h, w, 3) to a sphere, inf where missed."""
    oc = np.asarray(origin) - centre
    b = dirs @ oc
    c = oc @ oc - radius * radius
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        s = np.sqrt(disc)
    t0, t1 = -b - s, -b + s
    t = np.where(t0 > 0, t0, t1)
    return np.where((disc >= 0) & (t > 0), t, np.inf)
