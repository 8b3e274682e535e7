"""How a moving object's motion reaches the GPU (``shaders/motion.glsl``).

Uniform motion with a fixed or constant spin is passed as a few uniforms and evaluated in
closed form. Any other motion (orbits, hyperbolic motion, keyframes, Python callables, keyframed
spins) is tabulated for each frame over the window of light-travel delays d = t̂ − t that the
object's vertices can have, in a float32 storage buffer of three rows:

- row 0: g(t̂ − d) − f(t̂) and the proper time τ(t̂ − d);
- row 1: β(t̂ − d) and 1/γ;
- row 2: the spin quaternion (w, x, y, z) of R(τ(t̂ − d)).

Rows 0 are interpolated by cubic Hermite polynomials using the exact derivatives at the
samples (d(g − f)/dd = −β, dτ/dd = −1/γ), row 1 linearly, row 2 by normalised linear
interpolation. :meth:`MotionTable.state_at` is the exact CPU emulation (float64).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.motion import (
    ConstantSpin,
    FixedOrientation,
    inverse_gamma_at,
    matrix_to_quaternion,
)
from ..tolerances import MOTION_TABLE_SAMPLES

__all__ = [
    "MotionTable",
    "NoRetardedTime",
    "UnresolvedMotion",
    "delay_window",
    "classify_motion",
    "fixed_rotation",
    "MOTION_KIND",
]

MOTION_KIND = {"static": 0, "uniform": 1, "tabulated": 2}
SPIN_KIND = {"fixed": 0, "constant": 1, "tabulated": 2}
#: Longest light-travel delay searched for a retarded time (units of time, c = 1).
MAX_DELAY = 1e12


#: Fewest motion-table samples per turn of an orbit: below it the table (a cubic Hermite
#: spline of the samples) aliases the orbit, and the retarded times of the vertices, solved on
#: a position and velocity that no longer follow any worldline, do not converge.
SAMPLES_PER_TURN = 8


class UnresolvedMotion(ValueError):
    """The motion changes faster than this frame's motion table resolves (an orbit whose
    period is shorter than :data:`SAMPLES_PER_TURN` table steps): ``field`` is the motion's
    field to change, the message the smallest value this frame resolves."""

    field = "motion.radius"


class NoRetardedTime(ValueError):
    """No light the object emitted reaches the camera at this t̂ (within :data:`MAX_DELAY`):
    the object cannot be seen in this frame."""


def classify_motion(obj) -> tuple[str, str]:
    """(motion kind, spin kind) of a scene object, as the GPU evaluates them."""
    motion = getattr(obj, "motion", None)
    spin = getattr(obj, "spin", None)
    if spin is None or isinstance(spin, FixedOrientation):
        spin_kind = "fixed"
    elif isinstance(spin, ConstantSpin):
        spin_kind = "fixed" if spin.rate == 0.0 else "constant"
    else:
        spin_kind = "tabulated"
    uniform = motion is None or bool(getattr(motion, "is_uniform", False))
    moving = motion is not None and bool(np.any(np.asarray(motion.velocity(0.0)) != 0.0))
    if spin_kind == "tabulated" or not uniform:
        return "tabulated", spin_kind
    if not moving and spin_kind == "fixed":
        return "static", spin_kind
    return "uniform", spin_kind


def fixed_rotation(obj) -> np.ndarray:
    """The object's orientation when it does not spin (or a constant spin's initial one)."""
    spin = getattr(obj, "spin", None)
    if isinstance(spin, ConstantSpin):
        return spin.initial
    if isinstance(spin, FixedOrientation):
        return spin.matrix
    return np.asarray(obj.rotation, dtype=np.float64)


def _increasing_root(fun, lo: float, hi: float, f_lo: float, f_hi: float, tol: float):
    """A bracket ``(lo, hi)`` of the root of an increasing function, at most ``tol`` wide.

    ``fun(lo) = f_lo < 0 <= f_hi = fun(hi)`` on entry and on return, or ``lo = hi`` where
    an evaluation hits the root exactly (``fun`` is then 0 there: a function linear near its
    root, as the windows' are where the camera is within the radius, is solved by the first
    secant). Regula falsi with the Illinois rule (the value kept at an end that stays is
    halved, so both ends move): about ten evaluations for a smooth function, where bisection
    took eighty; a bisection step wherever the secant leaves the bracket, and bisection after
    100 steps.
    """
    kept = 0  # +1: hi stayed last time, -1: lo stayed
    for step in range(300):
        if hi - lo <= tol:
            break
        x = hi - f_hi * (hi - lo) / (f_hi - f_lo) if step < 100 else 0.5 * (lo + hi)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        fx = fun(x)
        if fx == 0.0:
            return x, x  # the root itself
        if fx < 0.0:
            lo, f_lo = x, fx
            f_hi = 0.5 * f_hi if kept == 1 else f_hi
            kept = 1
        else:
            hi, f_hi = x, fx
            f_lo = 0.5 * f_lo if kept == -1 else f_lo
            kept = -1
    return lo, hi


def delay_window(motion, radius: float, camera_position: np.ndarray, t_hat: float):
    """Delays [d_min, d_max] that any point within ``radius`` of the origin can have.

    A vertex's delay solves d = |h(t̂ − d) − f| with |h − g| <= radius (eq 13 only
    contracts), so it lies between the fixed points of d ↦ |g(t̂ − d) − f| ∓ radius; the map
    has Lipschitz constant |v| < 1, so d − φ(d) increases monotonically and each fixed point is
    bracketed (:func:`_increasing_root`, to 1e-10 (1 + d)). The window is the outer ends of
    the two brackets, so it holds them however wide the brackets are.
    """
    f = np.asarray(camera_position, dtype=np.float64)

    def bracket(offset: float) -> tuple[float, float]:
        def excess(d: float) -> float:
            return d - max(0.0, float(np.linalg.norm(motion.position(t_hat - d) - f)) + offset)

        lo, hi = 0.0, 1.0
        f_lo, f_hi = excess(lo), excess(hi)
        if f_lo >= 0.0:
            return lo, lo
        while f_hi < 0.0:
            lo, f_lo = hi, f_hi
            hi *= 2.0
            if hi > MAX_DELAY:
                raise NoRetardedTime(
                    "no retarded time: no light it emitted reaches the camera at "
                    f"t = {t_hat:g} (delays up to {MAX_DELAY:g} searched)"
                )
            f_hi = excess(hi)
        return _increasing_root(excess, lo, hi, f_lo, f_hi, 1e-10 * (1.0 + hi))

    return max(0.0, bracket(-radius)[0]), bracket(radius)[1]


def _check_resolved(motion, step: float, span: float) -> None:
    """Raise :class:`UnresolvedMotion` for an orbit of period 2π r / v shorter than
    :data:`SAMPLES_PER_TURN` table steps of ``step``; ``span``: the table's delays (time)."""
    omega = float(getattr(motion, "angular_speed", 0.0))  # CircularOrbit: ω = v / r
    if not omega * SAMPLES_PER_TURN * step > 2.0 * np.pi:
        return
    smallest = SAMPLES_PER_TURN * step * motion.speed / (2.0 * np.pi)
    raise UnresolvedMotion(
        f"orbit radius {motion.radius:.3g} is too small to follow: its period "
        f"{2.0 * np.pi / omega:.3g} is shorter than {SAMPLES_PER_TURN} steps of this frame's "
        f"motion table ({step:.3g} each; the object's light delays span "
        f"{span:.3g}), which follows orbits of radius >= {smallest:.3g} only; for an orbit "
        "that small give the object no motion (at rest on the centre)"
    )


