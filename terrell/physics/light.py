"""Light rays as null 4-vectors, the Doppler factor and aberration (PAPER.md §2, §5).

A vertex at relative position q from the camera (world frame, at the camera's time t̂) is seen
along the past-directed null vector **q** = (−|q|, q) (eq 4). Boosted into the camera's frame
(eq 5) it becomes **Q** = L(β) **q**, whose spatial part Q is where the vertex appears and whose
time part gives the Doppler factor η = |Q| / |q| (received / emitted photon energy).

:func:`camera_frame_directions` evaluates eq 5 in a form free of cancellation as |β| → 1: the
components along the motion, γ(q∥ + β|q|) and γ(|q| + βq∥), are rewritten as quotients whenever
q∥ < 0, where the sums would cancel.
"""

from __future__ import annotations

import numpy as np

from ..tolerances import SPEED_EPS
from .lorentz import one_minus_beta_squared, speed

__all__ = [
    "past_null_vector",
    "camera_frame_directions",
    "doppler_factor",
    "doppler_factor_seen",
    "world_direction_seen",
    "aberration_cos",
    "doppler_factor_from_angle",
]


def past_null_vector(q: np.ndarray) -> np.ndarray:
    """The past-directed null vector (−|q|, q) of relative positions ``(..., 3)`` (eq 4)."""
    q = np.asarray(q, dtype=np.float64)
    out = np.empty(q.shape[:-1] + (4,))
    out[..., 0] = -np.linalg.norm(q, axis=-1)
    out[..., 1:] = q
    return out


def camera_frame_directions(q: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Spatial part of **Q** = L(β)(−|q|, q) and the Doppler factor η (eq 4–5).

    Parameters
    ----------
    q : (n, 3) float
        Positions relative to the camera, world frame, at the camera's time t̂ (eq 3).
    beta : (3,) float
        Camera velocity df/dt(t̂), |β| < 1.

    Returns
    -------
    Q : (n, 3) float
        Apparent positions in the camera frame (|Q| = η |q|).
    eta : (n,) float
        Doppler factors η = |Q| / |q| (1 where q = 0).
    """
    q = np.asarray(q, dtype=np.float64)
    r = np.linalg.norm(q, axis=-1)
    beta = np.asarray(beta, dtype=np.float64)
    b = speed(beta)
    if b < SPEED_EPS:
        return q.copy(), np.ones_like(r)
    n = beta / b
    inv_g2 = one_minus_beta_squared(beta)
    g = 1.0 / np.sqrt(inv_g2)
    q_par = q @ n
    q_perp = q - q_par[..., None] * n
    perp2 = np.einsum("...i,...i->...", q_perp, q_perp)
    behind = q_par < 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        # γ(q∥ + β r) and γ(r + β q∥), each as a quotient where the sum would cancel.
        par_cancel = g * (b * b * perp2 - q_par * q_par * inv_g2) / (b * r - q_par)
        len_cancel = g * (perp2 + q_par * q_par * inv_g2) / (r - b * q_par)
    Q_par = np.where(behind, par_cancel, g * (q_par + b * r))
    Q_len = np.where(behind, len_cancel, g * (r + b * q_par))
    Q = q_perp + Q_par[..., None] * n
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(r > 0.0, Q_len / np.where(r > 0.0, r, 1.0), 1.0)
    return Q, eta


def doppler_factor(q: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Doppler factor η ``(n,)`` of sources at relative positions ``q`` ``(n, 3)`` (eq 5)."""
    return camera_frame_directions(q, beta)[1]


def doppler_factor_seen(direction: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Doppler factor η ``(n,)`` of light arriving from unit camera-frame directions
    ``direction`` ``(n, 3)`` (towards the source) at a camera moving with ``beta`` ``(3,)``
    through the world frame: η = 1/(γ(1 − β·D)) for a source at rest in the world (eq 5:
    η = |Q|/|q| with D = Q/|Q|).

    1 − β·D is formed as (1 − β²)/(1 + β) + β|D − n|²/2 (n = β/|β|), without cancellation
    when D is close to n at β → 1. This is the fragment stage's per-pixel η for objects at
    rest (``doppler_factor_seen`` in relativity.glsl, D through the pixel centre).
    """
    d = np.asarray(direction, dtype=np.float64)
    beta = np.asarray(beta, dtype=np.float64)
    b = float(np.linalg.norm(beta))
    if b == 0.0:
        return np.ones(d.shape[:-1])
    n = beta / b
    dn = d - n
    one_minus = one_minus_beta_squared(beta) / (1.0 + b) + 0.5 * b * np.sum(dn * dn, axis=-1)
    return np.sqrt(one_minus_beta_squared(beta)) / one_minus


def world_direction_seen(direction: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """World-frame unit directions ``(n, 3)`` (towards the source) of light that a camera
    moving with ``beta`` ``(3,)`` sees from unit camera-frame directions ``direction``
    ``(n, 3)``: the inverse of eq 4, L(−β)(−|D|, D) is along (−|q|, q).

    The deferred pass's view vector for objects at rest (``world_direction_seen`` in
    relativity.glsl, D through the pixel centre).
    """
    q, _ = camera_frame_directions(direction, -np.asarray(beta, dtype=np.float64))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def aberration_cos(cos_theta: np.ndarray, beta: float) -> np.ndarray:
    """Aberration: cos θ' = (cos θ + β)/(1 + β cos θ) (PAPER.md §5).

    θ is measured from the direction of motion to the source, in the world frame; θ' is the
    angle at which the moving observer sees it.
    """
    c = np.asarray(cos_theta, dtype=np.float64)
    return (c + beta) / (1.0 + beta * c)


def doppler_factor_from_angle(cos_theta: np.ndarray, beta: float) -> np.ndarray:
    """η = γ(1 + β cos θ), θ measured in the world frame (PAPER.md §5)."""
    c = np.asarray(cos_theta, dtype=np.float64)
    g = 1.0 / np.sqrt((1.0 - beta) * (1.0 + beta))
    return g * (1.0 + beta * c)
