"""Effect switches: the CPU twins of the pictures with one relativistic effect left out.

* :func:`colour_effect_ln_xyz` — the colour of a term without the Doppler wavelength shift
  and/or without the searchlight (beaming) brightness change; the shader twin is
  ``effect_ln_xyz`` in ``spectral.glsl``.
* :func:`simultaneous_times` and :func:`measured_positions` — the "measured" view: every
  vertex where it is at the camera's time in the camera's rest frame (no light-travel time).
* :func:`classical_positions` — the "classical" view: Galilean, the object at t̂ without
  Lorentz contraction.

docs/appearance.md describes what each shows and what physics it leaves out. NumPy only,
float64; c = 1, world frame, 4-vectors (t, x, y, z).
"""

from __future__ import annotations

import numpy as np

from ..tolerances import SPEED_EPS
from . import motion as motion_mod

__all__ = [
    "classical_positions",
    "colour_effect_ln_xyz",
    "measured_positions",
    "simultaneous_times",
]


def colour_effect_ln_xyz(
    ln_shifted: np.ndarray,
    ln_rest: np.ndarray,
    ln_gain: np.ndarray | float,
    doppler: bool = True,
    searchlight: bool = True,
) -> np.ndarray:
    """ln XYZ of a shaded term shown with effects switched off.

    Parameters
    ----------
    ln_shifted : (..., 3) float
        ln XYZ of the exact received term (the Doppler tables at the pixel's factors).
    ln_rest : (..., 3) float
        ln XYZ of the same term at rest (eta = 1, eta_L = 1).
    ln_gain : (...) float
        ln of the bolometric brightness gain of the exact shift: 4 ln eta for light emitted
        by a source seen with eta (the integral of eta^5 L(lambda eta) is eta^4 that of L);
        4 ln eta + 2 ln eta_L for a reflection of a light reaching a moving object with eta_L.
    doppler : bool
        False: no wavelength shift: the rest colour, brightened by the gain if ``searchlight``.
    searchlight : bool
        False: no brightness change: with ``doppler`` the shifted colour scaled to the rest
        luminance Y; without, the rest term itself.

    Returns
    -------
    (..., 3) float
        ln XYZ.
    """
    shifted = np.asarray(ln_shifted, dtype=np.float64)
    rest = np.asarray(ln_rest, dtype=np.float64)
    gain = np.asarray(ln_gain, dtype=np.float64)[..., None]
    if not doppler:
        return rest + gain if searchlight else rest
    if not searchlight:
        return shifted + (rest[..., 1:2] - shifted[..., 1:2])
    return shifted


def simultaneous_times(
    P: np.ndarray,
    motion: motion_mod.ObjectMotion,
    spin: motion_mod.Spin,
    camera_position: np.ndarray,
    camera_velocity: np.ndarray,
    t_hat: float,
    tolerance: float = 1e-12,
    max_iterations: int = 50,
) -> np.ndarray:
    """World times t at which each vertex is simultaneous with the camera event (t̂, f) in
    the camera's rest frame.

    The camera frame's time of the event (t, h(t)) relative to (t̂, f) is
    γ_c((t − t̂) − β_c·(h(t) − f)); it is 0 where g(t) = t − t̂ − β_c·(h(t) − f) = 0. g is
    increasing (g' = 1 − β_c·ḣ > 0 for |β_c|, |ḣ| < 1), so the root is unique; Newton's
    method from t = t̂ finds it (one step for uniform motion).

    Parameters
    ----------
    P : (n, 3) float
        Object-frame vertex positions.
    motion, spin
        The object's motion and spin (:mod:`terrell.physics.motion`).
    camera_position : (3,) float
        f(t̂), world frame.
    camera_velocity : (3,) float
        β_c(t̂), world frame.
    t_hat : float
        The camera event's world time.
    tolerance : float
        Stop when every Newton step is below ``tolerance * (1 + |t - t̂|)``.
    max_iterations : int

    Returns
    -------
    (n,) float
        World times t.
    """
    P = np.asarray(P, dtype=np.float64)
    f = np.asarray(camera_position, dtype=np.float64)
    beta = np.asarray(camera_velocity, dtype=np.float64)
    t = np.full(P.shape[0], float(t_hat))
    if float(np.linalg.norm(beta)) < SPEED_EPS:
        return t
    for _ in range(max_iterations):
        h = motion_mod.vertex_positions(P, t, motion, spin)
        v = motion_mod.vertex_velocities(P, t, motion, spin)
        g = (t - t_hat) - (h - f) @ beta
        step = g / (1.0 - v @ beta)
        t = t - step
        if np.all(np.abs(step) <= tolerance * (1.0 + np.abs(t - t_hat))):
            break
    return t


def measured_positions(
    P: np.ndarray,
    motion: motion_mod.ObjectMotion,
    spin: motion_mod.Spin,
    camera_position: np.ndarray,
    camera_velocity: np.ndarray,
    t_hat: float,
) -> np.ndarray:
    """Camera-frame positions of the vertices at the camera's time (the "measured" view).

    The event (t, h(t)) of :func:`simultaneous_times` has, relative to the camera event,
    Δt = t − t̂ = β_c·q and q = h(t) − f; its camera-frame position is the spatial part of the
    boost, x' = q + (γ − 1)(n·q) n − γ β_c Δt (n = β_c/|β_c|). For a point at rest in the
    world this is q contracted along β_c by 1/γ: x'∥ = γ(q∥ − β² q∥) = q∥/γ.

    Parameters
    ----------
    P, motion, spin, camera_position, camera_velocity, t_hat
        As :func:`simultaneous_times`.

    Returns
    -------
    (n, 3) float
        Positions relative to the camera, camera frame (axes parallel to the world's).
    """
    t = simultaneous_times(P, motion, spin, camera_position, camera_velocity, t_hat)
    q = motion_mod.vertex_positions(P, t, motion, spin) - np.asarray(camera_position, np.float64)
    beta = np.asarray(camera_velocity, dtype=np.float64)
    b2 = float(beta @ beta)
    if np.sqrt(b2) < SPEED_EPS:
        return q
    gamma = 1.0 / np.sqrt((1.0 - np.sqrt(b2)) * (1.0 + np.sqrt(b2)))
    dt = (t - t_hat)[:, None]
    # (γ − 1)(n·q) n = γ²/(1 + γ) (β·q) β
    return q + (gamma**2 / (1.0 + gamma)) * (q @ beta)[:, None] * beta - gamma * beta * dt


def classical_positions(
    P: np.ndarray, motion: motion_mod.ObjectMotion, spin: motion_mod.Spin, t_hat: float
) -> np.ndarray:
    """World positions of the vertices at t̂ in Galilean kinematics (the "classical" view):
    g(t̂) + R(t̂) P — no Lorentz contraction, and the spin's clock reads world time.

    Parameters
    ----------
    P : (n, 3) float
    motion, spin
    t_hat : float

    Returns
    -------
    (n, 3) float
    """
    P = np.asarray(P, dtype=np.float64)
    origin = np.asarray(motion.position(float(t_hat)), dtype=np.float64).reshape(3)
    rotation = np.asarray(spin.rotation(float(t_hat)), dtype=np.float64).reshape(3, 3)
    return origin + P @ rotation.T
