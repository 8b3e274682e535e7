"""Lorentz boosts in the physical sign convention (c = 1, metric (+, -, -, -)).

PAPER.md §2, sign warning: the components of a 4-vector in a frame moving with velocity β are

    t' = γ (t − β·x),    x' = x + (γ − 1)(n·x) n − γ β t,

i.e. −βγ off the diagonal (the paper's printed matrix has the opposite sign). L(β)⁻¹ = L(−β).
Everything is float64; γ is formed from (1 − |β|)(1 + |β|), which has no cancellation as
|β| → 1.
"""

from __future__ import annotations

import numpy as np

from ..tolerances import MAX_SPEED_EXCLUSIVE, SPEED_EPS

__all__ = [
    "speed",
    "one_minus_beta_squared",
    "lorentz_factor",
    "rapidity",
    "boost_matrix",
    "boost",
]


def speed(beta: np.ndarray) -> float:
    """|β| of a velocity ``(3,) float``, checked to be < 1."""
    b = float(np.linalg.norm(np.asarray(beta, dtype=np.float64)))
    if not b < MAX_SPEED_EXCLUSIVE:
        raise ValueError(f"speed |v| = {b:.6g} must be < 1 (units of c)")
    return b


def one_minus_beta_squared(beta: np.ndarray) -> float:
    """1 − |β|² = 1/γ², computed as (1 − |β|)(1 + |β|) to stay accurate as |β| → 1."""
    b = speed(beta)
    return (1.0 - b) * (1.0 + b)


def lorentz_factor(beta: np.ndarray) -> float:
    """γ = 1/√(1 − |β|²) of a velocity ``(3,) float``."""
    return 1.0 / np.sqrt(one_minus_beta_squared(beta))


def rapidity(beta: np.ndarray) -> float:
    """Rapidity artanh |β| (additive for collinear boosts)."""
    return float(np.arctanh(speed(beta)))


def boost_matrix(beta: np.ndarray) -> np.ndarray:
    """4×4 matrix L(β) taking world components (t, x) to those of a frame moving with β.

    Parameters
    ----------
    beta : (3,) float
        Velocity of the moving frame in the world frame, |β| < 1.

    Returns
    -------
    (4, 4) float
        ``L`` with ``L @ (t, x, y, z)`` the components in the moving frame (PAPER.md §2,
        physical sign: −γβ off the diagonal).
    """
    beta = np.asarray(beta, dtype=np.float64)
    b = speed(beta)
    m = np.eye(4)
    if b < SPEED_EPS:
        return m
    g = lorentz_factor(beta)
    n = beta / b
    m[0, 0] = g
    m[0, 1:] = -g * beta
    m[1:, 0] = -g * beta
    m[1:, 1:] += (g - 1.0) * np.outer(n, n)
    return m


def boost(four_vectors: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Apply L(β) to 4-vectors.

    Parameters
    ----------
    four_vectors : (..., 4) float
        Components (t, x, y, z) in the world frame.
    beta : (3,) float
        Velocity of the target frame, |β| < 1.

    Returns
    -------
    (..., 4) float
        Components in the frame moving with ``beta``.
    """
    a = np.asarray(four_vectors, dtype=np.float64)
    beta = np.asarray(beta, dtype=np.float64)
    b = speed(beta)
    if b < SPEED_EPS:
        return a.copy()
    g = lorentz_factor(beta)
    n = beta / b
    t = a[..., 0]
    x = a[..., 1:]
    nx = x @ n
    out = np.empty_like(a)
    out[..., 0] = g * (t - b * nx)
    out[..., 1:] = x + ((g - 1.0) * nx - g * b * t)[..., None] * n
    return out
