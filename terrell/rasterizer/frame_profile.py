"""Where a frame's time goes: per-stage GPU time, per-object CPU time and GPU synchronisations.

A :class:`FrameProfile` given to :attr:`Renderer.profile` records, for each frame, the wall
time of each stage of the frame (``stage``), bracketed by ``ctx.finish()`` so that the GPU work
queued in the stage is counted in it, the CPU time spent preparing each object (``object``:
uniforms, motion tables, checks), and every point where the CPU waits for the GPU inside the
frame (``sync``: buffer, query or image reads). Finishing the GPU after every stage serialises
the frame, so a profiled frame is slower than an unprofiled one; ``terrell bench --table 4``
times its frames unprofiled and reports the breakdown of separate, profiled frames.

Without a profile the renderer uses :data:`NO_PROFILE`, whose methods do nothing.
"""

from __future__ import annotations

import contextlib
import time
from collections import Counter, defaultdict
from collections.abc import Iterator

__all__ = ["FrameProfile", "NO_PROFILE", "STAGES", "profiling"]

#: The stages of a frame, in order (the keys of :attr:`FrameProfile.stage_ms`).
STAGES = (
    "prepare",  # CPU: per-object uniforms, motion tables, Doppler tables
    "project",  # compute shader (1): retarded time and projection per vertex
    "edges",  # compute shader (2), edge pass: each edge's factor (a midpoint solve)
    "factors",  # compute shader (2), triangle pass: inner factors, culling, the draw split
    "draw",  # the draws (and their wireframe overlays)
    "sky",
    "deferred",  # the full-screen deferred shading pass
    "finish",  # query results, resolve and read-back
)


class _NoProfile:
    """The profile of an unprofiled frame: every method does nothing."""

    enabled = False

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        yield

    @contextlib.contextmanager
    def object(self, name: str) -> Iterator[None]:
        yield

    def sync(self, kind: str) -> None:
        pass

    def dispatch(self) -> None:
        pass

    def begin_frame(self) -> None:
        pass

    def end_frame(self) -> None:
        pass


NO_PROFILE = _NoProfile()


class FrameProfile:
    """Timings of the frames rendered while it is set as ``Renderer.profile``.

    Parameters
    ----------
    ctx : moderngl.Context
        The renderer's context (``ctx.finish()`` brackets each stage).
    synchronise : bool
        Bracket the frame and each stage with ``ctx.finish()`` (default). False: nothing is
        synchronised, so the frame runs as unprofiled and a stage's time is only the CPU
        time of queueing its work (``prepare`` is all CPU either way).

    Attributes
    ----------
    frames : list of dict
        One per frame: ``stage_ms`` (stage name -> ms, :data:`STAGES`), ``object_cpu_ms``
        (object name -> CPU ms preparing it), ``syncs`` (kind -> count of CPU waits on the
        GPU inside the frame), ``dispatches`` (compute dispatches), ``wall_ms`` (the whole
        profiled frame).
    """

    enabled = True

    def __init__(self, ctx, synchronise: bool = True):
        self.ctx = ctx
        self.synchronise = synchronise
        self.frames: list[dict] = []
        self._current: dict | None = None
        self._start = 0.0

    def _finish(self) -> None:
        if self.synchronise:
            self.ctx.finish()

    def begin_frame(self) -> None:
        self._finish()
        self._current = {
            "stage_ms": defaultdict(float),
            "object_cpu_ms": {},
            "syncs": Counter(),
            "dispatches": 0,
        }
        self._start = time.perf_counter()

    def end_frame(self) -> None:
        if self._current is None:
            return
        self._finish()
        frame = self._current
        frame["wall_ms"] = 1e3 * (time.perf_counter() - self._start)
        frame["stage_ms"] = dict(frame["stage_ms"])
        frame["syncs"] = dict(frame["syncs"])
        self.frames.append(frame)
        self._current = None

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time one stage (added up when it runs several times in the frame, once per
        object)."""
        if self._current is None:
            yield
            return
        self._finish()
        start = time.perf_counter()
        try:
            yield
        finally:
            self._finish()
            self._current["stage_ms"][name] += 1e3 * (time.perf_counter() - start)

    @contextlib.contextmanager
    def object(self, name: str) -> Iterator[None]:
        """Time the CPU work of preparing one object (inside the ``prepare`` stage)."""
        if self._current is None:
            yield
            return
        start = time.perf_counter()
        try:
            yield
        finally:
            spent = 1e3 * (time.perf_counter() - start)
            table = self._current["object_cpu_ms"]
            table[name] = table.get(name, 0.0) + spent

    def sync(self, kind: str) -> None:
        """Count one point where the CPU waits for the GPU (``kind``: what it reads)."""
        if self._current is not None:
            self._current["syncs"][kind] += 1

    def dispatch(self) -> None:
        """Count one compute dispatch."""
        if self._current is not None:
            self._current["dispatches"] += 1


@contextlib.contextmanager
def profiling(renderer, profile: FrameProfile) -> Iterator[FrameProfile]:
    """Set ``profile`` as ``renderer.profile`` for the frames rendered inside, then put the
    renderer's own back."""
    kept = renderer.profile
    renderer.profile = profile
    try:
        yield profile
    finally:
        renderer.profile = kept
