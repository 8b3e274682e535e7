"""Pixels to light rays: the pinhole camera and the inverse boost of the null direction.

The image convention is the rasterizer's (docs/scene-format.md, "Image convention"): row 0 is
the top row, column 0 the left one, pixel centres at half-integers, the camera's right-hand
axis is forward × up, ``fov_y`` spans the image height. A pixel at (x, y) (x to the right, y
down, in pixels) looks along the camera-frame unit direction

    D ∝ a·tan(fov_y/2)·(2x/w − 1)·right + tan(fov_y/2)·(1 − 2y/h)·up + forward,  a = w/h.

The photon seen along D arrived from D: its past-directed null vector in the camera frame is
(−1, D). The world-frame vector is L(−β_c)(−1, D) = (−|q|, q) (PAPER.md §2, L(β)⁻¹ = L(−β)),
so the world ray leaves the camera event (t̂, f(t̂)) along d = q/|q| back in time:
X(λ) = (t̂ − λ, f + λ d), λ >= 0 the world-frame light-travel time. The Doppler factor of a
source at rest in the world frame is η = 1/|q| (received over emitted energy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.lorentz import boost
from ..physics.projection import FrameCamera

__all__ = ["CameraRays", "pixel_directions", "camera_rays", "world_rays"]


@dataclass
class CameraRays:
    """Rays of ``n`` camera-frame directions at one camera event.

    Attributes
    ----------
    camera_dirs : (n, 3) float
        Unit directions D in the camera frame (towards the source).
    world_dirs : (n, 3) float
        Unit world-frame directions d.
    world_null : (n, 4) float
        The world null vectors k = (−1, d): X(λ) = X_c + λ k.
    eta_world : (n,) float
        Doppler factor of a source at rest in the world frame seen along each ray.
    forward_cos : (n,) float
        D · forward (> 0 for every pixel of a pinhole image).
    origin : (4,) float
        The camera event X_c = (t̂, f(t̂)).
    """

    camera_dirs: np.ndarray
    world_dirs: np.ndarray
    world_null: np.ndarray
    eta_world: np.ndarray
    forward_cos: np.ndarray
    origin: np.ndarray

    def near_distance(self, near: float) -> np.ndarray:
        """(n,) world λ at which each ray reaches the camera's near plane.

        The camera-frame position of X(λ) relative to the camera is λ·η·D, so its depth along
        ``forward`` is λ η (D·F); the rasterizer clips below ``near``.
        """
        return near / (self.eta_world * self.forward_cos)


def pixel_directions(cam: FrameCamera, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Camera-frame unit directions through image points.

    Parameters
    ----------
    cam : FrameCamera
    xs, ys : (...) float
        Image coordinates in pixels: x to the right from the left edge, y down from the top
        edge (pixel centres at half-integers).

    Returns
    -------
    (..., 3) float
    """
    xs = np.asarray(xs, dtype=np.float64)
    ys = np.asarray(ys, dtype=np.float64)
    tan_half = np.tan(np.radians(cam.fov_y) / 2.0)
    vx = (2.0 * xs / cam.width - 1.0) * tan_half * cam.aspect
    vy = (1.0 - 2.0 * ys / cam.height) * tan_half
    f = np.asarray(cam.forward, dtype=np.float64)
    u = np.asarray(cam.up, dtype=np.float64)
    r = np.cross(f, u)
    d = vx[..., None] * r + vy[..., None] * u + f
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def world_rays(cam: FrameCamera, camera_dirs: np.ndarray) -> CameraRays:
    """Map camera-frame directions to world-frame light rays from the camera event.

    Parameters
    ----------
    cam : FrameCamera
    camera_dirs : (n, 3) float
        Unit camera-frame directions.

    Returns
    -------
    CameraRays
    """
    D = np.asarray(camera_dirs, dtype=np.float64).reshape(-1, 3)
    D = D / np.linalg.norm(D, axis=1, keepdims=True)
    null = np.concatenate([-np.ones((len(D), 1)), D], axis=1)
    q = boost(null, -np.asarray(cam.velocity, dtype=np.float64))[:, 1:]
    length = np.linalg.norm(q, axis=1)
    d = q / length[:, None]
    k = np.concatenate([-np.ones((len(D), 1)), d], axis=1)
    origin = np.concatenate([[float(cam.time)], np.asarray(cam.position, dtype=np.float64)])
    forward = np.asarray(cam.forward, dtype=np.float64)
    return CameraRays(D, d, k, 1.0 / length, D @ forward, origin)


def camera_rays(cam: FrameCamera) -> CameraRays:
    """The rays through every pixel centre, row-major (row 0 at the top).

    Parameters
    ----------
    cam : FrameCamera

    Returns
    -------
    CameraRays
        With ``n = cam.height * cam.width`` rays.
    """
    ys, xs = np.mgrid[0 : cam.height, 0 : cam.width] + 0.5
    return world_rays(cam, pixel_directions(cam, xs, ys).reshape(-1, 3))
