"""What a worker does: render runs of frames with one renderer, exactly as one process would.

A :class:`Run` is a contiguous range of frames of one scene. A :class:`RunRenderer` (one per
worker, holding the worker's :class:`~terrell.rasterizer.Renderer`) renders it after bringing
the retarded-time history up to the run's first frame: where the scene's frames depend on
earlier ones (:func:`terrell.rasterizer.history.uses_history`), the frames between the last
one this worker rendered and the run's start are replayed by compute shader (1) alone
(about 5 % of a frame each), from frame 0 if the worker has not rendered an earlier frame of
the scene. Every frame is then bit-identical to one rendered by a single renderer that went
through all frames in order (tests/test_farm.py).

Frames leave the worker encoded as the output needs them (:func:`encode_frame`): display
pixels (uint8 sRGB, the tone mapping done here) for a video, PNG or ``.npy`` file bytes for a
folder.
"""

from __future__ import annotations

import io
import os
import socket
import time as _time
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from ..animation import FrameStats, display_pixels
from ..image import write_image

__all__ = [
    "Run",
    "RenderOptions",
    "FarmedFrameStats",
    "RunRenderer",
    "encode_frame",
    "payload_for",
]


def payload_for(kind: str, exposure: float | str) -> str:
    """What a worker sends for each frame of an output of ``kind``: display pixels for a
    video at a fixed exposure, the linear image for a video with ``"auto"`` exposure (it
    follows the frames in order, so the parent tone maps), else the file's bytes."""
    if kind in ("mp4", "gif"):
        return "linear" if isinstance(exposure, str) else "pixels"
    return kind


@dataclass(frozen=True)
class RenderOptions:
    """The per-frame options of :meth:`Renderer.render` and of the output encoding.

    Attributes
    ----------
    size : (int, int) or None
    tessellation : str or None
    samples : int or None
    payload : {"pixels", "linear", "png", "npy"}
        What each frame is sent back as (:func:`encode_frame`).
    exposure : float or "auto"
        EV stops for the 8-bit payloads.
    background : tuple of float, optional
        The scene's background colour (left out of an auto exposure's key).
    """

    size: tuple[int, int] | None = None
    tessellation: str | None = None
    samples: int | None = None
    payload: str = "pixels"
    exposure: float | str = 0.0
    background: tuple | None = None


@dataclass(frozen=True)
class Run:
    """Frames ``first`` … ``stop − 1`` of one scene, at the world times ``times``.

    Attributes
    ----------
    run_id : int
    scene_id : int
        Which of the scenes sent to the workers.
    first, stop : int
        The frame indices, ``first <= i < stop``.
    times : tuple of float
        World times t̂ of frames 0 … stop − 1 (the earlier ones for the history replay).
    options : RenderOptions
    """

    run_id: int
    scene_id: int
    first: int
    stop: int
    times: tuple[float, ...]
    options: RenderOptions

    def __len__(self) -> int:
        return self.stop - self.first

    def rest(self, first: int, run_id: int) -> Run:
        """The frames from ``first`` on, as a new run."""
        return Run(run_id, self.scene_id, first, self.stop, self.times, self.options)


@dataclass
class FarmedFrameStats(FrameStats):
    """:class:`~terrell.animation.FrameStats` of a frame rendered by a worker.

    Attributes
    ----------
    worker : str
        Which worker rendered it (e.g. ``"worker 2 (pid 1234)"``).
    pid : int
        Process id of that worker on its node.
    node : str
        Host name of its node.
    encode_seconds : float
        Wall time of tone mapping and encoding in the worker.
    replayed : int
        Frames of retarded-time history replayed before this one (on the run's first frame).
    """

    worker: str = ""
    pid: int = 0
    node: str = ""
    encode_seconds: float = 0.0
    replayed: int = 0


def encode_frame(image: np.ndarray, payload: str, exposure: float | str, background=None):
    """A frame as a worker sends it: ``"pixels"`` (h, w, 3) uint8 display pixels (those
    :func:`terrell.animation.display_pixels` gives at the fixed ``exposure``), ``"linear"``
    the image itself, or the bytes of the ``"png"`` or ``"npy"`` file
    :class:`~terrell.animation.ImageSequenceWriter` would write."""
    if payload == "pixels":
        return display_pixels(image, float(exposure))
    if payload == "linear":
        return image
    buffer = io.BytesIO()
    write_image(buffer, image, exposure_ev=exposure, format=payload, background=background)
    return buffer.getvalue()


class RunRenderer:
    """Renders :class:`Run` objects with one renderer, keeping the history between runs.

    Parameters
    ----------
    renderer : Renderer
    label : str
        The worker's name in statistics and messages.
    """

    def __init__(self, renderer, label: str):
        self.renderer = renderer
        self.label = label
        self.pid = os.getpid()
        self.node = socket.gethostname()
        self._cursor: tuple[int, int] | None = None  # (scene id, last frame in the history)

    def _bring_history_to(self, scene, run: Run) -> int:
        """Replay the history up to frame ``run.first − 1``; return the frames replayed."""
        from ..rasterizer.history import replay_history, uses_history

        if not uses_history(scene):
            self.renderer.forget_history()
            self._cursor = None
            return 0
        if self._cursor is not None and self._cursor[0] == run.scene_id:
            last = self._cursor[1]
        else:
            last = -1
        if last >= run.first:  # behind this worker: start over
            last = -1
        if last == -1:
            self.renderer.forget_history()
        for j in range(last + 1, run.first):
            replay_history(self.renderer, scene, run.times[j], run.options.size)
        return run.first - (last + 1)

    def render(self, scene, run: Run) -> Iterator[tuple[int, object, FarmedFrameStats]]:
        """Yield ``(index, payload, stats)`` for each frame of ``run`` in order."""
        opts = run.options
        replayed = self._bring_history_to(scene, run)
        for i in range(run.first, run.stop):
            t = run.times[i]
            t0 = _time.perf_counter()
            # the cursor moves before the frame: a frame that fails leaves the history unknown
            self._cursor = None
            result = self.renderer.render(
                scene, time=t, size=opts.size, tessellation=opts.tessellation, samples=opts.samples
            )
            t1 = _time.perf_counter()
            self._cursor = (run.scene_id, i)
            payload = encode_frame(result.image, opts.payload, opts.exposure, opts.background)
            stats = FarmedFrameStats(
                index=i,
                time=t,
                render_seconds=t1 - t0,
                triangles=result.triangles,
                primitives=result.primitives,
                worker=self.label,
                pid=self.pid,
                node=self.node,
                encode_seconds=_time.perf_counter() - t1,
                replayed=replayed if i == run.first else 0,
            )
            yield i, payload, stats, result.image.shape[1::-1]


@dataclass
class WorkerInfo:
    """What a worker reports when it has started."""

    label: str
    pid: int
    node: str
    gl_renderer: str = ""
    device_index: int | None = None
    extra: dict = field(default_factory=dict)
