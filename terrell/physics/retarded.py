"""Retarded times of moving vertices (PAPER.md §4, eq 14–15; §5) and the GPU motion table.

A camera event (t̂, f) — the camera's world time and its position then; a moving camera only
matters through this event — sees vertex i as it was at the world time t < t̂ with

    t̂ − t = |f − h_i(t)|                                        (the past light cone)

where h_i(t) is the vertex worldline (:func:`terrell.physics.motion.vertex_positions`). Since
|dh/dt| < 1 the worldline crosses the past light cone exactly once, and
F(t) = t − t̂ + |f − h(t)| is strictly increasing (F' = 1 − ê·ḣ ∈ (0, 2), ê the unit vector
from the camera to the vertex): F < 0 inside the past cone (timelike past), F > 0 outside.

Solvers:

- :func:`retarded_time_uniform` — the closed form for h(t) = p + u t (PAPER.md §5);
- :func:`retarded_time_fixed_point` — the paper's iteration t_{k+1} = t̂ − |f − h(t_k)| (eq 14)
  until |t_{k+1} − t_k| < δ (eq 15); linear, ratio T'(t*) = ê·ḣ (up to the vertex speed);
- :func:`retarded_time_newton` — safeguarded Newton on F with the same stopping rule.

Counting: one *iteration* is one evaluation of the worldline (and, for Newton, its velocity)
followed by one update; the returned time is the last update, so a start already within δ of
the answer costs one iteration.

For the GPU, :func:`tabulate_motion` samples g, β, τ and R on a window from
:func:`retarded_time_window`; :class:`MotionTable` reproduces exactly how the shader is to
interpolate them. Errors are stated in ``docs/retarded-time.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..tolerances import (
    MOTION_TABLE_SAMPLES,
    RETARDED_TIME_DELTA,
    RETARDED_TIME_MAX_ITERATIONS,
    RETARDED_TIME_NEWTON_MAX_ITERATIONS,
)
from .motion import (
    ObjectMotion,
    Spin,
    inverse_gamma_of,
    matrix_to_quaternion,
    nlerp,
    quaternion_to_matrix,
    slerp,
    vertex_positions,
    vertex_positions_from,
    vertex_velocities,
    vertex_velocities_from,
)

__all__ = [
    "SOLVERS",
    "INITIAL_GUESSES",
    "QUATERNION_INTERPOLATIONS",
    "VELOCITY_INTERPOLATIONS",
    "RetardedSolution",
    "retarded_time_uniform",
    "uniform_delay_window",
    "retarded_time_fixed_point",
    "retarded_time_newton",
    "initial_guess",
    "solve_retarded_times",
    "MotionTable",
    "tabulate_motion",
    "retarded_time_window",
]

SOLVERS = ("closed-form", "newton", "fixed-point")
INITIAL_GUESSES = ("current", "previous", "extrapolate")
QUATERNION_INTERPOLATIONS = ("nlerp", "slerp")
VELOCITY_INTERPOLATIONS = ("linear", "hermite")

Worldline = Callable[[np.ndarray], np.ndarray]


@dataclass
class RetardedSolution:
    """Retarded times of n vertices.

    Attributes
    ----------
    time : (n,) float
        Emission (world) times t <= t̂.
    iterations : (n,) int
        Iterations used (0 for the closed form).
    converged : (n,) bool
        Whether the stopping rule |t_{k+1} − t_k| < δ was met within the iteration cap.
    """

    time: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


def retarded_time_uniform(
    p: np.ndarray, u: np.ndarray, f: np.ndarray, t_hat: float | np.ndarray
) -> np.ndarray:
    """Closed-form retarded times for uniform vertex worldlines h(t) = p + u t (PAPER.md §5).

    τ = t̂ − t solves (1 − u²)τ² + 2(u·d)τ − |d|² = 0, d = p + u t̂ − f. The positive root is

        τ = |d|² / ((u·d) + √D)        if u·d > 0,
        τ = (√D − (u·d)) / (1 − u²)    otherwise,

    with D = (u·d)² + (1 − u²)|d|² (a sum of non-negative terms) and 1 − u² formed as
    (1 − |u|)(1 + |u|): neither form subtracts nearly equal numbers, also as |u| → 1.

    Parameters
    ----------
    p : (n, 3) or (3,) float
        Positions at t = 0.
    u : (n, 3) or (3,) float
        Velocities, |u| < 1.
    f : (3,) or (n, 3) float
        Camera position at t̂.
    t_hat : float or (n,) float
        Camera time.

    Returns
    -------
    (n,) float
        Emission times t = t̂ − τ.
    """
    p = np.asarray(p, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    f = np.asarray(f, dtype=np.float64)
    t_hat = np.asarray(t_hat, dtype=np.float64)
    inv_g2 = inverse_gamma_of(u) ** 2
    d = p + u * t_hat[..., None] - f
    ud = _dot(u, d)
    dd = _dot(d, d)
    root = np.sqrt(ud * ud + inv_g2 * dd)
    receding = ud > 0.0
    tau = np.where(
        receding,
        dd / np.where(receding, ud + root, 1.0),
        (root - np.where(receding, 0.0, ud)) / inv_g2,
    )
    return np.atleast_1d(t_hat - tau)


def _start(t0: float | np.ndarray, t_hat: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t0 = np.asarray(t0, dtype=np.float64)
    t_hat = np.asarray(t_hat, dtype=np.float64)
    shape = np.broadcast_shapes(t0.shape, t_hat.shape)
    if len(shape) > 1:
        raise ValueError("t0 and t_hat must be scalars or (n,) arrays")
    n = int(np.prod(shape)) if shape else 1
    t = np.broadcast_to(t0, shape).reshape(n).copy()
    th = np.broadcast_to(t_hat, shape).reshape(n).copy()
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(th))):
        raise ValueError("t0 and t_hat must be finite")
    return t, th


def _match_count(h: Worldline, t: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """With scalar t0 and t_hat, take the vertex count from h (called once with one time)."""
    if t.size == 1:
        k = np.asarray(h(t)).shape[0]
        if k > 1:
            return np.full(k, t[0]), np.full(k, th[0])
    return t, th


def _positions(h: Worldline, t: np.ndarray, what: str = "h") -> np.ndarray:
    x = np.asarray(h(t), dtype=np.float64)
    if x.shape != (t.size, 3):
        raise ValueError(
            f"{what} returned shape {x.shape} for {t.size} times; give t0 (or t_hat) one "
            "entry per vertex"
        )
    return x


def retarded_time_fixed_point(
    h: Worldline,
    f: np.ndarray,
    t_hat: float | np.ndarray,
    t0: float | np.ndarray,
    delta: float = RETARDED_TIME_DELTA,
    max_iterations: int = RETARDED_TIME_MAX_ITERATIONS,
) -> RetardedSolution:
    """The paper's fixed-point iteration t_{k+1} = t̂ − |f − h(t_k)| (eq 14, 15).

    Converges for |ḣ| < 1, linearly with ratio T'(t*) = (f − h)·ḣ/|f − h| (+|ḣ| for a vertex
    coming straight at the camera, −|ḣ| going straight away). Near c the stopping rule is
    loose: when the ratio is ρ the remaining error is about δ ρ/(1 − ρ) (about 100 δ at
    ρ = 0.99).

    Parameters
    ----------
    h : callable
        Times ``(n,)`` -> vertex positions ``(n, 3)`` (vertex i at time t[i]).
    f : (3,) or (n, 3) float
        Camera position at t̂.
    t_hat : float or (n,) float
        Camera time.
    t0 : float or (n,) float
        Initial guess. The number of vertices n is the size of t0 and t_hat broadcast together;
        when both are scalars, h is called once with a single time and its row count is n.
    delta : float
        Stop when |t_{k+1} − t_k| < delta.
    max_iterations : int

    Returns
    -------
    RetardedSolution
    """
    t, th = _match_count(h, *_start(t0, t_hat))
    f = np.asarray(f, dtype=np.float64)
    iterations = np.zeros(t.size, dtype=np.int64)
    converged = np.zeros(t.size, dtype=bool)
    active = np.ones(t.size, dtype=bool)
    for _ in range(int(max_iterations)):
        r = f - _positions(h, t)
        new = th - np.sqrt(np.einsum("ij,ij->i", r, r))
        iterations += active
        done = np.abs(new - t) < delta
        done &= active
        np.copyto(t, new, where=active)
        converged |= done
        active &= ~done
        if not active.any():
            break
    return RetardedSolution(t, iterations, converged)


def retarded_time_newton(
    h: Worldline,
    dh: Worldline,
    f: np.ndarray,
    t_hat: float | np.ndarray,
    t0: float | np.ndarray,
    delta: float = RETARDED_TIME_DELTA,
    max_iterations: int = RETARDED_TIME_NEWTON_MAX_ITERATIONS,
) -> RetardedSolution:
    """Safeguarded Newton iteration on F(t) = t − t̂ + |f − h(t)|, stop when |Δt| < δ.

    F' = 1 − (f − h)·ḣ/|f − h| lies in (0, 2). Each vertex keeps a bracket [lo, hi] around its
    root: hi starts at t̂ (F(t̂) = |f − h(t̂)| >= 0) and lo at −∞; every evaluated point
    replaces hi when F >= 0 (on the valid side: outside the past cone, t* <= t <= t̂) and lo
    when F < 0. A Newton step that would leave the open bracket is replaced by bisection, so
    every iterate is <= t̂ and the brackets shrink monotonically. Where F is convex — always
    for uniform motion, the distance to a straight worldline being convex — Newton from a point
    on the valid side (e.g. guess (1), t0 = t̂) stays there and decreases monotonically to
    the root; from a start below the root one step lands above it. F' <= 0 (only possible
    with a non-physical |ḣ| >= 1) is replaced by the safe step F/2.

    Parameters
    ----------
    h : callable
        Times ``(n,)`` -> positions ``(n, 3)``.
    dh : callable
        Times ``(n,)`` -> velocities dh/dt ``(n, 3)``.
    f : (3,) or (n, 3) float
        Camera position at t̂.
    t_hat : float or (n,) float
    t0 : float or (n,) float
        Initial guess, clamped to <= t̂ (see :func:`retarded_time_fixed_point` for n).
    delta : float
    max_iterations : int

    Returns
    -------
    RetardedSolution
    """
    t, th = _match_count(h, *_start(t0, t_hat))
    t = np.minimum(t, th)
    f = np.asarray(f, dtype=np.float64)
    n = t.size
    lo = np.full(n, -np.inf)
    hi = th.copy()
    iterations = np.zeros(n, dtype=np.int64)
    converged = np.zeros(n, dtype=bool)
    active = np.ones(n, dtype=bool)
    for _ in range(int(max_iterations)):
        r = f - _positions(h, t)
        vel = _positions(dh, t, "dh")
        dist = np.linalg.norm(r, axis=-1)
        F = t - th + dist
        radial = _dot(r, vel) / np.where(dist > 0.0, dist, 1.0)
        dF = 1.0 - np.where(dist > 0.0, radial, 0.0)
        valid = F >= 0.0
        hi = np.where(active & valid, np.minimum(hi, t), hi)
        lo = np.where(active & ~valid, np.maximum(lo, t), lo)
        newton = t - F / np.where(dF > 0.0, dF, 2.0)
        outside = ((newton >= hi) & ~valid) | (newton <= lo)
        bisect = 0.5 * (np.where(np.isfinite(lo), lo, hi) + hi)
        cand = np.where(F == 0.0, t, np.where(outside, bisect, newton))
        iterations += active
        done = active & (np.abs(cand - t) < delta)
        t = np.where(active, cand, t)
        converged |= done
        active &= ~done
        if not active.any():
            break
    return RetardedSolution(t, iterations, converged)


def initial_guess(
    strategy: str,
    t_hat: float,
    previous: np.ndarray | None = None,
    before_previous: np.ndarray | None = None,
    previous_t_hat: float | None = None,
    before_previous_t_hat: float | None = None,
    n: int | None = None,
) -> np.ndarray:
    """Initial guesses for the retarded-time iteration (the paper's three strategies).

    - ``"current"`` (1): t̂;
    - ``"previous"`` (2): the previous frame's result (falls back to t̂ without one);
    - ``"extrapolate"`` (3): linear extrapolation in camera time from the two previous frames'
      results, t₁ + (t₁ − t₂)(t̂ − t̂₁)/(t̂₁ − t̂₂); equally spaced frames are assumed when
      their camera times are not given; falls back to (2), then (1), when history is missing.

    Every guess is clamped to <= t̂ (no emission after the camera time).

    Parameters
    ----------
    strategy : str
        One of ``INITIAL_GUESSES``.
    t_hat : float
        This frame's camera time.
    previous, before_previous : (n,) float, optional
        Results of the last and the second-to-last frames.
    previous_t_hat, before_previous_t_hat : float, optional
        Their camera times.
    n : int, optional
        Number of vertices, for the ``"current"`` guess without history.

    Returns
    -------
    (n,) float
        (shape ``()`` when neither history nor ``n`` gives a count).
    """
    if strategy not in INITIAL_GUESSES:
        raise ValueError(f"unknown initial guess {strategy!r}; expected one of {INITIAL_GUESSES}")
    t_hat = float(t_hat)
    if previous is not None:
        shape: tuple[int, ...] = np.shape(previous)
    elif n is not None:
        shape = (int(n),)
    else:
        shape = ()
    guess = np.full(shape, t_hat)
    if strategy in ("previous", "extrapolate") and previous is not None:
        guess = np.asarray(previous, dtype=np.float64).copy()
        if strategy == "extrapolate" and before_previous is not None:
            t1 = guess
            t2 = np.asarray(before_previous, dtype=np.float64)
            if previous_t_hat is not None and before_previous_t_hat is not None:
                step = float(previous_t_hat) - float(before_previous_t_hat)
                ratio = (t_hat - float(previous_t_hat)) / step if step != 0.0 else 0.0
            else:
                ratio = 1.0
            guess = t1 + (t1 - t2) * ratio
    return np.minimum(guess, t_hat)


def solve_retarded_times(
    P: np.ndarray,
    motion: ObjectMotion,
    spin: Spin,
    f: np.ndarray,
    t_hat: float,
    solver: str = "newton",
    t0: float | np.ndarray | None = None,
    delta: float = RETARDED_TIME_DELTA,
    max_iterations: int | None = None,
) -> RetardedSolution:
    """Retarded times of an object's vertices seen from the camera event (t̂, f).

    Parameters
    ----------
    P : (n, 3) float
        Object-frame vertex positions.
    motion : ObjectMotion
    spin : Spin
    f : (3,) float
        Camera position at t̂.
    t_hat : float
    solver : str
        One of ``SOLVERS``. ``"closed-form"`` needs ``motion.is_uniform`` and a spin that
        does not turn (``spin.is_fixed``, e.g. :class:`~terrell.physics.motion.FixedOrientation`),
        the only case in which the vertex worldlines are straight.
    t0 : float or (n,) float, optional
        Initial guess (default t̂, the paper's guess (1)); ignored by the closed form.
    delta : float
    max_iterations : int, optional
        Default: 50 for Newton, 1000 for the fixed point.

    Returns
    -------
    RetardedSolution

    Raises
    ------
    ValueError
        For an unknown solver, or the closed form with non-uniform motion or a turning spin.
    """
    P = np.asarray(P, dtype=np.float64)
    n = P.shape[0]
    t_hat = float(t_hat)
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; expected one of {SOLVERS}")
    if solver == "closed-form":
        if not motion.is_uniform or not getattr(spin, "is_fixed", False):
            raise ValueError(
                "the closed-form retarded time needs uniform motion (AtRest, UniformVelocity) "
                "and a spin that does not turn"
            )
        p = vertex_positions(P, 0.0, motion, spin)
        u = motion.velocity(0.0)
        t = retarded_time_uniform(p, u, f, t_hat)
        return RetardedSolution(t, np.zeros(n, dtype=np.int64), np.ones(n, dtype=bool))
    guess = np.full(n, t_hat) if t0 is None else np.broadcast_to(t0, (n,)).astype(np.float64)

    def h(t: np.ndarray) -> np.ndarray:
        return vertex_positions(P, t, motion, spin)

    if solver == "newton":

        def dh(t: np.ndarray) -> np.ndarray:
            return vertex_velocities(P, t, motion, spin)

        cap = RETARDED_TIME_NEWTON_MAX_ITERATIONS if max_iterations is None else max_iterations
        return retarded_time_newton(h, dh, f, t_hat, guess, delta, cap)
    cap = RETARDED_TIME_MAX_ITERATIONS if max_iterations is None else max_iterations
    return retarded_time_fixed_point(h, f, t_hat, guess, delta, cap)


# ---------------------------------------------------------------------------------------------
# Tabulation for the GPU
# ---------------------------------------------------------------------------------------------


def _hermite(
    y0: np.ndarray, y1: np.ndarray, m0: np.ndarray, m1: np.ndarray, s: np.ndarray
) -> np.ndarray:
    """Cubic Hermite on [0, 1] with end values y and end slopes m (already times the step)."""
    s2 = s * s
    s3 = s2 * s
    return (
        (2 * s3 - 3 * s2 + 1) * y0
        + (s3 - 2 * s2 + s) * m0
        + (3 * s2 - 2 * s3) * y1
        + (s3 - s2) * m1
    )


@dataclass(frozen=True)
class MotionTable:
    """An object's motion sampled at equally spaced world times, as the GPU will store it.

    The interpolation methods are the exact CPU emulation of the shader: with step
    Δ = (times[-1] − times[0])/(s − 1), u = (t − times[0])/Δ, i = clamp(floor(u), 0, s − 2),
    s = clamp(u − i, 0, 1):

    - position: cubic Hermite through position[i], position[i+1] with slopes
      Δ·velocity[i], Δ·velocity[i+1] (the exact velocities, so dg/dt is exact at samples);
    - proper time: cubic Hermite with slopes Δ/γ at the samples;
    - velocity: linear (default), or ``"hermite"``: the derivative of the position cubic, a
      quadratic that is consistent with the interpolated position and about 1000 times more
      accurate (docs/retarded-time.md);
    - acceleration, angular velocity: linear;
    - rotation: nlerp (or slerp) of the sign-aligned quaternions, with the blend fraction
      taken in proper time, (τ(t) − τ_i)/(τ_{i+1} − τ_i), τ(t) as above.

    Outside [times[0], times[-1]] the object moves on uniformly: position and proper time
    continue linearly with the end velocity and 1/γ, the velocity and rotation are held and
    acceleration and angular velocity are zero. (Iterates of the solvers may leave the window
    even when the answer is inside; they must still find a timelike worldline.)

    Attributes
    ----------
    times : (s,) float
        Equally spaced world times.
    position : (s, 3) float
        g.
    velocity : (s, 3) float
        β = dg/dt.
    proper_time : (s,) float
        τ.
    quaternion : (s, 4) float
        Unit (w, x, y, z) of R(τ(t)), consecutive ones with non-negative dot products.
    acceleration : (s, 3) float
        d²g/dt².
    angular_velocity : (s, 3) float
        ω, rad per unit proper time, world axes.
    quaternion_interpolation : str
        ``"nlerp"`` (default, cheapest on the GPU) or ``"slerp"``.
    velocity_interpolation : str
        ``"linear"`` (default) or ``"hermite"``.
    """

    times: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    proper_time: np.ndarray
    quaternion: np.ndarray
    acceleration: np.ndarray
    angular_velocity: np.ndarray
    quaternion_interpolation: str = "nlerp"
    velocity_interpolation: str = "linear"

    @property
    def step(self) -> float:
        """Δ = (times[-1] − times[0]) / (s − 1), the sample spacing."""
        return float(self.times[-1] - self.times[0]) / (self.times.size - 1)

    def _locate(self, t: float | np.ndarray):
        tt = np.asarray(t, dtype=np.float64)
        scalar = tt.ndim == 0
        tt = np.atleast_1d(tt)
        u = (tt - self.times[0]) / self.step
        i = np.clip(np.floor(u), 0, self.times.size - 2).astype(np.int64)
        s = np.clip(u - i, 0.0, 1.0)
        return tt, i, s, scalar

    @staticmethod
    def _out(x: np.ndarray, scalar: bool) -> np.ndarray:
        return x[0] if scalar else x

    def position_at(self, t: float | np.ndarray) -> np.ndarray:
        """g(t): ``(3,)`` or ``(n, 3)``."""
        tt, i, s, scalar = self._locate(t)
        d = self.step
        g = _hermite(
            self.position[i],
            self.position[i + 1],
            d * self.velocity[i],
            d * self.velocity[i + 1],
            s[:, None],
        )
        lo, hi = tt < self.times[0], tt > self.times[-1]
        g[lo] = self.position[0] + np.outer(tt[lo] - self.times[0], self.velocity[0])
        g[hi] = self.position[-1] + np.outer(tt[hi] - self.times[-1], self.velocity[-1])
        return self._out(g, scalar)

    def proper_time_at(self, t: float | np.ndarray) -> np.ndarray:
        """τ(t): ``()`` or ``(n,)``."""
        tt, i, s, scalar = self._locate(t)
        d = self.step
        rate = inverse_gamma_of(self.velocity)
        tau = _hermite(
            self.proper_time[i], self.proper_time[i + 1], d * rate[i], d * rate[i + 1], s
        )
        lo, hi = tt < self.times[0], tt > self.times[-1]
        tau[lo] = self.proper_time[0] + (tt[lo] - self.times[0]) * rate[0]
        tau[hi] = self.proper_time[-1] + (tt[hi] - self.times[-1]) * rate[-1]
        return self._out(tau, scalar)

    def _linear(self, values: np.ndarray, t: float | np.ndarray, hold: bool) -> np.ndarray:
        tt, i, s, scalar = self._locate(t)
        x = (1.0 - s)[:, None] * values[i] + s[:, None] * values[i + 1]
        if not hold:
            x[(tt < self.times[0]) | (tt > self.times[-1])] = 0.0
        return self._out(x, scalar)

    def velocity_at(self, t: float | np.ndarray) -> np.ndarray:
        """β(t), linear or the Hermite derivative (held outside): ``(3,)`` or ``(n, 3)``."""
        if self.velocity_interpolation != "hermite":
            return self._linear(self.velocity, t, hold=True)
        tt, i, s, scalar = self._locate(t)
        d = self.step
        s = s[:, None]
        v = (
            (6 * s * s - 6 * s) * (self.position[i] - self.position[i + 1]) / d
            + (3 * s * s - 4 * s + 1) * self.velocity[i]
            + (3 * s * s - 2 * s) * self.velocity[i + 1]
        )
        return self._out(v, scalar)

    def acceleration_at(self, t: float | np.ndarray) -> np.ndarray:
        """d²g/dt², linear (zero outside the table): ``(3,)`` or ``(n, 3)``."""
        return self._linear(self.acceleration, t, hold=False)

    def angular_velocity_at(self, t: float | np.ndarray) -> np.ndarray:
        """ω, linear (zero outside the table): ``(3,)`` or ``(n, 3)``."""
        return self._linear(self.angular_velocity, t, hold=False)

    def quaternion_at(self, t: float | np.ndarray) -> np.ndarray:
        """Unit quaternion of R(τ(t)): ``(4,)`` or ``(n, 4)``.

        The blend fraction is that of the interpolated proper time, (τ(t) − τ_i)/(τ_{i+1} − τ_i),
        not of t: a spin is a function of τ, and this makes a constant spin exact under slerp
        even where γ changes within a step.
        """
        tt, i, _, scalar = self._locate(t)
        tau = np.atleast_1d(self.proper_time_at(tt))
        t0, t1 = self.proper_time[i], self.proper_time[i + 1]
        s = np.clip((tau - t0) / (t1 - t0), 0.0, 1.0)
        blend = slerp if self.quaternion_interpolation == "slerp" else nlerp
        return self._out(blend(self.quaternion[i], self.quaternion[i + 1], s), scalar)

    def rotation_at(self, t: float | np.ndarray) -> np.ndarray:
        """R(τ(t)): ``(3, 3)`` or ``(n, 3, 3)``."""
        return quaternion_to_matrix(self.quaternion_at(t))

    def vertex_positions(self, P: np.ndarray, t: float | np.ndarray) -> np.ndarray:
        """Eq 13 from the table (the shader's vertex worldline): ``(n, 3)``.

        Parameters
        ----------
        P : (n, 3) float
        t : float or (n,) float
        """
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        return vertex_positions_from(
            P, self.position_at(tt), self.velocity_at(tt), self.rotation_at(tt)
        )

    def vertex_velocities(self, P: np.ndarray, t: float | np.ndarray) -> np.ndarray:
        """dh/dt of eq 13 from the table's linear β, acceleration and ω: ``(n, 3)``."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        return vertex_velocities_from(
            P,
            self.velocity_at(tt),
            self.acceleration_at(tt),
            self.rotation_at(tt),
            self.angular_velocity_at(tt),
        )


def tabulate_motion(
    motion: ObjectMotion,
    spin: Spin,
    t_start: float,
    t_end: float,
    samples: int = MOTION_TABLE_SAMPLES,
    quaternion_interpolation: str = "nlerp",
    velocity_interpolation: str = "linear",
) -> MotionTable:
    """Sample an object's motion and spin at ``samples`` equally spaced world times.

    Parameters
    ----------
    motion : ObjectMotion
    spin : Spin
        Evaluated at the proper time τ(t) of each sample.
    t_start, t_end : float
        The window, t_start < t_end (e.g. from :func:`retarded_time_window`).
    samples : int
        >= 2.
    quaternion_interpolation : str
        ``"nlerp"`` or ``"slerp"``.
    velocity_interpolation : str
        ``"linear"`` or ``"hermite"``.

    Returns
    -------
    MotionTable
    """
    if quaternion_interpolation not in QUATERNION_INTERPOLATIONS:
        raise ValueError(
            f"unknown quaternion interpolation {quaternion_interpolation!r}; expected one of "
            f"{QUATERNION_INTERPOLATIONS}"
        )
    if velocity_interpolation not in VELOCITY_INTERPOLATIONS:
        raise ValueError(
            f"unknown velocity interpolation {velocity_interpolation!r}; expected one of "
            f"{VELOCITY_INTERPOLATIONS}"
        )
    t_start, t_end, samples = float(t_start), float(t_end), int(samples)
    if not (np.isfinite(t_start) and np.isfinite(t_end) and t_start < t_end):
        raise ValueError("motion table: need finite t_start < t_end")
    if samples < 2:
        raise ValueError("motion table: at least 2 samples are needed")
    times = t_start + (t_end - t_start) * (np.arange(samples) / (samples - 1))
    tau = np.asarray(motion.proper_time(times), dtype=np.float64)
    q = matrix_to_quaternion(spin.rotation(tau))
    signs = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0, -1.0, 1.0)
    q = q * np.concatenate([[1.0], np.cumprod(signs)])[:, None]
    return MotionTable(
        times=times,
        position=np.asarray(motion.position(times), dtype=np.float64),
        velocity=np.asarray(motion.velocity(times), dtype=np.float64),
        proper_time=tau,
        quaternion=q,
        acceleration=np.asarray(motion.acceleration(times), dtype=np.float64),
        angular_velocity=np.asarray(spin.angular_velocity(tau), dtype=np.float64),
        quaternion_interpolation=quaternion_interpolation,
        velocity_interpolation=velocity_interpolation,
    )


def retarded_time_window(
    motion: ObjectMotion,
    spin: Spin,
    bounding_radius: float,
    f: np.ndarray,
    t_hat: float,
    margin: float | None = None,
) -> tuple[float, float]:
    """A world-time window [t_start, t̂] holding every emission time of the object's vertices.

    Every vertex of eq 13 lies within ρ = ``bounding_radius`` of g(t) (rotation keeps |R P|,
    contraction only shrinks it), so its F_i(t) = t − t̂ + |f − h_i(t)| is within ρ of the
    origin's F_o(t). F_o is strictly increasing, hence any root of F_i satisfies F_o(t) >= −ρ,
    i.e. t >= the origin's retarded time for the camera event (t̂ − ρ, f). That time, minus
    ``margin``, is t_start. This is exact, unlike "origin's retarded time minus the light
    crossing time 2ρ", which is too short for an object approaching the camera: the emission
    times of its front and back then differ by up to ρ/(1 − |β|) (100 ρ at 0.99c).

    Parameters
    ----------
    motion : ObjectMotion
    spin : Spin
        Not needed for the bound (kept for a uniform signature).
    bounding_radius : float
        Radius around the object origin containing every vertex (object frame), >= 0.
    f : (3,) float
        Camera position at t̂.
    t_hat : float
    margin : float, optional
        Extra time before t_start; default 1e-3 + 1% of the window.

    Returns
    -------
    (float, float)
        (t_start, t̂).
    """
    rho = float(bounding_radius)
    if not (np.isfinite(rho) and rho >= 0.0):
        raise ValueError(f"bounding radius must be >= 0, got {bounding_radius!r}")
    t_hat = float(t_hat)
    sol = retarded_time_newton(
        lambda t: np.atleast_2d(motion.position(t)),
        lambda t: np.atleast_2d(motion.velocity(t)),
        np.asarray(f, dtype=np.float64),
        t_hat - rho,
        t_hat - rho,
        delta=1e-10 * (1.0 + abs(t_hat) + rho),
        max_iterations=200,
    )
    if not sol.converged[0]:
        raise ValueError("retarded_time_window: the origin's retarded time did not converge")
    earliest = float(sol.time[0])
    if margin is None:
        margin = 1e-3 + 0.01 * (t_hat - earliest)
    del spin
    return earliest - float(margin), t_hat


def uniform_delay_window(
    offset: np.ndarray, velocity: np.ndarray, inv_gamma2: float, radius: float
) -> tuple[float, float] | None:
    """Delays [d_min, d_max] that any point within ``radius`` of a uniformly moving origin can
    have (the closed form of :func:`retarded_time_window` for uniform motion).

    With o = g(t̂) − f(t̂) and g(t̂ − d) = o − β d, a point within ρ of the origin has its delay
    between the fixed points of d ↦ |o − β d| ∓ ρ (each map is |β|-Lipschitz, so each has
    exactly one, PAPER.md §5): squared, (1 − β²) d² + 2 (o·β ± ρ) d + ρ² − |o|² = 0, whose
    positive root (one of each sign, as ρ < |o|) is taken in the form without cancellation.

    Parameters
    ----------
    offset : (3,) float
        o, the origin relative to the camera event at t̂.
    velocity : (3,) float
        β, |β| < 1.
    inv_gamma2 : float
        1 − β², formed without cancellation.
    radius : float
        ρ >= 0.

    Returns
    -------
    (float, float) or None
        None when the camera is within ρ of the origin (every delay from 0 is possible).
    """
    o = np.asarray(offset, dtype=np.float64)
    beta = np.asarray(velocity, dtype=np.float64)
    c = (radius - float(np.linalg.norm(o))) * (radius + float(np.linalg.norm(o)))
    if not c < 0.0:
        return None
    ob = float(o @ beta)

    def positive_root(b: float) -> float:  # a d^2 + 2 b d + c = 0, a > 0 > c
        disc = math.sqrt(b * b - inv_gamma2 * c)
        return -c / (b + disc) if b > 0.0 else (disc - b) / inv_gamma2

    return positive_root(radius + ob), positive_root(ob - radius)
