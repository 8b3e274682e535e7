"""Farmed animations: :func:`render_animation` on local worker processes or a Ray cluster."""

from __future__ import annotations

import math
import os
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from ..animation import (
    Animation,
    BackgroundWriter,
    FrameStats,
    InOrder,
    _frames_label,
    _StopOnInterrupt,
    frame_times,
    output_kind,
)
from ..errors import TerrellError
from ..image import AUTO
from .output import FarmOutput
from .schedule import Farm
from .work import RenderOptions, Run, payload_for

if TYPE_CHECKING:
    from ..scene import Scene

__all__ = [
    "render_animation",
    "FarmedAnimation",
    "open_pool",
    "auto_workers",
    "plan_runs",
    "CLUSTERS",
]

CLUSTERS = (None, "ray")
#: Runs per worker an animation is cut into (more: better balance, more history replay
#: only for a worker whose runs are not in order).
RUNS_PER_WORKER = 4
#: The longest run, in frames (bounds the frames held back for in-order writing).
MAX_RUN = 24


def auto_workers() -> tuple[int, list[dict[str, str]]]:
    """``--workers auto`` on this machine: one worker per GPU (each on its EGL device), else
    one per two CPU cores on a software rasterizer; with each worker's environment."""
    from .devices import hardware_devices

    gpus = hardware_devices()
    if gpus:
        return len(gpus), [{"GLCONTEXT_DEVICE_INDEX": str(d.index)} for d in gpus]
    n = max(1, (os.cpu_count() or 1) // 2)
    return n, worker_environments(n)


def worker_environments(workers: int) -> list[dict[str, str]]:
    """Each local worker's environment: its EGL device where this machine has several GPUs
    (round robin), and on llvmpipe its share of the cores (``LP_NUM_THREADS``, unless set)."""
    from .devices import hardware_devices

    gpus = hardware_devices()
    envs: list[dict[str, str]] = []
    for i in range(workers):
        env: dict[str, str] = {}
        if len(gpus) > 1:
            env["GLCONTEXT_DEVICE_INDEX"] = str(gpus[i % len(gpus)].index)
        elif not gpus and "LP_NUM_THREADS" not in os.environ:
            env["LP_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // workers))
        envs.append(env)
    return envs


def open_pool(workers: int | str = 1, cluster: str | None = None, address: str | None = None):
    """Start the workers: local processes, or Ray actors (``cluster="ray"``; ``address`` of a
    running cluster, default ``"auto"`` where one runs, else a local one is started)."""
    if cluster not in CLUSTERS:
        raise TerrellError(f"cluster must be None or 'ray', got {cluster!r}")
    if cluster == "ray":
        from .ray_cluster import RayPool

        return RayPool(workers, address)
    from .local import LocalPool

    if workers == "auto":
        n, envs = auto_workers()
        return LocalPool(n, envs)
    n = _worker_count(workers)
    return LocalPool(n, worker_environments(n))


def _worker_count(workers) -> int:
    try:
        n = int(workers)
    except (TypeError, ValueError):
        raise TerrellError(f"workers must be a number >= 1 or 'auto', got {workers!r}") from None
    if n < 1:
        raise TerrellError(f"workers must be >= 1 or 'auto', got {workers!r}")
    return n


def plan_runs(count: int, workers: int, scene_id: int, times, options: RenderOptions):
    """Cut frames 0 … count−1 into contiguous runs: about :data:`RUNS_PER_WORKER` per
    worker, at most :data:`MAX_RUN` frames each."""
    length = max(1, min(MAX_RUN, math.ceil(count / (workers * RUNS_PER_WORKER))))
    all_times = tuple(float(t) for t in times)
    return [
        Run(k, scene_id, first, min(count, first + length), all_times, options)
        for k, first in enumerate(range(0, count, length))
    ]


@dataclass(repr=False)
class FarmedAnimation(Animation):
    """What :func:`render_animation` wrote: an :class:`~terrell.animation.Animation` whose
    ``frames`` are :class:`~terrell.farm.work.FarmedFrameStats` (which worker rendered
    each).

    Attributes
    ----------
    workers : list of str
        The workers' names (the last of each slot).
    restarts : int
        Workers that died and were restarted.
    """

    workers: list[str] = field(default_factory=list)
    restarts: int = 0


def render_animation(
    scene: Scene | str | os.PathLike,
    output: str | os.PathLike,
    *,
    workers: int | str = 2,
    cluster: str | None = None,
    address: str | None = None,
    start: float | None = None,
    end: float | None = None,
    duration: float | None = None,
    fps: float | None = None,
    speed: float | None = None,
    size: tuple[int, int] | None = None,
    exposure: float | None = None,
    tessellation: str | None = None,
    samples: int | None = None,
    linear: bool = False,
    on_frame: Callable[[FrameStats, int], None] | None = None,
    pool=None,
) -> FarmedAnimation:
    """:func:`terrell.animation.animate` with the frames rendered by several workers.

    The frames are bit-identical to those of one process (the retarded-time history is
    replayed at the start of each run: :mod:`terrell.farm.work`) and are written in order
    as they arrive.

    Parameters
    ----------
    scene, output, start, end, duration, fps, speed, size, exposure, tessellation, samples,
    linear
        As for :func:`terrell.animation.animate`.
    workers : int or "auto"
        Worker processes (or Ray actors). ``"auto"``: one per GPU, else one per two cores.
    cluster : {None, "ray"}
        None: processes on this machine; ``"ray"``: actors on a Ray cluster.
    address : str, optional
        The Ray cluster to join (default: a running one, else a local one is started).
    on_frame : callable, optional
        ``on_frame(stats, total)`` after each frame is handed to the writer, in order;
        ``stats`` is a :class:`~terrell.farm.work.FarmedFrameStats`.
    pool : optional
        Workers already started (:func:`open_pool`), kept open afterwards.

    Returns
    -------
    FarmedAnimation
        The output path and per-frame statistics (which worker rendered each frame).

    Raises
    ------
    TerrellError
        For bad arguments; :class:`~terrell.farm.schedule.FarmError` for a failed frame or
        worker. No file is left at ``output`` pretending to be complete.
    """
    if not hasattr(scene, "camera"):
        from ..scene import load_scene

        scene = load_scene(scene)
    times = frame_times(scene, start, end, duration, fps, speed)
    ev = scene.image.exposure if exposure is None else exposure
    if ev != AUTO:
        ev = float(ev)
    kind = output_kind(output, linear)
    path = Path(output)
    if kind in ("mp4", "gif") and not path.parent.exists():
        raise TerrellError(f"{path}: output folder {path.parent} does not exist")
    background = tuple(float(c) for c in scene.image.background)
    options = RenderOptions(size, tessellation, samples, payload_for(kind, ev), ev, background)
    t_begin = _time.perf_counter()
    own_pool = pool is None
    if own_pool:
        pool = open_pool(workers, cluster, address)
    result = FarmedAnimation(path=path, kind=kind, times=times)
    out = writer = None
    try:
        runs = plan_runs(len(times), pool.size, 0, times, options)
        farm = Farm(pool, {0: scene})
        digits = _frames_label(len(times))
        out = FarmOutput(path, kind, times.fps, ev, digits, background, options.payload)
        writer = BackgroundWriter(out.writer, depth=4)
        in_order = InOrder(writer)
        held: dict[int, FrameStats] = {}

        def deliver(run: Run, index: int, payload, stats, frame_size) -> None:
            held[index] = stats
            result.size = tuple(frame_size)
            for i in in_order.put(index, payload):
                done = held.pop(i)
                result.frames.append(done)
                if on_frame is not None:
                    on_frame(done, len(times))

        ahead = 2 * pool.size * len(runs[0])
        with _StopOnInterrupt() as stop:
            finished = farm.run(runs, deliver, ahead=ahead, stop=lambda: stop.requested)
        result.interrupted = not finished
        result.restarts = farm.restarts
        result.workers = list(pool.labels)
        t0 = _time.perf_counter()
        writer.close()
        result.write_seconds = writer.busy_seconds + _time.perf_counter() - t0
        out.finish()
    except BaseException:
        if writer is not None:
            try:
                writer.close()
            except Exception:
                pass  # the file is discarded anyway
        if out is not None:
            out.discard()
        raise
    finally:
        if own_pool:
            pool.close(force=result.interrupted or len(result.frames) < len(times))
        result.wall_seconds = _time.perf_counter() - t_begin
    return result
