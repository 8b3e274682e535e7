"""Frames per second of fig. 9's fly-by with one process, local workers and a local Ray cluster.

For each configuration, --frames frames of examples/fig09_sphere_grid.toml's [animation] at
--size, written as H.264 MP4 in a temporary folder:

- ``one process``: terrell.animation.animate (one renderer in this process);
- ``N workers``: terrell.farm.render_animation(workers=N) (spawned processes);
- ``Ray, N actors``: the same on a local Ray cluster (``ray.init(num_cpus=...)`` timed apart).

Prints, per row: the fixed start cost (this process's renderer; the worker processes or
actors with their EGL contexts and renderers, until all are ready; ray.init apart), then,
with the workers started, the frames per second of the whole animation (scene sent, shader
variants compiled on first use, frames rendered, encoded and written), its wall time, the
speed-up in frames per second against one process, and the number of frames from which the
configuration beats one process start cost included (start + n / rate against one process's).
Also the 1- and 5-minute load averages before and after, as the machine may be shared.

    .venv/bin/python benchmarks/farm_speedup.py [--frames 24] [--size 640x360] [--workers 1 2]
        [--ray 2] [--no-ray]

docs/benchmarks.md quotes its output.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

from terrell.animation import animate
from terrell.demo import examples_dir
from terrell.farm import open_pool, render_animation
from terrell.farm.schedule import Farm
from terrell.rasterizer import Renderer

SCENE = "fig09_sphere_grid.toml"


def _row(name: str, start: float, wall: float, frames: int, base=None) -> tuple[float, float]:
    rate = frames / wall
    text = f"{name:18s} {start:8.1f} s {rate:8.2f} {wall:8.1f} s"
    if base is not None:
        b_start, b_rate = base
        text += f" {rate / b_rate:7.2f}x"
        if rate > b_rate:
            # start + n / rate < b_start + n / b_rate
            n = (start - b_start) / (1 / b_rate - 1 / rate)
            text += f" {max(1, n):10.0f}"
        else:
            text += f" {'never':>10s}"
    print(text, flush=True)
    return start, rate


def _farmed(name, scene, output, workers, cluster, options, base) -> None:
    t0 = time.perf_counter()
    pool = open_pool(workers, cluster)
    try:
        Farm(pool, {}).wait_ready()
        start = time.perf_counter() - t0
        t0 = time.perf_counter()
        result = render_animation(scene, output, pool=pool, **options)
        _row(name, start, time.perf_counter() - t0, len(result.frames), base)
    finally:
        pool.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=24)
    parser.add_argument("--size", default="640x360")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--ray", type=int, default=2, help="actors on the local Ray cluster")
    parser.add_argument("--no-ray", action="store_true")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    scene = examples_dir() / SCENE
    options = {"size": size, "fps": 30.0, "duration": args.frames / 30.0}
    print(f"load average before: {os.getloadavg()[0]:.1f} {os.getloadavg()[1]:.1f}")
    print(f"{SCENE}: {args.frames} frames at {size[0]}x{size[1]} to MP4, {os.cpu_count()} cores")
    print(
        f"{'':18s} {'start':>10s} {'frames/s':>8s} {'wall':>10s} {'speed-up':>8s} "
        f"{'worth from':>10s}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        renderer = Renderer()
        start = time.perf_counter() - t0
        t0 = time.perf_counter()
        result = animate(scene, out / "one.mp4", renderer=renderer, **options)
        base = _row("one process", start, time.perf_counter() - t0, len(result.frames))
        renderer.release()
        for w in args.workers:
            name = f"{w} worker{'s' if w > 1 else ''}"
            _farmed(name, scene, out / f"w{w}.mp4", w, None, options, base)
        if not args.no_ray:
            import ray

            t0 = time.perf_counter()
            ray.init(
                num_cpus=os.cpu_count(), include_dashboard=False, logging_level=logging.WARNING
            )
            print(f"ray.init (a local cluster): {time.perf_counter() - t0:.1f} s", flush=True)
            try:
                name = f"Ray, {args.ray} actors"
                _farmed(name, scene, out / "ray.mp4", args.ray, "ray", options, base)
            finally:
                ray.shutdown()
    print(f"load average after: {os.getloadavg()[0]:.1f} {os.getloadavg()[1]:.1f}")


if __name__ == "__main__":
    main()
