"""Iteration counts of the retarded-time solvers per initial guess (paper figures 11, 12).

Setup (PAPER.md §4): a camera rests at the origin, f = 0. A cube of edge ``cube_size`` (the
eight corners of :func:`terrell.scene.meshes.cube`, no rotation) moves along +x with speed β,
its centre at g(t) = (β t, 0, −``closest_distance``), so the centre is closest to the camera at
world time t = 0. The camera's frames are at t̂ = −duration/2 + k/fps, k = 0 … duration·fps
(20 s at 30 fps: 601 frames). In every frame, for every corner, the retarded time is solved by

- the fixed-point iteration (eq 14, 15) and the safeguarded Newton iteration,
- each from the three initial guesses: (1) ``current`` t̂, (2) ``previous`` (that strategy's
  own result in the previous frame), (3) ``extrapolate`` (linear extrapolation from its
  results in the two previous frames), falling back to (2) and (1) where no history exists,

with δ = 1e-4 and the paper's iteration caps (1000 for the fixed point, 50 for Newton). The
closed form (PAPER.md §5) is the truth. The corners' worldlines (eq 12) are straight lines
h_i(t) = p_i + u t with p_i = :func:`~terrell.physics.motion.vertex_positions` at t = 0, which
the iterations evaluate directly.

Output: a CSV with one row per (β, frame, solver, guess) and a PNG plot of the mean iterations
per vertex against camera time, one panel per β.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from ..physics.motion import FixedOrientation, UniformVelocity, vertex_positions
from ..physics.retarded import (
    INITIAL_GUESSES,
    initial_guess,
    retarded_time_fixed_point,
    retarded_time_newton,
    retarded_time_uniform,
)
from ..tolerances import (
    RETARDED_TIME_DELTA,
    RETARDED_TIME_MAX_ITERATIONS,
    RETARDED_TIME_NEWTON_MAX_ITERATIONS,
)

__all__ = ["ITERATIVE_SOLVERS", "run_experiment", "format_summary", "cube_corners"]

#: The iterative solvers compared (the closed form is the reference).
ITERATIVE_SOLVERS = ("fixed-point", "newton")

CSV_NAME = "retarded-time.csv"
PLOT_NAME = "retarded-time.png"


def cube_corners(size: float) -> np.ndarray:
    """The eight distinct corner positions ``(8, 3)`` of ``terrell.scene.meshes.cube(size)``."""
    from ..scene.meshes import cube

    return np.unique(np.asarray(cube(size).positions, dtype=np.float64), axis=0)


def _solve(solver, p, u, f, t_hat, t0, delta):
    def h(t):
        return p + t[:, None] * u

    if solver == "newton":
        return retarded_time_newton(
            h,
            lambda t: np.broadcast_to(u, (t.size, 3)),
            f,
            t_hat,
            t0,
            delta,
            RETARDED_TIME_NEWTON_MAX_ITERATIONS,
        )
    return retarded_time_fixed_point(h, f, t_hat, t0, delta, RETARDED_TIME_MAX_ITERATIONS)


def _run_beta(beta, corners, t_hats, closest_distance, delta):
    """Per-frame statistics for one speed: dict (solver, guess) -> dict of (frames,) arrays."""
    motion = UniformVelocity((0.0, 0.0, -closest_distance), (beta, 0.0, 0.0))
    spin = FixedOrientation()
    p = vertex_positions(corners, 0.0, motion, spin)
    u = motion.velocity(0.0)
    f = np.zeros(3)
    nv, nf = corners.shape[0], t_hats.size
    truth = np.stack([retarded_time_uniform(p, u, f, th) for th in t_hats])  # (frames, nv)
    out = {}
    for solver in ITERATIVE_SOLVERS:
        # Guess (1) needs no history: all frames at once.
        th_flat = np.repeat(t_hats, nv)
        sol = _solve(solver, np.tile(p, (nf, 1)), u, f, th_flat, th_flat, delta)
        results = {
            "current": (
                sol.time.reshape(nf, nv),
                sol.iterations.reshape(nf, nv),
                sol.converged.reshape(nf, nv),
            )
        }
        for guess in ("previous", "extrapolate"):
            times = np.empty((nf, nv))
            its = np.empty((nf, nv), dtype=np.int64)
            conv = np.empty((nf, nv), dtype=bool)
            for k, th in enumerate(t_hats):
                t0 = initial_guess(
                    guess,
                    th,
                    previous=times[k - 1] if k >= 1 else None,
                    before_previous=times[k - 2] if k >= 2 else None,
                    previous_t_hat=t_hats[k - 1] if k >= 1 else None,
                    before_previous_t_hat=t_hats[k - 2] if k >= 2 else None,
                    n=nv,
                )
                s = _solve(solver, p, u, f, th, t0, delta)
                times[k], its[k], conv[k] = s.time, s.iterations, s.converged
            results[guess] = (times, its, conv)
        for guess in INITIAL_GUESSES:
            times, its, conv = results[guess]
            err = np.abs(times - truth)
            out[(solver, guess)] = {
                "mean_iterations": its.mean(axis=1),
                "max_iterations": its.max(axis=1),
                "max_abs_error": err.max(axis=1),
                "max_abs_error_converged": float(np.max(err[conv], initial=0.0)),
                "all_converged": conv.all(axis=1),
                "iterations": its,
                "unconverged": int((~conv).sum()),
            }
    return out


def run_experiment(
    output_dir: str | os.PathLike | None = None,
    betas: tuple[float, ...] = (0.5, 0.99),
    duration: float = 20.0,
    fps: float = 30.0,
    *,
    cube_size: float = 2.0,
    closest_distance: float = 5.0,
    delta: float = RETARDED_TIME_DELTA,
) -> dict:
    """Run the retarded-time experiment; write the CSV and the plot when ``output_dir`` is set.

    Parameters
    ----------
    output_dir : path, optional
        Folder for ``retarded-time.csv`` and ``retarded-time.png`` (created); None writes
        nothing.
    betas : tuple of float
        Speeds of the cube, each in (0, 1).
    duration : float
        Camera time covered, centred on the closest approach (t = 0), > 0.
    fps : float
        Frames per unit of camera time (the frame step is 1/fps), > 0.
    cube_size : float
        Edge of the cube.
    closest_distance : float
        Distance of the cube's centre path from the camera (> the cube's half diagonal).
    delta : float
        Stopping tolerance of eq 15.

    Returns
    -------
    dict
        ``parameters``; ``results``: {β: {"solver/guess": {"mean_iterations",
        "max_iterations", "max_abs_error" (all solves), "max_abs_error_converged" (solves that
        met the stopping rule), "unconverged" (count of vertex solves)}}}; ``csv`` and
        ``plot`` paths (or None).
    """
    betas = tuple(float(b) for b in betas)
    if not betas or not all(0.0 < b < 1.0 for b in betas):
        raise ValueError(f"betas must be speeds in (0, 1), got {betas}")
    if not (duration > 0.0 and fps > 0.0):
        raise ValueError("duration and fps must be > 0")
    if not closest_distance > np.sqrt(3.0) * cube_size / 2.0:
        raise ValueError("closest_distance must exceed the cube's half diagonal")
    frames = int(round(duration * fps)) + 1
    t_hats = -0.5 * duration + np.arange(frames) / fps
    corners = cube_corners(cube_size)
    per_beta = {b: _run_beta(b, corners, t_hats, closest_distance, delta) for b in betas}

    results: dict[float, dict[str, dict[str, float]]] = {}
    for b, stats in per_beta.items():
        results[b] = {}
        for (solver, guess), s in stats.items():
            results[b][f"{solver}/{guess}"] = {
                "mean_iterations": float(s["iterations"].mean()),
                "max_iterations": int(s["iterations"].max()),
                "max_abs_error": float(s["max_abs_error"].max()),
                "max_abs_error_converged": s["max_abs_error_converged"],
                "unconverged": s["unconverged"],
            }
    summary = {
        "parameters": {
            "betas": betas,
            "duration": float(duration),
            "fps": float(fps),
            "frames": frames,
            "vertices": int(corners.shape[0]),
            "cube_size": float(cube_size),
            "closest_distance": float(closest_distance),
            "delta": float(delta),
        },
        "results": results,
        "csv": None,
        "plot": None,
    }
    if output_dir is not None:
        out = Path(output_dir)
        out.mkdir(parents=True, exist_ok=True)
        summary["csv"] = str(_write_csv(out / CSV_NAME, per_beta, t_hats))
        summary["plot"] = str(_write_plot(out / PLOT_NAME, per_beta, t_hats))
    return summary


def _write_csv(path: Path, per_beta: dict, t_hats: np.ndarray) -> Path:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "beta",
                "frame",
                "t_hat",
                "solver",
                "guess",
                "mean_iterations",
                "max_iterations",
                "max_abs_error",
                "all_converged",
            ]
        )
        for b, stats in per_beta.items():
            for k, th in enumerate(t_hats):
                for solver in ITERATIVE_SOLVERS:
                    for guess in INITIAL_GUESSES:
                        s = stats[(solver, guess)]
                        w.writerow(
                            [
                                f"{b:g}",
                                k,
                                f"{th:.6f}",
                                solver,
                                guess,
                                f"{s['mean_iterations'][k]:.4f}",
                                int(s["max_iterations"][k]),
                                f"{s['max_abs_error'][k]:.3e}",
                                int(bool(s["all_converged"][k])),
                            ]
                        )
    return path


_COLOURS = {"current": (214, 39, 40), "previous": (31, 119, 180), "extrapolate": (44, 160, 44)}


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType sizes
        return ImageFont.load_default()


def _polyline(draw, pts: list[tuple[float, float]], colour, width: int, dashed: bool) -> None:
    if not dashed:
        draw.line(pts, fill=colour, width=width, joint="curve")
        return
    # Dashes of about 8 px along the curve, gaps of about 5 px.
    on, acc = True, 0.0
    for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:], strict=True):
        seg = float(np.hypot(x1 - x0, y1 - y0))
        if on:
            draw.line([(x0, y0), (x1, y1)], fill=colour, width=width)
        acc += seg
        if acc >= (8.0 if on else 5.0):
            on, acc = not on, 0.0


def _write_plot(path: Path, per_beta: dict, t_hats: np.ndarray) -> Path:
    from PIL import Image, ImageDraw

    panel_w, panel_h = 1100, 420
    left, right, top, bottom = 90, 230, 50, 60
    width = left + panel_w + right
    height = len(per_beta) * (top + panel_h + bottom)
    img = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(img)
    font, small = _font(18), _font(14)
    peak = max(float(s["mean_iterations"].max()) for st in per_beta.values() for s in st.values())
    y_top = 10.0 ** max(1, int(np.ceil(np.log10(max(peak, 1.0)) + 1e-9)))
    x0, x1 = float(t_hats[0]), float(t_hats[-1])

    for row, (b, stats) in enumerate(per_beta.items()):
        oy = row * (top + panel_h + bottom) + top

        def X(t, x0=x0, x1=x1):
            return left + (t - x0) / (x1 - x0) * panel_w

        def Y(v, oy=oy):
            return oy + panel_h - np.log10(max(v, 1.0)) / np.log10(y_top) * panel_h

        draw.rectangle([left, oy, left + panel_w, oy + panel_h], outline="black", width=1)
        draw.text((left, oy - 32), f"cube passing at beta = {b:g}", fill="black", font=font)
        # y axis: decades (log scale), with minor ticks.
        for e in range(int(round(np.log10(y_top))) + 1):
            y = Y(10.0**e)
            draw.line([(left - 8, y), (left, y)], fill="black", width=1)
            draw.line([(left, y), (left + panel_w, y)], fill=(225, 225, 225), width=1)
            label = f"{10**e:d}"
            draw.text((left - 12, y), label, fill="black", font=small, anchor="rm")
            for m in range(2, 10):
                if 10.0**e * m < y_top:
                    ym = Y(10.0**e * m)
                    draw.line([(left - 4, ym), (left, ym)], fill="black", width=1)
        # x axis: camera time.
        step = 2.0 if (x1 - x0) >= 8.0 else 0.5
        tick = np.ceil(x0 / step) * step
        while tick <= x1 + 1e-9:
            x = X(tick)
            draw.line([(x, oy + panel_h), (x, oy + panel_h + 6)], fill="black", width=1)
            draw.text((x, oy + panel_h + 8), f"{tick:g}", fill="black", font=small, anchor="ma")
            tick += step
        draw.text(
            (left + panel_w / 2, oy + panel_h + 30),
            "camera time t_hat (closest approach of the cube centre at t = 0)",
            fill="black",
            font=small,
            anchor="ma",
        )
        draw.text((10, oy + panel_h / 2), "mean", fill="black", font=small)
        draw.text((10, oy + panel_h / 2 + 16), "iterations", fill="black", font=small)
        draw.text((10, oy + panel_h / 2 + 32), "per vertex", fill="black", font=small)
        # Curves and legend.
        ly = oy + 10
        for solver in ITERATIVE_SOLVERS:
            for guess in INITIAL_GUESSES:
                s = stats[(solver, guess)]
                pts = [(X(t), Y(v)) for t, v in zip(t_hats, s["mean_iterations"], strict=True)]
                dashed = solver == "newton"
                w = 2 if dashed else 3
                _polyline(draw, pts, _COLOURS[guess], w, dashed)
                lx = left + panel_w + 15
                _polyline(
                    draw,
                    [(lx + 2.0 * j, ly + 8) for j in range(21)],
                    _COLOURS[guess],
                    w,
                    dashed,
                )
                draw.text((lx + 48, ly), f"{solver}, {guess}", fill="black", font=small)
                ly += 24
    img.save(path)
    return path


def format_summary(summary: dict) -> str:
    """A plain-text table of :func:`run_experiment`'s summary.

    One line per (β, solver, guess): mean and max iterations per vertex, the largest error
    against the closed form over all solves and over the converged ones, and the number of
    vertex solves that hit the iteration cap.
    """
    p = summary["parameters"]
    lines = [
        f"retarded-time experiment: cube of edge {p['cube_size']:g} passing at distance "
        f"{p['closest_distance']:g}; {p['frames']} frames over {p['duration']:g} s at "
        f"{p['fps']:g} fps; {p['vertices']} vertices; delta = {p['delta']:g}",
        f"{'beta':>5}  {'solver':<12}{'guess':<12}{'mean iter':>10}{'max iter':>10}"
        f"{'max |err|':>11}{'conv. |err|':>13}{'unconverged':>13}",
    ]
    for b, rows in summary["results"].items():
        for key, r in rows.items():
            solver, guess = key.split("/")
            lines.append(
                f"{b:>5g}  {solver:<12}{guess:<12}{r['mean_iterations']:>10.2f}"
                f"{r['max_iterations']:>10d}{r['max_abs_error']:>11.2e}"
                f"{r['max_abs_error_converged']:>13.2e}{r['unconverged']:>13d}"
            )
    if summary.get("csv"):
        lines.append(f"CSV: {summary['csv']}")
    if summary.get("plot"):
        lines.append(f"plot: {summary['plot']}")
    return "\n".join(lines)