#: A table samples the motion ahead of its frame's delay window for the frames that follow
#: (:meth:`MotionTable.for_frame` reuses it while their windows fit): this many window widths
#: towards shorter delays (later emission times, where a forward animation's windows move)
#: and half that towards longer ones.
LOOKAHEAD_WINDOWS = 2.0
#: The most samples a table with its lookahead may have (the lookahead shrinks to fit).
MAX_TABLE_SAMPLES = 8192


def _power_of_two_at_most(x: float) -> float:
    return 2.0 ** math.floor(math.log2(x))


@dataclass
class MotionTable:
    """A tabulated motion for one object, valid for the frames whose delay windows it covers.

    Samples lie at world times on a grid of spacing ``step`` (a power of two, at most the
    delay window's width over MOTION_TABLE_SAMPLES − 1) at multiples of it, so that a table
    built for one frame and one reused from an earlier frame hold the same samples where
    they overlap: a frame's picture does not depend on which frames came before.

    Attributes
    ----------
    start, step : float
        Delay of sample 0 and between samples, at this frame's t̂.
    data : (3, samples, 4) float64
        The three rows described in the module docstring; row 0 relative to
        ``camera_position``.
    time0 : float
        World time of sample 0 (samples i at time0 − i·step).
    camera_position : (3,) float
        f at the frame the table was built for; ``shift`` = that − f(t̂) is added to row 0.
    shift : (3,) float
    window : (float, float)
        This frame's delay window (padded), inside [start, start + step (samples − 1)].
    """

    start: float
    step: float
    data: np.ndarray
    time0: float = 0.0
    camera_position: np.ndarray | None = None
    shift: tuple[float, float, float] = (0.0, 0.0, 0.0)
    window: tuple[float, float] = (0.0, 0.0)

    def window_origins(self, most: int = 64) -> tuple[np.ndarray, float]:
        """At most ``most`` origins g − f(t̂) of this frame's window and how far (<=) any
        origin of the window is from the nearest of them (the speed is < 1)."""
        lo = max(0, int(math.floor((self.window[0] - self.start) / self.step)))
        hi = min(self.samples - 1, int(math.ceil((self.window[1] - self.start) / self.step)))
        every = max(1, -(-(hi - lo + 1) // most))
        picked = np.arange(lo, hi + 1, every)
        if picked[-1] != hi:
            picked = np.append(picked, hi)
        return self.data[0, picked, :3] + np.asarray(self.shift), 0.5 * every * self.step

    @classmethod
    def build(
        cls,
        motion,
        spin,
        radius: float,
        camera_position: np.ndarray,
        t_hat: float,
        samples: int = MOTION_TABLE_SAMPLES,
        window: tuple[float, float] | None = None,
    ) -> MotionTable:
        """The table of one frame (``window``: its delay window if known), with samples
        ahead of it for the next frames (LOOKAHEAD_WINDOWS)."""
        d_min, d_max = window or delay_window(motion, radius, camera_position, t_hat)
        pad = 1e-3 * (d_max - d_min) + 1e-6
        d_min, d_max = max(0.0, d_min - pad), d_max + pad
        step = _power_of_two_at_most((d_max - d_min) / (samples - 1))
        _check_resolved(motion, step, d_max - d_min)
        width = d_max - d_min
        ahead = LOOKAHEAD_WINDOWS * width
        while True:  # times of the first and last samples on the grid of multiples of step
            t_last = math.floor((t_hat - d_max - 0.5 * ahead) / step) * step
            t_first = math.ceil((t_hat - d_min + ahead) / step) * step
            n = int(round((t_first - t_last) / step)) + 1
            if n <= MAX_TABLE_SAMPLES or ahead == 0.0:
                break
            ahead = 0.0 if ahead < width else 0.5 * ahead
        t = t_first - step * np.arange(n)
        f = np.asarray(camera_position, dtype=np.float64)
        data = np.zeros((3, n, 4))
        data[0, :, :3] = motion.position(t) - f
        tau = np.asarray(motion.proper_time(t), dtype=np.float64)
        data[0, :, 3] = tau
        data[1, :, :3] = motion.velocity(t)
        data[1, :, 3] = inverse_gamma_at(motion, t)  # from the rapidity where |v| rounds to 1
        if spin is not None:
            data[2] = matrix_to_quaternion(spin.rotation(tau))
            # keep neighbouring quaternions in the same hemisphere for the interpolation
            signs = np.sign(np.einsum("ij,ij->i", data[2, 1:], data[2, :-1]))
            signs[signs == 0] = 1.0
            data[2, 1:] *= np.cumprod(signs)[:, None]
        else:
            data[2, :, 0] = 1.0
        return cls(
            start=float(t_hat - t_first),
            step=float(step),
            data=data,
            time0=float(t_first),
            camera_position=f.copy(),
            window=(d_min, d_max),
        )

    @classmethod
    def for_frame(
        cls,
        previous: MotionTable | None,
        motion,
        spin,
        radius: float,
        camera_position: np.ndarray,
        t_hat: float,
    ) -> MotionTable:
        """This frame's table: ``previous`` moved to t̂ where it serves (:meth:`follow`),
        else a new one."""
        if previous is not None:
            table = previous.follow(motion, radius, camera_position, t_hat)
            if table is not None:
                return table
        return cls.build(motion, spin, radius, camera_position, t_hat)

    def follow(
        self, motion, radius: float, camera_position: np.ndarray, t_hat: float
    ) -> MotionTable | None:
        """This table at another frame (t̂, f), or None where a new one is needed.

        The frame's delay window (the fixed points of d ↦ |g(t̂ − d) − f| ∓ radius,
        :func:`delay_window`) is found from the samples themselves, each fixed point
        bracketed between two samples and refined on the motion; the table serves when it
        covers the window and a new table for it would have the same spacing (so the frame
        gets the samples a new table would have)."""
        f = np.asarray(camera_position, dtype=np.float64)
        start = float(t_hat - self.time0)
        origins = self.data[0, :, :3]
        offset_f = self.camera_position - f
        n = self.samples

        ox, oy, oz = (float(c) for c in offset_f)

        def excess_at(i: int, offset: float) -> float:  # increasing in i (the delay)
            x, y, z = origins[i].tolist()  # Python floats: a few ns an operation, not a ufunc
            distance = math.sqrt((x + ox) ** 2 + (y + oy) ** 2 + (z + oz) ** 2)
            return start + self.step * i - max(0.0, distance + offset)

        ends = []
        for offset in (-radius, radius):
            if excess_at(0, offset) >= 0.0:
                if offset < 0.0 and start <= 0.0:
                    ends.append(0.0)  # the window begins at d = 0, in the table
                    continue
                return None  # the window begins before the table, or ends there
            if excess_at(n - 1, offset) < 0.0:
                return None  # the window ends beyond the table
            lo_i, hi_i = 0, n - 1  # excess < 0 at lo_i, >= 0 at hi_i: bisect the samples
            while hi_i - lo_i > 1:
                mid = (lo_i + hi_i) // 2
                if excess_at(mid, offset) < 0.0:
                    lo_i = mid
                else:
                    hi_i = mid

            def fun(d: float, offset: float = offset) -> float:
                return d - max(0.0, float(np.linalg.norm(motion.position(t_hat - d) - f)) + offset)

            d_lo, d_hi = start + self.step * lo_i, start + self.step * hi_i
            lo, hi = _increasing_root(
                fun,
                d_lo,
                d_hi,
                excess_at(lo_i, offset),
                excess_at(hi_i, offset),
                1e-10 * (1.0 + d_hi),
            )
            ends.append(lo if offset < 0.0 else hi)
        d_min, d_max = max(0.0, ends[0]), ends[1]
        pad = 1e-3 * (d_max - d_min) + 1e-6
        d_min, d_max = max(0.0, d_min - pad), d_max + pad
        if _power_of_two_at_most((d_max - d_min) / (MOTION_TABLE_SAMPLES - 1)) != self.step:
            return None
        if not (start <= d_min and d_max <= start + self.step * (n - 1)):
            return None
        return MotionTable(
            start=start,
            step=self.step,
            data=self.data,
            time0=self.time0,
            camera_position=self.camera_position,
            shift=tuple(self.camera_position - f),
            window=(d_min, d_max),
        )

    @property
    def samples(self) -> int:
        return self.data.shape[1]

    def state_at(self, d: np.ndarray) -> dict[str, np.ndarray]:
        """CPU emulation of ``motion_at`` / ``spin_at`` in motion.glsl, at delays ``(n,)``."""
        d = np.atleast_1d(np.asarray(d, dtype=np.float64))
        u = (d - self.start) / self.step
        i = np.clip(np.floor(u).astype(int), 0, self.samples - 2)
        s = (u - i)[:, None]
        a0, a1 = self.data[0, i], self.data[0, i + 1]
        b0, b1 = self.data[1, i], self.data[1, i + 1]
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        p = h00 * a0 + h10 * (-self.step * b0) + h01 * a1 + h11 * (-self.step * b1)
        p[:, :3] += np.asarray(self.shift)
        b = (1 - s) * b0 + s * b1
        q = (1 - s) * self.data[2, i] + s * self.data[2, i + 1]
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return {
            "origin": p[:, :3],
            "proper_time": p[:, 3],
            "beta": b[:, :3],
            "inv_gamma": b[:, 3],
            "quaternion": q,
        }
